//! The sweep at block time steps: `--time-steps` reaches each run, the
//! `time_steps` column holds what the run took (never `auto`), files
//! without the column read as global, and global and block rows are never
//! one setup.

use crate::common;

use std::path::Path;

use larson::physics::params::TimeSteps;
use larson::studies::sweep::{self, tables, Row, SweepSpec};

/// One cell, one seed, to 0.5 t_ff.
fn one_run() -> SweepSpec {
    SweepSpec {
        alphas: vec![0.25],
        betas: vec![0.30],
        seeds: 1,
        t_end_tff: 0.5,
        skip_paper_gap: false,
        ..SweepSpec::default()
    }
}

fn run(spec: &SweepSpec, out: &Path) -> Vec<Row> {
    sweep::sweep(spec, out, 1, &|_, _| {}).unwrap()
}

/// The grid of `one_run` on the command line.
const ONE_RUN: [&str; 8] = [
    "--alpha", "0.25", "--beta", "0.3", "--seeds", "1", "--t-end", "0.5",
];

#[test]
fn a_sweep_at_block_steps_writes_block_rows_and_its_tables_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("block.csv");
    let o = common::larson()
        .arg("sweep")
        .args(ONE_RUN)
        .args(["--time-steps", "block", "--quiet", "--no-charts", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains(", block steps, η = 0.035)"), "{stdout}");
    let rows = sweep::read_rows(&out).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].time_steps, TimeSteps::Block);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with(&sweep::header()), "{text}");
    assert!(sweep::header().contains(",min_jeans_fraction,time_steps,eta,t_end_tff,"));
    assert!(text.lines().nth(1).unwrap().contains(",block,"), "{text}");
    // The row is the run at block steps, and not the global run's key.
    let spec = SweepSpec {
        time_steps: TimeSteps::Block,
        ..one_run()
    };
    let job = spec.jobs()[0];
    assert_eq!(job.params(0.5).time_steps, TimeSteps::Block);
    assert_eq!(rows[0], sweep::run_job(&job, 0.5).unwrap());
    assert_ne!(rows[0].key(), one_run().jobs()[0].key());
    // A resume finds it done; a global sweep into the same file runs its own row.
    sweep::sweep(&spec, &out, 1, &|_, _| panic!("the block run is done")).unwrap();
    let global = sweep::sweep_report(&one_run(), &out, 1, &|_, _| {}).unwrap();
    assert_eq!((global.already, global.other_grid), (0, 1));
    assert_eq!(global.rows[0].time_steps, TimeSteps::Global);
    assert!(text.lines().nth(1).unwrap() != row_line(&global.rows[0]));
}

fn row_line(r: &Row) -> String {
    sweep::csv_text(std::slice::from_ref(r), false)
        .unwrap()
        .trim_end()
        .to_string()
}

#[test]
fn auto_is_recorded_as_the_steps_the_run_took() {
    // Below 1 000 bodies auto is global: the same jobs, keys and shards.
    let auto = SweepSpec {
        time_steps: TimeSteps::Auto,
        ..one_run()
    };
    assert_eq!(auto.resolved_time_steps(), TimeSteps::Global);
    assert_eq!(auto.jobs(), one_run().jobs());
    assert_eq!(auto.jobs()[0].shard(7), one_run().jobs()[0].shard(7));
    // From 1 000 bodies it is block, in the job and so in its key.
    let big = SweepSpec {
        n: 1000,
        ..auto.clone()
    };
    assert!(big
        .jobs_all()
        .iter()
        .all(|j| j.time_steps == TimeSteps::Block));
    // A global file resumed at auto: nothing left to run.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto.csv");
    let global = run(&one_run(), &out);
    let again = sweep::sweep(&auto, &out, 1, &|_, _| panic!("auto at N = 150 is global")).unwrap();
    assert_eq!(again, global);
}

#[test]
fn a_file_without_the_column_reads_as_global_and_is_not_appended_to() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.csv");
    let header = sweep::header().replace(",time_steps,eta", "");
    assert_ne!(header, sweep::header());
    let text =
        format!("{header}\n0.25,0.3,1,150,1,3,0.6,union,1,0.005,0,0.5,0,0,0,,100,0.001,0,0,0\n");
    std::fs::write(&old, &text).unwrap();
    let rows = sweep::read_rows(&old).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].time_steps, TimeSteps::Global);
    // The docs' sweeps, written before the column, read as global too.
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/sweep/table-sweep.csv");
    let rows = sweep::read_rows(&docs).unwrap();
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r.time_steps == TimeSteps::Global));
    // A resume into it is refused, naming the column, the file untouched.
    let err = sweep::sweep(&one_run(), &old, 1, &|_, _| panic!("must not run")).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("older larson") && message.contains("time_steps"),
        "{message}"
    );
    assert_eq!(std::fs::read_to_string(&old).unwrap(), text);
}

#[test]
fn a_merge_of_a_global_and_a_block_file_keeps_two_setups() {
    let dir = tempfile::tempdir().unwrap();
    let global = dir.path().join("global.csv");
    let block = dir.path().join("block.csv");
    run(&one_run(), &global);
    let spec = SweepSpec {
        time_steps: TimeSteps::Block,
        ..one_run()
    };
    run(&spec, &block);
    let rows = sweep::merge(&[global.clone(), block.clone()]).unwrap();
    assert_eq!(rows.len(), 2);
    let groups = tables::groups(&rows);
    assert_eq!(groups.len(), 2, "{groups:?}");
    assert_eq!(
        groups.iter().map(|g| g.0.time_steps).collect::<Vec<_>>(),
        [TimeSteps::Global, TimeSteps::Block]
    );
    assert!(!groups[0].0.describe().contains("steps"));
    assert!(groups[1].0.describe().ends_with(", block steps, η = 0.035"));
    assert_eq!(
        groups[1].0.file_part(&[groups[0].0, groups[1].0]),
        "block-eta0.035"
    );
    // On the command line: both kept without --time-steps, one table each.
    let merged = dir.path().join("merged.csv");
    let o = common::larson()
        .args(["sweep", "merge"])
        .arg(&global)
        .arg(&block)
        .args(ONE_RUN)
        .args(["--no-charts", "--out"])
        .arg(&merged)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert_eq!(stdout.matches("Table 1.").count(), 2, "{stdout}");
    // Each block table says so, each global one reads as before.
    let labelled = stdout.matches(", block steps, η = 0.035)").count();
    assert!(
        labelled > 0 && labelled == stdout.matches("k = 1)").count(),
        "{stdout}"
    );
    assert_eq!(sweep::read_rows(&merged).unwrap(), rows);
    // With --time-steps block, the global row is outside the grid.
    let o = common::larson()
        .args(["sweep", "merge"])
        .arg(&global)
        .arg(&block)
        .args(ONE_RUN)
        .args(["--time-steps", "block", "--no-charts", "--out"])
        .arg(&merged)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("outside the grid"), "{stderr}");
    let kept = sweep::read_rows(&merged).unwrap();
    assert_eq!(kept.len(), 1);
    assert_eq!(kept[0].time_steps, TimeSteps::Block);
}

#[test]
fn a_bad_time_steps_value_is_refused_naming_the_flag_and_the_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bad.csv");
    let o = common::larson()
        .arg("sweep")
        .args(ONE_RUN)
        .args(["--time-steps", "fast", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("invalid value 'fast' for '--time-steps")
            && stderr.contains("global, block, block-no-limiter, auto"),
        "{stderr}"
    );
    assert!(!out.exists());
}
