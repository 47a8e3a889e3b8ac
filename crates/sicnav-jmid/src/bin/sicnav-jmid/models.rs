//! Building predictors from command-line names.

use sicnav_jmid::model::{DiffusionPredictor, ModelKind};
use sicnav_jmid::{cv, JmidError, TrajectoryPredictor};

use crate::{Common, ModelArg};

/// The diffusion kind of `model`, if it is one.
pub fn kind_of(model: ModelArg) -> Option<ModelKind> {
    match model {
        ModelArg::Imid => Some(ModelKind::Imid),
        ModelArg::Jmid => Some(ModelKind::Jmid),
        ModelArg::Cv | ModelArg::CvNoise => None,
    }
}

/// The predictor `model` with the shared options.
pub fn build(model: ModelArg, c: &Common) -> Result<Box<dyn TrajectoryPredictor>, JmidError> {
    if let Some(kind) = kind_of(model) {
        let path = c.weights.as_ref().ok_or_else(|| JmidError::Config {
            source_name: "--weights".into(),
            message: format!("--model {kind} needs --weights FILE"),
        })?;
        let p = DiffusionPredictor::load(path, c.samples, c.sampler(), c.seed)?
            .with_noise_scale(c.noise_scale)?;
        if p.model.kind != kind {
            return Err(JmidError::Config {
                source_name: path.display().to_string(),
                message: format!("holds a {} model, --model asks for {kind}", p.model.kind),
            });
        }
        return Ok(Box::new(p));
    }
    Ok(match model {
        ModelArg::Cv => Box::new(cv::cv()),
        _ => Box::new(cv::cv_noise(c.samples, c.velocity_std, c.seed)?),
    })
}
