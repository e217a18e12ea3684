//! The pre-training figures of section 4.1 (`biped pretrain`, `biped figures`): Figure 11,
//! the ideal foot positions of the scenario's gait over one period, and Figures 19-21, the
//! right leg's ideal joint trajectories beside a checkpoint's CPG (the pre-trained one here;
//! section 4.3's Figures 19-21 set the learned commands beside them, `crate::walk`).

use crate::{EvalError, Figure};
use biped_control::checkpoint::Checkpoint;
use biped_control::{Controller, Scenario};
use biped_report::{Panel, PlotSpec, Table};

/// Points drawn over one gait period.
const SAMPLES_PER_PERIOD: usize = 240;

/// Figure 11: the ideal foot positions of the scenario's gait over one period.
pub fn fig11(scenario: &Scenario) -> Result<(Table, PlotSpec), EvalError> {
    let g = &scenario.gait;
    let (cols, rows) = biped_control::figures::fig11(
        &scenario.robot,
        g.step_length_m,
        g.period_s,
        g.step_height_m,
        SAMPLES_PER_PERIOD,
    );
    let spec = PlotSpec::new(
        format!(
            "Figure 11: ideal foot positions (S = {} m, T = {} s, H = {} m)",
            g.step_length_m, g.period_s, g.step_height_m
        ),
        "t (s)",
        vec![
            Panel::new("x relative to hip (m)").series(&["right_x_m", "left_x_m"]),
            Panel::new("height above ground (m)").series(&["right_y_m", "left_y_m"]),
        ],
    );
    Ok((Table::new(cols, rows)?, spec))
}

/// Figures 19-21: the ideal right hip, knee and ankle over one period beside the
/// checkpoint's CPG; `label` names the CPG's curves (`pretrained`, `learned`).
pub fn cpg_figures(
    scenario: &Scenario,
    checkpoint: &Checkpoint,
    label: &str,
) -> Result<Vec<Figure>, EvalError> {
    let g = &scenario.gait;
    let mut controller = Controller::new(scenario, checkpoint.seed)?;
    controller.load(&checkpoint.controller)?;
    let figures = biped_control::figures::fig19_21(
        &scenario.robot,
        controller.cpg(),
        g.step_length_m,
        g.period_s,
        g.step_height_m,
        SAMPLES_PER_PERIOD,
        label,
    )?;
    let mut made = Vec::new();
    for ((cols, rows), (number, joint)) in
        figures
            .into_iter()
            .zip([(19, "hip"), (20, "knee"), (21, "ankle")])
    {
        let spec = PlotSpec::new(
            format!("Figure {number}: ideal vs {label} CPG, right {joint}"),
            "t (s)",
            vec![Panel::new(format!("{joint} angle (rad)"))],
        );
        made.push((format!("fig{number}"), Table::new(cols, rows)?, spec));
    }
    Ok(made)
}
