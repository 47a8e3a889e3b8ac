//! The KDE initialisation and top-k selection of the sample models (spec §4.3), on the
//! SICNav-JMID / SICNav-iMID workload: 100 noisy constant-velocity samples (σ_v = 0.2 m/s)
//! of 3 humans over 8 steps of 0.25 s, reduced to the top 15 with the reference
//! bandwidths (joint: 0.01 → 0.1 m; individual: 0.05 m).
//!
//! Each group cycles through 20 seeded sample sets (one per call) and first prints a
//! checksum of their scores (the sum of the selected log-weights, in f64 bits), so that a
//! faster implementation can be checked to select the same samples with the same weights.
//!
//! `cargo test --benches` runs each benchmark once (criterion's test mode).
//!
//! Run: `cargo bench --bench kde_top_k`.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::rngs::StdRng;
use rand::SeedableRng;
use sicnav_weights::{
    top_k_individual, top_k_joint, ConstantVelocity, History, KdeConfig, Samples,
};
use std::hint::black_box;

/// 20 sample sets of the JMID workload (seeded).
fn sample_sets() -> Vec<Samples> {
    let history = History::new(
        vec![vec![[0.0, 0.0]], vec![[1.0, 2.0]], vec![[-1.0, 3.0]]],
        0.25,
        0.0,
    )
    .and_then(|h| h.with_velocities(vec![[0.5, 0.2], [-0.3, 0.8], [0.1, -1.0]]))
    .expect("history");
    let cv = ConstantVelocity::new(8);
    let mut rng = StdRng::seed_from_u64(3);
    (0..20)
        .map(|_| {
            cv.predict_noisy(&history, 100, 0.2, &mut rng)
                .expect("samples")
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let sets = sample_sets();
    for (name, joint) in [("joint", true), ("individual", false)] {
        let config = if joint {
            KdeConfig::joint_reference()
        } else {
            KdeConfig::individual_reference()
        };
        let select = |s: &Samples| {
            if joint {
                top_k_joint(s, 15, &config)
            } else {
                top_k_individual(s, 15, &config)
            }
            .expect("top k")
        };
        let checksum: f64 = sets
            .iter()
            .map(|s| select(s).samples.log_weights_raw().iter().sum::<f64>())
            .sum();
        println!(
            "kde_top_k/{name}: checksum {checksum:.17e} (bits {:016x})",
            checksum.to_bits()
        );
        let mut i = 0;
        c.bench_function(&format!("kde_top_k/{name}_100_to_15"), |b| {
            b.iter(|| {
                i = (i + 1) % sets.len();
                black_box(select(black_box(&sets[i])))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
