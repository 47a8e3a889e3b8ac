//! Tests of the sample-based goal model (SICNav-JMID / iMID) inside the transcription: the
//! update rows against sicnav-weights' independent implementation of §1.8, exact derivatives of
//! the whole NLP, and the warm start satisfying every equality.

use sicnav_ipm::{check_derivatives, Nlp, NlpCallbacks};
use sicnav_weights::update::{
    individual_update_with_derivatives, joint_update_with_derivatives, update_samples,
};
use sicnav_weights::{SampleShape, Samples, Timing, UpdateConfig, WeightForm};

use crate::config::MpcConfig;
use crate::problem::{MpcData, MpcProblem, SampleGoals};
use crate::sample_rows::{SampleBlock, UpdateBlock};
use crate::test_support::{corridor_data, random_point, smooth_around, standstill_warm_start, Rng};

const S: usize = 15;
const H: usize = 3;
const T: usize = 8;

/// Samples spread by `spread` (m) around `centre(i, j)` with random log-weights.
fn samples(
    form: WeightForm,
    centre: impl Fn(usize, usize) -> [f64; 2],
    spread: f64,
    rng: &mut Rng,
) -> Samples {
    let mut pos = Vec::with_capacity(S * H * T);
    for _ in 0..S {
        for i in 0..H {
            for j in 0..T {
                let c = centre(i, j);
                pos.push([
                    c[0] + rng.uniform(-spread, spread),
                    c[1] + rng.uniform(-spread, spread),
                ]);
            }
        }
    }
    let sets = if form == WeightForm::Joint { 1 } else { H };
    let logw = (0..sets * S).map(|_| rng.uniform(-3.0, 0.0)).collect();
    Samples::new(
        SampleShape::new(S, H, T),
        pos,
        form,
        Some(logw),
        Timing::after(0.0, 0.25),
    )
    .expect("samples")
}

fn data(config: &MpcConfig, form: WeightForm, rng: &mut Rng) -> MpcData {
    let mut d = corridor_data(config.horizon, rng);
    let states = d.human_states.clone();
    let sg = SampleGoals {
        samples: samples(form, |i, _| [states[i][0], states[i][1]], 0.3, rng),
        update: UpdateConfig::reference(),
        near_predictions: true,
    };
    d.human_goals = sg.initial_goals();
    d.samples = Some(sg);
    d
}

/// A random point (as in the CVG tests) whose samples are then re-drawn close to its human
/// positions, so that the weight updates sit on the data branch of `max(−κd, −20)`.
fn problem_and_point(
    config: &MpcConfig,
    form: WeightForm,
    rng: &mut Rng,
) -> (MpcProblem, Vec<f64>) {
    let mut d = data(config, form, rng);
    let mut p = MpcProblem::new(config, d.clone());
    let l = p.layout();
    let mut z = random_point(&p, rng);
    for m in 1..l.horizon {
        for set in 0..l.weight_sets() {
            for q in 0..l.samples {
                z[l.log_weights(m, set) + q] = rng.uniform(-4.0, 0.0);
            }
        }
    }
    for k in 0..l.horizon {
        for i in 0..l.humans {
            z[l.near_slack(k, i)] = rng.uniform(0.0, 0.5);
        }
    }
    // Slice j is compared with the positions after stage j (variables of stage block j).
    let near = |i: usize, j: usize| {
        let h = l.human(j.min(l.horizon - 1), i);
        [z[h], z[h + 1]]
    };
    let sg = d.samples.as_mut().expect("samples");
    sg.samples = samples(form, near, 0.05, rng);
    d.human_goals = sg.initial_goals();
    p.set_data(d);
    (p, z)
}

/// Whether every sample block is smooth around `z` (no branch switch within ±δ).
fn blocks_away_from_branches(p: &MpcProblem, z: &[f64]) -> bool {
    p.sample_blocks().iter().all(|(block, inputs, _)| {
        smooth_around(
            &p.group_local(inputs, z),
            block.rows(),
            |zl, out| block.values(zl, out),
            |zl| {
                let mut j = Vec::new();
                block.jacobian(zl, &mut j);
                j
            },
            |zl, mu| {
                let mut h = Vec::new();
                block.hessian(zl, mu, &mut h);
                h
            },
        )
    })
}

#[test]
fn derivatives_of_the_sample_transcriptions_match_finite_differences() {
    for form in [WeightForm::Joint, WeightForm::Individual] {
        for horizon in [4, 8] {
            let config = MpcConfig {
                horizon,
                ..if form == WeightForm::Joint {
                    MpcConfig::sicnav_jmid()
                } else {
                    MpcConfig::sicnav_imid()
                }
            };
            let mut rng = Rng(77 + horizon as u64);
            let (mut checked, mut tries) = (0, 0);
            while checked < 3 && tries < 100 {
                tries += 1;
                let (p, z) = problem_and_point(&config, form, &mut rng);
                if !blocks_away_from_branches(&p, &z) {
                    continue;
                }
                let l = p.layout();
                assert!(l.samples == S && l.near);
                let report = check_derivatives(&p, &z, 1e-6);
                assert!(
                    report.passes(1e-5),
                    "{form:?} N = {horizon}, try {tries}: {report:?}"
                );
                checked += 1;
            }
            assert_eq!(
                checked, 3,
                "{form:?} N = {horizon}: {checked} in {tries} tries"
            );
        }
    }
}

/// The update rows against sicnav-weights: the new log-weights and goals of
/// [`UpdateBlock::apply`] and the rows' derivatives with respect to the positions and the
/// previous weights equal those of `joint_update_with_derivatives` /
/// `individual_update_with_derivatives`.
#[test]
fn update_rows_agree_with_sicnav_weights() {
    let mut rng = Rng(3);
    for form in [WeightForm::Joint, WeightForm::Individual] {
        for trial in 0..20 {
            // Some samples near the positions (data branch), some far (floored).
            let p: Vec<[f64; 2]> = (0..H)
                .map(|_| [rng.uniform(-0.5, 0.5), rng.uniform(-2.0, 2.0)])
                .collect();
            let spread = if trial % 2 == 0 { 0.05 } else { 0.3 };
            let sm = samples(form, |i, _| p[i], spread, &mut rng);
            let cfg = UpdateConfig::reference();
            let pair = sm.stage_pair(2, 3).expect("pair");
            let prev = sm.log_weights_raw().to_vec();
            let sets: Vec<Vec<usize>> = if form == WeightForm::Joint {
                vec![(0..H).collect()]
            } else {
                (0..H).map(|i| vec![i]).collect()
            };
            let reference: Vec<_> = if form == WeightForm::Joint {
                vec![joint_update_with_derivatives(&pair, &p, &prev, &cfg).expect("update")]
            } else {
                individual_update_with_derivatives(&pair, &p, &prev, &cfg).expect("update")
            };
            for (set, humans) in sets.iter().enumerate() {
                let b = UpdateBlock::new(&sm, humans, 2, cfg);
                let mut zl = vec![0.0; b.len()];
                for q in 0..S {
                    zl[b.prev(q)] = prev[set * S + q];
                }
                for (j, &h) in humans.iter().enumerate() {
                    zl[b.position(j, 0)] = p[h][0];
                    zl[b.position(j, 1)] = p[h][1];
                }
                let (logw, goals, lse) = b.apply(&zl);
                zl[b.normaliser()] = lse;
                let (out, der) = &reference[set];
                for q in 0..S {
                    assert!(
                        (logw[q] - out.log_weights[q]).abs() < 1e-10,
                        "{form:?} logw"
                    );
                    zl[b.new_weight(q)] = logw[q];
                }
                for (j, g) in goals.iter().enumerate() {
                    for c in 0..2 {
                        assert!((g[c] - out.goals[j][c]).abs() < 1e-10, "{form:?} goal");
                        zl[b.goal(j, c)] = g[c];
                    }
                }
                let mut rows = vec![0.0; b.rows()];
                b.values(&zl, &mut rows);
                assert!(rows.iter().all(|r| r.abs() < 1e-10), "{rows:?}");
                let mut jac = Vec::new();
                b.jacobian(&zl, &mut jac);
                let len = b.len();
                // The implicit derivatives of the rows' solution (logw', L, g') with respect to
                // x = (logw, p'): rows s give d logw'_s = −J_{s,x} dx − dL, the normalisation
                // row Σ_s w_s d logw'_s = 0 gives dL = −Σ_q w_q J_{q,x} dx (Σ w = 1), so
                // d logw'_s / dx = −J_{s,x} + Σ_q w_q J_{q,x}.
                let w: Vec<f64> = logw.iter().map(|l| l.exp()).collect();
                let dlogw = |s: usize, x: usize| -> f64 {
                    -jac[s * len + x] + (0..S).map(|q| w[q] * jac[q * len + x]).sum::<f64>()
                };
                let close = |want: f64, got: f64| (want - got).abs() < 1e-8 * (1.0 + want.abs());
                for s in 0..S {
                    for q in 0..S {
                        let want = der.dlogw_dprev.get(s, q);
                        assert!(close(want, dlogw(s, b.prev(q))), "dprev {want}");
                    }
                    for j in 0..humans.len() {
                        for c in 0..2 {
                            let want = der.dlogw_dp.get(s, 2 * j + c);
                            assert!(close(want, dlogw(s, b.position(j, c))), "dp {want}");
                        }
                    }
                }
                // Goals: dg/dp = −(∂row_g/∂logw')·(d logw'/dp).
                for j in 0..humans.len() {
                    for c in 0..2 {
                        let r = S + 1 + 2 * j + c;
                        for col in 0..2 * humans.len() {
                            let x = b.position(col / 2, col % 2);
                            let got: f64 = (0..S)
                                .map(|s| -jac[r * len + b.new_weight(s)] * dlogw(s, x))
                                .sum();
                            let want = der.dgoal_dp.get(2 * j + c, col);
                            assert!(close(want, got), "dgoal {want} {got}");
                        }
                    }
                }
            }
        }
    }
}

/// The warm start fills the weights and goals stage by stage: every equality of the
/// transcription holds, the lower levels use the updated goals, and the near slacks cover
/// their rows.
#[test]
fn warm_start_satisfies_every_sample_row() {
    for config in [MpcConfig::sicnav_jmid(), MpcConfig::sicnav_imid()] {
        let form = match config.goals {
            crate::GoalModel::Samples(sm) => sm.form,
            crate::GoalModel::Cvg => unreachable!("sample presets"),
        };
        let mut rng = Rng(11);
        for _ in 0..5 {
            let (p, mut z) = problem_and_point(&config, form, &mut rng);
            let l = p.layout();
            let violation = standstill_warm_start(&p, &mut z);
            // Lower-level rows to the dense interior point's accuracy, the sample rows exactly.
            let first_sample = p.sample_blocks()[0].2;
            for (r, &v) in violation.iter().enumerate().skip(l.kkt_row(0, 0)) {
                let tol = if r < first_sample { 1e-7 } else { 1e-9 };
                assert!(v < tol, "{form:?} row {r}: violation {v}");
            }
            // Against Clarabel's independent solves (accurate to about 1e-5 m/s where lines
            // conflict, see `lower_level_ipm`).
            let check = crate::verify_lower_level(&p, &z);
            assert!(check.max_velocity_error < 1e-5, "{check:?}");
            // Alignment, against sicnav-weights' own chain of updates along the rolled-out
            // positions with the slices of `Samples::stage_slices` (§4.2): update m compares the
            // positions after stage m − 1 with slice m − 1 and takes its goals from slice m.
            let sg = p.data().samples.clone().expect("samples");
            let mut prior = sg.samples.clone();
            let mut on_data_branch = 0;
            for m in 1..l.horizon {
                let (j_t, j_t1) = prior.stage_slices(m - 1, l.horizon).expect("slices");
                let pos: Vec<[f64; 2]> = (0..l.humans)
                    .map(|i| [z[l.human(m - 1, i)], z[l.human(m - 1, i) + 1]])
                    .collect();
                let (next, goals) =
                    update_samples(&prior, j_t, j_t1, &pos, &sg.update).expect("update");
                for set in 0..l.weight_sets() {
                    for q in 0..l.samples {
                        let want = next.log_weights_raw()[set * l.samples + q];
                        let got = z[l.log_weights(m, set) + q];
                        assert!((want - got).abs() < 1e-9, "m {m} set {set} q {q}");
                        on_data_branch += usize::from(want > -15.0);
                    }
                }
                for (i, g) in goals.iter().enumerate() {
                    for c in 0..2 {
                        assert!(
                            (g[c] - z[l.goal(m, i) + c]).abs() < 1e-9,
                            "goal m {m} i {i}"
                        );
                    }
                }
                prior = next;
            }
            assert!(on_data_branch > 0, "every weight on the floor");
            let blocks = p
                .sample_blocks()
                .iter()
                .filter(|(b, _, _)| matches!(b, SampleBlock::Update(_)))
                .count();
            assert_eq!(blocks, (l.horizon - 1) * l.weight_sets());
        }
    }
}

#[test]
fn sizes_of_the_sample_transcriptions() {
    let mut rng = Rng(1);
    for (config, sets) in [(MpcConfig::sicnav_jmid(), 1), (MpcConfig::sicnav_imid(), H)] {
        let form = if sets == 1 {
            WeightForm::Joint
        } else {
            WeightForm::Individual
        };
        let p = MpcProblem::new(&config, data(&config, form, &mut rng));
        let l = p.layout();
        let cvg = 4 * (17 + 33);
        let extra = 3 * (sets * (S + 1) + 2 * H) + 4 * H;
        assert_eq!(p.num_vars(), cvg + extra);
        assert_eq!(p.num_cons(), 4 * (15 + 33) + extra);
        assert_eq!(l.weight_sets(), sets);
        let (jr, jc) = p.jacobian_structure();
        assert!(jr.iter().all(|&r| r < p.num_cons()) && jc.iter().all(|&c| c < p.num_vars()));
        assert_eq!(p.complementarity_pairs().len(), 4 * 3 * 7);
    }
}
