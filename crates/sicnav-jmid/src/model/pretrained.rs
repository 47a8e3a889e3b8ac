//! Weights trained in this repository (`crates/sicnav-jmid/weights/`), embedded in the
//! library so that a planner can use a trained model without locating files.
//!
//! [`model`] gives the equal-budget runs of Table I in docs/jmid.md: the compact preset
//! trained for 40 epochs on one leave-one-scene-out split's `train/` recordings under the
//! leak-free protocol (docs/jmid.md gives the exact commands, the training times and the
//! test scores). A model trained for split `s` has never seen scene `s`, so it is the one to
//! evaluate on `s`. For use outside ETH/UCY (a simulator, a robot) any of them is a
//! pedestrian prior; [`longest_jmid`] was trained three times as long, and [`long_jmid`]
//! gives the 120-epoch JMID of the splits that have one.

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

/// An [`Entry`] for `weights/<split>/<kind>.safetensors`.
macro_rules! entry {
    ($split:ident, $kind:ident, $dir:literal, $file:literal) => {
        Entry {
            split: SplitName::$split,
            kind: ModelKind::$kind,
            name: concat!("weights/", $dir, "/", $file, ".safetensors"),
            bytes: include_bytes!(concat!("../../weights/", $dir, "/", $file, ".safetensors")),
        }
    };
}

/// The equal-budget runs of docs/jmid.md's Table I: compact preset, 40 epochs, seed 0.
const ENTRIES: &[Entry] = &[
    entry!(Eth, Jmid, "eth", "jmid"),
    entry!(Hotel, Jmid, "hotel", "jmid"),
    entry!(Univ, Jmid, "univ", "jmid"),
    entry!(Zara1, Jmid, "zara1", "jmid"),
    entry!(Zara2, Jmid, "zara2", "jmid"),
    entry!(Eth, Imid, "eth", "imid"),
    entry!(Hotel, Imid, "hotel", "imid"),
    entry!(Univ, Imid, "univ", "imid"),
    entry!(Zara1, Imid, "zara1", "imid"),
    entry!(Zara2, Imid, "zara2", "imid"),
];

/// The longest-trained JMID: the eth split's compact JMID after 120 epochs
/// (`weights/long/eth`), the default model of the SICNav-Diffusion planner.
const LONG_ETH_JMID: Entry = entry!(Eth, Jmid, "long/eth", "jmid");

/// Compact JMID trained for 120 epochs (three times the Table I budget, otherwise the same
/// command; docs/jmid.md "120-epoch runs"), for the splits where such a run exists.
const LONG_ENTRIES: &[Entry] = &[
    LONG_ETH_JMID,
    entry!(Hotel, Jmid, "long/hotel", "jmid"),
    entry!(Univ, Jmid, "long/univ", "jmid"),
    entry!(Zara2, Jmid, "long/zara2", "jmid"),
];

/// The longest-trained JMID ([`LONG_ETH_JMID`]: split `eth`, 120 epochs; trained on the
/// hotel, univ, zara1 and zara2 recordings). It is the better pedestrian prior for a
/// planner; [`model`] returns the equal-budget runs.
///
/// # Errors
/// Checkpoint errors (none expected for the embedded file).
pub fn longest_jmid() -> Result<DiffusionModel, JmidError> {
    load(&LONG_ETH_JMID, ModelKind::Jmid)
}

/// The 120-epoch compact JMID trained for `split` (not on its recordings: evaluate it on
/// `split`), where one exists (see [`long_available`]).
///
/// # Errors
/// [`JmidError::NoPretrained`] for a split without a 120-epoch run; checkpoint errors.
pub fn long_jmid(split: SplitName) -> Result<DiffusionModel, JmidError> {
    load(find(LONG_ENTRIES, split, ModelKind::Jmid)?, ModelKind::Jmid)
}

/// The splits with an embedded 120-epoch JMID ([`long_jmid`]).
pub fn long_available() -> Vec<SplitName> {
    LONG_ENTRIES.iter().map(|e| e.split).collect()
}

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
    load(find(ENTRIES, split, kind)?, kind)
}

/// The entry of `split` and `kind` in `entries`.
fn find(entries: &[Entry], split: SplitName, kind: ModelKind) -> Result<&Entry, JmidError> {
    entries
        .iter()
        .find(|e| e.split == split && e.kind == kind)
        .ok_or_else(|| JmidError::NoPretrained {
            split: split.to_string(),
            kind: kind.to_string(),
        })
}

/// Loads `entry`, checking that it holds `kind`.
fn load(entry: &Entry, kind: ModelKind) -> Result<DiffusionModel, JmidError> {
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
        assert_eq!(available().len(), 10);
        assert_eq!(longest_jmid().unwrap().kind, ModelKind::Jmid);
        for (split, kind) in available() {
            let m = model(split, kind).unwrap();
            assert_eq!(m.kind, kind);
            assert!(m.parameter_count() > 0);
        }
    }

    #[test]
    fn every_split_and_kind_is_embedded_and_a_wrong_kind_is_refused() {
        for split in SplitName::ALL {
            for kind in [ModelKind::Imid, ModelKind::Jmid] {
                assert!(available().contains(&(split, kind)));
            }
        }
        assert_eq!(
            long_available(),
            vec![
                SplitName::Eth,
                SplitName::Hotel,
                SplitName::Univ,
                SplitName::Zara2
            ]
        );
        for split in long_available() {
            assert_eq!(long_jmid(split).unwrap().kind, ModelKind::Jmid);
        }
        let e = long_jmid(SplitName::Zara1).err().unwrap();
        assert!(matches!(e, JmidError::NoPretrained { .. }), "{e}");
        let e = load(&LONG_ETH_JMID, ModelKind::Imid).unwrap_err();
        assert!(e.to_string().contains("not imid"), "{e}");
        // A pair without an entry is a typed error naming it.
        let only_eth = &ENTRIES[..1];
        let e = find(only_eth, SplitName::Hotel, ModelKind::Jmid)
            .err()
            .unwrap();
        assert!(matches!(e, JmidError::NoPretrained { .. }), "{e}");
        assert!(e.to_string().contains("hotel"), "{e}");
    }
}
