//! Learning algorithms of Benbrahim & Franklin (1997), "Biped dynamic walking using
//! reinforcement learning": the CMAC network (section 7.1), the Self Scaling
//! Reinforcement (SSR, eqs. 9–15) and Stochastic Real-Valued (SRV, eqs. 7–8) exploration
//! rules, TD prediction for the critics (eqs. 4–6), the Gaussian action unit
//! (section 3.3), and the data behind Figures 25–27. It knows nothing of robots, physics
//! or files.
//!
//! One actor step, as in Figure 9 and eq. (1), with the CPG CMAC of section 4.1 and a
//! posture critic:
//!
//! ```
//! use biped_learn::*;
//!
//! // phase, period (s), step length (m) -> 6 joints; resolution 10 each, 4 layers
//! let mut cpg = Cmac::new(CmacConfig::new(
//!     vec![
//!         InputSpec::periodic("phase", 0.0, 1.0, 10),
//!         InputSpec::clipped("period_s", 0.0, 2.0, 10),
//!         InputSpec::clipped("step_length_m", -0.1, 0.3, 10),
//!     ],
//!     6,
//!     4,
//! ))?;
//! // posture p(t), p(t-1), p(t-2) in rad, truncated at +-pi/5 -> 1 critic output
//! let p = std::f64::consts::PI / 5.0;
//! let posture = ["p0", "p1", "p2"].map(|name| InputSpec::clipped(name, -p, p, 20)).to_vec();
//! let mut critic = TdCritic::new(Cmac::new(CmacConfig::new(posture, 1, 4))?, 0.9, 0.5)?;
//! let mut rule = ExplorationRule::ssr(SsrParams {
//!     lambda: 0.99, gamma: 0.98, k: 0.5, r_max_init: 0.0, r_min_init: 0.0, sigma_init: 0.1,
//! })?;
//! let mut gauss = GaussianUnit::new(1997);
//! let (mut a, mut y) = ([0.0; 6], [0.0; 6]);
//!
//! let x = [0.25, 1.2, 0.1];
//! let act = cpg.activate(&x)?;
//! cpg.output_at(&act, &mut a)?;
//! gauss.sample(&a, rule.sigma(), &mut y)?;
//! // ... send y to the robot, read the posture history and a raw reinforcement ...
//! let (posture_rad, r) = ([0.02, 0.01, 0.0], -0.1);
//! let r_hat = critic.step(&posture_rad, r)?; // eq. (4)
//! cpg.reinforce(&act, &y, rule.observe(r_hat)?, 0.9)?; // eqs. (9)-(15), (1)
//! # Ok::<(), LearnError>(())
//! ```

pub mod cmac;
pub mod error;
pub mod exploration;
pub mod figures;
pub mod gaussian;
pub mod td;

pub use cmac::{
    balanced_periodic_shifts, Activation, Cmac, CmacConfig, InputKind, InputSpec, Memory,
};
pub use error::LearnError;
pub use exploration::{ssr_scale, Exploration, ExplorationRule, Srv, SrvParams, Ssr, SsrParams};
pub use gaussian::GaussianUnit;
pub use td::TdCritic;
