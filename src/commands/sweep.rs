//! `larson sweep` and `larson sweep merge`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use larson::studies::sweep::larson_tables::{TABLE_1, TABLE_2};
use larson::studies::sweep::{self, tables, Row, SweepSpec};

use crate::cli::{
    CalibrateArgs, ChartArgs, GridArgs, MergeArgs, ResolutionArgs, SweepArgs, SweepCommand,
};

fn spec(grid: &GridArgs, shard: Option<(u64, u64)>) -> anyhow::Result<SweepSpec> {
    let or_paper = |given: &[f64], paper: &[f64]| {
        if given.is_empty() {
            paper.to_vec()
        } else {
            given.to_vec()
        }
    };
    let alphas = or_paper(&grid.alpha, &sweep::PAPER_ALPHAS);
    let betas = or_paper(&grid.beta, &sweep::PAPER_BETAS);
    let spec = SweepSpec {
        skip_paper_gap: grid.alpha.is_empty() && grid.beta.is_empty(),
        alphas,
        betas,
        seeds: grid.seeds,
        first_seed: grid.first_seed,
        n: grid.n,
        neighbours: grid.neighbours,
        t_end_tff: grid.t_end,
        min_particles: grid.min_particles,
        min_jeans_fraction: grid.min_jeans_fraction,
        pressure_calibrations: grid.pressure_calibration.clone(),
        pair_rule: grid.pair_rule.unwrap_or_default(),
        merged_pressure: grid.merged_pressure.unwrap_or(1.0),
        capture_radius: grid.capture_radius.unwrap_or(sweep::LEGACY_CAPTURE_RADIUS),
        time_steps: grid.time_steps.unwrap_or_default(),
        eta: grid.eta,
        shard,
    };
    spec.validate()?;
    Ok(spec)
}

fn parse_shard(text: &str) -> anyhow::Result<(u64, u64)> {
    let bad = || anyhow::anyhow!("--shard = {text} is not accepted: I/N with 0 <= I < N, e.g. 0/4");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Where the charts and table files go: `--prefix`, none with `--no-charts`
/// (or the deprecated `--charts none`), else `default`.
fn prefix_for(args: &ChartArgs, default: PathBuf) -> Option<PathBuf> {
    let (prefix, no_charts) = (&args.prefix, args.no_charts);
    let old = args.charts.clone();
    if old.is_some() {
        note!("warning: --charts is deprecated and goes in the next release; use --prefix PREFIX or --no-charts");
    }
    match (prefix, no_charts, old) {
        (_, true, _) => None,
        (Some(p), _, _) => Some(p.clone()),
        (None, _, Some(p)) if p.as_os_str() == "none" => None,
        (None, _, Some(p)) => Some(p),
        (None, _, None) => Some(default),
    }
}

fn report(rows: &[Row], prefix: Option<&Path>) -> anyhow::Result<()> {
    let groups = tables::groups(rows);
    let setups: Vec<tables::Setup> = groups.iter().map(|g| g.0).collect();
    for (setup, rows) in &groups {
        let cells = tables::cells(rows);
        let t_end = rows
            .first()
            .map_or(4.0, |r| (r.t_end_tff * 100.0).round() / 100.0);
        let text = tables::markdown(&cells, t_end, Some(setup));
        out!("{text}");
        if let Some(prefix) = prefix {
            let part = setup.file_part(&setups);
            let name = prefix
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            let name = if part.is_empty() {
                name
            } else {
                format!("{name}-{part}")
            };
            let prefix = prefix.with_file_name(&name);
            let md = prefix.with_file_name(format!("{name}-tables.md"));
            std::fs::write(&md, &text).map_err(|e| anyhow::anyhow!("{}: {e}", md.display()))?;
            let drawn: Vec<_> = cells.iter().map(|c| c.drawn()).collect();
            let files = larson::render::chart::sweep_charts(&prefix, &drawn, &TABLE_1, &TABLE_2)?;
            out!("tables: {}", md.display());
            for f in files {
                out!("chart: {}", f.display());
            }
        }
    }
    Ok(())
}

pub fn sweep(args: Box<SweepArgs>) -> anyhow::Result<ExitCode> {
    let args = *args;
    match args.command {
        Some(SweepCommand::Merge(m)) => return merge(*m),
        Some(SweepCommand::Calibrate(c)) => return calibrate(c),
        Some(SweepCommand::Resolution(r)) => return resolution(r),
        None => {}
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let spec = spec(&args.grid, shard)?;
    let prefix = prefix_for(&args.charts, args.out.with_extension(""));
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    anyhow::ensure!(
        (1..=sweep::MAX_THREADS).contains(&threads),
        "--threads = {threads} is not accepted: 1 to {} (each thread runs one simulation; the machine has {} cores)",
        sweep::MAX_THREADS,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    anyhow::ensure!(
        args.out.extension().is_some_and(|e| e == "csv"),
        "--out {}: accepted is a FILE.csv",
        args.out.display()
    );
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("--out {}: {e}", args.out.display()))?;
    }
    let bar =
        ProgressBar::with_draw_target(Some(spec.jobs().len() as u64), ProgressDrawTarget::hidden());
    if !args.quiet {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs [{elapsed} < {eta}]")
        {
            bar.set_style(style);
        }
    }
    bar.set_position(0);
    let swept = sweep::sweep_report(&spec, &args.out, threads, &|done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    if let Some(aside) = &swept.set_aside {
        note!(
            "warning: the last line of {} was torn ('{}'): set aside in {}; its run was done again",
            args.out.display(),
            aside.fragment.chars().take(60).collect::<String>(),
            aside.path.display()
        );
    }
    if swept.other_grid > 0 {
        note!(
            "note: {} rows in {} belong to another grid (another N, k, t_end, min-particles, f, time steps, eta or α, β, seed): kept in the file, left out of these tables",
            swept.other_grid,
            args.out.display()
        );
    }
    if swept.duplicates > 0 {
        note!(
            "note: {} rows were in {} more than once: each run counted once",
            swept.duplicates,
            args.out.display()
        );
    }
    let rows = swept.rows;
    note!(
        "{} runs in {} ({} were already there)",
        rows.len(),
        args.out.display(),
        swept.already
    );
    report(&rows, prefix.as_deref())?;
    Ok(ExitCode::SUCCESS)
}

/// The CSVs named by `inputs`: files as given, folders' `*.csv` (not `merged.csv`).
fn csv_files(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .map_err(|e| anyhow::anyhow!("{}: {e}", input.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "csv") && !p.ends_with("merged.csv"))
                .collect();
            found.sort();
            files.extend(found);
        } else {
            files.push(input.clone());
        }
    }
    anyhow::ensure!(!files.is_empty(), "no sweep CSVs found in {:?}", inputs);
    Ok(files)
}

/// Writes `text` to `out` under the sweep CSV's own lock, so a merge never
/// replaces a file a running `larson sweep` is appending to (that sweep's
/// rows would be lost).
fn write_locked(out: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let fail = |e: std::io::Error| anyhow::anyhow!("--out {}: {e}", out.display());
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(out)
        .map_err(fail)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => anyhow::bail!(
            "--out {}: a larson sweep is writing this file (it holds its lock): wait for it to finish, or merge into another --out",
            out.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => return Err(fail(e)),
    }
    file.set_len(0).map_err(fail)?;
    file.write_all(text.as_bytes()).map_err(fail)?;
    file.sync_all().map_err(fail)
}

fn resolution(args: ResolutionArgs) -> anyhow::Result<ExitCode> {
    use larson::studies::sweep::{resolution, rule};
    let files = csv_files(&args.inputs)?;
    let rows = sweep::merge(&files)?;
    let r = resolution::resolution(&rows, args.rule.unwrap_or(rule::TABLES_RULE))?;
    if args.json {
        out!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        out!("{}", resolution::markdown(&r));
    }
    Ok(ExitCode::SUCCESS)
}

fn calibrate(args: CalibrateArgs) -> anyhow::Result<ExitCode> {
    use larson::studies::checks::{self, Check, Fidelity, Settings};
    use larson::studies::sweep::calibrate;
    let files = csv_files(&args.inputs)?;
    let rows = sweep::merge(&files)?;
    let source = if files.len() == 1 {
        files[0].clone()
    } else {
        PathBuf::from(format!(
            "{} and {} more",
            files[0].display(),
            files.len() - 1
        ))
    };
    let holdout = match &args.holdout {
        Some(h) => Some(sweep::merge(std::slice::from_ref(h))?),
        None => None,
    };
    let effort = calibrate::Effort {
        resamples: args.resamples as usize,
        folds: args.folds,
        partitions: args.partitions as usize,
        seed: 1,
    };
    let c = calibrate::calibrate(&rows, &source, &args.rules, effort, holdout.as_deref())?;
    let fewest = c.points.iter().map(|p| p.min_runs).min().unwrap_or(0);
    if fewest < 16 {
        note!("note: {fewest} runs in the thinnest cell; the procedure (docs/calibration.md) asks for at least 16 seeds per cell");
    }
    let proposed = (c.chosen.f * 100.0).round() / 100.0;
    let mut results = Vec::new();
    if args.checks {
        for check in [Check::WallPressure, Check::CriticalTemperature] {
            note!("running the {check} check at f = {proposed} ...");
            let settings = Settings {
                pressure_calibration: Some(proposed),
                ..Settings::from(Fidelity::Full)
            };
            results.push(checks::run(check, settings, &mut checks::no_recorders)?);
        }
    }
    if args.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "calibration": c,
                "proposed_f": proposed,
                "checks": results,
            }))?
        );
    } else {
        out!("{}", calibrate::markdown(&c));
        out!(
            "proposed default: f = {proposed} (f* rounded to 0.01), {}",
            c.chosen.rule.describe()
        );
        for r in &results {
            out!(
                "{} at f = {proposed}: {} = {:.4} (expected {}, accepted {:.4}..{:.4}): {}",
                r.name,
                r.quantity,
                r.measured,
                r.expected,
                r.accepted.0,
                r.accepted.1,
                if r.passed { "PASS" } else { "FAIL" }
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.shards != Some(0),
        "--shards = 0 is not accepted: the number of shards the sweep was split into, >= 1"
    );
    let prefix = |first: &Path| prefix_for(&args.charts, first.with_file_name("merged"));
    let files = csv_files(&args.inputs)?;
    let prefix = prefix(&files[0]);
    let rows = sweep::merge(&files)?;
    let spec = spec(&args.grid, None)?;
    let by = By {
        time_steps: args.grid.time_steps.is_some(),
        eta: args.grid.eta.is_some(),
    };
    let code = if report_missing(&spec, &rows, args.shards, by) {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    };
    let rows = in_grid(&spec, rows, by);
    let rows = match args.count_from {
        Some(k) => sweep::recounted(rows, k)?,
        None => rows,
    };
    if let Some(out) = &args.out {
        let text = sweep::csv_text(&rows, true)?;
        write_locked(out, &text)?;
    }
    report(&rows, prefix.as_deref())?;
    Ok(code)
}

/// What `sweep merge` was told to select rows by, beside the grid's cells:
/// `--time-steps` and `--eta`, each only when given.
#[derive(Debug, Clone, Copy)]
struct By {
    time_steps: bool,
    eta: bool,
}

/// A run's key as the grid given to `sweep merge` knows it: without
/// `--time-steps`, at any time steps; without `--eta`, at any η.
fn grid_key(mut k: sweep::Key, by: By) -> sweep::Key {
    if !by.time_steps {
        k.11 .0 = 0;
    }
    if !by.eta {
        k.11 .1 = 0;
    }
    k
}

/// Names on standard error the grid's runs the rows lack (the first 20) and,
/// given `--shards`, the shards they belong to; true if any are missing.
fn report_missing(spec: &SweepSpec, rows: &[Row], shards: Option<u64>, by: By) -> bool {
    let have: std::collections::BTreeSet<_> = rows.iter().map(|r| grid_key(r.key(), by)).collect();
    let missing: Vec<_> = spec
        .jobs_all()
        .into_iter()
        .filter(|j| !have.contains(&grid_key(j.key(), by)))
        .collect();
    if missing.is_empty() {
        return false;
    }
    let from: std::collections::BTreeSet<u64> = match shards {
        Some(n) => missing.iter().map(|j| j.shard(n)).collect(),
        None => Default::default(),
    };
    let names: Vec<String> = from
        .iter()
        .map(|s| format!("{s}/{}", shards.unwrap_or(0)))
        .collect();
    note!(
        "missing: {} of {} runs{}",
        missing.len(),
        spec.jobs_all().len(),
        if names.is_empty() {
            String::new()
        } else {
            format!(", from shard(s) {}", names.join(", "))
        }
    );
    for j in missing.iter().take(20) {
        note!(
            "  missing run: alpha = {}, beta = {}, seed = {}",
            j.alpha,
            j.beta,
            j.seed
        );
    }
    true
}

/// The rows of the grid's cells.
///
/// Rows of cells the grid does not hold are named and left out of the
/// tables, as `larson sweep` does with another grid's rows (a β of 0.999
/// would otherwise head a "β = 1.00" column of its own). A cell is its
/// key without the seed: more seeds than --seeds are more runs of the
/// grid's cells, and are kept. Without `--time-steps` a cell is taken at
/// any time steps, so rows of global and block runs stay, as two setups;
/// without `--eta`, at any η, likewise. If no row is in the grid at all, the grid
/// was not given: the rows are taken as they are.
fn in_grid(spec: &SweepSpec, rows: Vec<Row>, by: By) -> Vec<Row> {
    let cell = |k: sweep::Key| {
        let mut k = grid_key(k, by);
        k.2 = 0;
        k
    };
    let grid: std::collections::BTreeSet<_> =
        spec.jobs_all().iter().map(|j| cell(j.key())).collect();
    let (inside, outside): (Vec<Row>, Vec<Row>) = rows
        .into_iter()
        .partition(|r| grid.contains(&cell(r.key())));
    if inside.is_empty() {
        return outside;
    }
    if !outside.is_empty() {
        let mut cells: Vec<String> = outside
            .iter()
            .map(|r| format!("alpha = {}, beta = {}", r.alpha, r.beta))
            .collect();
        cells.dedup();
        cells.truncate(10);
        note!(
            "note: {} rows are of runs outside the grid ({}{}): left out of the tables and of --out",
            outside.len(),
            cells.join("; "),
            if outside.len() > 10 { "; …" } else { "" }
        );
    }
    inside
}
