//! SICNav-Diffusion in closed loop: the SICNav-JMID MPC (sicnav-mpc) on the reference corridor
//! with its joint samples drawn from a trained JMID model.
//!
//! `cargo run --release -p sicnav-jmid --example sicnav_diffusion -- [episodes] [weights]`
//! (defaults 10 and `crates/sicnav-jmid/weights/long/eth/jmid.safetensors`). The model runs at its
//! training step (0.4 s, ETH/UCY) behind [`sicnav_weights::Retimed`], which resamples the
//! planner's 0.25 s history and interpolates the samples back; 100 joint samples per step by
//! DDIM-2 with η = 1, reduced to the top 15 by the planner's KDE. Prints the simulator's metrics
//! and the planner's per-step times.
//!
//! This is a demonstration of the interface, not a result of the paper: the weights come from
//! pedestrian data (ETH), not from the simulator's crowd, which the authors trained on.

use std::path::PathBuf;
use std::time::Instant;

use sicnav_jmid::model::predictor::DiffusionPredictor;
use sicnav_jmid::model::schedule::Sampler;
use sicnav_mpc::{Decision, MpcConfig, MpcPlanner};
use sicnav_sim::{run_episode, Action, Observation, Planner, ScenarioConfig};
use sicnav_weights::Retimed;

/// Times every planning call and counts the decisions.
struct Timed {
    inner: MpcPlanner,
    times: Vec<f64>,
    mpc: usize,
    calls: usize,
}

impl Planner for Timed {
    fn name(&self) -> &str {
        "sicnav-jmid (diffusion)"
    }
    fn reset(&mut self, first: &Observation) {
        self.inner.reset(first);
    }
    fn plan(&mut self, o: &Observation) -> Action {
        let t = Instant::now();
        let a = self.inner.plan(o);
        self.times.push(t.elapsed().as_secs_f64() * 1e3);
        self.calls += 1;
        self.mpc += usize::from(self.inner.last_report().decision == Decision::Mpc);
        a
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The planner samples every step: keep freed activation buffers (docs/jmid.md).
    sicnav_jmid::malloc::retain_freed_memory();
    let args: Vec<String> = std::env::args().collect();
    let episodes: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let weights = args.get(2).map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("weights/long/eth/jmid.safetensors")
    });
    let model = DiffusionPredictor::load(&weights, 100, Sampler::Ddim { steps: 2, eta: 1.0 }, 0)?;
    let predictor = Retimed::new(model, sicnav_jmid::DT, 8)?;
    let inner =
        MpcPlanner::with_predictor("sicnav-jmid", MpcConfig::sicnav_jmid(), Box::new(predictor))?;
    let mut planner = Timed {
        inner,
        times: Vec::new(),
        mpc: 0,
        calls: 0,
    };
    let scenario = ScenarioConfig::reference();
    let (mut successes, mut collision_steps, mut nav) = (0, 0, 0.0);
    for i in 0..episodes {
        let e = run_episode(&scenario, i, &mut planner)?;
        let m = &e.metrics;
        successes += usize::from(m.success);
        collision_steps += m.collision_steps;
        if m.success {
            nav += m.nav_time_s;
        }
        println!(
            "episode {i}: success {} steps {} collision steps {} min gap {:?}",
            m.success, m.steps, m.collision_steps, m.min_gap_m
        );
    }
    let mut t = planner.times.clone();
    t.sort_by(f64::total_cmp);
    let q = |p: f64| t[((t.len() - 1) as f64 * p).round() as usize];
    println!(
        "{successes}/{episodes} success, mean nav time {:.2} s, {collision_steps} collision steps; \
         MPC decisions {}/{}; plan time median {:.1} ms, p99 {:.1} ms (weights {})",
        nav / successes.max(1) as f64,
        planner.mpc,
        planner.calls,
        q(0.5),
        q(0.99),
        weights.display()
    );
    Ok(())
}
