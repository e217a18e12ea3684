//! The Gaussian random unit of the actor (section 3.3, Figures 8–9): the action is
//! `y ~ N(μ, σ)` independently in every output dimension, with `μ` the controllers'
//! average output and `σ` from an exploration rule (SSR eq. 15 times `k`, or SRV eq. 8).
//!
//! The random stream is a [`ChaCha8Rng`] seeded explicitly, so a run is reproducible on
//! any platform, and it serialises (seed, stream and word position, via `rand_chacha`'s
//! `serde` feature) so a checkpoint resumes the very same stream.
//!
//! One standard normal number is drawn per dimension on every call, even when `σ = 0`, so
//! the stream position does not depend on σ and two runs that differ only in σ see the
//! same noise; with `σ = 0` the output is exactly `μ`.

use crate::error::{check_finite, check_finite_scalar, check_len, LearnError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Seeded Gaussian action generator.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GaussianUnit {
    rng: ChaCha8Rng,
}

impl GaussianUnit {
    /// A unit whose stream is determined by `seed`.
    pub fn new(seed: u64) -> Self {
        GaussianUnit {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Draw `y[i] ~ N(mu[i], sigma)` for every dimension. `sigma` is a standard
    /// deviation ≥ 0; `sigma = 0` gives `y == mu` exactly. Errors (and draws nothing) on
    /// mismatched lengths, non-finite `mu` or a negative or non-finite `sigma`.
    pub fn sample(&mut self, mu: &[f64], sigma: f64, y: &mut [f64]) -> Result<(), LearnError> {
        check_len("y", y.len(), mu.len())?;
        check_finite("mu", mu)?;
        check_finite_scalar("sigma", sigma)?;
        if sigma < 0.0 {
            return Err(LearnError::invalid(
                "sigma",
                format!("must not be negative, got {sigma}"),
            ));
        }
        for (yi, &m) in y.iter_mut().zip(mu) {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            *yi = if sigma == 0.0 { m } else { m + sigma * n };
        }
        Ok(())
    }

    /// One-dimensional [`GaussianUnit::sample`].
    pub fn sample_one(&mut self, mu: f64, sigma: f64) -> Result<f64, LearnError> {
        let mut y = [0.0];
        self.sample(&[mu], sigma, &mut y)?;
        Ok(y[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_sigma_gives_mu_exactly() {
        let mut g = GaussianUnit::new(1);
        let mu = [0.1, -3.7, 1e-300, -0.0];
        let mut y = [9.0; 4];
        g.sample(&mu, 0.0, &mut y).unwrap();
        for (a, b) in y.iter().zip(&mu) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn same_seed_same_stream_and_statistics() {
        let mut a = GaussianUnit::new(42);
        let mut b = GaussianUnit::new(42);
        let mut c = GaussianUnit::new(43);
        let n = 20_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        let mut differs = false;
        for _ in 0..n {
            let ya = a.sample_one(2.0, 0.5).unwrap();
            assert_eq!(ya.to_bits(), b.sample_one(2.0, 0.5).unwrap().to_bits());
            differs |= ya != c.sample_one(2.0, 0.5).unwrap();
            sum += ya;
            sum_sq += ya * ya;
        }
        assert!(differs);
        let mean = sum / n as f64;
        let sd = (sum_sq / n as f64 - mean * mean).sqrt();
        assert!((mean - 2.0).abs() < 0.02, "mean {mean}");
        assert!((sd - 0.5).abs() < 0.02, "sd {sd}");
    }

    #[test]
    fn stream_position_does_not_depend_on_sigma() {
        let mut a = GaussianUnit::new(5);
        let mut b = GaussianUnit::new(5);
        a.sample_one(0.0, 0.0).unwrap();
        b.sample_one(0.0, 3.0).unwrap();
        assert_eq!(a, b);
        assert_eq!(
            a.sample_one(1.0, 1.0).unwrap(),
            b.sample_one(1.0, 1.0).unwrap()
        );
    }

    #[test]
    fn checkpoint_resumes_the_same_stream() {
        let mut g = GaussianUnit::new(7);
        let mut y = [0.0; 6];
        for _ in 0..37 {
            g.sample(&[0.0; 6], 1.0, &mut y).unwrap();
        }
        let json = serde_json::to_string(&g).unwrap();
        let mut resumed: GaussianUnit = serde_json::from_str(&json).unwrap();
        let mut y2 = [0.0; 6];
        for _ in 0..100 {
            g.sample(&[0.0; 6], 1.0, &mut y).unwrap();
            resumed.sample(&[0.0; 6], 1.0, &mut y2).unwrap();
            assert_eq!(y, y2);
        }
    }

    #[test]
    fn bad_arguments_are_errors_and_draw_nothing() {
        let mut g = GaussianUnit::new(3);
        let fresh = g.clone();
        let mut y = [0.0; 2];
        assert!(matches!(
            g.sample(&[0.0; 3], 1.0, &mut y),
            Err(LearnError::WrongLength { argument: "y", .. })
        ));
        assert!(matches!(
            g.sample(&[0.0, f64::NAN], 1.0, &mut y),
            Err(LearnError::NotFinite {
                argument: "mu",
                index: 1,
                ..
            })
        ));
        assert!(matches!(
            g.sample(&[0.0; 2], f64::NAN, &mut y),
            Err(LearnError::NotFinite {
                argument: "sigma",
                ..
            })
        ));
        assert!(matches!(
            g.sample(&[0.0; 2], -1.0, &mut y),
            Err(LearnError::InvalidParameter { .. })
        ));
        assert_eq!(g, fresh);
    }
}
