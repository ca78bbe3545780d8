//! `larson bench active-gravity`: gravity for the active bodies of a block
//! time step, direct and by the tree, against the full evaluations.

use std::time::Instant;

use glam::DVec3;
use larson::physics::forces::gravity::{self, GravityScratch, Kernel};
use larson::physics::forces::tree::{self, TreeScratch};
use larson::physics::initial::rotating_sphere;
use larson::physics::params::Params;
use serde::Serialize;

/// One N and active fraction: milliseconds per evaluation.
#[derive(Debug, Serialize)]
struct Row {
    n: usize,
    fraction: f64,
    active: usize,
    kernel: &'static str,
    theta: f64,
    /// `gravity::forces`, every body (symmetric loop).
    full_direct_ms: f64,
    /// The active bodies' one-sided rows (`accelerations_of` with no switch).
    active_rows_ms: f64,
    /// `gravity::accelerations_of` as a run calls it (the full kernel from
    /// the kernel's crossover, `Kernel::active_full_from`, on).
    accelerations_of_ms: f64,
    /// `tree::accelerations`, every body.
    full_tree_ms: f64,
    /// `tree::accelerations_of`.
    tree_of_ms: f64,
}

/// One N: the active fraction above which the full kernel is faster.
#[derive(Debug, Serialize)]
struct Crossover {
    n: usize,
    kernel: &'static str,
    /// The full direct kernel's time over the one-sided rows' for every
    /// body, the fastest of interleaved calls of each: the rows' cost is k
    /// rows of N − 1 pairs, so this is the fraction where the two cost the same.
    fraction: f64,
}

/// The full kernel's time against all N one-sided rows', calls of the two
/// interleaved for `secs` (at least five of each), the fastest of each
/// (the least disturbed by other work on a shared machine).
fn crossover(
    bodies: &larson::physics::bodies::Bodies,
    softening: f64,
    scratch: &mut GravityScratch,
    secs: f64,
) -> f64 {
    let n = bodies.len();
    let all: Vec<u32> = (0..n as u32).collect();
    let mut acc = vec![DVec3::ZERO; n];
    scratch.set_active_full_from(f64::INFINITY);
    let (mut full, mut rows) = (f64::INFINITY, f64::INFINITY);
    let start = Instant::now();
    let mut rounds = 0;
    while rounds < 5 || start.elapsed().as_secs_f64() < secs {
        let t = Instant::now();
        gravity::forces(bodies, softening, scratch, &mut acc);
        full = full.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        gravity::accelerations_of(bodies, softening, &all, scratch, &mut acc);
        rows = rows.min(t.elapsed().as_secs_f64());
        rounds += 1;
    }
    scratch.set_active_full_from(kernel_default(scratch));
    full / rows
}

/// The crossover a scratch of this kernel starts with.
fn kernel_default(scratch: &GravityScratch) -> f64 {
    scratch.kernel().active_full_from()
}

/// Runs the bench and prints the table (or JSON).
pub(super) fn active_gravity(
    ns: &[usize],
    fractions: &[f64],
    secs: f64,
    kernel: Option<Kernel>,
    json: bool,
) -> anyhow::Result<()> {
    for &f in fractions {
        anyhow::ensure!(
            f > 0.0 && f <= 1.0,
            "--fractions {f} is not accepted: each in (0, 1]"
        );
    }
    let kernel = kernel.unwrap_or_else(Kernel::detect);
    anyhow::ensure!(
        kernel.available(),
        "--kernel {} is not accepted on this CPU: it lacks the instructions (use scalar)",
        kernel.name()
    );
    let params = Params::default();
    let (softening, theta) = (params.softening, params.theta);
    if !json {
        out!(
            "kernel {}, tree theta {theta}, accelerations_of's crossover {} (ms per evaluation)",
            kernel.name(),
            kernel.active_full_from()
        );
        out!(
            "{:>6} {:>6} {:>6} {:>11} {:>11} {:>9} {:>11} {:>10} {:>9}",
            "N",
            "frac",
            "active",
            "full direct",
            "active rows",
            "_of",
            "rows/full",
            "full tree",
            "tree _of"
        );
    }
    let (mut rows, mut crossovers) = (Vec::new(), Vec::new());
    for &n in ns {
        let bodies = rotating_sphere(n, params.beta, 42, softening);
        let mut acc = vec![DVec3::ZERO; n];
        let mut direct = GravityScratch::new(kernel, gravity::PARALLEL_MIN_N);
        let mut trees = TreeScratch::default();
        let full_direct = time(secs, || {
            gravity::forces(&bodies, softening, &mut direct, &mut acc)
        });
        let full_tree = time(secs, || {
            tree::accelerations(&bodies, softening, theta, &mut trees, &mut acc);
        });
        for &fraction in fractions {
            // Spread over the indices (the cloud's bodies lie at random, so
            // over the volume too: the tree's worst case, every group touched soonest).
            let k = ((fraction * n as f64).round() as usize).clamp(1, n);
            let active: Vec<u32> = (0..k).map(|t| (t * n / k) as u32).collect();
            direct.set_active_full_from(f64::INFINITY);
            let active_rows = time(secs, || {
                gravity::accelerations_of(&bodies, softening, &active, &mut direct, &mut acc)
            });
            direct.set_active_full_from(kernel.active_full_from());
            let accelerations_of = time(secs, || {
                gravity::accelerations_of(&bodies, softening, &active, &mut direct, &mut acc)
            });
            let tree_of = time(secs, || {
                tree::accelerations_of(&bodies, softening, theta, &active, &mut trees, &mut acc)
            });
            let row = Row {
                n,
                fraction,
                active: k,
                kernel: kernel.name(),
                theta,
                full_direct_ms: 1e3 * full_direct,
                active_rows_ms: 1e3 * active_rows,
                accelerations_of_ms: 1e3 * accelerations_of,
                full_tree_ms: 1e3 * full_tree,
                tree_of_ms: 1e3 * tree_of,
            };
            if !json {
                out!(
                    "{:>6} {:>6} {:>6} {:>11.3} {:>11.3} {:>9.3} {:>11.2} {:>10.3} {:>9.3}",
                    row.n,
                    row.fraction,
                    row.active,
                    row.full_direct_ms,
                    row.active_rows_ms,
                    row.accelerations_of_ms,
                    row.active_rows_ms / row.full_direct_ms,
                    row.full_tree_ms,
                    row.tree_of_ms
                );
            }
            rows.push(row);
        }
        let c = Crossover {
            n,
            kernel: kernel.name(),
            fraction: crossover(&bodies, softening, &mut direct, 2.0 * secs),
        };
        if !json {
            out!(
                "{:>6} crossover: the full kernel is faster from {:.2} of the bodies active (full / all rows, fastest of interleaved calls)",
                n,
                c.fraction
            );
        }
        crossovers.push(c);
    }
    if json {
        out!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "rows": rows,
                "crossovers": crossovers,
            }))?
        );
    }
    Ok(())
}

/// Median seconds per call of `f`: after a warm-up call, calls timed one by
/// one until `secs` have passed (at least three).
fn time(secs: f64, mut f: impl FnMut()) -> f64 {
    f();
    let start = Instant::now();
    let mut samples = Vec::new();
    while samples.len() < 3 || start.elapsed().as_secs_f64() < secs {
        let t = Instant::now();
        f();
        samples.push(t.elapsed().as_secs_f64());
    }
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}
