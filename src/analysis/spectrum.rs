//! The mass spectrum of objects, as the paper's section 5 compares it with
//! power laws: object masses in particles, in logarithmic bins of a factor
//! two (1, 2–3, 4–7, 8–15, 16–31, …), the mass (particles) per bin, and a
//! maximum-likelihood power-law exponent.
//!
//! The exponent x is the paper's: dN/d log m ∝ m^−x, so x = 1 puts the same
//! mass in every logarithmic bin and the mass per bin goes as m^(1−x). For
//! counts m ≥ m_min of a discrete power law dN/dm ∝ m^−(1+x), the maximum-
//! likelihood estimate in its continuous approximation (Clauset, Shalizi &
//! Newman 2009, eq. 3.7) is
//!
//!   1 + x̂ = 1 + n / Σ ln(m_i / (m_min − ½)),   σ(x̂) = x̂ / √n.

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

/// A spectrum and its fitted exponent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Bins from 1 particle up to the largest object's.
    pub bins: Vec<Bin>,
    /// Objects the fit used (m ≥ `fit_from`).
    pub fitted: usize,
    /// The fit's smallest mass, particles.
    pub fit_from: u32,
    /// x̂, if at least two objects are fitted.
    pub exponent: Option<f64>,
    /// Its standard error x̂ / √n.
    pub exponent_error: Option<f64>,
}

/// The spectrum of these particle counts, the exponent fitted from `fit_from` up.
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
    let (exponent, exponent_error) = if n >= 2 && sum > 0.0 {
        let x = n as f64 / sum;
        (Some(x), Some(x / (n as f64).sqrt()))
    } else {
        (None, None)
    };
    Spectrum {
        bins,
        fitted: n,
        fit_from,
        exponent,
        exponent_error,
    }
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
            let mean = masses.iter().sum::<f64>() / n.max(1.0);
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
    }

    #[test]
    fn the_estimate_recovers_the_exponent_of_a_drawn_power_law() {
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
            let s = spectrum(&counts, 4);
            let (got, err) = (s.exponent.unwrap(), s.exponent_error.unwrap());
            assert!((got - x).abs() < 0.05, "x = {x}: fitted {got} ± {err}");
            assert!((err - got / (n as f64).sqrt()).abs() < 1e-12);
        }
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
