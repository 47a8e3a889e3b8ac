//! The acceptance suites: Hock–Schittkowski (`.nl`) and MacMPEC (AMPL models) against the
//! known optima in `../shared/data/nlp-tests/optima.csv`, through the `suite` example binary
//! and through the library runner.

mod common;

use std::path::PathBuf;

use sicnav_ipm::suite::{judge, read_optima, run_macmpec_dir, run_nl_dir, Expected};
use sicnav_ipm::{Settings, Status};

fn suite_exe() -> PathBuf {
    // `cargo test` builds examples with the test profile; when only this test target was
    // built, build the example here so that the check never passes vacuously.
    let profile_dir = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    let exe = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../target")
        .join(profile_dir)
        .join("examples/suite");
    if !exe.exists() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut build = std::process::Command::new(cargo);
        build.args(["build", "-p", "sicnav-ipm", "--example", "suite"]);
        if !cfg!(debug_assertions) {
            build.arg("--release");
        }
        assert!(
            build.status().unwrap().success(),
            "building the suite example failed"
        );
    }
    assert!(exe.exists(), "no example binary at {}", exe.display());
    exe
}

/// `(passed, failed)` from the final line `N passed, M failed`.
fn counts(text: &str) -> (usize, usize) {
    let last = text.lines().last().unwrap_or_default();
    let words: Vec<&str> = last.split_whitespace().collect();
    assert_eq!(words.len(), 4, "last line {last:?}");
    assert_eq!(
        (words[1], words[3]),
        ("passed,", "failed"),
        "last line {last:?}"
    );
    (words[0].parse().unwrap(), words[2].parse().unwrap())
}

#[test]
fn example_meets_the_acceptance_counts_on_the_default_folders() {
    let out = std::process::Command::new(suite_exe()).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let (passed, failed) = counts(&text);
    assert_eq!(passed + failed, 115 + 96, "{text}");
    let hs_passed = text
        .lines()
        .filter(|l| l.starts_with("hs") && !l.starts_with("hs044-i") && !l.contains("FAIL"))
        .count();
    let mac_passed = passed - hs_passed;
    eprintln!("HS {hs_passed}/115, MacMPEC {mac_passed}/96");
    assert!(hs_passed >= 105, "HS: {hs_passed} of 115 passed\n{text}");
    assert!(
        mac_passed >= 60,
        "MacMPEC: {mac_passed} of 96 passed\n{text}"
    );
    // Every row prints name, n, m, iterations, f, f*, |f − f*|, status, time.
    let header = text.lines().next().unwrap();
    for col in [
        "problem", "n", "m", "iter", "f", "f*", "|f-f*|", "status", "time(ms)",
    ] {
        assert!(header.split_whitespace().any(|w| w == col), "{header}");
    }
}

#[test]
fn hs_suite_through_the_library_with_the_sparse_backend() {
    let dir = common::data_dir();
    let optima = read_optima(&dir.join("optima.csv")).unwrap();
    let settings = Settings {
        linear_solver: sicnav_ipm::LinearSolver::Sparse,
        ..Settings::default()
    };
    let rows = run_nl_dir(&dir.join("hs/nl"), &optima, &settings, 1e-5, None).unwrap();
    assert_eq!(rows.len(), 115);
    let passed = rows.iter().filter(|r| r.passed).count();
    assert!(passed >= 105, "{passed} of 115");
    // hs071 from the standard start: IPOPT needs 8 iterations.
    let hs071 = rows.iter().find(|r| r.name == "hs071").unwrap();
    assert!(hs071.passed && hs071.iterations <= 12, "{hs071:?}");
}

#[test]
fn macmpec_single_instance_through_the_library() {
    let dir = common::data_dir();
    let optima = read_optima(&dir.join("optima.csv")).unwrap();
    let rows = run_macmpec_dir(
        &dir.join("macmpec"),
        &optima,
        &Settings::default(),
        1e-5,
        Some("gnash10m"),
    )
    .unwrap();
    assert_eq!(rows.len(), 1);
    assert!(rows[0].passed, "{:?}", rows[0]);
}

#[test]
fn infeasible_and_unbounded_rows_pass_only_with_that_status() {
    let inf = Expected::Infeasible;
    assert!(judge("p", Status::LocallyInfeasible, f64::NAN, Some(&inf), 1e-5).0);
    assert!(!judge("p", Status::Solved, 1.0, Some(&inf), 1e-5).0);
    let unb = Expected::Unbounded;
    assert!(judge("p", Status::Unbounded, f64::NAN, Some(&unb), 1e-5).0);
    assert!(!judge("p", Status::MaxIterations, 1.0, Some(&unb), 1e-5).0);
    let opt = Expected::Optimum(2.0);
    assert!(judge("p", Status::Solved, 2.0 + 1e-6, Some(&opt), 1e-5).0);
    assert!(!judge("p", Status::Solved, 2.1, Some(&opt), 1e-5).0);
    assert!(!judge("p", Status::MaxIterations, 2.0, Some(&opt), 1e-5).0);
    assert!(!judge("p", Status::Solved, 2.0, None, 1e-5).0);
}

/// An `.nl` problem written by hand (infeasible: x0 + x1 ≥ 1 and x0 + x1 ≤ 0) with an
/// optima file whose row says `infeasible`: the runner passes it.
#[test]
fn optima_file_with_an_infeasible_row() {
    let dir = std::env::temp_dir().join(format!("sicnav-ipm-suite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // min x0² + x1²  s.t.  1 ≤ x0 + x1,  x0 + x1 ≤ 0.
    let nl = "g3 1 1 0\n 2 2 1 0 0\n 0 1\n 0 0\n 0 2 0\n 0 0 0 1\n 0 0 0 0 0\n 4 2\n 0 0\n 0 0 0 0 0\n\
C0\nn0\nC1\nn0\nO0 0\no0\no5\nv0\nn2\no5\nv1\nn2\nr\n2 1\n1 0\nb\n3\n3\nk1\n2\nJ0 2\n0 1\n1 1\nJ1 2\n0 1\n1 1\nG0 2\n0 0\n1 0\n";
    std::fs::write(dir.join("infeas.nl"), nl).unwrap();
    std::fs::write(
        dir.join("optima.csv"),
        "suite,problem,n_vars,n_cons,f_opt,source\nx,infeas,2,2,,infeasible\n",
    )
    .unwrap();
    let optima = read_optima(&dir.join("optima.csv")).unwrap();
    let rows = run_nl_dir(&dir, &optima, &Settings::default(), 1e-5, None).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].status, Status::LocallyInfeasible, "{:?}", rows[0]);
    assert!(rows[0].passed);
}

#[test]
fn malformed_optima_rows_are_errors() {
    let dir = std::env::temp_dir().join(format!("sicnav-ipm-optima-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("optima.csv");
    std::fs::write(
        &path,
        "suite,problem,n_vars,n_cons,f_opt,source\nhs,a,1,1,,somewhere\n",
    )
    .unwrap();
    assert!(read_optima(&path).is_err());
    std::fs::write(
        &path,
        "suite,problem,n_vars,n_cons,f_opt,source\nhs,a,1,1,abc,x\n",
    )
    .unwrap();
    assert!(read_optima(&path).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

/// Lifting the constraint sides of the complementarity pairs
/// ([`Settings::mpcc_lift_sides`], the default) reaches the same MacMPEC optima in fewer
/// iterations on instances whose pairs are `variable ⊥ row` (measured over the collection
/// on 2026-12-24: 2,015 → 1,813 iterations on the 85 instances solved both ways).
#[test]
fn lifted_pair_rows_save_iterations_on_macmpec() {
    let dir = common::data_dir();
    let optima = read_optima(&dir.join("optima.csv")).unwrap();
    for name in ["scale4", "ex9.2.1", "nash1d"] {
        let run = |lift: bool| {
            let settings = Settings {
                mpcc_lift_sides: lift,
                ..Settings::default()
            };
            let rows = run_macmpec_dir(&dir.join("macmpec"), &optima, &settings, 1e-5, Some(name))
                .unwrap();
            assert_eq!(rows.len(), 1, "{name}");
            rows[0].clone()
        };
        let (off, on) = (run(false), run(true));
        assert!(off.passed && on.passed, "{name}: off {off:?}, on {on:?}");
        assert!(
            on.iterations < off.iterations,
            "{name}: {} iterations lifted, {} not",
            on.iterations,
            off.iterations
        );
    }
}
