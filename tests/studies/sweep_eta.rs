//! η, the adaptive step's safety factor: a run and a sweep without `--eta`
//! take the default of the steps they take (0.05 global, 0.035 block), the
//! `eta` column holds the η of each run, files without the column read as
//! 0.05, and rows at two η are never one setup.

use crate::common;

use std::path::Path;

use larson::physics::params::{Params, TimeSteps, DEFAULT_BLOCK_ETA, DEFAULT_ETA};
use larson::studies::sweep::{self, resolution, rule, tables, Row, SweepSpec};

/// One cell, one seed, to 0.3 t_ff.
fn one_run() -> SweepSpec {
    SweepSpec {
        alphas: vec![0.25],
        betas: vec![0.30],
        seeds: 1,
        t_end_tff: 0.3,
        skip_paper_gap: false,
        ..SweepSpec::default()
    }
}

fn block() -> SweepSpec {
    SweepSpec {
        time_steps: TimeSteps::Block,
        ..one_run()
    }
}

fn run(spec: &SweepSpec, out: &Path) -> Vec<Row> {
    sweep::sweep(spec, out, 1, &|_, _| {}).unwrap()
}

const ONE_RUN: [&str; 8] = [
    "--alpha", "0.25", "--beta", "0.3", "--seeds", "1", "--t-end", "0.3",
];

#[test]
fn the_default_eta_is_the_steps_own_and_a_given_eta_wins() {
    assert_eq!((DEFAULT_ETA, DEFAULT_BLOCK_ETA), (0.05, 0.035));
    assert_eq!(TimeSteps::Global.default_eta(), 0.05);
    assert_eq!(TimeSteps::Block.default_eta(), 0.035);
    assert_eq!(TimeSteps::BlockNoLimiter.default_eta(), 0.035);
    // auto is resolved by N first: global below 1 000 bodies, block from there.
    let auto = Params {
        time_steps: TimeSteps::Auto,
        ..Params::default()
    };
    assert_eq!(auto.default_eta(999), 0.05);
    assert_eq!(auto.default_eta(1000), 0.035);
    // The sweep: each job carries the η it runs at, and its run takes it.
    assert_eq!(one_run().resolved_eta(), 0.05);
    assert_eq!(block().resolved_eta(), 0.035);
    assert_eq!(one_run().jobs()[0].eta, 0.05);
    let job = block().jobs()[0];
    assert_eq!(job.eta, 0.035);
    assert_eq!(job.params(0.3).step_control.eta, 0.035);
    let given = SweepSpec {
        eta: Some(0.05),
        ..block()
    };
    assert_eq!(given.jobs()[0].eta, 0.05);
    // Two η are two runs: two keys.
    assert_ne!(given.jobs()[0].key(), job.key());
    assert_eq!(
        SweepSpec {
            eta: Some(0.05),
            ..one_run()
        }
        .jobs()[0]
            .key(),
        one_run().jobs()[0].key()
    );
}

/// The η a `larson` run with `base` and then `args` reports in its JSON.
fn eta_of_run(base: &[&str], args: &[&str]) -> f64 {
    let all: Vec<&str> = base.iter().chain(args).copied().collect();
    common::json_of(&all)["params"]["step_control"]["eta"]
        .as_f64()
        .unwrap()
}

#[test]
fn a_run_takes_the_eta_of_its_steps_and_a_branch_keeps_its_recordings() {
    let eta = |args: &[&str]| eta_of_run(&["run", "--n", "150", "--t-end", "0.05", "--json"], args);
    assert_eq!(eta(&[]), 0.05);
    assert_eq!(eta(&["--time-steps", "block"]), 0.035);
    assert_eq!(eta(&["--time-steps", "block-no-limiter"]), 0.035);
    assert_eq!(eta(&["--time-steps", "auto"]), 0.05);
    assert_eq!(eta(&["--time-steps", "block", "--eta", "0.05"]), 0.05);
    assert_eq!(eta(&["--eta", "0.02"]), 0.02);
    // A block run recorded at another η (0.05, as every block run before
    // the default moved, or any): a branch without --eta keeps it, also when
    // it names the same steps; one that changes the steps takes theirs.
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("block.rrd");
    let o = common::larson()
        .args([
            "run",
            "--n",
            "150",
            "--t-end",
            "0.2",
            "--time-steps",
            "block",
            "--eta",
            "0.02",
            "--quiet",
            "--out",
        ])
        .arg(&rec)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let from = [
        "run",
        "--from",
        rec.to_str().unwrap(),
        "--at",
        "0.1",
        "--json",
        "--quiet",
    ];
    let branch = |args: &[&str]| eta_of_run(&from, args);
    assert_eq!(branch(&[]), 0.02);
    assert_eq!(branch(&["--time-steps", "block"]), 0.02);
    assert_eq!(branch(&["--time-steps", "global"]), 0.05);
    assert_eq!(branch(&["--time-steps", "block-no-limiter"]), 0.035);
    assert_eq!(branch(&["--eta", "0.01"]), 0.01);
}

#[test]
fn a_sweep_records_each_runs_eta_and_a_merge_keeps_two_etas_as_two_setups() {
    let dir = tempfile::tempdir().unwrap();
    let default = dir.path().join("default.csv");
    let old = dir.path().join("old.csv");
    let o = common::larson()
        .arg("sweep")
        .args(ONE_RUN)
        .args(["--time-steps", "block", "--quiet", "--no-charts", "--out"])
        .arg(&default)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains(", block steps, η = 0.035)"), "{stdout}");
    assert!(sweep::header().contains(",time_steps,eta,t_end_tff,"));
    let text = std::fs::read_to_string(&default).unwrap();
    assert!(
        text.lines().nth(1).unwrap().contains(",block,0.035,0.3,"),
        "{text}"
    );
    let rows = sweep::read_rows(&default).unwrap();
    assert_eq!(rows[0], sweep::run_job(&block().jobs()[0], 0.3).unwrap());
    let at_old = SweepSpec {
        eta: Some(0.05),
        ..block()
    };
    let old_rows = run(&at_old, &old);
    assert_eq!(old_rows[0].eta, 0.05);
    // A different η moves the trajectory: the energy budgets differ.
    assert_ne!(
        old_rows[0].energy_budget_residual,
        rows[0].energy_budget_residual
    );
    let both = sweep::merge(&[default.clone(), old.clone()]).unwrap();
    let groups = tables::groups(&both);
    assert_eq!(
        groups.iter().map(|g| g.0.eta).collect::<Vec<_>>(),
        [0.035, 0.05]
    );
    assert!(groups[0].0.describe().ends_with(", block steps, η = 0.035"));
    assert!(groups[1].0.describe().ends_with(", block steps"));
    assert_eq!(
        groups[0].0.file_part(&[groups[0].0, groups[1].0]),
        "eta0.035"
    );
    // `sweep merge --eta 0.05` keeps the 0.05 row alone; without --eta both.
    let merged = dir.path().join("merged.csv");
    let merge = |eta: Option<&str>| {
        let mut c = common::larson();
        c.args(["sweep", "merge"])
            .arg(&default)
            .arg(&old)
            .args(ONE_RUN)
            .args(["--time-steps", "block", "--no-charts", "--out"])
            .arg(&merged);
        if let Some(e) = eta {
            c.args(["--eta", e]);
        }
        let o = c.output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        sweep::read_rows(&merged).unwrap()
    };
    assert_eq!(merge(None).len(), 2);
    let kept = merge(Some("0.05"));
    assert_eq!(kept.len(), 1);
    assert_eq!(kept[0].eta, 0.05);
    // Two η at one N are not one resolution study's column.
    let mut big = rows[0].clone();
    big.n = 1500;
    let mut other = big.clone();
    other.seed = 2;
    other.eta = 0.05;
    let rule = rule::TABLES_RULE;
    let err = resolution::resolution(&[rows[0].clone(), big.clone(), other], rule).unwrap_err();
    assert!(err.to_string().contains("one eta at one N"), "{err}");
    // One η at each N, a different one at each: accepted, and said per cell.
    let mut small = rows[0].clone();
    small.eta = 0.05;
    let r = resolution::resolution(&[small, big], rule).unwrap();
    assert_eq!(
        r.cells.iter().map(|c| c.eta).collect::<Vec<_>>(),
        [0.05, 0.035]
    );
}

#[test]
fn a_file_without_the_column_reads_as_0_05_and_is_not_appended_to() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.csv");
    let header = sweep::header().replace(",eta", "");
    assert_ne!(header, sweep::header());
    let text = format!(
        "{header}\n0.25,0.3,1,150,1,3,0.6,union,1,0.005,0,block,0.3,0,0,0,,100,0.001,0,0,0\n"
    );
    std::fs::write(&old, &text).unwrap();
    let rows = sweep::read_rows(&old).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!((rows[0].time_steps, rows[0].eta), (TimeSteps::Block, 0.05));
    let err = sweep::sweep(&block(), &old, 1, &|_, _| panic!("must not run")).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("older larson") && message.contains("eta"),
        "{message}"
    );
    assert_eq!(std::fs::read_to_string(&old).unwrap(), text);
}

#[test]
fn a_bad_eta_is_refused_naming_the_flag_and_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bad.csv");
    let o = common::larson()
        .arg("sweep")
        .args(ONE_RUN)
        .args(["--eta", "0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("--eta") && stderr.contains('0'), "{stderr}");
    assert!(!out.exists());
}
