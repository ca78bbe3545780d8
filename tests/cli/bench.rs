//! `larson bench`: each benchmark reports what it measures, in JSON.

use crate::common;
use crate::common::larson;
use predicates::prelude::*;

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
fn bench_active_gravity_times_every_fraction_and_refuses_a_fraction_outside_0_1() {
    let out = larson()
        .args([
            "bench",
            "active-gravity",
            "--n",
            "200",
            "--fractions",
            "0.1,1",
            "--secs",
            "0.01",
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
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    assert_eq!(rows[0]["active"], 20);
    assert_eq!(rows[1]["active"], 200);
    for r in rows {
        for k in [
            "full_direct_ms",
            "active_rows_ms",
            "accelerations_of_ms",
            "full_tree_ms",
            "tree_of_ms",
        ] {
            assert!(r[k].as_f64().unwrap() > 0.0, "{k} in {r}");
        }
    }
    assert!(
        v["crossovers"][0]["fraction"].as_f64().unwrap() > 0.0,
        "{v}"
    );
    larson()
        .args(["bench", "active-gravity", "--fractions", "0"])
        .assert()
        .failure()
        .stderr(predicate::str::contains("--fractions 0 is not accepted"));
}
