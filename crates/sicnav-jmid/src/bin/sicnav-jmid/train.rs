//! `sicnav-jmid train`: trains iMID or JMID on `<split>/train/` with a progress bar, a loss
//! log (`OUT/loss.csv`), periodic checkpoints (`OUT/checkpoint.safetensors`: weights, Adam
//! state, position) and final weights (`OUT/weights.safetensors`, parameters only).
//! `--resume` continues from the checkpoint exactly (same seed streams).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sicnav_jmid::model::checkpoint;
use sicnav_jmid::model::{DiffusionModel, ModelConfig};
use sicnav_jmid::split::load_part;
use sicnav_jmid::train::{training_scenes, TrainOptions, Trainer};
use sicnav_jmid::{JmidError, Part, Protocol};

use crate::{models, ModelArg, ProtocolArg, SplitArg};

/// Options of `train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Split whose `train/` folder is used.
    #[arg(long)]
    split: SplitArg,
    /// `imid` or `jmid`.
    #[arg(long)]
    model: ModelArg,
    /// Size preset (`compact` or `full`), unless `--config` is given.
    #[arg(long, default_value = "compact")]
    preset: String,
    /// A model config file (TOML, or JSON by extension) instead of the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run seed: weights, scene order, augmentation, noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Epochs.
    #[arg(long, default_value_t = 10)]
    epochs: usize,
    /// Agents per batch (whole scenes are added until reached).
    #[arg(long, default_value_t = 256)]
    batch_agents: usize,
    /// At most this many agents per training scene.
    #[arg(long, default_value_t = 16)]
    max_agents: usize,
    /// Initial learning rate.
    #[arg(long, default_value_t = 1e-3)]
    lr: f64,
    /// Final learning rate (exponential decay; default: constant).
    #[arg(long)]
    lr_end: Option<f64>,
    /// Write a checkpoint every this many batches (and at every epoch end).
    #[arg(long, default_value_t = 50)]
    checkpoint_every: usize,
    /// Stop after this many batches in this invocation (resume later).
    #[arg(long)]
    max_batches: Option<usize>,
    /// Continue from `OUT/checkpoint.safetensors`.
    #[arg(long)]
    resume: bool,
    /// Data protocol of the training inputs.
    #[arg(long, default_value = "leak-free")]
    protocol: ProtocolArg,
    /// The eth_ucy data folder.
    #[arg(long, default_value = "../shared/data/eth_ucy")]
    data: PathBuf,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> JmidError + '_ {
    move |source| JmidError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes the run's options to `path`, or, when resuming, checks that they equal the
/// stored ones (an exact continuation needs the same epochs, batches, rates and seed).
fn check_options(path: &Path, options: &TrainOptions, resume: bool) -> Result<(), JmidError> {
    if resume && path.is_file() {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        let stored: TrainOptions = serde_json::from_str(&text).map_err(|e| JmidError::Config {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })?;
        if &stored != options {
            return Err(JmidError::Config {
                source_name: path.display().to_string(),
                message: format!("the run was started with {stored:?}, --resume got {options:?}"),
            });
        }
        return Ok(());
    }
    let text = serde_json::to_string_pretty(options).map_err(|e| JmidError::Config {
        source_name: path.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(io(path))
}

/// Runs the command.
pub fn run(a: &TrainArgs) -> Result<(), JmidError> {
    let kind = models::kind_of(a.model).ok_or_else(|| JmidError::Config {
        source_name: "--model".into(),
        message: "train needs --model imid or jmid".into(),
    })?;
    let config = match &a.config {
        Some(p) => ModelConfig::from_file(p)?,
        None => ModelConfig::preset(&a.preset)?,
    };
    let options = TrainOptions {
        epochs: a.epochs,
        batch_agents: a.batch_agents,
        max_agents: a.max_agents,
        lr: a.lr,
        lr_end: a.lr_end.unwrap_or(a.lr),
        seed: a.seed,
    };
    std::fs::create_dir_all(&a.out).map_err(io(&a.out))?;
    check_options(&a.out.join("train.json"), &options, a.resume)?;
    let protocol = Protocol::from(a.protocol);
    let recs = load_part(&a.data, a.split.into(), Part::Train, &protocol)?;
    let scenes = training_scenes(&recs)?;
    let ckpt = a.out.join("checkpoint.safetensors");
    let model = DiffusionModel::new(config, kind, a.seed)?;
    let mut trainer = if a.resume && ckpt.is_file() {
        Trainer::resume(model, options, &ckpt)?
    } else {
        Trainer::new(model, options)?
    };
    let per_epoch = trainer.epoch_batches(&scenes, 0).len();
    eprintln!(
        "{kind} on {:?} ({} scenes, {} agents, {} batches/epoch), {} parameters, start at epoch {} batch {}",
        a.split,
        scenes.len(),
        sicnav_jmid::train::data::agent_count(&scenes),
        per_epoch,
        trainer.model.parameter_count(),
        trainer.progress.epoch,
        trainer.progress.batch
    );
    let log_path = a.out.join("loss.csv");
    let new_log = !log_path.is_file();
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .map_err(io(&log_path))?;
    if new_log {
        writeln!(log, "batch,epoch,loss,lr,seconds").map_err(io(&log_path))?;
    }
    let total = (per_epoch * a.epochs) as u64;
    let pb = ProgressBar::new(total);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} batches {elapsed} (eta {eta})")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_position(trainer.progress.global as u64);
    let start = Instant::now();
    let every = a.checkpoint_every.max(1);
    let mut smooth = None::<f64>;
    trainer.run(&scenes, a.max_batches.unwrap_or(usize::MAX), |t, info| {
        let s = smooth.map_or(info.loss, |m| 0.98 * m + 0.02 * info.loss);
        smooth = Some(s);
        pb.set_position(info.progress.global as u64);
        pb.set_message(format!("epoch {} loss {s:.4}", info.progress.epoch));
        writeln!(
            log,
            "{},{},{:.6},{:.3e},{:.1}",
            info.progress.global,
            info.progress.epoch,
            info.loss,
            info.lr,
            start.elapsed().as_secs_f64()
        )
        .map_err(io(&log_path))?;
        if info.progress.global.is_multiple_of(every) || info.progress.batch == 0 {
            t.save(&ckpt)?;
        }
        Ok(true)
    })?;
    trainer.save(&ckpt)?;
    pb.finish_and_clear();
    if trainer.finished() {
        let weights = a.out.join("weights.safetensors");
        checkpoint::save(&weights, &trainer.model, Default::default())?;
        eprintln!("done: {}", weights.display());
    } else {
        eprintln!(
            "stopped at epoch {} batch {} (resume with --resume)",
            trainer.progress.epoch, trainer.progress.batch
        );
    }
    eprintln!("{:.1} s in this run", start.elapsed().as_secs_f64());
    Ok(())
}
