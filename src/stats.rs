//! The statistics the sweeps report: the median (`biped bench`), and paired comparisons of
//! two variants run on the same seeds, as `biped ablate` reports them: the mean difference
//! and the relative difference of the means, each with a 95 % percentile bootstrap interval
//! (Efron & Tibshirani, *An Introduction to the Bootstrap*, 1993, ch. 13).
//!
//! Pairing: seed `i` of one variant is compared with seed `i` of the other, and the bootstrap
//! resamples seeds (pairs), never the two sides apart, so what a seed does to both variants
//! alike cancels. The resampling draws from a ChaCha8 stream with a fixed seed, so the same
//! table gives the same interval bytes.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Bootstrap resamples behind every interval.
pub const RESAMPLES: usize = 10_000;
/// The resampling stream's seed (any fixed number: intervals are then reproducible).
const BOOTSTRAP_SEED: u64 = 0x5EED_B007;

/// `a` against `b`, paired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedComparison {
    /// Pairs in which both values exist.
    pub pairs: usize,
    pub mean_a: f64,
    pub mean_b: f64,
    /// mean(a) - mean(b), and its 95 % interval.
    pub difference: f64,
    pub difference_interval: [f64; 2],
    /// (mean(a) - mean(b)) / |mean(b)|, and its 95 % interval; `None` when mean(b) is 0 (in
    /// the data, or in so many resamples that the interval would mean nothing).
    pub relative: Option<f64>,
    pub relative_interval: Option<[f64; 2]>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The median of `values` in any order: the middle value of an odd count, the mean of the two
/// middle values of an even count; NaN when there are none.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        // Halves first: the sum of two huge values must not overflow.
        _ => v[n / 2 - 1] / 2.0 + v[n / 2] / 2.0,
    }
}

/// The 2.5 % and 97.5 % points of sorted values (nearest rank).
fn interval(mut v: Vec<f64>) -> [f64; 2] {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    [at(0.025), at(0.975)]
}

/// Compare `a` with `b`, pair by pair; a pair with a `None` on either side is left out.
/// `None` when no pair has both values.
pub fn paired(a: &[Option<f64>], b: &[Option<f64>]) -> Option<PairedComparison> {
    let (xa, xb): (Vec<f64>, Vec<f64>) = a
        .iter()
        .zip(b)
        .filter_map(|(x, y)| Some(((*x)?, (*y)?)))
        .unzip();
    let n = xa.len();
    if n == 0 {
        return None;
    }
    let (ma, mb) = (mean(&xa), mean(&xb));
    let mut rng = ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    let mut differences = Vec::with_capacity(RESAMPLES);
    let mut relatives = Vec::with_capacity(RESAMPLES);
    for _ in 0..RESAMPLES {
        let (mut sa, mut sb) = (0.0, 0.0);
        for _ in 0..n {
            let i = rng.random_range(0..n);
            sa += xa[i];
            sb += xb[i];
        }
        let (ra, rb) = (sa / n as f64, sb / n as f64);
        differences.push(ra - rb);
        if rb != 0.0 {
            relatives.push((ra - rb) / rb.abs());
        }
    }
    // A relative interval only when mean(b) is not 0 in the data and hardly ever in resamples.
    let relative_ok = mb != 0.0 && relatives.len() >= RESAMPLES * 99 / 100;
    Some(PairedComparison {
        pairs: n,
        mean_a: ma,
        mean_b: mb,
        difference: ma - mb,
        difference_interval: interval(differences),
        relative: relative_ok.then(|| (ma - mb) / mb.abs()),
        relative_interval: relative_ok.then(|| interval(relatives)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn some(v: &[f64]) -> Vec<Option<f64>> {
        v.iter().map(|&x| Some(x)).collect()
    }

    #[test]
    fn the_median_of_an_even_count_is_the_mean_of_the_two_middle_values() {
        assert_eq!(median(&[0.140, 0.093]), (0.093 + 0.140) / 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
        assert_eq!(median(&[f64::MAX, f64::MAX]), f64::MAX);
    }

    #[test]
    fn a_constant_shift_has_a_point_interval() {
        let b = some(&[1.0, 2.0, 3.0, 4.0]);
        let a = some(&[1.5, 2.5, 3.5, 4.5]);
        let c = paired(&a, &b).unwrap();
        assert_eq!(c.pairs, 4);
        assert!((c.difference - 0.5).abs() < 1e-12);
        // Pairing cancels the seeds' spread: every resample's difference is 0.5.
        assert!((c.difference_interval[0] - 0.5).abs() < 1e-12);
        assert!((c.difference_interval[1] - 0.5).abs() < 1e-12);
        assert!((c.relative.unwrap() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn noise_gives_an_interval_around_the_difference_that_can_include_zero() {
        let b = some(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
        let a = some(&[1.3, 0.8, 1.1, 0.7, 1.2, 0.9]);
        let c = paired(&a, &b).unwrap();
        let [lo, hi] = c.difference_interval;
        assert!(lo < c.difference && c.difference < hi);
        assert!(lo < 0.0 && hi > 0.0, "no real difference: {lo}..{hi}");
        assert_eq!(c, paired(&a, &b).unwrap(), "reproducible");
    }

    #[test]
    fn missing_values_drop_their_pair_and_a_zero_baseline_has_no_relative() {
        let a = vec![Some(1.0), None, Some(3.0)];
        let b = vec![Some(0.0), Some(5.0), Some(0.0)];
        let c = paired(&a, &b).unwrap();
        assert_eq!(c.pairs, 2);
        assert_eq!(c.relative, None);
        assert!((c.difference - 2.0).abs() < 1e-12);
        assert!(paired(&[None], &[Some(1.0)]).is_none());
    }
}
