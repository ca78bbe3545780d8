//! `larson run`'s default cadence end to end: every step at the paper's N, a
//! cadence when the budget is smaller than an every-step file, an explicit
//! `--log-every 1` over it, and the line that says what was chosen (on
//! stderr, not with `--quiet`, never in `--json`'s stdout).

use crate::common::larson;
use larson::record::Recording;

/// Runs fig2 recorded to `file` with `args`; its stdout and stderr, and the
/// recording read back.
fn fig2_recorded(file: &std::path::Path, args: &[&str]) -> (Vec<u8>, String, Recording) {
    let out = larson()
        .args(["run", "--scene", "fig2", "--no-force-diagnostics"])
        .args(args)
        .arg("--out")
        .arg(file)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{stderr}");
    (out.stdout, stderr, Recording::open(file).unwrap())
}

/// Runs fig2 to `t_end` recorded to `file` with `extra`; the summary's step
/// count, the recorded steps and stderr.
fn recorded(file: &std::path::Path, t_end: &str, extra: &[&str]) -> (u64, Vec<u64>, String) {
    let args = [
        &["--t-end", t_end, "--json", "--checkpoint-every", "0"],
        extra,
    ]
    .concat();
    let (stdout, stderr, rec) = fig2_recorded(file, &args);
    // stdout is the JSON summary and nothing else.
    let summary: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    let steps = summary["steps"].as_u64().unwrap();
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
    // 1 MB, of which 0.9 MB for the steps: 0.9e6 / (150 × 104) = 57 `.rrd`
    // steps fit, 2 / 55 = 0.036 → every 0.04 t_ff; 0.9e6 / (150 × 96) = 62
    // `.mcap` steps, 2 / 60 = 0.033 → 0.04.
    for (ext, dt) in [("rrd", "0.04"), ("mcap", "0.04")] {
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

/// fig2 to 3 t_ff recorded to `file` with all its checkpoints and `extra`:
/// the checkpoints' (step, time) and the event steps, and stderr.
fn checkpointed(file: &std::path::Path, extra: &[&str]) -> (Vec<(u64, f64)>, Vec<u64>, String) {
    let (_, stderr, rec) = fig2_recorded(file, &[&["--t-end", "3.0"], extra].concat());
    let checkpoints = rec
        .checkpoints
        .iter()
        .map(|c| (c.step, c.time_tff))
        .collect();
    let mut events: Vec<u64> = rec.events.iter().map(|e| e.step()).collect();
    events.extend(rec.system_events.iter().map(|e| e.step));
    events.sort_unstable();
    events.dedup();
    (checkpoints, events, stderr)
}

#[test]
fn a_cadenced_recording_spaces_its_checkpoints_and_keeps_events_pairs() {
    let dir = tempfile::tempdir().unwrap();
    // 10 MB: 0.1 × 1e7 / (150 × 306) = 21.8, 21 checkpoints of the `.rrd`
    // fit; (21 − 2) / 2 = 9 pairs over 3 t_ff: 0.333 → 0.4 t_ff apart.
    let file = dir.path().join("spaced.rrd");
    // No checkpoints every K steps: those of the events alone.
    let (cps, events, stderr) = checkpointed(
        &file,
        &["--budget-mb", "10", "--checkpoint-every", "100000"],
    );
    assert!(
        stderr.contains("checkpoints to branch from 0.4 t_ff apart at least"),
        "{stderr}"
    );
    assert!(events.len() > 20, "the test needs many events: {events:?}");
    assert!(cps.len() <= 21, "{cps:?}");
    // Apart from the last, and the second of an event's pair (the state
    // before the event and after it), each is 0.4 t_ff after the one before.
    let mut pairs = 0;
    for (k, w) in cps.windows(2).enumerate() {
        let ((s0, t0), (s1, t1)) = (w[0], w[1]);
        if s1 == s0 + 1 && events.contains(&s1) {
            pairs += 1;
        } else if k + 2 < cps.len() {
            assert!(t1 >= t0 + 0.4 - 1e-9, "{w:?} in {cps:?}");
        }
    }
    assert!(
        pairs >= 2,
        "events replayable from their step before: {cps:?}"
    );

    // With a cadence given, every event step has its checkpoint.
    let file = dir.path().join("every.rrd");
    let (cps, events, stderr) = checkpointed(&file, &["--budget-mb", "10", "--log-dt", "0.01"]);
    assert!(!stderr.contains("checkpoints to branch from"), "{stderr}");
    let steps: Vec<u64> = cps.iter().map(|c| c.0).collect();
    for e in &events {
        assert!(
            steps.contains(e),
            "event step {e} has no checkpoint: {steps:?}"
        );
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
