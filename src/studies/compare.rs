//! Two recordings side by side (`larson compare A B`): an original and its
//! branch, or two seeds. Aligned by simulated time: at each of A's recorded
//! steps, B's last recorded step at or before the same time. Per aligned
//! step, the object counts and largest shares and the rms difference of the
//! positions both hold (merged bodies matched by id; the gas, which the
//! recordings hold without ids, by order until the first event one has and
//! the other lacks, as until then both absorbed the same particles); the first
//! step where they differ beyond a tolerance; and the events each has that
//! the other lacks (a merger known by its two ids, an object formed by its id).
//!
//! Two chaotic runs always diverge in position within moments, so the
//! divergence says when, not whether, they differ. The question "physical or
//! numerical?" is answered by the outcome ([`verdict`]): the final objects
//! of the two matched one to one, by the original particles they hold (each
//! merger's survivor keeps its id, so the event log says which particles
//! every body holds) when the runs share their start, else by mass rank; and
//! a verdict, "the same" when every object has a match holding at least half
//! of its particles (`overlap`), matched particle counts are within ±20 %
//! of A's (`mass_tolerance`), and the bound pairs are the same.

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
    /// The outcome at the last aligned step: the same objects and bound
    /// pairs, or what differs ([`verdict`]).
    pub verdict: Option<Verdict>,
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

/// Compares `a` with `b` (module docs), the rms held to `tolerance` R0,
/// the outcome judged by [`default_criteria`].
pub fn compare(a: &Recording, b: &Recording, tolerance: f64) -> Comparison {
    compare_with(a, b, tolerance, default_criteria(a))
}

/// [`compare`] with the outcome judged by `criteria`.
pub fn compare_with(
    a: &Recording,
    b: &Recording,
    tolerance: f64,
    criteria: Criteria,
) -> Comparison {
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
    let mut c = Comparison {
        aligned,
        diverged,
        tolerance,
        only_a,
        only_b,
        label_b: b.params.as_ref().map(|p| p.label.clone()),
        verdict: None,
    };
    c.verdict = verdict(a, b, &c, criteria);
    c
}

/// What counts as the same outcome ([`verdict`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criteria {
    /// Objects are bodies of at least this many particles (A's counting rule).
    pub min_particles: u32,
    /// Two objects are one when they share at least this fraction of the
    /// larger one's particles.
    pub overlap: f64,
    /// Matched objects' particle counts may differ by at most this fraction
    /// of A's.
    pub mass_tolerance: f64,
}

/// Criteria with A's counting rule, an overlap of 1/2 and masses within 20 %.
pub fn default_criteria(a: &Recording) -> Criteria {
    Criteria {
        min_particles: a
            .params
            .as_ref()
            .map_or(2, |p| p.params.object_min_particles()),
        overlap: 0.5,
        mass_tolerance: 0.2,
    }
}

/// One object of A at the end and its match in B.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectMatch {
    /// A's object: id and particles (`None` for an object of B alone).
    pub a: Option<(u32, u32)>,
    /// B's object matched to it, likewise.
    pub b: Option<(u32, u32)>,
    /// The particles both hold over the larger's count (1 for one set;
    /// `None` when matched by mass rank).
    pub overlap: Option<f64>,
}

/// The outcome: the final objects matched, their bound pairs, and whether
/// the two runs end the same by the [`Criteria`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// A's and B's aligned final steps.
    pub steps: (u64, u64),
    /// Simulated time of A's, t_ff.
    pub time_tff: f64,
    /// "shared particles" (the runs share their start: a branch, or a run
    /// and its rerun) or "mass rank" (they do not: other seeds).
    pub matched_by: String,
    /// The objects, A's largest first, then B's unmatched.
    pub objects: Vec<ObjectMatch>,
    /// Bound pairs of objects (level-1 systems) at the end, as A's ids.
    pub pairs_a: Vec<[u32; 2]>,
    /// B's, B's ids mapped to their matches in A (unmatched ones keep theirs).
    pub pairs_b: Vec<[u32; 2]>,
    /// The criteria applied.
    pub criteria: Criteria,
    /// True when every criterion holds.
    pub same: bool,
    /// Each criterion that fails, said in full.
    pub reasons: Vec<String>,
}

/// Which original particles (by the id each started as) a body holds, from
/// a start whose merged bodies are taken as units of their particle count.
struct Membership {
    /// Body id → the unit ids it holds.
    holds: std::collections::HashMap<u32, Vec<u32>>,
    /// Unit id → its particles (1 unless a merged body at the start).
    weight: std::collections::HashMap<u32, u32>,
}

impl Membership {
    fn starting(at: &StepRecord) -> Self {
        Membership {
            holds: Default::default(),
            weight: at.bodies.iter().map(|b| (b.id, b.particles)).collect(),
        }
    }
    fn apply<'e>(&mut self, events: impl Iterator<Item = &'e Event>) {
        for e in events {
            if let Event::Merge(m) = e {
                let absorbed = self.holds.remove(&m.absorbed).unwrap_or(vec![m.absorbed]);
                self.holds
                    .entry(m.survivor)
                    .or_insert_with(|| vec![m.survivor])
                    .extend(absorbed);
            }
        }
    }
    fn units(&self, id: u32) -> Vec<u32> {
        self.holds.get(&id).cloned().unwrap_or(vec![id])
    }
    fn weight(&self, units: &[u32]) -> u64 {
        units
            .iter()
            .map(|u| u64::from(*self.weight.get(u).unwrap_or(&1)))
            .sum()
    }
}

/// The bound pairs of objects of a step, ids sorted, the list sorted.
fn pairs(step: &StepRecord, map: &dyn Fn(u32) -> u32) -> Vec<[u32; 2]> {
    let mut p: Vec<[u32; 2]> = step
        .systems
        .iter()
        .filter(|s| s.level == 1 && s.members.len() == 2)
        .map(|s| {
            let (x, y) = (map(s.members[0]), map(s.members[1]));
            [x.min(y), x.max(y)]
        })
        .collect();
    p.sort_unstable();
    p
}

/// The verdict on two recordings at their last aligned step (`c`'s), by
/// `criteria`: the final objects matched one to one (by the particles they
/// share when the runs share their start, else by mass rank), each pair's
/// particle counts within the tolerance, and the same bound pairs.
pub fn verdict(
    a: &Recording,
    b: &Recording,
    c: &Comparison,
    criteria: Criteria,
) -> Option<Verdict> {
    let last = c.aligned.last()?;
    let sa = a.steps.iter().find(|s| s.step == last.steps.0)?;
    let sb = b.steps.iter().find(|s| s.step == last.steps.1)?;
    let objects_of = |s: &StepRecord| {
        let mut o: Vec<(u32, u32)> = s
            .bodies
            .iter()
            .filter(|x| x.particles >= criteria.min_particles)
            .map(|x| (x.id, x.particles))
            .collect();
        o.sort_by(|x, y| y.1.cmp(&x.1).then(x.0.cmp(&y.0)));
        o
    };
    let (oa, ob) = (objects_of(sa), objects_of(sb));
    // A shared start: B's first aligned step holds A's bodies where A has them.
    let first = c.aligned.first()?;
    let shared_start =
        first.rms.is_some_and(|r| r <= c.tolerance) && first.objects.0 == first.objects.1;
    let mut objects = Vec::new();
    let mut taken = vec![false; ob.len()];
    let matched_by;
    if shared_start {
        matched_by = "shared particles";
        let a0 = a.steps.first()?;
        let b0 = b.steps.first()?.time_tff;
        let mut ma = Membership::starting(a0);
        ma.apply(
            a.events
                .iter()
                .filter(|e| e.step() > a0.step && e.time_tff() <= sa.time_tff + 1e-12),
        );
        let mut mb = Membership::starting(a0);
        mb.apply(
            a.events
                .iter()
                .filter(|e| e.step() > a0.step && e.time_tff() <= b0 + 1e-12),
        );
        mb.apply(
            b.events
                .iter()
                .filter(|e| e.time_tff() > b0 + 1e-12 && e.time_tff() <= sb.time_tff + 1e-12),
        );
        // Every (A, B) pair's overlap, best first; matched greedily.
        let mut candidates = Vec::new();
        for (i, &(ia, pa)) in oa.iter().enumerate() {
            let ua = ma.units(ia);
            for (j, &(ib, pb)) in ob.iter().enumerate() {
                let ub = mb.units(ib);
                let shared: Vec<u32> = ua.iter().copied().filter(|u| ub.contains(u)).collect();
                let overlap = ma.weight(&shared) as f64 / f64::from(pa.max(pb));
                candidates.push((overlap, i, j));
            }
        }
        candidates.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut pick: Vec<Option<(usize, f64)>> = vec![None; oa.len()];
        for (overlap, i, j) in candidates {
            if overlap >= criteria.overlap && pick[i].is_none() && !taken[j] {
                pick[i] = Some((j, overlap));
                taken[j] = true;
            }
        }
        for (i, &x) in oa.iter().enumerate() {
            objects.push(ObjectMatch {
                a: Some(x),
                b: pick[i].map(|(j, _)| ob[j]),
                overlap: pick[i].map(|(_, o)| o),
            });
        }
    } else {
        matched_by = "mass rank";
        for (i, &x) in oa.iter().enumerate() {
            if i < ob.len() {
                taken[i] = true;
            }
            objects.push(ObjectMatch {
                a: Some(x),
                b: ob.get(i).copied(),
                overlap: None,
            });
        }
    }
    for (j, &y) in ob.iter().enumerate() {
        if !taken[j] {
            objects.push(ObjectMatch {
                a: None,
                b: Some(y),
                overlap: None,
            });
        }
    }
    let to_a = |id: u32| {
        objects
            .iter()
            .find(|m| m.b.is_some_and(|b| b.0 == id))
            .and_then(|m| m.a.map(|a| a.0))
            .unwrap_or(id)
    };
    let pairs_a = pairs(sa, &|id| id);
    let pairs_b = pairs(sb, &to_a);
    let mut reasons = Vec::new();
    for m in &objects {
        match (m.a, m.b) {
            (Some((ia, pa)), Some((ib, pb))) => {
                let diff = (f64::from(pb) - f64::from(pa)) / f64::from(pa);
                if diff.abs() > criteria.mass_tolerance {
                    reasons.push(format!(
                        "object {ia} of A holds {pa} particles and its match {ib} in B {pb} ({:+.0} %, beyond ±{:.0} %)",
                        100.0 * diff,
                        100.0 * criteria.mass_tolerance
                    ));
                }
            }
            (Some((ia, pa)), None) => reasons.push(format!(
                "object {ia} of A ({pa} particles) has no match in B"
            )),
            (None, Some((ib, pb))) => reasons.push(format!(
                "object {ib} of B ({pb} particles) has no match in A"
            )),
            (None, None) => {}
        }
    }
    if pairs_a != pairs_b {
        reasons.push(format!(
            "the bound pairs differ: A {pairs_a:?}, B {pairs_b:?} (B's objects named by their matches in A)"
        ));
    }
    Some(Verdict {
        steps: (sa.step, sb.step),
        time_tff: sa.time_tff,
        matched_by: matched_by.to_string(),
        objects,
        pairs_a,
        pairs_b,
        criteria,
        same: reasons.is_empty(),
        reasons,
    })
}
