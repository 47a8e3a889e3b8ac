//! # sicnav
//!
//! A Rust reimplementation of **SICNav-Diffusion** (S. Samavi et al., "SICNav-Diffusion: Safe and
//! Interactive Crowd Navigation with Diffusion Trajectory Predictions", IEEE Robotics and
//! Automation Letters, 2025) and of the CrowdSimPlus corridor scenario it is evaluated in.
//!
//! The controller has two parts:
//!
//! * a **diffusion model** (JMID, a joint motion-indeterminacy-diffusion predictor) samples the
//!   humans' *joint* future trajectories from their recent history;
//! * a **bilevel MPC** plans the robot's unicycle controls. Its lower level holds one ORCA
//!   problem per human, so the predicted human motion is refined by how each human would react
//!   to the planned robot motion (the samples supply the humans' goals); the upper level
//!   minimises tracking and effort costs subject to collision-avoidance constraints.
//!
//! This package is the facade: it re-exports the workspace crates under short names and ships
//! the `sicnav` command-line tool with a first runnable scenario.
//!
//! ## Crate map
//!
//! | crate | re-export | content |
//! |---|---|---|
//! | `sicnav-dynamics` | [`dynamics`] | unicycle robot ("rotate then translate", exact arc), limits, emergency brake, single-integrator humans, Jacobians |
//! | `sicnav-orca` | [`orca`] | RVO2-exact ORCA (half-planes, k-d trees, LPs, [`orca::Simulator`]), generic over `f32`/`f64`, with derivatives for the MPC |
//! | `sicnav-ipm` | [`ipm`] | sparse primal-dual interior-point NLP solver with complementarity constraints (MPCC) |
//! | `sicnav-weights` | [`weights`] | joint prediction samples, KDE initialisation, the weight update, CV / CVG predictors |
//! | `sicnav-mpc` | [`mpc`] | the bilevel MPC: cost, constraints, lower-level ORCA KKT rows, warm start, fallback, planners |
//! | `sicnav-jmid` | `jmid` (feature `diffusion`) | the JMID / iMID diffusion predictors in candle, ETH/UCY data, training and metrics |
//! | `sicnav-sim` | [`sim`] | the CrowdSimPlus replica (spawning, per-human RVO2 policy, wall clipping, events, metrics) |
//!
//! With feature `diffusion`, [`planner_by_name`] also knows `sicnav-diffusion`: SICNav-JMID
//! with samples from the embedded trained JMID model (module `diffusion`).
//!
//! ## Modules of this package
//!
//! * [`corridor`]: one episode of the RA-L corridor ("hallway") scenario of [`sim`], with a
//!   built-in human placement or a seed, driven by a built-in planner (`sicnav corridor`).
//! * [`svg`], [`episode_svg`], [`gif_anim`], [`boxplot`]: pictures of trajectories, episodes
//!   and campaign metrics.
//!
//! ```
//! use sicnav::corridor::{run_corridor, CorridorConfig};
//! let (scenario, episode) = run_corridor(&CorridorConfig::default())?;
//! assert!(episode.metrics.success);
//! let picture = sicnav::episode_svg::episode_svg(&scenario, &episode);
//! assert!(picture.starts_with("<svg"));
//! # Ok::<(), sicnav::sim::SimError>(())
//! ```
//!
//! ## Conventions
//! SI units throughout (m, s, rad, m/s, rad/s); world coordinates with x to the right and y up;
//! headings counter-clockwise from the x axis. Section numbers (§2.1 …) refer to the reference
//! specification `sicnav-controller.md` of this project.
#![warn(missing_docs)]

pub use sicnav_dynamics as dynamics;
pub use sicnav_orca as orca;

/// The interior-point NLP solver.
pub use sicnav_ipm as ipm;
/// The JMID / iMID diffusion predictors.
#[cfg(feature = "diffusion")]
pub use sicnav_jmid as jmid;
/// The SICNav MPC planners.
pub use sicnav_mpc as mpc;
pub use sicnav_sim as sim;
/// Prediction samples and their weights.
pub use sicnav_weights as weights;

#[cfg(feature = "diffusion")]
pub mod diffusion;

/// Every planner name [`planner_by_name`] knows.
pub fn planner_names() -> Vec<&'static str> {
    let names = sicnav_sim::planners::BUILTIN_NAMES
        .iter()
        .chain(sicnav_mpc::PLANNER_NAMES)
        .copied();
    #[cfg(feature = "diffusion")]
    let names = names.chain([diffusion::SICNAV_DIFFUSION]);
    names.collect()
}

/// A planner by name: the MPC planners of [`sicnav_mpc`] (`mpc-cvmm`, `sicnav-cvg`, ...),
/// the simulator's built-in ones (`orca`, `dwa`, `straight`/`cv`, `idle`) and, with feature
/// `diffusion`, `sicnav-diffusion`; case-insensitively.
///
/// # Errors
/// [`sicnav_sim::SimError::UnknownPlanner`] listing every known name;
/// [`sicnav_sim::SimError::Planner`] if a known planner cannot be built.
pub fn planner_by_name(name: &str) -> Result<Box<dyn sicnav_sim::Planner>, sicnav_sim::SimError> {
    #[cfg(feature = "diffusion")]
    if name
        .trim()
        .eq_ignore_ascii_case(diffusion::SICNAV_DIFFUSION)
    {
        return diffusion::sicnav_diffusion()
            .map(|p| Box::new(p) as Box<dyn sicnav_sim::Planner>)
            .map_err(|e| sicnav_sim::SimError::Planner {
                name: diffusion::SICNAV_DIFFUSION.to_string(),
                message: e.to_string(),
            });
    }
    if let Some(p) = sicnav_mpc::planner(name) {
        return Ok(p);
    }
    sicnav_sim::planners::builtin(name).map_err(|_| {
        sicnav_sim::SimError::UnknownPlanner(
            name.to_string(),
            format!("{}, cv", planner_names().join(", ")),
        )
    })
}

pub mod boxplot;
pub mod corridor;
pub mod episode_svg;
pub mod gif_anim;
pub mod svg;
pub mod trajectory;
