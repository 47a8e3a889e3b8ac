//! Joint sampling cost: 100 joint samples of 3 humans (one scene), DDIM with 2 and 5
//! steps, compact and full presets, random-init weights (timing does not depend on the
//! values). Run on one core: `RAYON_NUM_THREADS=1 cargo bench -p sicnav-jmid --bench
//! jmid_sample`. Each iteration is one `TrajectoryPredictor::predict` call: encoder once
//! per human, then the reverse chains (on the candle-free `PackedDenoiser`), then
//! integration to positions. The parts group times one denoiser call through candle (fused
//! and differentiable kernels) and through the packed network.
//!
//! The allocator is tuned as a sampling binary would do it
//! ([`sicnav_jmid::malloc::retain_freed_memory`]); `JMID_DEFAULT_MALLOC=1` keeps glibc's
//! defaults.

use std::time::Duration;

use candle_core::{Device, Tensor};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::rngs::StdRng;
use rand::SeedableRng;
use sicnav_jmid::model::noise::gaussian_tensor;
use sicnav_jmid::model::predictor::scene_from_positions;
use sicnav_jmid::model::{AgentFeatures, FeatureBatch};
use sicnav_jmid::model::{DiffusionModel, DiffusionPredictor, ModelConfig, ModelKind, Sampler};
use sicnav_jmid::TrajectoryPredictor;
use sicnav_jmid::FUTURE_STEPS;

fn three_humans() -> Vec<Vec<[f64; 2]>> {
    let walk = |x0: f64, y0: f64, vx: f64, vy: f64| {
        (0..8)
            .map(|k| [x0 + vx * 0.4 * k as f64, y0 + vy * 0.4 * k as f64])
            .collect::<Vec<_>>()
    };
    vec![
        walk(0.0, 0.0, 1.2, 0.1),
        walk(4.0, 1.0, -1.0, 0.0),
        walk(-1.0, 2.0, 0.3, -0.8),
    ]
}

fn bench(c: &mut Criterion) {
    if std::env::var_os("JMID_DEFAULT_MALLOC").is_none() {
        let tuned = sicnav_jmid::malloc::retain_freed_memory();
        eprintln!("allocator tuned: {tuned}");
    }
    let scene = match scene_from_positions(&three_humans(), 7) {
        Ok(s) => s,
        Err(e) => panic!("bench scene: {e}"),
    };
    for preset in ["compact", "full"] {
        let mut group = c.benchmark_group(format!("jmid_{preset}_100x3"));
        if preset == "full" {
            group.sample_size(10);
            group.measurement_time(Duration::from_secs(20));
        }
        for steps in [2, 5] {
            let cfg = ModelConfig::preset(preset).unwrap_or_else(|e| panic!("{e}"));
            let model =
                DiffusionModel::new(cfg, ModelKind::Jmid, 0).unwrap_or_else(|e| panic!("{e}"));
            let sampler = Sampler::Ddim { steps, eta: 0.0 };
            let mut p =
                DiffusionPredictor::new(model, 100, sampler, 0).unwrap_or_else(|e| panic!("{e}"));
            group.bench_function(format!("ddim{steps}"), |b| {
                b.iter(|| p.predict(&scene).unwrap_or_else(|e| panic!("{e}")))
            });
        }
        group.finish();
    }
    // Where the compact DDIM-2 time goes: one denoiser call on (100, 3, 12, 2), and the
    // encoder on 3 humans.
    let cfg = ModelConfig::preset("compact").unwrap_or_else(|e| panic!("{e}"));
    let model = DiffusionModel::new(cfg, ModelKind::Jmid, 0).unwrap_or_else(|e| panic!("{e}"));
    let feats: Vec<AgentFeatures> = scene
        .agents
        .iter()
        .map(|a| AgentFeatures::of(a).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let refs: Vec<&AgentFeatures> = feats.iter().collect();
    let batch = FeatureBatch::new(&refs, &Device::Cpu).unwrap_or_else(|e| panic!("{e}"));
    let mut group = c.benchmark_group("jmid_compact_parts");
    group.bench_function("encoder_3", |b| {
        b.iter(|| {
            model
                .context(&batch, None)
                .unwrap_or_else(|e| panic!("{e}"))
        })
    });
    let ctx = model
        .context(&batch, None)
        .and_then(|c| Ok(c.unsqueeze(0)?))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut rng = StdRng::seed_from_u64(0);
    let x = gaussian_tensor(&mut rng, (100, 3, FUTURE_STEPS, 2), &Device::Cpu)
        .unwrap_or_else(|e| panic!("{e}"));
    let beta = Tensor::full(0.02f32, (1, 3, 1), &Device::Cpu).unwrap_or_else(|e| panic!("{e}"));
    for fused in [true, false] {
        group.bench_function(format!("denoiser_call_fused_{fused}"), |b| {
            b.iter(|| {
                model
                    .predict_noise(&x, &beta, &ctx, None, None, fused)
                    .unwrap_or_else(|e| panic!("{e}"))
            })
        });
    }
    // The candle-free network that sampling runs on, same call.
    let packed = model.packed_denoiser().unwrap_or_else(|e| panic!("{e}"));
    let xv: Vec<f32> = x
        .flatten_all()
        .and_then(|t| t.to_vec1())
        .unwrap_or_else(|e| panic!("{e}"));
    let cv: Vec<f32> = ctx
        .flatten_all()
        .and_then(|t| t.to_vec1())
        .unwrap_or_else(|e| panic!("{e}"));
    let c = cv.len() / 3;
    let e: Vec<f32> = cv
        .chunks(c)
        .flat_map(|ci| {
            [0.02f32, 0.02f32.sin(), 0.02f32.cos()]
                .into_iter()
                .chain(ci.iter().copied())
        })
        .collect();
    let mut scratch = sicnav_jmid::model::packed::Scratch::default();
    group.bench_function("denoiser_call_packed", |b| {
        b.iter(|| {
            packed
                .forward(&xv, &e, 100, 3, &mut scratch)
                .unwrap_or_else(|e| panic!("{e}"))
        })
    });
    // Packing the weights, which every `sample_velocities` call does once.
    group.bench_function("pack_weights", |b| {
        b.iter(|| model.packed_denoiser().unwrap_or_else(|e| panic!("{e}")))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
