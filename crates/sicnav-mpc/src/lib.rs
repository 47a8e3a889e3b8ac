//! # sicnav-mpc
//!
//! The SICNav model-predictive controller (sicnav-controller spec §1) transcribed as a sparse
//! nonlinear program for [`sicnav_ipm`], and run as a [`sicnav_sim::Planner`].
//!
//! This part provides the upper level: the unicycle robot in sin/cos form with
//! rotate-then-translate dynamics (§1.3), the point-stabilisation cost (§1.6), the slacked
//! robot–human separation, wall clearance and speed-change rows and the hard input bounds
//! (§1.7), with exact first and second derivatives ([`MpcProblem`]); and the planner with its
//! warm start, acceptance test, time budget and fallback chain (§1.9–§1.10, [`MpcPlanner`]).
//! Two human models: constant velocity, the MPC-CVMM baseline (§1.13, `"mpc-cvmm"`), and the
//! bilevel SICNav model, one ORCA QP per human per stage through its KKT conditions with
//! complementarity pairs for the solver (§1.4, §1.5) and CVG goals (§1.8, `"sicnav-cvg"`;
//! `"sicnav-np"` with the T-RO code's human-model assumption, `"sicnav-tro"` with its human
//! model and its cost, §1.12), or goals from weighted
//! prediction samples re-weighted inside the horizon (§1.8, eqs. 5–6: `"sicnav-jmid"`,
//! `"sicnav-imid"`, samples from any [`sicnav_weights::Predictor`]).
//! [`verify_lower_level`] re-solves the lower-level QPs of a solution independently.

#![warn(missing_docs)]

mod config;
#[cfg(test)]
mod cvg_tests;
mod error;
mod human_lines;
mod kkt;
mod lower_level;
mod lower_level_ipm;
mod planner;
mod problem;
mod rows;
mod sample_rows;
#[cfg(test)]
mod sample_tests;
mod single_level_start;
mod static_line;
#[cfg(test)]
mod test_support;
mod verify;
mod warm_start;

pub use config::{
    ColdStart, GoalModel, HumanModel, MpcConfig, OrcaModel, SampleModel, SolverOptions, Weights,
};
pub use error::MpcError;
pub use planner::{Decision, MpcPlanner, StepReport};
pub use problem::{Layout, MpcData, MpcProblem, SampleGoals};
pub use verify::{verify_lower_level, LowerLevelCheck};

/// Planner names provided by this crate.
pub const PLANNER_NAMES: &[&str] = &[
    "mpc-cvmm",
    "sicnav-cvg",
    "sicnav-np",
    "sicnav-tro",
    "sicnav-jmid",
    "sicnav-imid",
];

/// A planner of this crate by name (`"mpc-cvmm"`, `"sicnav-cvg"`, `"sicnav-np"`, `"sicnav-tro"`,
/// `"sicnav-jmid"`, `"sicnav-imid"`), with the reference configuration. The sample-based planners use the
/// built-in noisy constant-velocity predictor; plug a learned one with
/// [`MpcPlanner::with_predictor`].
pub fn planner(name: &str) -> Option<Box<dyn sicnav_sim::Planner>> {
    match name.trim().to_ascii_lowercase().as_str() {
        "mpc-cvmm" => Some(Box::new(MpcPlanner::mpc_cvmm())),
        "sicnav-cvg" => Some(Box::new(MpcPlanner::sicnav_cvg())),
        "sicnav-np" => Some(Box::new(MpcPlanner::sicnav_np())),
        "sicnav-tro" => Some(Box::new(MpcPlanner::sicnav_tro())),
        "sicnav-jmid" => Some(Box::new(MpcPlanner::sicnav_jmid())),
        "sicnav-imid" => Some(Box::new(MpcPlanner::sicnav_imid())),
        _ => None,
    }
}
