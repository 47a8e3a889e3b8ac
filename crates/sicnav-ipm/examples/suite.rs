//! Runs the solver on every problem of a test suite and compares with known optima.
//!
//! ```text
//! cargo run --release -p sicnav-ipm --example suite -- [--nl-dir DIR] [--optima FILE]
//!     [--macmpec-dir DIR] [--rtol R] [--only NAME] [--linear-solver auto|dense|sparse] [--adaptive]
//!     [--pair-duals] [--polish-after N] [--verbose]
//! ```
//! `--pair-duals` sets [`Settings::mpcc_pair_duals`] (complementarity-consistent start
//! multipliers for the penalty), `--polish-after N` [`Settings::mpcc_polish_after`] (the
//! branch polish after N penalty iterations).
//! Defaults: the shared `nlp-tests/hs/nl` folder and `nlp-tests/optima.csv`; MacMPEC models
//! (`nlp-tests/macmpec`) run when `--macmpec-dir` is given or the default folder exists and
//! `--nl-dir` was not given.

use std::path::PathBuf;
use std::process::ExitCode;

use sicnav_ipm::suite::{format_table, read_optima, run_nl_dir, SuiteRow};
use sicnav_ipm::{BarrierStrategy, LinearSolver, Settings};

fn main() -> ExitCode {
    let shared = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/nlp-tests");
    let mut nl_dir: Option<PathBuf> = None;
    let mut optima = shared.join("optima.csv");
    let mut macmpec: Option<PathBuf> = None;
    let mut rtol = 1e-5;
    let mut only: Option<String> = None;
    let mut verbose = false;
    let mut linear_solver = LinearSolver::Auto;
    let mut barrier = BarrierStrategy::Monotone;
    let mut pair_duals = false;
    let mut polish_after = 0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |what: &str| -> Option<String> {
            let v = args.next();
            if v.is_none() {
                eprintln!("{what} needs a value");
            }
            v
        };
        match a.as_str() {
            "--nl-dir" => match value("--nl-dir") {
                Some(v) => nl_dir = Some(v.into()),
                None => return ExitCode::from(2),
            },
            "--optima" => match value("--optima") {
                Some(v) => optima = v.into(),
                None => return ExitCode::from(2),
            },
            "--macmpec-dir" => match value("--macmpec-dir") {
                Some(v) => macmpec = Some(v.into()),
                None => return ExitCode::from(2),
            },
            "--rtol" => match value("--rtol").and_then(|v| v.parse().ok()) {
                Some(v) => rtol = v,
                None => return ExitCode::from(2),
            },
            "--only" => match value("--only") {
                Some(v) => only = Some(v),
                None => return ExitCode::from(2),
            },
            "--verbose" => verbose = true,
            "--adaptive" => barrier = BarrierStrategy::Adaptive,
            "--pair-duals" => pair_duals = true,
            "--polish-after" => match value("--polish-after").and_then(|v| v.parse().ok()) {
                Some(v) => polish_after = v,
                None => return ExitCode::from(2),
            },
            "--linear-solver" => match value("--linear-solver").as_deref() {
                Some("auto") => linear_solver = LinearSolver::Auto,
                Some("dense") => linear_solver = LinearSolver::Dense,
                Some("sparse") => linear_solver = LinearSolver::Sparse,
                _ => {
                    eprintln!("--linear-solver takes auto, dense or sparse");
                    return ExitCode::from(2);
                }
            },
            "-h" | "--help" => {
                println!("usage: suite [--nl-dir DIR] [--optima FILE] [--macmpec-dir DIR] [--rtol R] [--only NAME] [--linear-solver auto|dense|sparse] [--adaptive] [--pair-duals] [--polish-after N] [--verbose]");
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("unknown argument {other:?} (try --help)");
                return ExitCode::from(2);
            }
        }
    }
    let default_run = nl_dir.is_none();
    let nl_dir = nl_dir.unwrap_or_else(|| shared.join("hs/nl"));
    if default_run && macmpec.is_none() && shared.join("macmpec").is_dir() {
        macmpec = Some(shared.join("macmpec"));
    }
    let table = match read_optima(&optima) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let settings = Settings {
        verbose,
        linear_solver,
        barrier,
        mpcc_pair_duals: pair_duals,
        mpcc_polish_after: polish_after,
        ..Settings::default()
    };
    let mut rows: Vec<SuiteRow> =
        match run_nl_dir(&nl_dir, &table, &settings, rtol, only.as_deref()) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        };
    if let Some(dir) = macmpec {
        match sicnav_ipm::suite::run_macmpec_dir(&dir, &table, &settings, rtol, only.as_deref()) {
            Ok(r) => rows.extend(r),
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        }
    }
    print!("{}", format_table(&rows));
    ExitCode::SUCCESS
}
