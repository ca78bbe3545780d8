//! `larson bench`: timings for the closing notes and the README, never for tests.

use std::process::ExitCode;

use larson::bench;
use larson::run::{self, RunOptions};
use larson::scenes::Scene;
use larson::{InitialConditions, Simulation};
use serde_json::json;

use crate::cli::{BenchArgs, BenchCommand};

pub fn bench(args: BenchArgs) -> anyhow::Result<ExitCode> {
    match args.what {
        BenchCommand::Forces { n, secs, json } => {
            for &k in &n {
                anyhow::ensure!(
                    (2..=100_000).contains(&k),
                    "--n = {k} is not accepted: 2 to 100000"
                );
            }
            anyhow::ensure!(
                secs > 0.0 && secs.is_finite(),
                "--secs = {secs} is not accepted: > 0"
            );
            let timings: Vec<_> = n
                .iter()
                .map(|&k| bench::gravity_ns_per_pair(k, secs))
                .collect();
            if json {
                println!("{}", serde_json::to_string_pretty(&timings)?);
            } else {
                println!("{:>7} {:>12} {:>12}", "N", "pairs", "ns/pair");
                for t in &timings {
                    println!("{:>7} {:>12} {:>12.3}", t.n, t.pairs, t.ns_per_pair);
                }
            }
        }
        BenchCommand::Run {
            scene,
            repeats,
            json,
        } => {
            anyhow::ensure!(repeats >= 1, "--repeats = 0 is not accepted: at least 1");
            let (s, seed) = Scene::find(&scene)?;
            let mut walls = Vec::new();
            let mut last = None;
            for _ in 0..repeats {
                let mut sim = Simulation::new(s.params(seed), InitialConditions::Sphere)?;
                let summary = run::run(&mut sim, &mut (), RunOptions::default())?;
                walls.push(summary.wall_secs);
                last = Some(summary);
            }
            walls.sort_by(f64::total_cmp);
            let median = walls[walls.len() / 2];
            let summary = last.expect("at least one repeat");
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&json!({
                        "scene": scene,
                        "median_wall_secs": median,
                        "steps": summary.steps,
                        "stage_secs": summary.stage_secs,
                    }))?
                );
            } else {
                println!(
                    "{scene}: median {median:.3} s over {repeats} runs, {} steps",
                    summary.steps
                );
                println!("stages (last run): {:#?}", summary.stage_secs);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
