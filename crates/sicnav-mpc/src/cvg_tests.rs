//! Tests of the SICNav-CVG transcription that need the crate's internals: exact derivatives
//! of the whole NLP at random points away from branch switches, the warm start satisfying the
//! KKT rows, and the verification.

use sicnav_ipm::{check_derivatives, Nlp, NlpCallbacks};

use crate::config::MpcConfig;
use crate::problem::MpcProblem;
use crate::test_support::{corridor_data, random_point, smooth_around, standstill_warm_start, Rng};

/// Whether every lower-level row is smooth around `z` (no branch switch within ±δ).
fn away_from_branches(p: &MpcProblem, z: &[f64]) -> bool {
    let kp = *p.kkt_params();
    p.groups().iter().all(|(group, inputs)| {
        let scratch = std::cell::RefCell::new(crate::kkt::GroupScratch::default());
        smooth_around(
            &p.group_local(inputs, z),
            group.shape.rows(),
            |zl, out| group.values(zl, &kp, out),
            |zl| {
                let mut s = scratch.borrow_mut();
                group.jacobian(zl, &kp, &mut s);
                s.jac.clone()
            },
            |zl, mu| {
                let mut s = scratch.borrow_mut();
                group.hessian(zl, &kp, mu, &mut s);
                s.hess.clone()
            },
        )
    })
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
            let p = MpcProblem::new(&config, corridor_data(horizon, &mut rng));
            let z = random_point(&p, &mut rng);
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
    let p = MpcProblem::new(&config, corridor_data(4, &mut rng));
    let l = p.layout();
    assert!(l.lower_level);
    assert_eq!(l.lambdas(), 3 + 2 + 2);
    // Robot block 2 + 8 + 2 + 3 + 2, then 3 humans × (4 + 7): p, v, λ (ξ, ξ2 and their
    // multipliers are eliminated).
    assert_eq!(p.num_vars(), 4 * (17 + 33));
    // Robot rows 8 + 2 + 3 + 2, then 3 humans × (2 + 2 + 5 + 2).
    assert_eq!(p.num_cons(), 4 * (15 + 33));
    assert_eq!(p.complementarity_pairs().len(), 4 * 3 * 7);
}

/// Along any robot trajectory, the warm start solves every lower level: its KKT rows hold.
#[test]
fn warm_start_satisfies_the_kkt_rows() {
    let config = MpcConfig::sicnav_cvg();
    let mut rng = Rng(5);
    for _ in 0..10 {
        let p = MpcProblem::new(&config, corridor_data(4, &mut rng));
        let mut z = random_point(&p, &mut rng);
        let l = p.layout();
        let violation = standstill_warm_start(&p, &mut z);
        let first = l.kkt_row(0, 0);
        for (r, &v) in violation.iter().enumerate().skip(first) {
            assert!(
                v < 1e-7,
                "row {r} (local {}): violation {v}",
                (r - first) % l.kkt_rows()
            );
        }
        let cp = p.complementarity_products(&z);
        assert!(cp < 1e-8, "complementarity {cp}");
        // Against Clarabel's independent solves (accurate to about 1e-5 m/s where lines
        // conflict, see `lower_level_ipm`).
        let check = crate::verify_lower_level(&p, &z);
        assert!(check.max_velocity_error < 1e-5, "{check:?}");
        // The eliminated relaxations read back from λ are Clarabel's ξ, ξ2 (compared as σξ,
        // in m/s, where the QP determines them).
        let kp = *p.kkt_params();
        for (g, (group, inputs)) in p.groups().iter().enumerate() {
            let (k, i) = (g / l.humans, g % l.humans);
            let qp = crate::lower_level::solve_lower_level(group, &p.group_local(inputs, &z), &kp)
                .expect("Clarabel solves the lower level");
            let (xi, xi2) = p.relaxations(&z, k, i).expect("in range");
            let sigma = config.orca.ksi_scaling;
            assert!(
                (sigma * (xi - qp.xi)).abs() < 1e-5 && (sigma * (xi2 - qp.xi2)).abs() < 1e-5,
                "stage {k} human {i}: ({xi}, {xi2}) against Clarabel's ({}, {})",
                qp.xi,
                qp.xi2
            );
        }
        assert_eq!(p.relaxations(&z, l.horizon, 0), None);
        assert_eq!(p.relaxations(&z, 0, l.humans), None);
        assert_eq!(p.relaxations(&z[1..], 0, 0), None);
    }
}

/// The line jets cached between the Jacobian and the Hessian of one point: evaluations in any
/// order at changing points, and after new data with moved walls (the same variables), equal
/// those of a fresh transcription.
#[test]
fn cached_line_jets_never_go_stale() {
    let config = MpcConfig::sicnav_cvg();
    let mut rng = Rng(77);
    let data = corridor_data(4, &mut rng);
    let mut p = MpcProblem::new(&config, data.clone());
    let (nj, nh) = (
        p.jacobian_structure().0.len(),
        p.hessian_structure().0.len(),
    );
    let lambda: Vec<f64> = (0..p.num_cons()).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let fresh = |p: &MpcProblem, z: &[f64]| {
        let q = MpcProblem::new(&config, p.data().clone());
        let (mut j, mut h) = (vec![0.0; nj], vec![0.0; nh]);
        q.jacobian_values(z, &mut j);
        q.hessian_values(z, 1.0, &lambda, &mut h);
        (j, h)
    };
    let za = random_point(&p, &mut rng);
    let zb = random_point(&p, &mut rng);
    let (mut j, mut h) = (vec![0.0; nj], vec![0.0; nh]);
    // Hessian at a, Jacobian at b, Hessian at b, Jacobian at a.
    p.hessian_values(&za, 1.0, &lambda, &mut h);
    assert_eq!(h, fresh(&p, &za).1);
    p.jacobian_values(&zb, &mut j);
    assert_eq!(j, fresh(&p, &zb).0);
    p.hessian_values(&zb, 1.0, &lambda, &mut h);
    assert_eq!(h, fresh(&p, &zb).1);
    p.jacobian_values(&za, &mut j);
    assert_eq!(j, fresh(&p, &za).0);
    // New data with the walls rotated and moved (the same variables), evaluated at the same
    // point as just before: the cache must not serve the old walls' jets.
    p.hessian_values(&za, 1.0, &lambda, &mut h);
    let (j_before, h_before) = (j.clone(), h.clone());
    let mut moved = data;
    for w in moved.walls.iter_mut() {
        w.0 = [0.5 * w.0[0] + 0.1, w.0[1] - 0.3];
        w.1 = [0.5 * w.1[0] - 0.1, w.1[1] + 0.3];
    }
    p.set_data(moved);
    p.jacobian_values(&za, &mut j);
    p.hessian_values(&za, 1.0, &lambda, &mut h);
    let (jf, hf) = fresh(&p, &za);
    assert!(j == jf && h == hf, "stale jets after set_data");
    assert!(
        j != j_before && h != h_before,
        "the moved walls must change the derivatives"
    );
}

/// The acceptance test's two measures from one row evaluation are bitwise those of the
/// separate functions, with and without the lower level, at random and warm-started points.
#[test]
fn violation_and_complementarity_are_the_separate_measures() {
    let mut rng = Rng(13);
    let mut both_positive = 0;
    for config in [MpcConfig::sicnav_cvg(), MpcConfig::reference()] {
        for _ in 0..6 {
            let p = MpcProblem::new(&config, corridor_data(4, &mut rng));
            let lower = p.layout().lower_level;
            let mut z = if lower {
                random_point(&p, &mut rng)
            } else {
                (0..p.layout().num_vars())
                    .map(|_| rng.uniform(-0.6, 0.6))
                    .collect()
            };
            for warm in [false, true] {
                if warm && lower {
                    standstill_warm_start(&p, &mut z);
                }
                let (v, c) = p.violation_and_complementarity(&z);
                assert_eq!(v.to_bits(), p.max_violation(&z).to_bits());
                assert_eq!(c.to_bits(), p.complementarity_products(&z).to_bits());
                assert!(lower || c == 0.0);
                both_positive += usize::from(v > 0.0 && c > 0.0);
            }
        }
    }
    assert!(both_positive > 0, "no point with both measures positive");
}
