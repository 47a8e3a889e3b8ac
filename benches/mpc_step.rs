//! One MPC planning call on observations recorded from closed-loop episodes, warm-started as in
//! use (issue 6 "Speed").
//!
//! For each planner (`mpc-cvmm`, `sicnav-cvg`, `sicnav-jmid` with 15 joint samples) and each
//! horizon (N = 4 reference, N = 8 paper)
//! this records the observations of the first episodes of
//! the reference corridor driven by the planner itself, then times `Planner::plan` over the
//! recorded sequence in order (the planner keeps its previous solution between calls, so every
//! call after the first of an episode is warm-started; the planner is reset at each episode
//! start). Before criterion runs, one untimed pass prints the median, p99 and max of the
//! per-call times and the interior-point iterations, and where the time goes: the solver's
//! own time (median, p99; the rest of a call is prediction, warm start and data) and the
//! mean time per call in function evaluations (of which the line search's trial points),
//! Hessians, factorisations and KKT solves.
//!
//! Run: `cargo bench --bench mpc_step`. With `MPC_BENCH_OLD_SOLVER=1` every preset uses
//! `SolverOptions::before_2026_12_22()` (tolerance 1e-6, bound push 1e-3, no pair duals), and
//! with `MPC_BENCH_NO_LIFT=1` `SolverOptions::lift_pair_rows` is off, for A/B runs of the same
//! binary, and with `MPC_BENCH_ORCA_COLD=1` the first solve of each episode starts from the
//! ORCA-robot rollout instead of the single-level plan (`SolverOptions::cold_start`). Each
//! run records its own planner's episodes (10; `MPC_BENCH_EPISODES=30` records 30, whose p99
//! is less a matter of single episodes). `MPC_BENCH_MAX_ITER_N8=K` caps the interior-point
//! iterations of the N = 8 SICNav presets at K (`MpcConfig::max_iterations`; 50 otherwise),
//! the deadline setting measured in docs/mpc.md ("Speed", twentieth session). The untimed
//! pass is repeated (`MPC_BENCH_PASSES`, 3 by default) and each call's fastest time over the
//! passes is reported as well: the same solves (checked by their iteration counts), with
//! fewer of a noisy host's spikes in their quantiles; and so are the warm-started calls
//! alone (every call but an episode's first, which starts cold from the single-level plan).

use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use sicnav::mpc::{MpcConfig, MpcPlanner};
use sicnav::sim::{run_episode, Action, Observation, Planner, ScenarioConfig};

/// Wraps a planner and records every observation it is given.
struct Recorder<'a> {
    inner: &'a mut MpcPlanner,
    episodes: Vec<Vec<Observation>>,
}

impl Planner for Recorder<'_> {
    fn name(&self) -> &str {
        "recorder"
    }
    fn reset(&mut self, first: &Observation) {
        self.episodes.push(Vec::new());
        self.inner.reset(first);
    }
    fn plan(&mut self, o: &Observation) -> Action {
        if let Some(e) = self.episodes.last_mut() {
            e.push(o.clone());
        }
        self.inner.plan(o)
    }
}

fn record(planner: &mut MpcPlanner, episodes: u64) -> Vec<Vec<Observation>> {
    let scenario = ScenarioConfig::reference();
    let mut rec = Recorder {
        inner: planner,
        episodes: Vec::new(),
    };
    for i in 0..episodes {
        if run_episode(&scenario, i, &mut rec).is_err() {
            break;
        }
    }
    rec.episodes
}

/// One planning call of the untimed pass.
struct Call {
    /// Wall-clock time of the call (ms).
    ms: f64,
    /// The first call of its episode (a cold start).
    first: bool,
    iterations: usize,
    restoration_iterations: usize,
    outer: usize,
    factorizations: usize,
    /// The solver's own time (ms).
    solve_ms: f64,
}

impl Call {
    fn describe(&self) -> String {
        format!(
            "{:.2} ms ({}solver {:.2}, {} iterations, {} factorisations, {} outer, {} restoration)",
            self.ms,
            if self.first {
                "first of its episode, "
            } else {
                ""
            },
            self.solve_ms,
            self.iterations,
            self.factorizations,
            self.outer,
            self.restoration_iterations
        )
    }
}

/// Plans `o` (resetting the planner first at an episode start) and returns the call's time (ms).
fn timed_plan(planner: &mut MpcPlanner, first: bool, o: &Observation) -> f64 {
    if first {
        planner.reset(o);
    }
    let t = Instant::now();
    let _ = planner.plan(o);
    t.elapsed().as_secs_f64() * 1e3
}

/// The values in increasing order.
fn sorted(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.into_iter().collect();
    v.sort_by(f64::total_cmp);
    v
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

fn bench(c: &mut Criterion) {
    let quick =
        std::env::args().any(|a| a == "--test") || !std::env::args().any(|a| a == "--bench");
    // `MPC_BENCH_EPISODES`: more recorded episodes for a p99 that is not just the second
    // slowest of ~120 calls.
    let episodes = if quick {
        1
    } else {
        std::env::var("MPC_BENCH_EPISODES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(10)
    };
    // `MPC_BENCH_PASSES`: passes of the untimed statistics over the recorded calls (3).
    let passes: usize = if quick {
        1
    } else {
        std::env::var("MPC_BENCH_PASSES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(3)
            .max(1)
    };
    let mut group = c.benchmark_group("mpc_step");
    let presets: [(&str, MpcConfig); 7] = [
        ("mpc-cvmm", MpcConfig::reference()),
        ("mpc-cvmm", MpcConfig::paper()),
        ("sicnav-cvg", MpcConfig::sicnav_cvg()),
        (
            "sicnav-cvg",
            MpcConfig {
                horizon: 8,
                ..MpcConfig::sicnav_cvg()
            },
        ),
        ("sicnav-tro", MpcConfig::sicnav_tro()),
        // 15 joint samples (top 15 of 100 by the KDE) from the built-in noisy
        // constant-velocity predictor; the prediction and KDE are inside the timed call.
        ("sicnav-jmid", MpcConfig::sicnav_jmid()),
        (
            "sicnav-jmid",
            MpcConfig {
                horizon: 8,
                ..MpcConfig::sicnav_jmid()
            },
        ),
    ];
    let old_solver = std::env::var_os("MPC_BENCH_OLD_SOLVER").is_some();
    let no_lift = std::env::var_os("MPC_BENCH_NO_LIFT").is_some();
    let orca_cold = std::env::var_os("MPC_BENCH_ORCA_COLD").is_some();
    let max_iter_n8: Option<usize> = std::env::var("MPC_BENCH_MAX_ITER_N8")
        .ok()
        .and_then(|v| v.parse().ok());
    for (name, mut config) in presets {
        if let Some(k) = max_iter_n8.filter(|_| config.horizon == 8 && name != "mpc-cvmm") {
            config.max_iterations = k;
        }
        if old_solver {
            config.solver = sicnav::mpc::SolverOptions::before_2026_12_22();
        }
        if no_lift {
            config.solver.lift_pair_rows = false;
        }
        if orca_cold {
            config.solver.cold_start = sicnav::mpc::ColdStart::OrcaRollout;
        }
        let label = format!("{name}/n{}", config.horizon);
        let Ok(mut planner) = MpcPlanner::new(name, config) else {
            eprintln!("{label}: invalid configuration, skipped");
            continue;
        };
        let recorded = record(&mut planner, episodes);
        let calls: Vec<(bool, &Observation)> = recorded
            .iter()
            .flat_map(|e| e.iter().enumerate().map(|(k, o)| (k == 0, o)))
            .collect();
        if calls.is_empty() {
            continue;
        }
        // Untimed statistics pass: one `Call` per recorded observation, in order, and the
        // solver's own time split (`StepReport::solver_times`: evaluations, Hessians,
        // factorisations, KKT solves; ms) summed over the calls.
        let mut per_call: Vec<Call> = Vec::with_capacity(calls.len());
        let (mut parts, mut line_search, mut trial_points) = ([0.0f64; 4], 0.0f64, 0usize);
        for &(first, o) in &calls {
            let ms = timed_plan(&mut planner, first, o);
            let report = planner.last_report();
            per_call.push(Call {
                ms,
                first,
                iterations: report.iterations,
                restoration_iterations: report.restoration_iterations,
                outer: report.outer,
                factorizations: report.factorizations,
                solve_ms: report.solve_time * 1e3,
            });
            for (p, s) in parts.iter_mut().zip(report.solver_times) {
                *p += s * 1e3;
            }
            line_search += report.line_search_time * 1e3;
            trial_points += report.trial_points;
        }
        // Repeated passes over the same calls: the planner is deterministic for a given
        // sequence of observations (reset at each episode start), so every pass repeats the
        // same solves, checked through their iteration counts (a pass that differs, e.g. cut
        // by the time budget, is not used). Each call's fastest time over the passes is less
        // exposed to a noisy host's spikes than one pass's, above all at the p99, which is the
        // second-slowest of ~120 calls.
        let mut fastest: Vec<f64> = per_call.iter().map(|c| c.ms).collect();
        let mut used = 1;
        for _ in 1..passes {
            let mut pass = Vec::with_capacity(calls.len());
            let mut same = true;
            for (c, &(first, o)) in per_call.iter().zip(&calls) {
                pass.push(timed_plan(&mut planner, first, o));
                same &= planner.last_report().iterations == c.iterations;
            }
            if same {
                used += 1;
                for (f, t) in fastest.iter_mut().zip(pass) {
                    *f = f.min(t);
                }
            }
        }
        // The warm-started calls alone (the population: every call but an episode's
        // first, which starts cold from the single-level plan).
        let warm = sorted(
            per_call
                .iter()
                .zip(&fastest)
                .filter(|(c, _)| !c.first)
                .map(|(_, &f)| f),
        );
        let fastest = sorted(fastest);
        let times = sorted(per_call.iter().map(|c| c.ms));
        let iterations = sorted(per_call.iter().map(|c| c.iterations as f64));
        let solve_times = sorted(per_call.iter().map(|c| c.solve_ms));
        let factorizations: usize = per_call.iter().map(|c| c.factorizations).sum();
        let total_iterations: usize = per_call.iter().map(|c| c.iterations).sum();
        eprintln!(
            "{label}: {} calls, median {:.3} ms, p99 {:.3} ms, max {:.3} ms; iterations median {} p99 {}",
            times.len(),
            quantile(&times, 0.5),
            quantile(&times, 0.99),
            times.last().copied().unwrap_or(f64::NAN),
            quantile(&iterations, 0.5),
            quantile(&iterations, 0.99),
        );
        eprintln!(
            "{label}: fastest of {used} passes per call: median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
            quantile(&fastest, 0.5),
            quantile(&fastest, 0.99),
            fastest.last().copied().unwrap_or(f64::NAN),
        );
        eprintln!(
            "{label}: warm-started calls ({} of {}), fastest of {used} passes: median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
            warm.len(),
            calls.len(),
            quantile(&warm, 0.5),
            quantile(&warm, 0.99),
            warm.last().copied().unwrap_or(f64::NAN),
        );
        let n = calls.len() as f64;
        eprintln!(
            "{label}: solver alone median {:.3} ms, p99 {:.3} ms; mean per call ms: evaluations {:.3} (line search {:.3}), Hessians {:.3}, factorisations {:.3}, KKT solves {:.3}; per iteration {:.2} factorisations, {:.2} trial points",
            quantile(&solve_times, 0.5),
            quantile(&solve_times, 0.99),
            parts[0] / n,
            line_search / n,
            parts[1] / n,
            parts[2] / n,
            parts[3] / n,
            factorizations as f64 / total_iterations.max(1) as f64,
            trial_points as f64 / total_iterations.max(1) as f64,
        );
        per_call.sort_by(|a, b| b.ms.total_cmp(&a.ms));
        let slowest: Vec<String> = per_call.iter().take(4).map(Call::describe).collect();
        eprintln!("{label}: slowest calls: {}", slowest.join("; "));
        let mut k = 0usize;
        group.bench_function(label, |b| {
            b.iter(|| {
                let (first, o) = calls[k % calls.len()];
                if first {
                    planner.reset(o);
                }
                k += 1;
                planner.plan(o)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
