//! [`Retimed`]: runs a predictor trained at one time step (e.g. ETH/UCY's 0.4 s) for a caller
//! that works at another (the MPC's 0.25 s), by linear interpolation in time on both sides.
//!
//! The reference pipeline needs no re-timing (its models are trained at the simulator's step,
//! spec §4.1); this adapter is what lets a model trained on other data drive the planner.
//!
//! ```text
//! history:  p(t_now − j·Δt_m) = interp of the caller's positions at t_now − i·Δt,  j = 0..n_m
//! output:   ŝ(t_now + (k+1)·Δt) = interp of [p(t_now), ŝ_m(t_now + Δt_m), ŝ_m(t_now + 2Δt_m), …]
//! ```
//!
//! `n_m` is the longest model history that the caller's history covers (at least the current
//! position); a history shorter than one model step gets one position `p − Δt_m·v` in front
//! when the velocities are known (the first control steps of an episode). Velocities and the
//! robot's history are passed through (the robot's resampled like the humans'). Log-weights and
//! the weight form are the inner predictor's.

use crate::error::WeightsError;
use crate::predictor::{History, Predictor};
use crate::samples::{SampleShape, Samples, Timing};

/// A predictor whose inner model runs at `model_dt` (s), resampled for its caller.
#[derive(Clone, Debug)]
pub struct Retimed<P> {
    /// The model.
    pub inner: P,
    /// The model's time step (s).
    pub model_dt: f64,
    /// Predicted steps returned to the caller (at the caller's Δt).
    pub steps: usize,
}

impl<P> Retimed<P> {
    /// `inner` runs at `model_dt` (s); `steps` steps at the caller's Δt are returned.
    ///
    /// # Errors
    /// [`WeightsError::InvalidTimeStep`] unless `model_dt` is finite and > 0;
    /// [`WeightsError::NoSteps`] for `steps = 0`.
    pub fn new(inner: P, model_dt: f64, steps: usize) -> Result<Self, WeightsError> {
        if !(model_dt.is_finite() && model_dt > 0.0) {
            return Err(WeightsError::InvalidTimeStep { dt: model_dt });
        }
        if steps == 0 {
            return Err(WeightsError::NoSteps);
        }
        Ok(Retimed {
            inner,
            model_dt,
            steps,
        })
    }
}

/// Linear interpolation of a track sampled at `times` (increasing) at time `t` (clamped).
fn interpolate(times: &[f64], points: &[[f64; 2]], t: f64) -> [f64; 2] {
    let n = points.len();
    if n == 1 || t <= times[0] {
        return points[0];
    }
    if t >= times[n - 1] {
        return points[n - 1];
    }
    let i = times.partition_point(|&x| x <= t).clamp(1, n - 1);
    let (t0, t1) = (times[i - 1], times[i]);
    let a = (t - t0) / (t1 - t0);
    let (p, q) = (points[i - 1], points[i]);
    [p[0] + a * (q[0] - p[0]), p[1] + a * (q[1] - p[1])]
}

/// Resamples one history (oldest first, spacing `dt`, last at time 0) to spacing `model_dt`.
fn resample_history(track: &[[f64; 2]], dt: f64, model_dt: f64) -> Vec<[f64; 2]> {
    let n = track.len();
    let times: Vec<f64> = (0..n).map(|i| (i as f64 - (n - 1) as f64) * dt).collect();
    let span = (n - 1) as f64 * dt;
    // Tolerate rounding: 6 × 0.25 covers 3 × 0.4 + 0.3.
    let n_m = ((span + 1e-9) / model_dt).floor() as usize;
    (0..=n_m)
        .rev()
        .map(|j| interpolate(&times, track, -(j as f64) * model_dt))
        .collect()
}

impl<P: Predictor> Predictor for Retimed<P> {
    /// # Errors
    /// Those of the inner predictor; [`WeightsError::ShapeMismatch`] when it predicts other
    /// humans than the history's, [`WeightsError::Predictor`] when its samples are not spaced
    /// by the model step from one model step after the history's time, and
    /// [`WeightsError::StepOutOfRange`] when the model's horizon does not cover `steps` steps
    /// of the caller's Δt.
    fn predict(&mut self, history: &History) -> Result<Samples, WeightsError> {
        let (dt, md) = (history.dt(), self.model_dt);
        let humans = history
            .humans()
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let mut r = resample_history(h, dt, md);
                // Shorter than one model step: one step back at the current velocity.
                if let (1, Some(v)) = (r.len(), history.velocities()) {
                    let p = r[0];
                    r.insert(0, [p[0] - md * v[i][0], p[1] - md * v[i][1]]);
                }
                r
            })
            .collect();
        let mut resampled = History::new(humans, md, history.time())?;
        if let Some(v) = history.velocities() {
            resampled = resampled.with_velocities(v.to_vec())?;
        }
        if let Some(r) = history.robot().filter(|r| !r.is_empty()) {
            resampled = resampled.with_robot(resample_history(r, dt, md))?;
        }
        let raw = self.inner.predict(&resampled)?;
        if raw.n_humans() != history.n_humans() {
            return Err(WeightsError::ShapeMismatch {
                what: "Retimed: humans predicted by the inner model",
                expected: history.n_humans(),
                got: raw.n_humans(),
            });
        }
        let start = history.time() + md;
        if (raw.dt() - md).abs() > 1e-9 || (raw.first_time() - start).abs() > 1e-6 {
            return Err(WeightsError::Predictor {
                name: "Retimed",
                message: format!(
                    "the inner model's samples are spaced {} s from t = {} s; expected {md} s \
                     from t = {start} s",
                    raw.dt(),
                    raw.first_time()
                ),
            });
        }
        let t_m = raw.n_steps();
        let horizon = self.steps as f64 * dt;
        if horizon > t_m as f64 * md + 1e-9 {
            return Err(WeightsError::StepOutOfRange {
                step: self.steps,
                n_steps: t_m,
            });
        }
        let shape = raw.shape();
        // Model track of sample s, human h: the current position at 0, then its steps.
        let times: Vec<f64> = (0..=t_m).map(|j| j as f64 * md).collect();
        let mut positions = Vec::with_capacity(shape.samples * shape.humans * self.steps);
        let mut track = Vec::with_capacity(t_m + 1);
        for s in 0..shape.samples {
            for h in 0..shape.humans {
                track.clear();
                track.push(history.current_position(h));
                track.extend_from_slice(raw.trajectory(s, h));
                for k in 0..self.steps {
                    positions.push(interpolate(&times, &track, (k + 1) as f64 * dt));
                }
            }
        }
        Samples::new(
            SampleShape::new(shape.samples, shape.humans, self.steps),
            positions,
            raw.form(),
            Some(raw.log_weights_raw().to_vec()),
            Timing::after(history.time(), dt),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cv::ConstantVelocity;

    fn history(dt: f64, n: usize) -> History {
        // Two humans in uniform motion, observed every dt.
        let v = [[0.3, -0.8], [-1.1, 0.2]];
        let humans = (0..2)
            .map(|h| {
                (0..n)
                    .map(|i| {
                        let t = (i as f64 - (n - 1) as f64) * dt;
                        [1.0 + h as f64 + v[h][0] * t, -2.0 + v[h][1] * t]
                    })
                    .collect()
            })
            .collect();
        History::new(humans, dt, 7.0).expect("history")
    }

    /// Uniform motion: a constant-velocity model at 0.4 s, retimed to 0.25 s, predicts what
    /// the same model run at 0.25 s predicts.
    #[test]
    fn retimed_constant_velocity_equals_the_native_one() {
        let h = history(0.25, 6);
        let mut retimed = Retimed::new(ConstantVelocity::new(12), 0.4, 8).expect("ok");
        let a = retimed.predict(&h).expect("retimed");
        let b = ConstantVelocity::new(8).predict(&h).expect("native");
        assert_eq!(a.shape(), b.shape());
        assert_eq!(a.timing(), b.timing());
        for (p, q) in a.positions().iter().zip(b.positions()) {
            assert!(
                (p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12,
                "{p:?} {q:?}"
            );
        }
    }

    /// The history is resampled on the model's grid: 6 positions at 0.25 s (1.25 s) give 4
    /// at 0.4 s, ending at the current position.
    #[test]
    fn histories_are_resampled_on_the_model_grid() {
        let track: Vec<[f64; 2]> = (0..6).map(|i| [i as f64 * 0.25, 0.0]).collect();
        let r = resample_history(&track, 0.25, 0.4);
        let want = [0.05, 0.45, 0.85, 1.25];
        assert_eq!(r.len(), want.len());
        for (p, w) in r.iter().zip(want) {
            assert!((p[0] - w).abs() < 1e-12, "{r:?}");
        }
        assert_eq!(resample_history(&track[5..], 0.25, 0.4), vec![[1.25, 0.0]]);
    }

    /// A one-position history with velocities is extended one model step back.
    #[test]
    fn one_frame_histories_are_extended_with_the_velocity() {
        struct Probe(Vec<Vec<[f64; 2]>>);
        impl Predictor for Probe {
            fn predict(&mut self, h: &History) -> Result<Samples, WeightsError> {
                self.0 = h.humans().to_vec();
                ConstantVelocity::new(8).predict(h)
            }
        }
        let h = History::new(vec![vec![[1.0, 2.0]]], 0.25, 0.0)
            .and_then(|h| h.with_velocities(vec![[0.5, -1.0]]))
            .expect("history");
        let mut r = Retimed::new(Probe(Vec::new()), 0.4, 4).expect("ok");
        r.predict(&h).expect("predict");
        let seen = &r.inner.0[0];
        assert_eq!(seen.len(), 2);
        assert!((seen[0][0] - 0.8).abs() < 1e-12 && (seen[0][1] - 2.4).abs() < 1e-12);
    }

    /// An inner model that predicts other humans, or samples off the model's time grid, is
    /// reported instead of being interpolated.
    #[test]
    fn inner_output_off_the_history_is_an_error() {
        struct Off(usize, f64);
        impl Predictor for Off {
            fn predict(&mut self, h: &History) -> Result<Samples, WeightsError> {
                let humans = h.humans()[..self.0].to_vec();
                ConstantVelocity::new(12).predict(&History::new(humans, h.dt(), h.time() + self.1)?)
            }
        }
        let h = history(0.25, 6);
        let mut fewer = Retimed::new(Off(1, 0.0), 0.4, 8).expect("ok");
        assert!(matches!(
            fewer.predict(&h),
            Err(WeightsError::ShapeMismatch {
                expected: 2,
                got: 1,
                ..
            })
        ));
        let mut late = Retimed::new(Off(2, 0.4), 0.4, 8).expect("ok");
        let e = late.predict(&h).unwrap_err();
        assert!(
            matches!(
                e,
                WeightsError::Predictor {
                    name: "Retimed",
                    ..
                }
            ),
            "{e}"
        );
        let mut aligned = Retimed::new(Off(2, 0.0), 0.4, 8).expect("ok");
        assert!(aligned.predict(&h).is_ok());
    }

    /// A model horizon shorter than the requested one is an error, not an extrapolation.
    #[test]
    fn too_short_a_model_horizon_is_reported() {
        let h = history(0.25, 3);
        let mut retimed = Retimed::new(ConstantVelocity::new(4), 0.4, 8).expect("ok");
        assert!(matches!(
            retimed.predict(&h),
            Err(WeightsError::StepOutOfRange { .. })
        ));
        assert!(Retimed::new(ConstantVelocity::new(4), 0.0, 8).is_err());
        assert!(Retimed::new(ConstantVelocity::new(4), 0.4, 0).is_err());
    }
}
