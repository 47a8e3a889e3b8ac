//! `sicnav-jmid summary`: a Table-I-style Markdown table over all splits: the CV models,
//! and every trained diffusion model found as `<weights-dir>/<split>/<imid|jmid>.safetensors`
//! (trained under the leak-free protocol) or `<imid|jmid>-published.safetensors` (trained on
//! the published protocol's inputs); each protocol's table scores only the models trained
//! under it. A split without weights shows `–`, and the row then has no average. With
//! `--reuse-evals` the evaluation files committed beside the weights stand in for running
//! the evaluations again (hours with DDPM on univ).

use std::path::Path;

use sicnav_jmid::{JmidError, Part, Protocol, Sampler, SplitName};

use crate::run_eval::{score, write_json, Record};
use crate::{Common, ModelArg, ProtocolArg, SummaryArgs};

const CV_MODELS: [ModelArg; 2] = [ModelArg::Cv, ModelArg::CvNoise];
const DIFFUSION: [(ModelArg, &str); 2] = [(ModelArg::Imid, "imid"), (ModelArg::Jmid, "jmid")];

/// One table row: its label and one cell per split.
struct Row {
    label: String,
    cells: Vec<Option<Record>>,
}

/// Runs the command.
pub fn run(a: &SummaryArgs) -> Result<(), JmidError> {
    let protocols: Vec<Protocol> = match a.protocol {
        Some(p) => vec![p.into()],
        None => vec![ProtocolArg::LeakFree.into(), ProtocolArg::Published.into()],
    };
    let mut all = Vec::new();
    for protocol in &protocols {
        let mut rows = Vec::new();
        for model in CV_MODELS {
            let mut cells = Vec::new();
            for split in SplitName::ALL {
                cells.push(Some(score(split, Part::Test, model, protocol, &a.common)?));
            }
            let label = cells
                .iter()
                .flatten()
                .next()
                .map_or_else(String::new, |r| r.report.model.clone());
            rows.push(Row { label, cells });
        }
        if let Some(dir) = &a.weights_dir {
            for (model, file) in DIFFUSION {
                let mut cells = Vec::new();
                for split in SplitName::ALL {
                    let path = dir
                        .join(split.as_str())
                        .join(weights_file_name(file, protocol));
                    if !path.is_file() {
                        cells.push(None);
                        continue;
                    }
                    let c = Common {
                        weights: Some(path),
                        ..a.common.clone()
                    };
                    let cache = dir.join(split.as_str()).join(eval_file_name(
                        file,
                        protocol,
                        c.sampler(),
                        c.noise_scale,
                    ));
                    let reused = if a.reuse_evals {
                        reusable(&cache, split, protocol, &c)
                    } else {
                        None
                    };
                    let record = match reused {
                        Some(r) => r,
                        None => {
                            let r = score(split, Part::Test, model, protocol, &c)?;
                            if a.reuse_evals {
                                write_json(&cache, &r)?;
                            }
                            r
                        }
                    };
                    cells.push(Some(record));
                }
                if let Some(r) = cells.iter().flatten().next() {
                    let label = r.report.model.clone();
                    rows.push(Row { label, cells });
                }
            }
        }
        print_table(protocol, a.common.samples, &rows);
        all.extend(rows.into_iter().flat_map(|r| r.cells).flatten());
    }
    if let Some(out) = &a.out {
        write_json(out, &all)?;
    }
    Ok(())
}

/// `<model>.safetensors` for leak-free weights, `<model>-published.safetensors` for weights
/// trained on the published protocol's inputs.
fn weights_file_name(model: &str, protocol: &Protocol) -> String {
    match protocol.name() {
        "leak-free" => format!("{model}.safetensors"),
        other => format!("{model}-{other}.safetensors"),
    }
}

/// `eval_<model>[-<protocol>]_<tag>[_ns<scale>].json`, with tag `ddpm` or
/// `ddim<steps>_eta<η>` and the noise scale when it is not 1: the names of the evaluation
/// files committed beside the weights.
fn eval_file_name(model: &str, protocol: &Protocol, sampler: Sampler, noise_scale: f64) -> String {
    let stem = weights_file_name(model, protocol);
    let stem = stem.trim_end_matches(".safetensors");
    let tag = match sampler {
        Sampler::Ddpm => "ddpm".to_string(),
        Sampler::Ddim { steps, eta } => format!("ddim{steps}_eta{eta}"),
    };
    if noise_scale == 1.0 {
        format!("eval_{stem}_{tag}.json")
    } else {
        format!("eval_{stem}_{tag}_ns{noise_scale}.json")
    }
}

/// The record in `path` if it is a test-part evaluation of `split` under `protocol` with
/// the samples, seed, sampler and noise scale of `c`; `None` if the file is missing, unreadable or
/// for other settings.
fn reusable(path: &Path, split: SplitName, protocol: &Protocol, c: &Common) -> Option<Record> {
    let text = std::fs::read_to_string(path).ok()?;
    let r: Record = serde_json::from_str(&text).ok()?;
    let same = r.report.split == split
        && r.report.protocol == protocol.name()
        && r.part == Part::Test
        && r.samples == c.samples
        && r.seed == c.seed
        && r.sampler == Some(c.sampler())
        && r.noise_scale.unwrap_or(1.0) == c.noise_scale;
    same.then_some(r)
}

fn print_table(protocol: &Protocol, samples: usize, rows: &[Row]) {
    println!(
        "\nprotocol {}, best of {samples}: ADE/FDE (per agent) and SADE/SFDE (per scene), m\n",
        protocol.name()
    );
    let head: Vec<String> = SplitName::ALL.iter().map(|s| s.to_string()).collect();
    println!("| model | metric | {} | avg |", head.join(" | "));
    println!("|---|---|{}---|", "---|".repeat(head.len()));
    type Pick = fn(&Record) -> (f64, f64);
    let picks: [(&str, Pick); 2] = [
        ("ADE/FDE", |r| (r.report.metrics.ade, r.report.metrics.fde)),
        ("SADE/SFDE", |r| {
            (r.report.metrics.sade, r.report.metrics.sfde)
        }),
    ];
    for row in rows {
        for (label, pick) in picks {
            let cells: Vec<Option<(f64, f64)>> =
                row.cells.iter().map(|c| c.as_ref().map(pick)).collect();
            let present: Vec<(f64, f64)> = cells.iter().flatten().copied().collect();
            let avg = (present.len() == cells.len() && !present.is_empty()).then(|| {
                let n = present.len() as f64;
                (
                    present.iter().map(|c| c.0).sum::<f64>() / n,
                    present.iter().map(|c| c.1).sum::<f64>() / n,
                )
            });
            let text: Vec<String> = cells
                .iter()
                .chain(std::iter::once(&avg))
                .map(|c| c.map_or_else(|| "–".to_string(), |(x, y)| format!("{x:.2}/{y:.2}")))
                .collect();
            println!("| {} | {label} | {} |", row.label, text.join(" | "));
        }
    }
}
