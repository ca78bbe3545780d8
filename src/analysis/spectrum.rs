//! The mass spectrum of objects, as the paper's section 5 compares it with
//! power laws: object masses in particles, in logarithmic bins of a factor
//! two (1, 2–3, 4–7, 8–15, 16–31, …), the mass (particles) per bin, and a
//! maximum-likelihood power-law exponent.
//!
//! The exponent x is the paper's: dN/d log m ∝ m^−x, so x = 1 puts the same
//! mass in every logarithmic bin and the mass per bin goes as m^(1−x). The
//! paper's x = 0.79 is log 3 / log 4 from its self-similar accretion
//! hierarchy (Mandelbrot's triangle construction, section 5), an
//! illustration and not a fit; x = 1 is that argument's limit of inefficient
//! accretion.
//!
//! **The fit** ([`fit_truncated`]). Object masses are whole particle counts
//! and cannot exceed the cloud, so the model is the discrete power law
//! truncated above: P(m) = m^−(1+x) / Z(x) for m_min ≤ m ≤ m_max, with
//! Z(x) = Σ_{k = m_min}^{m_max} k^−(1+x). Its log-likelihood is
//! ln L = −(1 + x) Σ ln m_i − n ln Z(x), and the maximum-likelihood x̂ solves
//! Σ ln m_i / n = ⟨ln k⟩_x̂, the model's mean of ln k (Clauset, Shalizi &
//! Newman 2009, eq. 3.5, with the sum cut at m_max); ⟨ln k⟩_x falls as x
//! rises, so the root is found by bisection. Unlike the untruncated law, x
//! may be zero or negative (mass rising towards the top of the range).
//! m_min is stated, not fitted; m_max is the cloud's particle count unless
//! stated.
//!
//! **Its error** comes from a bootstrap over runs ([`bootstrap_runs`]): the
//! objects of one run are not independent (they compete for one cloud's
//! gas), so whole runs are resampled with replacement and the fit repeated;
//! the standard deviation and the 16th–84th percentiles of x̂ are reported.
//!
//! **Its goodness of fit** ([`goodness_of_fit`]) is Clauset et al.'s §4.1:
//! the Kolmogorov–Smirnov distance D between the data's cumulative
//! distribution and the fitted model's (over the integers m_min … m_max),
//! and its p-value by parametric bootstrap: synthetic samples of the same
//! size drawn from the fitted model, each refitted and its own D measured;
//! p is the fraction with D at least the data's. p < 0.1 rejects the power
//! law (Clauset et al.'s threshold). The draws are independent objects: if
//! the objects of one run were correlated, the real spread of D would be
//! wider than these draws', and p would come out too small.
//!
//! **The untruncated estimate** ([`spectrum`]'s `untruncated_exponent`),
//! Clauset et al.'s eq. 3.7 in its continuous approximation,
//! 1 + x̂ = 1 + n / Σ ln(m_i / (m_min − ½)), is kept for comparison: with
//! masses bounded by the cloud it is biased high (it reads the missing tail
//! above m_max as a steep fall; a unit test shows it).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One logarithmic bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    /// Smallest particle count in the bin (a power of two).
    pub from: u32,
    /// Largest.
    pub to: u32,
    /// Objects in it.
    pub objects: usize,
    /// Their particles, summed: the bin's mass in particles.
    pub particles: u64,
}

/// A spectrum: its factor-two bins and the untruncated exponent (module
/// docs; the truncated fit is [`fit_truncated`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Bins from 1 particle up to the largest object's.
    pub bins: Vec<Bin>,
    /// Objects of at least `fit_from` particles.
    pub fitted: usize,
    /// The fits' smallest mass, particles.
    pub fit_from: u32,
    /// The untruncated estimate (Clauset et al. eq. 3.7), if at least two
    /// objects are fitted: biased high for masses bounded by the cloud.
    pub untruncated_exponent: Option<f64>,
}

/// The spectrum of these particle counts, the untruncated exponent fitted
/// from `fit_from` up.
pub fn spectrum(counts: &[u32], fit_from: u32) -> Spectrum {
    let largest = counts.iter().copied().max().unwrap_or(0);
    let mut bins = Vec::new();
    let mut from = 1u32;
    while from <= largest.max(1) {
        let to = from.saturating_mul(2) - 1;
        let inside: Vec<u32> = counts
            .iter()
            .copied()
            .filter(|&c| c >= from && c <= to)
            .collect();
        bins.push(Bin {
            from,
            to,
            objects: inside.len(),
            particles: inside.iter().map(|&c| c as u64).sum(),
        });
        if to == u32::MAX {
            break;
        }
        from = to + 1;
    }
    let fit_from = fit_from.max(1);
    let fitted: Vec<f64> = counts
        .iter()
        .filter(|&&c| c >= fit_from)
        .map(|&c| c as f64)
        .collect();
    let n = fitted.len();
    let sum: f64 = fitted
        .iter()
        .map(|m| (m / (fit_from as f64 - 0.5)).ln())
        .sum();
    let untruncated_exponent = (n >= 2 && sum > 0.0).then(|| n as f64 / sum);
    Spectrum {
        bins,
        fitted: n,
        fit_from,
        untruncated_exponent,
    }
}

/// The support m_min … m_max of a truncated discrete power law, with ln k
/// tabulated.
#[derive(Debug, Clone)]
struct Support {
    m_min: u32,
    ln_k: Vec<f64>,
}

impl Support {
    fn new(m_min: u32, m_max: u32) -> Support {
        Support {
            m_min,
            ln_k: (m_min..=m_max).map(|k| (k as f64).ln()).collect(),
        }
    }

    /// The model's probabilities at exponent x (dN/dm ∝ m^−(1+x)).
    fn probabilities(&self, x: f64) -> Vec<f64> {
        // Scaled by the largest weight (at m_min for x > −1, m_max below) so
        // no power over- or underflows.
        let a = 1.0 + x;
        let top = self.ln_k.iter().map(|l| -a * l).fold(f64::MIN, f64::max);
        let w: Vec<f64> = self.ln_k.iter().map(|l| (-a * l - top).exp()).collect();
        let z: f64 = w.iter().sum();
        w.into_iter().map(|v| v / z).collect()
    }

    /// The model's mean of ln k at exponent x.
    fn mean_ln(&self, x: f64) -> f64 {
        self.probabilities(x)
            .iter()
            .zip(&self.ln_k)
            .map(|(p, l)| p * l)
            .sum()
    }
}

/// Resamples of the bootstrap over runs and synthetic samples of the
/// goodness of fit that `larson spectrum` draws.
pub const SPECTRUM_RESAMPLES: usize = 1000;

/// Bounds of the exponent the bisection searches; a root beyond them is
/// reported as no fit.
pub const EXPONENT_RANGE: (f64, f64) = (-10.0, 20.0);

/// The maximum-likelihood exponent (module docs) of the counts in
/// `m_min..=m_max` (counts outside are left out), or `None` with fewer than
/// two such objects, all of them at m_min or all at m_max (the estimate
/// diverges), or a root outside [`EXPONENT_RANGE`].
pub fn fit_truncated(counts: &[u32], m_min: u32, m_max: u32) -> Option<f64> {
    if m_min == 0 || m_max <= m_min {
        return None;
    }
    let inside: Vec<u32> = counts
        .iter()
        .copied()
        .filter(|&c| (m_min..=m_max).contains(&c))
        .collect();
    fit_support(&Support::new(m_min, m_max), &inside)
}

fn fit_support(support: &Support, inside: &[u32]) -> Option<f64> {
    // (All of one interior mass has a finite estimate; all at m_min or all
    // at m_max has none, and the bracket below refuses it.)
    if inside.len() < 2 {
        return None;
    }
    let target = inside.iter().map(|&c| (c as f64).ln()).sum::<f64>() / inside.len() as f64;
    // ⟨ln k⟩_x − mean ln m falls with x: bisect for its zero.
    let (mut lo, mut hi) = EXPONENT_RANGE;
    if support.mean_ln(lo) < target || support.mean_ln(hi) > target {
        return None;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if support.mean_ln(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-10 {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The Kolmogorov–Smirnov distance between the counts (all inside the
/// support) and the model of exponent x on it.
fn ks_distance(support: &Support, inside: &[u32], x: f64) -> f64 {
    let p = support.probabilities(x);
    let mut hist = vec![0usize; p.len()];
    for &c in inside {
        hist[(c - support.m_min) as usize] += 1;
    }
    let n = inside.len() as f64;
    let (mut data, mut model, mut d) = (0.0, 0.0, 0.0f64);
    for (h, q) in hist.iter().zip(&p) {
        data += *h as f64 / n;
        model += q;
        d = d.max((data - model).abs());
    }
    d
}

/// A fit's goodness of fit (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoodnessOfFit {
    /// The data's Kolmogorov–Smirnov distance from the fitted model.
    pub ks_distance: f64,
    /// Fraction of synthetic samples from the fitted model whose own
    /// distance is at least the data's.
    pub p_value: f64,
    /// Synthetic samples drawn.
    pub samples: usize,
}

/// [`GoodnessOfFit`] of the counts in `m_min..=m_max` against their fit,
/// with `samples` synthetic samples drawn by a generator seeded with `seed`;
/// `None` without a fit.
pub fn goodness_of_fit(
    counts: &[u32],
    m_min: u32,
    m_max: u32,
    samples: usize,
    seed: u64,
) -> Option<GoodnessOfFit> {
    let support = Support::new(m_min, m_max);
    let inside: Vec<u32> = counts
        .iter()
        .copied()
        .filter(|&c| (m_min..=m_max).contains(&c))
        .collect();
    let x = fit_support(&support, &inside)?;
    let observed = ks_distance(&support, &inside, x);
    let cdf: Vec<f64> = support
        .probabilities(x)
        .iter()
        .scan(0.0, |acc, p| {
            *acc += p;
            Some(*acc)
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut at_least = 0usize;
    for _ in 0..samples {
        let draw: Vec<u32> = (0..inside.len())
            .map(|_| {
                let u: f64 = rng.random();
                let k = cdf.partition_point(|&c| c < u).min(cdf.len() - 1);
                support.m_min + k as u32
            })
            .collect();
        // A sample that cannot be fitted (all at one end of the range) is as
        // far from a power law as can be: it counts as at least the data's
        // distance.
        let far = match fit_support(&support, &draw) {
            Some(xs) => ks_distance(&support, &draw, xs) >= observed,
            None => true,
        };
        at_least += usize::from(far);
    }
    Some(GoodnessOfFit {
        ks_distance: observed,
        p_value: at_least as f64 / samples.max(1) as f64,
        samples,
    })
}

/// The spread of the truncated fit over runs resampled with replacement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunBootstrap {
    /// Standard deviation of x̂ over the resamples.
    pub sd: f64,
    /// Its 16th and 84th percentiles.
    pub interval: (f64, f64),
    /// Resamples that gave a fit.
    pub resamples: usize,
}

/// Fewest runs a bootstrap over runs is drawn from: with fewer, the
/// resamples are a handful of combinations and their spread means little.
pub const MIN_BOOTSTRAP_RUNS: usize = 5;

/// The bootstrap over runs (module docs): `resamples` draws of as many runs
/// as `runs` holds, with replacement (generator seed `seed`), each pooled
/// and fitted on `m_min..=m_max`. `None` with fewer than
/// [`MIN_BOOTSTRAP_RUNS`] runs or fewer than two resamples that fit.
pub fn bootstrap_runs(
    runs: &[Vec<u32>],
    m_min: u32,
    m_max: u32,
    resamples: usize,
    seed: u64,
) -> Option<RunBootstrap> {
    if runs.len() < MIN_BOOTSTRAP_RUNS || m_max <= m_min {
        return None;
    }
    let support = Support::new(m_min, m_max);
    let inside: Vec<Vec<u32>> = runs
        .iter()
        .map(|r| {
            r.iter()
                .copied()
                .filter(|&c| (m_min..=m_max).contains(&c))
                .collect()
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut xs: Vec<f64> = (0..resamples)
        .filter_map(|_| {
            let pooled: Vec<u32> = (0..inside.len())
                .flat_map(|_| inside[rng.random_range(0..inside.len())].iter().copied())
                .collect();
            fit_support(&support, &pooled)
        })
        .collect();
    if xs.len() < 2 {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let q = |p: f64| xs[((xs.len() - 1) as f64 * p).round() as usize];
    Some(RunBootstrap {
        sd,
        interval: (q(0.16), q(0.84)),
        resamples: xs.len(),
    })
}

/// The mass per bin a power law of exponent `x` puts in the bins from
/// `from` to `to` (inclusive, indices into the factor-two bins above 1),
/// scaled to the same total as `observed` (the paper's comparison).
pub fn power_law_masses(x: f64, first_bin: u32, observed: &[u64]) -> Vec<f64> {
    // Mass per bin ∝ ∫ m · m^−(1+x) dm over [2^k, 2^(k+1)): the paper's
    // expectation (its 56/65/75 for x = 0.79 and 65 each for x = 1).
    let weight = |k: u32| {
        let (a, b) = (2f64.powi(k as i32), 2f64.powi(k as i32 + 1));
        if (x - 1.0).abs() < 1e-12 {
            (b / a).ln()
        } else {
            (b.powf(1.0 - x) - a.powf(1.0 - x)) / (1.0 - x)
        }
    };
    let w: Vec<f64> = (0..observed.len() as u32)
        .map(|i| weight(first_bin + i))
        .collect();
    let total: f64 = observed.iter().map(|&o| o as f64).sum();
    let wsum: f64 = w.iter().sum();
    w.iter().map(|v| v / wsum * total).collect()
}

/// Section 5's bins of Fig. 6(a) + (b) combined: (from, to, particles).
pub const PAPER_FIG6_BINS: [(u32, u32, f64); 3] = [(4, 7, 49.0), (8, 15, 85.0), (16, 31, 62.0)];

/// The bins shown beside the paper's three: 32–63 and 64 up to the cloud's
/// `n` particles (the paper's runs put nothing there; ours do).
pub fn bins_beyond_paper(n: u32) -> Vec<(u32, u32)> {
    let mut v = Vec::new();
    if n >= 32 {
        v.push((32, 63.min(n)));
    }
    if n >= 64 {
        v.push((64, n));
    }
    v
}

/// The mass (particles) in bins `from..=to` of many runs, per two runs (the
/// paper pools two, Fig. 6(a) and (b)): the mean of two runs' sum, and the
/// spread a pair of runs has about it, √2 × the runs' standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairBin {
    /// Smallest particle count in the bin.
    pub from: u32,
    /// Largest.
    pub to: u32,
    /// Mean mass per two runs.
    pub mean: f64,
    /// Standard deviation of a pair of runs' mass in the bin.
    pub sd: f64,
}

/// [`PairBin`]s of `runs` (each run's particle counts) in the given bins.
pub fn per_two_runs(runs: &[Vec<u32>], bins: &[(u32, u32)]) -> Vec<PairBin> {
    bins.iter()
        .map(|&(from, to)| {
            let masses: Vec<f64> = runs
                .iter()
                .map(|r| {
                    r.iter()
                        .filter(|&&c| c >= from && c <= to)
                        .map(|&c| c as f64)
                        .sum()
                })
                .collect();
            let n = masses.len() as f64;
            // (+ 0.0: an empty sum is −0.0, which would print as "-0".)
            let mean = masses.iter().sum::<f64>() / n.max(1.0) + 0.0;
            let var = if masses.len() > 1 {
                masses.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0)
            } else {
                0.0
            };
            PairBin {
                from,
                to,
                mean: 2.0 * mean,
                sd: (2.0 * var).sqrt(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_two_runs_is_twice_the_mean_with_a_pairs_spread() {
        let runs = vec![vec![5, 20, 1], vec![6, 1], vec![4, 4, 16]];
        let b = per_two_runs(&runs, &[(4, 7), (16, 31)]);
        // Bin 4–7: 5, 6, 8 per run: mean 19/3, sd 1.528.
        assert!((b[0].mean - 2.0 * 19.0 / 3.0).abs() < 1e-12);
        let sd1 = ((4.0f64 / 3.0).powi(2) + (1.0f64 / 3.0).powi(2) + (5.0f64 / 3.0).powi(2)) / 2.0;
        assert!((b[0].sd - (2.0 * sd1).sqrt()).abs() < 1e-12);
        assert!((b[1].mean - 2.0 * 12.0).abs() < 1e-12);
        // A bin no run reaches is zero, not −0 (which prints as "-0").
        let empty = per_two_runs(&runs, &[(64, 150)]);
        assert!(empty[0].mean == 0.0 && empty[0].mean.is_sign_positive());
    }

    #[test]
    fn bins_double_and_hold_every_object_once() {
        let s = spectrum(&[1, 2, 3, 4, 7, 8, 15, 16, 31, 32], 4);
        let spans: Vec<(u32, u32)> = s.bins.iter().map(|b| (b.from, b.to)).collect();
        assert_eq!(spans, [(1, 1), (2, 3), (4, 7), (8, 15), (16, 31), (32, 63)]);
        assert_eq!(
            s.bins.iter().map(|b| b.objects).collect::<Vec<_>>(),
            [1, 2, 2, 2, 2, 1]
        );
        assert_eq!(s.bins[3].particles, 23);
        assert_eq!(s.fitted, 7);
        assert_eq!(bins_beyond_paper(150), [(32, 63), (64, 150)]);
        assert_eq!(bins_beyond_paper(40), [(32, 40)]);
    }

    /// `n` counts drawn from the discrete power law dN/dm ∝ m^−(1+x) on
    /// m_min..=m_max, by inverting its cumulative distribution (written
    /// here from the definition, not from the module's sampler).
    fn draw_truncated(x: f64, m_min: u32, m_max: u32, n: usize, seed: u64) -> Vec<u32> {
        let w: Vec<f64> = (m_min..=m_max)
            .map(|k| (k as f64).powf(-(1.0 + x)))
            .collect();
        let z: f64 = w.iter().sum();
        let mut cdf = Vec::new();
        let mut acc = 0.0;
        for v in &w {
            acc += v / z;
            cdf.push(acc);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let u: f64 = rng.random();
                m_min + cdf.iter().position(|&c| c >= u).unwrap_or(cdf.len() - 1) as u32
            })
            .collect()
    }

    #[test]
    fn the_truncated_fit_recovers_the_exponent_of_a_drawn_truncated_power_law() {
        // The cloud's bound: 4..=150 particles, as in the fig6 spectrum.
        for (x, seed) in [(0.4, 1), (0.6, 2), (0.79, 3), (1.0, 4)] {
            let counts = draw_truncated(x, 4, 150, 4_000, seed);
            let got = fit_truncated(&counts, 4, 150).unwrap();
            // The asymptotic error at n = 4 000 is about 0.02.
            assert!((got - x).abs() < 0.06, "x = {x}: fitted {got}");
        }
    }

    #[test]
    fn the_untruncated_estimator_is_biased_high_on_a_truncated_power_law() {
        // On the same kind of draw the continuous untruncated estimate
        // (Clauset eq. 3.7) reads the missing tail above m_max as a steeper
        // law: biased high by well over its own standard error.
        for (x, seed) in [(0.4, 5), (0.6, 6)] {
            let counts = draw_truncated(x, 4, 150, 4_000, seed);
            let untruncated = spectrum(&counts, 4).untruncated_exponent.unwrap();
            let truncated = fit_truncated(&counts, 4, 150).unwrap();
            let se = untruncated / (counts.len() as f64).sqrt();
            assert!(
                untruncated - x > 5.0 * se,
                "x = {x}: untruncated {untruncated}"
            );
            assert!((truncated - x).abs() < untruncated - x, "x = {x}");
        }
    }

    #[test]
    fn the_untruncated_estimate_recovers_an_untruncated_power_law() {
        // Counts drawn from dN/dm ∝ m^-(1+x) above 3.5 by inverting the CDF on
        // an even grid of quantiles (deterministic), rounded to whole particles.
        for x in [0.8, 1.0, 1.35] {
            let n = 20_000;
            let counts: Vec<u32> = (0..n)
                .map(|i| {
                    let u = (i as f64 + 0.5) / n as f64;
                    (3.5 * (1.0 - u).powf(-1.0 / x)).round().min(1e9) as u32
                })
                .collect();
            let got = spectrum(&counts, 4).untruncated_exponent.unwrap();
            assert!((got - x).abs() < 0.05, "x = {x}: fitted {got}");
        }
    }

    #[test]
    fn the_goodness_of_fit_accepts_a_power_law_and_rejects_a_two_mass_sample() {
        let law = draw_truncated(0.8, 4, 150, 300, 7);
        let g = goodness_of_fit(&law, 4, 150, 200, 1).unwrap();
        assert!(g.p_value > 0.1, "{g:?}");
        // Half the objects at 4 particles, half at 40: no power law.
        let lumpy: Vec<u32> = (0..300).map(|i| if i % 2 == 0 { 4 } else { 40 }).collect();
        let g = goodness_of_fit(&lumpy, 4, 150, 200, 1).unwrap();
        assert!(g.p_value < 0.01 && g.ks_distance > 0.2, "{g:?}");
    }

    #[test]
    fn the_bootstrap_over_runs_widens_with_runs_that_differ() {
        // Runs alike: each holds the same draw; runs apart: half steep, half
        // shallow. The second's x scatters far more from resample to resample.
        let one = draw_truncated(0.8, 4, 150, 40, 8);
        let alike: Vec<Vec<u32>> = (0..16).map(|_| one.clone()).collect();
        let apart: Vec<Vec<u32>> = (0..16)
            .map(|i| draw_truncated(if i % 2 == 0 { 0.2 } else { 1.6 }, 4, 150, 40, 20 + i))
            .collect();
        let a = bootstrap_runs(&alike, 4, 150, 200, 1).unwrap();
        let b = bootstrap_runs(&apart, 4, 150, 200, 1).unwrap();
        assert!(a.sd < 1e-9, "{a:?}");
        assert_eq!(
            bootstrap_runs(&apart[..MIN_BOOTSTRAP_RUNS - 1], 4, 150, 200, 1),
            None
        );
        assert!(b.sd > 0.05 && b.interval.0 < b.interval.1, "{b:?}");
    }

    #[test]
    fn a_fit_needs_two_masses_inside_its_range_not_all_at_one_end() {
        assert_eq!(fit_truncated(&[4, 4, 4], 4, 150), None);
        assert_eq!(fit_truncated(&[150, 150], 4, 150), None);
        // All of one interior mass: the law whose mean ln k is ln 5.
        assert!(fit_truncated(&[5, 5, 5], 4, 150).is_some_and(|x| x > 1.0));
        assert_eq!(fit_truncated(&[2, 3, 200], 4, 150), None);
        assert!(fit_truncated(&[4, 9], 4, 150).is_some());
        assert_eq!(fit_truncated(&[4, 9], 4, 4), None);
    }

    #[test]
    fn the_power_laws_give_the_papers_expected_masses_per_bin() {
        // Section 5: Fig. 6(a) + (b) hold 49, 85 and 62 particles' worth of
        // objects in the bins 4–7, 8–15 and 16–31; a power law with x = 0.79
        // predicts 56, 65 and 75, one with x = 1 predicts 65 in each.
        let observed = [49, 85, 62];
        for (x, paper) in [(0.79, [56.0, 65.0, 75.0]), (1.0, [65.0, 65.0, 65.0])] {
            let m = power_law_masses(x, 2, &observed);
            for (got, want) in m.iter().zip(paper) {
                assert!((got - want).abs() < 0.5, "x = {x}: {m:?}");
            }
        }
    }
}
