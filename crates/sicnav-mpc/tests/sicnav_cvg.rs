//! SICNav-CVG (bilevel ORCA-KKT human model): planner registration, the first step with the
//! independent lower-level verification, and closed-loop behaviour on the reference corridor.

mod common;
use common::first_observation;

use sicnav_mpc::{
    planner, verify_lower_level, Decision, MpcConfig, MpcPlanner, MpcProblem, PLANNER_NAMES,
};
use sicnav_sim::{run_episode, Planner, ScenarioConfig};

#[test]
fn sicnav_cvg_is_a_named_planner() {
    assert!(PLANNER_NAMES.contains(&"sicnav-cvg"));
    let p = planner("SICNav-CVG").expect("planner");
    assert_eq!(p.name(), "sicnav-cvg");
}

/// The first steps of a few episodes: planned by the MPC, and each human's velocity in the
/// plan is that human's own lower-level QP solution at the plan's states.
#[test]
fn first_steps_match_the_lower_level_solutions() {
    let mut config = MpcConfig::sicnav_cvg();
    config.orca.verify = true;
    // Generous budget: the test profile is slower than release.
    config.time_budget = std::time::Duration::from_millis(2000);
    let mut accepted = 0;
    for index in 0..3 {
        let obs = first_observation(index);
        let mut planner = MpcPlanner::new("sicnav-cvg", config.clone()).expect("config");
        planner.reset(&obs);
        let a = planner.plan(&obs);
        let r = planner.last_report().clone();
        assert!(a.v.abs() <= 0.95 && a.omega.abs() <= 60f64.to_radians());
        if r.decision != Decision::Mpc {
            continue;
        }
        accepted += 1;
        let check = r.verification.expect("verification");
        assert_eq!(check.failed, 0);
        assert!(
            check.max_velocity_error < 1e-3,
            "episode {index}: {check:?} {r:?}"
        );
        assert!(r.complementarity <= config.orca.acceptance_complementarity);
        assert!(r.costs[1] <= r.costs[0]);
    }
    assert!(accepted >= 2, "{accepted}/3 first steps accepted");
}

#[test]
fn verification_of_a_standstill_plan_reports_the_separation() {
    // Without the lower level only the collision checks run.
    let config = MpcConfig::reference();
    let data = sicnav_mpc::MpcData {
        initial: [0.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        goal: [0.0, 1.0],
        humans: vec![vec![[0.0, -0.7]]; config.horizon],
        human_states: vec![[0.0, -0.7, 0.0, 0.0]],
        human_goals: vec![[0.0, -0.7]],
        separation: vec![0.47],
        walls: vec![],
        samples: None,
    };
    let p = MpcProblem::new(&config, data);
    let mut z = vec![0.0; p.layout().block() * config.horizon];
    for k in 0..config.horizon {
        let s = p.layout().state_after(k);
        z[s..s + 4].copy_from_slice(&[0.0, -1.0, 1.0, 0.0]);
    }
    let check = verify_lower_level(&p, &z);
    assert!((check.max_separation_violation - 0.17).abs() < 1e-12);
}

#[test]
fn sicnav_cvg_reaches_the_goal_in_the_corridor() {
    let scenario = ScenarioConfig::reference();
    let mut config = MpcConfig::sicnav_cvg();
    config.time_budget = std::time::Duration::from_millis(200);
    let mut successes = 0;
    for seed in 0..3u64 {
        let mut planner = MpcPlanner::new("sicnav-cvg", config.clone()).expect("config");
        let episode = run_episode(&scenario, seed, &mut planner as &mut dyn Planner).expect("run");
        successes += usize::from(episode.metrics.success);
    }
    assert!(successes >= 2, "{successes}/3 episodes reached the goal");
}
