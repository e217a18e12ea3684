//! Trace the reinforcement of learning period by period: each critic's judgement, the
//! total critic r (Figure 10), SSR's range [rmin, rmax] (eqs. 10-13) and the scaled
//! reinforcement r_hat (eq. 9) that eq. (1) multiplies. The measurement behind the study
//! of r_hat's sign in results/archive/README.md ("r_hat's sign, and the guardians' own eq. (1)").
//!
//! `cargo run --release -p biped-control --example reinforcement_trace -- CHECKPOINT SEED
//! EPISODES OUT.csv` loads a checkpoint (`biped pretrain --out DIR` writes one), runs
//! EPISODES learning episodes with everything learning through `biped learn`'s own
//! episode (`learning::run_search_episode`; without its confirmation walks, and each
//! episode from `episode_seed(SEED, e)`), and writes one CSV row per judged transition (the
//! `judgement` of each `StepRecord`), a failure's terminal one included. On stderr it prints each episode's walk and, at the end, how often r_hat
//! was negative (over all, in 10 s windows, and past the posture guardian's threshold), how
//! often its sign agreed with the TD critics' share of the total critic where that share was
//! not negligible (|share| > 1e-3), its correlation with the energy critic and with that
//! share, its median, and the largest |TD error| of the posture and height critics.

use biped_control::checkpoint::Checkpoint;
use biped_control::learning::{episode_seed, learning_schedule, run_search_episode};
use biped_control::{Controller, Judgement, Mode, Scenario};
use biped_robot::{Robot, Sensors};
use biped_sim::Simulator;
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        return Err("usage: reinforcement_trace CHECKPOINT SEED EPISODES OUT.csv".into());
    }
    let text = std::fs::read_to_string(&args[1])?;
    let checkpoint = Checkpoint::from_json(&args[1], &text)?;
    let seed: u64 = args[2].parse()?;
    let episodes: u64 = args[3].parse()?;
    let s = checkpoint.scenario.clone();
    let mut controller = Controller::new(&s, seed)?;
    controller.load(&checkpoint.controller)?;
    controller.set_mode(Mode::learning());
    let mut robot = Simulator::new(s.robot.clone(), s.sim.clone(), seed)?;
    let params = robot.params().clone();
    let schedule = learning_schedule(&s);
    let mut out = std::io::BufWriter::new(std::fs::File::create(&args[4])?);
    writeln!(
        out,
        "episode,time_s,failed,posture_rad,posture_critic,height_critic,step_critic,\
         energy_critic,total_critic,r_min,r_max,r_hat"
    )?;
    let row = |out: &mut dyn Write, e: u64, t: f64, failed: bool, posture: f64, j: &Judgement| {
        let c = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
        writeln!(
            out,
            "{e},{t:.2},{},{posture:.5},{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e}",
            failed as u8,
            c(j.critiques.posture),
            c(j.critiques.height),
            c(j.critiques.step),
            c(j.critiques.energy),
            j.total_critic,
            j.ssr_range.0,
            j.ssr_range.1,
            j.r_hat
        )
    };
    let mut tally = SignTally::default();
    for e in 0..episodes {
        let mut failed = Ok(());
        // The posture read after each action: at a failure, the failing state's.
        let mut posture_after = 0.0;
        let summary = run_search_episode(
            &mut robot,
            &mut controller,
            &s,
            &schedule,
            episode_seed(seed, e),
            &mut |record, readings| {
                let posture = record.ctx.sensors.posture_rad;
                posture_after = Sensors::from_counts(&params, &readings.encoder_counts).posture_rad;
                if failed.is_ok() {
                    failed = row(
                        &mut out,
                        e,
                        record.ctx.time_s,
                        false,
                        posture,
                        &record.judgement,
                    );
                }
                tally.add(&record.judgement, posture, &s);
            },
        )?;
        failed?;
        if summary.failure.is_some() {
            // The terminal transition's judgement (run_episode's `fail`), at the failing state.
            let (t, judgement) = (summary.walk_s, controller.last_judgement());
            row(&mut out, e, t, true, posture_after, judgement)?;
        }
        eprintln!("episode {e}: walked {:.1} s", summary.walk_s);
    }
    tally.report();
    Ok(())
}

/// Counts of r_hat's sign over the periods that learned (r_hat judged, not 0).
#[derive(Default)]
struct SignTally {
    periods: u64,
    negative: u64,
    td_periods: u64,
    td_agree: u64,
    /// Periods judged at a posture past the posture guardian's threshold, and of those with
    /// a negative r_hat.
    posture_periods: u64,
    posture_negative: u64,
    /// The share of negative r_hat in each window of 1000 judged periods (10 s).
    windows: Vec<f64>,
    window_negative: u64,
    window_periods: u64,
    /// r_hat against the energy critic and against the TD critics' share.
    with_energy: Correlation,
    with_td: Correlation,
    /// Every judged r_hat, for its median.
    r_hats: Vec<f64>,
    /// The largest |TD error| of the posture and height critics.
    td_error_max: f64,
}

impl SignTally {
    fn add(&mut self, j: &Judgement, posture_rad: f64, s: &Scenario) {
        if j.r_hat == 0.0 {
            return;
        }
        let negative = (j.r_hat < 0.0) as u64;
        self.periods += 1;
        self.r_hats.push(j.r_hat);
        for c in [j.critiques.posture, j.critiques.height]
            .into_iter()
            .flatten()
        {
            self.td_error_max = self.td_error_max.max(c.abs());
        }
        self.negative += negative;
        // The share of the total critic (Figure 10's weighted mean) the TD critics carry.
        let td = (s.critic.posture * j.critiques.posture.unwrap_or(0.0)
            + s.critic.height * j.critiques.height.unwrap_or(0.0))
            / s.critic_weight_total();
        if td.abs() > 1e-3 {
            self.td_periods += 1;
            self.td_agree += (td.signum() == j.r_hat.signum()) as u64;
        }
        if posture_rad.abs() > s.posture.threshold_rad {
            self.posture_periods += 1;
            self.posture_negative += negative;
        }
        self.window_negative += negative;
        self.window_periods += 1;
        if self.window_periods == 1000 {
            self.windows.push(self.window_negative as f64 / 1000.0);
            (self.window_negative, self.window_periods) = (0, 0);
        }
        self.with_energy
            .add(j.r_hat, j.critiques.energy.unwrap_or(0.0));
        self.with_td.add(j.r_hat, td);
    }

    fn report(&mut self) {
        let pct = |a: u64, b: u64| 100.0 * a as f64 / b.max(1) as f64;
        self.windows.sort_by(f64::total_cmp);
        self.r_hats.sort_by(f64::total_cmp);
        let median_r_hat = self
            .r_hats
            .get(self.r_hats.len() / 2)
            .copied()
            .unwrap_or(f64::NAN);
        let quantile = |q: f64| {
            let n = self.windows.len();
            if n == 0 {
                f64::NAN
            } else {
                100.0 * self.windows[((q * (n - 1) as f64).round() as usize).min(n - 1)]
            }
        };
        eprintln!(
            "{} periods judged; r_hat < 0 on {:.1} % (10 s windows: {:.0} % to {:.0} %, 5th to \
             95th percentile); where the TD critics' share of the total critic exceeds 1e-3 \
             ({:.1} % of periods), r_hat has its sign on {:.1} %; past the posture threshold \
             ({:.1} % of periods), r_hat < 0 on {:.1} %; correlation of r_hat with the energy \
             critic {:.2}, with the TD critics' share {:.2}; median r_hat {:.4}; largest \
             |TD error| of the posture and height critics {:.3}",
            self.periods,
            pct(self.negative, self.periods),
            quantile(0.05),
            quantile(0.95),
            pct(self.td_periods, self.periods),
            pct(self.td_agree, self.td_periods),
            pct(self.posture_periods, self.periods),
            pct(self.posture_negative, self.posture_periods),
            self.with_energy.value(),
            self.with_td.value(),
            median_r_hat,
            self.td_error_max
        );
    }
}

/// Pearson's correlation from running sums.
#[derive(Default)]
struct Correlation {
    n: f64,
    x: f64,
    y: f64,
    xx: f64,
    yy: f64,
    xy: f64,
}

impl Correlation {
    fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.x += x;
        self.y += y;
        self.xx += x * x;
        self.yy += y * y;
        self.xy += x * y;
    }

    fn value(&self) -> f64 {
        let cov = self.xy - self.x * self.y / self.n;
        let vx = self.xx - self.x * self.x / self.n;
        let vy = self.yy - self.y * self.y / self.n;
        cov / (vx * vy).sqrt()
    }
}
