//! Rerun recordings: written by a run, read back with the rerun crate's own
//! decoder, and asserted on decoded content (never on bytes).

mod common;

use std::path::Path;

use larson::record::{RecordOptions, Recording, RerunRecorder};
use larson::recorder::{EventLog, Recorder};
use larson::run::{self, Summary};
use larson::{InitialConditions, Params, Simulation};

struct Both(RerunRecorder, EventLog);

impl Recorder for Both {
    fn start(&mut self, sim: &Simulation) -> larson::Result<()> {
        self.0.start(sim)?;
        self.1.start(sim)
    }
    fn record(&mut self, sim: &Simulation) -> larson::Result<()> {
        self.0.record(sim)?;
        self.1.record(sim)
    }
    fn finish(&mut self, sim: &Simulation) -> larson::Result<()> {
        self.0.finish(sim)?;
        self.1.finish(sim)
    }
}

fn record(params: Params, path: &Path) -> (Summary, EventLog, u64) {
    let mut sim = Simulation::new(params, InitialConditions::Sphere).unwrap();
    let rrd = RerunRecorder::create(path, "test", RecordOptions::default()).unwrap();
    let mut both = Both(rrd, EventLog::default());
    let summary = run::run(&mut sim, &mut both, Default::default()).unwrap();
    (summary, both.1, sim.step_count())
}

fn check_scene(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{name}.rrd"));
    let params = common::scene(name);
    let n = params.n as u32;
    let (summary, log, steps) = record(params, &path);
    let rec = Recording::open(&path).unwrap();
    assert!(rec.complete, "the file has its footer");
    assert_eq!(
        rec.steps.len() as u64,
        steps + 1,
        "every step and the initial state are recorded"
    );

    // The object count and largest share at the end equal the run's own summary.
    let end = rec.inspect(summary.time_tff).unwrap();
    assert_eq!(end.step, steps);
    assert_eq!(end.object_count, summary.object_count);
    assert_eq!(end.largest_share, summary.largest_share);
    let ours: Vec<(u32, u32)> = summary
        .objects
        .iter()
        .map(|o| (o.id, o.particles))
        .collect();
    let recorded: Vec<(u32, u32)> = end.objects.iter().map(|o| (o.id, o.particles)).collect();
    assert_eq!(recorded, ours);
    assert!(summary.mergers > 0);

    // The recorded events are exactly the simulation's.
    assert_eq!(rec.events, log.events);

    // Every particle is somewhere at every recorded step; radii grow with mass.
    for s in &rec.steps {
        let merged: u32 = s.bodies.iter().map(|b| b.particles).sum();
        assert_eq!(s.gas as u32 + merged, n, "step {}", s.step);
        let mut by_size: Vec<(u32, f64)> =
            s.bodies.iter().map(|b| (b.particles, b.radius)).collect();
        by_size.sort_by_key(|a| a.0);
        for w in by_size.windows(2) {
            if w[1].0 > w[0].0 {
                assert!(
                    w[1].1 > w[0].1,
                    "step {}: radius does not grow with mass: {w:?}",
                    s.step
                );
            }
        }
    }
    let params = rec.params.as_ref().unwrap();
    assert_eq!(params.params.alpha, common::scene(name).alpha);
    assert_eq!(params.larson_version, env!("CARGO_PKG_VERSION"));
}

#[test]
fn fig1_recording_holds_what_the_run_did() {
    check_scene("fig1");
}

#[test]
fn fig2_recording_holds_what_the_run_did() {
    check_scene("fig2");
}

fn short_recording(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("short.rrd");
    record(
        Params {
            t_end_tff: 2.3,
            ..common::scene("fig2")
        },
        &path,
    );
    path
}

#[test]
fn a_truncated_recording_yields_what_it_holds_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let path = short_recording(dir.path());
    let full = Recording::open(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let part = Recording::open(&cut).unwrap();
    assert!(!part.complete);
    assert!(
        part.params.is_some(),
        "the parameters sit at the head of the file"
    );
    assert!(!part.steps.is_empty() && part.steps.len() < full.steps.len());
    // What it holds matches the full file step for step.
    for s in &part.steps {
        let f = full.steps.iter().find(|x| x.step == s.step).unwrap();
        assert_eq!(s, f);
    }
}

#[test]
fn bad_recordings_are_refused_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.rrd");
    let err = Recording::open(&missing).unwrap_err().to_string();
    assert!(err.contains("cannot open"), "{err}");

    let text = dir.path().join("notes.rrd");
    std::fs::write(&text, "this is not a recording at all\n").unwrap();
    let err = Recording::open(&text).unwrap_err().to_string();
    assert!(err.contains("not a recording"), "{err}");

    // Corrupt 64 bytes at 19 places: an error or a partial read that says so, never a panic.
    let path = short_recording(dir.path());
    let mut bytes = std::fs::read(&path).unwrap();
    let n = bytes.len();
    for k in 1..20 {
        for b in &mut bytes[n * k / 20..n * k / 20 + 64] {
            *b ^= 0x5a;
        }
    }
    let bad = dir.path().join("corrupt.rrd");
    std::fs::write(&bad, &bytes).unwrap();
    match Recording::open(&bad) {
        Ok(r) => {
            assert!(
                !r.complete,
                "corruption must not pass as a complete recording"
            );
            assert!(
                r.problem.as_deref().unwrap().contains("corrupt"),
                "{:?}",
                r.problem
            );
        }
        Err(e) => assert!(e.to_string().contains("corrupt"), "{e}"),
    }

    let rec = Recording::open(&path).unwrap();
    let err = rec.inspect(7.0).unwrap_err().to_string();
    assert!(
        err.contains("--at = 7") && err.contains("within the recording"),
        "{err}"
    );
}
