//! The `sicnav sim`, `sim-merge` and `sim-plot` commands end to end.

use std::path::{Path, PathBuf};
use std::process::Command;

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sicnav"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sicnav_sim_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_ok(args: &[&str]) -> String {
    let out = exe().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{args:?}: {text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

fn json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn sim_writes_csv_summary_and_table() {
    let d = tmp("basic");
    let text = run_ok(&[
        "sim",
        "--planner",
        "straight",
        "--episodes",
        "6",
        "--quiet",
        "--out",
        d.to_str().unwrap(),
        "--svg",
        "1",
        "--gif",
        "2",
    ]);
    assert!(text.contains("| straight |"), "{text}");
    let s = json(&d);
    for key in [
        "planner",
        "episodes",
        "success_rate",
        "avg_nav_time_s",
        "collision_freq_per_s",
        "frozen_freq_per_s",
        "planner_time_median_ms",
        "planner_time_p99_ms",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}: {s}");
    }
    assert_eq!(s["episodes"], 6);
    let csv = std::fs::read_to_string(d.join("episodes.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7, "header + 6 rows");
    assert!(std::fs::read_to_string(d.join("episode_1.svg"))
        .unwrap()
        .starts_with("<svg"));
    assert!(std::fs::read(d.join("episode_2.gif"))
        .unwrap()
        .starts_with(b"GIF89a"));
}

#[test]
fn shards_merge_to_the_unsharded_result() {
    let whole = tmp("whole");
    run_ok(&[
        "sim",
        "--planner",
        "dwa",
        "--episodes",
        "9",
        "--quiet",
        "--out",
        whole.to_str().unwrap(),
    ]);
    let mut shards = Vec::new();
    for k in 0..3 {
        let d = tmp(&format!("shard{k}"));
        run_ok(&[
            "sim",
            "--planner",
            "dwa",
            "--episodes",
            "9",
            "--quiet",
            "--shard",
            &format!("{k}/3"),
            "--out",
            d.to_str().unwrap(),
            "--threads",
            "1",
        ]);
        shards.push(d);
    }
    let merged = tmp("merged");
    let mut args = vec!["sim-merge".to_string()];
    args.extend(shards.iter().map(|d| d.to_str().unwrap().to_string()));
    args.extend(["--out".to_string(), merged.to_str().unwrap().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run_ok(&args);
    let (a, b) = (json(&whole), json(&merged));
    // Everything but wall-clock planner times is identical.
    for key in [
        "episodes",
        "successes",
        "success_rate",
        "avg_nav_time_s",
        "collision_freq_per_s",
        "frozen_freq_per_s",
        "total_steps",
        "mean_path_length_m",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    // Overlapping shards are refused.
    let mut dup = vec![
        "sim-merge",
        shards[0].to_str().unwrap(),
        shards[0].to_str().unwrap(),
    ];
    dup.extend(["--out", merged.to_str().unwrap()]);
    let out = exe().args(&dup).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("twice"));

    let plot = whole.join("box.svg");
    run_ok(&[
        "sim-plot",
        whole.to_str().unwrap(),
        "--out",
        plot.to_str().unwrap(),
    ]);
    assert!(std::fs::read_to_string(plot).unwrap().starts_with("<svg"));
}

#[test]
fn bad_input_gives_clear_errors() {
    let d = tmp("bad");
    let out = exe()
        .args([
            "sim",
            "--planner",
            "teleport",
            "--episodes",
            "2",
            "--out",
            d.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown planner"));

    let bad = d.with_extension("toml");
    std::fs::write(&bad, "name = \"x\"\ntime_step = -1.0\n").unwrap();
    let out = exe()
        .args([
            "sim",
            "--scenario",
            bad.to_str().unwrap(),
            "--episodes",
            "1",
            "--out",
            d.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("error"), "{err}");

    for shard in ["3/3", "1", "a/b"] {
        let out = exe()
            .args(["sim", "--shard", shard, "--out", d.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(!out.status.success(), "--shard {shard}");
    }
}

#[test]
fn mpc_planners_run_from_the_cli() {
    for planner in [
        "mpc-cvmm",
        "sicnav-cvg",
        "sicnav-np",
        "sicnav-tro",
        "sicnav-jmid",
        "sicnav-imid",
    ] {
        let d = tmp(planner);
        let text = run_ok(&[
            "sim",
            "--planner",
            planner,
            "--episodes",
            "2",
            "--quiet",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(text.contains(&format!("| {planner} |")), "{text}");
        assert_eq!(json(&d)["episodes"], 2);
    }
    // An unknown name lists every planner, the MPC ones included.
    let out = exe()
        .args(["sim", "--planner", "nope", "--episodes", "1", "--quiet"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("sicnav-cvg")
            && err.contains("sicnav-jmid")
            && err.contains("mpc-cvmm")
            && err.contains("dwa"),
        "{err}"
    );
}
