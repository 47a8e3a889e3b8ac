//! Model sizes ([`ModelConfig`]), the two presets `full` and `compact` (TOML files under
//! `presets/`, embedded at build time), and the model kind ([`ModelKind`]: iMID or JMID).

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::JmidError;

/// Sizes of the encoder and the transformer denoiser.
///
/// The context vector `c` has `history_hidden + edge_hidden` entries (MID: 128 + 128 = 256);
/// the denoiser's conditioning vector is `e = [β, sin β, cos β, c]` (size `context + 3`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Hidden size of the node-history LSTM (input 6).
    pub history_hidden: usize,
    /// Hidden size of the edge LSTM (input 12).
    pub edge_hidden: usize,
    /// Transformer width d (MID: 512).
    pub d_model: usize,
    /// Attention heads (d must be a multiple).
    pub heads: usize,
    /// Feed-forward width of each transformer layer.
    pub ff_dim: usize,
    /// Number of post-LN transformer encoder layers.
    pub layers: usize,
    /// Widths of the ConcatSquashLinear head after the transformer, before the final
    /// `→ 2` layer (MID: `[256, 128]`).
    pub head_dims: Vec<usize>,
    /// Dropout probability in training (0 disables it; sampling never drops).
    pub dropout: f64,
}

/// The embedded `presets/compact.toml`.
pub const COMPACT_TOML: &str = include_str!("../../presets/compact.toml");
/// The embedded `presets/full.toml`.
pub const FULL_TOML: &str = include_str!("../../presets/full.toml");

impl ModelConfig {
    /// Parses a TOML text and validates it.
    ///
    /// # Errors
    /// [`JmidError::Config`] (syntax, unknown or missing fields, invalid sizes).
    pub fn from_toml(text: &str, source: &str) -> Result<Self, JmidError> {
        let c: ModelConfig = toml::from_str(text).map_err(|e| JmidError::Config {
            source_name: source.to_string(),
            message: e.to_string(),
        })?;
        c.validate(source)?;
        Ok(c)
    }

    /// Reads a config file: JSON when the name ends in `.json`, TOML otherwise.
    ///
    /// # Errors
    /// [`JmidError::Io`], [`JmidError::Config`].
    pub fn from_file(path: &Path) -> Result<Self, JmidError> {
        let text = std::fs::read_to_string(path).map_err(|source| JmidError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let name = path.display().to_string();
        if path.extension().is_some_and(|e| e == "json") {
            let c: ModelConfig = serde_json::from_str(&text).map_err(|e| JmidError::Config {
                source_name: name.clone(),
                message: e.to_string(),
            })?;
            c.validate(&name)?;
            Ok(c)
        } else {
            Self::from_toml(&text, &name)
        }
    }

    /// A preset by name (`compact` or `full`).
    ///
    /// # Errors
    /// [`JmidError::Config`] for an unknown name.
    pub fn preset(name: &str) -> Result<Self, JmidError> {
        match name {
            "compact" => Self::from_toml(COMPACT_TOML, "presets/compact.toml"),
            "full" => Self::from_toml(FULL_TOML, "presets/full.toml"),
            other => Err(JmidError::Config {
                source_name: "preset".into(),
                message: format!("unknown preset {other:?} (expected compact or full)"),
            }),
        }
    }

    /// Size of the context vector `c` (history + edge encodings).
    pub fn context_dim(&self) -> usize {
        self.history_hidden + self.edge_hidden
    }

    /// Checks that every size is positive, `d_model` is a multiple of `heads` and the
    /// dropout probability lies in [0, 1).
    ///
    /// # Errors
    /// [`JmidError::Config`] naming the offending field.
    pub fn validate(&self, source: &str) -> Result<(), JmidError> {
        let bad = |message: String| {
            Err(JmidError::Config {
                source_name: source.to_string(),
                message,
            })
        };
        for (name, v) in [
            ("history_hidden", self.history_hidden),
            ("edge_hidden", self.edge_hidden),
            ("d_model", self.d_model),
            ("heads", self.heads),
            ("ff_dim", self.ff_dim),
            ("layers", self.layers),
        ] {
            if v == 0 {
                return bad(format!("{name} must be positive"));
            }
        }
        if self.head_dims.contains(&0) {
            return bad("head_dims entries must be positive".into());
        }
        if !self.d_model.is_multiple_of(self.heads) {
            return bad(format!(
                "d_model {} is not a multiple of heads {}",
                self.d_model, self.heads
            ));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return bad(format!("dropout {} outside [0, 1)", self.dropout));
        }
        Ok(())
    }
}

/// Which diffusion model: agents denoised independently (iMID = MID) or jointly (JMID).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// MID: one transformer sequence of 12 future steps per agent.
    Imid,
    /// JMID: the agents' 12-step token sequences concatenated into one sequence per scene
    /// (no positional encoding across agents, so equivariant to agent order).
    Jmid,
}

impl ModelKind {
    /// `imid` or `jmid`.
    pub fn as_str(&self) -> &'static str {
        match self {
            ModelKind::Imid => "imid",
            ModelKind::Jmid => "jmid",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ModelKind {
    type Err = JmidError;

    fn from_str(s: &str) -> Result<Self, JmidError> {
        match s {
            "imid" => Ok(ModelKind::Imid),
            "jmid" => Ok(ModelKind::Jmid),
            other => Err(JmidError::Config {
                source_name: "model".into(),
                message: format!("unknown model {other:?} (expected imid or jmid)"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse() {
        let c = ModelConfig::preset("compact").unwrap();
        assert_eq!(c.context_dim(), 64);
        let f = ModelConfig::preset("full").unwrap();
        assert_eq!((f.context_dim(), f.d_model, f.layers), (256, 512, 3));
        assert!(ModelConfig::preset("huge").is_err());
    }

    #[test]
    fn invalid_sizes_are_named() {
        let mut c = ModelConfig::preset("compact").unwrap();
        c.heads = 3;
        let e = c.validate("x").unwrap_err().to_string();
        assert!(e.contains("heads"), "{e}");
        let e = ModelConfig::from_toml("d_model = 4", "t.toml").unwrap_err();
        assert!(e.to_string().contains("t.toml"), "{e}");
    }
}
