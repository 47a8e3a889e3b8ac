//! Training: MID's training index grouped into scenes, the loss goes down, an interrupted
//! run resumes exactly, and the `train` / `eval` commands work end to end.

mod common;

use std::process::Command;

use sicnav_jmid::model::{DiffusionModel, ModelConfig, ModelKind};
use sicnav_jmid::split::load_part;
use sicnav_jmid::train::data::agent_count;
use sicnav_jmid::train::{training_scenes, TrainOptions, TrainScene, Trainer};
use sicnav_jmid::{Part, Protocol, SplitName};

fn tiny() -> ModelConfig {
    ModelConfig {
        history_hidden: 6,
        edge_hidden: 6,
        d_model: 16,
        heads: 2,
        ff_dim: 16,
        layers: 1,
        head_dims: vec![8],
        dropout: 0.1,
    }
}

fn options(seed: u64, epochs: usize) -> TrainOptions {
    TrainOptions {
        epochs,
        batch_agents: 24,
        max_agents: 8,
        lr: 3e-3,
        lr_end: 1e-3,
        seed,
    }
}

/// The first 120 scenes of the eth split's first training recording.
fn few_scenes() -> Vec<TrainScene> {
    let recs = load_part(
        &common::data_dir(),
        SplitName::Eth,
        Part::Train,
        &Protocol::leak_free(),
    )
    .unwrap();
    let mut s = training_scenes(&recs[..1]).unwrap();
    s.truncate(120);
    s
}

#[test]
fn training_scenes_hold_mids_training_index() {
    let recs = load_part(
        &common::data_dir(),
        SplitName::Eth,
        Part::Train,
        &Protocol::leak_free(),
    )
    .unwrap();
    let scenes = training_scenes(&recs).unwrap();
    // Spec §2.6: 37,796 training samples for eth, here grouped by frame.
    assert_eq!(agent_count(&scenes), 37_796);
}

fn weights(t: &Trainer) -> Vec<Vec<f32>> {
    t.model
        .named_vars()
        .iter()
        .map(|(_, v)| v.flatten_all().unwrap().to_vec1().unwrap())
        .collect()
}

#[test]
fn loss_decreases_and_resume_is_exact() {
    let scenes = few_scenes();
    let fresh = || {
        Trainer::new(
            DiffusionModel::new(tiny(), ModelKind::Jmid, 3).unwrap(),
            options(3, 4),
        )
        .unwrap()
    };
    // Uninterrupted: 16 batches, recording the losses.
    let mut a = fresh();
    let mut losses = Vec::new();
    a.run(&scenes, 16, |_, i| {
        losses.push(i.loss);
        Ok(true)
    })
    .unwrap();
    assert_eq!(a.progress.global, 16);
    // Interrupted after 7 batches (mid-epoch), saved, resumed into a new model.
    let mut b = fresh();
    b.run(&scenes, 7, |_, _| Ok(true)).unwrap();
    let path = std::env::temp_dir().join(format!("jmid-resume-{}.safetensors", std::process::id()));
    b.save(&path).unwrap();
    let model = DiffusionModel::new(tiny(), ModelKind::Jmid, 99).unwrap();
    let mut c = Trainer::resume(model, options(3, 4), &path).unwrap();
    assert_eq!(c.progress, b.progress);
    c.run(&scenes, 9, |_, _| Ok(true)).unwrap();
    assert_eq!(c.progress, a.progress);
    assert_eq!(weights(&a), weights(&c));
    // A checkpoint of another model kind is refused.
    let other = DiffusionModel::new(tiny(), ModelKind::Imid, 3).unwrap();
    assert!(Trainer::resume(other, options(3, 4), &path).is_err());
    // Noise MSE starts near 1 and decreases.
    assert!((0.7..1.5).contains(&losses[0]), "{losses:?}");
    let first: f64 = losses[..4].iter().sum::<f64>() / 4.0;
    let last: f64 = losses[12..].iter().sum::<f64>() / 4.0;
    assert!(last < first, "{losses:?}");
}

#[test]
fn train_then_eval_from_the_command_line() {
    let exe = env!("CARGO_BIN_EXE_sicnav-jmid");
    let dir = std::env::temp_dir().join(format!("jmid-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("tiny.toml");
    std::fs::write(
        &cfg,
        "history_hidden = 4\nedge_hidden = 4\nd_model = 8\nheads = 2\nff_dim = 8\nlayers = 1\nhead_dims = [4]\ndropout = 0.0\n",
    )
    .unwrap();
    let data = common::data_dir();
    let train = |extra: &[&str]| {
        let out = Command::new(exe)
            .args([
                "train", "--split", "zara1", "--model", "imid", "--seed", "1",
            ])
            .args([
                "--epochs",
                "1",
                "--batch-agents",
                "2048",
                "--max-agents",
                "32",
            ])
            .arg("--config")
            .arg(&cfg)
            .arg("--out")
            .arg(&dir)
            .arg("--data")
            .arg(&data)
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let first = train(&["--max-batches", "2"]);
    assert!(first.contains("stopped at epoch 0 batch 2"), "{first}");
    let log = std::fs::read_to_string(dir.join("loss.csv")).unwrap();
    assert_eq!(log.lines().count(), 3, "{log}");
    let second = train(&["--resume", "--max-batches", "1"]);
    assert!(second.contains("start at epoch 0 batch 2"), "{second}");
    // Resuming with other options is refused (the continuation would not be exact).
    let out = Command::new(exe)
        .args([
            "train", "--split", "zara1", "--model", "imid", "--seed", "2", "--resume",
        ])
        .args([
            "--epochs",
            "1",
            "--batch-agents",
            "2048",
            "--max-agents",
            "32",
        ])
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&dir)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("train.json"));
    let ckpt = dir.join("checkpoint.safetensors");
    let json = dir.join("eval.json");
    let out = Command::new(exe)
        .args([
            "eval",
            "--split",
            "eth",
            "--model",
            "imid",
            "--samples",
            "3",
        ])
        .args(["--sampler", "ddim", "--steps", "2", "--weights"])
        .arg(&ckpt)
        .arg("--out")
        .arg(&json)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["model"], "imid-ddim2");
    assert_eq!(v["metrics"]["agents"], 364);
    assert!(v["metrics"]["sade"].as_f64().unwrap().is_finite());
    // The wrong kind for these weights is an error that names the file.
    let out = Command::new(exe)
        .args(["eval", "--split", "eth", "--model", "jmid", "--weights"])
        .arg(&ckpt)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("checkpoint.safetensors"));
}
