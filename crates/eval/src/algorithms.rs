//! The figures of the learning algorithms themselves, which need no learning run: Figure 11
//! (the ideal foot positions of the scenario's gait, section 4.1), Figure 25 (self-scaling
//! reinforcement, the appendix's eq. 9), Figure 26 (SSR's rmax and rmin, eqs. 10-13) and
//! Figure 27(b) (a three-layer CMAC's output, appendix 7.1), each with its table, plot and a
//! sentence on what ours shows.

use crate::columns::{column, max, mean, min};
use crate::EvalError;
use biped_control::Scenario;
use biped_report::{Panel, PlotSpec, Table};

/// One of these figures: its number in the paper, table, plot and what ours shows.
pub struct AlgorithmFigure {
    /// The paper's figure number.
    pub number: u32,
    /// The figure's table.
    pub table: Table,
    /// How it is plotted.
    pub spec: PlotSpec,
    /// What ours shows, in a sentence, measured from the table.
    pub words: String,
}

impl AlgorithmFigure {
    fn new(number: u32, table: Table, spec: PlotSpec, words: String) -> AlgorithmFigure {
        AlgorithmFigure {
            number,
            table,
            spec,
            words,
        }
    }
}

/// Figures 11, 25, 26 and 27, in that order; `seed` draws Figure 26's rewards.
pub fn algorithm_figures(
    scenario: &Scenario,
    seed: u64,
) -> Result<Vec<AlgorithmFigure>, EvalError> {
    Ok(vec![fig11(scenario)?, fig25()?, fig26(seed)?, fig27()?])
}

/// Figure 11: the ideal foot positions of the scenario's gait (section 4.1).
fn fig11(scenario: &Scenario) -> Result<AlgorithmFigure, EvalError> {
    let (t11, s11) = crate::pretraining::fig11(scenario)?;
    let g = &scenario.gait;
    let rx = column(&t11, "right_x_m");
    let ry = column(&t11, "right_y_m");
    let ours = format!(
        "ideal feet from the scenario's gait: x a triangle wave of amplitude {:.3} m (S/2 = {:.3} m), y peaking at {:.3} m (H = {:.3} m), the feet half a period ({:.2} s) apart.",
        (max(&rx) - min(&rx)) / 2.0,
        g.step_length_m / 2.0,
        max(&ry),
        g.step_height_m,
        g.period_s / 2.0
    );
    Ok(AlgorithmFigure::new(11, t11, s11, ours))
}

/// Figure 25: the self-scaling reinforcement for three ranges (the appendix, eq. 9).
fn fig25() -> Result<AlgorithmFigure, EvalError> {
    let (cols, rows) = biped_learn::figures::fig25();
    let t25 = Table::new(cols, rows)?;
    let eps: Vec<String> = t25.columns[1..]
        .iter()
        .map(|c| {
            let v: Vec<f64> = column(&t25, c)
                .into_iter()
                .filter(|v| v.is_finite())
                .collect();
            format!(
                "{} {:.3}",
                c.trim_start_matches("r_hat_range_"),
                1.0 + min(&v)
            )
        })
        .collect();
    let spec = PlotSpec::new(
        "Figure 25: r_hat(r), eq. 9, for rmax - rmin = 8, 2, 0.5",
        "reinforcement r (dimensionless)",
        vec![Panel::new("scaled reinforcement r_hat")],
    );
    let ours = format!(
        "each curve runs from epsilon - 1 to 1 - epsilon over its own [rmin, rmax]; epsilon for rmax - rmin = {}: it grows as the range shrinks, as the paper says.",
        eps.join(", ")
    );
    Ok(AlgorithmFigure::new(25, t25, spec, ours))
}

/// Figure 26: SSR's rmax and rmin converging (the appendix, eqs. 10-13).
fn fig26(seed: u64) -> Result<AlgorithmFigure, EvalError> {
    let (cols, rows) = biped_learn::figures::fig26(2000, seed);
    let t26 = Table::new(cols, rows)?;
    let (hi, lo, r) = (
        column(&t26, "rmax"),
        column(&t26, "rmin"),
        column(&t26, "r"),
    );
    let range: Vec<f64> = hi.iter().zip(&lo).map(|(a, b)| a - b).collect();
    let tenth = range.len() / 10;
    let outside = r
        .iter()
        .zip(hi.iter().zip(&lo))
        .filter(|(r, (h, l))| **r > **h + 1e-12 || **r < **l - 1e-12)
        .count();
    let spec = PlotSpec::new(
        "Figure 26: SSR's rmax and rmin (eqs. 10-13) on rewards whose mean rises and spread falls",
        "time step (one reward and SSR update each)",
        vec![Panel::new("reinforcement (dimensionless)")
            .series(&["rmax", "rmin", "r"])
            .points(&["r"])],
    );
    let ours = format!(
        "rmax - rmin averages {:.3} over the first tenth of the {} steps and {:.3} over the last; {} of the rewards r (drawn as dots) lie outside [rmin, rmax].",
        mean(&range[..tenth]),
        range.len(),
        mean(&range[range.len() - tenth..]),
        outside
    );
    Ok(AlgorithmFigure::new(26, t26, spec, ours))
}

/// Figure 27(b): a three-layer CMAC's output (appendix 7.1).
fn fig27() -> Result<AlgorithmFigure, EvalError> {
    let (cols, rows) = biped_learn::figures::fig27();
    let t27 = Table::new(cols, rows)?;
    let mut levels: Vec<i64> = Vec::new();
    for a in column(&t27, "a") {
        let thirds = (a * 3.0).round() as i64;
        if levels.last() != Some(&thirds) {
            levels.push(thirds);
        }
    }
    let spec = PlotSpec::new(
        "Figure 27(b): output of the three-layer CMAC with a03 = a12 = a22 = 1",
        "input x (cells)",
        vec![Panel::new("CMAC output a(x)")],
    );
    let ours = format!(
        "the output steps through the levels {} (in thirds) from x = 0 to 12: learning in one box per layer spreads to the neighbouring cells.",
        levels
            .iter()
            .map(|l| format!("{l}/3"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(AlgorithmFigure::new(27, t27, spec, ours))
}
