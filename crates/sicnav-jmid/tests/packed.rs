//! The candle-free sampling network ([`PackedDenoiser`]) against candle's differentiable
//! forward pass, and the sampler built on it against the reverse chain written with
//! candle's `predict_noise` (same seed, same draws).

use candle_core::{Device, Tensor};
use rand::rngs::StdRng;
use rand::SeedableRng;
use sicnav_jmid::model::noise::{gaussian, gaussian_tensor};
use sicnav_jmid::model::packed::Scratch;
use sicnav_jmid::model::{DiffusionModel, ModelConfig, ModelKind, Sampler};
use sicnav_jmid::{JmidError, FUTURE_STEPS};

fn configs() -> Vec<(&'static str, ModelConfig)> {
    let two_layers = ModelConfig {
        history_hidden: 4,
        edge_hidden: 3,
        d_model: 8,
        heads: 2,
        ff_dim: 12,
        layers: 2,
        head_dims: vec![6, 5],
        dropout: 0.0,
    };
    let no_head = ModelConfig {
        heads: 4,
        head_dims: vec![],
        layers: 1,
        ..two_layers.clone()
    };
    vec![
        ("two layers", two_layers),
        ("no hidden head", no_head),
        ("compact", ModelConfig::preset("compact").unwrap()),
    ]
}

/// The largest |a − b| / (1 + |b|).
fn max_rel(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (1.0 + y.abs()))
        .fold(0.0, f32::max)
}

#[test]
fn packed_denoiser_matches_candle() {
    let dev = Device::Cpu;
    for (name, cfg) in configs() {
        for kind in [ModelKind::Imid, ModelKind::Jmid] {
            for (samples, agents) in [(1, 1), (5, 3), (2, 4)] {
                let model = DiffusionModel::new(cfg.clone(), kind, 3).unwrap();
                let mut rng = StdRng::seed_from_u64(11);
                let c = model.config.context_dim();
                let x =
                    gaussian_tensor(&mut rng, (samples, agents, FUTURE_STEPS, 2), &dev).unwrap();
                let ctx = gaussian_tensor(&mut rng, (1, agents, c), &dev).unwrap();
                let beta_value = 0.037f32;
                let beta = Tensor::full(beta_value, (1, agents, 1), &dev).unwrap();
                let want: Vec<f32> = model
                    .predict_noise(&x, &beta, &ctx, None, None, false)
                    .unwrap()
                    .flatten_all()
                    .unwrap()
                    .to_vec1()
                    .unwrap();
                let spread = want.iter().fold(0f32, |m, v| m.max(v.abs()));
                assert!(spread > 1e-2, "{name} {kind}: a degenerate output {spread}");
                let ctx_rows: Vec<f32> = ctx.flatten_all().unwrap().to_vec1().unwrap();
                let mut e = Vec::new();
                for ci in ctx_rows.chunks(c) {
                    e.extend([beta_value, beta_value.sin(), beta_value.cos()]);
                    e.extend_from_slice(ci);
                }
                let xv: Vec<f32> = x.flatten_all().unwrap().to_vec1().unwrap();
                let packed = model.packed_denoiser().unwrap();
                let mut scratch = Scratch::default();
                let got = packed
                    .forward(&xv, &e, samples, agents, &mut scratch)
                    .unwrap();
                let err = max_rel(&got, &want);
                assert!(err < 2e-5, "{name} {kind} {samples}x{agents}: {err}");
                // The scratch reused at another size gives the same numbers.
                let again = packed
                    .forward(&xv, &e, samples, agents, &mut scratch)
                    .unwrap();
                assert_eq!(again, got);
            }
        }
    }
}

#[test]
fn packed_denoiser_refuses_wrong_sizes() {
    let model = DiffusionModel::new(configs()[0].1.clone(), ModelKind::Jmid, 0).unwrap();
    let packed = model.packed_denoiser().unwrap();
    let width = packed.conditioning_dim();
    let mut s = Scratch::default();
    let x = vec![0f32; 2 * FUTURE_STEPS * 2];
    let e = vec![0f32; 2 * width];
    assert!(packed.forward(&x, &e, 1, 2, &mut s).is_ok());
    for (xl, el) in [(x.len() - 1, e.len()), (x.len(), e.len() + 1)] {
        match packed.forward(&x[..xl.min(x.len())], &vec![0.0; el], 1, 2, &mut s) {
            Err(JmidError::InputShape { .. }) => {}
            other => panic!("expected InputShape, got {other:?}"),
        }
    }
}

/// The reverse chain as written with candle before the packed path (spec §1.5).
fn candle_chain(
    model: &DiffusionModel,
    ctx: &Tensor,
    samples: usize,
    sampler: Sampler,
    rng: &mut StdRng,
) -> Vec<f32> {
    let dev = Device::Cpu;
    let a = ctx.dim(0).unwrap();
    let ctx = ctx.unsqueeze(0).unwrap();
    let x0 = gaussian(rng, samples * a * FUTURE_STEPS * 2);
    let mut x = Tensor::from_vec(x0, (samples, a, FUTURE_STEPS, 2), &dev).unwrap();
    for u in sampler.updates(&model.schedule).unwrap() {
        let beta = Tensor::full(model.schedule.beta[u.t] as f32, (1, a, 1), &dev).unwrap();
        let eps = model
            .predict_noise(&x, &beta, &ctx, None, None, false)
            .unwrap();
        let mut next = ((&x * u.a).unwrap() + (eps * u.b).unwrap()).unwrap();
        if u.sigma > 0.0 {
            let z = gaussian_tensor(rng, x.shape(), &dev).unwrap();
            next = (next + (z * u.sigma).unwrap()).unwrap();
        }
        x = next;
    }
    x.flatten_all().unwrap().to_vec1().unwrap()
}

#[test]
fn packed_sampling_follows_the_candle_chain() {
    let dev = Device::Cpu;
    let cfg = configs()[0].1.clone();
    for kind in [ModelKind::Imid, ModelKind::Jmid] {
        let model = DiffusionModel::new(cfg.clone(), kind, 4).unwrap();
        let ctx = gaussian_tensor(
            &mut StdRng::seed_from_u64(2),
            (3, model.config.context_dim()),
            &dev,
        )
        .unwrap();
        for sampler in [
            Sampler::Ddim { steps: 2, eta: 0.0 },
            Sampler::Ddim { steps: 5, eta: 1.0 },
            Sampler::Ddpm,
        ] {
            let want = candle_chain(&model, &ctx, 7, sampler, &mut StdRng::seed_from_u64(8));
            let got: Vec<f32> = model
                .sample_velocities(&ctx, 7, sampler, &mut StdRng::seed_from_u64(8))
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1()
                .unwrap();
            let err = max_rel(&got, &want);
            assert!(err < 1e-4, "{kind} {sampler:?}: {err}");
        }
    }
}

#[test]
fn noise_scale_one_is_the_plain_sampler_and_small_scales_gather_the_samples() {
    let dev = Device::Cpu;
    let model = DiffusionModel::new(configs()[0].1.clone(), ModelKind::Jmid, 4).unwrap();
    let ctx = gaussian_tensor(
        &mut StdRng::seed_from_u64(2),
        (2, model.config.context_dim()),
        &dev,
    )
    .unwrap();
    let sampler = Sampler::Ddim { steps: 2, eta: 1.0 };
    let run = |scale: f64| -> Vec<f32> {
        model
            .sample_velocities_scaled(&ctx, 50, sampler, scale, &mut StdRng::seed_from_u64(8))
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap()
    };
    let plain: Vec<f32> = model
        .sample_velocities(&ctx, 50, sampler, &mut StdRng::seed_from_u64(8))
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1()
        .unwrap();
    assert_eq!(run(1.0), plain);
    // Spread of each entry over the 50 samples, averaged over the entries.
    let spread = |v: &[f32]| {
        let per = v.len() / 50;
        (0..per)
            .map(|j| {
                let xs: Vec<f32> = (0..50).map(|k| v[k * per + j]).collect();
                let m = xs.iter().sum::<f32>() / 50.0;
                (xs.iter().map(|x| (x - m).powi(2)).sum::<f32>() / 50.0).sqrt()
            })
            .sum::<f32>()
            / per as f32
    };
    let (wide, narrow) = (spread(&plain), spread(&run(0.1)));
    assert!(narrow < 0.2 * wide, "{narrow} vs {wide}");
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        match model.sample_velocities_scaled(&ctx, 5, sampler, bad, &mut StdRng::seed_from_u64(0)) {
            Err(JmidError::InvalidParameter {
                name: "noise_scale",
                ..
            }) => {}
            other => panic!("scale {bad}: {other:?}"),
        }
    }
}

#[test]
fn contexts_of_another_width_are_refused() {
    let model = DiffusionModel::new(configs()[0].1.clone(), ModelKind::Jmid, 0).unwrap();
    let c = model.config.context_dim();
    for width in [0, c - 1, c + 1] {
        let ctx = Tensor::zeros((2, width), candle_core::DType::F32, &Device::Cpu).unwrap();
        let sampler = Sampler::Ddim { steps: 2, eta: 0.0 };
        match model.sample_velocities(&ctx, 3, sampler, &mut StdRng::seed_from_u64(0)) {
            Err(JmidError::InputShape { expected, got, .. }) => {
                assert_eq!((expected, got), (c, width));
            }
            other => panic!("width {width}: {other:?}"),
        }
    }
}
