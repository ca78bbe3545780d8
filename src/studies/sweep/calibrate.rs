//! The joint fit of the pressure factor f and the object-counting rule
//! (`larson sweep calibrate`, `docs/calibration.md`), from the rows of a
//! calibration scan: one sweep over several f (`--pressure-calibration LIST`)
//! with the lowest rule considered (`--min-particles 2`).
//!
//! **The counting rule is recounted, not rerun.** Which bodies count as
//! objects does not change the dynamics (it names events only), so a row
//! recorded at min-particles 2 holds, in `object_particles`, every body of 2
//! particles or more: the count and largest share under any rule r ≥ 2 follow
//! from it. Rows of one setup only (N, k, t_end): the scan's.
//!
//! **The score** of a pair (f, r) treats both tables alike, each cell's
//! deviation in units of its reproduction target:
//! S = mean over the 40 cells of both tables of (ours − Larson's)² / tol²,
//! tol = max(1, 0.25 × Larson's) objects (Table 1) or 7 points (Table 2), so
//! a cell within target adds at most 1. Beside S, the cells within target.
//!
//! **The fit.** For each rule, S at the scanned f; f* is the vertex of the
//! least-squares parabola through all of them (each f's runs are a fresh
//! sample of a chaotic outcome, so S is noisy from one f to the next and a
//! parabola through three neighbours would follow the noise). If the vertex
//! falls outside the scan, or S has no minimum, f* is the lowest point,
//! reported as at the scan's edge: extend the scan.
//! The chosen pair is the rule with the lower S(f*).
//!
//! **The uncertainty of f** by the bootstrap over seeds: each resample draws,
//! per cell, as many seeds as the cell has, with replacement, the same seeds
//! at every f (a seed is one initial cloud, run at each f), and repeats the
//! fit. Reported: the median and the 16th–84th percentiles of f*, and how
//! often each rule wins. The generator is seeded, so the report is
//! reproducible. The bootstrap sees the seeds' scatter only: each f's runs
//! are fresh chaotic samples, so S also scatters from one f to the next;
//! refitting with one scanned f left out at a time gives that spread.

use std::path::Path;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::larson_tables::{lookup, TABLE_1, TABLE_2};
use super::Row;
use crate::error::{Error, Result};

/// One run's outcome under a counting rule.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Outcome {
    objects: f64,
    largest_pct: f64,
}

/// A row's object count and largest share (percent) under `rule`, from its
/// `object_particles`; `None` if the row was counted with a higher rule
/// (its smaller bodies are not in the row).
pub fn recount(row: &Row, rule: u32) -> Option<(usize, f64)> {
    if rule < row.min_particles {
        return None;
    }
    let particles: Vec<u32> = row
        .object_particles
        .split(';')
        .filter(|s| !s.is_empty())
        .filter_map(|s| s.parse().ok())
        .filter(|&p| p >= rule)
        .collect();
    let largest = particles.iter().copied().max().unwrap_or(0);
    Some((particles.len(), 100.0 * largest as f64 / row.n as f64))
}

/// One scanned pair (f, rule).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Pressure calibration factor f.
    pub f: f64,
    /// Counting rule: objects of at least this many particles.
    pub rule: u32,
    /// The joint score S (module docs).
    pub score: f64,
    /// Table 1 cells within target.
    pub table1_within: usize,
    /// Table 2 cells within target.
    pub table2_within: usize,
    /// Cells scored (of each table).
    pub cells: usize,
    /// Fewest runs in a cell.
    pub min_runs: usize,
}

/// The fit for one rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleFit {
    /// Counting rule.
    pub rule: u32,
    /// Fitted f*.
    pub f: f64,
    /// S at f* (the fitted parabola's value there, or the lowest point's).
    pub score: f64,
    /// The lowest point is at the scan's edge: f* is a bound, not a fit.
    pub at_edge: bool,
}

/// What the calibration found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Every scanned (f, rule), f ascending within each rule.
    pub points: Vec<Point>,
    /// The fit per rule.
    pub fits: Vec<RuleFit>,
    /// The chosen pair: the rule with the lowest S(f*).
    pub chosen: RuleFit,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Median f* of the chosen rule over the resamples.
    pub f_median: f64,
    /// 16th and 84th percentiles of f* (chosen rule).
    pub f_interval: (f64, f64),
    /// Fraction of resamples in which each rule gives the lower S(f*).
    pub rule_wins: Vec<(u32, f64)>,
    /// Lowest and highest f* (chosen rule) when one scanned f at a time is
    /// left out: the spread from the scan's own f-to-f scatter, which the
    /// bootstrap over seeds does not see (each f's runs are a fresh chaotic
    /// sample). `None` with fewer than four scanned f.
    pub f_leave_one_out: Option<(f64, f64)>,
    /// The scanned f nearest the chosen f*, and its point: the tables one
    /// would get from the scan's own rows.
    pub nearest: Point,
}

/// The cells both tables have (Larson's values), in the paper's order.
fn paper_cells() -> Vec<(f64, f64, f64, f64)> {
    TABLE_1
        .iter()
        .filter_map(|&(a, b, l1)| lookup(&TABLE_2, a, b).map(|l2| (a, b, l1, l2)))
        .collect()
}

/// The scan's data: for each f, for each paper cell, the runs by seed.
struct Scan {
    fs: Vec<f64>,
    /// cells[c] = (Larson's T1, T2, seeds in the cell (common to every f)).
    cells: Vec<(f64, f64, Vec<u64>)>,
    /// rows[fi][c][si]: the row of f fs[fi], cell c, seed cells[c].2[si].
    rows: Vec<Vec<Vec<Row>>>,
}

fn scan(rows: &[Row], source: &Path) -> Result<Scan> {
    let bad = |message: String| {
        Error::SweepCsv {
        path: source.to_path_buf(),
        message: format!("not a calibration scan: {message} (a scan is the rows of one N, k and end time at two or more f, every f with the same seeds in each of Larson's cells)"),
    }
    };
    let first = rows.first().ok_or_else(|| bad("no rows".into()))?.clone();
    if let Some(r) = rows.iter().find(|r| {
        r.n != first.n
            || r.neighbours != first.neighbours
            || r.pair_rule != first.pair_rule
            || r.merged_pressure != first.merged_pressure
            || r.capture_radius != first.capture_radius
            || (r.t_end_tff - first.t_end_tff).abs() > 1e-6
    }) {
        return Err(bad(format!(
            "rows of two setups (N = {}, k = {}, {} pairs, merged pressure × {}, r_c = {}, t_end {:.2} and N = {}, k = {}, {} pairs, merged pressure × {}, r_c = {}, t_end {:.2})",
            first.n, first.neighbours, first.pair_rule, first.merged_pressure, first.capture_radius, first.t_end_tff,
            r.n, r.neighbours, r.pair_rule, r.merged_pressure, r.capture_radius, r.t_end_tff
        )));
    }
    let mut fs: Vec<f64> = rows.iter().map(|r| r.pressure_calibration).collect();
    fs.sort_by(f64::total_cmp);
    fs.dedup();
    if fs.len() < 2 {
        return Err(bad(format!("one f only ({})", fs[0])));
    }
    let mut cells = Vec::new();
    let mut by_f: Vec<Vec<Vec<Row>>> = vec![Vec::new(); fs.len()];
    for (a, b, l1, l2) in paper_cells() {
        let seeds_at = |f: f64| {
            let mut s: Vec<u64> = rows
                .iter()
                .filter(|r| r.pressure_calibration == f && r.alpha == a && r.beta == b)
                .map(|r| r.seed)
                .collect();
            s.sort_unstable();
            s.dedup();
            s
        };
        let seeds = seeds_at(fs[0]);
        if seeds.is_empty() {
            continue;
        }
        if let Some(&f) = fs.iter().find(|&&f| seeds_at(f) != seeds) {
            return Err(bad(format!(
                "alpha = {a}, beta = {b} has other seeds at f = {f} than at f = {}",
                fs[0]
            )));
        }
        for (fi, &f) in fs.iter().enumerate() {
            by_f[fi].push(
                seeds
                    .iter()
                    .map(|&s| {
                        rows.iter()
                            .find(|r| {
                                r.pressure_calibration == f
                                    && r.alpha == a
                                    && r.beta == b
                                    && r.seed == s
                            })
                            .cloned()
                            .expect("the seed is in the cell")
                    })
                    .collect(),
            );
        }
        cells.push((l1, l2, seeds));
    }
    if cells.is_empty() {
        return Err(bad("no cell of Larson's tables".into()));
    }
    Ok(Scan {
        fs,
        cells,
        rows: by_f,
    })
}

/// S and the cells within target, for f index `fi`, `rule`, with the seeds
/// of cell c taken at indices `pick[c]`.
fn score(scan: &Scan, fi: usize, rule: u32, pick: &[Vec<usize>]) -> (f64, usize, usize) {
    let (mut s, mut t1, mut t2) = (0.0, 0, 0);
    for (c, (l1, l2, _)) in scan.cells.iter().enumerate() {
        let runs: Vec<Outcome> = pick[c]
            .iter()
            .map(|&i| {
                let (objects, largest_pct) =
                    recount(&scan.rows[fi][c][i], rule).expect("rules checked");
                Outcome {
                    objects: objects as f64,
                    largest_pct,
                }
            })
            .collect();
        let n = runs.len() as f64;
        let objects = runs.iter().map(|o| o.objects).sum::<f64>() / n;
        let largest = runs.iter().map(|o| o.largest_pct).sum::<f64>() / n;
        let d1 = (objects - l1) / (0.25 * l1).max(1.0);
        let d2 = (largest - l2) / 7.0;
        s += d1 * d1 + d2 * d2;
        t1 += usize::from(d1.abs() <= 1.0);
        t2 += usize::from(d2.abs() <= 1.0);
    }
    (s / (2 * scan.cells.len()) as f64, t1, t2)
}

/// The vertex of the least-squares parabola through all (xs, ys): (x*, y*,
/// at_edge). At the scan's edge (x* outside the scanned range, or no
/// minimum: the parabola opens downwards, or fewer than three points) it is
/// the lowest point, flagged.
fn vertex(xs: &[f64], ys: &[f64]) -> (f64, f64, bool) {
    let i = (0..ys.len())
        .min_by(|&a, &b| ys[a].total_cmp(&ys[b]))
        .unwrap_or(0);
    let lowest = (xs[i], ys[i], true);
    if xs.len() < 3 {
        return lowest;
    }
    // Normal equations of y = a + b u + c u², u = x − mean (centred for conditioning).
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let mut m = [[0.0f64; 4]; 3];
    for (&x, &y) in xs.iter().zip(ys) {
        let u = x - mean;
        let basis = [1.0, u, u * u];
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] += basis[r] * basis[c];
            }
            m[r][3] += basis[r] * y;
        }
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..3 {
        let p = (col..3)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .unwrap_or(col);
        m.swap(col, p);
        if m[col][col].abs() < 1e-300 {
            return lowest;
        }
        for r in 0..3 {
            if r != col {
                let k = m[r][col] / m[col][col];
                let pivot = m[col];
                for (x, p) in m[r].iter_mut().zip(pivot).skip(col) {
                    *x -= k * p;
                }
            }
        }
    }
    let (a, b, c) = (m[0][3] / m[0][0], m[1][3] / m[1][1], m[2][3] / m[2][2]);
    if c <= 0.0 {
        return lowest;
    }
    let u = -b / (2.0 * c);
    let x = mean + u;
    let (lo, hi) = (xs[0].min(xs[xs.len() - 1]), xs[0].max(xs[xs.len() - 1]));
    if !(lo..=hi).contains(&x) {
        return lowest;
    }
    (x, a + b * u + c * u * u, false)
}

fn fit_rule(scan: &Scan, rule: u32, pick: &[Vec<usize>]) -> RuleFit {
    fit_rule_without(scan, rule, pick, None)
}

/// [`fit_rule`] with the scanned f of index `skip` left out.
fn fit_rule_without(scan: &Scan, rule: u32, pick: &[Vec<usize>], skip: Option<usize>) -> RuleFit {
    let kept: Vec<usize> = (0..scan.fs.len()).filter(|&i| Some(i) != skip).collect();
    let xs: Vec<f64> = kept.iter().map(|&fi| scan.fs[fi]).collect();
    let ys: Vec<f64> = kept
        .iter()
        .map(|&fi| score(scan, fi, rule, pick).0)
        .collect();
    let (f, score, at_edge) = vertex(&xs, &ys);
    RuleFit {
        rule,
        f,
        score,
        at_edge,
    }
}

fn chosen(fits: &[RuleFit]) -> RuleFit {
    fits.iter()
        .min_by(|a, b| a.score.total_cmp(&b.score))
        .cloned()
        .expect("at least one rule")
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let k = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[k]
}

/// Fits f and the rule jointly (module docs) from a scan's rows, for the
/// rules given (each ≥ every row's min-particles), with `resamples`
/// bootstrap resamples (generator seed `seed`).
/// `source` names the rows in errors.
pub fn calibrate(
    rows: &[Row],
    source: &Path,
    rules: &[u32],
    resamples: usize,
    seed: u64,
) -> Result<Calibration> {
    if rules.is_empty() {
        return Err(Error::invalid(
            "--rules",
            "(empty)",
            "a comma-separated list of min-particles values >= 2",
        ));
    }
    let lowest = rows.iter().map(|r| r.min_particles).max().unwrap_or(2);
    if let Some(&r) = rules.iter().find(|&&r| r < lowest.max(2)) {
        return Err(Error::invalid(
            "--rules",
            r,
            format!("rules of at least {} (the scan counted objects from {lowest} particles, so smaller bodies are not in its rows; rescan with --min-particles {r})", lowest.max(2)),
        ));
    }
    if resamples == 0 {
        return Err(Error::invalid("--resamples", 0, "1 or more"));
    }
    let scan = scan(rows, source)?;
    let all: Vec<Vec<usize>> = scan
        .cells
        .iter()
        .map(|c| (0..c.2.len()).collect())
        .collect();
    let mut points = Vec::new();
    for &rule in rules {
        for fi in 0..scan.fs.len() {
            let (score, t1, t2) = score(&scan, fi, rule, &all);
            points.push(Point {
                f: scan.fs[fi],
                rule,
                score,
                table1_within: t1,
                table2_within: t2,
                cells: scan.cells.len(),
                min_runs: scan.cells.iter().map(|c| c.2.len()).min().unwrap_or(0),
            });
        }
    }
    let fits: Vec<RuleFit> = rules.iter().map(|&r| fit_rule(&scan, r, &all)).collect();
    let best = chosen(&fits);
    let mut rng = StdRng::seed_from_u64(seed);
    let mut fstars = Vec::with_capacity(resamples);
    let mut wins = vec![0usize; rules.len()];
    for _ in 0..resamples {
        let pick: Vec<Vec<usize>> = scan
            .cells
            .iter()
            .map(|c| {
                (0..c.2.len())
                    .map(|_| rng.random_range(0..c.2.len()))
                    .collect()
            })
            .collect();
        let fits_b: Vec<RuleFit> = rules.iter().map(|&r| fit_rule(&scan, r, &pick)).collect();
        let win = chosen(&fits_b);
        if let Some(k) = rules.iter().position(|&r| r == win.rule) {
            wins[k] += 1;
        }
        if let Some(f) = fits_b.iter().find(|x| x.rule == best.rule) {
            fstars.push(f.f);
        }
    }
    fstars.sort_by(f64::total_cmp);
    let f_leave_one_out = (scan.fs.len() >= 4).then(|| {
        let loo: Vec<f64> = (0..scan.fs.len())
            .map(|skip| fit_rule_without(&scan, best.rule, &all, Some(skip)).f)
            .collect();
        (
            loo.iter().copied().fold(f64::INFINITY, f64::min),
            loo.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    });
    let nearest_f = scan
        .fs
        .iter()
        .copied()
        .min_by(|a, b| (a - best.f).abs().total_cmp(&(b - best.f).abs()))
        .unwrap_or(best.f);
    let nearest = points
        .iter()
        .find(|p| p.rule == best.rule && p.f == nearest_f)
        .cloned()
        .expect("a scanned point");
    Ok(Calibration {
        points,
        fits,
        resamples,
        f_median: percentile(&fstars, 0.5),
        f_interval: (percentile(&fstars, 0.16), percentile(&fstars, 0.84)),
        rule_wins: rules
            .iter()
            .zip(&wins)
            .map(|(&r, &w)| (r, w as f64 / resamples as f64))
            .collect(),
        f_leave_one_out,
        chosen: best,
        nearest,
    })
}

/// The calibration as markdown: the scan's points, the fit per rule, the
/// chosen pair with its bootstrap interval.
pub fn markdown(c: &Calibration) -> String {
    let mut out = String::from(
        "| rule (objects of ≥) | f | S | Table 1 within target | Table 2 within target |\n|---|---|---|---|---|\n",
    );
    for p in &c.points {
        out.push_str(&format!(
            "| {} | {} | {:.3} | {}/{} | {}/{} |\n",
            p.rule, p.f, p.score, p.table1_within, p.cells, p.table2_within, p.cells
        ));
    }
    out.push('\n');
    for f in &c.fits {
        out.push_str(&format!(
            "rule ≥ {}: f* = {:.3}, S(f*) = {:.3}{}\n",
            f.rule,
            f.f,
            f.score,
            if f.at_edge {
                " (the lowest S is at the scan's edge: f* is a bound; extend the scan)"
            } else {
                ""
            }
        ));
    }
    let wins: Vec<String> = c
        .rule_wins
        .iter()
        .map(|(r, w)| format!("≥ {r} in {:.0} %", 100.0 * w))
        .collect();
    out.push_str(&format!(
        "\nchosen: objects of ≥ {} particles, f = {:.3}; bootstrap over seeds ({} resamples): median f* {:.3}, 16–84 % {:.3}–{:.3}; the rule wins: {}\n",
        c.chosen.rule,
        c.chosen.f,
        c.resamples,
        c.f_median,
        c.f_interval.0,
        c.f_interval.1,
        wins.join(", ")
    ));
    if let Some((lo, hi)) = c.f_leave_one_out {
        out.push_str(&format!(
            "leaving one scanned f out at a time: f* from {lo:.3} to {hi:.3}\n"
        ));
    }
    out.push_str(&format!(
        "nearest scanned f = {}: Table 1 within target in {}/{} cells, Table 2 in {}/{}, S = {:.3} ({} runs per cell at least)\n",
        c.nearest.f,
        c.nearest.table1_within,
        c.nearest.cells,
        c.nearest.table2_within,
        c.nearest.cells,
        c.nearest.score,
        c.nearest.min_runs
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(f: f64, alpha: f64, beta: f64, seed: u64, particles: &str) -> Row {
        Row {
            alpha,
            beta,
            seed,
            n: 150,
            neighbours: 1,
            min_particles: 2,
            pressure_calibration: f,
            pair_rule: crate::physics::params::PairRule::Union,
            merged_pressure: 1.0,
            capture_radius: crate::studies::sweep::LEGACY_CAPTURE_RADIUS,
            t_end_tff: 4.0,
            object_count: 0,
            largest_share: 0.0,
            accreted_share: 0.0,
            object_particles: particles.into(),
            steps: 1,
            energy_budget_residual: 0.0,
            binaries: None,
            multiplicity: None,
            binary_fraction: None,
        }
    }

    #[test]
    fn a_recount_under_a_higher_rule_drops_the_small_bodies() {
        let r = row(0.6, 0.1, 0.3, 1, "30;12;3;2;2");
        assert_eq!(recount(&r, 2), Some((5, 20.0)));
        assert_eq!(recount(&r, 3), Some((3, 20.0)));
        assert_eq!(recount(&r, 31), Some((0, 0.0)));
        let three = Row {
            min_particles: 3,
            ..r
        };
        assert_eq!(recount(&three, 2), None);
    }

    #[test]
    fn the_fitted_parabolas_vertex_is_the_minimum_of_points_on_a_parabola() {
        let xs = [0.5, 0.6, 0.7, 0.8];
        let ys: Vec<f64> = xs
            .iter()
            .map(|x| 2.0 * (x - 0.63f64).powi(2) + 0.1)
            .collect();
        let (x, y, edge) = vertex(&xs, &ys);
        assert!((x - 0.63).abs() < 1e-12 && (y - 0.1).abs() < 1e-12 && !edge);
        let (x, _, edge) = vertex(&xs, &[3.0, 2.0, 1.0, 0.5]);
        assert!(x == 0.8 && edge);
        // Noise on a parabola: the fit follows the parabola, not the noise.
        let noisy: Vec<f64> = ys
            .iter()
            .zip([0.01, -0.01, 0.01, -0.01])
            .map(|(y, e)| y + e)
            .collect();
        let (x, _, edge) = vertex(&xs, &noisy);
        assert!((x - 0.63).abs() < 0.03 && !edge, "{x}");
    }

    /// A synthetic scan where the count in every cell is Larson's exactly
    /// at f = 0.65 under rule 2 and falls off linearly either side, with
    /// seed noise; rule 3 drops a 2-particle body from every run.
    fn synthetic() -> Vec<Row> {
        let mut rows = Vec::new();
        for f in [0.55, 0.60, 0.65, 0.70, 0.75] {
            for (a, b, l1, l2) in paper_cells() {
                for seed in 1..=6u64 {
                    let noise = [-1.0, 1.0, 0.0, -1.0, 1.0, 0.0][seed as usize - 1];
                    let count = (l1 * (1.0 - 4.0 * (f - 0.65)) + noise).round().max(1.0) as usize;
                    let largest = (l2 / 100.0 * 150.0).round() as u32;
                    let mut parts = vec![largest.max(3).to_string()];
                    parts.extend((1..count).map(|_| "2".to_string()));
                    rows.push(row(f, a, b, seed, &parts.join(";")));
                }
            }
        }
        rows
    }

    #[test]
    fn the_fit_finds_the_f_and_rule_a_synthetic_scan_was_made_with() {
        let c = calibrate(&synthetic(), Path::new("scan.csv"), &[2, 3], 200, 1).unwrap();
        assert_eq!(c.chosen.rule, 2);
        assert!((c.chosen.f - 0.65).abs() < 0.02, "{}", markdown(&c));
        assert!(!c.chosen.at_edge);
        assert!(c.f_interval.0 <= c.f_median && c.f_median <= c.f_interval.1);
        assert!(
            c.f_interval.0 > 0.55 && c.f_interval.1 < 0.75,
            "{:?}",
            c.f_interval
        );
        assert_eq!(c.nearest.f, 0.65);
        assert_eq!(c.points.len(), 10);
        let (lo, hi) = c.f_leave_one_out.unwrap();
        assert!(
            lo <= c.chosen.f + 1e-12 && c.chosen.f <= hi + 1e-12 && hi - lo < 0.05,
            "{lo} {hi}"
        );
        // Reproducible: the same seed gives the same report.
        assert_eq!(
            c,
            calibrate(&synthetic(), Path::new("scan.csv"), &[2, 3], 200, 1).unwrap()
        );
    }

    #[test]
    fn a_rule_below_the_scans_own_and_a_single_f_are_refused() {
        let rows: Vec<Row> = synthetic()
            .into_iter()
            .map(|r| Row {
                min_particles: 3,
                ..r
            })
            .collect();
        let e = calibrate(&rows, Path::new("scan.csv"), &[2, 3], 10, 1)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--rules") && e.contains("--min-particles 2"),
            "{e}"
        );
        let one: Vec<Row> = synthetic()
            .into_iter()
            .filter(|r| r.pressure_calibration == 0.6)
            .collect();
        let e = calibrate(&one, Path::new("scan.csv"), &[2], 10, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("one f only"), "{e}");
    }
}
