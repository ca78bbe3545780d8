//! `larson run`: options → validated parameters → the run loop → the summary.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use larson::analysis::systems;
use larson::physics::initial;
use larson::physics::integrator::StepSize;
use larson::physics::observer::Observer;
use larson::physics::run::{self, Cores, Ending, RunOptions, Summary};
use larson::physics::scenes::Scene;
use larson::record::{self, budget, RecordOptions, Recording};
use larson::{InitialConditions, Params, Simulation};

use crate::cli::RunArgs;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// The most steps a fixed `--dt` may take without `--force`.
const MAX_FIXED_STEPS: f64 = 1e7;
/// Bodies from which a recorded run keeps both cores for its physics. At
/// N = 15 000 a block step's physics takes about 0.5 s and its recording
/// tens of ms, and on one core the recorded run took 1.7–1.8× the
/// unrecorded one's time (docs/recordings.md, "The default cadence by N");
/// at fig2's N the writer's threads need the second core. 5 000: where
/// gravity goes to the tree.
const RECORDED_TWO_CORES_N: usize = 5_000;
/// The signal that asked the run to stop (SIGINT, SIGTERM or SIGHUP).
static STOP_SIGNAL: AtomicI32 = AtomicI32::new(0);

/// Finishes the current step, closes every output and exits 128 + the
/// signal, for SIGINT (Ctrl-C, 130), SIGTERM (`kill`, `timeout`, Slurm's time
/// limit, containers: 143) and SIGHUP (a closed terminal: 129).
fn on_stop_signals() {
    extern "C" fn stop(signal: libc::c_int) {
        // Only atomic stores: async-signal-safe.
        STOP_SIGNAL.store(signal, Ordering::SeqCst);
        INTERRUPTED.store(true, Ordering::SeqCst);
    }
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // A hang-up ignored on purpose (`nohup`) stays ignored.
        if signal == libc::SIGHUP && ignored(signal) {
            continue;
        }
        // SAFETY: `stop` is an extern "C" handler that only stores atomics.
        unsafe {
            libc::signal(signal, stop as *const () as libc::sighandler_t);
        }
    }
}

/// Whether `signal` is ignored (inherited as SIG_IGN).
fn ignored(signal: libc::c_int) -> bool {
    // SAFETY: a query (null new action) into a zeroed, owned sigaction.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
    }
}

/// The validated plan of a run.
struct Plan {
    label: String,
    params: Params,
    ic: InitialConditions,
    /// With --from: the checkpoint to continue from.
    from: Option<larson::record::checkpoint::RecordedCheckpoint>,
    /// With --from: how far before --at its checkpoint is, and whether that
    /// is worth a warning (more than one step).
    branch_note: Option<(bool, String)>,
}

fn plan(args: &RunArgs) -> anyhow::Result<Plan> {
    let mut plan = start(args)?;
    let p = &mut plan.params;
    override_model(args, p);
    override_integration(args, p);
    override_rules(args, p)?;
    plan.params.validate()?;
    check_fixed_steps(args, &plan.params)?;
    if let Some(path) = &args.ic {
        plan.ic = InitialConditions::Bodies(initial::read_csv(path)?);
        plan.label = path.display().to_string();
    }
    // Without --eta a run takes the η of the steps it takes (0.035 for block
    // steps); a branch keeps its recording's unless it changes the steps.
    let n = match (&plan.ic, &plan.from) {
        (InitialConditions::Bodies(b), _) => b.len(),
        (_, Some(cp)) => cp.checkpoint.state.bodies.len(),
        _ => plan.params.n,
    };
    let steps_changed = plan
        .from
        .as_ref()
        .is_none_or(|cp| plan.params.time_steps_for(n) != cp.checkpoint.state.params.time_steps);
    if args.eta.is_none() && steps_changed {
        plan.params.step_control.eta = plan.params.default_eta(n);
    }
    // A branch from the run's own end, with no later --t-end: nothing to run.
    if let (Some(cp), None) = (&plan.from, args.t_end) {
        let t_now = larson::physics::units::code_to_tff(cp.checkpoint.state.time);
        anyhow::ensure!(
            plan.params.t_end_tff > t_now,
            "--at = {} is not accepted here: its checkpoint (step {}, t = {t_now} t_ff) is the run's end, so nothing is left to run; give --t-end beyond it to continue the run",
            args.at.map_or("(none)".to_string(), |a| a.to_string()),
            cp.checkpoint.state.step
        );
    }
    // A branch may change only what can change mid-run.
    if let Some(cp) = &plan.from {
        plan.params = cp.branch_params(&plan.params)?;
    }
    Ok(plan)
}

/// Where a run starts, before its options: a branch's checkpoint
/// (`--from FILE --at T`), a scene, or the default parameters; the initial
/// conditions are the sphere until `--ic` says otherwise.
fn start(args: &RunArgs) -> anyhow::Result<Plan> {
    // A scene is its parameters: the run does not stop on its caption times
    // (that would change the trajectory), so `--scene fig2` and fig2's
    // parameters given one by one run the same steps.
    let mut from = None;
    let mut branch_note = None;
    let (label, params) = match (&args.scene, &args.from, args.at) {
        (_, Some(file), Some(at)) => {
            let rec = crate::commands::open_recording(file)?;
            let (step, cp) = rec.checkpoint_at(at)?;
            branch_note = Some(branch_distance(&rec, at, step, cp.checkpoint.state.time));
            let label = format!(
                "branch of {} at step {step} (t = {} t_ff)",
                file.display(),
                larson::physics::units::code_to_tff(cp.checkpoint.state.time)
            );
            let params = cp.checkpoint.state.params.clone();
            from = Some(cp);
            (label, params)
        }
        (Some(name), _, _) => {
            let (scene, seed) = Scene::find(name)?;
            (name.clone(), scene.params(seed))
        }
        _ => ("custom".to_string(), Params::default()),
    };
    Ok(Plan {
        label,
        params,
        ic: InitialConditions::Sphere,
        from,
        branch_note,
    })
}

/// The cloud's and the scheme's numbers given on the command line.
fn override_model(args: &RunArgs, p: &mut Params) {
    if let Some(v) = args.n {
        p.n = v;
    }
    if let Some(v) = args.alpha {
        p.alpha = v;
    }
    if let Some(v) = args.beta {
        p.beta = v;
    }
    if let Some(v) = args.seed {
        p.seed = v;
    }
    if let Some(v) = args.t_end {
        p.t_end_tff = v;
    }
    if let Some(v) = args.neighbours {
        p.neighbours = v;
    }
    if let Some(v) = args.q {
        p.q = v;
    }
    if let Some(v) = args.capture_radius {
        p.capture_radius = v;
    }
    if let Some(v) = args.softening {
        p.softening = v;
    }
}

/// The integrator, its step and the gravity solver given on the command line.
fn override_integration(args: &RunArgs, p: &mut Params) {
    if let Some(v) = args.dt {
        p.step_size = StepSize::Fixed(v);
    }
    if let Some(v) = args.integrator {
        p.integrator = v;
    }
    if let Some(k) = args.kernel {
        p.kernel = Some(k);
    }
    if let Some(v) = args.tolerance.or(args.max_energy_error.map(|x| x.min(1.0))) {
        p.tolerance = v;
    }
    if let Some(v) = args.eta {
        p.step_control.eta = v;
    }
    if let Some(v) = args.epsilon {
        p.step_control.epsilon = v;
    }
    if let Some(v) = args.gravity_solver {
        p.gravity_solver = v;
    }
    if let Some(v) = args.theta {
        p.theta = v;
    }
    if let Some(v) = args.time_steps {
        p.time_steps = v;
    }
}

/// The pressure calibration, the counting and merging rules and the forces
/// given on the command line; `--max-energy-error` checked.
fn override_rules(args: &RunArgs, p: &mut Params) -> anyhow::Result<()> {
    if let Some(v) = args.pressure_calibration {
        larson::physics::params::check_pressure_calibration(v)?;
        p.pressure_calibration = v;
    }
    if let Some(v) = args.min_particles {
        p.min_particles = v;
    }
    if let Some(v) = args.min_jeans_fraction {
        p.min_jeans_fraction = v;
    }
    if let Some(v) = args.pair_rule {
        p.pair_rule = v;
    }
    if let Some(v) = args.merged_pressure {
        p.merged_pressure = v;
    }
    if args.gravity_only || args.no_pressure {
        p.forces.pressure = false;
    }
    if args.gravity_only || args.no_viscosity {
        p.forces.viscosity = false;
    }
    if args.no_gravity {
        p.forces.gravity = false;
    }
    if args.gravity_only {
        // Gravity alone, as in `bench precision --gravity-only`: no merging either.
        p.capture_radius = 0.0;
    }
    if let Some(x) = args.max_energy_error {
        if !(x > 0.0 && x.is_finite()) {
            anyhow::bail!("--max-energy-error = {x} is not accepted: a finite number > 0");
        }
    }
    Ok(())
}

/// Refuses a fixed `--dt` that needs more than [`MAX_FIXED_STEPS`] steps,
/// unless `--force`.
fn check_fixed_steps(args: &RunArgs, params: &Params) -> anyhow::Result<()> {
    if let StepSize::Fixed(dt) = params.step_size {
        let steps = larson::physics::units::tff_to_code(params.t_end_tff) / dt;
        if steps > MAX_FIXED_STEPS && !args.force {
            anyhow::bail!(
                "--dt = {} is not accepted without --force: it needs {steps:.3e} steps to reach {} t_ff, \
                 more than {MAX_FIXED_STEPS:e} (the adaptive step, without --dt, takes about 17 000 for fig2)",
                larson::error::compact(dt.to_string()),
                params.t_end_tff,
            );
        }
    }
    Ok(())
}

/// How far before `at` the checkpoint a branch starts from is (at step
/// `step`, time `time` in code units): in t_ff, and in steps to the last
/// recorded step at or before `at`. A warning when the branch re-runs more
/// than one step before reaching `at`.
fn branch_distance(rec: &larson::Recording, at: f64, step: u64, time: f64) -> (bool, String) {
    let t = larson::physics::units::code_to_tff(time);
    let reached = rec.steps.iter().rev().find(|s| s.time_tff <= at);
    match reached {
        Some(r) if r.step > step + 1 => (
            true,
            format!(
                "warning: --at {at}: the nearest checkpoint before it is at step {step} (t = {t} t_ff), {} t_ff and {} steps before the recorded step {} (t = {} t_ff): the branch re-runs those steps first (checkpoints are kept every --checkpoint-every steps, and before and after each event)",
                larson::error::compact(format!("{:.4}", r.time_tff - t)),
                r.step - step,
                r.step,
                r.time_tff,
            ),
        ),
        _ => (
            false,
            format!("branching from the checkpoint at step {step} (t = {t} t_ff) for --at {at}"),
        ),
    }
}

pub fn run(args: Box<RunArgs>) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.out.len() <= 2,
        "--out is accepted at most twice (a .rrd and a .mcap); it was given {} times",
        args.out.len()
    );
    let plan = plan(&args)?;
    match &plan.branch_note {
        Some((true, text)) => note!("{text}"),
        Some((false, text)) if !args.quiet => note!("{text}"),
        _ => {}
    }
    let options = check_outputs(&args)?;
    // The set-up (the cloud, its potential, the calibration) writes nothing,
    // so until it is done a signal keeps its default action and ends the
    // process at once; the set-up's potential is O(N²), seconds at large N.
    let mut sim = match &plan.from {
        Some(cp) => Simulation::from_checkpoint(&cp.checkpoint, plan.params.clone())?,
        None => Simulation::new(plan.params.clone(), plan.ic)?,
    };
    // From here on Ctrl-C, SIGTERM, SIGHUP finish the current step, close
    // every output and exit 128 + signal.
    on_stop_signals();
    // Held until the run ends: a second run naming one of these files is
    // refused rather than writing it too.
    let locked: Vec<(&str, &std::path::Path)> =
        args.out.iter().map(|p| ("--out", p.as_path())).collect();
    let _locks = crate::commands::lock_outputs(&locked)?;
    let options = chosen_cadence(&args, options, &sim);
    let mut recorders = open_recorders(&args, &plan.label, plan.from.as_ref(), options, &sim)?;
    let mut progress = Progress::new(args.quiet, &plan.params);
    let mut on_step = |s: &Simulation| progress.step(s);
    let run_options = RunOptions {
        // The recorders' writer threads take the second core while a step's
        // physics is cheaper than its recording; from RECORDED_TWO_CORES_N
        // bodies the physics is the larger and keeps both.
        cores: if recorders.is_empty() || sim.bodies().len() >= RECORDED_TWO_CORES_N {
            Cores::Two
        } else {
            Cores::One
        },
        max_energy_error: args.max_energy_error,
        interrupt: Some(&INTERRUPTED),
        on_step: Some(&mut on_step),
        ..RunOptions::default()
    };
    let result = run::run(&mut sim, &mut recorders, run_options);
    progress.bar.finish_and_clear();
    let summary = match result {
        Ok(summary) => summary,
        Err(e) => return Err(stopped(&args, &sim, e)),
    };
    if let Some(path) = &args.final_state {
        initial::write_csv(path, sim.bodies())?;
    }
    print_outcome(&args, &plan.label, &summary, &sim)?;
    Ok(exit_code(&summary))
}

/// Checks every output before the run: no output is an input or another
/// output, the recording options and the viewer's address hold, each
/// recording's folder exists (created if need be), and each output can be
/// written. The recording options.
fn check_outputs(args: &RunArgs) -> anyhow::Result<RecordOptions> {
    let mut outputs: Vec<(&str, &std::path::Path)> =
        args.out.iter().map(|p| ("--out", p.as_path())).collect();
    if let Some(path) = &args.final_state {
        outputs.push(("--final-state", path.as_path()));
    }
    // No output may be a file this run reads: the recording it branches
    // from, or its initial conditions.
    let mut inputs: Vec<(&str, &std::path::Path)> = Vec::new();
    if let Some(path) = &args.from {
        inputs.push(("--from", path.as_path()));
    }
    if let Some(path) = &args.ic {
        inputs.push(("--ic", path.as_path()));
    }
    crate::commands::distinct_outputs(&outputs, &inputs)?;
    let options = RecordOptions {
        log_every: args.log_every.unwrap_or(1),
        log_dt_tff: args.log_dt,
        event_window: args.event_window,
        force_diagnostics: !args.no_force_diagnostics,
        checkpoint_every: args.checkpoint_every,
        checkpoint_dt_tff: None,
    };
    options.validate()?;
    if let Some(mb) = args.budget_mb {
        anyhow::ensure!(
            mb > 0.0 && mb.is_finite(),
            larson::Error::invalid("--budget-mb", mb, "a finite size > 0 (MB)")
        );
    }
    if let Some(url) = &args.connect {
        larson::record::rerun::check_viewer_url(url)?;
    }
    for path in &args.out {
        record::Format::of("--out", path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| {
                anyhow::anyhow!(
                    "--out {}: cannot create {}: {e}",
                    path.display(),
                    dir.display()
                )
            })?;
        }
    }
    // Every output can be written, before anything is.
    for (flag, path) in &outputs {
        check_writable(flag, path)?;
    }
    Ok(options)
}

/// The recording's cadence when neither --log-every nor --log-dt is given:
/// chosen by the bodies and the time left to run for the output that costs
/// most a body ([`budget::default_cadence`]), said once on stderr unless
/// --quiet.
fn chosen_cadence(args: &RunArgs, options: RecordOptions, sim: &Simulation) -> RecordOptions {
    let recording = !args.out.is_empty() || args.connect.is_some();
    if args.log_every.is_some() || args.log_dt.is_some() || !recording {
        return options;
    }
    // The viewer stream is a .rrd.
    let viewer = args.connect.as_ref().map(|_| record::Format::Rrd);
    let formats: Vec<_> = args
        .out
        .iter()
        .filter_map(|path| record::Format::of("--out", path).ok())
        .chain(viewer)
        .collect();
    let bytes = formats
        .iter()
        .map(|&f| budget::bytes_per_body_step(f))
        .fold(0.0, f64::max);
    let checkpoint_bytes = if options.checkpoint_every == 0 {
        0.0
    } else {
        formats
            .iter()
            .map(|&f| budget::bytes_per_body_checkpoint(f))
            .fold(0.0, f64::max)
    };
    let bodies = sim.bodies().len();
    let span = sim.params().t_end_tff - sim.time_tff();
    let budget_bytes = args.budget_mb.map_or(budget::BUDGET_BYTES, |mb| mb * 1e6);
    let chosen = budget::default_cadence(bodies, span, bytes, checkpoint_bytes, budget_bytes);
    if !args.quiet {
        note!("{}", chosen.describe(bodies));
    }
    RecordOptions {
        log_dt_tff: chosen.log_dt_tff,
        checkpoint_dt_tff: chosen.checkpoint_dt_tff,
        ..options
    }
}

/// The files, then the viewer (--connect): each continues the tracker of
/// the checkpoint a branch starts from. If one cannot be opened, nothing
/// was recorded yet: no file is left behind.
fn open_recorders(
    args: &RunArgs,
    label: &str,
    from: Option<&larson::record::checkpoint::RecordedCheckpoint>,
    options: RecordOptions,
    sim: &Simulation,
) -> anyhow::Result<Vec<Box<dyn Observer>>> {
    let mut recorders: Vec<Box<dyn Observer>> = Vec::new();
    let viewer = args.connect.as_deref();
    let opened = args
        .out
        .iter()
        .map(|path| record::create(path, label, options))
        .chain(
            viewer.map(|url| larson::record::rerun::RerunRecorder::connect(url, label, options)),
        );
    for recorder in opened {
        match recorder {
            Ok(mut r) => {
                if let Some(tracker) = from.and_then(|cp| cp.systems.clone()) {
                    r.resume_systems(tracker);
                }
                recorders.push(Box::new(r));
            }
            Err(e) => {
                // The files opened so far and the one that failed; a later
                // --out was not touched and is left as it was.
                let touched = (recorders.len() + 1).min(args.out.len());
                let _ = recorders.finish(sim);
                for created in &args.out[..touched] {
                    let _ = std::fs::remove_file(created);
                }
                return Err(e.into());
            }
        }
    }
    Ok(recorders)
}

/// The error of a run that failed, saying what each recording holds now,
/// read back as a user would.
fn stopped(args: &RunArgs, sim: &Simulation, e: larson::Error) -> anyhow::Error {
    if args.out.is_empty() {
        return e.into();
    }
    let held: Vec<String> = args.out.iter().map(|p| recording_state(p)).collect();
    anyhow::Error::new(e).context(format!(
        "the run stopped at step {} (t = {:.4} t_ff); {}",
        sim.step_count(),
        sim.time_tff(),
        held.join("; ")
    ))
}

/// What a finished run prints: the summary (text or JSON) with the bound
/// systems among the final objects, the outputs, and a warning when the
/// energy-budget residual passed the tolerance.
fn print_outcome(
    args: &RunArgs,
    label: &str,
    summary: &Summary,
    sim: &Simulation,
) -> anyhow::Result<()> {
    // Bound systems among the final objects (the pair's own two-body energy).
    let systems = systems::bound_systems(sim.bodies(), summary.params.object_min_particles());
    if args.json {
        let mut json = serde_json::to_value(summary)?;
        json["systems"] = serde_json::to_value(&systems)?;
        out!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        print_summary(label, summary)?;
        if systems.is_empty() {
            out!("bound systems: none (pairs of objects with negative two-body energy)");
        } else {
            for s in &systems {
                out!("bound system: {}", systems::describe(s));
            }
        }
        for path in &args.out {
            match std::fs::metadata(path) {
                // A FIFO or device has no size of its own to report.
                Ok(m) if !m.is_file() => {
                    out!("recorded to {} (not a regular file)", path.display())
                }
                Ok(m) => out!("recorded to {} ({})", path.display(), size(m.len())),
                Err(_) => out!("recorded to {}", path.display()),
            }
        }
    }
    if let Some(url) = &args.connect {
        out!("streamed to the viewer at {url}");
    }
    let worst = summary.max_energy_budget_residual;
    if worst > summary.params.tolerance {
        // With gas the tolerance picks the integrator (leapfrog) but not the
        // step: the residual is the close encounters' integration error, and
        // a smaller --eta lowers it (docs/time-steps.md).
        note!(
            "warning: the energy-budget residual reached {worst:.2e}, above the tolerance {:.0e}: with gas the tolerance chooses the integrator, not the step, and the residual falls with --eta (docs/time-steps.md)",
            summary.params.tolerance
        );
    }
    Ok(())
}

/// Success for a completed run; 128 + the signal for an interrupted one,
/// said on stderr.
fn exit_code(summary: &Summary) -> ExitCode {
    match summary.ending {
        Ending::Completed => ExitCode::SUCCESS,
        Ending::Interrupted => {
            let signal = STOP_SIGNAL.load(Ordering::SeqCst);
            let name = match signal {
                libc::SIGTERM => "SIGTERM",
                libc::SIGHUP => "SIGHUP",
                _ => "SIGINT",
            };
            note!(
                "interrupted by {name} at t = {:.3} t_ff: outputs closed",
                summary.time_tff
            );
            ExitCode::from(128 + if signal > 0 { signal as u8 } else { 2 })
        }
    }
}

/// What a run shows while it goes: a bar on a terminal (drawn after a
/// second), a progress line now and then without one, and once an estimate
/// of the time left when that is a minute or more.
struct Progress {
    bar: ProgressBar,
    quiet: bool,
    t_end: f64,
    started: Instant,
    estimated: bool,
    /// (wall time, simulated time) at the last look, and when to look next.
    last_look: (Duration, f64),
    next_look: Duration,
    fixed_step: bool,
    /// Without a terminal (a log file, nohup, a batch job) the bar does not
    /// draw: a line now and then instead.
    logging: bool,
    next_log: Duration,
}

impl Progress {
    fn new(quiet: bool, params: &Params) -> Self {
        let bar = progress_bar(quiet);
        Self {
            bar,
            quiet,
            t_end: params.t_end_tff,
            started: Instant::now(),
            estimated: quiet,
            last_look: (Duration::ZERO, 0.0),
            next_look: ESTIMATE_AFTER,
            fixed_step: matches!(params.step_size, StepSize::Fixed(_)),
            logging: !quiet && !std::io::stderr().is_terminal(),
            next_log: FIRST_LOG,
        }
    }

    /// After each step.
    fn step(&mut self, s: &Simulation) {
        let bar = &self.bar;
        if bar.is_hidden() && self.started.elapsed() > Duration::from_secs(1) && !self.quiet {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        let elapsed = self.started.elapsed();
        if self.logging && elapsed >= self.next_log {
            self.next_log = next_log_after(elapsed);
            note!(
                "{}",
                progress_line(
                    s.time_tff(),
                    self.t_end,
                    s.step_count(),
                    s.diagnostics().object_count,
                    elapsed
                )
            );
        }
        if !self.estimated && elapsed > self.next_look {
            self.look(s, elapsed);
        }
        let bar = &self.bar;
        bar.set_position((s.time_tff() / self.t_end * 1000.0) as u64);
        bar.set_message(format!(
            "t = {:.2} t_ff, {}",
            s.time_tff(),
            super::count(s.diagnostics().object_count as u64, "object", "objects")
        ));
    }

    /// A look at the pace since the last: the estimate, said once.
    fn look(&mut self, s: &Simulation, elapsed: Duration) {
        let pace = (elapsed - self.last_look.0, s.time_tff() - self.last_look.1);
        self.last_look = (elapsed, s.time_tff());
        self.next_look = elapsed * 2;
        if let Some(line) = estimate(s.time_tff(), self.t_end, elapsed, pace, self.fixed_step) {
            self.estimated = true;
            if self.bar.is_hidden() {
                note!("{line}");
            } else {
                self.bar.println(line);
            }
        }
    }
}

/// What a recording holds after a failed run: the steps it reads back to, or
/// why it cannot be read, and whether its file system is full.
fn recording_state(path: &std::path::Path) -> String {
    let full = free_bytes(path).is_some_and(|free| free < 64 * 1024);
    let limit = size_limit()
        .filter(|&limit| std::fs::metadata(path).is_ok_and(|m| m.len() + 64 * 1024 >= limit));
    let disk = match limit {
        Some(limit) => format!(
            " (it reached the file-size limit of {limit} bytes, `ulimit -f`, at which the system refuses to write more)"
        ),
        None if full => " (no space left on the device that holds it)".to_string(),
        None => String::new(),
    };
    match Recording::open(path) {
        Ok(rec) => match rec.steps.last() {
            Some(last) => format!(
                "{} reads back {} step{}, to step {} (t = {:.4} t_ff){disk}",
                path.display(),
                rec.steps.len(),
                if rec.steps.len() == 1 { "" } else { "s" },
                last.step,
                last.time_tff
            ),
            None => format!("{} holds no readable step{disk}", path.display()),
        },
        Err(err) => format!("{} cannot be read back ({err}){disk}", path.display()),
    }
}

/// The process's file-size limit in bytes (`ulimit -f`), if it has one.
fn size_limit() -> Option<u64> {
    // SAFETY: getrlimit writes only into the zeroed struct it is given.
    let limit = unsafe {
        let mut r: libc::rlimit = std::mem::zeroed();
        (libc::getrlimit(libc::RLIMIT_FSIZE, &mut r) == 0).then_some(r)?
    };
    (limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur as u64)
}

/// Free bytes on the file system holding `path` (statvfs), if it can be asked.
fn free_bytes(path: &std::path::Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs writes only into the zeroed struct it is given.
    let stat = unsafe {
        let mut st: libc::statvfs = std::mem::zeroed();
        (libc::statvfs(c.as_ptr(), &mut st) == 0).then_some(st)?
    };
    Some(stat.f_bavail as u64 * stat.f_frsize as u64)
}

/// Refuses an output whose folder is missing or cannot be written, by
/// creating (and removing) an empty probe file beside it: `/proc/x.csv`
/// fails here, before the run, not after it.
fn check_writable(flag: &str, path: &std::path::Path) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    anyhow::ensure!(
        dir.is_dir(),
        "{flag} {}: the folder {} does not exist",
        path.display(),
        dir.display()
    );
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let probe = dir.join(format!(".{name}.larson-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => anyhow::bail!(
            "{flag} {}: cannot write in {}: {e}",
            path.display(),
            dir.display()
        ),
    }
}

/// When a run first looks at its pace (then at twice the wall time, and so
/// on), to say how long it will take once that is a minute or more.
const ESTIMATE_AFTER: Duration = Duration::from_secs(3);

/// The estimated rest of a run from its recent pace (`pace`: wall time and
/// simulated time since the last look), said once if a minute or more:
/// simulated time is the measure, about right for a fixed step and a lower
/// bound for the adaptive one, whose step shrinks as the cloud collapses.
fn estimate(
    t_tff: f64,
    t_end: f64,
    elapsed: Duration,
    pace: (Duration, f64),
    fixed_step: bool,
) -> Option<String> {
    if pace.1 <= 0.0 || t_tff >= t_end {
        return None;
    }
    let rest = pace.0.as_secs_f64() * (t_end - t_tff) / pace.1;
    if rest < 60.0 {
        return None;
    }
    let rest = if rest < 7200.0 {
        format!("{:.0} min", rest / 60.0)
    } else {
        format!("{:.1} h", rest / 3600.0)
    };
    let caveat = if fixed_step {
        ""
    } else {
        "; likely longer: the adaptive step shrinks as the cloud collapses"
    };
    Some(format!(
        "estimated: about {rest} to go (t = {t_tff:.3} of {t_end} t_ff after {:.0} s{caveat}; Ctrl-C stops it with the recording complete)",
        elapsed.as_secs_f64()
    ))
}

/// The first progress line of a run whose stderr is not a terminal.
const FIRST_LOG: Duration = Duration::from_secs(60);

/// The longest time between two progress lines.
const MOST_BETWEEN_LOGS: Duration = Duration::from_secs(600);

/// When the next progress line is due after one at `now`: twice as long into
/// the run, but at most [`MOST_BETWEEN_LOGS`] later (1, 2, 4, 8, 16, 26, 36
/// … minutes).
fn next_log_after(now: Duration) -> Duration {
    now + now.clamp(FIRST_LOG, MOST_BETWEEN_LOGS)
}

/// A progress line for a log: where the run is and how fast it goes.
fn progress_line(t_tff: f64, t_end: f64, steps: u64, objects: usize, elapsed: Duration) -> String {
    let secs = elapsed.as_secs_f64();
    let per_step = if steps > 0 {
        format!(", {:.2} ms a step", 1e3 * secs / steps as f64)
    } else {
        String::new()
    };
    let whole = elapsed.as_secs();
    format!(
        "progress: t = {t_tff:.3} of {t_end} t_ff, step {steps}, {objects} objects, {} min {:02} s{per_step}",
        whole / 60,
        whole % 60
    )
}

/// A file size for people: kB, MB or GB (decimal, as `ls -lh --si`).
fn size(bytes: u64) -> String {
    let b = bytes as f64;
    if b < 1e6 {
        format!("{:.1} kB", b / 1e3)
    } else if b < 1e9 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.2} GB", b / 1e9)
    }
}

fn progress_bar(quiet: bool) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
    if !quiet && std::io::stderr().is_terminal() {
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {percent:>3}% {msg} [{elapsed}]")
        {
            bar.set_style(style);
        }
    }
    bar
}

fn print_summary(label: &str, s: &Summary) -> anyhow::Result<()> {
    let p = &s.params;
    let c = &s.calibration;
    out!(
        "{label}: N = {}, alpha = {}, beta = {}, k = {}, seed {} -> t = {:.3} t_ff in {} steps ({:.2} s)",
        c.n, p.alpha, p.beta, p.neighbours, p.seed, s.time_tff, s.steps, s.wall_secs
    );
    let step = match p.step_size {
        StepSize::Adaptive if p.integrator == larson::physics::integrator::Integrator::Ias15 => {
            format!("adaptive step, epsilon = {:e}", p.step_control.epsilon)
        }
        StepSize::Adaptive => format!("adaptive step, eta = {}", p.step_control.eta),
        StepSize::Fixed(dt) => format!("fixed step dt = {dt}"),
    };
    out!(
        "integrator: {} ({step}; tolerance {:.0e}); gravity kernel {}",
        serde_json::to_value(p.integrator)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        p.tolerance,
        p.kernel.map(|k| k.name()).unwrap_or("default")
    );
    out!(
        "calibration: realised alpha = {:.4}, beta = {:.4}; C^2 = {:.4e} ({} x virial {:.4e}), C/c = {:.3}; {:.2} neighbours per particle at start",
        c.alpha, c.beta, c.c2, c.pressure_calibration, c.c2_virial, c.c_over_sound_speed, c.mean_neighbours
    );
    out!(
        "objects: {} (at least {} particles{}); largest share {:.3}; gas particles {}; mergers {}",
        s.object_count,
        p.object_min_particles(),
        if p.min_jeans_fraction > 0.0 {
            format!(", {} of the initial Jeans mass", p.min_jeans_fraction)
        } else {
            String::new()
        },
        s.largest_share,
        s.gas,
        s.mergers
    );
    super::print::objects(
        s.objects
            .iter()
            .map(|o| (o.id, o.particles, o.mass_share, &o.position)),
    )?;
    out!(
        "energy-budget residual {:+.2e} (max |r| {:.2e}); momentum error {:.1e}; angular-momentum error {:.1e}",
        s.energy_budget_residual, s.max_energy_budget_residual, s.momentum_error, s.angular_momentum_error
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_lines_come_at_doubling_times_then_every_ten_minutes() {
        let mut t = FIRST_LOG;
        let mut minutes = vec![t.as_secs() / 60];
        for _ in 0..7 {
            t = next_log_after(t);
            minutes.push(t.as_secs() / 60);
        }
        assert_eq!(minutes, vec![1, 2, 4, 8, 16, 26, 36, 46]);
    }

    #[test]
    fn a_progress_line_says_where_the_run_is_and_its_pace() {
        let line = progress_line(1.25, 4.0, 5000, 3, Duration::from_secs(125));
        assert_eq!(
            line,
            "progress: t = 1.250 of 4 t_ff, step 5000, 3 objects, 2 min 05 s, 25.00 ms a step"
        );
        assert!(!progress_line(0.0, 4.0, 0, 0, Duration::ZERO).contains("ms a step"));
        // Whole seconds: 119.7 s is 1 min 59 s, never "60 s".
        assert!(
            progress_line(1.0, 4.0, 1, 0, Duration::from_millis(119_700)).contains("1 min 59 s")
        );
    }
}
