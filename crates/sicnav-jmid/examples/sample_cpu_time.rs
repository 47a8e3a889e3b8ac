//! On-CPU time of one joint-sampling call (100 joint samples × 3 humans, JMID, random-init
//! weights), measured from the kernel's run time of every thread of the process
//! (`/proc/self/task/*/schedstat`, first field, ns; rayon's worker threads included), next
//! to the wall-clock time. On a shared, loaded machine the on-CPU time
//! is the cost of the call itself; wall time also counts time spent waiting for a core.
//!
//! ```sh
//! RAYON_NUM_THREADS=1 cargo run --profile bench -p sicnav-jmid --example sample_cpu_time
//! RAYON_NUM_THREADS=1 cargo run --profile bench -p sicnav-jmid --example sample_cpu_time -- --default-malloc
//! ```
//! The allocator is tuned with [`sicnav_jmid::malloc::retain_freed_memory`] unless
//! `--default-malloc` is given.
//! Linux only (prints wall time alone elsewhere).

use std::time::Instant;

use sicnav_jmid::model::predictor::scene_from_positions;
use sicnav_jmid::model::{DiffusionModel, DiffusionPredictor, ModelConfig, ModelKind, Sampler};
use sicnav_jmid::{JmidError, TrajectoryPredictor};

/// The process's on-CPU time (ns) summed over its threads, if the kernel reports it.
fn thread_cpu_ns() -> Option<u64> {
    let mut total = 0u64;
    for entry in std::fs::read_dir("/proc/self/task").ok()? {
        let path = entry.ok()?.path().join("schedstat");
        let text = std::fs::read_to_string(path).ok()?;
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total)
}

fn main() -> Result<(), JmidError> {
    let default_malloc = std::env::args().any(|a| a == "--default-malloc");
    let tuned = !default_malloc && sicnav_jmid::malloc::retain_freed_memory();
    println!(
        "allocator: {}",
        if tuned {
            "tuned (retain_freed_memory)"
        } else {
            "default"
        }
    );
    let walk = |x0: f64, y0: f64, vx: f64, vy: f64| {
        (0..8)
            .map(|k| [x0 + vx * 0.4 * k as f64, y0 + vy * 0.4 * k as f64])
            .collect::<Vec<_>>()
    };
    let humans = vec![
        walk(0.0, 0.0, 1.2, 0.1),
        walk(4.0, 1.0, -1.0, 0.0),
        walk(-1.0, 2.0, 0.3, -0.8),
    ];
    let scene = scene_from_positions(&humans, 7)?;
    println!(
        "| preset | sampler | calls | on-CPU median (ms) | on-CPU min (ms) | wall median (ms) |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for (preset, iters) in [("compact", 200), ("full", 3)] {
        for steps in [2, 5] {
            let model = DiffusionModel::new(ModelConfig::preset(preset)?, ModelKind::Jmid, 0)?;
            let sampler = Sampler::Ddim { steps, eta: 0.0 };
            let mut p = DiffusionPredictor::new(model, 100, sampler, 0)?;
            p.predict(&scene)?;
            let mut cpu = Vec::with_capacity(iters);
            let mut wall = Vec::with_capacity(iters);
            for _ in 0..iters {
                let (c0, w0) = (thread_cpu_ns(), Instant::now());
                p.predict(&scene)?;
                wall.push(w0.elapsed().as_secs_f64() * 1e3);
                if let (Some(a), Some(b)) = (c0, thread_cpu_ns()) {
                    cpu.push(b.saturating_sub(a) as f64 * 1e-6);
                }
            }
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
            };
            let min_cpu = cpu.iter().copied().fold(f64::INFINITY, f64::min);
            println!(
                "| {preset} | ddim{steps} | {iters} | {:.2} | {:.2} | {:.2} |",
                median(&mut cpu),
                min_cpu,
                median(&mut wall)
            );
        }
    }
    Ok(())
}
