//! The command line end to end: output, JSON, and refusals of bad input.

mod common;
use common::larson;

use predicates::prelude::*;

#[test]
fn run_json_reports_the_summary_fields() {
    let out = larson()
        .args([
            "run", "--scene", "fig1", "--t-end", "0.3", "--json", "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "object_count",
        "largest_share",
        "objects",
        "energy_budget_residual",
        "momentum_error",
        "angular_momentum_error",
        "steps",
        "wall_secs",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert!(v["steps"].as_u64().unwrap() > 10);
    assert_eq!(v["calibration"]["n"], 100);
}

#[test]
fn run_prints_a_readable_summary_and_writes_the_final_state() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("final.csv");
    larson()
        .args([
            "run",
            "--n",
            "40",
            "--t-end",
            "0.2",
            "--quiet",
            "--final-state",
        ])
        .arg(&state)
        .assert()
        .success()
        .stdout(predicate::str::contains("objects:"))
        .stdout(predicate::str::contains("energy-budget residual"));
    let text = std::fs::read_to_string(&state).unwrap();
    assert!(text.starts_with("id,mass,x,y,z,vx,vy,vz"));
    let particles: u32 = text
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<u32>().unwrap())
        .sum();
    assert_eq!(particles, 40, "every particle is in the final state");
    // The final state is a valid initial condition.
    larson()
        .args(["run", "--t-end", "0.05", "--quiet", "--ic"])
        .arg(&state)
        .assert()
        .success();
}

#[test]
fn scenes_lists_all_six_figures() {
    let out = larson().arg("scenes").assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    for name in ["fig1", "fig2", "fig3", "fig4", "fig5", "fig6"] {
        assert!(text.contains(&format!("{name}:")), "{name} missing");
    }
    assert!(text.contains("the paper saw"));
}

/// Each bad value: a one-line error naming the value and what is accepted,
/// a non-zero exit, no panic, no output file.
#[test]
fn bad_input_is_refused_with_a_one_line_error_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let nan = dir.path().join("nan.csv");
    std::fs::write(
        &nan,
        "id,mass,x,y,z,vx,vy,vz\n0,0.5,0,0,0,0,0,0\n1,0.5,NaN,0,0,0,0,0\n",
    )
    .unwrap();
    let missing = dir.path().join("missing.csv");
    std::fs::write(
        &missing,
        "id,mass,x,y,z,vx,vy\n0,0.5,0,0,0,0,0\n1,0.5,1,0,0,0,0\n",
    )
    .unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--alpha".into(), "-1".into()], "--alpha = -1"),
        (vec!["--beta".into(), "1.2".into()], "--beta = 1.2"),
        (vec!["--n".into(), "1".into()], "--n = 1"),
        (vec!["--t-end".into(), "0".into()], "--t-end = 0"),
        (vec!["--ic".into(), nan.display().to_string()], "column 'x'"),
        (
            vec!["--ic".into(), missing.display().to_string()],
            "missing column 'vz'",
        ),
    ];
    // An unknown scene is clap's refusal (exit 2), naming it and the scenes.
    let state = dir.path().join("out.csv");
    larson()
        .args(["run", "--scene", "nope", "--final-state"])
        .arg(&state)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "invalid value 'nope' for '--scene",
        ))
        .stderr(predicate::str::contains("fig1, fig2"));
    assert!(!state.exists());
    for (args, expected) in cases {
        let state = dir.path().join("out.csv");
        let out = larson()
            .arg("run")
            .args(&args)
            .arg("--final-state")
            .arg(&state)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(
            stderr.contains("accepted") || stderr.contains("scene") || stderr.contains("column"),
            "{stderr}"
        );
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{args:?}: one line, got {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!state.exists(), "{args:?} left an output file");
    }
}

#[test]
fn a_recorded_run_is_read_back_by_events_and_inspect() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("sub").join("fig2.rrd");
    let run = larson()
        .args([
            "run", "--scene", "fig2", "--t-end", "2.7", "--json", "--quiet", "--out",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();

    let out = larson()
        .arg("inspect")
        .arg(&rrd)
        .args(["--at", "2.7", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let view: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(view["object_count"], summary["object_count"]);
    assert_eq!(view["largest_share"], summary["largest_share"]);

    let out = larson()
        .arg("events")
        .arg(&rrd)
        .args(["--json"])
        .output()
        .unwrap();
    let events: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        events.iter().filter(|e| e["kind"] == "merge").count() as u64,
        summary["mergers"].as_u64().unwrap()
    );
    let formed = larson()
        .arg("events")
        .arg(&rrd)
        .args(["--kind", "formed"])
        .assert()
        .success();
    let text = String::from_utf8(formed.get_output().stdout.clone()).unwrap();
    assert!(text.lines().skip(1).all(|l| l.contains("formed")), "{text}");

    larson()
        .arg("inspect")
        .arg(&rrd)
        .args(["--at", "9"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("--at = 9"));
    larson()
        .args(["events", "/nonexistent/x.rrd"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("cannot open"));
}

#[test]
fn an_unknown_output_format_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.txt");
    larson()
        .args(["run", "--t-end", "0.1", "--out"])
        .arg(&out)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("--out = "))
        .stderr(predicate::str::contains(
            "x.txt is not accepted: FILE.rrd (Rerun) or FILE.mcap",
        ));
    assert!(!out.exists());
}

/// An error mid-run still leaves a complete recording up to that step.
#[test]
fn an_aborted_run_leaves_a_complete_recording() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("abort.rrd");
    larson()
        .args([
            "run",
            "--scene",
            "fig2",
            "--max-energy-error",
            "1e-7",
            "--quiet",
            "--out",
        ])
        .arg(&rrd)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("exceeds --max-energy-error"));
    let rec = larson::record::Recording::open(&rrd).unwrap();
    assert!(rec.complete, "footer written on the error path");
    assert!(rec.steps.len() > 1);
}

/// Ctrl-C: the current step finishes, the file is closed, the exit code is 130.
/// (The signal tests run fig2 to 50 t_ff at a fixed step of 1e-4, 555 000
/// steps, about 10 s on the 2-core Xeon: the adaptive run can end before the
/// signal is sent.)
#[test]
fn ctrl_c_closes_the_recording_and_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("int.rrd");
    let bin = common::larson_path();
    let child = std::process::Command::new(bin)
        .args([
            "run",
            "--scene",
            "fig2",
            "--t-end",
            "50",
            "--dt",
            "1e-4",
            "--log-every",
            "50",
            "--quiet",
            "--out",
        ])
        .arg(&rrd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = larson::record::Recording::open(&rrd).unwrap();
    assert!(rec.complete, "footer written after Ctrl-C");
    assert!(rec.steps.len() > 1);
}

/// SIGTERM (kill, timeout, Slurm's time limit) and SIGHUP (a closed terminal)
/// stop a run as Ctrl-C does: the step finishes, both recordings are closed
/// complete, the exit code is 128 + the signal.
#[test]
fn sigterm_and_sighup_close_every_recording_and_exit_128_plus_the_signal() {
    for (signal, code) in [("TERM", 143), ("HUP", 129)] {
        let dir = tempfile::tempdir().unwrap();
        let rrd = dir.path().join("term.rrd");
        let mcap = dir.path().join("term.mcap");
        let child = with_default_sighup()
            .args([
                "run",
                "--scene",
                "fig2",
                "--t-end",
                "50",
                "--dt",
                "1e-4",
                "--log-every",
                "50",
                "--quiet",
                "--out",
            ])
            .arg(&rrd)
            .arg("--out")
            .arg(&mcap)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let killed = std::process::Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "SIG{signal}: {stderr}");
        assert!(
            stderr.contains(&format!("interrupted by SIG{signal}")),
            "{stderr}"
        );
        for path in [&rrd, &mcap] {
            let rec = larson::record::Recording::open(path).unwrap();
            assert!(
                rec.complete,
                "SIG{signal}: {} closed complete",
                path.display()
            );
            assert!(rec.steps.len() > 1);
        }
    }
}

#[test]
fn an_output_that_cannot_be_written_is_refused_before_any_other_is_created() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.rrd");
    for (flag, bad) in [("--out", "/proc/x.mcap"), ("--final-state", "/proc/x.csv")] {
        let out = larson()
            .args(["run", "--t-end", "0.1", "--quiet", "--out"])
            .arg(&a)
            .args([flag, bad])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{flag} {bad}: {stderr}");
        assert!(
            stderr.contains(bad) && stderr.contains("cannot write"),
            "{stderr}"
        );
        assert!(!a.exists(), "{flag} {bad} left {}", a.display());
    }
}

#[test]
fn a_run_that_fails_midway_keeps_its_recording_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("mid.rrd");
    let out = larson()
        .args([
            "run",
            "--scene",
            "fig2",
            "--quiet",
            "--max-energy-error",
            "1e-6",
            "--out",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("exceeds --max-energy-error"), "{stderr}");
    assert!(
        stderr.contains(&format!("{} reads back", rrd.display())),
        "{stderr}"
    );
    let rec = larson::record::Recording::open(&rrd).unwrap();
    assert!(rec.complete && rec.steps.len() > 1);
}

#[test]
fn two_outputs_that_name_one_file_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.rrd");
    let same = dir.path().join(".").join("a.rrd");
    let via_parent = dir.path().join("sub").join("..").join("a.rrd");
    for args in [
        vec!["--final-state".into(), a.clone(), "--out".into(), a.clone()],
        vec!["--out".into(), a.clone(), "--out".into(), same.clone()],
        vec![
            "--out".into(),
            a.clone(),
            "--final-state".into(),
            via_parent.clone(),
        ],
    ] {
        let out = larson()
            .args(["run", "--t-end", "0.1", "--quiet"])
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("are the same file"), "{stderr}");
        assert!(!a.exists(), "{args:?} wrote {}", a.display());
    }
}

/// One run written to both formats: `events` and `inspect` print the same answers.
#[test]
fn one_run_to_both_formats_reads_back_identically() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("both.rrd");
    let mcap = dir.path().join("both.mcap");
    larson()
        .args([
            "run", "--scene", "fig1", "--t-end", "2.6", "--quiet", "--out",
        ])
        .arg(&rrd)
        .arg("--out")
        .arg(&mcap)
        .assert()
        .success();
    for args in [
        vec!["events", "--json"],
        vec!["events"],
        vec!["inspect", "--at", "1.5", "--json"],
        vec!["inspect", "--json"],
        vec!["inspect"],
    ] {
        let run = |file: &std::path::Path| {
            let out = larson()
                .arg(args[0])
                .arg(file)
                .args(&args[1..])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{args:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            String::from_utf8(out.stdout).unwrap()
        };
        let (a, b) = (run(&rrd), run(&mcap));
        assert!(!a.trim().is_empty());
        assert_eq!(a, b, "{args:?} differs between .rrd and .mcap");
    }
}

/// `--log-every K` records every K-th step, the first, the last and every
/// step with an event, and nothing else; `--no-force-diagnostics` still
/// records the bodies.
#[test]
fn log_every_keeps_the_first_the_last_and_every_event_step() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["rrd", "mcap"] {
        let file = dir.path().join(format!("sparse.{ext}"));
        let out = larson()
            .args([
                "run",
                "--scene",
                "fig2",
                "--t-end",
                "2.6",
                "--json",
                "--quiet",
                "--log-every",
                "25",
                "--no-force-diagnostics",
                "--out",
            ])
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let steps = summary["steps"].as_u64().unwrap();
        let rec = larson::record::Recording::open(&file).unwrap();
        let event_steps: std::collections::BTreeSet<u64> =
            rec.events.iter().map(|e| e.step()).collect();
        assert!(!event_steps.is_empty());
        for s in &rec.steps {
            assert!(
                s.step % 25 == 0 || s.step == steps || event_steps.contains(&s.step),
                "{ext}: step {} should not be recorded",
                s.step
            );
        }
        let recorded: std::collections::BTreeSet<u64> = rec.steps.iter().map(|s| s.step).collect();
        assert!(recorded.contains(&0) && recorded.contains(&steps));
        assert!(
            event_steps.is_subset(&recorded),
            "{ext}: every event step is recorded"
        );
        assert_eq!(
            recorded.len(),
            (0..=steps)
                .filter(|k| k % 25 == 0 || *k == steps || event_steps.contains(k))
                .count()
        );
        assert_eq!(
            rec.steps.last().unwrap().object_count as u64,
            summary["object_count"].as_u64().unwrap()
        );
    }
}

#[test]
fn log_every_zero_is_refused() {
    larson()
        .args([
            "run",
            "--t-end",
            "0.1",
            "--log-every",
            "0",
            "--out",
            "/tmp/never.rrd",
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("--log-every = 0 is not accepted"));
}

#[test]
fn the_run_records_which_integrator_and_kernel_it_used() {
    let run = |extra: &[&str]| -> serde_json::Value {
        let out = larson()
            .args([
                "run", "--scene", "fig1", "--t-end", "0.2", "--json", "--quiet",
            ])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    // `auto` is resolved before the first step: a gas scene runs leapfrog.
    let auto = run(&[]);
    assert_eq!(auto["params"]["integrator"], "leapfrog");
    // With gas, the default kernel is the fastest giving the AVX2 bits.
    let detected = larson::physics::forces::gravity::Kernel::default_for(true).name();
    assert_eq!(auto["params"]["kernel"], detected);
    // Asked for by name, the scalar kernel and RK4 are what runs.
    let scalar = run(&["--kernel", "scalar", "--integrator", "rk4"]);
    assert_eq!(scalar["params"]["kernel"], "scalar");
    assert_eq!(scalar["params"]["integrator"], "rk4");
}

#[test]
fn validate_refuses_a_bad_override_before_running_or_writing_anything() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("checks");
    for (flag, value, accepted) in [
        ("--n", "5", "10 to 20000"),
        ("--pressure-calibration", "7", "<= 5"),
    ] {
        larson()
            .args([
                "validate",
                "--only",
                "wall-pressure",
                flag,
                value,
                "--out-dir",
            ])
            .arg(&out)
            .assert()
            .failure()
            .stdout(predicate::str::contains("wall-pressure").not())
            .stderr(predicate::str::contains(flag))
            .stderr(predicate::str::contains(value))
            .stderr(predicate::str::contains(accepted));
        assert!(!out.exists(), "{flag} {value}: --out-dir was created");
    }
}

#[test]
fn a_deprecated_spelling_still_works_and_says_what_replaces_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("checks");
    // validate --particles is --n now: the same refusal, and a warning naming both.
    larson()
        .args([
            "validate",
            "--only",
            "wall-pressure",
            "--particles",
            "5",
            "--out",
        ])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--particles is deprecated"))
        .stderr(predicate::str::contains("use --n"))
        .stderr(predicate::str::contains("--n = 5 is not accepted"));
    assert!(!out.exists());
    // The old and the new spelling together are refused by clap.
    larson()
        .args(["validate", "--n", "20", "--particles", "20"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("cannot be used with"));
}

#[test]
fn gravity_only_means_gravity_alone_in_run_as_in_bench_precision() {
    let out = larson()
        .args([
            "run",
            "--scene",
            "fig2",
            "--t-end",
            "0.2",
            "--gravity-only",
            "--json",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["params"]["capture_radius"], 0.0);
    assert_eq!(v["params"]["forces"]["pressure"], false);
    assert_eq!(v["params"]["forces"]["viscosity"], false);
    assert_eq!(v["calibration"]["c2"], 0.0);
    // Merging cannot be switched back on beside it.
    larson()
        .args(["run", "--gravity-only", "--capture-radius", "0.01"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("cannot be used with"));
}

#[test]
fn closed_choices_list_their_values_in_help_and_refuse_others() {
    for (args, listed) in [
        (
            vec!["run", "--help"],
            "possible values: auto, leapfrog, leapfrog-dkd, euler, rk4, yoshida4, ias15",
        ),
        (
            vec!["run", "--help"],
            "possible values: scalar, avx2, avx512, avx512-fast",
        ),
        (vec!["run", "--help"], "fig6a, fig6b"),
        (
            vec!["validate", "--help"],
            "wall-pressure, oscillation-period",
        ),
        (
            vec!["bench", "record", "--help"],
            "possible values: rrd, mcap",
        ),
        (
            vec!["bench", "precision", "--help"],
            "euler, leapfrog-fixed, leapfrog-dkd, leapfrog, rk4, yoshida4, yoshida4-fixed, ias15",
        ),
    ] {
        larson()
            .args(&args)
            .assert()
            .success()
            .stdout(predicate::str::contains(listed));
    }
    larson()
        .args(["bench", "record", "--format", "avi"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("invalid value 'avi'"))
        .stderr(predicate::str::contains("rrd, mcap"));
}

#[test]
fn bench_record_reports_wall_and_cpu_time_of_both_runs() {
    let out = larson()
        .args([
            "bench",
            "record",
            "--scene",
            "fig1",
            "--repeats",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"));
    for k in [
        "unrecorded_secs",
        "recorded_secs",
        "unrecorded_cpu_secs",
        "recorded_cpu_secs",
    ] {
        assert!(f(k) > 0.0, "{k} = {}", f(k));
    }
    // Writing a file every step costs CPU time on top of the same run.
    assert!(f("recorded_cpu_secs") > f("unrecorded_cpu_secs"), "{v}");
    assert!((f("cpu_ratio") - f("recorded_cpu_secs") / f("unrecorded_cpu_secs")).abs() < 1e-9);
    assert!(v["file_bytes"].as_u64().unwrap() > 100_000, "{v}");
    assert_eq!(v["format"], "rrd");
    // The simulation thread's own share is part of the whole.
    let own = f("recorded_simulation_thread_cpu_secs");
    assert!(own > 0.0 && own < f("recorded_cpu_secs"), "{v}");
    let plain_own = f("unrecorded_simulation_thread_cpu_secs");
    assert!(
        plain_own > 0.0 && plain_own <= f("unrecorded_cpu_secs"),
        "{v}"
    );
}

#[test]
fn bench_blocks_measures_what_individual_steps_would_save_and_refuses_bad_times() {
    let v = common::json_of(&["bench", "blocks", "--n", "80", "--t-end", "2", "--json"]);
    assert_eq!(v["n"].as_u64(), Some(80));
    assert!(v["t_end_tff"].as_f64().unwrap() >= 2.0);
    let steps = v["steps"].as_u64().unwrap();
    assert!(steps > 10, "{v}");
    let ratio = v["work_ratio"].as_f64().unwrap();
    assert!(ratio > 0.0 && ratio <= 1.0, "{v}");
    // The mean bodies over the levels: at most the bodies at the start
    // (mergers only remove bodies), at least one.
    let bodies: f64 = v["mean_counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .sum();
    assert!((1.0..=80.0 + 1e-9).contains(&bodies), "{bodies}");
    for bad in ["0", "-1", "nan"] {
        let out = larson()
            .args(["bench", "blocks", &format!("--t-end={bad}")])
            .output()
            .unwrap();
        assert!(!out.status.success(), "--t-end {bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--t-end"), "{err}");
    }
}

#[test]
fn bench_forces_times_the_kernel_with_and_without_the_potential() {
    let v = common::json_of(&[
        "bench", "forces", "--n", "64,300", "--secs", "0.02", "--kernel", "scalar", "--json",
    ]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    for (r, n) in rows.iter().zip([64u64, 300]) {
        assert_eq!(r["n"].as_u64(), Some(n));
        assert_eq!(r["pairs"].as_u64(), Some(n * (n - 1) / 2));
        assert_eq!(r["kernel"].as_str(), Some("scalar"), "{r}");
        for k in ["ns_per_pair", "ns_per_pair_forces"] {
            let t = r[k].as_f64().unwrap();
            assert!(t > 0.0 && t.is_finite(), "{k} in {r}");
        }
    }
    // A kernel the CPU lacks is refused by name.
    if !larson::physics::forces::gravity::Kernel::Avx512Fast.available() {
        let out = larson()
            .args(["bench", "forces", "--kernel", "avx512-fast"])
            .output()
            .unwrap();
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("avx512-fast"));
    }
}

#[test]
fn bench_neighbours_times_both_searches_and_names_the_one_runs_use() {
    use larson::physics::forces::neighbours::tree_min_n;
    let big = tree_min_n(1) + 10;
    let out = larson()
        .args(["bench", "neighbours", "--secs", "0.02", "--json", "--n"])
        .arg(format!("100,{big}"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    assert_eq!(
        (rows[0]["n"].as_u64(), rows[1]["n"].as_u64()),
        (Some(100), Some(big as u64))
    );
    assert_eq!(
        (rows[0]["used"].as_str(), rows[1]["used"].as_str()),
        (Some("brute force"), Some("tree"))
    );
    use larson::physics::forces::nearest::Path;
    let runs = [Path::Scalar, Path::Avx2, Path::Avx512].map(|p| p.available());
    for r in rows {
        for k in ["brute_force_us", "tree_us"] {
            assert!(r[k].as_f64().unwrap() > 0.0, "{k} in {r}");
        }
        // The pass alone by every path this CPU runs, and only those.
        let paths = r["paths"].as_array().unwrap();
        let names: Vec<&str> = paths.iter().map(|p| p[0].as_str().unwrap()).collect();
        let expected: Vec<&str> = ["scalar", "avx2", "avx512"]
            .into_iter()
            .zip(runs)
            .filter_map(|(name, on)| on.then_some(name))
            .collect();
        assert_eq!(names, expected, "{r}");
        assert!(paths.iter().all(|p| p[1].as_f64().unwrap() > 0.0), "{r}");
    }
    larson()
        .args(["bench", "neighbours", "--n", "1"])
        .assert()
        .failure()
        .stderr(predicate::str::contains(
            "--n = 1 is not accepted: 2 to 100000",
        ));
}

#[test]
fn a_full_stdout_is_an_error_said_once_not_a_panic() {
    if !std::path::Path::new("/dev/full").exists() {
        return; // (Linux only: nothing to write to that fails.)
    }
    for args in [
        vec!["scenes"],
        vec!["run", "--t-end", "0.1", "--json", "--quiet"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = std::process::Command::new(common::larson_path())
            .args(&args)
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("cannot write to standard output"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(stderr.matches("error:").count(), 1, "{stderr}");
    }
}

#[test]
fn a_fixed_step_of_more_than_ten_million_steps_needs_force() {
    for dt in ["1e-300", "1e-9"] {
        larson()
            .args(["run", "--dt", dt, "--quiet"])
            .assert()
            .code(1)
            .stderr(predicate::str::contains(format!(
                "--dt = {}",
                if dt == "1e-9" { "0.000000001" } else { dt }
            )))
            .stderr(predicate::str::contains("without --force"))
            .stderr(predicate::str::contains("more than 1e7"));
    }
    // A step that needs few steps runs, with or without --force.
    larson()
        .args([
            "run", "--dt", "1e-3", "--t-end", "0.05", "--force", "--quiet",
        ])
        .assert()
        .success();
}

#[test]
fn an_ic_file_is_held_to_the_same_body_limit_as_n() {
    let dir = tempfile::tempdir().unwrap();
    let ic = dir.path().join("big.csv");
    let mut text = String::from("id,mass,x,y,z,vx,vy,vz\n");
    for i in 0..100_001u32 {
        let x = f64::from(i) * 1e-5;
        text.push_str(&format!("{i},1e-5,{x},0,0,0,0,0\n"));
    }
    std::fs::write(&ic, text).unwrap();
    larson()
        .args(["run", "--t-end", "0.01", "--quiet", "--ic"])
        .arg(&ic)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "--ic = a file of 100001 bodies is not accepted",
        ))
        .stderr(predicate::str::contains("at most 100000 bodies"));
}

#[test]
fn huge_initial_values_are_refused_by_line_and_column_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("o.rrd");
    for (row, column, shown) in [
        ("1,0.5,1e300,0,0,0,0,0", "'x'", "1e300"),
        ("1,1e308,1,0,0,0,0,0", "'mass'", "1e308"),
        ("1,0.5,1,0,0,0,-2e7,0", "'vy'", "-20000000"),
    ] {
        let ic = dir.path().join("huge.csv");
        std::fs::write(
            &ic,
            format!("id,mass,x,y,z,vx,vy,vz\n0,0.5,0,0,0,0,0,0\n{row}\n"),
        )
        .unwrap();
        let out = larson()
            .args(["run", "--t-end", "0.1", "--quiet", "--ic"])
            .arg(&ic)
            .arg("--out")
            .arg(&rrd)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{row}: {stderr}");
        assert!(
            stderr.contains("line 3") && stderr.contains(column),
            "{stderr}"
        );
        assert!(
            stderr.contains(shown) && stderr.contains("<= 1e6"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!rrd.exists());
    }
}

#[test]
fn coincident_bodies_are_refused_before_the_run_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let (ic, rrd) = (dir.path().join("two.csv"), dir.path().join("o.rrd"));
    // -0 and 0 are one position.
    std::fs::write(
        &ic,
        "id,mass,x,y,z,vx,vy,vz\n0,0.5,0.25,0,0,0,0,0\n1,0.5,1,0,0,0,0,0\n7,0.5,0.25,-0,0,0,0,0\n",
    )
    .unwrap();
    let out = larson()
        .args(["run", "--t-end", "0.1", "--quiet", "--ic"])
        .arg(&ic)
        .arg("--out")
        .arg(&rrd)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("bodies 0 and 7 are both at (0.25, 0, 0): positions must differ"),
        "{stderr}"
    );
    assert!(!rrd.exists(), "nothing is created for a refused IC file");
}

#[test]
fn a_collapsed_step_names_the_closest_pair_and_what_merging_can_do() {
    let dir = tempfile::tempdir().unwrap();
    let (ic, rrd) = (dir.path().join("close.csv"), dir.path().join("o.rrd"));
    std::fs::write(
        &ic,
        "id,mass,x,y,z,vx,vy,vz\n0,0.5,0,0,0,0,0,0\n1,0.5,1,0,0,0,0,0\n2,0.5,1e-13,0,0,0,0,0\n",
    )
    .unwrap();
    let run = |extra: &[&str]| {
        let out = larson()
            .args(["run", "--t-end", "0.1", "--quiet", "--ic"])
            .arg(&ic)
            .args(extra)
            .arg("--out")
            .arg(&rrd)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    // Merging is on by default: the hint must not ask to enable it.
    let merging = run(&[]);
    assert!(merging.contains("fell below the floor"), "{merging}");
    assert!(
        merging.contains("bodies 0 and 2 are 1.000e-13 apart, inside the capture radius (0.005)"),
        "{merging}"
    );
    assert!(!merging.contains("enable merging"), "{merging}");
    assert!(merging.contains("reads back 1 step,"), "{merging}");
    let off = run(&["--capture-radius", "0"]);
    assert!(off.contains("enable merging (--capture-radius)"), "{off}");
}

/// A command whose child starts with `signal` ignored, as a non-interactive
/// shell starts a background job (SIGINT) or `nohup` does (SIGHUP).
/// The binary with SIGHUP at its default disposition, whatever the test
/// runner inherited (under `nohup` it is ignored, and `run` rightly keeps it so).
fn with_default_sighup() -> std::process::Command {
    use std::os::unix::process::CommandExt as _;
    let mut cmd = std::process::Command::new(common::larson_path());
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            libc::signal(libc::SIGHUP, libc::SIG_DFL);
            Ok(())
        });
    }
    cmd
}

fn with_ignored(signal: libc::c_int) -> std::process::Command {
    use std::os::unix::process::CommandExt as _;
    let mut cmd = std::process::Command::new(common::larson_path());
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            libc::signal(signal, libc::SIG_IGN);
            Ok(())
        });
    }
    cmd
}

#[test]
fn a_sweep_started_with_sigint_ignored_still_stops_on_sigint() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bg.csv");
    let mut child = with_ignored(libc::SIGINT)
        .args(["sweep", "--seeds", "64", "--quiet", "--no-charts", "--out"])
        .arg(&csv)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    // SAFETY: a signal to our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("the sweep ignored SIGINT");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    use std::os::unix::process::ExitStatusExt as _;
    assert_eq!(status.signal(), Some(libc::SIGINT), "{status:?}");
}

#[test]
fn a_run_under_nohup_keeps_running_through_a_hang_up() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("nohup.rrd");
    let child = with_ignored(libc::SIGHUP)
        .args([
            "run",
            "--scene",
            "fig2",
            "--t-end",
            "50",
            "--dt",
            "1e-4",
            "--log-every",
            "50",
            "--quiet",
            "--out",
        ])
        .arg(&rrd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let pid = child.id() as i32;
    // SAFETY: signals to our own child.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGHUP) }, 0);
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert_eq!(unsafe { libc::kill(pid, libc::SIGTERM) }, 0);
    let out = child.wait_with_output().unwrap();
    // Stopped by the SIGTERM (143), not by the ignored hang-up (129).
    assert_eq!(
        out.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(larson::record::Recording::open(&rrd).unwrap().complete);
}

#[test]
fn a_run_of_minutes_says_how_long_it_will_take_and_a_short_one_does_not() {
    use std::io::BufRead as _;
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("long.rrd");
    // A fixed step of 1e-6 code units: minutes to 4 t_ff on any machine here.
    let mut child = std::process::Command::new(common::larson_path())
        .args([
            "run",
            "--dt",
            "1e-6",
            "--force",
            "--log-every",
            "10000",
            "--out",
        ])
        .arg(&rrd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut said = None;
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        let line = line.unwrap();
        if line.starts_with("estimated: about ") {
            said = Some(line);
            break;
        }
    }
    // SAFETY: a signal to our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    // (Read on, so its last words do not meet a closed pipe.)
    let rest: Vec<String> = lines.map(Result::unwrap).collect();
    assert_eq!(child.wait().unwrap().code(), Some(143), "{rest:?}");
    let said = said.expect("a run of minutes says how long it will take");
    assert!(
        said.contains(" min to go") || said.contains(" h to go"),
        "{said}"
    );
    assert!(said.contains("of 4 t_ff after"), "{said}");
    // The fixed step needs no caveat about the adaptive one.
    assert!(!said.contains("adaptive"), "{said}");

    let short = larson()
        .args(["run", "--scene", "fig2", "--t-end", "1", "--out"])
        .arg(dir.path().join("short.rrd"))
        .output()
        .unwrap();
    assert!(short.status.success());
    assert!(!String::from_utf8_lossy(&short.stderr).contains("estimated"));
}

#[test]
fn an_event_printed_by_events_is_found_again_by_its_step_or_its_pasted_time() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("fig3.rrd");
    let run = larson()
        .args([
            "run", "--scene", "fig3", "--t-end", "1.8", "--quiet", "--out",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(run.status.success());
    let events = larson()
        .arg("events")
        .arg(&rrd)
        .args(["--kind", "formed"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&events.stdout).into_owned();
    let first = text.lines().nth(1).expect("an object formed by 1.8 t_ff");
    let cols: Vec<&str> = first.split_whitespace().collect();
    let (step, time) = (cols[0], cols[1]);
    let inspect = |extra: &[&str]| {
        let out = larson()
            .arg("inspect")
            .arg(&rrd)
            .args(extra)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    // The printed time round-trips: pasted into --at it gives the event's step.
    let by_time = inspect(&["--at", time]);
    assert_eq!(by_time["step"].to_string(), step, "{first}");
    let by_step = inspect(&["--step", step]);
    assert_eq!(by_step["step"].to_string(), step);
    assert!(by_step["object_count"].as_u64().unwrap() >= 1);
    assert_eq!(by_step["time_tff"].to_string(), time);
    // events --json carries both.
    let json = larson()
        .arg("events")
        .arg(&rrd)
        .arg("--json")
        .output()
        .unwrap();
    let all: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert!(all.as_array().unwrap().iter().any(|e| {
        e["kind"] == "formed"
            && e["step"].as_u64() == step.parse().ok()
            && e["time_tff"].as_f64() == time.parse::<f64>().ok()
    }));
    // The figure of that step.
    let figs = dir.path().join("figs");
    let fig = larson()
        .arg("figure")
        .arg(&rrd)
        .args(["--step", step, "--out-dir"])
        .arg(&figs)
        .output()
        .unwrap();
    assert!(
        fig.status.success(),
        "{}",
        String::from_utf8_lossy(&fig.stderr)
    );
    // A step the cadence left out is refused, naming the nearest recorded.
    let sparse = dir.path().join("sparse.rrd");
    let run = larson()
        .args([
            "run",
            "--scene",
            "fig3",
            "--t-end",
            "1.3",
            "--quiet",
            "--log-every",
            "100",
            "--out",
        ])
        .arg(&sparse)
        .output()
        .unwrap();
    assert!(run.status.success());
    let out = larson()
        .arg("inspect")
        .arg(&sparse)
        .args(["--step", "150"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Every 100th step is recorded, and the last: the recorded steps either
    // side of 150 are 100 and 200, or the last if the run ends before 200.
    let last = larson::Recording::open(&sparse)
        .unwrap()
        .steps
        .last()
        .unwrap()
        .step;
    assert!(last > 150, "last step {last}");
    let above = last.min(200);
    assert!(
        stderr.contains("--step = 150 is not accepted")
            && stderr.contains(&format!("nearest recorded are 100 and {above}")),
        "{stderr}"
    );
    // --at and --step together are a usage error.
    let both = larson()
        .arg("inspect")
        .arg(&sparse)
        .args(["--step", "100", "--at", "0.1"])
        .output()
        .unwrap();
    assert_eq!(both.status.code(), Some(2));
}

#[test]
fn a_run_says_each_output_size_and_warns_when_its_residual_passed_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let (rrd, mcap) = (dir.path().join("s.rrd"), dir.path().join("s.mcap"));
    let run = |tolerance: &str| {
        let out = larson()
            .args(["run", "--scene", "fig2", "--tolerance", tolerance, "--out"])
            .arg(&rrd)
            .arg("--out")
            .arg(&mcap)
            .output()
            .unwrap();
        assert!(out.status.success());
        (
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (stdout, stderr) = run("1e-3");
    for path in [&rrd, &mcap] {
        let mb = std::fs::metadata(path).unwrap().len() as f64 / 1e6;
        let line = format!("recorded to {} ({mb:.1} MB)", path.display());
        assert!(stdout.contains(&line), "{line} in {stdout}");
    }
    // fig2's residual passes 1e-3 (viscosity and merging): said, not hidden.
    assert!(
        stderr.contains("warning: the energy-budget residual reached")
            && stderr.contains("above the tolerance 1e-3"),
        "{stderr}"
    );
    // And the recordings say so too, in their event logs.
    for path in [&rrd, &mcap] {
        let rec = larson::record::Recording::open(path).unwrap();
        assert_eq!(rec.warnings.len(), 1, "{}", path.display());
        assert!(rec.warnings[0].contains("above the tolerance 1e-3"));
    }
    let (_, loose) = run("1e-2");
    assert!(!loose.contains("above the tolerance"), "{loose}");
    for path in [&rrd, &mcap] {
        assert!(larson::record::Recording::open(path)
            .unwrap()
            .warnings
            .is_empty());
    }
}

#[test]
fn a_run_names_the_bound_systems_among_its_final_objects() {
    let out = larson()
        .args(["run", "--scene", "fig2", "--quiet", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ids: Vec<u64> = json["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].as_u64().unwrap())
        .collect();
    let systems = json["systems"].as_array().unwrap();
    assert!(!systems.is_empty(), "fig2 ends with bound objects");
    for s in systems {
        let members = s["members"].as_array().unwrap();
        assert!(members.len() >= 2 && s["level"].as_u64().unwrap() >= 1);
        assert!(
            members.iter().all(|m| ids.contains(&m.as_u64().unwrap())),
            "{s}"
        );
        assert!(s["energy"].as_f64().unwrap() < 0.0);
        let e = s["eccentricity"].as_f64().unwrap();
        assert!((0.0..1.0).contains(&e), "{s}");
    }
    // The text summary says the same.
    let text = larson()
        .args(["run", "--scene", "fig2", "--quiet"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert_eq!(
        text.matches("bound system: ").count(),
        systems.len(),
        "{text}"
    );
}

#[test]
fn spectrum_pools_recordings_into_bins_that_hold_every_particle() {
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<_> = ["a", "b"]
        .iter()
        .map(|s| dir.path().join(format!("{s}.rrd")))
        .collect();
    for (file, seed) in files.iter().zip(["1", "2"]) {
        let out = larson()
            .args([
                "run",
                "--scene",
                "fig2",
                "--seed",
                seed,
                "--t-end",
                "3",
                "--quiet",
                "--log-every",
                "1000",
                "--out",
            ])
            .arg(file)
            .output()
            .unwrap();
        assert!(out.status.success());
    }
    let out = larson()
        .arg("spectrum")
        .args(&files)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let bins = json["bins"].as_array().unwrap();
    let mass: u64 = bins.iter().map(|b| b["particles"].as_u64().unwrap()).sum();
    assert_eq!(mass, 300, "two runs of 150 particles, every one in a bin");
    assert_eq!(bins[0]["from"], 1);
    assert_eq!(json["recordings"].as_array().unwrap().len(), 2);
    // The truncated fit's upper mass is the cloud's; two runs are too few to
    // resample, so there is no bootstrap error.
    assert_eq!(json["fit_to"], 150);
    assert!(json["exponent_bootstrap_runs"].is_null());
    // With a chart, --json still prints JSON alone: the chart's path goes to stderr.
    let prefix = dir.path().join("chart");
    let charted = larson()
        .arg("spectrum")
        .args(&files)
        .arg("--json")
        .arg("--prefix")
        .arg(&prefix)
        .output()
        .unwrap();
    assert!(charted.status.success());
    let text = String::from_utf8_lossy(&charted.stdout);
    assert!(
        serde_json::from_str::<serde_json::Value>(&text).is_ok(),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&charted.stderr).contains("chart: "));
    assert!(prefix.with_extension("svg").exists());
    // An upper mass at or below the lower is refused, naming both.
    let bad = larson()
        .arg("spectrum")
        .args(&files)
        .args(["--fit-from", "8", "--fit-to", "8"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("--fit-to = 8 is not accepted") && stderr.contains("--fit-from = 8"),
        "{stderr}"
    );
    // A file that is not there is named.
    let missing = larson()
        .arg("spectrum")
        .arg(dir.path().join("none.rrd"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("none.rrd"));
}

/// A full disk: the error names the file, says the device is full and what
/// the file reads back to. Needs root to mount a 1 MB tmpfs (CI runs as root);
/// elsewhere it returns at once.
#[test]
fn a_full_disk_is_named_with_what_the_recording_still_holds() {
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("tiny");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs"])
        .arg(&mnt)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        return;
    }
    let mut results = Vec::new();
    for ext in ["rrd", "mcap"] {
        let path = mnt.join(format!("full.{ext}"));
        let out = larson()
            .args(["run", "--scene", "fig2", "--t-end", "3", "--quiet", "--out"])
            .arg(&path)
            .output()
            .unwrap();
        results.push((
            ext,
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        ));
        let _ = std::fs::remove_file(&path);
    }
    let _ = std::process::Command::new("umount").arg(&mnt).status();
    for (ext, code, stderr) in results {
        assert_eq!(code, Some(1), "{ext}: {stderr}");
        assert!(stderr.contains(&format!("full.{ext}")), "{ext}: {stderr}");
        assert!(
            stderr.contains("no space left on the device"),
            "{ext}: {stderr}"
        );
        assert!(
            stderr.contains("reads back") || stderr.contains("cannot be read back"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// Two outputs that resolve to one file through a link not yet pointing at
/// anything are refused, and a second run naming a file the first is
/// writing is refused while the first holds its lock; the first run's
/// recording is whole.
#[test]
fn outputs_that_are_one_file_by_a_link_or_by_another_run_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (t1, t2) = (dir.path().join("t1.rrd"), dir.path().join("t2.rrd"));
    std::os::unix::fs::symlink("t1.rrd", &t2).unwrap();
    let o = larson()
        .args(["run", "--n", "20", "--t-end", "0.1", "--quiet", "--out"])
        .arg(&t1)
        .arg("--out")
        .arg(&t2)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("are the same file"), "{stderr}");
    assert!(!t1.exists());
    // A long first run; the second starts once the first has its file.
    let same = dir.path().join("same.rrd");
    let mut first = std::process::Command::new(common::larson_path())
        .args(["run", "--scene", "fig2", "--quiet", "--out"])
        .arg(&same)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while std::fs::metadata(&same).map_or(true, |m| m.len() == 0) {
        assert!(
            started.elapsed().as_secs() < 60,
            "the first run never wrote"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = larson()
        .args(["run", "--n", "20", "--t-end", "0.1", "--quiet", "--out"])
        .arg(&same)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("another larson process is writing this file"),
        "{stderr}"
    );
    assert!(first.wait().unwrap().success());
    let rec = larson::Recording::open(&same).unwrap();
    assert!((rec.steps.last().unwrap().time_tff - 4.0).abs() < 1e-9);
}

/// Counts and sizes a user can mistype are bounded and refused by name,
/// never a panic, a hang or a machine's worth of threads: particle counts
/// that cannot add up in a merger, repeats and steps at u64::MAX, and a
/// RAYON_NUM_THREADS that would spawn 100 000 threads.
#[test]
fn unbounded_counts_are_refused_by_name_without_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let ic = dir.path().join("huge.csv");
    std::fs::write(
        &ic,
        "id,mass,x,y,z,vx,vy,vz,particles\n0,0.5,0,0,0,0,0,0,4294967295\n1,0.5,0.001,0,0,0,0,0,4294967295\n",
    )
    .unwrap();
    let o = larson()
        .args(["run", "--t-end", "0.1", "--quiet", "--ic"])
        .arg(&ic)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("column 'particles' sums to 8589934590"),
        "{stderr}"
    );
    let max = u64::MAX.to_string();
    for args in [
        vec!["bench", "scaling", "--steps", max.as_str()],
        vec!["bench", "run", "--repeats", max.as_str()],
        vec!["bench", "record", "--repeats", max.as_str()],
        vec!["bench", "precision", "--repeats", max.as_str()],
        vec!["sweep", "calibrate", "x.csv", "--resamples", max.as_str()],
    ] {
        let o = larson().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(max.as_str()) && !stderr.contains("panicked"),
            "{stderr}"
        );
    }
    let o = larson()
        .env("RAYON_NUM_THREADS", "100000")
        .args(["run", "--n", "20", "--t-end", "0.1", "--quiet"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("RAYON_NUM_THREADS = 100000 is not accepted"),
        "{stderr}"
    );
}

/// `larson ARGS… OUT`, sent SIGTERM after `after_ms`; its output once it ends,
/// asserted to have been ended by the signal's own action.
fn sigterm_after(args: &[&str], out: &std::path::Path, after_ms: u64) -> std::process::Output {
    use std::os::unix::process::ExitStatusExt;
    let child = std::process::Command::new(common::larson_path())
        .args(args)
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(after_ms));
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.signal(), Some(libc::SIGTERM), "{:?}", o.status);
    o
}

/// SIGTERM during the set-up (N = 40 000: seconds of O(N²) potential before
/// the first step) ends the run at once, by the signal's own action (a
/// handler would have let the set-up finish and exited 143 after the first
/// step), with no output file left behind (nothing had been written), and
/// says which signal it was.
#[test]
fn sigterm_during_the_set_up_ends_the_run_at_once_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.rrd");
    let args = ["run", "--n", "40000", "--t-end", "0.01", "--quiet", "--out"];
    let o = sigterm_after(&args, &out, 300);
    assert!(!out.exists());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("larson: stopped by SIGTERM before it finished"),
        "{stderr}"
    );
}

/// SIGTERM to a running sweep ends it by the signal, naming it, and says
/// that the finished rows are kept and the same command resumes.
#[test]
fn sigterm_during_a_sweep_names_the_signal_and_how_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let args = [
        "sweep",
        "--n",
        "150",
        "--t-end",
        "3",
        "--seeds",
        "40",
        "--threads",
        "1",
        "--out",
    ];
    let o = sigterm_after(&args, &out, 800);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("larson: stopped by SIGTERM: the rows of the runs that finished are in the output; the same command resumes"),
        "{stderr}"
    );
}

/// The messages of issue 31, each named by what went wrong: a FIFO given
/// as a recording is refused at once instead of blocking; a recording given
/// to `sweep merge` is not a sweep CSV; a spectrum prefix that is a folder;
/// --out three times; --min-particles above N; a tolerance of 1e300 printed
/// as 1e300.
#[test]
fn misused_inputs_get_a_message_that_names_them() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.rrd");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string; mkfifo(3) only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let expect = |args: &[&str], code: i32, want: &str| {
        let o = larson().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    };
    let p = |name: &str| dir.path().join(name).display().to_string();
    expect(&["events", &p("pipe.rrd")], 1, "not a regular file");
    expect(
        &["run", "--from", &p("pipe.rrd"), "--at", "1"],
        1,
        "not a regular file",
    );
    let rrd = p("r.rrd");
    expect(
        &[
            "run", "--n", "20", "--t-end", "0.2", "--quiet", "--out", &rrd,
        ],
        0,
        "",
    );
    expect(
        &["sweep", "merge", &rrd, "--no-charts"],
        1,
        "not a sweep CSV",
    );
    std::fs::create_dir(dir.path().join("w")).unwrap();
    expect(
        &["spectrum", &rrd, "--prefix", &format!("{}/", p("w"))],
        1,
        "--prefix",
    );
    expect(
        &[
            "run",
            "--n",
            "20",
            "--t-end",
            "0.1",
            "--quiet",
            "--out",
            &p("a.rrd"),
            "--out",
            &p("b.mcap"),
            "--out",
            &p("c.rrd"),
        ],
        1,
        "--out is accepted at most twice",
    );
    expect(
        &[
            "run",
            "--n",
            "20",
            "--t-end",
            "0.1",
            "--quiet",
            "--min-particles",
            "21",
        ],
        1,
        "--min-particles = 21 is not accepted: an integer from 2 to N = 20",
    );
    let o = larson()
        .args(["compare", &rrd, &rrd, "--tolerance", "1e300"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("1e300") && !stdout.contains("1000000000000"),
        "{stdout}"
    );
}

/// More of issue 31's messages: a branch from a run's own end with no later
/// --t-end says so (not "--t-end = 2", which was never given); a
/// --gravity-only branch names the forces, not the capture radius it also
/// changes; a huge integer is printed with every digit; and a figure of a
/// scene refuses --at and --step, which only a FILE takes, instead of
/// ignoring them.
#[test]
fn branch_and_figure_misuse_is_named_as_the_user_gave_it() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("r.rrd");
    let o = larson()
        .args(["run", "--n", "30", "--t-end", "1", "--quiet", "--out"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(o.status.success());
    let expect = |args: &[&str], code: i32, want: &str| {
        let o = larson().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    };
    let r = rrd.to_str().unwrap();
    expect(
        &["run", "--from", r, "--at", "1", "--quiet"],
        1,
        "is the run's end, so nothing is left to run",
    );
    expect(
        &[
            "run",
            "--from",
            r,
            "--at",
            "0.5",
            "--gravity-only",
            "--quiet",
        ],
        1,
        "--gravity-only",
    );
    expect(
        &["run", "--n", "18446744073709551615", "--quiet"],
        1,
        "--n = 18446744073709551615 is not accepted",
    );
    let figs = dir.path().join("figs");
    let f = figs.to_str().unwrap();
    expect(
        &["figure", "--scene", "fig2", "--at", "0.1", "--out-dir", f],
        2,
        "cannot be used with",
    );
    expect(
        &["figure", "--scene", "fig2", "--step", "3", "--out-dir", f],
        2,
        "cannot be used with",
    );
    assert!(!figs.exists());
}

/// Past a file-size limit (`ulimit -f`), a recorded run ends with an error
/// that names its output, where the run stopped and the limit, exit 1, instead of
/// SIGXFSZ ending the process with no word; and a FIFO output is said to
/// be one rather than "(0.0 kB)".
#[test]
fn a_file_size_limit_is_an_error_that_names_the_output() {
    use std::os::unix::process::CommandExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("limited.mcap");
    let mut cmd = std::process::Command::new(common::larson_path());
    cmd.args(["run", "--scene", "fig2", "--quiet", "--out"])
        .arg(&out);
    // SAFETY: setrlimit(2) in the child between fork and exec, no allocation.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: 200 * 1024,
                rlim_max: 200 * 1024,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let o = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{:?}: {stderr}", o.status);
    assert!(
        stderr.contains("limited.mcap")
            && stderr.contains("the run stopped at step")
            && stderr.contains("file-size limit of 204800 bytes"),
        "{stderr}"
    );
    // A FIFO output, drained by a reader.
    let fifo = dir.path().join("pipe.rrd");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string; mkfifo(3) only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let mut reader = std::process::Command::new("cat")
        .arg(&fifo)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let o = larson()
        .args(["run", "--n", "20", "--t-end", "0.2", "--out"])
        .arg(&fifo)
        .output()
        .unwrap();
    assert!(reader.wait().unwrap().success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("(not a regular file)") && !stdout.contains("0.0 kB"),
        "{stdout}"
    );
}

/// Under an address-space limit (`ulimit -v`) too small to read a
/// recording, every reader ends with an error that says it ran out of
/// memory reading that file, exit 1: never Rust's abort (exit 134, "memory
/// allocation of N bytes failed"). The limits are scanned from below the
/// file's size to past what reading it needs, so every place the read can
/// fail is met.
#[test]
fn out_of_memory_while_reading_is_an_error_that_names_the_file() {
    use std::os::unix::process::{CommandExt, ExitStatusExt};
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("every.rrd");
    let mcap = dir.path().join("every.mcap");
    let o = larson()
        .args([
            "run", "--scene", "fig2", "--t-end", "2.6", "--quiet", "--out",
        ])
        .arg(&rrd)
        .arg("--out")
        .arg(&mcap)
        .output()
        .unwrap();
    assert!(o.status.success());
    let (mut failed, mut read) = (0, 0);
    for file in [&rrd, &mcap] {
        let size = std::fs::metadata(file).unwrap().len();
        for mb in (0..24).map(|k| 60 + 10 * k) {
            let limit = mb * 1_000_000u64;
            let mut cmd = std::process::Command::new(common::larson_path());
            cmd.arg("inspect").arg(file);
            // SAFETY: setrlimit(2) in the child between fork and exec, no allocation.
            unsafe {
                cmd.pre_exec(move || {
                    let l = libc::rlimit {
                        rlim_cur: limit,
                        rlim_max: limit,
                    };
                    if libc::setrlimit(libc::RLIMIT_AS, &l) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
            let Ok(o) = cmd.output() else {
                continue; // too little even to start the binary
            };
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(
                o.status.signal(),
                None,
                "{} ({size} bytes) at {mb} MB: {stderr}",
                file.display()
            );
            match o.status.code() {
                Some(0) => read += 1,
                Some(1) => {
                    failed += 1;
                    assert!(
                        stderr.contains("out of memory while reading")
                            && stderr.contains(file.to_str().unwrap()),
                        "{mb} MB: {stderr}"
                    );
                }
                other => panic!("{mb} MB: exit {other:?}: {stderr}"),
            }
        }
    }
    assert!(failed > 0 && read > 0, "failed {failed}, read {read}");
}

/// `events --json` holds the events the text lists, in the same order, for
/// every `--kind`: fig2 to 3.1 t_ff has mergers, objects formed and a binary.
#[test]
fn events_json_holds_the_same_events_as_the_text() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("e.rrd");
    let o = larson()
        .args([
            "run",
            "--scene",
            "fig2",
            "--t-end",
            "3.1",
            "--log-every",
            "100",
            "--quiet",
            "--out",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(o.status.success());
    for kind in [None, Some("merge"), Some("formed"), Some("systems")] {
        let with = |json: bool| {
            let mut c = larson();
            c.arg("events").arg(&rrd);
            if let Some(k) = kind {
                c.args(["--kind", k]);
            }
            if json {
                c.arg("--json");
            }
            let o = c.output().unwrap();
            assert!(o.status.success());
            String::from_utf8(o.stdout).unwrap()
        };
        let text: Vec<(u64, String)> = with(false)
            .lines()
            .skip(1)
            .map(|l| {
                let cols: Vec<&str> = l.split_whitespace().collect();
                (cols[0].parse().unwrap(), cols[2].to_string())
            })
            .collect();
        let json: Vec<serde_json::Value> = serde_json::from_str(&with(true)).unwrap();
        let json: Vec<(u64, String)> = json
            .iter()
            .map(|e| {
                let kind = e["kind"].as_str().unwrap();
                // The text's kind column is the first word ("binary formed": "binary").
                let first = kind.split(' ').next().unwrap().to_string();
                (e["step"].as_u64().unwrap(), first)
            })
            .collect();
        assert!(!text.is_empty(), "{kind:?}");
        assert_eq!(text, json, "{kind:?}");
        if kind.is_none() {
            assert!(text.iter().any(|(_, k)| k == "binary"), "{text:?}");
            assert!(text.iter().any(|(_, k)| k == "merge"), "{text:?}");
        }
    }
}

/// `--connect` to what is not a viewer's URL, or to a port where nothing
/// listens, is refused before anything is written: exit 1, the reason named,
/// no `--out` left behind (the streaming itself is checked against a real
/// Rerun server by `scripts/check_connect.sh` in `.ci/run`).
#[test]
fn connect_refuses_a_bad_url_and_a_viewer_that_is_not_there() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.rrd");
    // A port nothing listens on: bound, then released.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    for (url, want) in [
        ("nonsense".to_string(), "a Rerun viewer's gRPC proxy URL"),
        (
            format!("rerun+http://127.0.0.1:{port}/proxy"),
            "nothing listens there",
        ),
    ] {
        let o = larson()
            .args([
                "run",
                "--n",
                "40",
                "--t-end",
                "0.5",
                "--quiet",
                "--connect",
                &url,
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{url}: {stderr}");
        assert!(
            stderr.contains(want) && stderr.contains("--connect"),
            "{url}: {stderr}"
        );
        assert!(!out.exists(), "{url}: {} left behind", out.display());
    }
}
