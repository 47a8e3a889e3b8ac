//! `sicnav-jmid eval`.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sicnav_jmid::{evaluate, part_scenes, JmidError, Part, Protocol, SplitName, SplitReport};

use crate::{models, progress, Common, EvalArgs, ModelArg};

/// A report with the sampling settings that produced it.
#[derive(Serialize, Deserialize)]
pub struct Record {
    /// Split, model, protocol and metrics.
    #[serde(flatten)]
    pub report: SplitReport,
    /// Samples K requested.
    pub samples: usize,
    /// Evaluated folder (`test`, or `val` for model selection).
    pub part: Part,
    /// Seed of the sampling model.
    pub seed: u64,
    /// σ_v (m/s) of cv-noise (absent for deterministic models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_std: Option<f64>,
    /// Sampler of a diffusion model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampler: Option<sicnav_jmid::Sampler>,
    /// Scale of a diffusion model's Gaussian draws, when not 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_scale: Option<f64>,
    /// Weights file of a diffusion model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<std::path::PathBuf>,
    /// Wall-clock seconds of the evaluation.
    pub seconds: f64,
}

/// Scores `model` on `part` of `split` with a progress bar.
pub fn score(
    split: SplitName,
    part: Part,
    model: ModelArg,
    protocol: &Protocol,
    c: &Common,
) -> Result<Record, JmidError> {
    let start = std::time::Instant::now();
    let scenes = part_scenes(&c.data, split, part, protocol)?;
    let mut predictor = models::build(model, c)?;
    let name = predictor.name();
    let pb = progress::bar(scenes.len(), format!("{split} {name} {}", protocol.name()));
    let metrics = evaluate(predictor.as_mut(), &scenes, || pb.inc(1))?;
    pb.finish_and_clear();
    Ok(Record {
        report: SplitReport {
            split,
            model: name,
            protocol: protocol.name().to_string(),
            metrics,
        },
        samples: c.samples,
        part,
        seed: c.seed,
        velocity_std: (model == ModelArg::CvNoise).then_some(c.velocity_std),
        sampler: models::kind_of(model).map(|_| c.sampler()),
        noise_scale: models::kind_of(model).and((c.noise_scale != 1.0).then_some(c.noise_scale)),
        weights: models::kind_of(model).and(c.weights.clone()),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Writes `value` as pretty JSON to `path`.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), JmidError> {
    let io = |source| JmidError::Io {
        path: path.to_path_buf(),
        source,
    };
    let text = serde_json::to_string_pretty(value).map_err(|e| io(std::io::Error::other(e)))?;
    std::fs::write(path, text + "\n").map_err(io)
}

/// Runs the command.
pub fn run(a: &EvalArgs) -> Result<(), JmidError> {
    let protocol = Protocol::from(a.protocol);
    let part = if a.val { Part::Val } else { Part::Test };
    let r = score(a.split.into(), part, a.model, &protocol, &a.common)?;
    let m = &r.report.metrics;
    println!(
        "split {} ({}) model {} protocol {} samples {}: {} agents, {} scenes",
        r.report.split,
        part.as_str(),
        r.report.model,
        r.report.protocol,
        r.samples,
        m.agents,
        m.scenes
    );
    println!(
        "ade {:.4}  fde {:.4}  sade {:.4}  sfde {:.4}",
        m.ade, m.fde, m.sade, m.sfde
    );
    if let Some(out) = &a.out {
        write_json(out, &r)?;
    }
    Ok(())
}
