//! `sicnav-jmid summary --weights-dir`: a row for every diffusion model found, `–` where a
//! split has no weights.

mod common;

use std::process::Command;

use sicnav_jmid::model::checkpoint;
use sicnav_jmid::model::{DiffusionModel, ModelConfig, ModelKind};

#[test]
fn summary_adds_rows_for_the_weights_present() {
    let dir = std::env::temp_dir().join(format!("jmid-summary-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("eth")).unwrap();
    let cfg = ModelConfig {
        history_hidden: 4,
        edge_hidden: 4,
        d_model: 8,
        heads: 2,
        ff_dim: 8,
        layers: 1,
        head_dims: vec![4],
        dropout: 0.0,
    };
    let model = DiffusionModel::new(cfg, ModelKind::Jmid, 0).unwrap();
    checkpoint::save(
        &dir.join("eth/jmid.safetensors"),
        &model,
        Default::default(),
    )
    .unwrap();
    let summary_with = |protocol: &str, extra: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_sicnav-jmid"))
            .args(["summary", "--protocol", protocol, "--samples", "2"])
            .args(extra)
            .arg("--weights-dir")
            .arg(&dir)
            .arg("--data")
            .arg(common::data_dir())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let summary = |protocol: &str| summary_with(protocol, &[]);
    // Leak-free weights are not scored under the published protocol.
    let text = summary("published");
    assert!(!text.contains("| jmid"), "{text}");
    let text = summary("leak-free");
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("| jmid-ddim2 |"))
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    // eth has a value, the other four splits and the average do not.
    assert_eq!(rows[0].matches('–').count(), 5, "{}", rows[0]);
    assert!(!text.contains("| imid"), "{text}");
    assert!(text.contains("| cv-noise | SADE/SFDE |"), "{text}");
    // Published-protocol weights are found under their own name.
    std::fs::copy(
        dir.join("eth/jmid.safetensors"),
        dir.join("eth/jmid-published.safetensors"),
    )
    .unwrap();
    let text = summary("published");
    let rows = text.lines().filter(|l| l.starts_with("| jmid-ddim2 |"));
    assert_eq!(rows.count(), 2, "{text}");

    // --reuse-evals writes the evaluation beside the weights, then reads it back instead
    // of evaluating: a doctored value shows up, and other settings are not reused.
    let eval_file = dir.join("eth/eval_jmid_ddim2_eta0.json");
    assert!(!eval_file.exists());
    let first = summary_with("leak-free", &["--reuse-evals"]);
    let text = std::fs::read_to_string(&eval_file).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["part"], "test");
    v["metrics"]["sade"] = serde_json::json!(9.87);
    std::fs::write(&eval_file, v.to_string()).unwrap();
    let reused = summary_with("leak-free", &["--reuse-evals"]);
    let sade_row = |t: &str| {
        t.lines()
            .find(|l| l.starts_with("| jmid-ddim2 | SADE/SFDE |"))
            .unwrap()
            .to_string()
    };
    assert!(sade_row(&reused).contains("| 9.87/"), "{reused}");
    assert_eq!(sade_row(&summary("leak-free")), sade_row(&first));
    let other_seed = summary_with("leak-free", &["--reuse-evals", "--seed", "3"]);
    assert!(!sade_row(&other_seed).contains("9.87"), "{other_seed}");
}
