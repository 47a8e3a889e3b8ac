//! The planners (MPC-CVMM, SICNav-CVG at N = 4 and 8, SICNav-T-RO, SICNav-JMID, SICNav-iMID)
//! on adversarial observations (property tests): whatever the crowd looks like
//! (no humans, humans on top of the robot or of each other, a human inside a wall, degenerate
//! walls, extreme speeds and headings, a goal at the robot, non-finite histories), every call
//! returns a finite action inside the robot's speed and turn-rate bounds, and never panics.

mod common;

use common::first_observation;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use sicnav_mpc::{MpcConfig, MpcPlanner};
use sicnav_sim::{Observation, Planner, Vec2, Wall};

/// One way of breaking the observation of the reference corridor's first step.
#[derive(Debug, Clone)]
enum Damage {
    /// Keep only the first `k` humans (0: an empty crowd).
    Crowd(usize),
    /// Move human `i` onto the robot, offset by `(dx, dy)` (m).
    OnRobot(usize, f64, f64),
    /// Move human `i` onto human `j`.
    OnHuman(usize, usize),
    /// Move human `i` onto the first wall's midpoint.
    InWall(usize),
    /// Replace the walls by zero-length ones at the robot.
    PointWalls,
    /// Human `i` moving at this velocity (m/s).
    Fast(usize, f64, f64),
    /// The robot at this speed (m/s) and turn rate (rad/s), both possibly beyond its limits.
    RobotMotion(f64, f64),
    /// The robot's heading (rad), possibly many turns.
    Heading(f64),
    /// The goal at the robot's position.
    GoalAtRobot,
    /// The robot and goal shifted far from the corridor (m).
    FarAway(f64),
    /// Human `i`'s history emptied, or with a non-finite entry.
    History(usize, bool),
    /// Every radius zero.
    ZeroRadii,
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0usize..4).prop_map(Damage::Crowd),
        (0usize..3, -0.3..0.3f64, -0.3..0.3f64).prop_map(|(i, x, y)| Damage::OnRobot(i, x, y)),
        (0usize..3, 0usize..3).prop_map(|(i, j)| Damage::OnHuman(i, j)),
        (0usize..3).prop_map(Damage::InWall),
        Just(Damage::PointWalls),
        (0usize..3, -50.0..50.0f64, -50.0..50.0f64).prop_map(|(i, x, y)| Damage::Fast(i, x, y)),
        (-5.0..5.0f64, -10.0..10.0f64).prop_map(|(v, w)| Damage::RobotMotion(v, w)),
        (-1e4..1e4f64).prop_map(Damage::Heading),
        Just(Damage::GoalAtRobot),
        (1e3..1e5f64).prop_map(Damage::FarAway),
        (0usize..3, any::<bool>()).prop_map(|(i, nan)| Damage::History(i, nan)),
        Just(Damage::ZeroRadii),
    ]
}

fn apply(o: &mut Observation, d: &Damage) {
    let n = o.humans.len();
    match *d {
        Damage::Crowd(k) => o.humans.truncate(k),
        Damage::OnRobot(i, dx, dy) if i < n => {
            o.humans[i].position = o.robot.position + Vec2::new(dx, dy);
        }
        Damage::OnHuman(i, j) if i < n && j < n => {
            o.humans[i].position = o.humans[j].position;
        }
        Damage::InWall(i) if i < n && !o.walls.is_empty() => {
            let w = o.walls[0];
            o.humans[i].position = (w.a + w.b) * 0.5;
        }
        Damage::PointWalls => {
            let p = o.robot.position;
            o.walls = vec![Wall { a: p, b: p }; 2];
        }
        Damage::Fast(i, vx, vy) if i < n => o.humans[i].velocity = Vec2::new(vx, vy),
        Damage::RobotMotion(v, w) => {
            o.robot.speed = v;
            o.robot.omega = w;
        }
        Damage::Heading(h) => o.robot.heading = h,
        Damage::GoalAtRobot => o.goal = o.robot.position,
        Damage::FarAway(s) => {
            o.robot.position += Vec2::new(s, -s);
            o.goal += Vec2::new(s, -s);
        }
        Damage::History(i, nan) if i < n => {
            if nan {
                if let Some(p) = o.humans[i].history.first_mut() {
                    *p = Vec2::new(f64::NAN, f64::INFINITY);
                }
            } else {
                o.humans[i].history.clear();
            }
        }
        Damage::ZeroRadii => {
            o.robot.radius = 0.0;
            o.humans.iter_mut().for_each(|h| h.radius = 0.0);
        }
        _ => {}
    }
}

/// Plans two steps of the damaged observation (the second warm-started from the first) and
/// checks each action against the configuration's bounds.
fn check(config: MpcConfig, damages: &[Damage], episode: u64) -> Result<(), TestCaseError> {
    let (v_bounds, omega_bounds) = (config.v_bounds, config.omega_bounds);
    let mut planner = MpcPlanner::new("robust", config).expect("preset");
    let mut o = first_observation(episode);
    for d in damages {
        apply(&mut o, d);
    }
    planner.reset(&o);
    for step in 0..2 {
        let a = planner.plan(&o);
        prop_assert!(
            a.v.is_finite() && a.omega.is_finite(),
            "step {step}: {a:?} ({:?})",
            planner.last_report().decision
        );
        prop_assert!(
            a.v >= v_bounds[0] - 1e-9 && a.v <= v_bounds[1] + 1e-9,
            "v {}",
            a.v
        );
        prop_assert!(
            a.omega >= omega_bounds[0] - 1e-9 && a.omega <= omega_bounds[1] + 1e-9,
            "omega {}",
            a.omega
        );
        o.time += o.time_step;
    }
    Ok(())
}

/// A lower iteration cap keeps each case short.
fn fast(mut c: MpcConfig) -> MpcConfig {
    c.max_iterations = 30;
    c
}

/// One property test per planner: 24 damaged observations of the first steps of episodes
/// 0–2, each planned for two steps.
macro_rules! survives {
    ($($name:ident: $config:expr;)*) => {
        proptest! {
            // A fixed seed keeps CI deterministic (200–300 cases per planner with random seeds
            // passed locally).
            #![proptest_config(ProptestConfig {
                cases: 24,
                rng_seed: RngSeed::Fixed(0x51C_0AB5),
                failure_persistence: None,
                ..ProptestConfig::default()
            })]
            $(
                #[test]
                fn $name(
                    damages in proptest::collection::vec(damage(), 1..4),
                    episode in 0u64..3,
                ) {
                    check(fast($config), &damages, episode)?;
                }
            )*
        }
    };
}

survives! {
    mpc_cvmm_survives_damaged_observations: MpcConfig::reference();
    sicnav_cvg_survives_damaged_observations: MpcConfig::sicnav_cvg();
    sicnav_cvg_at_n8_survives_damaged_observations: MpcConfig {
        horizon: 8,
        ..MpcConfig::sicnav_cvg()
    };
    sicnav_tro_survives_damaged_observations: MpcConfig::sicnav_tro();
    sicnav_jmid_survives_damaged_observations: MpcConfig::sicnav_jmid();
    sicnav_imid_survives_damaged_observations: MpcConfig::sicnav_imid();
}
