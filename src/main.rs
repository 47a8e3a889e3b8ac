//! The `sicnav` command-line tool.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod cli;

use clap::{Parser, Subcommand};
use sicnav::corridor::{closest_approach, run_corridor, CorridorConfig, HumanPlacement};
use sicnav::episode_svg::episode_svg;
use thiserror::Error;

/// SICNav-Diffusion: safe, interactive robot navigation in crowds.
///
/// Runs the scenarios of the SICNav-Diffusion reimplementation and draws their trajectories.
#[derive(Debug, Parser)]
#[command(
    version,
    about,
    long_about = None,
    propagate_version = true,
    after_help = "Examples:\n  \
sicnav corridor                                  default placement, writes corridor.svg\n  \
sicnav corridor --seed 7 --out run.svg --csv run.csv\n  \
sicnav corridor --help                           scenario details\n  \
sicnav sim --planner dwa --episodes 500          the Table II campaign for DWA\n  \
sicnav sim --planner orca --shard 0/4 --out s0   one shard; then sicnav sim-merge s0 s1 s2 s3"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the RA-L corridor scenario (1.75 m x 8 m hallway, robot (0,-1) -> (0,1), 3 ORCA
    /// humans) with the ORCA-as-robot baseline; write an SVG picture and optionally a CSV.
    #[command(
        long_about = "Run the RA-L corridor scenario: walls at x = +-0.875 m (y in [-4, 4]), the \
robot (radius 0.25 m) from (0, -1) to (0, 1), three ORCA humans (radius 0.20 m), simulated by sicnav-sim \
exactly as the reference simulator (10 warm-up steps, wall clipping, events). The robot is \
driven by --planner (default orca: the ORCA-as-robot warm-start policy on the unicycle). Time \
step 0.25 s; the run stops when the robot is within 0.25 m of its goal \
or after --steps steps (121 = the 30 s limit).\n\nWithout --seed the humans use a fixed built-in \
placement; with --seed they are placed randomly by the reference spawning rules."
    )]
    Corridor(CorridorArgs),
    /// Run a closed-loop campaign (the paper's Table II benchmark by default: 500 random corridor
    /// scenarios) in parallel; write OUT/episodes.csv and OUT/summary.json; print a Markdown table.
    Sim(cli::sim::SimArgs),
    /// Merge the outputs of several `sim` runs (shards of one campaign, or several planners) into
    /// one episodes.csv and summary.json.
    SimMerge(cli::sim::MergeArgs),
    /// Box plots of per-episode metrics across planners, from `sim` output folders.
    SimPlot(cli::sim::PlotArgs),
}

#[derive(Debug, clap::Args)]
struct CorridorArgs {
    /// Output SVG file.
    #[arg(long, short, value_name = "FILE.svg", default_value = "corridor.svg")]
    out: PathBuf,
    /// Random human placement with this seed (default: the built-in placement).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Number of humans for a random placement (--seed); the reference uses 3.
    #[arg(long, value_name = "N", default_value_t = 3, requires = "seed",
          value_parser = clap::value_parser!(u8).range(0..=10))]
    humans: u8,
    /// Maximum number of 0.25 s steps (121 = 30 s; at least 2).
    #[arg(long, value_name = "N", default_value_t = 121,
          value_parser = clap::value_parser!(u32).range(2..=100_000))]
    steps: u32,
    /// Robot planner: orca (the ORCA-as-robot warm-start policy), dwa, straight, idle, mpc-cvmm,
    /// sicnav-cvg, sicnav-np, sicnav-tro, sicnav-jmid, sicnav-imid (and sicnav-diffusion with
    /// feature `diffusion`).
    #[arg(long, default_value = "orca")]
    planner: String,
    /// Also write the trajectories as CSV (time, robot pose and action, events, human states).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

#[derive(Debug, Error)]
pub(crate) enum CliError {
    #[error(transparent)]
    Sim(#[from] sicnav::sim::SimError),
    #[error("{0}")]
    Other(String),
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

pub(crate) fn write_file(
    path: &Path,
    f: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), CliError> {
    let wrap = |source| CliError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(wrap)?;
    let mut w = BufWriter::new(file);
    f(&mut w).map_err(wrap)?;
    w.flush().map_err(wrap)
}

fn corridor(args: &CorridorArgs) -> Result<(), CliError> {
    let placement = match args.seed {
        Some(seed) => HumanPlacement::Random {
            seed,
            count: usize::from(args.humans),
        },
        None => HumanPlacement::Default,
    };
    let config = CorridorConfig {
        max_steps: args.steps as usize,
        placement,
        planner: args.planner.clone(),
    };
    let (scenario, episode) = run_corridor(&config)?;

    let svg = episode_svg(&scenario, &episode);
    write_file(&args.out, |w| w.write_all(svg.as_bytes()))?;
    if let Some(csv) = &args.csv {
        let file = File::create(csv).map_err(|source| CliError::Write {
            path: csv.clone(),
            source,
        })?;
        episode.write_trajectory_csv(BufWriter::new(file))?;
    }

    let placement = match args.seed {
        Some(seed) => format!("random placement, seed {seed}"),
        None => "default placement".to_string(),
    };
    let m = &episode.metrics;
    println!(
        "corridor: {} humans ({placement}), dt = {} s, planner {}",
        episode.humans.len(),
        episode.time_step,
        episode.planner
    );
    let n = episode.steps.len();
    println!("steps: {n} (t = {:.2} s)", n as f64 * episode.time_step);
    if m.success {
        println!("robot reached goal: yes, at t = {:.2} s", m.nav_time_s);
    } else {
        println!("robot reached goal: no (step limit)");
    }
    match closest_approach(&episode) {
        Some((d, i, t)) => println!(
            "min robot-human distance: {d:.3} m centre to centre ({:.3} m between discs), human {} at t = {t:.2} s",
            d - episode.robot_radius - episode.humans[i].radius,
            i + 1
        ),
        None => println!("min robot-human distance: - (no humans)"),
    }
    println!("collision steps (< 0.45 m): {}", m.collision_steps);
    println!("robot wall-contact steps: {}", m.wall_collision_steps);
    println!("svg: {}", args.out.display());
    if let Some(csv) = &args.csv {
        println!("csv: {}", csv.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Corridor(args) => corridor(args),
        Command::Sim(args) => cli::sim::sim(args),
        Command::SimMerge(args) => cli::sim::merge(args),
        Command::SimPlot(args) => cli::sim::plot(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
