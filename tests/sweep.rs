//! The Tables sweep: rows, resume, shards, threads, bad input.

mod common;

use std::path::Path;

use larson::studies::sweep::{self, Row, SweepSpec};

fn tiny() -> SweepSpec {
    SweepSpec {
        alphas: vec![0.25, 0.10],
        betas: vec![0.30],
        seeds: 2,
        t_end_tff: 1.5,
        skip_paper_gap: false,
        ..SweepSpec::default()
    }
}

fn run(spec: &SweepSpec, out: &Path, threads: usize) -> Vec<Row> {
    sweep::sweep(spec, out, threads, &|_, _| {}).unwrap()
}

#[test]
fn a_tiny_sweep_gives_the_expected_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tiny.csv");
    let rows = run(&tiny(), &out, 2);
    assert_eq!(rows.len(), 4);
    // Each row is what a single run of that job gives.
    for job in tiny().jobs() {
        let expected = sweep::run_job(&job, 1.5).unwrap();
        let got = rows
            .iter()
            .find(|r| r.key() == job.key())
            .expect("a row per job");
        assert_eq!(got, &expected);
    }
    // The CSV holds the same rows, with the documented columns.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("alpha,beta,seed,n,"));
    let mut back = sweep::read_rows(&out).unwrap();
    sweep::sort_rows(&mut back);
    assert_eq!(back, rows);
    assert!(
        rows.iter().any(|r| r.object_count > 0),
        "the cold cell forms objects by 1.5 t_ff"
    );
}

#[test]
fn a_resumed_sweep_skips_done_rows_and_gives_identical_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("resume.csv");
    let half = SweepSpec { seeds: 1, ..tiny() };
    run(&half, &out, 2);
    let computed = std::sync::atomic::AtomicUsize::new(0);
    let rows = sweep::sweep(&tiny(), &out, 2, &|_, _| {
        computed.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    })
    .unwrap();
    assert_eq!(
        computed.into_inner(),
        2,
        "only the two missing runs are computed"
    );
    let fresh = run(&tiny(), &dir.path().join("fresh.csv"), 2);
    assert_eq!(rows, fresh);
    assert_eq!(
        sweep::read_rows(&out).unwrap().len(),
        4,
        "no row written twice"
    );
    // A third run computes nothing.
    let again = sweep::sweep(&tiny(), &out, 2, &|_, _| panic!("nothing left to run")).unwrap();
    assert_eq!(again, fresh);
}

#[test]
fn merged_shards_equal_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let whole = run(&tiny(), &dir.path().join("whole.csv"), 2);
    let mut files = Vec::new();
    let mut sizes = Vec::new();
    for i in 0..3 {
        let f = dir.path().join(format!("shard-{i}.csv"));
        let rows = run(
            &SweepSpec {
                shard: Some((i, 3)),
                ..tiny()
            },
            &f,
            1,
        );
        sizes.push(rows.len());
        files.push(f);
    }
    assert_eq!(
        sizes.iter().sum::<usize>(),
        4,
        "each run in exactly one shard: {sizes:?}"
    );
    assert_eq!(sweep::merge(&files).unwrap(), whole);
}

#[test]
fn one_and_two_threads_give_bitwise_identical_rows() {
    let dir = tempfile::tempdir().unwrap();
    let one = run(&tiny(), &dir.path().join("one.csv"), 1);
    let two = run(&tiny(), &dir.path().join("two.csv"), 2);
    assert_eq!(one, two);
    let bits = |rows: &[Row]| {
        rows.iter()
            .map(|r| {
                (
                    r.largest_share.to_bits(),
                    r.energy_budget_residual.to_bits(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&two));
}

#[test]
fn bad_sweep_input_is_refused_clearly() {
    for (args, expected) in [
        (vec!["--alpha", "1.5"], "--alpha = 1.5 is not accepted"),
        (vec!["--alpha", "0"], "--alpha = 0 is not accepted"),
        (vec!["--alpha", ""], "invalid value '' for '--alpha"),
        (vec!["--beta", ""], "invalid value '' for '--beta"),
        (vec!["--shard", "3/2"], "--shard = 3/2 is not accepted"),
        (vec!["--seeds", "0"], "--seeds = 0 is not accepted"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("bad.csv");
        let o = common::larson()
            .arg("sweep")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        // A value clap cannot parse is clap's usage error (exit 2); a parsed
        // value outside its range is ours (exit 1).
        let code = if expected.starts_with("invalid value") {
            2
        } else {
            1
        };
        assert_eq!(o.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left a file");
    }
}

#[test]
fn the_default_grid_is_the_papers() {
    let spec = SweepSpec::default();
    let jobs = spec.jobs_all();
    assert_eq!(
        jobs.len(),
        20 * 8,
        "20 cells (no alpha = 0.07, beta = 0.11) x 8 seeds"
    );
    assert!(!jobs.iter().any(|j| j.alpha == 0.07 && j.beta == 0.11));
}
