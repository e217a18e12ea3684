//! Learning sanity of the whole actor loop of section 3.3 (Figure 9): a CMAC gives the
//! mean action, the Gaussian unit explores, an exploration rule (SSR or SRV) scales the
//! reinforcement, and eq. (1) updates the CMAC. The task is a 1-D reward bump
//! `r(y) = 2 exp(−(y − 1.5)² / 2)` with the mean action starting at the wrong place,
//! `μ = −1`.

use biped_learn::{
    Cmac, CmacConfig, Exploration, ExplorationRule, GaussianUnit, InputSpec, SrvParams, SsrParams,
};

const PEAK: f64 = 1.5;
const START: f64 = -1.0;
const STEPS: usize = 3000;

fn bump(y: f64) -> f64 {
    2.0 * (-(y - PEAK).powi(2) / 2.0).exp()
}

/// Run the actor loop for `STEPS` steps; returns the final mean action and the Gaussian's
/// standard deviation after each step.
fn run(mut rule: ExplorationRule, alpha: f64, seed: u64) -> (f64, Vec<f64>) {
    // One input that never changes: the CMAC is a single learned mean action.
    let mut cmac = Cmac::new(CmacConfig::new(
        vec![InputSpec::clipped("context", 0.0, 1.0, 1)],
        1,
        1,
    ))
    .unwrap();
    cmac.fill_weights(START).unwrap();
    let mut gauss = GaussianUnit::new(seed);
    let act = cmac.activate(&[0.5]).unwrap();
    let (mut mu, mut y) = ([0.0], [0.0]);
    let mut sigmas = Vec::with_capacity(STEPS);
    for _ in 0..STEPS {
        cmac.output_at(&act, &mut mu).unwrap();
        gauss.sample(&mu, rule.sigma(), &mut y).unwrap();
        let factor = rule.observe(bump(y[0])).unwrap();
        cmac.reinforce(&act, &y, factor, alpha).unwrap();
        sigmas.push(rule.sigma());
    }
    cmac.output_at(&act, &mut mu).unwrap();
    (mu[0], sigmas)
}

fn ssr(k: f64) -> ExplorationRule {
    ExplorationRule::ssr(SsrParams {
        lambda: 0.99,
        gamma: 0.98,
        k,
        r_max_init: 0.0,
        r_min_init: 0.0,
        sigma_init: 0.5,
    })
    .unwrap()
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// SSR (λ = 0.99, γ = 0.98, k = 0.5) with α = 0.5 finds the peak within 3 000 steps for
/// every seed tried, and its σ shrinks from ≈ 0.15 to practically zero as it converges.
#[test]
fn ssr_finds_the_peak_and_sigma_shrinks() {
    for seed in 0..8 {
        let (mu, sigmas) = run(ssr(0.5), 0.5, seed);
        assert!((mu - PEAK).abs() < 0.1, "seed {seed}: mean action {mu}");
        let early = mean(&sigmas[..300]);
        let late = mean(&sigmas[STEPS - 300..]);
        assert!(early > 0.05, "seed {seed}: early sigma {early}");
        assert!(
            late < 1e-3 && late < early / 100.0,
            "seed {seed}: late sigma {late}"
        );
    }
}

/// Section 5: "if the factor is too large, the system's performance will not reach its
/// maximum because there will always be a randomness". With k = 1 the mean action still
/// ends near the peak, but σ stays large because the spread of rewards it causes keeps
/// rmax − rmin open.
#[test]
fn ssr_with_too_large_search_factor_keeps_exploring() {
    let (mu, sigmas) = run(ssr(1.0), 0.2, 0);
    assert!((mu - PEAK).abs() < 1.0, "mean action {mu}");
    assert!(mean(&sigmas[STEPS - 300..]) > 1.0);
}

/// SRV (eqs. 7–8; ρ = 0.1, k = 1, max(r) known to be 2) with α = 0.1 also finds the
/// peak within 3 000 steps, and σ falls to its floor.
#[test]
fn srv_finds_the_peak_and_sigma_shrinks() {
    for seed in 0..8 {
        let rule = ExplorationRule::srv(SrvParams {
            rho: 0.1,
            k: 1.0,
            r_max_init: 2.0,
            r_bar_init: 0.0,
            sigma_floor: 1e-3,
        })
        .unwrap();
        let (mu, sigmas) = run(rule, 0.1, seed);
        assert!((mu - PEAK).abs() < 0.1, "seed {seed}: mean action {mu}");
        assert!(sigmas[0] > 1.0);
        assert!(mean(&sigmas[STEPS - 300..]) < 0.01, "seed {seed}");
    }
}
