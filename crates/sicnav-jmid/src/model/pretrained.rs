//! Weights trained in this repository (`crates/sicnav-jmid/weights/`), embedded in the
//! library so that a planner can use a trained model without locating files.
//!
//! Each entry is the compact preset trained on one leave-one-scene-out split's `train/`
//! recordings under the leak-free protocol; docs/jmid.md gives the exact commands, the
//! training times and the test scores. A model trained for split `s` has never seen scene
//! `s`, so it is the one to evaluate on `s`. For use outside ETH/UCY (a simulator, a robot)
//! any split's model is a pedestrian prior; `eth` was trained longest (120 epochs).

use std::path::Path;

use crate::model::{DiffusionModel, ModelKind};
use crate::{JmidError, SplitName};

/// One embedded weights file.
struct Entry {
    split: SplitName,
    kind: ModelKind,
    name: &'static str,
    bytes: &'static [u8],
}

const ENTRIES: &[Entry] = &[Entry {
    split: SplitName::Eth,
    kind: ModelKind::Jmid,
    name: "weights/long/eth/jmid.safetensors",
    bytes: include_bytes!("../../weights/long/eth/jmid.safetensors"),
}];

/// The `(split, kind)` pairs with embedded weights.
pub fn available() -> Vec<(SplitName, ModelKind)> {
    ENTRIES.iter().map(|e| (e.split, e.kind)).collect()
}

/// The embedded model of `kind` trained for `split`.
///
/// # Errors
/// [`JmidError::NoPretrained`] when no such weights are embedded (see [`available`]);
/// [`JmidError::Config`] if the embedded file holds another kind; checkpoint errors.
pub fn model(split: SplitName, kind: ModelKind) -> Result<DiffusionModel, JmidError> {
    let entry = ENTRIES
        .iter()
        .find(|e| e.split == split && e.kind == kind)
        .ok_or_else(|| JmidError::NoPretrained {
            split: split.to_string(),
            kind: kind.to_string(),
        })?;
    let model = DiffusionModel::from_safetensors_bytes(entry.bytes, Path::new(entry.name))?;
    if model.kind != kind {
        return Err(JmidError::Config {
            source_name: entry.name.to_string(),
            message: format!("holds {} weights, not {kind}", model.kind),
        });
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_embedded_model_loads_as_its_kind() {
        assert!(!available().is_empty());
        for (split, kind) in available() {
            let m = model(split, kind).unwrap();
            assert_eq!(m.kind, kind);
            assert!(m.parameter_count() > 0);
        }
    }

    #[test]
    fn a_missing_entry_is_a_typed_error() {
        let missing = SplitName::ALL
            .iter()
            .flat_map(|&s| [(s, ModelKind::Imid), (s, ModelKind::Jmid)])
            .find(|p| !available().contains(p));
        if let Some((split, kind)) = missing {
            let e = model(split, kind).unwrap_err();
            assert!(e.to_string().contains("no embedded"), "{e}");
        }
    }
}
