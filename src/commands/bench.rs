//! `larson bench`: timings for the closing notes and docs/, never for tests.

use std::process::ExitCode;

use larson::physics::forces::gravity::{self, Kernel};
use larson::physics::run::{self, Cores, RunOptions};
use larson::physics::scenes::Scene;
use larson::studies::bench;
use larson::{InitialConditions, Simulation};
use serde_json::json;
use std::time::Instant;

use larson::record::{self, RecordOptions};

fn tempfile_dir() -> anyhow::Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("larson-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

use crate::cli::{BenchArgs, BenchCommand};

mod active;

pub fn bench(args: BenchArgs) -> anyhow::Result<ExitCode> {
    match args.what {
        BenchCommand::Precision(args) => return super::precision::precision(*args),
        BenchCommand::Forces {
            n,
            secs,
            kernel,
            parallel_from,
            json,
        } => forces(&n, secs, kernel, parallel_from, json)?,
        BenchCommand::Scaling {
            n,
            theta,
            steps,
            prefix,
        } => scaling(&n, theta, steps as usize, &prefix)?,
        BenchCommand::Neighbours { n, secs, json } => neighbours(&n, secs, json)?,
        BenchCommand::ActiveGravity {
            n,
            fractions,
            secs,
            kernel,
            json,
        } => {
            check_timing_args(&n, secs)?;
            active::active_gravity(&n, &fractions, secs, kernel, json)?
        }
        BenchCommand::Record {
            scene,
            repeats,
            no_force_diagnostics,
            format,
            json,
        } => record_cost(&scene, repeats, !no_force_diagnostics, format, json)?,
        BenchCommand::Blocks {
            scene,
            n,
            t_end,
            json,
        } => blocks(&scene, n, t_end, json)?,
        BenchCommand::Run {
            scene,
            repeats,
            json,
        } => whole_runs(&scene, repeats, json)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// `larson bench forces`: the gravity's time per pair at each N.
fn forces(
    n: &[usize],
    secs: f64,
    kernel: Option<Kernel>,
    parallel_from: Option<usize>,
    json: bool,
) -> anyhow::Result<()> {
    check_timing_args(n, secs)?;
    let kernel = kernel.unwrap_or_else(Kernel::detect);
    anyhow::ensure!(
        kernel.available(),
        "--kernel {} is not accepted on this CPU: it lacks the instructions (use scalar)",
        kernel.name()
    );
    let parallel_from = parallel_from.unwrap_or(gravity::PARALLEL_MIN_N);
    let timings: Vec<_> = n
        .iter()
        .map(|&k| bench::gravity_ns_per_pair(k, secs, kernel, parallel_from))
        .collect();
    if json {
        out!("{}", serde_json::to_string_pretty(&timings)?);
        return Ok(());
    }
    out!(
        "{:>7} {:>12} {:>12} {:>14} {:>12} {:>8}",
        "N",
        "pairs",
        "ns/pair",
        "forces only",
        "kernel",
        "threads"
    );
    for t in &timings {
        let threads = if t.blocked { t.threads } else { 1 };
        out!(
            "{:>7} {:>12} {:>12.3} {:>14.3} {:>12} {:>8}",
            t.n,
            t.pairs,
            t.ns_per_pair,
            t.ns_per_pair_forces,
            t.kernel.name(),
            threads
        );
    }
    Ok(())
}

/// `larson bench neighbours`: the neighbour search, brute force and tree, at each N.
fn neighbours(n: &[usize], secs: f64, json: bool) -> anyhow::Result<()> {
    check_timing_args(n, secs)?;
    let rows: Vec<_> = n
        .iter()
        .map(|&k| larson::studies::bench::neighbour_search_us(k, secs))
        .collect();
    if json {
        out!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    out!(
        "{:>7} {:>16} {:>10} {:>12}   the k = 1 pass alone by path, µs",
        "N",
        "brute force µs",
        "tree µs",
        "runs use"
    );
    for r in &rows {
        let paths: Vec<String> = r
            .paths
            .iter()
            .map(|(name, us)| format!("{name} {us:.1}"))
            .collect();
        out!(
            "{:>7} {:>16.1} {:>10.1} {:>12}   {}",
            r.n,
            r.brute_force_us,
            r.tree_us,
            r.used,
            paths.join(", ")
        );
    }
    Ok(())
}

/// The medians over the repeats of `bench record`: unrecorded and recorded
/// runs, wall and CPU time (all threads, and the simulation thread's).
struct RecordCost {
    plain: f64,
    recorded: f64,
    plain_cpu: f64,
    recorded_cpu: f64,
    plain_thread_cpu: f64,
    sim_thread_cpu: f64,
    /// The recording's size.
    bytes: u64,
}

/// `larson bench record`: the cost of recording a scene, against the same
/// run unrecorded.
fn record_cost(
    scene: &str,
    repeats: u64,
    force_diagnostics: bool,
    format: record::Format,
    json: bool,
) -> anyhow::Result<()> {
    anyhow::ensure!(repeats >= 1, "--repeats = 0 is not accepted: at least 1");
    let c = measure_record_cost(scene, repeats, force_diagnostics, format)?;
    let format = format.name();
    let (p, r, pc, rc) = (c.plain, c.recorded, c.plain_cpu, c.recorded_cpu);
    let (own, plain_own, bytes) = (c.sim_thread_cpu, c.plain_thread_cpu, c.bytes);
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "scene": scene, "unrecorded_secs": p, "recorded_secs": r,
                "ratio": r / p, "file_bytes": bytes, "force_diagnostics": force_diagnostics,
                "format": format, "unrecorded_cpu_secs": pc, "recorded_cpu_secs": rc,
                "cpu_ratio": rc / pc, "recorded_simulation_thread_cpu_secs": own,
                "unrecorded_simulation_thread_cpu_secs": plain_own,
            }))?
        );
        return Ok(());
    }
    out!(
        "{scene} ({format}): unrecorded {p:.3} s, recorded every step {r:.3} s, ratio {:.2}x, file {:.1} MB{}",
        r / p,
        bytes as f64 / 1e6,
        if force_diagnostics { "" } else { " (no force diagnostics)" }
    );
    out!(
        "  cpu time (all threads): unrecorded {pc:.3} s, recorded {rc:.3} s, ratio {:.2}x",
        rc / pc
    );
    out!(
        "  simulation thread's cpu time: unrecorded {plain_own:.3} s (other threads {:.3} s: the gravity's partner, working and spinning), recorded {own:.3} s ({:.2}x); the recorded run's other threads (writers) {:.3} s",
        pc - plain_own,
        own / plain_own,
        rc - own
    );
    Ok(())
}

/// Runs `scene` `repeats` times unrecorded and recorded every step (to a
/// temporary file, removed after), and takes the medians.
fn measure_record_cost(
    scene: &str,
    repeats: u64,
    force_diagnostics: bool,
    format: record::Format,
) -> anyhow::Result<RecordCost> {
    let (s, seed) = Scene::find(scene)?;
    let dir = tempfile_dir()?;
    let path = dir.join(format!("{scene}-bench.{format}"));
    let options = RecordOptions {
        force_diagnostics,
        ..RecordOptions::every_step()
    };
    let (mut plain, mut recorded, mut bytes) = (Vec::new(), Vec::new(), 0);
    let (mut plain_cpu, mut recorded_cpu) = (Vec::new(), Vec::new());
    let (mut sim_thread_cpu, mut plain_thread_cpu) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        let mut sim = Simulation::new(s.params(seed), InitialConditions::Sphere)?;
        let (t, c, own) = (Instant::now(), cpu_secs(), thread_cpu_secs());
        run::run(&mut sim, &mut (), RunOptions::default())?;
        plain.push(t.elapsed().as_secs_f64());
        plain_cpu.push(cpu_secs() - c);
        plain_thread_cpu.push(thread_cpu_secs() - own);
        let mut sim = Simulation::new(s.params(seed), InitialConditions::Sphere)?;
        let (t, c, own) = (Instant::now(), cpu_secs(), thread_cpu_secs());
        let mut rec = record::create(&path, scene, options)?;
        // As `larson run` does: the recorder's threads take the second core.
        let cores = Cores::One;
        run::run(
            &mut sim,
            &mut rec,
            RunOptions {
                cores,
                ..Default::default()
            },
        )?;
        recorded.push(t.elapsed().as_secs_f64());
        recorded_cpu.push(cpu_secs() - c);
        sim_thread_cpu.push(thread_cpu_secs() - own);
        bytes = std::fs::metadata(&path)?.len();
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(RecordCost {
        plain: median(&mut plain),
        recorded: median(&mut recorded),
        plain_cpu: median(&mut plain_cpu),
        recorded_cpu: median(&mut recorded_cpu),
        plain_thread_cpu: median(&mut plain_thread_cpu),
        sim_thread_cpu: median(&mut sim_thread_cpu),
        bytes,
    })
}

/// The median of `v` (the upper one of an even count), sorting it.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `larson bench blocks`: what a block time-step scheme would save on a scene.
fn blocks(scene: &str, n: Option<usize>, t_end: Option<f64>, json: bool) -> anyhow::Result<()> {
    let (s, seed) = Scene::find(scene)?;
    let mut params = s.params(seed);
    if let Some(n) = n {
        anyhow::ensure!(n >= 2, "--n = {n} is not accepted: at least 2 bodies");
        params.n = n;
    }
    if let Some(t) = t_end {
        anyhow::ensure!(
            t.is_finite() && t > 0.0,
            "--t-end = {t} is not accepted: a positive number of free-fall times"
        );
        params.t_end_tff = t;
    }
    let study = larson::studies::bench::block_study(params)?;
    if json {
        out!("{}", serde_json::to_string_pretty(&study)?);
        return Ok(());
    }
    out!(
        "{scene} at N = {}: {} global steps to {:.2} t_ff ({:.1} s)",
        study.n,
        study.steps,
        study.t_end_tff,
        study.wall_secs
    );
    let part = |r: f64, when: &str| {
        if r.is_nan() {
            format!("no step {when}")
        } else {
            format!("{r:.3} {when}")
        }
    };
    out!(
        "body updates of a block scheme against the global step's: {:.3} over the run, {}, {}",
        study.work_ratio,
        part(study.work_ratio_before_1_tff, "before 1 t_ff"),
        part(study.work_ratio_after_1_tff, "after")
    );
    out!(
        "as a code would build it (levels anchored at dt_max, neighbours within 2 levels): {:.3} of the updates, {:.2} substeps per global step; the neighbour search, paid at every substep, was {:.1} % of the stage time, so at most {:.1}x faster",
        study.work_ratio_limited,
        study.substeps_per_step,
        100.0 * study.neighbour_share,
        study.predicted_speedup
    );
    let levels: Vec<String> = study
        .mean_counts
        .iter()
        .enumerate()
        .filter(|(_, c)| **c >= 0.05)
        .map(|(k, c)| format!("{k}: {c:.1}"))
        .collect();
    out!(
        "mean bodies by level k (steps of h·2^k): {}",
        levels.join(", ")
    );
    Ok(())
}

/// `larson bench run`: a scene's whole run, unrecorded, `repeats` times:
/// the median wall time and the last run's stages.
fn whole_runs(scene: &str, repeats: u64, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!(repeats >= 1, "--repeats = 0 is not accepted: at least 1");
    let (s, seed) = Scene::find(scene)?;
    let mut walls = Vec::new();
    let mut last = None;
    for _ in 0..repeats {
        let mut sim = Simulation::new(s.params(seed), InitialConditions::Sphere)?;
        let summary = run::run(&mut sim, &mut (), RunOptions::default())?;
        walls.push(summary.wall_secs);
        last = Some(summary);
    }
    let median = median(&mut walls);
    let summary = last.expect("at least one repeat");
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "scene": scene,
                "median_wall_secs": median,
                "steps": summary.steps,
                "stage_secs": summary.stage_secs,
            }))?
        );
    } else {
        out!(
            "{scene}: median {median:.3} s over {repeats} runs, {} steps",
            summary.steps
        );
        print_stages(&summary.stage_secs, median)?;
    }
    Ok(())
}

/// The last run's time per stage and their sum against the run's wall time:
/// less by the run loop and observers, more by the gravity's seconds on the
/// second core beside the neighbours and pair forces.
fn print_stages(t: &larson::physics::timers::StageTimers, median: f64) -> anyhow::Result<()> {
    out!("stages (last run):");
    for (name, secs) in [
        ("timestep", t.timestep_secs),
        ("neighbours", t.neighbours_secs),
        ("pair forces", t.pair_forces_secs),
        ("gravity", t.gravity_secs),
        ("kick/drift", t.kick_drift_secs),
        ("wall", t.wall_reflection_secs),
        ("merge", t.merge_secs),
        ("diagnostics", t.diagnostics_secs),
    ] {
        out!("  {name:<12} {secs:>8.4} s");
    }
    out!(
        "  {:<12} {:>8.4} s (median run {median:.3} s)",
        "sum",
        t.total_secs()
    );
    Ok(())
}

/// Refuses body counts outside 2 to 100 000 and a time budget that is not
/// positive, naming the value (`bench forces`, `bench neighbours`).
fn check_timing_args(n: &[usize], secs: f64) -> anyhow::Result<()> {
    for &k in n {
        anyhow::ensure!(
            (2..=100_000).contains(&k),
            "--n = {k} is not accepted: 2 to 100000"
        );
    }
    anyhow::ensure!(
        secs > 0.0 && secs.is_finite(),
        "--secs = {secs} is not accepted: > 0"
    );
    Ok(())
}

/// CPU time of the calling thread so far (user + system), seconds: in a
/// recorded run, the simulation thread's share (the snapshot copies), the
/// rest being the writer threads'.
fn thread_cpu_secs() -> f64 {
    rusage_secs(libc::RUSAGE_THREAD)
}

/// CPU time of the whole process so far (user + system, all threads), seconds:
/// steadier than wall time on a shared machine (`bench record` prints both).
fn cpu_secs() -> f64 {
    rusage_secs(libc::RUSAGE_SELF)
}

/// User + system time of `who` (`getrusage`), seconds.
fn rusage_secs(who: libc::c_int) -> f64 {
    // SAFETY: getrusage writes into the zeroed struct it is given and nothing else.
    let usage = unsafe {
        let mut u: libc::rusage = std::mem::zeroed();
        libc::getrusage(who, &mut u);
        u
    };
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    secs(usage.ru_utime) + secs(usage.ru_stime)
}

/// `larson bench scaling`: a step of the paper's cloud at each N, direct and
/// tree, to PREFIX.csv and a log-log chart, with the fitted slopes.
fn scaling(ns: &[usize], theta: f64, steps: usize, prefix: &std::path::Path) -> anyhow::Result<()> {
    for &k in ns {
        anyhow::ensure!(
            (10..=100_000).contains(&k),
            "--n = {k} is not accepted: 10 to 100000"
        );
    }
    anyhow::ensure!(
        theta > 0.0 && theta <= 1.0,
        "--theta = {theta} is not accepted: 0 < theta <= 1"
    );
    anyhow::ensure!(steps >= 1, "--steps = 0 is not accepted: at least 1");
    if let Some(dir) = prefix.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let rows = scaling_rows(ns, theta, steps, prefix)?;
    scaling_chart(&rows, theta, prefix)?;
    for ext in ["csv", "svg", "png"] {
        out!("wrote {}", prefix.with_extension(ext).display());
    }
    Ok(())
}

/// The measured rows of `bench scaling`, each printed and written to
/// PREFIX.csv as it comes.
fn scaling_rows(
    ns: &[usize],
    theta: f64,
    steps: usize,
    prefix: &std::path::Path,
) -> anyhow::Result<Vec<bench::ScalingRow>> {
    use larson::physics::params::GravitySolver;
    let csv_path = prefix.with_extension("csv");
    let mut csv = csv::Writer::from_path(&csv_path)
        .map_err(|e| anyhow::anyhow!("--prefix {}: cannot write: {e}", csv_path.display()))?;
    out!(
        "{:>7} {:>7} {:>12} {:>12} {:>12} {:>12}",
        "N",
        "solver",
        "s/step",
        "gravity s",
        "err median",
        "err p99"
    );
    let mut rows = Vec::new();
    for &k in ns {
        for solver in [GravitySolver::Direct, GravitySolver::Tree] {
            let row = bench::scaling_row(k, solver, theta, steps)?;
            out!(
                "{:>7} {:>7} {:>12.4e} {:>12.4e} {:>12.2e} {:>12.2e}",
                row.n,
                row.solver,
                row.secs_per_step,
                row.gravity_secs_per_step,
                row.force_error_median,
                row.force_error_p99
            );
            csv.serialize(&row)?;
            csv.flush()?;
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The chart of `bench scaling` (PREFIX.svg and .png): each solver's whole
/// step (solid) and its gravity alone (dashed) against N, and the fitted
/// log-log slopes, printed.
fn scaling_chart(
    rows: &[bench::ScalingRow],
    theta: f64,
    prefix: &std::path::Path,
) -> anyhow::Result<()> {
    use larson::render::chart::{self, Curve};
    let series = |solver: &str, gravity: bool, color: (u8, u8, u8)| Curve {
        name: format!(
            "{solver}: {}",
            if gravity { "gravity" } else { "whole step" }
        ),
        color,
        dashed: gravity,
        points: rows
            .iter()
            .filter(|r| r.solver == solver)
            .map(|r| {
                let secs = if gravity {
                    r.gravity_secs_per_step
                } else {
                    r.secs_per_step
                };
                (r.n as f64, secs)
            })
            .collect(),
    };
    let curves = [
        series("direct", false, (40, 120, 200)),
        series("direct", true, (40, 120, 200)),
        series("tree", false, (200, 60, 40)),
        series("tree", true, (200, 60, 40)),
    ];
    chart::loglog_chart(
        prefix,
        &format!("Cost per step against N (tree: theta = {theta})"),
        ("bodies N", "wall time per step, s"),
        &curves,
    )?;
    out!("log-log slope of the time per step against N, over all N and over the upper half:");
    for c in &curves {
        let upper: Vec<(f64, f64)> = c.points[c.points.len() / 2..].to_vec();
        out!(
            "  {:<22} {:>5.2}   {:>5.2}",
            c.name,
            bench::loglog_slope(&c.points),
            bench::loglog_slope(&upper)
        );
    }
    Ok(())
}
