//! `larson run`'s default cadence end to end: every step at the paper's N, a
//! cadence when the budget is smaller than an every-step file, an explicit
//! `--log-every 1` over it, and the line that says what was chosen (on
//! stderr, not with `--quiet`, never in `--json`'s stdout).

use crate::common::larson;
use larson::record::Recording;

/// Runs fig2 to `t_end` recorded to `file` with `extra`; the summary's step
/// count, the recorded steps and stderr.
fn recorded(file: &std::path::Path, t_end: &str, extra: &[&str]) -> (u64, Vec<u64>, String) {
    let out = larson()
        .args(["run", "--scene", "fig2", "--t-end", t_end, "--json"])
        .args(["--no-force-diagnostics", "--checkpoint-every", "0"])
        .args(extra)
        .arg("--out")
        .arg(file)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{stderr}");
    // stdout is the JSON summary and nothing else.
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    let rec = Recording::open(file).unwrap();
    (steps, rec.steps.iter().map(|s| s.step).collect(), stderr)
}

#[test]
fn the_papers_n_is_recorded_at_every_step_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("every.rrd");
    let (steps, got, stderr) = recorded(&file, "1.0", &[]);
    assert_eq!(got, (0..=steps).collect::<Vec<_>>());
    assert_eq!(
        stderr.matches("recording every step (N = 150").count(),
        1,
        "{stderr}"
    );
}

#[test]
fn a_small_budget_records_at_a_cadence_and_log_every_1_records_every_step() {
    let dir = tempfile::tempdir().unwrap();
    // 1 MB: 1e6 / (150 × 104) = 64 `.rrd` steps fit, 2 / 62 = 0.032 → every
    // 0.04 t_ff; 1e6 / (150 × 96) = 69 `.mcap` steps, 2 / 67 = 0.030 → 0.03.
    for (ext, dt) in [("rrd", "0.04"), ("mcap", "0.03")] {
        let file = dir.path().join(format!("default.{ext}"));
        let (steps, got, stderr) = recorded(&file, "2.0", &["--budget-mb", "1"]);
        assert!(steps > 500, "the test needs a run of many steps: {steps}");
        assert!(
            got.len() * 4 < steps as usize,
            "{ext}: {} of {steps}",
            got.len()
        );
        assert_eq!(
            stderr
                .matches(&format!("recording every {dt} t_ff (N = 150"))
                .count(),
            1,
            "{ext}: {stderr}"
        );
        assert!(stderr.contains("--log-every 1 for every step"), "{stderr}");

        let file = dir.path().join(format!("every.{ext}"));
        // The same budget: the explicit cadence replaces the default.
        let (steps, got, stderr) =
            recorded(&file, "2.0", &["--budget-mb", "1", "--log-every", "1"]);
        assert_eq!(got, (0..=steps).collect::<Vec<_>>(), "{ext}");
        assert!(!stderr.contains("recording every"), "{ext}: {stderr}");
    }
}

#[test]
fn quiet_says_nothing_of_the_cadence_and_still_chooses_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("quiet.mcap");
    let (steps, got, stderr) = recorded(&file, "2.0", &["--budget-mb", "1", "--quiet"]);
    assert!(!stderr.contains("recording every"), "{stderr}");
    assert!(got.len() * 4 < steps as usize, "{} of {steps}", got.len());
}

#[test]
fn an_unrecorded_run_says_nothing_of_a_cadence() {
    let out = larson()
        .args(["run", "--n", "40", "--t-end", "0.2", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("recording every"), "{stderr}");
}

#[test]
fn a_budget_that_is_not_a_size_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.rrd");
    for mb in ["0", "-5", "inf"] {
        larson()
            .args(["run", "--t-end", "0.1", "--budget-mb", mb, "--out"])
            .arg(&out)
            .assert()
            .code(1)
            .stderr(predicates::str::contains(format!(
                "--budget-mb = {mb} is not accepted: a finite size > 0 (MB)"
            )));
        assert!(!out.exists());
    }
}
