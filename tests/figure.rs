//! `larson figure`: a rendered figure is a non-empty image whose drawn dot
//! count equals the body count; bad input is refused with one line, no files.

mod common;
use common::larson;

use std::path::Path;

use larson::physics::run::{self, RunOptions};
use larson::record::Recording;
use larson::render::figure::{self, Figure, FigureBody, View};
use larson::{InitialConditions, Params, Simulation};
use predicates::prelude::*;

fn circles(svg: &Path) -> usize {
    std::fs::read_to_string(svg)
        .unwrap()
        .matches("<circle")
        .count()
}

#[test]
fn every_body_is_drawn_once_per_view() {
    let params = Params {
        n: 100,
        alpha: 0.35,
        beta: 0.19,
        t_end_tff: 3.0,
        ..Params::default()
    };
    let mut sim = Simulation::new(params, InitialConditions::Sphere).unwrap();
    run::run(&mut sim, &mut (), RunOptions::default()).unwrap();
    let b = sim.bodies();
    assert!(b.particles.iter().any(|&p| p > 1), "no merged body to draw");
    let bodies: Vec<FigureBody> = (0..b.len())
        .map(|i| FigureBody {
            position: b.pos[i].to_array(),
            particles: b.particles[i],
        })
        .collect();
    let views = vec![View::Xy, View::Xz];
    let fig = Figure {
        extent: figure::auto_extent(&bodies, &views),
        bodies,
        alpha: 0.35,
        beta: 0.19,
        time_tff: sim.time_tff(),
        views,
    };
    let dir = tempfile::tempdir().unwrap();
    let r = figure::render(&dir.path().join("fig1-t3.0"), &fig).unwrap();
    assert_eq!(r.dots_per_view, vec![b.len(), b.len()]);
    assert_eq!(circles(&r.svg), 2 * b.len());
    let png = std::fs::read(&r.png).unwrap();
    assert!(
        png.len() > 1000 && png.starts_with(b"\x89PNG"),
        "{} bytes",
        png.len()
    );
}

/// Records fig1 to `t_end` (t_ff) as `dir/fig1.rrd`.
fn record_fig1(dir: &std::path::Path, t_end: &str) -> std::path::PathBuf {
    let rec = dir.join("fig1.rrd");
    larson()
        .args([
            "run", "--scene", "fig1", "--t-end", t_end, "--quiet", "--out",
        ])
        .arg(&rec)
        .assert()
        .success();
    rec
}

#[test]
fn a_figure_from_a_recording_draws_every_body_at_that_time() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record_fig1(dir.path(), "1.5");
    let out = dir.path().join("figs");
    larson()
        .arg("figure")
        .arg(&rec)
        .args(["--at", "1.2", "--out-dir"])
        .arg(&out)
        .assert()
        .success();
    let step = Recording::open(&rec).unwrap().at(1.2).unwrap().clone();
    let name = format!("fig1-t{:.2}", step.time_tff);
    let svg = out.join(format!("{name}.svg"));
    assert_eq!(circles(&svg), step.gas + step.bodies.len());
    assert!(
        std::fs::metadata(out.join(format!("{name}.png")))
            .unwrap()
            .len()
            > 1000
    );
}

#[test]
fn a_time_outside_the_recording_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let rec = record_fig1(dir.path(), "0.2");
    let out = dir.path().join("figs");
    larson()
        .arg("figure")
        .arg(&rec)
        .args(["--at", "3", "--out-dir"])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--at = 3 is not accepted"))
        .stderr(predicate::str::contains("within the recording"))
        .stderr(predicate::str::contains("panicked").not());
    assert!(!out.exists());
}

#[test]
fn an_unknown_scene_or_a_missing_file_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    larson()
        .args(["figure", "--scene", "fig9", "--out-dir"])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("invalid value 'fig9'"))
        .stderr(predicate::str::contains("fig1"));
    larson()
        .arg("figure")
        .arg(dir.path().join("missing.rrd"))
        .arg("--out-dir")
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("missing.rrd"))
        .stderr(predicate::str::contains("cannot open"));
    assert!(!out.exists());
}

#[test]
fn an_extent_beyond_1000_r0_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    larson()
        .args([
            "figure",
            "--scene",
            "fig1",
            "--extent",
            "1e300",
            "--out-dir",
        ])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("--extent = "))
        .stderr(predicate::str::contains("from 0 to 1000 R0"));
    assert!(!out.exists());
}
