//! The candle diffusion models: gradients reach every parameter, JMID is equivariant to
//! agent order (and really joint), seeds reproduce weights and samples, checkpoints
//! round-trip and reject mismatched tensors by name, bad input is a typed error.

use std::path::PathBuf;

use candle_core::{Device, Tensor};
use rand::rngs::StdRng;
use rand::SeedableRng;
use sicnav_jmid::model::checkpoint;
use sicnav_jmid::model::noise::gaussian_tensor;
use sicnav_jmid::model::predictor::scene_from_positions;
use sicnav_jmid::model::{DiffusionModel, DiffusionPredictor, ModelConfig, ModelKind, Sampler};
use sicnav_jmid::train::data::build_batch;
use sicnav_jmid::train::{TrainAgent, TrainScene};
use sicnav_jmid::{JmidError, TrajectoryPredictor, FUTURE_STEPS};

fn tiny(dropout: f64) -> ModelConfig {
    ModelConfig {
        history_hidden: 4,
        edge_hidden: 3,
        d_model: 8,
        heads: 2,
        ff_dim: 12,
        layers: 2,
        head_dims: vec![6],
        dropout,
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sicnav-jmid-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Three humans walking, with 8, 8 and 3 observed positions.
fn histories() -> Vec<Vec<[f64; 2]>> {
    let walk = |x0: f64, y0: f64, vx: f64, vy: f64, n: usize| {
        (0..n)
            .map(|k| [x0 + vx * 0.4 * k as f64, y0 + vy * 0.4 * k as f64])
            .collect::<Vec<_>>()
    };
    vec![
        walk(0.0, 0.0, 1.2, 0.1, 8),
        walk(1.5, 1.0, -1.0, 0.0, 8),
        walk(-1.0, 2.0, 0.3, -0.8, 3),
    ]
}

/// A small training scene set built from [`histories`] with straight-line futures.
fn scenes() -> Vec<TrainScene> {
    let scene = scene_from_positions(&histories(), 20).unwrap();
    let agents = scene
        .agents
        .iter()
        .map(|a| {
            let v = a.current_velocity();
            TrainAgent {
                features: sicnav_jmid::model::AgentFeatures::of(a).unwrap(),
                future: [[v[0] as f32, v[1] as f32]; FUTURE_STEPS],
            }
        })
        .collect::<Vec<_>>();
    vec![
        TrainScene {
            agents: agents.clone(),
        },
        TrainScene {
            agents: agents[..1].to_vec(),
        },
    ]
}

#[test]
fn every_parameter_gets_a_nonzero_gradient() {
    for kind in [ModelKind::Imid, ModelKind::Jmid] {
        for dropout in [0.0, 0.2] {
            let model = DiffusionModel::new(tiny(dropout), kind, 1).unwrap();
            let mut rng = StdRng::seed_from_u64(5);
            let batch = build_batch(&scenes(), &[0, 1], 8, &mut rng, &Device::Cpu).unwrap();
            let loss = model.loss(&batch, &mut rng).unwrap();
            let grads = loss.backward().unwrap();
            for (name, var) in model.named_vars() {
                let g = grads
                    .get(var.as_tensor())
                    .unwrap_or_else(|| panic!("{kind} {name}: no gradient"));
                let norm: f32 = g.sqr().unwrap().sum_all().unwrap().to_scalar().unwrap();
                assert!(
                    norm > 0.0 && norm.is_finite(),
                    "{kind} {name}: |g|² = {norm}"
                );
            }
        }
    }
}

/// Runs the denoiser on `x (1, A, 12, 2)` and `ctx (1, A, c)` (fused kernels).
fn noise(model: &DiffusionModel, x: &Tensor, ctx: &Tensor) -> Vec<f32> {
    noise_with(model, x, ctx, true)
}

fn noise_with(model: &DiffusionModel, x: &Tensor, ctx: &Tensor, fused: bool) -> Vec<f32> {
    let a = x.dim(1).unwrap();
    let beta = Tensor::full(0.02f32, (1, a, 1), &Device::Cpu).unwrap();
    model
        .predict_noise(x, &beta, ctx, None, None, fused)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1()
        .unwrap()
}

#[test]
fn jmid_is_equivariant_to_agent_order_and_joint() {
    let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, 2).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    let dev = Device::Cpu;
    let a = 4;
    let x = gaussian_tensor(&mut rng, (1, a, FUTURE_STEPS, 2), &dev).unwrap();
    let ctx = gaussian_tensor(&mut rng, (1, a, model.config.context_dim()), &dev).unwrap();
    let perm = [2u32, 0, 3, 1];
    let idx = Tensor::new(&perm, &dev).unwrap();
    let out = noise(&model, &x, &ctx);
    let out_p = noise(
        &model,
        &x.index_select(&idx, 1).unwrap(),
        &ctx.index_select(&idx, 1).unwrap(),
    );
    let per = FUTURE_STEPS * 2;
    for (j, &i) in perm.iter().enumerate() {
        let (i, j) = (i as usize, j);
        for k in 0..per {
            let (u, v) = (out[i * per + k], out_p[j * per + k]);
            assert!((u - v).abs() < 1e-5, "agent {i} entry {k}: {u} vs {v}");
        }
    }
    // Joint: changing agent 3's input changes agent 0's predicted noise (not so in iMID).
    let x2 = x
        .slice_assign(
            &[0..1, 3..4, 0..FUTURE_STEPS, 0..2],
            &Tensor::ones((1, 1, FUTURE_STEPS, 2), candle_core::DType::F32, &dev).unwrap(),
        )
        .unwrap();
    let changed = noise(&model, &x2, &ctx);
    assert!((0..per).any(|k| (changed[k] - out[k]).abs() > 1e-6));
    let imid = DiffusionModel::new(tiny(0.0), ModelKind::Imid, 2).unwrap();
    let (o1, o2) = (noise(&imid, &x, &ctx), noise(&imid, &x2, &ctx));
    assert!((0..3 * per).all(|k| (o1[k] - o2[k]).abs() < 1e-6));
}

#[test]
fn fused_sampling_kernels_match_the_differentiable_ones() {
    for kind in [ModelKind::Imid, ModelKind::Jmid] {
        let model = DiffusionModel::new(tiny(0.0), kind, 6).unwrap();
        let mut rng = StdRng::seed_from_u64(2);
        let dev = Device::Cpu;
        let x = gaussian_tensor(&mut rng, (1, 3, FUTURE_STEPS, 2), &dev).unwrap();
        let ctx = gaussian_tensor(&mut rng, (1, 3, model.config.context_dim()), &dev).unwrap();
        let (a, b) = (
            noise_with(&model, &x, &ctx, true),
            noise_with(&model, &x, &ctx, false),
        );
        assert!(
            a.iter().zip(&b).all(|(u, v)| (u - v).abs() < 1e-4),
            "{kind}"
        );
    }
}

#[test]
fn padding_is_invisible_to_jmid() {
    // A scene padded with a masked fake agent gives the same noise for the real agents.
    let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, 4).unwrap();
    let mut rng = StdRng::seed_from_u64(1);
    let dev = Device::Cpu;
    let x = gaussian_tensor(&mut rng, (1, 3, FUTURE_STEPS, 2), &dev).unwrap();
    let ctx = gaussian_tensor(&mut rng, (1, 3, model.config.context_dim()), &dev).unwrap();
    let beta = Tensor::full(0.01f32, (1, 3, 1), &dev).unwrap();
    let mask = Tensor::new(&[[1f32, 1.0, 0.0]], &dev).unwrap();
    let full = model
        .predict_noise(&x, &beta, &ctx, Some(&mask), None, false)
        .unwrap();
    let two = model
        .predict_noise(
            &x.narrow(1, 0, 2).unwrap(),
            &beta.narrow(1, 0, 2).unwrap(),
            &ctx.narrow(1, 0, 2).unwrap(),
            None,
            None,
            true,
        )
        .unwrap();
    let a: Vec<f32> = full
        .narrow(1, 0, 2)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1()
        .unwrap();
    let b: Vec<f32> = two.flatten_all().unwrap().to_vec1().unwrap();
    assert!(a.iter().zip(&b).all(|(u, v)| (u - v).abs() < 1e-5));
}

fn predict(seed_w: u64, seed_s: u64, sampler: Sampler) -> Vec<[f64; 2]> {
    let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, seed_w).unwrap();
    let mut p = DiffusionPredictor::new(model, 5, sampler, seed_s).unwrap();
    let scene = scene_from_positions(&histories(), 10).unwrap();
    let s = p.predict(&scene).unwrap();
    assert_eq!((s.n_samples(), s.n_humans()), (5, 3));
    (0..5)
        .flat_map(|k| (0..3).flat_map(move |i| (0..FUTURE_STEPS).map(move |t| (k, i, t))))
        .map(|(k, i, t)| s.position(k, i, t))
        .collect()
}

#[test]
fn a_seed_reproduces_weights_and_samples() {
    let ddim = Sampler::Ddim { steps: 2, eta: 0.0 };
    let a = predict(1, 7, ddim);
    assert_eq!(a, predict(1, 7, ddim));
    assert_ne!(a, predict(2, 7, ddim));
    assert_ne!(a, predict(1, 8, ddim));
    let eta = Sampler::Ddim { steps: 4, eta: 0.5 };
    assert_eq!(predict(3, 3, eta), predict(3, 3, eta));
    assert_eq!(predict(3, 3, Sampler::Ddpm), predict(3, 3, Sampler::Ddpm));
    let w = |seed| {
        DiffusionModel::new(tiny(0.0), ModelKind::Imid, seed)
            .unwrap()
            .named_vars()
            .iter()
            .map(|(_, v)| v.flatten_all().unwrap().to_vec1::<f32>().unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(w(11), w(11));
    assert_ne!(w(11), w(12));
}

#[test]
fn samples_start_next_to_the_current_position() {
    // Δt · |v| is bounded: the first predicted step stays within a few metres.
    let hist = histories();
    let out = predict(1, 1, Sampler::Ddim { steps: 2, eta: 0.0 });
    for k in 0..5 {
        for (i, h) in hist.iter().enumerate() {
            let p = h[h.len() - 1];
            let q = out[(k * 3 + i) * FUTURE_STEPS];
            assert!((q[0] - p[0]).hypot(q[1] - p[1]) < 5.0, "{q:?} vs {p:?}");
        }
    }
}

#[test]
fn checkpoints_round_trip_and_name_bad_tensors() {
    let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, 3).unwrap();
    let path = tmp("rt.safetensors");
    checkpoint::save(&path, &model, Default::default()).unwrap();
    let back = DiffusionModel::load(&path).unwrap();
    assert_eq!((back.kind, &back.config), (model.kind, &model.config));
    for ((n1, v1), (n2, v2)) in model.named_vars().iter().zip(back.named_vars().iter()) {
        assert_eq!(n1, n2);
        let a: Vec<f32> = v1.flatten_all().unwrap().to_vec1().unwrap();
        let b: Vec<f32> = v2.flatten_all().unwrap().to_vec1().unwrap();
        assert_eq!(a, b, "{n1}");
    }
    // Into a model with a wider history LSTM: the first mismatching tensor is named.
    let mut wide = tiny(0.0);
    wide.history_hidden = 5;
    let other = DiffusionModel::new(wide, ModelKind::Jmid, 3).unwrap();
    let tensors = checkpoint::read(&path).unwrap();
    let e = other.set_parameters(&tensors, &path).unwrap_err();
    match &e {
        JmidError::CheckpointShape { tensor, .. } => {
            assert!(
                tensor.starts_with("denoiser.") || tensor.starts_with("encoder."),
                "{e}"
            )
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("rt.safetensors"), "{e}");
    // A missing tensor.
    let mut fewer = tensors.clone();
    fewer.remove("encoder.edge.hh.weight");
    let e = model.set_parameters(&fewer, &path).unwrap_err();
    assert!(
        matches!(&e, JmidError::CheckpointTensor { tensor, .. } if tensor == "encoder.edge.hh.weight"),
        "{e}"
    );
    // A missing file and a file that is not safetensors.
    assert!(matches!(
        DiffusionModel::load(&tmp("absent.safetensors")),
        Err(JmidError::Io { .. })
    ));
    let junk = tmp("junk.safetensors");
    std::fs::write(&junk, b"not a checkpoint").unwrap();
    assert!(DiffusionModel::load(&junk).is_err());
}

#[test]
fn bad_input_is_a_typed_error() {
    assert!(matches!(
        scene_from_positions(&[], 0),
        Err(JmidError::NoAgents { .. })
    ));
    let mut h = histories();
    h[1].truncate(1);
    match scene_from_positions(&h, 5) {
        Err(JmidError::HistoryTooShort {
            what,
            needed: 2,
            got: 1,
        }) => assert_eq!(what, "human 1"),
        other => panic!("{other:?}"),
    }
    // An agent with a single observed step, fed directly to the predictor.
    let mut scene = scene_from_positions(&histories(), 5).unwrap();
    scene.agents[2].first_valid = 7;
    let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, 1).unwrap();
    let mut p = DiffusionPredictor::new(model, 2, Sampler::Ddpm, 0).unwrap();
    assert!(matches!(
        p.predict(&scene),
        Err(JmidError::HistoryTooShort {
            needed: 2,
            got: 1,
            ..
        })
    ));
    scene.agents.clear();
    assert!(matches!(p.predict(&scene), Err(JmidError::NoAgents { .. })));
    let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, 1).unwrap();
    assert!(DiffusionPredictor::new(model, 0, Sampler::Ddpm, 0).is_err());
    let mut bad = tiny(0.0);
    bad.d_model = 9;
    assert!(matches!(
        DiffusionModel::new(bad, ModelKind::Imid, 0),
        Err(JmidError::Config { .. })
    ));
}

#[test]
fn preset_parameter_counts() {
    // Spec §1.7: the parameters of MID that receive gradients, 7,082,768 (MID also holds
    // 32,896 additive-attention weights over edge types, the identity with one edge type,
    // left out here).
    let full = DiffusionModel::new(ModelConfig::preset("full").unwrap(), ModelKind::Jmid, 0);
    assert_eq!(full.unwrap().parameter_count(), 7_082_768);
    let compact = DiffusionModel::new(ModelConfig::preset("compact").unwrap(), ModelKind::Imid, 0);
    assert_eq!(compact.unwrap().parameter_count(), 28_160);
}

#[test]
fn planner_histories_give_the_scene_samples() {
    use sicnav_weights::History;
    let make = || {
        let model = DiffusionModel::new(tiny(0.0), ModelKind::Jmid, 5).unwrap();
        DiffusionPredictor::new(model, 4, Sampler::Ddim { steps: 2, eta: 0.0 }, 9).unwrap()
    };
    let h = histories();
    let hist = History::new(h.clone(), 0.4, 12.0).unwrap();
    let a = make().predict_history(&hist, false).unwrap();
    let b = make()
        .predict(&scene_from_positions(&h, 30).unwrap())
        .unwrap();
    assert_eq!(
        (a.n_samples(), a.n_humans(), a.n_steps()),
        (4, 3, FUTURE_STEPS)
    );
    for k in 0..4 {
        for i in 0..3 {
            assert_eq!(a.position(k, i, 0), b.position(k, i, 0));
        }
    }
    assert!((a.first_time() - 12.4).abs() < 1e-12);
    // The robot as an extra agent conditions the humans' joint samples.
    let robot: Vec<[f64; 2]> = (0..8).map(|k| [0.5 + 0.2 * k as f64, 0.5]).collect();
    let with_robot = History::new(h.clone(), 0.4, 12.0)
        .unwrap()
        .with_robot(robot)
        .unwrap();
    let c = make().predict_history(&with_robot, true).unwrap();
    assert_eq!(c.n_humans(), 3);
    assert_ne!(c.position(0, 0, 5), a.position(0, 0, 5));
    // The model's step is 0.4 s.
    let fast = History::new(h, 0.25, 1.0).unwrap();
    assert!(matches!(
        make().predict_history(&fast, false),
        Err(JmidError::InvalidParameter { .. })
    ));
}
