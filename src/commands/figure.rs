//! `larson figure`: everything is checked and every picture's bodies are
//! gathered (from the recording, or by running the scene) before a file is written.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context;
use larson::physics::bodies::Bodies;
use larson::physics::observer::SnapshotsAt;
use larson::physics::run::{self, RunOptions};
use larson::physics::scenes::Scene;
use larson::render::figure::{self, Figure, FigureBody, View};
use larson::{Error, InitialConditions, Simulation};

use crate::cli::FigureArgs;

fn views(xz: bool) -> Vec<View> {
    if xz {
        vec![View::Xy, View::Xz]
    } else {
        vec![View::Xy]
    }
}

fn check_extent(extent: Option<f64>) -> anyhow::Result<()> {
    if let Some(e) = extent {
        if !(e > 0.0 && e <= 1000.0) {
            return Err(Error::invalid(
                "--extent",
                e,
                "a half-width from 0 to 1000 R0 (0 excluded)",
            )
            .into());
        }
    }
    Ok(())
}

fn finish(mut fig: Figure, extent: Option<f64>) -> Figure {
    fig.extent = extent.unwrap_or_else(|| figure::auto_extent(&fig.bodies, &fig.views));
    fig
}

/// The share of the particles a recording's default frame holds (with every
/// merged body).
const FRAME_SHARE: f64 = 0.9;

fn from_bodies(b: &Bodies) -> Vec<FigureBody> {
    (0..b.len())
        .map(|i| FigureBody {
            position: b.pos[i].to_array(),
            particles: b.particles[i],
        })
        .collect()
}

/// (file stem, figure) for each picture of a recording at `--at`.
fn from_recording(path: &Path, args: &FigureArgs) -> anyhow::Result<Vec<(String, Figure)>> {
    let rec = crate::commands::open_recording(path)?;
    let step = match args.step {
        Some(step) => rec.step(step)?,
        None => rec.at(args
            .at
            .unwrap_or_else(|| rec.steps.last().map_or(0.0, |s| s.time_tff)))?,
    };
    if step.gas_positions.len() != step.gas {
        anyhow::bail!(
            "{}: step {} holds {} gas particles but no positions for them",
            path.display(),
            step.step,
            step.gas
        );
    }
    let mut bodies: Vec<FigureBody> = step
        .gas_positions
        .iter()
        .map(|&p| FigureBody {
            position: p,
            particles: 1,
        })
        .collect();
    bodies.extend(step.bodies.iter().map(|b| FigureBody {
        position: b.position,
        particles: b.particles,
    }));
    let (alpha, beta) = rec
        .params
        .as_ref()
        .map_or((f64::NAN, f64::NAN), |p| (p.params.alpha, p.params.beta));
    let stem = path
        .file_stem()
        .map_or("figure".into(), |s| s.to_string_lossy().to_string());
    let fig = Figure {
        bodies,
        alpha,
        beta,
        time_tff: step.time_tff,
        views: views(args.xz),
        extent: 0.0,
    };
    // Framed on the action by default: every merged body and 90 % of the
    // particles, not the farthest escaped one (--extent chooses another).
    let mut fig = fig;
    fig.extent = args
        .extent
        .unwrap_or_else(|| figure::action_extent(&fig.bodies, &fig.views, FRAME_SHARE));
    // Named by step: two steps never share a name (times to two decimals did).
    Ok(vec![(format!("{stem}-step{}", step.step), fig)])
}

/// (file stem, figure) for each caption time of a fresh scene run.
fn from_scene(name: &str, args: &FigureArgs) -> anyhow::Result<Vec<(String, Figure)>> {
    let (scene, seed) = Scene::find(name)?;
    let params = scene.params(seed);
    let mut sim = Simulation::new(params.clone(), InitialConditions::Sphere)?;
    let mut snaps = SnapshotsAt::new(scene.times_tff);
    run::run(
        &mut sim,
        &mut (),
        RunOptions {
            snapshots: Some(&mut snaps),
            ..Default::default()
        },
    )
    .with_context(|| format!("running {name}"))?;
    Ok(snaps
        .taken
        .iter()
        .map(|(t, b)| {
            // Fig. 1c: the XZ view at 4.2 t_ff.
            let xz = args.xz || (scene.name == "fig1" && (t - 4.2).abs() < 1e-6);
            let fig = Figure {
                bodies: from_bodies(b),
                alpha: params.alpha,
                beta: params.beta,
                time_tff: *t,
                views: views(xz),
                extent: 0.0,
            };
            (format!("{name}-t{t:.1}"), finish(fig, args.extent))
        })
        .collect())
}

pub fn figure(args: FigureArgs) -> anyhow::Result<ExitCode> {
    check_extent(args.extent)?;
    let jobs = match (&args.file, &args.scene) {
        (Some(file), _) => from_recording(file, &args)?,
        (None, Some(scene)) => from_scene(scene, &args)?,
        (None, None) => anyhow::bail!("give a recording FILE or --scene figN"),
    };
    let dir = crate::commands::deprecated(None, args.old_out.clone(), "--out DIR", "--out-dir DIR")
        .unwrap_or_else(|| args.out_dir.clone());
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create --out-dir {}", dir.display()))?;
    for (stem, fig) in jobs {
        let base = dir.join(&stem);
        // (Appended, not `with_extension`: the stem holds a dot, `fig3-t1.57`.)
        let replaced = [".svg", ".png"].iter().any(|ext| {
            let mut name = base.clone().into_os_string();
            name.push(ext);
            std::path::Path::new(&name).exists()
        });
        let r = figure::render(&base, &fig)?;
        out!(
            "{} and {}{}: t = {:.2} t_ff, {} bodies, {} dots drawn per view, half-width {} R0 (--extent R to choose another)",
            r.svg.display(),
            r.png.display(),
            if replaced { " (replaced)" } else { "" },
            fig.time_tff,
            fig.bodies.len(),
            r.dots_per_view
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("/"),
            fig.extent
        );
    }
    Ok(ExitCode::SUCCESS)
}
