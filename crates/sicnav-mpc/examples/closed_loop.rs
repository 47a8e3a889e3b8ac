//! Closed-loop statistics of an MPC planner of this crate on the reference corridor, with the
//! planner's own per-step reports (decision, iterations, solve time, complementarity,
//! verification), which the simulator's summary does not see.
//!
//! `cargo run --release -p sicnav-mpc --example closed_loop -- [planner] [episodes] [record.json]`
//! (defaults `sicnav-cvg`, 10; env `FIRST=i` starts at episode i; `VERIFY`, `PENALTY`, `CTOL`,
//! `PENALTY_OUTER` (outer runs), `SLACK_Z`, `SLACK_LIN`, `GOAL_H`, `HUMAN_VMAX`, `TURN_RATE`, `TRO_COST` (the T-RO cost), `HORIZON` (N), `MAX_ITER`, `ACCEPT_VIOL` (the acceptance's largest violation), `BUDGET_MS`, `OLD_SOLVER` (the solver options before 2026-12-22), `SOLVER_TOL`, `WS_PUSH`, `WS_MU`, `STALL_ITER`, `STALL_TOL`, `POLISH_AFTER` (0: no branch polish), `POLISH_ITER`, `POLISH_MIN_N`, `PAIR_DUALS=0|1`, `SHIFT_DUALS=0|1`, `LIFT=0|1`, `COLD_START=orca|single`, `TRACE=i` change the configuration or print episode i; `HARDLOG=k` lists every solve of at least k iterations on standard error, under its episode). With a third argument the observations are written there
//! (one JSON line each: robot, goal, humans, walls) for offline solve-time measurements.

use std::io::Write;

use sicnav_mpc::{Decision, MpcConfig, MpcPlanner, StepReport};
use sicnav_sim::{run_episode, Action, Observation, Planner, ScenarioConfig};

/// Solves with at least this many iterations count as hard (they set the p99; the cap is 50).
const HARD: usize = 40;

struct Recorder {
    inner: MpcPlanner,
    reports: Vec<StepReport>,
    observations: Vec<Observation>,
    record: bool,
    trace: bool,
    /// List the solves of at least this many iterations (`HARDLOG`).
    hard_log: Option<usize>,
}

impl Planner for Recorder {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn reset(&mut self, first: &Observation) {
        self.inner.reset(first);
    }
    fn plan(&mut self, o: &Observation) -> Action {
        let a = self.inner.plan(o);
        self.reports.push(self.inner.last_report().clone());
        let r = self.inner.last_report();
        if self.hard_log.is_some_and(|k| r.iterations >= k) {
            eprintln!(
                "  t {:.2}: {} iterations, {} outer, {} sides fixed, {:?}, {:?}, {}",
                o.time,
                r.iterations,
                r.outer,
                r.polish_fixed,
                r.status,
                r.decision,
                r.verification
                    .map_or("not verified (VERIFY)".to_string(), |v| format!(
                        "lower level off by {:.1e} m/s",
                        v.max_velocity_error
                    ))
            );
        }
        if r.time > self.inner.config().time_budget.as_secs_f64() * 1.1 {
            eprintln!(
                "over budget at t {:.2}: {:.1} ms (solve {:.1} ms, {:?}, {} iterations, {} outer, decision {:?})",
                o.time,
                r.time * 1e3,
                r.solve_time * 1e3,
                r.status,
                r.iterations,
                r.outer,
                r.decision
            );
        }
        if self.trace {
            let r = self.inner.last_report();
            let gaps: Vec<String> = o
                .humans
                .iter()
                .map(|h| {
                    format!(
                        "({:.2},{:.2} v {:.2},{:.2} gap {:.3})",
                        h.position.x,
                        h.position.y,
                        h.velocity.x,
                        h.velocity.y,
                        (h.position - o.robot.position).abs() - h.radius - o.robot.radius
                    )
                })
                .collect();
            println!(
                "t {:.2} robot ({:.2},{:.2}) th {:.2} v {:.2} -> a ({:.2},{:.2}) {:?} {:?} it {} viol {:.1e} cp {:.1e} ver {:?} | {}",
                o.time, o.robot.position.x, o.robot.position.y, o.robot.heading, o.robot.speed,
                a.v, a.omega, r.decision, r.status, r.iterations, r.violation, r.complementarity,
                r.verification.map(|v| (v.max_velocity_error, v.max_separation_violation)),
                gaps.join(" ")
            );
        }
        if self.record {
            self.observations.push(o.clone());
        }
        a
    }
}

/// The environment variable `name` parsed, if set (a malformed value stops the run).
fn env<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().map(|v| {
        v.parse()
            .unwrap_or_else(|_| panic!("{name}: cannot parse {v:?}"))
    })
}

/// `*field = env(name)` when the variable is set.
fn set_from_env<T: std::str::FromStr>(field: &mut T, name: &str) {
    if let Some(v) = env(name) {
        *field = v;
    }
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("sicnav-cvg", String::as_str);
    let episodes: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let record = args.get(3).cloned();
    let mut config = match name {
        "mpc-cvmm" => MpcConfig::reference(),
        "sicnav-np" => MpcConfig::sicnav_np(),
        "sicnav-tro" => MpcConfig::sicnav_tro(),
        "sicnav-jmid" => MpcConfig::sicnav_jmid(),
        "sicnav-imid" => MpcConfig::sicnav_imid(),
        _ => MpcConfig::sicnav_cvg(),
    };
    if std::env::var("VERIFY").is_ok() {
        config.orca.verify = true;
    }
    set_from_env(&mut config.orca.penalty_init, "PENALTY");
    set_from_env(&mut config.orca.complementarity_tol, "CTOL");
    set_from_env(&mut config.orca.penalty_max_outer, "PENALTY_OUTER");
    set_from_env(&mut config.slack_quadratic, "SLACK_Z");
    set_from_env(&mut config.slack_linear, "SLACK_LIN");
    set_from_env(&mut config.orca.goal_horizon, "GOAL_H");
    set_from_env(&mut config.orca.max_speed, "HUMAN_VMAX");
    set_from_env(&mut config.weights.turn_rate, "TURN_RATE");
    if std::env::var("TRO_COST").is_ok() {
        config = config.with_tro_cost();
    }
    set_from_env(&mut config.horizon, "HORIZON");
    if std::env::var_os("OLD_SOLVER").is_some() {
        config.solver = sicnav_mpc::SolverOptions::before_2026_12_22();
    }
    set_from_env(&mut config.solver.tolerance, "SOLVER_TOL");
    set_from_env(&mut config.solver.warm_start_bound_push, "WS_PUSH");
    set_from_env(&mut config.solver.stall_iterations, "STALL_ITER");
    set_from_env(&mut config.solver.stall_tolerance, "STALL_TOL");
    set_from_env(&mut config.solver.warm_start_mu, "WS_MU");
    set_from_env(&mut config.solver.branch_polish_after, "POLISH_AFTER");
    set_from_env(&mut config.solver.branch_polish_iterations, "POLISH_ITER");
    set_from_env(&mut config.solver.branch_polish_min_horizon, "POLISH_MIN_N");
    if let Ok(p) = std::env::var("PAIR_DUALS") {
        config.solver.complementarity_duals = p != "0";
    }
    if let Ok(p) = std::env::var("SHIFT_DUALS") {
        config.solver.shift_duals = p != "0";
    }
    if let Ok(p) = std::env::var("LIFT") {
        config.solver.lift_pair_rows = p != "0";
    }
    if let Ok(p) = std::env::var("COLD_START") {
        config.solver.cold_start = match p.as_str() {
            "orca" => sicnav_mpc::ColdStart::OrcaRollout,
            "single" => sicnav_mpc::ColdStart::SingleLevel,
            _ => panic!("COLD_START: {p:?} is neither orca nor single"),
        };
    }
    set_from_env(&mut config.max_iterations, "MAX_ITER");
    set_from_env(&mut config.acceptance_violation, "ACCEPT_VIOL");
    if let Some(ms) = env("BUDGET_MS") {
        config.time_budget = std::time::Duration::from_millis(ms);
    }
    let mut rec = Recorder {
        inner: MpcPlanner::new(name, config).expect("config"),
        reports: Vec::new(),
        observations: Vec::new(),
        record: record.is_some(),
        trace: false,
        hard_log: env("HARDLOG"),
    };
    let trace: Option<u64> = std::env::var("TRACE").ok().and_then(|s| s.parse().ok());
    let scenario = ScenarioConfig::reference();
    let (mut succ, mut coll, mut frozen, mut steps, mut nav) = (0, 0, 0, 0, 0.0);
    let first: u64 = std::env::var("FIRST")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    for e in first..first + episodes {
        rec.trace = trace == Some(e);
        if rec.hard_log.is_some() {
            eprintln!("episode {e}");
        }
        let ep = run_episode(&scenario, e, &mut rec).expect("episode");
        let m = &ep.metrics;
        if m.collision_steps > 0 || !m.success {
            println!(
                "episode {e}: success {} collisions {} min gap {:?} steps {}",
                m.success, m.collision_steps, m.min_gap_m, m.steps
            );
        }
        succ += usize::from(m.success);
        coll += m.collision_steps;
        frozen += m.frozen_steps;
        steps += m.steps;
        if m.success {
            nav += m.nav_time_s;
        }
    }
    let r = &rec.reports;
    let count = |d: Decision| r.iter().filter(|x| x.decision == d).count();
    let mut t: Vec<f64> = r.iter().map(|x| 1e3 * x.time).collect();
    let mut st: Vec<f64> = r.iter().map(|x| 1e3 * x.solve_time).collect();
    println!(
        "solve time ms: median {:.2} p99 {:.2}",
        percentile(&mut st, 0.5),
        percentile(&mut st, 0.99)
    );
    let mut it: Vec<f64> = r.iter().map(|x| x.iterations as f64).collect();
    let mut cp: Vec<f64> = r.iter().map(|x| x.complementarity).collect();
    let ver: Vec<f64> = r
        .iter()
        .filter_map(|x| x.verification.map(|v| v.max_velocity_error))
        .collect();
    let mut statuses = std::collections::BTreeMap::new();
    for x in r {
        *statuses.entry(format!("{:?}", x.status)).or_insert(0usize) += 1;
    }
    println!(
        "{name}: {succ}/{episodes} success, nav time {:.3} s, collision steps {coll}, frozen steps {frozen}, steps {steps}",
        nav / succ.max(1) as f64
    );
    println!(
        "decisions: mpc {} warm-start {} previous {} brake {}",
        count(Decision::Mpc),
        count(Decision::WarmStart),
        count(Decision::PreviousPlan),
        count(Decision::Brake)
    );
    println!("statuses: {statuses:?}");
    // Solves that entered the restoration phase, by final status.
    let mut restored = std::collections::BTreeMap::new();
    for x in r.iter().filter(|x| x.restoration_iterations > 0) {
        let e = restored
            .entry(format!("{:?}", x.status))
            .or_insert((0usize, 0usize, 0usize));
        e.0 += 1;
        e.1 += x.restoration_iterations;
        e.2 += x.iterations;
    }
    println!("restoration (solves, restoration iterations, all iterations): {restored:?}");
    println!(
        "planner time ms: median {:.2} p99 {:.2} max {:.2}; iterations mean {:.2} median {} p99 {} max {}",
        percentile(&mut t, 0.5),
        percentile(&mut t, 0.99),
        percentile(&mut t, 1.0),
        it.iter().sum::<f64>() / it.len().max(1) as f64,
        percentile(&mut it, 0.5),
        percentile(&mut it, 0.99),
        percentile(&mut it, 1.0)
    );
    println!(
        "complementarity |a·b| median {:.2e} max {:.2e}; warm-start QP failures {}",
        percentile(&mut cp, 0.5),
        percentile(&mut cp, 1.0),
        r.iter().map(|x| x.warm_start_failures).sum::<usize>()
    );
    let mean =
        |f: &dyn Fn(&StepReport) -> f64| r.iter().map(f).sum::<f64>() / r.len().max(1) as f64;
    println!(
        "mean outer {:.2}; mean ms: plan {:.2} outside the solve {:.2} solve {:.2} evals {:.2} hessian {:.2} factorisation {:.2} KKT solves {:.2}",
        mean(&|x| x.outer as f64),
        mean(&|x| 1e3 * x.time),
        mean(&|x| 1e3 * (x.time - x.solve_time)),
        mean(&|x| 1e3 * x.solve_time),
        mean(&|x| 1e3 * x.solver_times[0]),
        mean(&|x| 1e3 * x.solver_times[1]),
        mean(&|x| 1e3 * x.solver_times[2]),
        mean(&|x| 1e3 * x.solver_times[3])
    );
    println!(
        "branch polish: {} solves ended in a polish run that fixed sides ({} of them at its budget or limit)",
        r.iter().filter(|x| x.polish_fixed > 0).count(),
        r.iter()
            .filter(|x| x.polish_fixed > 0 && x.status == sicnav_ipm::Status::MaxIterations)
            .count()
    );
    println!(
        "line search: mean {:.3} ms per solve evaluating {:.2} trial points per iteration",
        mean(&|x| 1e3 * x.line_search_time),
        r.iter().map(|x| x.trial_points).sum::<usize>() as f64
            / r.iter().map(|x| x.iterations).sum::<usize>().max(1) as f64
    );
    println!(
        "NLP size {:?}; factorisations per iteration {:.2}",
        r.iter().map(|x| x.size).max().unwrap_or_default(),
        r.iter().map(|x| x.factorizations).sum::<usize>() as f64
            / r.iter().map(|x| x.iterations).sum::<usize>().max(1) as f64
    );
    // Cost per iteration of the hard solves (at least HARD iterations) against the rest.
    for hard in [false, true] {
        let label = if hard {
            format!("solves >= {HARD} iterations")
        } else {
            format!("solves < {HARD} iterations")
        };
        let g: Vec<&StepReport> = r
            .iter()
            .filter(|x| (x.iterations >= HARD) == hard)
            .collect();
        let iters = g.iter().map(|x| x.iterations).sum::<usize>().max(1) as f64;
        let per =
            |f: &dyn Fn(&StepReport) -> f64| 1e3 * g.iter().map(|x| f(x)).sum::<f64>() / iters;
        println!(
            "{label}: {} solves, per iteration ms: solve {:.3} evals {:.3} (line search {:.3}) hessian {:.3} factorisation {:.3} KKT solves {:.3}; factorisations {:.2}, trial points {:.2}",
            g.len(),
            per(&|x| x.solve_time),
            per(&|x| x.solver_times[0]),
            per(&|x| x.line_search_time),
            per(&|x| x.solver_times[1]),
            per(&|x| x.solver_times[2]),
            per(&|x| x.solver_times[3]),
            g.iter().map(|x| x.factorizations).sum::<usize>() as f64 / iters,
            g.iter().map(|x| x.trial_points).sum::<usize>() as f64 / iters
        );
    }
    {
        let mut q: Vec<f64> = r.iter().map(|x| x.iterations as f64).collect();
        let easy: Vec<f64> = q.iter().copied().filter(|&v| v < HARD as f64).collect();
        println!(
            "iterations p10 {} p25 {} p50 {} p75 {} p90 {} p95 {}; mean below {HARD}: {:.3}",
            percentile(&mut q, 0.1),
            percentile(&mut q, 0.25),
            percentile(&mut q, 0.5),
            percentile(&mut q, 0.75),
            percentile(&mut q, 0.9),
            percentile(&mut q, 0.95),
            easy.iter().sum::<f64>() / easy.len().max(1) as f64
        );
    }
    // Hard solves by decision.
    let mut hard = std::collections::BTreeMap::new();
    for x in r.iter().filter(|x| x.iterations >= HARD) {
        *hard
            .entry(format!("{:?}/{:?}", x.decision, x.status))
            .or_insert(0usize) += 1;
    }
    println!("solves >= {HARD} iterations by decision/status: {hard:?}");
    if !ver.is_empty() {
        let max = ver.iter().copied().fold(0.0, f64::max);
        let mut v = ver.clone();
        println!(
            "verification: {} checked, |v_MPC − v_QP| median {:.2e} p99 {:.2e} max {:.2e}, {} above 1e-3",
            ver.len(),
            percentile(&mut v, 0.5),
            percentile(&mut v, 0.99),
            max,
            ver.iter().filter(|&&e| e > 1e-3).count()
        );
        // The same check per solver status of the accepted solutions.
        let mut by_status = std::collections::BTreeMap::<String, Vec<f64>>::new();
        for x in r {
            if let Some(v) = x.verification {
                by_status
                    .entry(format!("{:?}", x.status))
                    .or_default()
                    .push(v.max_velocity_error);
            }
        }
        for (status, mut v) in by_status {
            println!(
                "  {status}: {} checked, median {:.2e} p99 {:.2e} max {:.2e}, {} above 1e-3",
                v.len(),
                percentile(&mut v, 0.5),
                percentile(&mut v, 0.99),
                percentile(&mut v, 1.0),
                v.iter().filter(|&&e| e > 1e-3).count()
            );
        }
    }
    if let Some(path) = record {
        let mut f = std::fs::File::create(&path).expect("record file");
        for o in &rec.observations {
            let h: Vec<[f64; 5]> = o
                .humans
                .iter()
                .map(|h| {
                    [
                        h.position.x,
                        h.position.y,
                        h.velocity.x,
                        h.velocity.y,
                        h.radius,
                    ]
                })
                .collect();
            let w: Vec<[f64; 4]> = o
                .walls
                .iter()
                .map(|w| [w.a.x, w.a.y, w.b.x, w.b.y])
                .collect();
            let rb = &o.robot;
            writeln!(
                f,
                "{{\"robot\":[{},{},{},{},{},{},{},{},{}],\"goal\":[{},{}],\"humans\":{:?},\"walls\":{:?},\"t\":{}}}",
                rb.position.x, rb.position.y, rb.heading, rb.speed, rb.omega, rb.velocity.x,
                rb.velocity.y, rb.radius, o.time_step, o.goal.x, o.goal.y, h, w, o.time
            )
            .expect("write");
        }
    }
}
