//! The default cadence of `larson run`: how often a recording of N bodies
//! can record a step, and how often it can write a checkpoint, and stay
//! within a size budget.
//!
//! A recorded step costs about N × B bytes, B the measured bytes per body per
//! recorded step of the format ([`bytes_per_body_step`]). The steps may take
//! 1 − [`CHECKPOINT_SHARE`] of a budget of [`BUDGET_BYTES`]: it holds
//! S = ⌊(1 − share) × budget / (N × B)⌋ recorded steps. A run over T t_ff
//! recorded at a cadence of Δ t_ff records at most T / Δ + 2 steps (the
//! cadence times, the first and the last), so Δ = T / (S − 2), rounded up to
//! one significant digit. When S reaches [`EVERY_STEP_PER_TFF`] × T the
//! budget holds more steps than a run takes: every step is recorded, and
//! every checkpoint written. Steps with an event (and their window) are
//! recorded whatever the cadence, on top of the prediction.
//!
//! The checkpoints of a cadenced recording take the rest: C = ⌊share ×
//! budget / (N × B_c)⌋ of [`bytes_per_body_checkpoint`] bytes a body. An event
//! writes two (the state before it and after it), so the checkpoints are
//! written at most once every Δ_c = T / ⌊(C − 2) / 2⌋ t_ff, rounded up: at
//! most C with the first and the last.

use super::Format;

/// The size a default cadence keeps a recording within unless told another
/// (`larson run --budget-mb`), bytes: 1 GB (decimal).
pub const BUDGET_BYTES: f64 = 1e9;

/// The recorded steps per t_ff from which the default records every step:
/// at least this many fit the budget. More than twice what a run takes
/// (fig2: 16 447 steps over 4 t_ff, 4 100 a t_ff; N = 1 500: 25 838, 6 500
/// a t_ff), so an every-step recording chosen so is within the budget too.
pub const EVERY_STEP_PER_TFF: f64 = 10_000.0;

/// Bytes per body per recorded step of a format, all content, checkpoints
/// aside: N = 15 000 recorded every 0.01 t_ff to 0.3 t_ff with
/// `--checkpoint-every 0`, 32 steps, measured 103.5 (`.rrd`) and 95.9
/// (`.mcap`), rounded up (docs/recordings.md, "Sizes and cost").
pub fn bytes_per_body_step(format: Format) -> f64 {
    match format {
        Format::Rrd => 104.0,
        Format::Mcap => 96.0,
    }
}

/// The share of the budget a cadenced recording's checkpoints may take.
pub const CHECKPOINT_SHARE: f64 = 0.1;

/// Bytes per body of one checkpoint of a format (the run's full state as
/// JSON, compressed by the format's writer): N = 15 000 at its first steps,
/// measured 4.6 MB in the `.rrd` and 2.3 MB in the `.mcap`, 306 and 155
/// bytes a body (docs/recordings.md, "Sizes and cost").
pub fn bytes_per_body_checkpoint(format: Format) -> f64 {
    match format {
        Format::Rrd => 306.0,
        Format::Mcap => 155.0,
    }
}

/// What the default cadence chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultCadence {
    /// The cadence, t_ff; `None`: every step.
    pub log_dt_tff: Option<f64>,
    /// The least time between two checkpoints, t_ff (an event's pair counts
    /// as one); `None`: every checkpoint (at every event, every
    /// `--checkpoint-every` steps).
    pub checkpoint_dt_tff: Option<f64>,
    /// The bytes the cadence's steps and checkpoints come to (event steps
    /// excluded); for every step, the most its steps may come to (at
    /// [`EVERY_STEP_PER_TFF`]).
    pub predicted_bytes: f64,
}

/// The cadence for `bodies` bodies over `span_tff` t_ff at `bytes_per_body`
/// bytes per body per recorded step and `checkpoint_bytes_per_body` per
/// checkpoint: every step when `budget_bytes` holds [`EVERY_STEP_PER_TFF`]
/// steps a t_ff, otherwise the finest cadence whose steps stay within
/// 1 − [`CHECKPOINT_SHARE`] of it and the finest spacing of checkpoints that
/// stays within the rest (the module's formulas). A span that is not a
/// positive time records every step.
pub fn default_cadence(
    bodies: usize,
    span_tff: f64,
    bytes_per_body: f64,
    checkpoint_bytes_per_body: f64,
    budget_bytes: f64,
) -> DefaultCadence {
    let step_bytes = bodies as f64 * bytes_per_body;
    if !(span_tff > 0.0 && span_tff.is_finite())
        || (budget_bytes / step_bytes).floor() >= EVERY_STEP_PER_TFF * span_tff
    {
        return DefaultCadence {
            log_dt_tff: None,
            checkpoint_dt_tff: None,
            predicted_bytes: EVERY_STEP_PER_TFF * span_tff.max(0.0) * step_bytes,
        };
    }
    let fits = ((1.0 - CHECKPOINT_SHARE) * budget_bytes / step_bytes).floor();
    // Fewer than three steps fit: the first and the last (and the events).
    let dt = if fits > 2.0 {
        round_up(span_tff / (fits - 2.0))
    } else {
        span_tff
    };
    let steps = ((span_tff / dt).floor() + 2.0) * step_bytes;
    // No checkpoints (`--checkpoint-every 0`): none to space.
    if checkpoint_bytes_per_body <= 0.0 {
        return DefaultCadence {
            log_dt_tff: Some(dt),
            checkpoint_dt_tff: None,
            predicted_bytes: steps,
        };
    }
    let checkpoint_bytes = bodies as f64 * checkpoint_bytes_per_body;
    let pairs = ((CHECKPOINT_SHARE * budget_bytes / checkpoint_bytes).floor() - 2.0) / 2.0;
    let checkpoint_dt = if pairs >= 1.0 {
        round_up(span_tff / pairs.floor())
    } else {
        span_tff
    };
    let checkpoints = 2.0 * (span_tff / checkpoint_dt).floor() + 2.0;
    DefaultCadence {
        log_dt_tff: Some(dt),
        checkpoint_dt_tff: Some(checkpoint_dt),
        predicted_bytes: steps + checkpoints * checkpoint_bytes,
    }
}

/// `x` > 0 rounded up to one significant digit (0.00662 → 0.007), the
/// nearest f64 to that decimal (so it prints as 0.007).
fn round_up(x: f64) -> f64 {
    let exponent = x.log10().floor() as i32;
    let unit = 10f64.powi(exponent.abs());
    let scaled = if exponent < 0 { x * unit } else { x / unit };
    // 1e-12: a value that is already round stays as it is.
    let digit = (scaled * (1.0 - 1e-12)).ceil();
    if exponent < 0 {
        digit / unit
    } else {
        digit * unit
    }
}

impl DefaultCadence {
    /// The line `larson run` prints about it (`bodies`: N).
    pub fn describe(&self, bodies: usize) -> String {
        let n = grouped(bodies);
        let size = human_size(self.predicted_bytes);
        match self.log_dt_tff {
            None => format!(
                "recording every step (N = {n}: at most about {size}; --log-dt T_FF or --log-every K for fewer)"
            ),
            Some(dt) => {
                let checkpoints = match self.checkpoint_dt_tff {
                    Some(c) => format!(", checkpoints to branch from {c} t_ff apart at least"),
                    None => String::new(),
                };
                format!(
                    "recording every {dt} t_ff (N = {n}: about {size}, and every event step{checkpoints}; --log-every 1 for every step and checkpoint)"
                )
            }
        }
    }
}

/// A count with a space between thousands, as the docs write it (15 000).
fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// Bytes for people, decimal: GB to two places from 0.1 GB, MB below.
fn human_size(bytes: f64) -> String {
    if bytes >= 1e8 {
        format!("{:.2} GB", bytes / 1e9)
    } else {
        format!("{:.0} MB", (bytes / 1e6).max(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_n_is_recorded_at_every_step() {
        // N = 150, 4 t_ff, 110 B: 1e9 / 16 500 = 60 606 steps fit, more than
        // 10 000 × 4 = 40 000; every checkpoint too.
        let c = default_cadence(150, 4.0, 110.0, 300.0, BUDGET_BYTES);
        assert_eq!(c.log_dt_tff, None);
        assert_eq!(c.checkpoint_dt_tff, None);
        assert!((c.predicted_bytes - 40_000.0 * 16_500.0).abs() < 1.0);
        assert!(c.predicted_bytes <= BUDGET_BYTES);
    }

    #[test]
    fn n_15000_is_recorded_every_0_008_tff_and_checkpointed_every_0_4_within_the_budget() {
        // Steps: 0.9e9 / (15 000 × 110) = 545.45: 545 fit; 4 / 543 = 0.00737
        // rounds up to 0.008; ⌊4 / 0.008⌋ + 2 = 502 steps, 828.3 MB.
        // Checkpoints: 1e8 / (15 000 × 300) = 22.2: 22 fit, (22 − 2) / 2 = 10
        // pairs, 4 / 10 = 0.4 t_ff; 2 × ⌊4 / 0.4⌋ + 2 = 22 of 4.5 MB, 99 MB.
        let c = default_cadence(15_000, 4.0, 110.0, 300.0, BUDGET_BYTES);
        let dt = c.log_dt_tff.unwrap();
        assert!((dt - 0.008).abs() < 1e-15, "{dt}");
        let cdt = c.checkpoint_dt_tff.unwrap();
        assert!((cdt - 0.4).abs() < 1e-15, "{cdt}");
        assert!((c.predicted_bytes - (502.0 * 1.65e6 + 22.0 * 4.5e6)).abs() < 1.0);
        assert!(c.predicted_bytes <= BUDGET_BYTES);
    }

    #[test]
    fn at_the_measured_sizes_150_bodies_take_every_step_and_15000_a_cadence_within_1_gb() {
        for format in [Format::Rrd, Format::Mcap] {
            let (b, bc) = (
                bytes_per_body_step(format),
                bytes_per_body_checkpoint(format),
            );
            assert_eq!(
                default_cadence(150, 4.0, b, bc, BUDGET_BYTES).log_dt_tff,
                None
            );
            let c = default_cadence(15_000, 4.0, b, bc, BUDGET_BYTES);
            assert!(c.log_dt_tff.is_some_and(|dt| dt > 1e-3), "{c:?}");
            assert!(c.checkpoint_dt_tff.is_some_and(|dt| dt <= 0.5), "{c:?}");
            assert!(c.predicted_bytes <= BUDGET_BYTES, "{c:?}");
        }
    }

    #[test]
    fn n_1500_is_recorded_at_a_cadence_and_a_shorter_span_more_finely() {
        // 0.9e9 / 165 000 = 5 454 fit, fewer than 40 000: 4 / 5 452 = 7.3e-4
        // → 8e-4. Checkpoints: 1e8 / 450 000 = 222, 110 pairs: 4 / 110 =
        // 0.036 → 0.04.
        let c = default_cadence(1_500, 4.0, 110.0, 300.0, BUDGET_BYTES);
        assert!((c.log_dt_tff.unwrap() - 8e-4).abs() < 1e-15);
        assert!((c.checkpoint_dt_tff.unwrap() - 0.04).abs() < 1e-15);
        // N = 15 000 over 0.3 t_ff: 0.3 / 543 = 5.5e-4 → 6e-4; 0.3 / 10 = 0.03.
        let c = default_cadence(15_000, 0.3, 110.0, 300.0, BUDGET_BYTES);
        assert!((c.log_dt_tff.unwrap() - 6e-4).abs() < 1e-15);
        assert!((c.checkpoint_dt_tff.unwrap() - 0.03).abs() < 1e-15);
        assert!(c.predicted_bytes <= BUDGET_BYTES);
    }

    #[test]
    fn without_checkpoints_the_steps_alone_are_predicted() {
        // As above, `--checkpoint-every 0`: no checkpoint spacing, 502 steps.
        let c = default_cadence(15_000, 4.0, 110.0, 0.0, BUDGET_BYTES);
        assert_eq!(c.checkpoint_dt_tff, None);
        assert!((c.predicted_bytes - 502.0 * 1.65e6).abs() < 1.0);
    }

    #[test]
    fn a_body_count_the_budget_cannot_hold_records_the_first_and_the_last() {
        // Neither a third step nor a checkpoint pair fits: the first and the
        // last of each.
        let c = default_cadence(10_000_000, 4.0, 110.0, 300.0, BUDGET_BYTES);
        assert_eq!(c.log_dt_tff, Some(4.0));
        assert_eq!(c.checkpoint_dt_tff, Some(4.0));
        assert_eq!(c.predicted_bytes, 3.0 * 1.1e9 + 4.0 * 3e9);
        assert_eq!(
            default_cadence(150, 0.0, 110.0, 300.0, BUDGET_BYTES).log_dt_tff,
            None
        );
    }

    #[test]
    fn round_values_stay_and_others_round_up() {
        assert_eq!(round_up(0.007), 0.007);
        assert_eq!(round_up(0.00662), 0.007);
        assert_eq!(round_up(0.0201), 0.03);
        assert_eq!(round_up(3.0), 3.0);
        assert_eq!(round_up(0.01), 0.01);
        assert_eq!(round_up(41.0), 50.0);
        assert_eq!(round_up(0.00662).to_string(), "0.007");
        assert_eq!(round_up(4.97e-4).to_string(), "0.0005");
    }

    #[test]
    fn the_line_names_the_cadence_the_size_and_the_way_back_to_every_step() {
        let c = DefaultCadence {
            log_dt_tff: Some(0.007),
            checkpoint_dt_tff: Some(0.5),
            predicted_bytes: 0.953e9,
        };
        assert_eq!(
            c.describe(15_000),
            "recording every 0.007 t_ff (N = 15 000: about 0.95 GB, and every event step, checkpoints to branch from 0.5 t_ff apart at least; --log-every 1 for every step and checkpoint)"
        );
        assert_eq!(human_size(2.4e7), "24 MB");
        assert_eq!(grouped(150), "150");
        assert_eq!(grouped(1_500_000), "1 500 000");
    }
}
