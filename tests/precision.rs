//! Speed against accuracy: `--integrator auto`'s choice, and the
//! work-precision chart end to end (`larson bench precision`).

mod common;
use common::larson;

use larson::physics::initial;
use larson::physics::integrator::Integrator;
use larson::studies::precision::{self, Method, Problem};
use larson::{InitialConditions, Params};
use predicates::prelude::*;

#[test]
fn auto_picks_leapfrog_with_gas_and_ias15_only_for_tight_gravity_tolerances() {
    for tolerance in [1e-1, 1e-3, 1e-9] {
        assert_eq!(
            Integrator::Auto.resolve(true, 0.05, tolerance),
            Integrator::Leapfrog
        );
    }
    assert_eq!(
        Integrator::Auto.resolve(false, 0.05, 1e-3),
        Integrator::Leapfrog
    );
    for tolerance in [1e-7, 1e-9, 1e-14] {
        assert_eq!(
            Integrator::Auto.resolve(false, 0.05, tolerance),
            Integrator::Ias15
        );
    }
    // IAS15's ε tightens with the tolerance, within the charted range.
    let eps: Vec<f64> = [1e-6, 1e-9, 1e-12, 1e-20]
        .iter()
        .map(|&t| larson::physics::integrator::ias15_epsilon_for(t))
        .collect();
    assert!(eps.windows(2).all(|w| w[1] <= w[0]), "{eps:?}");
    assert!(eps.iter().all(|&e| (1e-6..=0.1).contains(&e)), "{eps:?}");
    // A method asked for by name is never replaced.
    assert_eq!(
        Integrator::Euler.resolve(false, 0.05, 1e-9),
        Integrator::Euler
    );
}

/// The chart's gravity-only problem: the Plummer sphere of docs/ic, ε = 0.01, to t = 2.
fn plummer_problem(tolerance: f64) -> Problem {
    let mut params = Params::default().gravity_only();
    params.capture_radius = 0.0;
    params.softening = 0.01;
    params.t_end_tff = larson::physics::units::code_to_tff(2.0);
    params.tolerance = tolerance;
    Problem {
        label: "plummer".into(),
        params,
        ic: InitialConditions::Bodies(initial::plummer(150, 1)),
    }
}

#[test]
fn auto_meets_a_tight_tolerance_where_leapfrog_at_the_same_eta_does_not() {
    let tolerance = 1e-7;
    let problem = plummer_problem(tolerance);
    let (auto, _) = precision::run_once(&problem, problem.params.clone()).unwrap();
    let leapfrog = Method::Leapfrog.configure(&problem.params, problem.params.step_control.eta);
    let (cheap, _) = precision::run_once(&problem, leapfrog).unwrap();
    eprintln!("auto: {:.3e}; leapfrog: {:.3e}", auto.error, cheap.error);
    assert!(
        auto.error <= tolerance,
        "auto: {:.3e} > {tolerance:e}",
        auto.error
    );
    assert!(
        cheap.error > tolerance,
        "leapfrog alone would do: {:.3e}",
        cheap.error
    );
}

#[test]
fn bench_precision_writes_csv_chart_and_recording() {
    let dir = tempfile::tempdir().unwrap();
    let ic = dir.path().join("plummer.csv");
    initial::write_csv(&ic, &initial::plummer(30, 2)).unwrap();
    let prefix = dir.path().join("out/p");
    larson()
        .args(["bench", "precision", "--ic"])
        .arg(&ic)
        .args([
            "--gravity-only",
            "--softening",
            "0.05",
            "--t-end-code",
            "0.2",
        ])
        .args([
            "--methods",
            "leapfrog,rk4,leapfrog-fixed",
            "--eta",
            "0.2,0.1",
            "--dt",
            "0.01",
        ])
        .args(["--repeats", "1", "--prefix"])
        .arg(&prefix)
        .assert()
        .success()
        .stdout(predicate::str::contains("wrote"));
    let mut csv = csv::Reader::from_path(prefix.with_extension("csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    for column in [
        "method",
        "param",
        "wall_secs",
        "error",
        "objects",
        "largest_share",
        "outcome",
    ] {
        assert!(
            header.iter().any(|h| h == column),
            "no column {column}: {header:?}"
        );
    }
    let rows: Vec<precision::Row> = csv.deserialize().map(Result::unwrap).collect();
    let methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
    assert_eq!(
        methods,
        ["leapfrog", "leapfrog", "rk4", "rk4", "leapfrog-fixed"]
    );
    assert!(rows
        .iter()
        .all(|r| r.outcome == "ok" && r.error > 0.0 && r.wall_secs > 0.0));
    // Tighter η, smaller error; RK4 beats leapfrog at the same η.
    assert!(rows[1].error < rows[0].error && rows[3].error < rows[1].error);
    for ext in ["svg", "png"] {
        assert!(std::fs::metadata(prefix.with_extension(ext)).unwrap().len() > 1000);
    }
    let paths = larson::record::rerun::reader::entity_paths(&prefix.with_extension("rrd")).unwrap();
    for m in ["leapfrog", "rk4", "leapfrog-fixed"] {
        assert!(
            paths.contains(&format!("/precision/{m}/curve")),
            "{paths:?}"
        );
        assert!(paths.contains(&format!("/precision/{m}/runs")), "{paths:?}");
    }
}

#[test]
fn bench_precision_refuses_bad_input_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("p");
    let ic = dir.path().join("plummer.csv");
    initial::write_csv(&ic, &initial::plummer(10, 2)).unwrap();
    for (args, message) in [
        (vec!["--ic", ic.to_str().unwrap()], "--ic needs --t-end"),
        (
            vec!["--methods", "verlet"],
            "possible values: euler, leapfrog-fixed",
        ),
        (vec!["--eta", "0"], "--eta = 0 is not accepted"),
        (vec!["--scene", "fig9"], "fig9"),
        (vec!["--repeats", "0"], "--repeats = 0"),
    ] {
        larson()
            .args(["bench", "precision"])
            .args(&args)
            .arg("--prefix")
            .arg(&prefix)
            .assert()
            .failure()
            .stderr(predicate::str::contains(message));
        assert!(
            !prefix.with_extension("csv").exists(),
            "{args:?} left a CSV"
        );
    }
}
