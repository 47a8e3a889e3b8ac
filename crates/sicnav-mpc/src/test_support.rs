//! Helpers shared by the transcription tests: a seeded generator, random points of the
//! ORCA-KKT layout, and the test that a dense block is smooth around a point.

use sicnav_ipm::{Nlp, NlpCallbacks};

use crate::problem::{MpcData, MpcProblem};
use crate::warm_start::roll_out_humans;

/// A seeded linear congruential generator (reproducible test points).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    /// Uniform in `[lo, hi)`.
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A random point: every variable in ±0.6, then unit `(sin θ, cos θ)`, human positions in
/// the corridor, velocities ≤ 1.5 m/s, ξ, ξ2, λ in (0.05, 1).
pub(crate) fn random_point(p: &MpcProblem, rng: &mut Rng) -> Vec<f64> {
    let l = p.layout();
    let mut z: Vec<f64> = (0..l.num_vars()).map(|_| rng.uniform(-0.6, 0.6)).collect();
    for k in 0..l.horizon {
        let s = l.state_after(k);
        let a: f64 = rng.uniform(0.0, std::f64::consts::TAU);
        z[s + 2] = a.sin();
        z[s + 3] = a.cos();
        for i in 0..l.humans {
            let h = l.human(k, i);
            z[h] = rng.uniform(-0.7, 0.7);
            z[h + 1] = rng.uniform(-2.5, 2.5);
            z[h + 2] = rng.uniform(-1.0, 1.0);
            z[h + 3] = rng.uniform(-1.0, 1.0);
            for v in &mut z[h + 4..h + 4 + l.lambdas()] {
                *v = rng.uniform(0.05, 1.0);
            }
        }
    }
    z
}

/// Whether a dense block of `rows` rows is smooth within ±δ along every local input at `zl`:
/// the central first difference of `values` matches `jacobian` (row-major `rows × len`) and
/// the second difference the diagonal of `hessian(μ = e_r)` (a branch switch inside the
/// interval breaks one of them).
pub(crate) fn smooth_around(
    zl: &[f64],
    rows: usize,
    values: impl Fn(&[f64], &mut [f64]),
    jacobian: impl Fn(&[f64]) -> Vec<f64>,
    hessian: impl Fn(&[f64], &[f64]) -> Vec<f64>,
) -> bool {
    let delta = 1e-4;
    let len = zl.len();
    let mut f0 = vec![0.0; rows];
    values(zl, &mut f0);
    let jac = jacobian(zl);
    let diagonals: Vec<Vec<f64>> = (0..rows)
        .map(|r| {
            let mut mu = vec![0.0; rows];
            mu[r] = 1.0;
            let h = hessian(zl, &mu);
            (0..len).map(|c| h[c * len + c]).collect()
        })
        .collect();
    for c in 0..len {
        let (mut a, mut b) = (zl.to_vec(), zl.to_vec());
        a[c] += delta;
        b[c] -= delta;
        let (mut fa, mut fb) = (vec![0.0; rows], vec![0.0; rows]);
        values(&a, &mut fa);
        values(&b, &mut fb);
        for r in 0..rows {
            let d1 = (fa[r] - fb[r]) / (2.0 * delta);
            let d2 = (fa[r] + fb[r] - 2.0 * f0[r]) / (delta * delta);
            let scale = 1.0 + jac[r * len + c].abs() + diagonals[r][c].abs();
            if (d1 - jac[r * len + c]).abs() > 1e-5 * scale
                || (d2 - diagonals[r][c]).abs() > 1e-2 * scale
            {
                return false;
            }
        }
    }
    true
}

/// Sets a consistent robot trajectory in `z` (standing still at `(0.1, −0.5)`, heading +x),
/// rolls the humans out along it with the warm start (every lower-level QP must solve) and
/// returns each row's violation of its bounds at the result.
pub(crate) fn standstill_warm_start(p: &MpcProblem, z: &mut [f64]) -> Vec<f64> {
    let l = p.layout();
    for k in 0..l.horizon {
        z[l.control(k)] = 0.0;
        z[l.control(k) + 1] = 0.0;
        let s = l.state_after(k);
        z[s..s + 8].copy_from_slice(&[0.1, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }
    assert_eq!(roll_out_humans(p, z), 0, "a lower-level QP failed");
    let mut c = vec![0.0; p.num_cons()];
    p.constraints(z, &mut c);
    let (mut lo, mut hi) = (vec![0.0; c.len()], vec![0.0; c.len()]);
    p.constraint_bounds(&mut lo, &mut hi);
    (0..c.len())
        .map(|r| (lo[r] - c[r]).max(c[r] - hi[r]))
        .collect()
}

/// An `N`-stage problem's data in the reference corridor: the robot at `(0.1, −0.5)`, three
/// humans with random states (positions in the corridor, speeds ≤ 1.6 m/s) and CVG goals, the
/// two walls, no samples.
pub(crate) fn corridor_data(n: usize, rng: &mut Rng) -> MpcData {
    let states: Vec<[f64; 4]> = (0..3)
        .map(|_| {
            [
                rng.uniform(-0.6, 0.6),
                rng.uniform(-2.0, 2.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.2, 1.2),
            ]
        })
        .collect();
    MpcData {
        initial: [0.1, -0.5, 1.0, 0.0, 0.3, 0.1, 0.0, 0.0],
        goal: [0.0, 1.0],
        humans: vec![vec![[0.0, 0.0]; 3]; n],
        human_goals: states
            .iter()
            .map(|s| [s[0] + 3.0 * s[2], s[1] + 3.0 * s[3]])
            .collect(),
        human_states: states,
        separation: vec![0.47; 3],
        walls: vec![
            ([-0.875, -3.0], [-0.875, 3.0]),
            ([0.875, -3.0], [0.875, 3.0]),
        ],
        samples: None,
    }
}
