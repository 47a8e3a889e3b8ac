//! Tests of the SICNav-CVG transcription that need the crate's internals: exact derivatives
//! of the whole NLP at random points away from branch switches, the warm start satisfying the
//! KKT rows, and the verification.

use sicnav_ipm::{check_derivatives, Nlp, NlpCallbacks};

use crate::config::MpcConfig;
use crate::problem::{MpcData, MpcProblem};
use crate::warm_start::roll_out_humans;

struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn data(n: usize, rng: &mut Rng) -> MpcData {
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

/// A random point: robot variables in ±0.6, human positions in the corridor, velocities
/// ≤ 1.5 m/s, ξ, ξ2, λ in (0, 1).
fn point(p: &MpcProblem, rng: &mut Rng) -> Vec<f64> {
    let l = p.layout();
    let mut z: Vec<f64> = (0..p.num_vars()).map(|_| rng.uniform(-0.6, 0.6)).collect();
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
            for v in &mut z[h + 4..h + 6 + l.lambdas()] {
                *v = rng.uniform(0.05, 1.0);
            }
        }
    }
    z
}

/// Whether every lower-level row is smooth within ±δ along every local input: the central
/// second difference matches the analytic diagonal Hessian and the first difference the
/// Jacobian (a branch switch inside the interval breaks one of them).
fn away_from_branches(p: &MpcProblem, z: &[f64]) -> bool {
    let delta = 1e-4;
    let kp = *p.kkt_params();
    let mut scratch = crate::kkt::GroupScratch::default();
    for (group, inputs) in p.groups() {
        let zl = p.group_local(inputs, z);
        let (nr, len) = (group.shape.rows(), group.shape.len());
        let mut f0 = vec![0.0; nr];
        group.values(&zl, &kp, &mut f0);
        group.jacobian(&zl, &kp, &mut scratch);
        let jac = scratch.jac.clone();
        for c in 0..len {
            let (mut a, mut b) = (zl.clone(), zl.clone());
            a[c] += delta;
            b[c] -= delta;
            let (mut fa, mut fb) = (vec![0.0; nr], vec![0.0; nr]);
            group.values(&a, &kp, &mut fa);
            group.values(&b, &kp, &mut fb);
            for r in 0..nr {
                let mut mu = vec![0.0; nr];
                mu[r] = 1.0;
                group.hessian(&zl, &kp, &mu, &mut scratch);
                let d1 = (fa[r] - fb[r]) / (2.0 * delta);
                let d2 = (fa[r] + fb[r] - 2.0 * f0[r]) / (delta * delta);
                let scale = 1.0 + jac[r * len + c].abs() + scratch.hess[c * len + c].abs();
                if (d1 - jac[r * len + c]).abs() > 1e-5 * scale
                    || (d2 - scratch.hess[c * len + c]).abs() > 1e-2 * scale
                {
                    return false;
                }
            }
        }
    }
    true
}

#[test]
fn derivatives_of_the_sicnav_cvg_transcription_match_finite_differences() {
    for horizon in [4, 8] {
        let config = MpcConfig {
            horizon,
            ..MpcConfig::sicnav_cvg()
        };
        let mut rng = Rng(2024 + horizon as u64);
        let mut checked = 0;
        let mut tries = 0;
        while checked < 6 && tries < 200 {
            tries += 1;
            let p = MpcProblem::new(&config, data(horizon, &mut rng));
            let z = point(&p, &mut rng);
            if !away_from_branches(&p, &z) {
                continue;
            }
            let report = check_derivatives(&p, &z, 1e-6);
            assert!(
                report.passes(1e-5),
                "N = {horizon}, try {tries}: {report:?}"
            );
            checked += 1;
        }
        assert_eq!(
            checked, 6,
            "N = {horizon}: only {checked} points in {tries} tries"
        );
    }
}

#[test]
fn sizes_of_the_sicnav_cvg_transcription() {
    let config = MpcConfig::sicnav_cvg();
    let mut rng = Rng(1);
    let p = MpcProblem::new(&config, data(4, &mut rng));
    let l = p.layout();
    assert!(l.lower_level);
    assert_eq!(l.lambdas(), 3 + 2 + 4);
    // Robot block 2 + 8 + 2 + 3 + 2, then 3 humans × (6 + 9).
    assert_eq!(p.num_vars(), 4 * (17 + 45));
    // Robot rows 8 + 2 + 3 + 2, then 3 humans × (2 + 4 + 5 + 2).
    assert_eq!(p.num_cons(), 4 * (15 + 39));
    assert_eq!(p.complementarity_pairs().len(), 4 * 3 * (7 + 2));
}

/// Along any robot trajectory, the warm start solves every lower level: its KKT rows hold.
#[test]
fn warm_start_satisfies_the_kkt_rows() {
    let config = MpcConfig::sicnav_cvg();
    let mut rng = Rng(5);
    for _ in 0..10 {
        let p = MpcProblem::new(&config, data(4, &mut rng));
        let mut z = point(&p, &mut rng);
        let l = p.layout();
        // A consistent robot trajectory: standing still at the initial state.
        for k in 0..l.horizon {
            z[l.control(k)] = 0.0;
            z[l.control(k) + 1] = 0.0;
            let s = l.state_after(k);
            z[s..s + 8].copy_from_slice(&[0.1, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        }
        assert_eq!(roll_out_humans(&p, &mut z), 0);
        let mut c = vec![0.0; p.num_cons()];
        p.constraints(&z, &mut c);
        let (mut lo, mut hi) = (vec![0.0; c.len()], vec![0.0; c.len()]);
        p.constraint_bounds(&mut lo, &mut hi);
        let first = l.kkt_row(0, 0);
        for r in first..c.len() {
            let v = (lo[r] - c[r]).max(c[r] - hi[r]);
            assert!(
                v < 1e-4,
                "row {r} (local {}): {}",
                (r - first) % l.kkt_rows(),
                c[r]
            );
        }
        let cp = p.complementarity_products(&z);
        assert!(cp < 1e-4, "complementarity {cp}");
        let check = crate::verify_lower_level(&p, &z);
        assert!(check.max_velocity_error < 1e-6, "{check:?}");
    }
}
