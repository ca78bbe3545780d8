//! Aggregating sweep rows into Tables 1 and 2, ours beside Larson's, with
//! the standard error of the mean per cell, and the reproduction targets:
//! Table 1 within max(1, 25 %) of Larson's, Table 2 within ±7 percentage points.

use serde::Serialize;

use super::larson_tables::{lookup, TABLE_1, TABLE_2};
use super::Row;
use crate::physics::params::TimeSteps;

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
    /// The bound systems at the end, over the runs whose rows hold them
    /// (`None` if none does).
    pub systems: Option<CellSystems>,
}

/// A cell's bound systems (`analysis::systems`), over its runs that hold them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellSystems {
    /// Runs counted.
    pub runs: usize,
    /// Runs ending with at least one binary, percent.
    pub with_binary_pct: f64,
    /// Mean binaries per run.
    pub binaries: f64,
    /// Mean of each run's largest stable system's multiplicity (binaries and
    /// Mardling–Aarseth-stable hierarchies).
    pub multiplicity: f64,
    /// Objects in binaries over all objects, pooled over the runs, percent.
    pub in_binaries_pct: f64,
}

fn systems_of(rows: &[&Row]) -> Option<CellSystems> {
    let have: Vec<(u32, u32, f64, usize)> = rows
        .iter()
        .filter_map(|r| {
            Some((
                r.binaries?,
                r.multiplicity?,
                r.binary_fraction?,
                r.object_count,
            ))
        })
        .collect();
    if have.is_empty() {
        return None;
    }
    let n = have.len() as f64;
    let objects: usize = have.iter().map(|h| h.3).sum();
    let in_binaries: f64 = have.iter().map(|h| h.2 * h.3 as f64).sum();
    Some(CellSystems {
        runs: have.len(),
        with_binary_pct: 100.0 * have.iter().filter(|h| h.0 > 0).count() as f64 / n,
        binaries: have.iter().map(|h| h.0 as f64).sum::<f64>() / n,
        multiplicity: have.iter().map(|h| h.1 as f64).sum::<f64>() / n,
        in_binaries_pct: if objects > 0 {
            100.0 * in_binaries / objects as f64
        } else {
            0.0
        },
    })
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
    pub(crate) fn objects_ok(&self) -> Option<bool> {
        self.larson_objects
            .map(|l| (self.objects - l).abs() <= (0.25 * l).max(1.0))
    }

    /// Table 2 target: within ±7 percentage points.
    pub(crate) fn largest_ok(&self) -> Option<bool> {
        self.larson_largest_pct
            .map(|l| (self.largest_pct - l).abs() <= 7.0)
    }
}

/// What a table's runs share beside the cell: rows of different setups are
/// never averaged together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Setup {
    /// Pressure calibration factor f.
    pub pressure_calibration: f64,
    /// Particles a body needs to count as an object.
    pub min_particles: u32,
    /// Fraction of the initial Jeans mass a body needs to count as an object.
    pub min_jeans_fraction: f64,
    /// Particles per run.
    pub n: usize,
    /// Neighbour rule k.
    pub neighbours: usize,
    /// Which neighbour pairs push.
    pub pair_rule: crate::physics::params::PairRule,
    /// Factor on the pressure of pairs with a merged body.
    pub merged_pressure: f64,
    /// Capture radius r_c, R0.
    pub capture_radius: f64,
    /// The time steps the runs took (left out of the JSON when global, as before the field).
    #[serde(skip_serializing_if = "TimeSteps::is_global")]
    pub time_steps: TimeSteps,
    /// η, the adaptive step's safety factor (left out of the JSON at 0.05,
    /// as before the field).
    #[serde(skip_serializing_if = "is_legacy_eta")]
    pub eta: f64,
}

fn is_legacy_eta(eta: &f64) -> bool {
    *eta == super::LEGACY_ETA
}

impl Setup {
    /// The setup a row ran with.
    pub fn of(r: &Row) -> Self {
        Self {
            pressure_calibration: r.pressure_calibration,
            min_particles: r.min_particles,
            min_jeans_fraction: r.min_jeans_fraction,
            n: r.n,
            neighbours: r.neighbours,
            pair_rule: r.pair_rule,
            merged_pressure: r.merged_pressure,
            capture_radius: r.capture_radius,
            time_steps: r.time_steps,
            eta: r.eta,
        }
    }

    /// `f = 0.6, objects of ≥ 3 particles, N = 150, k = 1`, and the pair
    /// rule, merged-pressure factor, r_c, time steps and η where they are
    /// not the defaults (`, block steps, η = 0.035`).
    pub fn describe(&self) -> String {
        let rule = if self.min_jeans_fraction > 0.0 {
            format!(
                "objects of ≥ max({}, {} M_J) particles",
                self.min_particles, self.min_jeans_fraction
            )
        } else {
            format!("objects of ≥ {} particles", self.min_particles)
        };
        let mut text = format!(
            "f = {}, {rule}, N = {}, k = {}",
            self.pressure_calibration, self.n, self.neighbours
        );
        if self.pair_rule != crate::physics::params::PairRule::Union {
            text.push_str(&format!(", pair rule {}", self.pair_rule));
        }
        if self.merged_pressure != 1.0 {
            text.push_str(&format!(", merged pressure × {}", self.merged_pressure));
        }
        if self.capture_radius != super::LEGACY_CAPTURE_RADIUS {
            text.push_str(&format!(", r_c = {}", self.capture_radius));
        }
        match self.time_steps {
            TimeSteps::Global => {}
            TimeSteps::BlockNoLimiter => text.push_str(", block steps without the limiter"),
            _ => text.push_str(", block steps"),
        }
        if self.eta != super::LEGACY_ETA {
            text.push_str(&format!(", η = {}", self.eta));
        }
        text
    }

    /// A file-name part naming what differs between `all` setups (empty if
    /// there is one): `f0.68`, `f0.68-min2`, …
    pub fn file_part(&self, all: &[Setup]) -> String {
        let differs = |g: fn(&Setup) -> String| all.iter().any(|s| g(s) != g(self));
        let mut parts = Vec::new();
        if differs(|s| s.pressure_calibration.to_string()) {
            parts.push(format!("f{}", self.pressure_calibration));
        }
        if differs(|s| s.min_particles.to_string()) {
            parts.push(format!("min{}", self.min_particles));
        }
        if differs(|s| s.min_jeans_fraction.to_string()) {
            parts.push(format!("mj{}", self.min_jeans_fraction));
        }
        if differs(|s| s.n.to_string()) {
            parts.push(format!("n{}", self.n));
        }
        if differs(|s| s.neighbours.to_string()) {
            parts.push(format!("k{}", self.neighbours));
        }
        if differs(|s| s.pair_rule.to_string()) {
            parts.push(self.pair_rule.to_string());
        }
        if differs(|s| s.merged_pressure.to_string()) {
            parts.push(format!("mp{}", self.merged_pressure));
        }
        if differs(|s| s.capture_radius.to_string()) {
            parts.push(format!("rc{}", self.capture_radius));
        }
        if differs(|s| s.time_steps.to_string()) {
            parts.push(self.time_steps.to_string());
        }
        if differs(|s| s.eta.to_string()) {
            parts.push(format!("eta{}", self.eta));
        }
        parts.join("-")
    }
}

/// The rows split by [`Setup`], in order of f, then min-particles, N, k.
pub fn groups(rows: &[Row]) -> Vec<(Setup, Vec<Row>)> {
    let mut setups: Vec<Setup> = rows.iter().map(Setup::of).collect();
    setups.sort_by(|a, b| {
        a.pressure_calibration
            .total_cmp(&b.pressure_calibration)
            .then(a.min_particles.cmp(&b.min_particles))
            .then(a.min_jeans_fraction.total_cmp(&b.min_jeans_fraction))
            .then(a.n.cmp(&b.n))
            .then(a.neighbours.cmp(&b.neighbours))
            .then((a.pair_rule as u8).cmp(&(b.pair_rule as u8)))
            .then(a.merged_pressure.total_cmp(&b.merged_pressure))
            .then(a.capture_radius.total_cmp(&b.capture_radius))
            .then((a.time_steps as u8).cmp(&(b.time_steps as u8)))
            .then(a.eta.total_cmp(&b.eta))
    });
    setups.dedup();
    setups
        .into_iter()
        .map(|s| {
            let mine = rows.iter().filter(|r| Setup::of(r) == s).cloned().collect();
            (s, mine)
        })
        .collect()
}

/// The mean of `v` and its standard error (0 with fewer than two values).
pub(crate) fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The cells, α descending then β descending (the paper's layout). The rows
/// should be of one [`Setup`] ([`groups`]); otherwise a cell mixes them.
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
                systems: systems_of(&cell),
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

/// One α × β table under `heading`, a row per α (with M/M_J), each cell's
/// text from `cell` ("—" where it gives none).
fn grid(
    out: &mut String,
    heading: &str,
    alphas: &[f64],
    betas: &[f64],
    cell: impl Fn(f64, f64) -> Option<String>,
) {
    out.push_str(&format!("{heading}\n\n| α | M/M_J |"));
    for b in betas {
        out.push_str(&format!(" β = {b:.2} |"));
    }
    out.push_str("\n|---|---|");
    for _ in betas {
        out.push_str("---|");
    }
    out.push('\n');
    for &a in alphas {
        out.push_str(&format!("| {a:.2} | {:.1} |", (2.0 * a).powf(-1.5)));
        for &b in betas {
            out.push_str(&format!(" {} |", cell(a, b).unwrap_or_else(|| "—".into())));
        }
        out.push('\n');
    }
    out.push('\n');
}

/// Both tables as markdown: each cell "ours ± se (Larson's)", ✗ where a
/// target is missed; `setup` (if given) heads each table.
pub fn markdown(cells: &[Cell], t_end: f64, setup: Option<&Setup>) -> String {
    let betas = betas_desc(cells);
    let alphas = alphas_desc(cells);
    let find = |a: f64, b: f64| cells.iter().find(|c| c.alpha == a && c.beta == b);
    let with = setup.map_or(String::new(), |s| format!(" ({})", s.describe()));
    let mut out = String::new();
    let t1 = |c: &Cell| {
        format!(
            "{:.1} ± {:.1} ({}){}",
            c.objects,
            c.objects_se,
            c.larson_objects.map_or("—".into(), |l| format!("{l}")),
            mark(c.objects_ok())
        )
    };
    let t2 = |c: &Cell| {
        format!(
            "{:.0} ± {:.0} ({}){}",
            c.largest_pct,
            c.largest_pct_se,
            c.larson_largest_pct.map_or("—".into(), |l| format!("{l}")),
            mark(c.largest_ok())
        )
    };
    for (title, text) in [
        (
            "Table 1. Average number of objects",
            &t1 as &dyn Fn(&Cell) -> String,
        ),
        ("Table 2. Percentage of the mass in the largest object", &t2),
    ] {
        let heading =
            format!("{title} at {t_end} t_ff{with}: ours ± standard error (Larson's at 4.0)");
        grid(&mut out, &heading, &alphas, &betas, |a, b| {
            find(a, b).map(text)
        });
    }
    if cells.iter().any(|c| c.systems.is_some()) {
        let heading = format!(
            "Bound systems at {t_end} t_ff{with}: runs ending with a binary · binaries per run · objects in binaries · mean multiplicity of the largest stable system (Larson: \"binary systems and hierarchical multiple systems are frequently obtained\")"
        );
        grid(&mut out, &heading, &alphas, &betas, |a, b| {
            find(a, b).and_then(|c| c.systems.as_ref()).map(|s| {
                format!(
                    "{:.0} % · {:.1} · {:.0} % · {:.1}",
                    s.with_binary_pct, s.binaries, s.in_binaries_pct, s.multiplicity
                )
            })
        });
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

#[cfg(test)]
mod tests {
    use super::*;

    fn row(alpha: f64, beta: f64, seed: u64, objects: usize, largest: f64) -> Row {
        Row {
            alpha,
            beta,
            seed,
            n: 150,
            neighbours: 1,
            min_particles: 3,
            pressure_calibration: 0.6,
            pair_rule: crate::physics::params::PairRule::Union,
            merged_pressure: 1.0,
            capture_radius: crate::studies::sweep::LEGACY_CAPTURE_RADIUS,
            min_jeans_fraction: 0.0,
            time_steps: TimeSteps::Global,
            eta: crate::studies::sweep::LEGACY_ETA,
            t_end_tff: 4.0,
            object_count: objects,
            largest_share: largest,
            accreted_share: 0.5,
            object_particles: String::new(),
            steps: 1,
            energy_budget_residual: 0.0,
            binaries: None,
            multiplicity: None,
            binary_fraction: None,
        }
    }

    #[test]
    fn a_cell_holds_the_mean_and_its_standard_error() {
        let rows = [
            row(0.25, 0.3, 1, 2, 0.10),
            row(0.25, 0.3, 2, 4, 0.20),
            row(0.25, 0.3, 3, 3, 0.30),
            row(0.30, 0.3, 1, 2, 0.25),
        ];
        let cells = cells(&rows);
        // α descending: 0.30 first.
        assert_eq!((cells[0].alpha, cells[0].runs), (0.30, 1));
        let c = &cells[1];
        assert_eq!((c.alpha, c.beta, c.runs), (0.25, 0.3, 3));
        assert!((c.objects - 3.0).abs() < 1e-12);
        // Sample standard deviation 1, standard error 1/√3.
        assert!((c.objects_se - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!((c.largest_pct - 20.0).abs() < 1e-9);
        assert!((c.largest_pct_se - 10.0 / 3f64.sqrt()).abs() < 1e-9);
        // One run: no spread to estimate.
        assert_eq!(cells[0].objects_se, 0.0);
        assert_eq!(c.larson_objects, Some(2.9));
        assert_eq!(c.larson_largest_pct, lookup(&TABLE_2, 0.25, 0.3));
    }

    #[test]
    fn the_targets_are_max_1_or_25_percent_and_7_points() {
        let cell = |objects: f64, larson: f64, largest: f64, larson_pct: f64| Cell {
            alpha: 0.1,
            beta: 0.3,
            runs: 8,
            objects,
            objects_se: 0.0,
            largest_pct: largest,
            largest_pct_se: 0.0,
            accreted_pct: 0.0,
            larson_objects: Some(larson),
            larson_largest_pct: Some(larson_pct),
            systems: None,
        };
        // Small counts: within 1 object.
        assert_eq!(cell(3.0, 2.1, 0.0, 0.0).objects_ok(), Some(true));
        assert_eq!(cell(3.2, 2.1, 0.0, 0.0).objects_ok(), Some(false));
        // Large counts: within 25 %.
        assert_eq!(cell(10.7, 8.6, 0.0, 0.0).objects_ok(), Some(true));
        assert_eq!(cell(6.3, 8.6, 0.0, 0.0).objects_ok(), Some(false));
        assert_eq!(cell(0.0, 0.0, 21.9, 15.0).largest_ok(), Some(true));
        assert_eq!(cell(0.0, 0.0, 22.1, 15.0).largest_ok(), Some(false));
        let no_paper = Cell {
            larson_objects: None,
            larson_largest_pct: None,
            ..cell(1.0, 1.0, 1.0, 1.0)
        };
        assert_eq!((no_paper.objects_ok(), no_paper.largest_ok()), (None, None));
    }

    #[test]
    fn the_markdown_marks_each_missed_target() {
        let rows = [row(0.25, 0.3, 1, 9, 0.10), row(0.25, 0.19, 1, 3, 0.3)];
        let text = markdown(&cells(&rows), 4.0, None);
        // α = 0.25, β = 0.30: 9 objects against 2.9 (missed); β = 0.19: 3 against 2.7.
        assert!(text.contains("9.0 ± 0.0 (2.9) ✗"), "{text}");
        assert!(text.contains("3.0 ± 0.0 (2.7) |"), "{text}");
        assert_eq!(text.matches("Table 1.").count(), 1);
        assert_eq!(text.matches("Table 2.").count(), 1);
        // Rows without the bound-system columns: no such table.
        assert!(!text.contains("Bound systems"), "{text}");
    }

    #[test]
    fn a_cell_counts_its_runs_with_binaries_and_pools_the_binary_fraction() {
        let with = |b: u32, m: u32, f: f64, objects: usize| Row {
            binaries: Some(b),
            multiplicity: Some(m),
            binary_fraction: Some(f),
            ..row(0.25, 0.3, 1, objects, 0.1)
        };
        // Two runs: 4 objects, one binary (2 of 4 in it); 2 objects, none.
        let rows = [with(1, 3, 0.5, 4), with(0, 1, 0.0, 2)];
        let c = &cells(&rows)[0];
        let s = c.systems.as_ref().unwrap();
        assert_eq!(
            (s.runs, s.with_binary_pct, s.binaries, s.multiplicity),
            (2, 50.0, 0.5, 2.0)
        );
        assert!((s.in_binaries_pct - 100.0 * 2.0 / 6.0).abs() < 1e-12);
        let text = markdown(&cells(&rows), 4.0, None);
        assert!(text.contains("| 50 % · 0.5 · 33 % · 2.0 |"), "{text}");
    }

    #[test]
    fn rows_of_two_calibrations_make_two_tables_never_one_mixed_cell() {
        let mut rows = vec![row(0.25, 0.3, 1, 2, 0.1), row(0.25, 0.3, 2, 4, 0.1)];
        rows.push(Row {
            pressure_calibration: 0.7,
            ..row(0.25, 0.3, 1, 9, 0.1)
        });
        let g = groups(&rows);
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].0.pressure_calibration, g[0].1.len()), (0.6, 2));
        assert_eq!((g[1].0.pressure_calibration, g[1].1.len()), (0.7, 1));
        assert_eq!(cells(&g[0].1)[0].objects, 3.0);
        assert_eq!(cells(&g[1].1)[0].objects, 9.0);
        let setups: Vec<Setup> = g.iter().map(|x| x.0).collect();
        assert_eq!(g[1].0.file_part(&setups), "f0.7");
        assert_eq!(g[1].0.file_part(&setups[1..]), "");
        let text = markdown(&cells(&g[1].1), 4.0, Some(&g[1].0));
        assert!(
            text.contains("(f = 0.7, objects of ≥ 3 particles, N = 150, k = 1)"),
            "{text}"
        );
    }
}
