//! Benchmarks (not tests): the cost of the force evaluation per pair
//! interaction, and of whole runs. Used by `larson bench`.

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::physics::forces::gravity::{self, GravityScratch, Kernel};
use crate::physics::initial::rotating_sphere;

/// The gravity kernel's cost at one N.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ForceTiming {
    /// Bodies.
    pub n: usize,
    /// The pair kernel timed.
    pub kernel: Kernel,
    /// Rayon threads available.
    pub threads: usize,
    /// Whether the rows ran as parallel blocks (N at or above the threshold).
    pub blocked: bool,
    /// Pair interactions per evaluation, N(N−1)/2.
    pub pairs: u64,
    /// Evaluations timed.
    pub evaluations: u64,
    /// Median wall time per pair interaction over the repeats, nanoseconds.
    pub ns_per_pair: f64,
}

/// Times the direct-gravity evaluation at `n` bodies with `kernel`, in
/// parallel blocks from `parallel_min_n` bodies: repeats of about
/// `budget_secs / 5` each, median of five.
pub fn gravity_ns_per_pair(
    n: usize,
    budget_secs: f64,
    kernel: Kernel,
    parallel_min_n: usize,
) -> ForceTiming {
    let bodies = rotating_sphere(n, 0.3, 42, 0.0);
    let mut scratch = GravityScratch::new(kernel, parallel_min_n);
    let mut acc = vec![DVec3::ZERO; n];
    let pairs = (n as u64) * (n as u64 - 1) / 2;
    // Warm up first (a quarter of a second: the first wide-vector work of a
    // process runs slow while the core changes its clock and the pages
    // fault in, which read as a slower kernel at the first N measured),
    // then calibrate the number of evaluations per repeat.
    let warm = Instant::now();
    while warm.elapsed().as_secs_f64() < 0.25 {
        std::hint::black_box(gravity::accelerations(&bodies, 0.0, &mut scratch, &mut acc));
    }
    let t = Instant::now();
    let mut calls = 0u64;
    while t.elapsed().as_secs_f64() < 0.05 || calls < 1 {
        std::hint::black_box(gravity::accelerations(&bodies, 0.0, &mut scratch, &mut acc));
        calls += 1;
    }
    let per_call = t.elapsed().as_secs_f64() / calls as f64;
    let evaluations = ((budget_secs / 5.0 / per_call) as u64).max(1);
    let mut samples = Vec::with_capacity(5);
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..evaluations {
            std::hint::black_box(gravity::accelerations(&bodies, 0.0, &mut scratch, &mut acc));
        }
        samples.push(t.elapsed().as_secs_f64() * 1e9 / (evaluations * pairs) as f64);
    }
    samples.sort_by(f64::total_cmp);
    ForceTiming {
        n,
        kernel: scratch.kernel(),
        threads: rayon::current_num_threads(),
        blocked: n >= parallel_min_n,
        pairs,
        evaluations: evaluations * 5,
        ns_per_pair: samples[2],
    }
}
