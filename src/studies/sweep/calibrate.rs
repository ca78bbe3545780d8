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
//!
//! **The uncertainty of f** by the bootstrap over seeds: each resample draws,
//! per cell, as many seeds as the cell has, with replacement, the same seeds
//! at every f (a seed is one initial cloud, run at each f), and repeats the
//! fit. Reported: the median and the 16th–84th percentiles of f*, and how
//! often each rule wins. The generator is seeded, so the report is
//! reproducible. The bootstrap sees the seeds' scatter only: each f's runs
//! are fresh chaotic samples, so S also scatters from one f to the next;
//! refitting with one scanned f left out at a time gives that spread.
//!
//! **Out of sample.** A fit scored on the seeds it was fitted to flatters
//! itself, so each rule is also scored on seeds its fit never saw: the
//! scan's seeds are split into K folds (K = `folds`); for each fold, f* is
//! fitted on the other folds and the held-out fold's S is taken at the
//! scanned f nearest that f*. The mean over the folds is one partition's
//! out-of-sample S; it is averaged over `partitions` random partitions
//! (seeded), and the spread over partitions reported (a spread over ways of
//! splitting the same seeds, not a sampling error). **The chosen rule is the
//! one with the lowest out-of-sample S**, its f* fitted on every seed. That
//! minimum over rules is itself optimistic, so the whole procedure is also
//! scored nested: in each outer fold the rule is chosen by an inner
//! out-of-sample score on the training seeds alone, its f fitted on them,
//! and the pair scored on the held-out fold. A second sweep on other seeds at one f
//! (`holdout`) is scored on its own: S and the cells within target for each
//! rule, with the cells that miss named.
//!
//! **T1-only and T2-only f*** are the fits with S over one table's cells
//! alone: where they differ, no single f serves both tables.
//!
//! **The noise floor** is the S a perfect model would score against entries
//! that are themselves means of a few runs: with our run-to-run variances
//! σ² per cell (at the chosen rule and the scanned f nearest f*), our mean
//! over n seeds and Larson's over k runs differ by chance alone with
//! E[(ours − Larson's)²] = σ² (1/n + 1/k); averaged over the cells in units
//! of tol², that is the floor for k = 2 … 5 (the paper says only that "most
//! entries are averages of several calculations"). It is given for n = every
//! seed of a cell (what a holdout of as many seeds is compared with) and for
//! n = one fold's seeds (what the out-of-sample S is compared with).

use std::path::Path;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::larson_tables::{lookup, TABLE_1, TABLE_2};
use super::rule::CountingRule;
use super::{MayDiffer, Row};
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
pub fn recount(row: &Row, rule: CountingRule) -> Option<(usize, f64)> {
    let k = rule.min_particles(row.alpha, row.n);
    if k < row.object_min_particles() {
        return None;
    }
    let particles: Vec<u32> = row
        .object_particles
        .split(';')
        .filter(|s| !s.is_empty())
        .filter_map(|s| s.parse().ok())
        .filter(|&p| p >= k)
        .collect();
    let largest = particles.iter().copied().max().unwrap_or(0);
    Some((particles.len(), 100.0 * largest as f64 / row.n as f64))
}

/// One scanned pair (f, rule).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Pressure calibration factor f.
    pub f: f64,
    /// Counting rule.
    pub rule: CountingRule,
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
    pub rule: CountingRule,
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
    /// The chosen pair: the rule with the lowest out-of-sample S, its f*
    /// on every seed.
    pub chosen: RuleFit,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Median f* of the chosen rule over the resamples.
    pub f_median: f64,
    /// 16th and 84th percentiles of f* (chosen rule).
    pub f_interval: (f64, f64),
    /// Fraction of resamples in which each rule gives the lower S(f*).
    pub rule_wins: Vec<(CountingRule, f64)>,
    /// Lowest and highest f* (chosen rule) when one scanned f at a time is
    /// left out: the spread from the scan's own f-to-f scatter, which the
    /// bootstrap over seeds does not see (each f's runs are a fresh chaotic
    /// sample). `None` with fewer than four scanned f.
    pub f_leave_one_out: Option<(f64, f64)>,
    /// The scanned f nearest the chosen f*, and its point: the tables one
    /// would get from the scan's own rows.
    pub nearest: Point,
    /// Per rule: the out-of-sample score and the one-table fits.
    pub rules: Vec<RuleReport>,
    /// The whole procedure (rule and f chosen on the training folds) scored
    /// on the held-out folds: mean and standard deviation over partitions.
    pub procedure_out_of_sample: (f64, f64),
    /// Folds K and random partitions of the out-of-sample score.
    pub folds: usize,
    /// Random partitions averaged.
    pub partitions: usize,
    /// The noise floor (module docs) of a mean over each cell's seeds, for
    /// Larson's entries averaging k runs: (k, S). The floor a holdout of as
    /// many seeds is compared with.
    pub noise_floor: Vec<(usize, f64)>,
    /// The same for a mean over one fold's seeds (a K-th of them): the floor
    /// the out-of-sample S is compared with.
    pub noise_floor_fold: Vec<(usize, f64)>,
    /// Each rule scored on a second sweep's seeds, if given.
    pub holdout: Vec<Holdout>,
}

/// One rule's out-of-sample score and one-table fits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleReport {
    /// Counting rule.
    pub rule: CountingRule,
    /// Mean out-of-sample S over the partitions.
    pub out_of_sample: f64,
    /// Its standard deviation over the partitions.
    pub out_of_sample_sd: f64,
    /// f* fitted to Table 1 alone.
    pub f_table1: f64,
    /// It is the scan's edge (a bound, not a fit).
    pub f_table1_at_edge: bool,
    /// f* fitted to Table 2 alone.
    pub f_table2: f64,
    /// It is the scan's edge.
    pub f_table2_at_edge: bool,
}

/// A rule scored on a second sweep at one f (seeds the fit never used).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Holdout {
    /// Counting rule.
    pub rule: CountingRule,
    /// The second sweep's f.
    pub f: f64,
    /// Its seeds.
    pub seeds: Vec<u64>,
    /// S on them.
    pub score: f64,
    /// Table 1 cells within target.
    pub table1_within: usize,
    /// Table 2 cells within target.
    pub table2_within: usize,
    /// Cells scored.
    pub cells: usize,
    /// The cells outside target: (α, β, table, ours, Larson's).
    pub misses: Vec<(f64, f64, u8, f64, f64)>,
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

/// A rule's outcomes on a scan: outcomes[fi][c][si] as [`Scan::rows`].
type Outcomes = Vec<Vec<Vec<Outcome>>>;

impl Scan {
    fn outcomes(&self, rule: CountingRule) -> Outcomes {
        self.rows
            .iter()
            .map(|by_cell| {
                by_cell
                    .iter()
                    .map(|runs| {
                        runs.iter()
                            .map(|r| {
                                let (objects, largest_pct) =
                                    recount(r, rule).expect("rules checked");
                                Outcome {
                                    objects: objects as f64,
                                    largest_pct,
                                }
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect()
    }
}

/// Which tables a score sums over.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Tables {
    Both,
    One,
    Two,
}

fn scan(rows: &[Row], source: &Path) -> Result<Scan> {
    let bad = |message: String| {
        Error::SweepCsv {
        path: source.to_path_buf(),
        message: format!("not a calibration scan: {message} (a scan is the rows of one N, k and end time at two or more f, every f with the same seeds in each of Larson's cells)"),
    }
    };
    let first = rows.first().ok_or_else(|| bad("no rows".into()))?.clone();
    if let Some(r) = rows
        .iter()
        .find(|r| !r.same_setup(&first, MayDiffer::PressureCalibration))
    {
        return Err(bad(format!(
            "rows of two setups (N = {}, k = {}, {} pairs, merged pressure × {}, r_c = {}, {} steps, eta = {}, t_end {:.2} and N = {}, k = {}, {} pairs, merged pressure × {}, r_c = {}, {} steps, eta = {}, t_end {:.2})",
            first.n, first.neighbours, first.pair_rule, first.merged_pressure, first.capture_radius, first.time_steps, first.eta, first.t_end_tff,
            r.n, r.neighbours, r.pair_rule, r.merged_pressure, r.capture_radius, r.time_steps, r.eta, r.t_end_tff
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
    // Each row once, by (f, α, β) and seed: the scan is read in one pass,
    // not searched once per seed (which made a million rows quadratic).
    let mut index: std::collections::BTreeMap<
        (u64, u64, u64),
        std::collections::BTreeMap<u64, &Row>,
    > = Default::default();
    for r in rows {
        index
            .entry((
                r.pressure_calibration.to_bits(),
                r.alpha.to_bits(),
                r.beta.to_bits(),
            ))
            .or_default()
            .entry(r.seed)
            .or_insert(r);
    }
    for (a, b, l1, l2) in paper_cells() {
        let cell_at = |f: f64| index.get(&(f.to_bits(), a.to_bits(), b.to_bits()));
        let seeds_at = |f: f64| -> Vec<u64> {
            cell_at(f)
                .map(|m| m.keys().copied().collect())
                .unwrap_or_default()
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
            let cell = cell_at(f).expect("the cell has these seeds");
            by_f[fi].push(seeds.iter().map(|s| cell[s].clone()).collect());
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

/// S and the cells within target, for f index `fi` of a rule's outcomes,
/// with the seeds of cell c taken at indices `pick[c]`, over `tables`.
fn score(
    scan: &Scan,
    out: &Outcomes,
    fi: usize,
    pick: &[Vec<usize>],
    tables: Tables,
) -> (f64, usize, usize) {
    let (mut s, mut t1, mut t2) = (0.0, 0, 0);
    for (c, (l1, l2, _)) in scan.cells.iter().enumerate() {
        let n = pick[c].len() as f64;
        let objects = pick[c].iter().map(|&i| out[fi][c][i].objects).sum::<f64>() / n;
        let largest = pick[c]
            .iter()
            .map(|&i| out[fi][c][i].largest_pct)
            .sum::<f64>()
            / n;
        let d1 = (objects - l1) / tol1(*l1);
        let d2 = (largest - l2) / TOL2;
        s += match tables {
            Tables::Both => d1 * d1 + d2 * d2,
            Tables::One => d1 * d1,
            Tables::Two => d2 * d2,
        };
        t1 += usize::from(d1.abs() <= 1.0);
        t2 += usize::from(d2.abs() <= 1.0);
    }
    let terms = if tables == Tables::Both { 2 } else { 1 };
    (s / (terms * scan.cells.len()) as f64, t1, t2)
}

/// Table 1's reproduction target: max(1, 25 %) of Larson's count.
fn tol1(larson: f64) -> f64 {
    (0.25 * larson).max(1.0)
}

/// Table 2's: 7 percentage points.
const TOL2: f64 = 7.0;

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

fn fit_rule(scan: &Scan, out: &Outcomes, rule: CountingRule, pick: &[Vec<usize>]) -> RuleFit {
    fit_rule_without(scan, out, rule, pick, None, Tables::Both)
}

/// [`fit_rule`] with the scanned f of index `skip` left out, over `tables`.
fn fit_rule_without(
    scan: &Scan,
    out: &Outcomes,
    rule: CountingRule,
    pick: &[Vec<usize>],
    skip: Option<usize>,
    tables: Tables,
) -> RuleFit {
    let (f, score, at_edge) = fit_vertex(scan, out, pick, skip, tables);
    RuleFit {
        rule,
        f,
        score,
        at_edge,
    }
}

/// The parabola's vertex (f*, S(f*), at the scan's edge) of one rule's
/// outcomes, seeds `pick`, with the scanned f of index `skip` left out.
fn fit_vertex(
    scan: &Scan,
    out: &Outcomes,
    pick: &[Vec<usize>],
    skip: Option<usize>,
    tables: Tables,
) -> (f64, f64, bool) {
    let kept: Vec<usize> = (0..scan.fs.len()).filter(|&i| Some(i) != skip).collect();
    let xs: Vec<f64> = kept.iter().map(|&fi| scan.fs[fi]).collect();
    let ys: Vec<f64> = kept
        .iter()
        .map(|&fi| score(scan, out, fi, pick, tables).0)
        .collect();
    vertex(&xs, &ys)
}

/// The index of the scanned f nearest `f`.
fn nearest_index(fs: &[f64], f: f64) -> usize {
    (0..fs.len())
        .min_by(|&a, &b| (fs[a] - f).abs().total_cmp(&(fs[b] - f).abs()))
        .unwrap_or(0)
}

/// Inner partitions of the nested score of the whole procedure.
const INNER_PARTITIONS: usize = 5;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Each cell's seed indices of `pool`, in a random order.
fn shuffled(pool: &[Vec<usize>], rng: &mut StdRng) -> Vec<Vec<usize>> {
    pool.iter()
        .map(|c| {
            let mut o = c.clone();
            for i in (1..o.len()).rev() {
                o.swap(i, rng.random_range(0..=i));
            }
            o
        })
        .collect()
}

/// Fold k of K of each cell's ordered seeds (every K-th from the k-th), or
/// the rest.
fn fold(orders: &[Vec<usize>], folds: usize, k: usize, test: bool) -> Vec<Vec<usize>> {
    orders
        .iter()
        .map(|o| {
            o.iter()
                .enumerate()
                .filter(|(i, _)| (i % folds == k) == test)
                .map(|(_, &s)| s)
                .collect()
        })
        .collect()
}

/// Each rule's out-of-sample S on the seeds `pool` (per cell): for each of
/// `partitions` random partitions into `folds` folds, f* fitted on the other
/// folds and the held-out fold's S taken at the scanned f nearest it,
/// averaged over the folds. One value per partition, per rule.
fn out_of_sample(
    scan: &Scan,
    outcomes: &[Outcomes],
    pool: &[Vec<usize>],
    folds: usize,
    partitions: usize,
    rng: &mut StdRng,
) -> Vec<Vec<f64>> {
    let mut oos = vec![Vec::with_capacity(partitions); outcomes.len()];
    for _ in 0..partitions {
        let orders = shuffled(pool, rng);
        let mut sums = vec![0.0; outcomes.len()];
        for k in 0..folds {
            let (train, test) = (
                fold(&orders, folds, k, false),
                fold(&orders, folds, k, true),
            );
            for (sum, out) in sums.iter_mut().zip(outcomes) {
                let (f, _, _) = fit_vertex(scan, out, &train, None, Tables::Both);
                *sum += score(scan, out, nearest_index(&scan.fs, f), &test, Tables::Both).0;
            }
        }
        for (o, sum) in oos.iter_mut().zip(sums) {
            o.push(sum / folds as f64);
        }
    }
    oos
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

/// How hard [`calibrate`] works.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effort {
    /// Bootstrap resamples over seeds.
    pub resamples: usize,
    /// Folds K of the out-of-sample score (2 ≤ K ≤ the thinnest cell's seeds).
    pub folds: usize,
    /// Random partitions into folds averaged.
    pub partitions: usize,
    /// Generator seed.
    pub seed: u64,
}

impl Default for Effort {
    fn default() -> Self {
        Effort {
            resamples: 1000,
            folds: 4,
            partitions: 50,
            seed: 1,
        }
    }
}

/// The largest number of bootstrap resamples or partitions accepted.
pub(crate) const MAX_RESAMPLES: usize = 1_000_000;

/// Fits f and the rule jointly (module docs) from a scan's rows, for the
/// rules given (each at or above every row's min-particles), scores each
/// out of sample, and scores them on the `holdout` rows (a sweep at one f
/// on other seeds) if given. `source` names the rows in errors.
pub fn calibrate(
    rows: &[Row],
    source: &Path,
    rules: &[CountingRule],
    effort: Effort,
    holdout: Option<&[Row]>,
) -> Result<Calibration> {
    if rules.is_empty() {
        return Err(Error::invalid(
            "--rules",
            "(empty)",
            "a comma-separated list of counting rules (e.g. 2,3,0.1MJ)",
        ));
    }
    for &rule in rules {
        if let Some(r) = rows
            .iter()
            .find(|r| rule.min_particles(r.alpha, r.n) < r.object_min_particles())
        {
            return Err(Error::invalid(
                "--rules",
                rule,
                format!("rules counting from at least as many particles as the scan's rows in every cell (at alpha = {} the rule counts from {}, but the scan counted objects from {} particles, so smaller bodies are not in its rows; rescan with --min-particles 2 --min-jeans-fraction 0)", r.alpha, rule.min_particles(r.alpha, r.n), r.object_min_particles()),
            ));
        }
    }
    for (flag, v) in [
        ("--resamples", effort.resamples),
        ("--partitions", effort.partitions),
    ] {
        if v == 0 || v > MAX_RESAMPLES {
            return Err(Error::invalid(flag, v, format!("1 to {MAX_RESAMPLES}")));
        }
    }
    let scan = scan(rows, source)?;
    let thinnest = scan.cells.iter().map(|c| c.2.len()).min().unwrap_or(0);
    if effort.folds < 2 || effort.folds > thinnest {
        return Err(Error::invalid(
            "--folds",
            effort.folds,
            format!("2 to {thinnest} (the seeds of the scan's thinnest cell)"),
        ));
    }
    let outcomes: Vec<Outcomes> = rules.iter().map(|&r| scan.outcomes(r)).collect();
    let all: Vec<Vec<usize>> = scan
        .cells
        .iter()
        .map(|c| (0..c.2.len()).collect())
        .collect();
    let mut points = Vec::new();
    for (&rule, out) in rules.iter().zip(&outcomes) {
        for fi in 0..scan.fs.len() {
            let (score, t1, t2) = score(&scan, out, fi, &all, Tables::Both);
            points.push(Point {
                f: scan.fs[fi],
                rule,
                score,
                table1_within: t1,
                table2_within: t2,
                cells: scan.cells.len(),
                min_runs: thinnest,
            });
        }
    }
    let fits: Vec<RuleFit> = rules
        .iter()
        .zip(&outcomes)
        .map(|(&r, out)| fit_rule(&scan, out, r, &all))
        .collect();
    let mut rng = StdRng::seed_from_u64(effort.seed);
    // Out of sample: K folds over each cell's seeds, `partitions` times.
    let oos = out_of_sample(
        &scan,
        &outcomes,
        &all,
        effort.folds,
        effort.partitions,
        &mut rng,
    );
    // The whole procedure, nested: in each outer fold the rule is chosen by
    // an inner out-of-sample score on the training seeds alone, its f fitted
    // on them, and the pair scored on the held-out fold.
    let inner_folds = (effort.folds - 1).max(2);
    let mut procedure = Vec::with_capacity(effort.partitions);
    for _ in 0..effort.partitions {
        let orders = shuffled(&all, &mut rng);
        let mut sum = 0.0;
        for k in 0..effort.folds {
            let (train, test) = (
                fold(&orders, effort.folds, k, false),
                fold(&orders, effort.folds, k, true),
            );
            let inner = out_of_sample(
                &scan,
                &outcomes,
                &train,
                inner_folds,
                INNER_PARTITIONS,
                &mut rng,
            );
            let pick = (0..rules.len())
                .min_by(|&a, &b| mean(&inner[a]).total_cmp(&mean(&inner[b])))
                .unwrap_or(0);
            let fit = fit_rule(&scan, &outcomes[pick], rules[pick], &train);
            sum += score(
                &scan,
                &outcomes[pick],
                nearest_index(&scan.fs, fit.f),
                &test,
                Tables::Both,
            )
            .0;
        }
        procedure.push(sum / effort.folds as f64);
    }
    let mean_sd = |v: &[f64]| {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let var = if v.len() > 1 {
            v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        (m, var.sqrt())
    };
    let reports: Vec<RuleReport> = rules
        .iter()
        .zip(&outcomes)
        .zip(&oos)
        .map(|((&rule, out), o)| {
            let (m, sd) = mean_sd(o);
            let (f1, _, e1) = fit_vertex(&scan, out, &all, None, Tables::One);
            let (f2, _, e2) = fit_vertex(&scan, out, &all, None, Tables::Two);
            RuleReport {
                rule,
                out_of_sample: m,
                out_of_sample_sd: sd,
                f_table1: f1,
                f_table1_at_edge: e1,
                f_table2: f2,
                f_table2_at_edge: e2,
            }
        })
        .collect();
    let best_k = (0..rules.len())
        .min_by(|&a, &b| {
            reports[a]
                .out_of_sample
                .total_cmp(&reports[b].out_of_sample)
        })
        .unwrap_or(0);
    let best = fits[best_k].clone();
    let best_out = &outcomes[best_k];
    // The bootstrap over seeds, for the chosen rule's f* and the rules' wins.
    let mut fstars = Vec::with_capacity(effort.resamples);
    let mut wins = vec![0usize; rules.len()];
    for _ in 0..effort.resamples {
        let pick: Vec<Vec<usize>> = scan
            .cells
            .iter()
            .map(|c| {
                (0..c.2.len())
                    .map(|_| rng.random_range(0..c.2.len()))
                    .collect()
            })
            .collect();
        let fits_b: Vec<RuleFit> = rules
            .iter()
            .zip(&outcomes)
            .map(|(&r, out)| fit_rule(&scan, out, r, &pick))
            .collect();
        let win = chosen(&fits_b);
        if let Some(k) = rules.iter().position(|&r| r == win.rule) {
            wins[k] += 1;
        }
        fstars.push(fits_b[best_k].f);
    }
    fstars.sort_by(f64::total_cmp);
    let f_leave_one_out = (scan.fs.len() >= 4).then(|| {
        let loo: Vec<f64> = (0..scan.fs.len())
            .map(|skip| {
                fit_rule_without(&scan, best_out, best.rule, &all, Some(skip), Tables::Both).f
            })
            .collect();
        (
            loo.iter().copied().fold(f64::INFINITY, f64::min),
            loo.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    });
    let nearest_fi = nearest_index(&scan.fs, best.f);
    let nearest = points
        .iter()
        .find(|p| p.rule == best.rule && p.f == scan.fs[nearest_fi])
        .cloned()
        .expect("a scanned point");
    let noise_floor_fold = noise_floor(&scan, &best_out[nearest_fi], effort.folds);
    let noise_floor = noise_floor(&scan, &best_out[nearest_fi], 1);
    if let Some(h) = holdout {
        let first = &scan.rows[0][0][0];
        if let Some(r) = h
            .iter()
            .find(|r| !r.same_setup(first, MayDiffer::PressureCalibration))
        {
            return Err(Error::invalid(
                "--holdout",
                format!("a row of N = {}, k = {}, t_end {}", r.n, r.neighbours, r.t_end_tff),
                format!("a sweep of the scan's setup (N = {}, k = {}, t_end {}, the same pair rule, merged pressure and r_c)", first.n, first.neighbours, first.t_end_tff),
            ));
        }
        let used: std::collections::BTreeSet<u64> = scan
            .cells
            .iter()
            .flat_map(|c| c.2.iter().copied())
            .collect();
        if let Some(r) = h.iter().find(|r| used.contains(&r.seed)) {
            return Err(Error::invalid(
                "--holdout",
                format!("seed {}", r.seed),
                "a sweep on seeds the scan did not use (e.g. --first-seed 17 after a 16-seed scan)",
            ));
        }
    }
    let holdout = match holdout {
        Some(h) => rules
            .iter()
            .map(|&r| score_holdout(h, r, source))
            .collect::<Result<Vec<_>>>()?,
        None => Vec::new(),
    };
    Ok(Calibration {
        points,
        fits,
        resamples: effort.resamples,
        f_median: percentile(&fstars, 0.5),
        f_interval: (percentile(&fstars, 0.16), percentile(&fstars, 0.84)),
        rule_wins: rules
            .iter()
            .zip(&wins)
            .map(|(&r, &w)| (r, w as f64 / effort.resamples as f64))
            .collect(),
        f_leave_one_out,
        chosen: best,
        nearest,
        rules: reports,
        procedure_out_of_sample: mean_sd(&procedure),
        folds: effort.folds,
        partitions: effort.partitions,
        noise_floor,
        noise_floor_fold,
        holdout,
    })
}

/// The noise floor (module docs) from one f's outcomes, cells by seeds, for
/// our mean over a `split`-th of each cell's seeds.
fn noise_floor(scan: &Scan, at_f: &[Vec<Outcome>], split: usize) -> Vec<(usize, f64)> {
    let var = |v: &[f64]| {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)
    };
    (2..=5)
        .map(|k| {
            let total: f64 = scan
                .cells
                .iter()
                .zip(at_f)
                .map(|((l1, _, seeds), runs)| {
                    let n = (seeds.len() / split).max(1) as f64;
                    let o: Vec<f64> = runs.iter().map(|r| r.objects).collect();
                    let l: Vec<f64> = runs.iter().map(|r| r.largest_pct).collect();
                    let spread = 1.0 / n + 1.0 / k as f64;
                    var(&o) * spread / tol1(*l1).powi(2) + var(&l) * spread / TOL2.powi(2)
                })
                .sum();
            (k, total / (2 * scan.cells.len()) as f64)
        })
        .collect()
}

/// A rule scored on a second sweep's rows (one f, any seeds).
fn score_holdout(rows: &[Row], rule: CountingRule, source: &Path) -> Result<Holdout> {
    let bad = |message: String| {
        Error::SweepCsv {
        path: source.to_path_buf(),
        message: format!("not a holdout sweep: {message} (a holdout is the rows of one f on seeds the scan did not use)"),
    }
    };
    let f = rows
        .first()
        .ok_or_else(|| bad("no rows".into()))?
        .pressure_calibration;
    if rows.iter().any(|r| r.pressure_calibration != f) {
        return Err(bad("rows of more than one f".into()));
    }
    let mut seeds: Vec<u64> = rows.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let (mut s, mut t1, mut t2, mut cells) = (0.0, 0, 0, 0);
    let mut misses = Vec::new();
    for (a, b, l1, l2) in paper_cells() {
        let runs: Vec<(usize, f64)> = rows
            .iter()
            .filter(|r| r.alpha == a && r.beta == b)
            .map(|r| {
                recount(r, rule).ok_or_else(|| {
                    bad(format!(
                        "rule {rule} counts from fewer particles than the rows ({})",
                        r.min_particles
                    ))
                })
            })
            .collect::<Result<_>>()?;
        if runs.is_empty() {
            continue;
        }
        let n = runs.len() as f64;
        let objects = runs.iter().map(|r| r.0 as f64).sum::<f64>() / n;
        let largest = runs.iter().map(|r| r.1).sum::<f64>() / n;
        let (d1, d2) = ((objects - l1) / tol1(l1), (largest - l2) / TOL2);
        s += d1 * d1 + d2 * d2;
        cells += 1;
        if d1.abs() <= 1.0 {
            t1 += 1;
        } else {
            misses.push((a, b, 1, objects, l1));
        }
        if d2.abs() <= 1.0 {
            t2 += 1;
        } else {
            misses.push((a, b, 2, largest, l2));
        }
    }
    if cells == 0 {
        return Err(bad("no cell of Larson's tables".into()));
    }
    Ok(Holdout {
        rule,
        f,
        seeds,
        score: s / (2 * cells) as f64,
        table1_within: t1,
        table2_within: t2,
        cells,
        misses,
    })
}

/// The calibration as markdown: the scan's points, the fit per rule, the
/// out-of-sample scores, the chosen pair with its bootstrap interval, the
/// noise floor and the holdout.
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
    out.push_str(&format!(
        "\n| rule | f* (both tables) | S(f*) in sample | S out of sample ({}-fold, {} partitions; mean ± sd) | f* Table 1 alone | f* Table 2 alone |\n|---|---|---|---|---|---|\n",
        c.folds, c.partitions
    ));
    let edge = |e: bool| if e { " (scan's edge: a bound)" } else { "" };
    for (f, r) in c.fits.iter().zip(&c.rules) {
        out.push_str(&format!(
            "| {} | {:.3}{} | {:.3} | {:.3} ± {:.3} | {:.3}{} | {:.3}{} |\n",
            f.rule,
            f.f,
            edge(f.at_edge),
            f.score,
            r.out_of_sample,
            r.out_of_sample_sd,
            r.f_table1,
            edge(r.f_table1_at_edge),
            r.f_table2,
            edge(r.f_table2_at_edge)
        ));
    }
    out.push_str(&format!(
        "\nthe whole procedure out of sample, nested (the rule chosen by an inner score on the training folds, its f fitted on them): S = {:.3} ± {:.3}\n",
        c.procedure_out_of_sample.0, c.procedure_out_of_sample.1
    ));
    let wins: Vec<String> = c
        .rule_wins
        .iter()
        .map(|(r, w)| format!("{r} in {:.0} %", 100.0 * w))
        .collect();
    out.push_str(&format!(
        "\nchosen by the out-of-sample score: {}, f = {:.3}; bootstrap over seeds ({} resamples): median f* {:.3}, 16–84 % {:.3}–{:.3}; lowest in-sample S(f*): {}\n",
        c.chosen.rule.describe(),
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
    let floor: Vec<String> = c
        .noise_floor
        .iter()
        .map(|(k, s)| format!("{s:.3} (k = {k})"))
        .collect();
    let floor_fold: Vec<String> = c
        .noise_floor_fold
        .iter()
        .map(|(k, s)| format!("{s:.3} (k = {k})"))
        .collect();
    out.push_str(&format!(
        "noise floor, the S of a perfect model if each of Larson's entries averages k runs: for a mean over every seed of a cell (a holdout of as many seeds) {}; for one fold's seeds (the out-of-sample S) {}\n",
        floor.join(", "),
        floor_fold.join(", ")
    ));
    for h in &c.holdout {
        let misses: Vec<String> = h
            .misses
            .iter()
            .map(|(a, b, t, ours, l)| format!("T{t} alpha {a}, beta {b}: {ours:.1} against {l}"))
            .collect();
        out.push_str(&format!(
            "holdout, rule {} at f = {} on seeds {}–{} ({} seeds): S = {:.3}, Table 1 within target {}/{}, Table 2 {}/{}{}\n",
            h.rule,
            h.f,
            h.seeds.first().copied().unwrap_or(0),
            h.seeds.last().copied().unwrap_or(0),
            h.seeds.len(),
            h.score,
            h.table1_within,
            h.cells,
            h.table2_within,
            h.cells,
            if misses.is_empty() {
                String::new()
            } else {
                format!("; outside: {}", misses.join("; "))
            }
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(f: f64, alpha: f64, beta: f64, seed: u64, particles: &str) -> Row {
        Row {
            pressure_calibration: f,
            ..crate::studies::sweep::test_row(alpha, beta, seed, particles)
        }
    }

    #[test]
    fn a_recount_under_a_higher_rule_drops_the_small_bodies() {
        use CountingRule::{Jeans, Particles};
        let r = row(0.6, 0.1, 0.3, 1, "30;12;3;2;2");
        assert_eq!(recount(&r, Particles(2)), Some((5, 20.0)));
        assert_eq!(recount(&r, Particles(3)), Some((3, 20.0)));
        assert_eq!(recount(&r, Particles(31)), Some((0, 0.0)));
        // M_J at α = 0.1, N = 150 is 150 × 0.2^1.5 = 13.4 particles: a fifth
        // of it is 2.7, so objects of 3 or more; a half is 6.7.
        assert_eq!(recount(&r, Jeans(0.2)), Some((3, 20.0)));
        assert_eq!(recount(&r, Jeans(0.5)), Some((2, 20.0)));
        let three = Row {
            min_particles: 3,
            ..r
        };
        assert_eq!(recount(&three, Particles(2)), None);
        assert_eq!(recount(&three, Jeans(0.01)), None);
        assert_eq!(recount(&three, Jeans(0.2)), Some((3, 20.0)));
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
        let c = calibrate(&synthetic(), Path::new("scan.csv"), &RULES, effort(), None).unwrap();
        assert_eq!(c.chosen.rule, CountingRule::Particles(2));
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
            calibrate(&synthetic(), Path::new("scan.csv"), &RULES, effort(), None).unwrap()
        );
        // Out of sample the rule the scan was made with scores better.
        assert!(
            c.rules[0].out_of_sample < c.rules[1].out_of_sample,
            "{}",
            markdown(&c)
        );
        // Both tables want the same f here: Table 2 does not move with f.
        assert!(
            (c.rules[0].f_table1 - 0.65).abs() < 0.02,
            "{:?}",
            c.rules[0]
        );
    }

    const RULES: [CountingRule; 2] = [CountingRule::Particles(2), CountingRule::Particles(3)];

    fn effort() -> Effort {
        Effort {
            resamples: 200,
            folds: 3,
            partitions: 10,
            seed: 1,
        }
    }

    #[test]
    fn the_rule_chosen_out_of_sample_is_the_one_whose_counts_carry_no_seed_noise() {
        // Each seed's runs carry a 2-particle body or not, alternately by
        // seed and cell: under rule 2 the mean hits Larson's count only on
        // average, under rule 3 the count is exact. Then the out-of-sample
        // score orders the rules as the data do.
        let mut rows = Vec::new();
        for f in [0.55, 0.60, 0.65, 0.70, 0.75] {
            for (a, b, l1, l2) in paper_cells() {
                for seed in 1..=8u64 {
                    let count = (l1 * (1.0 - 4.0 * (f - 0.65))).round().max(1.0) as usize;
                    let largest = ((l2 / 100.0 * 150.0).round() as u32).max(3);
                    let mut parts = vec![largest.to_string()];
                    parts.extend((1..count).map(|_| "3".to_string()));
                    // Noise only rule 2 sees: 0, 2 or 4 extra small bodies.
                    parts.extend((0..(seed % 3) * 2).map(|_| "2".to_string()));
                    rows.push(row(f, a, b, seed, &parts.join(";")));
                }
            }
        }
        let c = calibrate(&rows, Path::new("scan.csv"), &RULES, effort(), None).unwrap();
        assert_eq!(
            c.chosen.rule,
            CountingRule::Particles(3),
            "{}",
            markdown(&c)
        );
        assert!(c.rules[1].out_of_sample < c.rules[0].out_of_sample);
        // The noise floor of exact counts is Table 2's alone: zero here.
        assert!(
            c.noise_floor.iter().all(|(_, s)| *s < 1e-12),
            "{:?}",
            c.noise_floor
        );
        // A holdout sweep at one f: scored per rule, with its misses named.
        let held: Vec<Row> = rows
            .iter()
            .filter(|r| r.pressure_calibration == 0.65)
            .cloned()
            .map(|r| Row {
                seed: r.seed + 100,
                ..r
            })
            .collect();
        let c = calibrate(&rows, Path::new("scan.csv"), &RULES, effort(), Some(&held)).unwrap();
        assert_eq!(c.holdout.len(), 2);
        // Seeds the fit used are no holdout.
        let e = calibrate(
            &rows,
            Path::new("scan.csv"),
            &RULES,
            effort(),
            Some(&rows[..40]),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--holdout") && e.contains("seed 1"), "{e}");
        assert_eq!(c.holdout[1].table1_within, c.holdout[1].cells);
        assert!(c.holdout[0].score > c.holdout[1].score);
        assert_eq!(c.holdout[0].seeds.first(), Some(&101));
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
        let e = calibrate(&rows, Path::new("scan.csv"), &RULES, effort(), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--rules") && e.contains("--min-particles 2 --min-jeans-fraction 0"),
            "{e}"
        );
        let one: Vec<Row> = synthetic()
            .into_iter()
            .filter(|r| r.pressure_calibration == 0.6)
            .collect();
        let e = calibrate(&one, Path::new("scan.csv"), &RULES[..1], effort(), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("one f only"), "{e}");
        let e = calibrate(
            &synthetic(),
            Path::new("scan.csv"),
            &RULES,
            Effort {
                folds: 7,
                ..effort()
            },
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--folds") && e.contains("2 to 6"), "{e}");
    }
}
