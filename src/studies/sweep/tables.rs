//! Aggregating sweep rows into Tables 1 and 2, ours beside Larson's, with
//! the standard error of the mean per cell, and the reproduction targets:
//! Table 1 within max(1, 25 %) of Larson's, Table 2 within ±7 percentage points.

use serde::Serialize;

use super::larson_tables::{lookup, TABLE_1, TABLE_2};
use super::Row;

/// One cell of the tables.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// Runs in the cell.
    pub runs: usize,
    /// Mean object count.
    pub objects: f64,
    /// Its standard error.
    pub objects_se: f64,
    /// Mean largest share, percent.
    pub largest_pct: f64,
    /// Its standard error.
    pub largest_pct_se: f64,
    /// Mean accreted share (mass in objects), percent.
    pub accreted_pct: f64,
    /// Larson's Table 1 value.
    pub larson_objects: Option<f64>,
    /// Larson's Table 2 value.
    pub larson_largest_pct: Option<f64>,
}

impl Cell {
    /// The cell as the sweep's charts draw it.
    pub fn drawn(&self) -> crate::render::chart::Cell {
        crate::render::chart::Cell {
            alpha: self.alpha,
            beta: self.beta,
            objects: self.objects,
            objects_se: self.objects_se,
            largest_pct: self.largest_pct,
            largest_pct_se: self.largest_pct_se,
            paper_objects: self.larson_objects,
            paper_largest_pct: self.larson_largest_pct,
        }
    }

    /// Table 1 target: within max(1, 25 %) of Larson's.
    pub fn objects_ok(&self) -> Option<bool> {
        self.larson_objects
            .map(|l| (self.objects - l).abs() <= (0.25 * l).max(1.0))
    }

    /// Table 2 target: within ±7 percentage points.
    pub fn largest_ok(&self) -> Option<bool> {
        self.larson_largest_pct
            .map(|l| (self.largest_pct - l).abs() <= 7.0)
    }
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The cells, α descending then β descending (the paper's layout).
pub fn cells(rows: &[Row]) -> Vec<Cell> {
    let mut keys: Vec<(f64, f64)> = rows.iter().map(|r| (r.alpha, r.beta)).collect();
    keys.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
    keys.dedup();
    keys.into_iter()
        .map(|(alpha, beta)| {
            let cell: Vec<&Row> = rows
                .iter()
                .filter(|r| r.alpha == alpha && r.beta == beta)
                .collect();
            let (objects, objects_se) = mean_se(
                &cell
                    .iter()
                    .map(|r| r.object_count as f64)
                    .collect::<Vec<_>>(),
            );
            let (largest_pct, largest_pct_se) = mean_se(
                &cell
                    .iter()
                    .map(|r| 100.0 * r.largest_share)
                    .collect::<Vec<_>>(),
            );
            let (accreted_pct, _) = mean_se(
                &cell
                    .iter()
                    .map(|r| 100.0 * r.accreted_share)
                    .collect::<Vec<_>>(),
            );
            Cell {
                alpha,
                beta,
                runs: cell.len(),
                objects,
                objects_se,
                largest_pct,
                largest_pct_se,
                accreted_pct,
                larson_objects: lookup(&TABLE_1, alpha, beta),
                larson_largest_pct: lookup(&TABLE_2, alpha, beta),
            }
        })
        .collect()
}

fn betas_desc(cells: &[Cell]) -> Vec<f64> {
    let mut b: Vec<f64> = cells.iter().map(|c| c.beta).collect();
    b.sort_by(|x, y| y.total_cmp(x));
    b.dedup();
    b
}

fn alphas_desc(cells: &[Cell]) -> Vec<f64> {
    let mut a: Vec<f64> = cells.iter().map(|c| c.alpha).collect();
    a.sort_by(|x, y| y.total_cmp(x));
    a.dedup();
    a
}

fn mark(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "",
        Some(false) => " ✗",
        None => "",
    }
}

/// Both tables as markdown: each cell "ours ± se (Larson's)", ✗ where a target is missed.
pub fn markdown(cells: &[Cell], t_end: f64) -> String {
    let betas = betas_desc(cells);
    let alphas = alphas_desc(cells);
    let find = |a: f64, b: f64| cells.iter().find(|c| c.alpha == a && c.beta == b);
    let mut out = String::new();
    for (title, is_t1) in [
        ("Table 1. Average number of objects", true),
        (
            "Table 2. Percentage of the mass in the largest object",
            false,
        ),
    ] {
        out.push_str(&format!(
            "{title} at {t_end} t_ff: ours ± standard error (Larson's at 4.0)\n\n| α | M/M_J |"
        ));
        for b in &betas {
            out.push_str(&format!(" β = {b:.2} |"));
        }
        out.push_str("\n|---|---|");
        for _ in &betas {
            out.push_str("---|");
        }
        out.push('\n');
        for &a in &alphas {
            out.push_str(&format!("| {a:.2} | {:.1} |", (2.0 * a).powf(-1.5)));
            for &b in &betas {
                let text = match find(a, b) {
                    None => " — |".to_string(),
                    Some(c) if is_t1 => format!(
                        " {:.1} ± {:.1} ({}){} |",
                        c.objects,
                        c.objects_se,
                        c.larson_objects.map_or("—".into(), |l| format!("{l}")),
                        mark(c.objects_ok())
                    ),
                    Some(c) => format!(
                        " {:.0} ± {:.0} ({}){} |",
                        c.largest_pct,
                        c.largest_pct_se,
                        c.larson_largest_pct.map_or("—".into(), |l| format!("{l}")),
                        mark(c.largest_ok())
                    ),
                };
                out.push_str(&text);
            }
            out.push('\n');
        }
        out.push('\n');
    }
    let t1: Vec<bool> = cells.iter().filter_map(Cell::objects_ok).collect();
    let t2: Vec<bool> = cells.iter().filter_map(Cell::largest_ok).collect();
    out.push_str(&format!(
        "Targets: Table 1 within max(1, 25 %) of Larson's in {}/{} cells; Table 2 within ±7 points in {}/{} cells. Runs per cell: {}.\n",
        t1.iter().filter(|x| **x).count(),
        t1.len(),
        t2.iter().filter(|x| **x).count(),
        t2.len(),
        cells.iter().map(|c| c.runs).min().unwrap_or(0)
    ));
    out
}
