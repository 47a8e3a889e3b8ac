//! The `sicnav-diffusion` planner (feature `diffusion`): SICNav-JMID with the embedded JMID
//! model, by name, in closed loop on the reference corridor.
#![cfg(feature = "diffusion")]

use std::time::Duration;

use sicnav::mpc::{Decision, MpcConfig, MpcPlanner};
use sicnav::sim::{run_episode, Action, Observation, Planner, ScenarioConfig};

/// Counts the steps the MPC itself decided.
struct Counting {
    inner: MpcPlanner,
    mpc_steps: usize,
    steps: usize,
}

impl Planner for Counting {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn reset(&mut self, first: &Observation) {
        self.inner.reset(first);
    }
    fn plan(&mut self, o: &Observation) -> Action {
        let a = self.inner.plan(o);
        self.steps += 1;
        self.mpc_steps += usize::from(self.inner.last_report().decision == Decision::Mpc);
        a
    }
}

#[test]
fn the_diffusion_planner_is_known_by_name() {
    assert!(sicnav::planner_names().contains(&"sicnav-diffusion"));
    let p = sicnav::planner_by_name("SICNav-Diffusion").unwrap();
    assert_eq!(p.name(), "sicnav-diffusion");
}

#[test]
fn the_diffusion_planner_reaches_the_goal_without_collision() {
    // The test profile samples about 20x slower than a release build: a budget of 5 s per
    // step lets the MPC, not the deadline, decide.
    let config = MpcConfig {
        time_budget: Duration::from_secs(5),
        ..MpcConfig::sicnav_jmid()
    };
    let mut planner = Counting {
        inner: sicnav::diffusion::sicnav_diffusion_with(config).unwrap(),
        mpc_steps: 0,
        steps: 0,
    };
    let scenario = ScenarioConfig::reference();
    let e = run_episode(&scenario, 0, &mut planner).unwrap();
    assert!(e.metrics.success, "{:?}", e.metrics);
    assert_eq!(e.metrics.collision_steps, 0);
    // The MPC (not the fallback chain) drives most steps.
    assert!(
        2 * planner.mpc_steps > planner.steps,
        "{} of {} steps from the MPC",
        planner.mpc_steps,
        planner.steps
    );
}
