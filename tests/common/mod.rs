//! Shared helpers of the integration tests (`tests/common/mod.rs`, so cargo
//! does not build it as a test binary of its own).
#![allow(dead_code)]

use std::path::PathBuf;

use assert_cmd::Command;

use larson::physics::observer::EventLog;
use larson::physics::run::{self, RunOptions, Summary};
use larson::physics::scenes::Scene;
use larson::{InitialConditions, Params, Simulation};

/// The parameters of a named scene.
pub fn scene(name: &str) -> Params {
    let (s, seed) = Scene::find(name).unwrap();
    s.params(seed)
}

/// Runs to the end, collecting the events.
pub fn run_to_end(params: Params) -> (Simulation, Summary, EventLog) {
    let mut sim = Simulation::new(params, InitialConditions::Sphere).unwrap();
    let mut log = EventLog::default();
    let summary = run::run(&mut sim, &mut log, RunOptions::default()).unwrap();
    (sim, summary, log)
}

/// The `larson` binary, as a command to run.
pub fn larson() -> Command {
    Command::cargo_bin("larson").unwrap()
}

/// The path of the `larson` binary (for `std::process::Command` and scripts).
pub fn larson_path() -> PathBuf {
    assert_cmd::cargo::cargo_bin("larson")
}

/// Runs `larson` with `args`, which must succeed (the test fails with its
/// stderr otherwise), and parses its stdout as JSON.
pub fn json_of(args: &[&str]) -> serde_json::Value {
    let out = larson().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "larson {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}
