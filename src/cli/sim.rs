//! `sicnav sim`, `sicnav sim-merge` and `sicnav sim-plot`: closed-loop campaigns.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};
use sicnav::boxplot::{self, Panel};
use sicnav::episode_svg::episode_svg;
use sicnav::gif_anim::{episode_gif, GifOptions};
use sicnav::sim::{
    csv, markdown, planners, run_campaign_with, run_episode, EpisodeRow, ScenarioConfig, Summary,
};

use super::{write_file, CliError};

/// `--shard K/N`: run only the episodes `i` with `i mod N = K`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K.
    pub index: u64,
    /// N.
    pub count: u64,
}

/// Parses `K/N` with `0 ≤ K < N`.
pub fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected K/N (e.g. 0/4), got '{s}'"))?;
    let index: u64 = k
        .trim()
        .parse()
        .map_err(|_| format!("bad shard index '{k}'"))?;
    let count: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("bad shard count '{n}'"))?;
    if count == 0 || index >= count {
        return Err(format!("shard K/N needs 0 <= K < N, got {index}/{count}"));
    }
    Ok(Shard { index, count })
}

/// Arguments of `sicnav sim`.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Planner: dwa, orca, straight (cv), idle, mpc-cvmm, sicnav-cvg, sicnav-np, sicnav-tro,
    /// sicnav-jmid, sicnav-imid (and sicnav-diffusion with feature `diffusion`).
    #[arg(long, default_value = "orca")]
    pub planner: String,
    /// Number of episodes (scenario indices 0..N).
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub episodes: u64,
    /// Base seed: episode i uses seed S + i (default: the scenario's, 1000 for the reference).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Output folder for episodes.csv, summary.json and pictures.
    #[arg(long, default_value = "sim-out")]
    pub out: PathBuf,
    /// Scenario: "reference" (default), "paper", or a .toml/.json scenario file.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<String>,
    /// Run only the episodes i with i mod N = K (for batch schedulers); merge with sim-merge.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// Also draw episode I as OUT/episode_I.svg (repeatable).
    #[arg(long = "svg", value_name = "I")]
    pub svg: Vec<u64>,
    /// Also animate episode I as OUT/episode_I.gif (repeatable).
    #[arg(long = "gif", value_name = "I")]
    pub gif: Vec<u64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn load_scenario(arg: Option<&str>, seed: Option<u64>) -> Result<ScenarioConfig, CliError> {
    let mut config = ScenarioConfig::resolve(arg.unwrap_or("reference"))?;
    if let Some(s) = seed {
        config.base_seed = s;
    }
    config.validate()?;
    Ok(config)
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} episodes ({eta} left) {msg}",
    ) {
        bar.set_style(style);
    }
    bar
}

fn write_summary(dir: &Path, rows: &[EpisodeRow]) -> Result<Vec<Summary>, CliError> {
    let mut by_planner: BTreeMap<String, Vec<EpisodeRow>> = BTreeMap::new();
    for r in rows {
        by_planner
            .entry(r.planner.clone())
            .or_default()
            .push(r.clone());
    }
    let summaries: Vec<Summary> = by_planner
        .values()
        .map(|rows| Summary::from_episodes(rows))
        .collect();
    let json = if summaries.len() == 1 {
        summaries[0].to_json()
    } else {
        let parts: Vec<String> = summaries.iter().map(Summary::to_json).collect();
        format!("[\n{}\n]", parts.join(",\n"))
    };
    write_file(&dir.join("summary.json"), |w| {
        w.write_all(json.as_bytes())?;
        w.write_all(b"\n")
    })?;
    Ok(summaries)
}

fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|source| CliError::Write {
        path: dir.to_path_buf(),
        source,
    })
}

/// Runs `sicnav sim`.
pub fn sim(args: &SimArgs) -> Result<(), CliError> {
    let config = load_scenario(args.scenario.as_deref(), args.seed)?;
    // Validate the planner name before starting.
    sicnav::planner_by_name(&args.planner)?;
    let indices: Vec<u64> = (0..args.episodes)
        .filter(|i| args.shard.is_none_or(|s| i % s.count == s.index))
        .collect();
    create_dir(&args.out)?;

    let bar = progress_bar(indices.len() as u64, args.quiet);
    let successes = Mutex::new(0usize);
    let planner_name = args.planner.clone();
    let run = || {
        run_campaign_with(
            &config,
            indices.iter().copied(),
            || sicnav::planner_by_name(&planner_name).unwrap_or_else(|_| Box::new(planners::Idle)),
            |e| EpisodeRow::from_episode(&e),
            |p| {
                if p.success {
                    if let Ok(mut s) = successes.lock() {
                        *s += 1;
                    }
                }
                bar.inc(1);
                if let Ok(s) = successes.lock() {
                    bar.set_message(format!("{} reached the goal", *s));
                }
            },
        )
    };
    let rows = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t as usize)
            .build()
            .map_err(|e| CliError::Other(format!("cannot start {t} threads: {e}")))?
            .install(run)?,
        None => run()?,
    };
    bar.finish_and_clear();

    csv::write_rows_to_path(args.out.join("episodes.csv"), &rows)?;
    let summaries = write_summary(&args.out, &rows)?;
    draw_episodes(&config, &args.planner, &args.svg, &args.gif, &args.out)?;

    println!(
        "scenario {} (base seed {}), planner {}, {} episodes{}",
        config.name,
        config.base_seed,
        args.planner,
        rows.len(),
        args.shard
            .map(|s| format!(" (shard {}/{})", s.index, s.count))
            .unwrap_or_default()
    );
    println!();
    print!("{}", markdown::summary_table(&summaries));
    println!();
    println!(
        "wrote {}, {}",
        args.out.join("episodes.csv").display(),
        args.out.join("summary.json").display()
    );
    Ok(())
}

fn draw_episodes(
    config: &ScenarioConfig,
    planner: &str,
    svg: &[u64],
    gif: &[u64],
    out: &Path,
) -> Result<(), CliError> {
    let mut wanted: Vec<u64> = svg.iter().chain(gif).copied().collect();
    wanted.sort_unstable();
    wanted.dedup();
    for i in wanted {
        let mut p = sicnav::planner_by_name(planner)?;
        let episode = run_episode(config, i, p.as_mut())?;
        if svg.contains(&i) {
            let path = out.join(format!("episode_{i}.svg"));
            let text = episode_svg(config, &episode);
            write_file(&path, |w| w.write_all(text.as_bytes()))?;
            println!("wrote {}", path.display());
        }
        if gif.contains(&i) {
            let path = out.join(format!("episode_{i}.gif"));
            let file = std::fs::File::create(&path).map_err(|source| CliError::Write {
                path: path.clone(),
                source,
            })?;
            episode_gif(
                config,
                &episode,
                &GifOptions::default(),
                std::io::BufWriter::new(file),
            )
            .map_err(|e| CliError::Other(format!("{}: {e}", path.display())))?;
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// Arguments of `sicnav sim-merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of `sicnav sim` runs (shards of one campaign, or several planners).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged episodes.csv and summary.json.
    #[arg(long, default_value = "sim-merged")]
    pub out: PathBuf,
}

fn read_dirs(dirs: &[PathBuf]) -> Result<Vec<EpisodeRow>, CliError> {
    let mut rows = Vec::new();
    for d in dirs {
        rows.extend(csv::read_rows_from_path(d.join("episodes.csv"))?);
    }
    rows.sort_by(|a, b| {
        (a.planner.as_str(), a.scenario.as_str(), a.index).cmp(&(
            b.planner.as_str(),
            b.scenario.as_str(),
            b.index,
        ))
    });
    for w in rows.windows(2) {
        if w[0].planner == w[1].planner
            && w[0].scenario == w[1].scenario
            && w[0].index == w[1].index
        {
            return Err(CliError::Other(format!(
                "episode {} of planner {} appears twice (overlapping shards?)",
                w[0].index, w[0].planner
            )));
        }
    }
    Ok(rows)
}

/// Runs `sicnav sim-merge`.
pub fn merge(args: &MergeArgs) -> Result<(), CliError> {
    let rows = read_dirs(&args.dirs)?;
    create_dir(&args.out)?;
    csv::write_rows_to_path(args.out.join("episodes.csv"), &rows)?;
    let summaries = write_summary(&args.out, &rows)?;
    print!("{}", markdown::summary_table(&summaries));
    println!();
    println!(
        "merged {} episodes from {} folders into {}",
        rows.len(),
        args.dirs.len(),
        args.out.display()
    );
    Ok(())
}

/// Arguments of `sicnav sim-plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// Output folders of `sicnav sim` runs (one per planner, or merged ones).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// The SVG file to write.
    #[arg(long, default_value = "boxplots.svg")]
    pub out: PathBuf,
}

/// Runs `sicnav sim-plot`: box plots of per-episode metrics across planners.
pub fn plot(args: &PlotArgs) -> Result<(), CliError> {
    let rows = read_dirs(&args.dirs)?;
    let mut by_planner: BTreeMap<String, Vec<EpisodeRow>> = BTreeMap::new();
    for r in rows {
        by_planner.entry(r.planner.clone()).or_default().push(r);
    }
    type Metric = fn(&EpisodeRow) -> Option<f64>;
    let metrics: [(&str, Metric); 5] = [
        ("navigation time, successes (s)", |r| {
            r.success.then_some(r.nav_time_s)
        }),
        ("min. gap to a human (m)", |r| r.min_gap_m),
        ("path length (m)", |r| Some(r.path_length_m)),
        ("time in intimate space (s)", |r| Some(r.intimate_time_s)),
        ("planner time, mean per step (ms)", |r| {
            Some(r.planner_time_mean_ms)
        }),
    ];
    let panels: Vec<Panel> = metrics
        .iter()
        .map(|(title, f)| Panel {
            title: (*title).to_string(),
            series: by_planner
                .iter()
                .map(|(p, rows)| (p.clone(), rows.iter().filter_map(f).collect()))
                .collect(),
        })
        .collect();
    let svg = boxplot::render(&panels).map_err(|e| CliError::Other(e.to_string()))?;
    write_file(&args.out, |w| w.write_all(svg.as_bytes()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}
