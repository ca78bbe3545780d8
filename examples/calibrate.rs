//! The one-time calibration of the pressure factor f (C² = f × C²_virial),
//! by the procedure in `docs/calibration.md`: for each candidate f, run every
//! Table 1 cell with the same seeds and score the mean object counts against
//! Larson's by the mean squared log ratio. Table 2 is not used.
//!
//! cargo run --release --example calibrate -- [SEEDS] [f,f,...]

use larson::physics::run::{self, RunOptions};
use larson::studies::sweep::larson_tables::TABLE_1;
use larson::{InitialConditions, Params, Simulation};
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let factors: Vec<f64> = args
        .get(2)
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![0.4, 0.5, 0.6, 0.7, 0.8, 1.0]);
    println!("f,alpha,beta,larson,mean_objects,mean_largest_share");
    for &f in &factors {
        let jobs: Vec<(f64, f64, f64, u64)> = TABLE_1
            .iter()
            .flat_map(|&(a, b, l)| (0..seeds).map(move |s| (a, b, l, 1000 + s)))
            .collect();
        let results: Vec<(f64, f64, f64, usize, f64)> = jobs
            .par_iter()
            .map(|&(alpha, beta, larson, seed)| {
                let p = Params {
                    alpha,
                    beta,
                    seed,
                    pressure_calibration: f,
                    ..Params::default()
                };
                let mut sim = Simulation::new(p, InitialConditions::Sphere).expect("valid");
                let s = run::run(&mut sim, &mut (), RunOptions::default()).expect("run");
                (alpha, beta, larson, s.object_count, s.largest_share)
            })
            .collect();
        let mut score = 0.0;
        for &(alpha, beta, larson) in &TABLE_1 {
            let cell: Vec<_> = results
                .iter()
                .filter(|r| r.0 == alpha && r.1 == beta)
                .collect();
            let mean = cell.iter().map(|r| r.3 as f64).sum::<f64>() / cell.len() as f64;
            let share = cell.iter().map(|r| r.4).sum::<f64>() / cell.len() as f64;
            println!("{f},{alpha},{beta},{larson},{mean:.2},{share:.3}");
            score += ((mean.max(0.5)) / larson).ln().powi(2);
        }
        eprintln!(
            "f = {f}: mean squared log ratio {:.4}",
            score / TABLE_1.len() as f64
        );
    }
}
