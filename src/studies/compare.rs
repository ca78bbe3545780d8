//! Two recordings side by side (`larson compare A B`): an original and its
//! branch, or two seeds. Aligned by simulated time: at each of A's recorded
//! steps, B's last recorded step at or before the same time. Per aligned
//! step, the object counts and largest shares and the rms difference of the
//! positions both hold (merged bodies matched by id; the gas, which the
//! recordings hold without ids, by order until the first event one has and
//! the other lacks, as until then both absorbed the same particles); the first
//! step where they differ beyond a tolerance; and the events each has that
//! the other lacks (a merger known by its two ids, an object formed by its id).

use serde::Serialize;

use crate::physics::events::Event;
use crate::record::{Recording, StepRecord};

/// One aligned step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aligned {
    /// Time, t_ff (A's).
    pub time_tff: f64,
    /// A's step and B's.
    pub steps: (u64, u64),
    /// Object counts.
    pub objects: (usize, usize),
    /// Largest shares.
    pub largest_share: (f64, f64),
    /// Rms position difference over the bodies both hold, R0 (`None` when
    /// they hold none in common).
    pub rms: Option<f64>,
}

/// Where and how two recordings differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The aligned steps, in time order.
    pub aligned: Vec<Aligned>,
    /// The first aligned step where the counts differ or the rms exceeds the
    /// tolerance.
    pub diverged: Option<Aligned>,
    /// The tolerance on the rms, R0.
    pub tolerance: f64,
    /// Events of A that B lacks.
    pub only_a: Vec<Event>,
    /// Events of B that A lacks.
    pub only_b: Vec<Event>,
    /// B's label (a branch's names its parent file and step).
    pub label_b: Option<String>,
}

fn key(e: &Event) -> (String, u32, u32) {
    match e {
        Event::Merge(m) => (
            "merge".into(),
            m.survivor.min(m.absorbed),
            m.survivor.max(m.absorbed),
        ),
        Event::Formed(f) => ("formed".into(), f.id, 0),
    }
}

fn rms(a: &StepRecord, b: &StepRecord, with_gas: bool) -> Option<f64> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for x in &a.bodies {
        if let Some(y) = b.bodies.iter().find(|y| y.id == x.id) {
            sum += (0..3)
                .map(|k| (x.position[k] - y.position[k]).powi(2))
                .sum::<f64>();
            n += 1;
        }
    }
    if with_gas && a.gas_positions.len() == b.gas_positions.len() {
        for (x, y) in a.gas_positions.iter().zip(&b.gas_positions) {
            sum += (0..3).map(|k| (x[k] - y[k]).powi(2)).sum::<f64>();
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// Compares `a` with `b` (module docs), the rms held to `tolerance` R0.
pub fn compare(a: &Recording, b: &Recording, tolerance: f64) -> Comparison {
    let b_start = b.steps.first().map_or(f64::INFINITY, |s| s.time_tff);
    let b_end = b.steps.last().map_or(f64::NEG_INFINITY, |s| s.time_tff);
    let a_end = a.steps.last().map_or(f64::NEG_INFINITY, |s| s.time_tff);
    // Events after B's first step (a branch starts from the state after its
    // checkpoint step's events, so those are shared) and within B's span.
    let span = |e: &Event| e.time_tff() > b_start + 1e-12 && e.time_tff() <= b_end + 1e-9;
    let keys_b: Vec<_> = b.events.iter().map(key).collect();
    let keys_a: Vec<_> = a.events.iter().filter(|e| span(e)).map(key).collect();
    let only_a: Vec<Event> = a
        .events
        .iter()
        .filter(|e| span(e) && !keys_b.contains(&key(e)))
        .cloned()
        .collect();
    let only_b: Vec<Event> = b
        .events
        .iter()
        .filter(|e| e.time_tff() <= a_end + 1e-9 && !keys_a.contains(&key(e)))
        .cloned()
        .collect();
    let first_mismatch = only_a
        .iter()
        .chain(&only_b)
        .map(|e| e.time_tff())
        .fold(f64::INFINITY, f64::min);
    let mut aligned = Vec::new();
    for sa in &a.steps {
        if sa.time_tff < b_start - 1e-9 || sa.time_tff > b_end + 1e-9 {
            continue;
        }
        let Some(sb) = b
            .steps
            .iter()
            .rev()
            .find(|s| s.time_tff <= sa.time_tff + 1e-12)
        else {
            continue;
        };
        let with_gas = sa.time_tff < first_mismatch && sb.time_tff < first_mismatch;
        aligned.push(Aligned {
            time_tff: sa.time_tff,
            steps: (sa.step, sb.step),
            objects: (sa.object_count, sb.object_count),
            largest_share: (sa.largest_share, sb.largest_share),
            rms: rms(sa, sb, with_gas),
        });
    }
    let diverged = aligned
        .iter()
        .find(|x| x.objects.0 != x.objects.1 || x.rms.is_some_and(|r| r > tolerance))
        .cloned();
    Comparison {
        aligned,
        diverged,
        tolerance,
        only_a,
        only_b,
        label_b: b.params.as_ref().map(|p| p.label.clone()),
    }
}
