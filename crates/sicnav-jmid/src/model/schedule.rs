//! MID's variance schedule and samplers (spec §1.3, §1.5).
//!
//! `β_t = linspace(10⁻⁴, 0.05, 100)` for t = 1..100 and β₀ = 0; `α_t = 1 − β_t`,
//! `ᾱ_t = Π_{s≤t} α_s` (ᾱ₀ = 1). Training draws t uniformly from 1..100 and noises the
//! target as `x_t = √ᾱ_t x₀ + √(1 − ᾱ_t) ε`.
//!
//! * DDPM (100 network calls):
//!   `x_{t−1} = (x_t − β_t/√(1 − ᾱ_t) ε̂)/√α_t + σ_t z`,
//!   `σ_t = √((1 − ᾱ_{t−1})/(1 − ᾱ_t) β_t)`, z = 0 at t = 1.
//! * DDIM with n steps over the times `τ_i = ⌈100 i / n⌉` (i = n..1, then 0) and η ≥ 0:
//!   `x̂₀ = (x_t − √(1 − ᾱ_t) ε̂)/√ᾱ_t`,
//!   `σ = η √((1 − ᾱ_s)/(1 − ᾱ_t)) √(1 − ᾱ_t/ᾱ_s)`,
//!   `x_s = √ᾱ_s x̂₀ + √(1 − ᾱ_s − σ²) ε̂ + σ z`; η = 0 is MID's deterministic DDIM.

use serde::{Deserialize, Serialize};

use crate::error::JmidError;

/// Number of diffusion steps T.
pub const NUM_STEPS: usize = 100;
/// β₁.
pub const BETA_1: f64 = 1e-4;
/// β_T.
pub const BETA_T: f64 = 0.05;

/// β_t, α_t and ᾱ_t for t = 0..=T (index 0 is the padding β₀ = 0, ᾱ₀ = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// β_t.
    pub beta: Vec<f64>,
    /// α_t = 1 − β_t.
    pub alpha: Vec<f64>,
    /// ᾱ_t.
    pub alpha_bar: Vec<f64>,
}

impl Default for Schedule {
    fn default() -> Self {
        Self::linear(NUM_STEPS, BETA_1, BETA_T)
    }
}

impl Schedule {
    /// The linear schedule with `steps` steps from `beta_1` to `beta_t`.
    pub fn linear(steps: usize, beta_1: f64, beta_t: f64) -> Self {
        let mut beta = vec![0.0];
        for k in 0..steps {
            let f = if steps > 1 {
                k as f64 / (steps - 1) as f64
            } else {
                0.0
            };
            beta.push(beta_1 + f * (beta_t - beta_1));
        }
        let alpha: Vec<f64> = beta.iter().map(|b| 1.0 - b).collect();
        let mut alpha_bar = Vec::with_capacity(alpha.len());
        let mut acc = 1.0;
        for a in &alpha {
            acc *= a;
            alpha_bar.push(acc);
        }
        Schedule {
            beta,
            alpha,
            alpha_bar,
        }
    }

    /// T.
    pub fn steps(&self) -> usize {
        self.beta.len() - 1
    }
}

/// A reverse-diffusion sampler.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "sampler", rename_all = "lowercase")]
pub enum Sampler {
    /// Ancestral DDPM over all T steps.
    Ddpm,
    /// DDIM over `steps` network calls with stochasticity `eta` (0 = deterministic).
    Ddim {
        /// Network calls (1..=T).
        steps: usize,
        /// η ≥ 0.
        eta: f64,
    },
}

/// One reverse update `x_s = a x_t + b ε̂ + σ z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update {
    /// Current time t (the network is called with β_t).
    pub t: usize,
    /// Next time s < t.
    pub s: usize,
    /// Coefficient of x_t.
    pub a: f64,
    /// Coefficient of ε̂.
    pub b: f64,
    /// Standard deviation of the fresh noise z (0: none drawn).
    pub sigma: f64,
}

impl Sampler {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] (steps outside 1..=T, η negative or not finite).
    pub fn validate(&self, schedule: &Schedule) -> Result<(), JmidError> {
        if let Sampler::Ddim { steps, eta } = *self {
            if steps == 0 || steps > schedule.steps() {
                return Err(JmidError::InvalidParameter {
                    name: "ddim steps",
                    value: steps as f64,
                });
            }
            if !(eta.is_finite() && eta >= 0.0) {
                return Err(JmidError::InvalidParameter {
                    name: "ddim eta",
                    value: eta,
                });
            }
        }
        Ok(())
    }

    /// Number of network calls.
    pub fn calls(&self, schedule: &Schedule) -> usize {
        match *self {
            Sampler::Ddpm => schedule.steps(),
            Sampler::Ddim { steps, .. } => steps,
        }
    }

    /// The reverse updates in order (from t = T down to 0), as coefficients.
    ///
    /// # Errors
    /// See [`Sampler::validate`].
    pub fn updates(&self, sch: &Schedule) -> Result<Vec<Update>, JmidError> {
        self.validate(sch)?;
        let big_t = sch.steps();
        let ab = &sch.alpha_bar;
        Ok(match *self {
            Sampler::Ddpm => (1..=big_t)
                .rev()
                .map(|t| {
                    let a = 1.0 / sch.alpha[t].sqrt();
                    let b = -a * sch.beta[t] / (1.0 - ab[t]).sqrt();
                    let sigma = if t > 1 {
                        ((1.0 - ab[t - 1]) / (1.0 - ab[t]) * sch.beta[t]).sqrt()
                    } else {
                        0.0
                    };
                    Update {
                        t,
                        s: t - 1,
                        a,
                        b,
                        sigma,
                    }
                })
                .collect(),
            Sampler::Ddim { steps, eta } => {
                let tau: Vec<usize> = (0..=steps).map(|i| (big_t * i).div_ceil(steps)).collect();
                (1..=steps)
                    .rev()
                    .map(|i| {
                        let (t, s) = (tau[i], tau[i - 1]);
                        let sigma = eta
                            * ((1.0 - ab[s]) / (1.0 - ab[t])).sqrt()
                            * (1.0 - ab[t] / ab[s]).max(0.0).sqrt();
                        // x_s = √ᾱ_s (x_t − √(1−ᾱ_t) ε̂)/√ᾱ_t + √(1−ᾱ_s−σ²) ε̂ + σ z
                        let r = (ab[s] / ab[t]).sqrt();
                        let dir = (1.0 - ab[s] - sigma * sigma).max(0.0).sqrt();
                        Update {
                            t,
                            s,
                            a: r,
                            b: dir - r * (1.0 - ab[t]).sqrt(),
                            sigma,
                        }
                    })
                    .collect()
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_schedule_matches_mid() {
        let s = Schedule::default();
        assert_eq!(s.steps(), 100);
        assert_eq!(s.beta[0], 0.0);
        assert!((s.beta[1] - 1e-4).abs() < 1e-15 && (s.beta[100] - 0.05).abs() < 1e-15);
        // Spec §1.3: ᾱ_100 = 0.0782, √ᾱ_T = 0.280.
        assert!(
            (s.alpha_bar[100] - 0.0782).abs() < 5e-4,
            "{}",
            s.alpha_bar[100]
        );
    }

    #[test]
    fn ddim_times_and_ddpm_length() {
        let s = Schedule::default();
        let u = Sampler::Ddim { steps: 2, eta: 0.0 }.updates(&s).unwrap();
        assert_eq!(
            u.iter().map(|u| (u.t, u.s)).collect::<Vec<_>>(),
            vec![(100, 50), (50, 0)]
        );
        assert!(u.iter().all(|u| u.sigma == 0.0));
        let u = Sampler::Ddim { steps: 3, eta: 0.0 }.updates(&s).unwrap();
        assert_eq!(u.iter().map(|u| u.t).collect::<Vec<_>>(), vec![100, 67, 34]);
        let d = Sampler::Ddpm.updates(&s).unwrap();
        assert_eq!(d.len(), 100);
        assert_eq!(d.last().map(|u| u.sigma), Some(0.0));
        assert!(Sampler::Ddim { steps: 0, eta: 0.0 }.updates(&s).is_err());
        assert!(Sampler::Ddim {
            steps: 101,
            eta: 0.0
        }
        .updates(&s)
        .is_err());
        assert!(Sampler::Ddim {
            steps: 5,
            eta: -1.0
        }
        .updates(&s)
        .is_err());
    }

    #[test]
    fn ddim_eta_one_with_all_steps_is_ddpm() {
        // With η = 1 and stride 1 the DDIM variance equals the DDPM posterior variance and
        // the coefficients coincide.
        let s = Schedule::default();
        let a = Sampler::Ddim {
            steps: 100,
            eta: 1.0,
        }
        .updates(&s)
        .unwrap();
        let b = Sampler::Ddpm.updates(&s).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.t, x.s), (y.t, y.s));
            assert!(
                (x.a - y.a).abs() < 1e-9 && (x.b - y.b).abs() < 1e-9,
                "{x:?} {y:?}"
            );
            assert!((x.sigma - y.sigma).abs() < 1e-9);
        }
    }

    #[test]
    fn exact_noise_prediction_recovers_x0() {
        // If ε̂ is the true noise, deterministic DDIM returns x₀ exactly in one step from
        // x_T = √ᾱ_T x₀ + √(1−ᾱ_T) ε.
        let s = Schedule::default();
        let (x0, eps) = (0.7, -1.3);
        let ab = s.alpha_bar[100];
        let xt = ab.sqrt() * x0 + (1.0 - ab).sqrt() * eps;
        let u = Sampler::Ddim { steps: 1, eta: 0.0 }.updates(&s).unwrap()[0];
        assert!((u.a * xt + u.b * eps - x0).abs() < 1e-12);
    }
}
