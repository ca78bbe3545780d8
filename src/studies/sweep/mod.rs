//! The Tables 1 and 2 sweep: every (α, β, seed) run of a grid at 4.0 t_ff,
//! in parallel, streamed to CSV as each run finishes (a crash loses nothing),
//! resumable (finished rows are skipped), and shardable (`--shard I/N` takes a
//! stable 1/N of the runs, by a hash of the run's key, so shards are the same
//! whatever the lists' order or the thread count).
//!
//! Each run is single-threaded and deterministic, so a row does not depend on
//! how many runs go at once; rows hold no wall times for the same reason.

pub mod calibrate;
pub mod file;
pub mod larson_tables;
pub mod resolution;
pub mod rule;
pub mod tables;

use std::collections::BTreeSet;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::physics::params::{PairRule, Params, TimeSteps, DEFAULT_PRESSURE_CALIBRATION};
use crate::physics::run::{self, RunOptions};
use crate::physics::simulation::{InitialConditions, Simulation};

/// The paper's α values (Table 1).
pub const PAPER_ALPHAS: [f64; 7] = [0.35, 0.30, 0.25, 0.20, 0.15, 0.10, 0.07];
/// The paper's β values.
pub const PAPER_BETAS: [f64; 3] = [0.30, 0.19, 0.11];

/// The most seeds a cell may have in one sweep.
pub(crate) const MAX_SEEDS: u64 = 100_000;
/// The most runs one sweep may hold (the job list is built in memory).
pub(crate) const MAX_RUNS: usize = 1_000_000;
/// The most worker threads a sweep starts (each runs one simulation).
pub const MAX_THREADS: usize = 1024;

fn one() -> u64 {
    1
}

/// What to sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// α values, each in (0, 1).
    pub alphas: Vec<f64>,
    /// β values, each in [0, 1).
    pub betas: Vec<f64>,
    /// Seeds per cell: first_seed ..= first_seed + seeds − 1.
    pub seeds: u64,
    /// The first seed (1 unless a sweep continues on fresh seeds, such as a
    /// holdout for `sweep calibrate`).
    #[serde(default = "one")]
    pub first_seed: u64,
    /// Particles per run.
    pub n: usize,
    /// k of the neighbour rule.
    pub neighbours: usize,
    /// End time, t_ff.
    pub t_end_tff: f64,
    /// Particles a body needs to count as an object.
    pub min_particles: u32,
    /// Fraction of the initial Jeans mass a body needs to count as an object.
    #[serde(default)]
    pub min_jeans_fraction: f64,
    /// Pressure calibration factors f (C² = f × C²_virial), each a run of
    /// every cell and seed: one value for a table, several for a calibration scan.
    pub pressure_calibrations: Vec<f64>,
    /// Which neighbour pairs push.
    pub pair_rule: PairRule,
    /// Factor on the pressure of pairs with a merged body.
    pub merged_pressure: f64,
    /// Capture radius r_c, R0.
    pub capture_radius: f64,
    /// The time steps asked for (`auto` is resolved for the runs' N in
    /// [`SweepSpec::jobs_all`]; default global).
    #[serde(default)]
    pub time_steps: TimeSteps,
    /// η, the adaptive step's safety factor (`--eta`); `None` takes
    /// [`TimeSteps::default_eta`] of the steps the runs take.
    #[serde(default)]
    pub eta: Option<f64>,
    /// Skip the paper's empty cell (α = 0.07, β = 0.11). True for the default grid.
    pub skip_paper_gap: bool,
    /// Run only the runs of shard I of N (0-based).
    pub shard: Option<(u64, u64)>,
}

impl Default for SweepSpec {
    fn default() -> Self {
        Self {
            alphas: PAPER_ALPHAS.to_vec(),
            betas: PAPER_BETAS.to_vec(),
            seeds: 8,
            first_seed: 1,
            n: 150,
            neighbours: 1,
            t_end_tff: 4.0,
            min_particles: crate::physics::params::DEFAULT_MIN_PARTICLES,
            min_jeans_fraction: crate::physics::params::DEFAULT_MIN_JEANS_FRACTION,
            pressure_calibrations: vec![DEFAULT_PRESSURE_CALIBRATION],
            pair_rule: PairRule::Union,
            merged_pressure: 1.0,
            capture_radius: LEGACY_CAPTURE_RADIUS,
            time_steps: TimeSteps::Global,
            eta: None,
            skip_paper_gap: true,
            shard: None,
        }
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// Seed.
    pub seed: u64,
    /// Particles.
    pub n: usize,
    /// Neighbour rule k.
    pub neighbours: usize,
    /// Particles a body needs to count as an object.
    pub min_particles: u32,
    /// Pressure calibration factor f.
    pub pressure_calibration: f64,
    /// Which neighbour pairs push.
    pub pair_rule: PairRule,
    /// Factor on the pressure of pairs with a merged body.
    pub merged_pressure: f64,
    /// Capture radius r_c, R0.
    pub capture_radius: f64,
    /// Fraction of the initial Jeans mass a body needs to count as an object.
    pub min_jeans_fraction: f64,
    /// The time steps the run takes, resolved (global, block or
    /// block-no-limiter, never auto; global in jobs written before the field).
    #[serde(default)]
    pub time_steps: TimeSteps,
    /// η the run takes ([`LEGACY_ETA`] in jobs written before the field).
    #[serde(default = "legacy_eta")]
    pub eta: f64,
}

fn default_min_particles() -> u32 {
    3
}

/// The f of every row written before the sweep had the column: the sweep
/// always ran at the default of its time, 0.60.
pub const LEGACY_PRESSURE_CALIBRATION: f64 = 0.60;

fn legacy_pressure_calibration() -> f64 {
    LEGACY_PRESSURE_CALIBRATION
}

/// The η of every row written before the sweep had the column: every sweep
/// ran at 0.05, the default of its time, with either kind of time steps.
pub const LEGACY_ETA: f64 = 0.05;

fn legacy_eta() -> f64 {
    LEGACY_ETA
}

fn full_merged_pressure() -> f64 {
    1.0
}

/// The r_c of every row written before the sweep had the column: R0/200,
/// the paper's, which every sweep ran at.
pub const LEGACY_CAPTURE_RADIUS: f64 = 0.005;

fn legacy_capture_radius() -> f64 {
    LEGACY_CAPTURE_RADIUS
}

/// One finished run: a CSV row. The columns are this struct's fields, in
/// order, named as they are ([`header`], [`csv_text`]); floats are written in
/// their shortest round-trip decimal form (`4`, `0.17333333333333298`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// α.
    #[serde(serialize_with = "shortest")]
    pub alpha: f64,
    /// β.
    #[serde(serialize_with = "shortest")]
    pub beta: f64,
    /// Seed.
    pub seed: u64,
    /// Particles.
    pub n: usize,
    /// Neighbour rule k.
    pub neighbours: usize,
    /// Particles a body needs to count as an object (3 in files without the column).
    #[serde(default = "default_min_particles")]
    pub min_particles: u32,
    /// Pressure calibration factor f (0.60 in files without the column,
    /// [`LEGACY_PRESSURE_CALIBRATION`]).
    #[serde(default = "legacy_pressure_calibration", serialize_with = "shortest")]
    pub pressure_calibration: f64,
    /// Which neighbour pairs push (`union` in files without the column).
    #[serde(default)]
    pub pair_rule: PairRule,
    /// Factor on the pressure of pairs with a merged body (1 in files
    /// without the column).
    #[serde(default = "full_merged_pressure", serialize_with = "shortest")]
    pub merged_pressure: f64,
    /// Capture radius r_c, R0 (R0/200 in files without the column).
    #[serde(default = "legacy_capture_radius", serialize_with = "shortest")]
    pub capture_radius: f64,
    /// Fraction of the initial Jeans mass a body needs to count as an object
    /// (0, particles alone, in files without the column).
    #[serde(default, serialize_with = "shortest")]
    pub min_jeans_fraction: f64,
    /// The time steps the run took, resolved (`global`, `block` or
    /// `block-no-limiter`, never `auto`; `global` in files without the column).
    #[serde(default)]
    pub time_steps: TimeSteps,
    /// η, the adaptive step's safety factor ([`LEGACY_ETA`], 0.05, in files
    /// without the column).
    #[serde(default = "legacy_eta", serialize_with = "shortest")]
    pub eta: f64,
    /// End time reached, t_ff.
    #[serde(serialize_with = "shortest")]
    pub t_end_tff: f64,
    /// Objects at the end.
    pub object_count: usize,
    /// Largest object's share of the mass, 0–1.
    #[serde(serialize_with = "shortest")]
    pub largest_share: f64,
    /// Mass in all objects, 0–1 (the accreted fraction).
    #[serde(serialize_with = "shortest")]
    pub accreted_share: f64,
    /// The objects' particle counts, largest first, separated by ';'.
    pub object_particles: String,
    /// Steps taken.
    pub steps: u64,
    /// Final energy-budget residual.
    #[serde(serialize_with = "shortest")]
    pub energy_budget_residual: f64,
    /// Bound pairs of objects at the end (binaries, the hierarchy's first
    /// level; `analysis::systems`). Empty in files without the column.
    #[serde(default)]
    pub binaries: Option<u32>,
    /// Objects in the largest bound system at the end that is a binary or a
    /// Mardling–Aarseth-stable hierarchy: 2 a binary, 3 a triple…; 1 with
    /// objects but no system, 0 with none.
    #[serde(default)]
    pub multiplicity: Option<u32>,
    /// The share of the objects that are members of a binary, 0–1 (0 with no
    /// object).
    #[serde(default, serialize_with = "shortest_opt")]
    pub binary_fraction: Option<f64>,
}

/// The rows counted under another rule (objects of at least K particles,
/// or of max(2, F·M_J)), from each row's `object_particles` (as
/// [`calibrate::recount`] counts), with the rule as the rows' own
/// (`min_particles`, `min_jeans_fraction`); the object count, largest share
/// and accreted share follow. The bound-systems columns are dropped (they
/// were found among the objects of the run's own rule). Refused, naming the
/// value, when a row was counted from more particles than the rule asks
/// for somewhere (its smaller bodies are not in the row).
pub fn recounted(mut rows: Vec<Row>, rule: rule::CountingRule) -> Result<Vec<Row>> {
    if let Some(r) = rows
        .iter()
        .find(|r| rule.min_particles(r.alpha, r.n) < r.object_min_particles())
    {
        return Err(crate::Error::invalid(
            "--count-from",
            rule,
            format!(
                "a rule counting from at least {} particles at alpha = {} (those rows were counted from {} particles, so smaller bodies are not in them)",
                r.object_min_particles(),
                r.alpha,
                r.object_min_particles()
            ),
        ));
    }
    for row in &mut rows {
        let k = rule.min_particles(row.alpha, row.n);
        let particles: Vec<u32> = row
            .object_particles
            .split(';')
            .filter_map(|s| s.parse().ok())
            .filter(|&p| p >= k)
            .collect();
        let n = row.n as f64;
        row.object_count = particles.len();
        row.largest_share = particles.iter().copied().max().unwrap_or(0) as f64 / n;
        row.accreted_share = particles.iter().map(|&p| p as f64).sum::<f64>() / n + 0.0;
        row.object_particles = particles
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(";");
        (row.min_particles, row.min_jeans_fraction) = match rule {
            rule::CountingRule::Particles(k) => (k, 0.0),
            rule::CountingRule::Jeans(f) => (rule::JEANS_RULE_FLOOR, f),
        };
        (row.binaries, row.multiplicity, row.binary_fraction) = (None, None, None);
    }
    Ok(rows)
}

/// The key a row is known by (for resume, shards and merge): α and β (bits),
/// seed, N, k, min-particles, f (bits), pair rule (its index), merged-pressure factor (bits),
/// capture radius (bits), Jeans fraction (bits), and the step: time steps
/// (their index, resolved) and η (bits).
pub type Key = (
    u64,
    u64,
    u64,
    usize,
    usize,
    u32,
    u64,
    u8,
    u64,
    u64,
    u64,
    (u8, u64),
);

impl Job {
    /// The key, with α and β as their bit patterns.
    pub fn key(&self) -> Key {
        (
            self.alpha.to_bits(),
            self.beta.to_bits(),
            self.seed,
            self.n,
            self.neighbours,
            self.min_particles,
            self.pressure_calibration.to_bits(),
            self.pair_rule as u8,
            self.merged_pressure.to_bits(),
            self.capture_radius.to_bits(),
            self.min_jeans_fraction.to_bits(),
            (self.time_steps as u8, self.eta.to_bits()),
        )
    }

    /// Shard of this job among `of`, stable: FNV-1a of the key (f enters
    /// only when it is not the legacy 0.60, so a sweep's shards at that f
    /// are the ones older versions made).
    pub fn shard(&self, of: u64) -> u64 {
        let mut text = format!(
            "{}|{}|{}|{}|{}",
            self.alpha, self.beta, self.seed, self.n, self.neighbours
        );
        if self.pressure_calibration != LEGACY_PRESSURE_CALIBRATION {
            text.push_str(&format!("|f{}", self.pressure_calibration));
        }
        if self.pair_rule != PairRule::Union {
            text.push_str(&format!("|{}", self.pair_rule));
        }
        if self.merged_pressure != 1.0 {
            text.push_str(&format!("|m{}", self.merged_pressure));
        }
        if self.capture_radius != LEGACY_CAPTURE_RADIUS {
            text.push_str(&format!("|r{}", self.capture_radius));
        }
        if self.min_jeans_fraction != 0.0 {
            text.push_str(&format!("|j{}", self.min_jeans_fraction));
        }
        if !self.time_steps.is_global() {
            text.push_str(&format!("|{}", self.time_steps));
        }
        if self.eta != LEGACY_ETA {
            text.push_str(&format!("|e{}", self.eta));
        }
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h % of
    }

    /// The run's parameters.
    pub fn params(&self, t_end_tff: f64) -> Params {
        Params {
            n: self.n,
            alpha: self.alpha,
            beta: self.beta,
            seed: self.seed,
            neighbours: self.neighbours,
            min_particles: self.min_particles,
            pressure_calibration: self.pressure_calibration,
            pair_rule: self.pair_rule,
            merged_pressure: self.merged_pressure,
            capture_radius: self.capture_radius,
            min_jeans_fraction: self.min_jeans_fraction,
            time_steps: self.time_steps,
            step_control: crate::physics::params::StepControl {
                eta: self.eta,
                ..Default::default()
            },
            t_end_tff,
            ..Params::default()
        }
    }
}

/// A row of a run at N = 150, f = 0.65, k = 1, r_c = R0/200 to 4 t_ff with
/// these objects (counted from 2 particles): the fixture of the unit tests.
#[cfg(test)]
pub(crate) fn test_row(alpha: f64, beta: f64, seed: u64, particles: &str) -> Row {
    Row {
        alpha,
        beta,
        seed,
        n: 150,
        neighbours: 1,
        min_particles: 2,
        pressure_calibration: 0.65,
        pair_rule: PairRule::Union,
        merged_pressure: 1.0,
        capture_radius: LEGACY_CAPTURE_RADIUS,
        min_jeans_fraction: 0.0,
        time_steps: TimeSteps::Global,
        eta: LEGACY_ETA,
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

/// What two rows compared by [`Row::same_setup`] may differ in, beside the
/// cell, the seed and the counting rule (which names objects and changes no
/// run).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MayDiffer {
    /// The pressure factor f (a calibration scan).
    PressureCalibration,
    /// N (a resolution study).
    N,
    /// N, and the time steps and η from one N to another (a resolution
    /// study whose larger N take block steps); one N still takes one of each.
    NAndTimeSteps,
}

impl Row {
    /// Whether `other` ran the same setup as this row ([`tables::Setup`]
    /// and the end time) but for `differ`.
    pub fn same_setup(&self, other: &Row, differ: MayDiffer) -> bool {
        let norm = |r: &Row| {
            let mut s = tables::Setup::of(r);
            (s.min_particles, s.min_jeans_fraction) = (0, 0.0);
            match differ {
                MayDiffer::PressureCalibration => s.pressure_calibration = 0.0,
                MayDiffer::N => s.n = 0,
                MayDiffer::NAndTimeSteps => {
                    s.n = 0;
                    s.time_steps = crate::physics::params::TimeSteps::Global;
                    s.eta = 0.0;
                }
            }
            s
        };
        norm(self) == norm(other) && (self.t_end_tff - other.t_end_tff).abs() <= 1e-6
    }

    /// Whether the row could be a run's: the message says what is not.
    /// A row is refused when its numbers cannot come from a run (a negative
    /// or non-finite f, more objects than particles, a share outside 0–1, an
    /// `object_particles` item that is not a particle count, a count that
    /// disagrees with `object_count`).
    pub fn check(&self) -> std::result::Result<(), String> {
        let finite_in = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(format!("{name} = {v} is not accepted: {lo} to {hi}"))
            }
        };
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(format!(
                "alpha = {} is not accepted: 0 < alpha < 1",
                self.alpha
            ));
        }
        if !(self.beta >= 0.0 && self.beta < 1.0) {
            return Err(format!(
                "beta = {} is not accepted: 0 <= beta < 1",
                self.beta
            ));
        }
        if self.n < 2 || self.n > crate::physics::simulation::MAX_BODIES {
            return Err(format!(
                "n = {} is not accepted: 2 to {}",
                self.n,
                crate::physics::simulation::MAX_BODIES
            ));
        }
        if !(self.pressure_calibration > 0.0 && self.pressure_calibration <= 10.0) {
            return Err(format!(
                "pressure_calibration = {} is not accepted: 0 < f <= 10",
                self.pressure_calibration
            ));
        }
        finite_in("largest_share", self.largest_share, 0.0, 1.0)?;
        finite_in("accreted_share", self.accreted_share, 0.0, 1.0 + 1e-9)?;
        finite_in("t_end_tff", self.t_end_tff, 0.0, 1e6)?;
        let mut total = 0u64;
        let mut count = 0usize;
        for item in self.object_particles.split(';').filter(|s| !s.is_empty()) {
            let p: u32 = item
                .parse()
                .ok()
                .filter(|&p| p >= 2 && p as usize <= self.n)
                .ok_or_else(|| {
                    format!(
                        "object_particles item '{item}' is not accepted: a particle count from 2 to n = {}",
                        self.n
                    )
                })?;
            total += u64::from(p);
            count += 1;
        }
        if total > self.n as u64 {
            return Err(format!(
                "object_particles sum to {total}, more than the run's n = {}",
                self.n
            ));
        }
        if count != self.object_count {
            return Err(format!(
                "object_count = {} is not accepted: object_particles lists {count} objects",
                self.object_count
            ));
        }
        Ok(())
    }

    /// The fewest particles of an object in the row's run: max(min_particles,
    /// ⌈min_jeans_fraction × N (2α)^(3/2)⌉), as [`Params::object_min_particles`].
    pub fn object_min_particles(&self) -> u32 {
        Params {
            n: self.n,
            alpha: self.alpha,
            min_particles: self.min_particles,
            min_jeans_fraction: self.min_jeans_fraction,
            ..Params::default()
        }
        .object_min_particles()
    }

    /// The row's key.
    pub fn key(&self) -> Key {
        Job {
            alpha: self.alpha,
            beta: self.beta,
            seed: self.seed,
            n: self.n,
            neighbours: self.neighbours,
            min_particles: self.min_particles,
            pressure_calibration: self.pressure_calibration,
            pair_rule: self.pair_rule,
            merged_pressure: self.merged_pressure,
            capture_radius: self.capture_radius,
            min_jeans_fraction: self.min_jeans_fraction,
            time_steps: self.time_steps,
            eta: self.eta,
        }
        .key()
    }
}

impl SweepSpec {
    /// Refuses bad lists and shards, naming the flag.
    pub fn validate(&self) -> Result<()> {
        if self.alphas.is_empty() {
            return Err(Error::invalid(
                "--alpha",
                "(empty)",
                "a comma-separated list of values in (0, 1)",
            ));
        }
        if self.betas.is_empty() {
            return Err(Error::invalid(
                "--beta",
                "(empty)",
                "a comma-separated list of values in [0, 1)",
            ));
        }
        if let Some(a) = self.alphas.iter().find(|a| !(**a > 0.0 && **a < 1.0)) {
            return Err(Error::invalid("--alpha", a, "values in (0, 1)"));
        }
        if let Some(b) = self.betas.iter().find(|b| !(**b >= 0.0 && **b < 1.0)) {
            return Err(Error::invalid("--beta", b, "values in [0, 1)"));
        }
        if !(1..=MAX_SEEDS).contains(&self.seeds) {
            return Err(Error::invalid(
                "--seeds",
                self.seeds,
                format!("an integer from 1 to {MAX_SEEDS}"),
            ));
        }
        if !(1..=u64::MAX / 2).contains(&self.first_seed) {
            return Err(Error::invalid(
                "--first-seed",
                self.first_seed,
                format!("an integer from 1 to {}", u64::MAX / 2),
            ));
        }
        let runs = self.alphas.len()
            * self.betas.len()
            * self.pressure_calibrations.len()
            * self.seeds as usize;
        if runs > MAX_RUNS {
            return Err(Error::invalid(
                "--alpha × --beta × --pressure-calibration × --seeds",
                runs,
                format!("at most {MAX_RUNS} runs in one sweep (split it with --shard, or several files)"),
            ));
        }
        if self.min_particles as usize > self.n {
            return Err(Error::invalid(
                "--min-particles",
                self.min_particles,
                format!("at most N = {} (no object could form)", self.n),
            ));
        }
        if !(0.0..=10.0).contains(&self.min_jeans_fraction) {
            return Err(Error::invalid(
                "--min-jeans-fraction",
                self.min_jeans_fraction,
                "0 <= fraction <= 10 (of the initial Jeans mass; 0 counts by --min-particles alone)",
            ));
        }
        if self.pressure_calibrations.is_empty() {
            return Err(Error::invalid(
                "--pressure-calibration",
                "(empty)",
                "a comma-separated list of values in (0, 5]",
            ));
        }
        for &f in &self.pressure_calibrations {
            crate::physics::params::check_pressure_calibration(f)?;
        }
        if !(0.0..=1.0).contains(&self.merged_pressure) {
            return Err(Error::invalid(
                "--merged-pressure",
                self.merged_pressure,
                "a factor in [0, 1]",
            ));
        }
        if !(0.0..1.0).contains(&self.capture_radius) {
            return Err(Error::invalid(
                "--capture-radius",
                self.capture_radius,
                "0 <= capture-radius < 1, R0 (0 disables merging)",
            ));
        }
        if let Some((i, n)) = self.shard {
            if n == 0 || i >= n {
                return Err(Error::invalid(
                    "--shard",
                    format!("{i}/{n}"),
                    "I/N with 0 <= I < N",
                ));
            }
        }
        // Every run's parameters must be valid too (N, k, t-end).
        self.jobs_all()
            .first()
            .map_or(Ok(()), |j| j.params(self.t_end_tff).validate())
    }

    /// The time steps the runs take: `auto` resolved as a run of N bodies
    /// with the sweep's parameters resolves it ([`Params::time_steps_for`]),
    /// so a job's key is its row's.
    pub fn resolved_time_steps(&self) -> TimeSteps {
        Params {
            n: self.n,
            time_steps: self.time_steps,
            ..Params::default()
        }
        .time_steps_for(self.n)
    }

    /// The η the runs take: `--eta`, or the default of the steps they take.
    pub fn resolved_eta(&self) -> f64 {
        self.eta
            .unwrap_or_else(|| self.resolved_time_steps().default_eta())
    }

    /// Every job of the grid, in grid order (f, then α, β, seed), ignoring the shard.
    pub fn jobs_all(&self) -> Vec<Job> {
        let time_steps = self.resolved_time_steps();
        let eta = self.resolved_eta();
        let mut jobs = Vec::new();
        for &pressure_calibration in &self.pressure_calibrations {
            for &alpha in &self.alphas {
                for &beta in &self.betas {
                    if self.skip_paper_gap && alpha == 0.07 && beta == 0.11 {
                        continue;
                    }
                    for seed in self.first_seed..self.first_seed + self.seeds {
                        jobs.push(Job {
                            alpha,
                            beta,
                            seed,
                            n: self.n,
                            neighbours: self.neighbours,
                            min_particles: self.min_particles,
                            pressure_calibration,
                            pair_rule: self.pair_rule,
                            merged_pressure: self.merged_pressure,
                            capture_radius: self.capture_radius,
                            min_jeans_fraction: self.min_jeans_fraction,
                            time_steps,
                            eta,
                        });
                    }
                }
            }
        }
        jobs
    }

    /// The jobs of this spec's shard.
    pub fn jobs(&self) -> Vec<Job> {
        let all = self.jobs_all();
        match self.shard {
            Some((i, n)) => all.into_iter().filter(|j| j.shard(n) == i).collect(),
            None => all,
        }
    }
}

/// Runs one job.
pub fn run_job(job: &Job, t_end_tff: f64) -> Result<Row> {
    let mut sim = Simulation::new(job.params(t_end_tff), InitialConditions::Sphere)?;
    // A row holds no stage times.
    sim.time_stages(false);
    let s = run::run(&mut sim, &mut (), RunOptions::default())?;
    let systems =
        crate::analysis::systems::bound_systems(sim.bodies(), sim.params().object_min_particles());
    let binaries: Vec<_> = systems.iter().filter(|x| x.level == 1).collect();
    let in_binaries: usize = binaries.iter().map(|x| x.members.len()).sum();
    // The largest system that holds together: a binary, or a hierarchy each
    // of whose levels is Mardling–Aarseth stable about the one inside it (the
    // pairwise energies alone bind nearly every object in a cloud's centre).
    let stable = crate::analysis::systems::stable_throughout(&systems);
    let multiplicity = systems
        .iter()
        .zip(&stable)
        .filter(|(_, &ok)| ok)
        .map(|(x, _)| x.members.len())
        .max()
        .unwrap_or(usize::from(s.object_count > 0));
    Ok(Row {
        alpha: job.alpha,
        beta: job.beta,
        seed: job.seed,
        n: job.n,
        neighbours: job.neighbours,
        min_particles: job.min_particles,
        pressure_calibration: job.pressure_calibration,
        pair_rule: job.pair_rule,
        merged_pressure: job.merged_pressure,
        capture_radius: job.capture_radius,
        min_jeans_fraction: job.min_jeans_fraction,
        time_steps: sim.params().time_steps,
        eta: sim.params().step_control.eta,
        t_end_tff: s.time_tff,
        object_count: s.object_count,
        largest_share: s.largest_share,
        accreted_share: s.objects.iter().map(|o| o.mass_share).sum::<f64>() + 0.0,
        object_particles: s
            .objects
            .iter()
            .map(|o| o.particles.to_string())
            .collect::<Vec<_>>()
            .join(";"),
        steps: s.steps,
        energy_budget_residual: s.energy_budget_residual,
        binaries: Some(binaries.len() as u32),
        multiplicity: Some(multiplicity as u32),
        binary_fraction: Some(if s.object_count > 0 {
            in_binaries as f64 / s.object_count as f64
        } else {
            0.0
        }),
    })
}

/// Reads rows from a sweep CSV; a missing file is no rows.
pub fn read_rows(path: &Path) -> Result<Vec<Row>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let fail = |message: String| Error::SweepCsv {
        path: path.to_path_buf(),
        message,
    };
    // A file that does not begin like a sweep CSV is named as not one (its
    // rows would otherwise read as a torn last line: none, so all "missing").
    let head = {
        use std::io::Read as _;
        let mut head = Vec::with_capacity(16);
        std::fs::File::open(path)
            .and_then(|f| f.take(16).read_to_end(&mut head))
            .map_err(|e| fail(format!("cannot read: {e}")))?;
        head
    };
    if !head.is_empty() && !head.starts_with(b"alpha,beta,seed,") {
        return Err(fail(
            "not a sweep CSV: its first line is not a sweep header (alpha,beta,seed,…)".into(),
        ));
    }
    let mut reader = csv::Reader::from_path(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let mut rows = Vec::new();
    for (k, r) in reader.deserialize::<Row>().enumerate() {
        match r {
            Ok(row) => {
                row.check()
                    .map_err(|e| fail(format!("line {}: {e}", k + 2)))?;
                rows.push(row)
            }
            // A crash mid-write may leave a partial last line: ignore only that.
            Err(_) if k + 2 >= count_lines(path) => break,
            Err(e) => return Err(fail(format!("line {}: {e}", k + 2))),
        }
    }
    Ok(rows)
}

fn count_lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

/// What a sweep found in its output and did.
#[derive(Debug, Clone)]
pub struct Swept {
    /// All rows of the spec's jobs (old and new), sorted, each run once.
    pub rows: Vec<Row>,
    /// Runs of the spec that were already in the file.
    pub already: usize,
    /// Rows in the file that belong to another grid (kept in the file, left
    /// out of `rows`).
    pub other_grid: usize,
    /// Rows that were in the file twice or more (counted once).
    pub duplicates: usize,
    /// A torn last line that was cut from the file and set aside; its run is
    /// done again.
    pub set_aside: Option<file::SetAside>,
}

/// Runs the spec's jobs not already in `out`, appending each finished row to
/// `out` at once. `progress` is called after every run. Returns all rows of
/// the spec's jobs (old and new).
pub fn sweep(
    spec: &SweepSpec,
    out: &Path,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>> {
    Ok(sweep_report(spec, out, threads, progress)?.rows)
}

/// [`sweep`], saying what it found in the file ([`Swept`]). The file is
/// locked for the whole sweep and checked first ([`file::SweepFile`]).
pub fn sweep_report(
    spec: &SweepSpec,
    out: &Path,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Swept> {
    spec.validate()?;
    let io = |source: std::io::Error| Error::Io {
        path: out.to_path_buf(),
        error: source,
    };
    let opened = file::SweepFile::open(out)?;
    let keys: BTreeSet<Key> = spec.jobs_all().iter().map(Job::key).collect();
    let mut seen = BTreeSet::new();
    let (mut existing, mut duplicates, mut other_grid) = (Vec::new(), 0, 0);
    for row in opened.rows {
        if !seen.insert(row.key()) {
            duplicates += 1;
        } else if keys.contains(&row.key()) {
            existing.push(row);
        } else {
            other_grid += 1;
        }
    }
    let done: BTreeSet<Key> = existing.iter().map(Row::key).collect();
    let todo: Vec<Job> = spec
        .jobs()
        .into_iter()
        .filter(|j| !done.contains(&j.key()))
        .collect();
    let file = opened.file;
    let file = Mutex::new(file);
    let total = todo.len();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::output(out, format!("cannot start the thread pool: {e}")))?;
    let new_rows: Result<Vec<Row>> = pool.install(|| {
        todo.par_iter()
            .map(|job| {
                let row = run_job(job, spec.t_end_tff)?;
                let line = row_line(&row)?;
                {
                    let mut f = file
                        .lock()
                        .map_err(|_| Error::output(out, "a run panicked while writing its row"))?;
                    writeln!(f, "{line}").and_then(|_| f.flush()).map_err(io)?;
                }
                let k = finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                progress(k, total);
                Ok(row)
            })
            .collect()
    });
    let mine: BTreeSet<Key> = spec.jobs().iter().map(Job::key).collect();
    let mut rows: Vec<Row> = existing
        .into_iter()
        .filter(|r| mine.contains(&r.key()))
        .collect();
    let already = rows.len();
    rows.extend(new_rows?);
    sort_rows(&mut rows);
    Ok(Swept {
        rows,
        already,
        other_grid,
        duplicates,
        set_aside: opened.set_aside,
    })
}

/// A float as its shortest round-trip decimal (Rust's `Display`: `4`, not `4.0`).
fn shortest<S: serde::Serializer>(x: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.collect_str(x)
}

/// [`shortest`], or an empty field for `None`.
fn shortest_opt<S: serde::Serializer>(
    x: &Option<f64>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    match x {
        Some(x) => s.collect_str(x),
        None => s.serialize_none(),
    }
}

/// `rows` as CSV lines (LF-terminated), with the header line first if `header`.
pub fn csv_text(rows: &[Row], header: bool) -> Result<String> {
    let fail = |e: &dyn std::fmt::Display| Error::output("(sweep CSV in memory)", e);
    let mut w = csv::WriterBuilder::new()
        .has_headers(header)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| fail(&e))?;
    }
    let bytes = w.into_inner().map_err(|e| fail(&e))?;
    String::from_utf8(bytes).map_err(|e| fail(&e))
}

/// The CSV header line (without its line end): the [`Row`] fields' names.
pub fn header() -> String {
    // csv writes the header with the first record: take it from any row.
    let any = Row {
        alpha: 0.0,
        beta: 0.0,
        seed: 0,
        n: 0,
        neighbours: 0,
        min_particles: 0,
        pressure_calibration: 0.0,
        pair_rule: PairRule::Union,
        merged_pressure: 0.0,
        capture_radius: LEGACY_CAPTURE_RADIUS,
        min_jeans_fraction: 0.0,
        time_steps: TimeSteps::Global,
        eta: LEGACY_ETA,
        t_end_tff: 0.0,
        object_count: 0,
        largest_share: 0.0,
        accreted_share: 0.0,
        object_particles: String::new(),
        steps: 0,
        energy_budget_residual: 0.0,
        binaries: None,
        multiplicity: None,
        binary_fraction: None,
    };
    csv_text(&[any], true)
        .ok()
        .and_then(|t| t.lines().next().map(str::to_string))
        .unwrap_or_default()
}

/// One CSV line, without its line end.
pub(crate) fn row_line(r: &Row) -> Result<String> {
    Ok(csv_text(std::slice::from_ref(r), false)?
        .trim_end_matches('\n')
        .to_string())
}

/// Sorts rows by key, so outputs do not depend on completion order.
pub fn sort_rows(rows: &mut [Row]) {
    rows.sort_by(|a, b| {
        a.pressure_calibration
            .total_cmp(&b.pressure_calibration)
            .then((a.pair_rule as u8).cmp(&(b.pair_rule as u8)))
            .then(a.merged_pressure.total_cmp(&b.merged_pressure))
            .then((a.time_steps as u8).cmp(&(b.time_steps as u8)))
            .then(a.eta.total_cmp(&b.eta))
            .then_with(|| {
                (a.alpha, a.beta, a.seed, a.n, a.neighbours, a.min_particles)
                    .partial_cmp(&(b.alpha, b.beta, b.seed, b.n, b.neighbours, b.min_particles))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
    });
}

/// Combines the rows of several sweep CSVs (shards); a row present twice is kept once.
pub fn merge(paths: &[std::path::PathBuf]) -> Result<Vec<Row>> {
    let mut seen = BTreeSet::new();
    let mut rows = Vec::new();
    for p in paths {
        if !p.exists() {
            return Err(Error::Io {
                path: p.clone(),
                error: std::io::Error::new(std::io::ErrorKind::NotFound, "no such shard output"),
            });
        }
        for r in read_rows(p)? {
            if seen.insert(r.key()) {
                rows.push(r);
            } else if let Some(first) = rows.iter().find(|x| x.key() == r.key()) {
                // The same run twice: the same result is a duplicate, another
                // result a conflict that no order of arguments should settle.
                if first.object_particles != r.object_particles
                    || first.steps != r.steps
                    || first.largest_share.to_bits() != r.largest_share.to_bits()
                {
                    return Err(Error::SweepCsv {
                        path: p.clone(),
                        message: format!(
                            "alpha = {}, beta = {}, seed {} is in the inputs twice with different results ({} steps, objects {} against {} steps, objects {}): remove one",
                            r.alpha, r.beta, r.seed, first.steps, first.object_particles, r.steps, r.object_particles
                        ),
                    });
                }
            }
        }
    }
    sort_rows(&mut rows);
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(alpha: f64, seed: u64) -> Row {
        Row {
            alpha,
            beta: 0.3,
            seed,
            n: 150,
            neighbours: 1,
            min_particles: 3,
            pressure_calibration: 0.6,
            pair_rule: PairRule::Union,
            merged_pressure: 1.0,
            capture_radius: LEGACY_CAPTURE_RADIUS,
            min_jeans_fraction: 0.0,
            time_steps: TimeSteps::Global,
            eta: LEGACY_ETA,
            t_end_tff: 4.0,
            object_count: 3,
            largest_share: 0.17333333333333298,
            accreted_share: 0.346666666666666,
            object_particles: "26;14;12".into(),
            steps: 12970,
            energy_budget_residual: -1.2e-7,
            binaries: Some(1),
            multiplicity: Some(3),
            binary_fraction: Some(2.0 / 3.0),
        }
    }

    #[test]
    fn the_columns_are_the_row_fields_and_floats_are_shortest_decimals() {
        assert_eq!(
            header(),
            "alpha,beta,seed,n,neighbours,min_particles,pressure_calibration,pair_rule,merged_pressure,capture_radius,min_jeans_fraction,time_steps,eta,t_end_tff,object_count,\
             largest_share,accreted_share,object_particles,steps,energy_budget_residual,\
             binaries,multiplicity,binary_fraction"
        );
        assert_eq!(
            row_line(&row(0.25, 1)).unwrap(),
            "0.25,0.3,1,150,1,3,0.6,union,1,0.005,0,global,0.05,4,3,0.17333333333333298,0.346666666666666,26;14;12,12970,-0.00000012,1,3,0.6666666666666666"
        );
    }

    #[test]
    fn rows_written_read_back_equal() {
        let dir = std::env::temp_dir().join(format!("larson-sweep-rt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rows.csv");
        let rows = vec![row(0.25, 1), row(0.1, 2)];
        std::fs::write(&path, csv_text(&rows, true).unwrap()).unwrap();
        assert_eq!(read_rows(&path).unwrap(), rows);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
