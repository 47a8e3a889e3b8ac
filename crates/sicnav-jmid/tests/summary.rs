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
    let summary = |protocol: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_sicnav-jmid"))
            .args(["summary", "--protocol", protocol, "--samples", "2"])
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
}
