//! Where the scheme fails, and the guards: a non-finite state stops the run
//! with an error naming the step and the body, and nothing non-finite reaches
//! a recording, which is still closed properly.

use glam::DVec3;
use larson::bodies::Bodies;
use larson::integrator::StepSize;
use larson::params::ForceSwitches;
use larson::record::{RecordOptions, Recording, RerunRecorder};
use larson::{Error, InitialConditions, Params, Simulation};

/// Two bodies flying head-on through each other with every force off land on
/// the same point at step 2 (0.25 − 2 × 0.125 = 0 exactly); the pair direction
/// d/|d| is then 0/0, and the velocities go non-finite.
#[test]
fn a_non_finite_state_stops_the_run_naming_step_and_body_and_the_recording_stays_clean() {
    let mut b = Bodies::default();
    b.push(
        0,
        0.5,
        DVec3::new(0.25, 0.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.0),
        1,
    );
    b.push(
        1,
        0.5,
        DVec3::new(-0.25, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        1,
    );
    let params = Params {
        alpha: 0.0,
        capture_radius: 0.0,
        step_size: StepSize::Fixed(0.125),
        t_end_tff: 2.0,
        forces: ForceSwitches {
            gravity: false,
            pressure: true,
            viscosity: false,
        },
        ..Params::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.rrd");
    let mut sim = Simulation::new(params, InitialConditions::Bodies(b)).unwrap();
    let mut rec = RerunRecorder::create(&path, "nan", RecordOptions::default()).unwrap();
    let err = larson::run::run(&mut sim, &mut rec, Default::default()).unwrap_err();
    match &err {
        Error::NonFinite {
            step, id, quantity, ..
        } => {
            assert_eq!(*step, 2);
            assert!(*id <= 1);
            assert_eq!(*quantity, "velocity");
        }
        other => panic!("expected a non-finite error, got {other}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("step 2") && msg.contains("body"), "{msg}");
    let back = Recording::open(&path).unwrap();
    assert!(back.complete, "closed on the error path");
    assert_eq!(
        back.steps.iter().map(|s| s.step).collect::<Vec<_>>(),
        vec![0, 1],
        "the bad step is not recorded"
    );
    assert!(back.steps.iter().all(|s| s.time_tff.is_finite()));
}
