//! The resolution study (`larson sweep resolution`): the same cells of the
//! tables at several N, counted by one rule, and whether the object count
//! and the largest share change with N.
//!
//! Per cell and N: the runs, the mean count and the mean largest share with
//! their standard errors. For each pair of consecutive N, over the cells
//! both hold:
//! - per cell, the difference of the means and its z = difference /
//!   √(SE₁² + SE₂²), given only when each N has [`Z_MIN_RUNS`] runs or more
//!   (from fewer the SEs are too rough to divide by: two equal counts give
//!   an SE of 0) and the SEs are not both 0;
//! - across cells, the **sign test**: under "N makes no difference" each
//!   cell's difference is as likely up as down, so the number that went up
//!   is binomial(cells without a tie, ½); the two-sided exact p-value is
//!   reported. It needs no assumption on the spread of a cell's runs, and
//!   few cells make it weak: with 5 cells, all moving one way gives
//!   p = 0.0625, so it cannot reach 0.05.
//!
//! "Converges" is not claimed from a p-value above 0.05: that says only that
//! these runs do not show a change.

use serde::Serialize;

use super::rule::CountingRule;
use super::tables::mean_se;
use super::{MayDiffer, Row};
use crate::error::{Error, Result};
use crate::physics::params::TimeSteps;

/// The runs a cell needs at each N for its per-cell z.
pub const Z_MIN_RUNS: usize = 4;

/// One cell at one N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellAtN {
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// Particles.
    pub n: usize,
    /// The time steps of this N's runs.
    pub time_steps: TimeSteps,
    /// The η of this N's runs.
    pub eta: f64,
    /// Runs.
    pub runs: usize,
    /// Mean object count.
    pub objects: f64,
    /// Its standard error (0 with one run).
    pub objects_se: f64,
    /// Mean largest share, percent.
    pub largest_pct: f64,
    /// Its standard error.
    pub largest_pct_se: f64,
}

/// One cell's change from one N to the next.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellChange {
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// Change of the mean count (higher N minus lower).
    pub objects: f64,
    /// Its z, if both N have [`Z_MIN_RUNS`] runs or more and a spread.
    pub objects_z: Option<f64>,
    /// Change of the mean largest share, percentage points.
    pub largest_pct: f64,
    /// Its z.
    pub largest_pct_z: Option<f64>,
}

/// A sign test across cells.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignTest {
    /// Cells whose mean rose with N.
    pub up: usize,
    /// Cells whose mean fell.
    pub down: usize,
    /// Cells with no change (left out of the test).
    pub ties: usize,
    /// Mean change over the cells.
    pub mean_change: f64,
    /// Two-sided exact p-value.
    pub p_value: f64,
}

/// Two N compared over the cells both hold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The lower N.
    pub n_low: usize,
    /// The higher N.
    pub n_high: usize,
    /// Each common cell's change.
    pub cells: Vec<CellChange>,
    /// The sign test on the object counts.
    pub objects: SignTest,
    /// The sign test on the largest shares.
    pub largest: SignTest,
}

/// The study: every cell at every N, and each consecutive pair of N compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Resolution {
    /// The counting rule.
    pub rule: CountingRule,
    /// Cells at each N, N ascending, then α and β descending.
    pub cells: Vec<CellAtN>,
    /// Consecutive N compared.
    pub comparisons: Vec<Comparison>,
    /// Per N and β, whether the count follows M/M_J down the column.
    pub trends: Vec<Trend>,
}

/// Whether the object count follows M/M_J = (2α)^(−3/2) (the cloud's mass in
/// initial Jeans masses) over one column's cells (one N, one β, the cells
/// ordered by α). Two measures:
/// - the least-squares slope of the cells' mean counts against M/M_J
///   (objects per Jeans mass), with its standard error from the scatter
///   about the line (n − 2 degrees of freedom): a count that tracks M/M_J
///   in proportion has a slope near 1, Larson's Table 1 at β = 0.30 0.61;
/// - Kendall's τ between M/M_J and the mean count, with its exact
///   two-sided permutation p-value (every order of the counts over the
///   cells): whether the count rises with M/M_J at all, with no assumption
///   on the shape.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// Particles.
    pub n: usize,
    /// β of the column.
    pub beta: f64,
    /// Cells (α values) in the column.
    pub cells: usize,
    /// Objects per Jeans mass: the slope of the mean count against M/M_J.
    pub slope: f64,
    /// Its standard error (`None` with fewer than three cells).
    pub slope_se: Option<f64>,
    /// Kendall's τ (−1 … 1).
    pub kendall_tau: f64,
    /// Its exact two-sided permutation p-value (`None` above nine cells).
    pub p_value: Option<f64>,
}

/// M/M_J = (2α)^(−3/2): the cloud in initial Jeans masses (Larson's Table 1
/// column; α = 0.25 gives 2.83).
pub fn jeans_masses(alpha: f64) -> f64 {
    (2.0 * alpha).powf(-1.5)
}

/// Σ sign(xᵢ − xⱼ) sign(yᵢ − yⱼ) over the pairs.
fn kendall_s(x: &[f64], y: &[f64]) -> i64 {
    let sign = |d: f64| (d > 0.0) as i64 - (d < 0.0) as i64;
    let mut s = 0;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            s += sign(x[i] - x[j]) * sign(y[i] - y[j]);
        }
    }
    s
}

/// Kendall's τ of (x, y) and its exact two-sided permutation p-value: the
/// share of the orders of y over x whose |S| is at least the observed
/// (`None` above nine points).
pub(crate) fn kendall(x: &[f64], y: &[f64]) -> (f64, Option<f64>) {
    let n = x.len();
    let pairs = (n * n.saturating_sub(1) / 2).max(1) as f64;
    let s = kendall_s(x, y);
    let tau = s as f64 / pairs;
    if n > 9 {
        return (tau, None);
    }
    // Heap's algorithm over every order of y.
    let mut perm = y.to_vec();
    let (mut at_least, mut total) = (0u64, 0u64);
    let mut count = |p: &[f64]| {
        total += 1;
        if kendall_s(x, p).abs() >= s.abs() {
            at_least += 1;
        }
    };
    count(&perm);
    let mut c = vec![0usize; n];
    let mut i = 0;
    while i < n {
        if c[i] < i {
            let j = if i % 2 == 0 { 0 } else { c[i] };
            perm.swap(j, i);
            count(&perm);
            c[i] += 1;
            i = 0;
        } else {
            c[i] = 0;
            i += 1;
        }
    }
    (tau, Some(at_least as f64 / total as f64))
}

/// The least-squares slope of y on x and its standard error (n ≥ 3).
fn slope(x: &[f64], y: &[f64]) -> (f64, Option<f64>) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    if sxx <= 0.0 {
        return (0.0, None);
    }
    let b = sxy / sxx;
    let se = (x.len() >= 3).then(|| {
        let rss: f64 = x
            .iter()
            .zip(y)
            .map(|(a, v)| (v - my - b * (a - mx)).powi(2))
            .sum();
        (rss / (n - 2.0) / sxx).sqrt()
    });
    (b, se)
}

fn trends(cells: &[CellAtN]) -> Vec<Trend> {
    let mut keys: Vec<(usize, f64)> = cells.iter().map(|c| (c.n, c.beta)).collect();
    keys.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    keys.dedup();
    keys.into_iter()
        .filter_map(|(n, beta)| {
            let col: Vec<&CellAtN> = cells
                .iter()
                .filter(|c| c.n == n && c.beta == beta)
                .collect();
            if col.len() < 3 {
                return None;
            }
            let x: Vec<f64> = col.iter().map(|c| jeans_masses(c.alpha)).collect();
            let y: Vec<f64> = col.iter().map(|c| c.objects).collect();
            let (b, se) = slope(&x, &y);
            let (tau, p) = kendall(&x, &y);
            Some(Trend {
                n,
                beta,
                cells: col.len(),
                slope: b,
                slope_se: se,
                kendall_tau: tau,
                p_value: p,
            })
        })
        .collect()
}

/// The two-sided exact sign test of `up` against `down` (ties left out):
/// 2 × P(X ≤ min(up, down)) for X ~ binomial(up + down, ½), at most 1.
pub(crate) fn sign_test_p(up: usize, down: usize) -> f64 {
    let n = up + down;
    if n == 0 {
        return 1.0;
    }
    let k = up.min(down);
    // Σ_{i ≤ k} C(n, i) / 2^n, in logs so large n neither overflows nor underflows.
    let ln_choose = |i: usize| -> f64 {
        (1..=i)
            .map(|j| ((n - i + j) as f64).ln() - (j as f64).ln())
            .sum()
    };
    let tail: f64 = (0..=k)
        .map(|i| (ln_choose(i) - n as f64 * std::f64::consts::LN_2).exp())
        .sum();
    (2.0 * tail).min(1.0)
}

fn sign_test(changes: &[f64]) -> SignTest {
    let up = changes.iter().filter(|&&d| d > 0.0).count();
    let down = changes.iter().filter(|&&d| d < 0.0).count();
    SignTest {
        up,
        down,
        ties: changes.len() - up - down,
        mean_change: changes.iter().sum::<f64>() / changes.len().max(1) as f64,
        p_value: sign_test_p(up, down),
    }
}

/// The study of `rows` (one setup but N) counted by `rule`. The time steps
/// may differ from one N to another (block steps at the larger N), and each
/// cell says which it took. Refused, naming the value, for rows of another
/// setup, rows of one N with two kinds of time steps, rows the rule cannot
/// recount, or fewer than two N.
pub fn resolution(rows: &[Row], rule: CountingRule) -> Result<Resolution> {
    let mut ns: Vec<usize> = rows.iter().map(|r| r.n).collect();
    ns.sort_unstable();
    ns.dedup();
    if ns.len() < 2 {
        return Err(Error::invalid(
            "rows",
            format!("N = {ns:?}"),
            "rows of at least two N (for example the Tables sweep and an N = 1500 sweep)",
        ));
    }
    let first = &rows[0];
    if let Some(r) = rows
        .iter()
        .find(|r| !r.same_setup(first, MayDiffer::NAndTimeSteps))
    {
        return Err(Error::invalid(
            "rows",
            format!(
                "N = {} with k = {}, f = {}, r_c = {}, {} steps, t_end {}",
                r.n,
                r.neighbours,
                r.pressure_calibration,
                r.capture_radius,
                r.time_steps,
                r.t_end_tff
            ),
            format!(
                "rows of one setup but N (the first: k = {}, f = {}, r_c = {}, {} steps, t_end {})",
                first.neighbours,
                first.pressure_calibration,
                first.capture_radius,
                first.time_steps,
                first.t_end_tff
            ),
        ));
    }
    let mut cells = Vec::new();
    for &n in &ns {
        let time_steps = one_at_n(
            rows,
            n,
            |r| r.time_steps,
            |t| format!("{t} steps"),
            "one kind of time steps",
        )?;
        let eta = one_at_n(rows, n, |r| r.eta, |e| format!("eta = {e}"), "one eta")?;
        let mut keys: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.n == n)
            .map(|r| (r.alpha, r.beta))
            .collect();
        keys.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
        keys.dedup();
        for (alpha, beta) in keys {
            let mut objects = Vec::new();
            let mut largest = Vec::new();
            for r in rows
                .iter()
                .filter(|r| r.n == n && r.alpha == alpha && r.beta == beta)
            {
                let (count, pct) = super::calibrate::recount(r, rule).ok_or_else(|| {
                    Error::invalid(
                        "--rule",
                        rule,
                        format!(
                            "a rule counting from at least {} particles at N = {n} (those rows hold bodies of {} or more only)",
                            r.object_min_particles(),
                            r.object_min_particles()
                        ),
                    )
                })?;
                objects.push(count as f64);
                largest.push(pct);
            }
            let (o, o_se) = mean_se(&objects);
            let (l, l_se) = mean_se(&largest);
            cells.push(CellAtN {
                alpha,
                beta,
                n,
                time_steps,
                eta,
                runs: objects.len(),
                objects: o,
                objects_se: o_se,
                largest_pct: l,
                largest_pct_se: l_se,
            });
        }
    }
    let z = |d: f64, a: &CellAtN, b: &CellAtN, se: fn(&CellAtN) -> f64| {
        let s = (se(a).powi(2) + se(b).powi(2)).sqrt();
        (a.runs >= Z_MIN_RUNS && b.runs >= Z_MIN_RUNS && s > 0.0).then(|| d / s)
    };
    let comparisons = ns
        .windows(2)
        .map(|w| {
            let changes: Vec<CellChange> = cells
                .iter()
                .filter(|c| c.n == w[0])
                .filter_map(|lo| {
                    let hi = cells
                        .iter()
                        .find(|c| c.n == w[1] && c.alpha == lo.alpha && c.beta == lo.beta)?;
                    let (d_o, d_l) = (hi.objects - lo.objects, hi.largest_pct - lo.largest_pct);
                    Some(CellChange {
                        alpha: lo.alpha,
                        beta: lo.beta,
                        objects: d_o,
                        objects_z: z(d_o, lo, hi, |c| c.objects_se),
                        largest_pct: d_l,
                        largest_pct_z: z(d_l, lo, hi, |c| c.largest_pct_se),
                    })
                })
                .collect();
            let o: Vec<f64> = changes.iter().map(|c| c.objects).collect();
            let l: Vec<f64> = changes.iter().map(|c| c.largest_pct).collect();
            Comparison {
                n_low: w[0],
                n_high: w[1],
                objects: sign_test(&o),
                largest: sign_test(&l),
                cells: changes,
            }
        })
        .collect();
    let trends = trends(&cells);
    Ok(Resolution {
        rule,
        cells,
        comparisons,
        trends,
    })
}

/// A p-value to three decimals, or two significant digits below 0.001.
fn p_text(p: f64) -> String {
    if p >= 0.001 {
        format!("{p:.3}")
    } else {
        format!("{p:.1e}")
    }
}

/// The one value of `get` that the rows of N hold, or a refusal naming the
/// first row that holds another (`say` words a value, `accepted` what is).
fn one_at_n<T: PartialEq>(
    rows: &[Row],
    n: usize,
    get: impl Fn(&Row) -> T,
    say: impl Fn(&T) -> String,
    accepted: &str,
) -> Result<T> {
    let mut at_n = rows.iter().filter(|r| r.n == n).map(get);
    let first = at_n
        .next()
        .ok_or_else(|| Error::invalid("rows", format!("N = {n}"), "rows of that N"))?;
    match at_n.find(|v| *v != first) {
        Some(other) => Err(Error::invalid(
            "rows",
            format!("N = {n} with {}", say(&other)),
            format!(
                "{accepted} at one N (the first row of N = {n}: {})",
                say(&first)
            ),
        )),
        None => Ok(first),
    }
}

/// The study as markdown: a table of the cells against N, then each
/// comparison's sign tests and per-cell changes.
pub fn markdown(r: &Resolution) -> String {
    let mut out = format!(
        "Counted as {}.\n\n| α | β | N | steps | η | runs | objects | largest share (%) |\n|---|---|---|---|---|---|---|---|\n",
        r.rule.describe()
    );
    for c in &r.cells {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.2} ± {:.2} | {:.1} ± {:.1} |\n",
            c.alpha,
            c.beta,
            c.n,
            c.time_steps,
            c.eta,
            c.runs,
            c.objects,
            c.objects_se,
            c.largest_pct,
            c.largest_pct_se
        ));
    }
    if !r.trends.is_empty() {
        out.push_str(
            "\nThe count against M/M_J = (2α)^(−3/2) down each column: least-squares slope (objects per Jeans mass) and Kendall's τ with its exact permutation p-value.\n\n| N | β | cells | slope | τ | p |\n|---|---|---|---|---|---|\n",
        );
        for t in &r.trends {
            out.push_str(&format!(
                "| {} | {} | {} | {:.2}{} | {:+.2} | {} |\n",
                t.n,
                t.beta,
                t.cells,
                t.slope,
                t.slope_se.map_or(String::new(), |se| format!(" ± {se:.2}")),
                t.kendall_tau,
                t.p_value.map_or("-".to_string(), p_text)
            ));
        }
    }
    for cmp in &r.comparisons {
        let line = |name: &str, t: &SignTest, unit: &str| {
            format!(
                "N = {} → {}, {name}: up in {}, down in {}, unchanged in {} of {} cells; mean change {:+.2}{unit}; sign test (two-sided, exact) p = {}\n",
                cmp.n_low,
                cmp.n_high,
                t.up,
                t.down,
                t.ties,
                cmp.cells.len(),
                t.mean_change,
                p_text(t.p_value)
            )
        };
        out.push('\n');
        out.push_str(&line("object count", &cmp.objects, ""));
        out.push_str(&line("largest share", &cmp.largest, " points"));
        let zs = |v: Option<f64>| v.map_or("-".to_string(), |z| format!("{z:+.1}"));
        out.push_str(
            "\n| α | β | Δ objects | z | Δ largest (points) | z |\n|---|---|---|---|---|---|\n",
        );
        for c in &cmp.cells {
            out.push_str(&format!(
                "| {} | {} | {:+.2} | {} | {:+.1} | {} |\n",
                c.alpha,
                c.beta,
                c.objects,
                zs(c.objects_z),
                c.largest_pct,
                zs(c.largest_pct_z)
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sign_test_is_the_exact_two_sided_binomial_tail() {
        // 16 of 20 one way: 2 × (1 + 20 + 190 + 1140 + 4845) / 2^20 = 0.0118.
        assert!((sign_test_p(4, 16) - 2.0 * 6196.0 / 1_048_576.0).abs() < 1e-12);
        // 5 of 5: 2 / 32 = 0.0625, the least five cells can give.
        assert!((sign_test_p(5, 0) - 0.0625).abs() < 1e-12);
        // Even: 1.
        assert_eq!(sign_test_p(3, 3), 1.0);
        assert_eq!(sign_test_p(0, 0), 1.0);
        // Large n does not overflow: 600 of 1000 is far in the tail.
        let p = sign_test_p(600, 400);
        assert!(p > 0.0 && p < 1e-9, "{p}");
    }

    #[test]
    fn kendalls_tau_and_its_permutation_p_value_are_the_textbook_ones() {
        // Perfect order of 5: τ = 1, and of 120 orders only this and its
        // reverse reach |S| = 10: p = 2/120.
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let (tau, p) = kendall(&x, &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(tau, 1.0);
        assert!((p.unwrap() - 2.0 / 120.0).abs() < 1e-15);
        // One swapped pair of 5: S = 8, τ = 0.8; |S| ≥ 8 in 2 × (1 + 4)
        // orders (the perfect one and the 4 with one adjacent swap): 10/120.
        let (tau, p) = kendall(&x, &[2.0, 1.0, 3.0, 4.0, 5.0]);
        assert!((tau - 0.8).abs() < 1e-15);
        assert!((p.unwrap() - 10.0 / 120.0).abs() < 1e-15);
        // Seven cells all rising (a β column): p = 2/5040 = 0.0004.
        let x7: Vec<f64> = (0..7).map(f64::from).collect();
        assert!((kendall(&x7, &x7).1.unwrap() - 2.0 / 5040.0).abs() < 1e-15);
        // Larson's own Table 1, β = 0.30 column (α 0.35 … 0.07): M/M_J
        // 1.7 … 19.1, objects 1.0, 2.1, 2.9, 3.6, 4.8, 8.6, 12: slope
        // 0.612 ± 0.042 (by hand from the paper's numbers).
        let alphas = [0.35, 0.30, 0.25, 0.20, 0.15, 0.10, 0.07];
        let mj: Vec<f64> = alphas.iter().map(|&a| jeans_masses(a)).collect();
        assert!((mj[2] - 2.83).abs() < 0.005);
        let counts = [1.0, 2.1, 2.9, 3.6, 4.8, 8.6, 12.0];
        let (b, se) = slope(&mj, &counts);
        assert!((b - 0.612).abs() < 0.001, "{b}");
        assert!((se.unwrap() - 0.042).abs() < 0.001, "{se:?}");
    }

    fn row(n: usize, alpha: f64, seed: u64, particles: &str) -> Row {
        Row {
            n,
            ..crate::studies::sweep::test_row(alpha, 0.3, seed, particles)
        }
    }

    #[test]
    fn a_jeans_rule_counts_the_same_clouds_alike_at_ten_times_n() {
        // The same objects in units of the cloud, at N and 10 N: a rule of
        // 0.1 M_J (at α = 0.25: 5.3 and 53 particles) counts them alike,
        // while 2 particles counts the high-N run's small bodies too.
        let rows = vec![
            row(150, 0.25, 1, "40;20;6;2"),
            row(150, 0.25, 2, "40;20;6;2"),
            row(1500, 0.25, 1, "400;200;60;20;2;2"),
            row(1500, 0.25, 2, "400;200;60;20;2;2"),
        ];
        let jeans = resolution(&rows, CountingRule::Jeans(0.1)).unwrap();
        let c = &jeans.comparisons[0];
        assert_eq!((c.n_low, c.n_high), (150, 1500));
        assert_eq!(c.cells[0].objects, 0.0);
        assert_eq!(c.objects.ties, 1);
        let two = resolution(&rows, CountingRule::Particles(2)).unwrap();
        assert_eq!(two.comparisons[0].cells[0].objects, 2.0);
        assert_eq!(two.comparisons[0].objects.up, 1);
        assert!(markdown(&two).contains("| 0.25 | 0.3 | 1500 | global | 0.05 | 2 | 6.00 ± 0.00 |"));
    }

    #[test]
    fn a_cells_z_needs_four_runs_at_each_n_and_a_spread() {
        // Counted by 2 particles: "2" is one object, "2;2" two, and so on.
        let objects = |k: usize| vec!["2"; k].join(";");
        let rows_of = |low: &[usize], high: &[usize]| -> Vec<Row> {
            let mut rows = Vec::new();
            for (i, &k) in low.iter().enumerate() {
                rows.push(row(150, 0.25, i as u64 + 1, &objects(k)));
            }
            for (i, &k) in high.iter().enumerate() {
                rows.push(row(1500, 0.25, i as u64 + 1, &objects(k)));
            }
            rows
        };
        let z = |low: &[usize], high: &[usize]| {
            let r = resolution(&rows_of(low, high), CountingRule::Particles(2)).unwrap();
            r.comparisons[0].cells[0].objects_z
        };
        // Two runs a side: no z, whatever their spread.
        assert_eq!(z(&[1, 2], &[3, 4]), None);
        // Four a side, all equal within each N: SEs of 0, no z.
        assert_eq!(z(&[1, 1, 1, 1], &[2, 2, 2, 2]), None);
        // Four a side, 1, 2, 1, 2 against 3, 4, 3, 4: a difference of 2, each
        // SE √(1/3) / 2, so z = 2 / √(1/6) = 2√6.
        let got = z(&[1, 2, 1, 2], &[3, 4, 3, 4]).unwrap();
        assert!((got - 2.0 * 6f64.sqrt()).abs() < 1e-12, "{got}");
    }

    #[test]
    fn one_n_or_mixed_setups_are_refused() {
        let e = resolution(&[row(150, 0.25, 1, "4")], CountingRule::Particles(2))
            .unwrap_err()
            .to_string();
        assert!(e.contains("two N"), "{e}");
        let mut other = row(1500, 0.25, 1, "4");
        other.pressure_calibration = 0.6;
        let e = resolution(&[row(150, 0.25, 1, "4"), other], CountingRule::Particles(2))
            .unwrap_err()
            .to_string();
        assert!(e.contains("f = 0.6"), "{e}");
        // Block steps at the larger N are accepted, and said per cell; two
        // kinds at one N are not.
        let mut block = row(1500, 0.25, 1, "4");
        block.time_steps = TimeSteps::Block;
        let r = resolution(
            &[row(150, 0.25, 1, "4"), block.clone()],
            CountingRule::Particles(2),
        )
        .unwrap();
        assert_eq!(r.cells[1].time_steps, TimeSteps::Block);
        assert!(markdown(&r).contains("| 1500 | block |"));
        let e = resolution(
            &[row(150, 0.25, 1, "4"), block, row(1500, 0.25, 2, "4")],
            CountingRule::Particles(2),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("N = 1500 with global steps"), "{e}");
    }
}
