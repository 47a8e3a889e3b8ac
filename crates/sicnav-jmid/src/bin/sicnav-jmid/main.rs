//! `sicnav-jmid`: evaluate trajectory predictors on the ETH/UCY leave-one-scene-out splits.
//!
//! ```text
//! sicnav-jmid eval --split eth --model cv-noise --samples 20 [--protocol published] [--out r.json]
//! sicnav-jmid summary [--protocol leak-free|published] [--out table.json] [--weights-dir DIR]
//! sicnav-jmid train --split eth --model jmid --preset compact --seed 0 --out DIR [--resume]
//! sicnav-jmid eval --split eth --model jmid --sampler ddim --steps 2 --weights FILE --out r.json
//! ```

mod models;
mod progress;
mod run_eval;
mod summary;
mod train;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use sicnav_jmid::{Protocol, SplitName};

/// Evaluate trajectory predictors on ETH/UCY (leave one scene out).
#[derive(Parser, Debug)]
#[command(name = "sicnav-jmid", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Score one model on one split's test scene: ade, fde, sade, sfde (m).
    Eval(EvalArgs),
    /// A Table-I-style table of the CV models (and trained diffusion models found under
    /// `--weights-dir`) over all five splits.
    Summary(SummaryArgs),
    /// Train iMID or JMID on a split's `train/` recordings.
    Train(train::TrainArgs),
}

/// Options shared by every command.
#[derive(Args, Debug, Clone)]
struct Common {
    /// The eth_ucy data folder (`<split>/{train,val,test}/*.txt`).
    #[arg(long, default_value = "../shared/data/eth_ucy")]
    data: PathBuf,
    /// Number of samples K for best-of-K metrics.
    #[arg(long, default_value_t = 20)]
    samples: usize,
    /// Seed of sampling models.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Velocity noise σ_v (m/s) of cv-noise.
    #[arg(long, default_value_t = sicnav_jmid::cv::DEFAULT_VELOCITY_STD)]
    velocity_std: f64,
    /// Reverse sampler of the diffusion models.
    #[arg(long, default_value = "ddim")]
    sampler: SamplerArg,
    /// DDIM steps (network calls).
    #[arg(long, default_value_t = 2)]
    steps: usize,
    /// DDIM η (0 = deterministic).
    #[arg(long, default_value_t = 0.0)]
    eta: f64,
    /// Scale of the diffusion models' Gaussian draws (1 = the model's distribution; below
    /// 1 gathers the samples towards its modes).
    #[arg(long, default_value_t = 1.0)]
    noise_scale: f64,
    /// Weights (safetensors) of the diffusion model (`--model imid|jmid`).
    #[arg(long)]
    weights: Option<PathBuf>,
}

/// `--sampler` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum SamplerArg {
    /// Ancestral sampling over all 100 steps.
    Ddpm,
    /// DDIM over `--steps` steps with `--eta`.
    Ddim,
}

impl Common {
    /// The sampler chosen by `--sampler`, `--steps`, `--eta`.
    fn sampler(&self) -> sicnav_jmid::Sampler {
        match self.sampler {
            SamplerArg::Ddpm => sicnav_jmid::Sampler::Ddpm,
            SamplerArg::Ddim => sicnav_jmid::Sampler::Ddim {
                steps: self.steps,
                eta: self.eta,
            },
        }
    }
}

#[derive(Args, Debug)]
struct EvalArgs {
    /// Test split.
    #[arg(long)]
    split: SplitArg,
    /// Predictor.
    #[arg(long, default_value = "cv")]
    model: ModelArg,
    /// Data protocol.
    #[arg(long, default_value = "leak-free")]
    protocol: ProtocolArg,
    /// Score the split's `val/` folder instead of `test/` (model selection).
    #[arg(long)]
    val: bool,
    /// Write the result as JSON here.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

#[derive(Args, Debug)]
struct SummaryArgs {
    /// Data protocol (default: both, leak-free first).
    #[arg(long)]
    protocol: Option<ProtocolArg>,
    /// Write all results as JSON here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Folder with trained weights `<split>/<imid|jmid>.safetensors` (leak-free) and
    /// `<split>/<imid|jmid>-published.safetensors`; every one present adds a row to its
    /// protocol's table (evaluated with `--sampler/--steps/--eta`).
    #[arg(long)]
    weights_dir: Option<PathBuf>,
    /// Reuse the evaluation files beside the weights,
    /// `<split>/eval_<imid|jmid>[-published]_<ddpm|ddim<steps>_eta<η>>[_ns<scale>].json`,
    /// when their split, protocol, part (test), samples, seed, sampler and noise scale
    /// match; cells without one are evaluated and their file written. The files are
    /// trusted to belong to the weights beside them.
    #[arg(long)]
    reuse_evals: bool,
    #[command(flatten)]
    common: Common,
}

/// `--split` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum SplitArg {
    Eth,
    Hotel,
    Univ,
    Zara1,
    Zara2,
}

impl From<SplitArg> for SplitName {
    fn from(s: SplitArg) -> Self {
        match s {
            SplitArg::Eth => SplitName::Eth,
            SplitArg::Hotel => SplitName::Hotel,
            SplitArg::Univ => SplitName::Univ,
            SplitArg::Zara1 => SplitName::Zara1,
            SplitArg::Zara2 => SplitName::Zara2,
        }
    }
}

/// `--model` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ModelArg {
    /// Deterministic constant velocity (one sample).
    Cv,
    /// Constant velocity with Gaussian velocity noise (K samples).
    CvNoise,
    /// MID: the diffusion model with agents independent (needs `--weights`).
    Imid,
    /// JMID: the joint diffusion model (needs `--weights`).
    Jmid,
}

/// `--protocol` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ProtocolArg {
    /// Backward differences, no ETH scaling.
    LeakFree,
    /// MID's: central differences, ETH test × 0.6 with errors ÷ 0.6.
    Published,
}

impl From<ProtocolArg> for Protocol {
    fn from(p: ProtocolArg) -> Self {
        match p {
            ProtocolArg::LeakFree => Protocol::leak_free(),
            ProtocolArg::Published => Protocol::published(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Training and sampling loops reuse large activation buffers (docs/jmid.md).
    sicnav_jmid::malloc::retain_freed_memory();
    let result = match cli.command {
        Command::Eval(a) => run_eval::run(&a),
        Command::Summary(a) => summary::run(&a),
        Command::Train(a) => train::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
