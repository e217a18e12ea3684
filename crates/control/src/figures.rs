//! The data of the paper's figures that come from the architecture itself (no file I/O):
//! Figure 11 (the ideal foot positions) and Figures 19-21 (ideal versus CPG joint positions of
//! the right leg over one period). Each is a list of column names and rows, the first column
//! the x axis.

use crate::cpg::Cpg;
use crate::error::ControlError;
use crate::gait::{ideal_feet, ideal_joints};
use biped_robot::{joint_index, JointKind, Leg, RobotParams};

/// Column names and rows of one figure.
pub type FigureData = (Vec<String>, Vec<Vec<f64>>);

/// Figure 11: the ideal foot positions over one period, `samples` points: t, then right and
/// left x (relative to the hip) and y (above the ground).
pub fn fig11(
    robot: &RobotParams,
    step_length_m: f64,
    period_s: f64,
    step_height_m: f64,
    samples: usize,
) -> FigureData {
    let columns = ["t_s", "right_x_m", "right_y_m", "left_x_m", "left_y_m"]
        .map(String::from)
        .to_vec();
    let rows = (0..=samples)
        .map(|i| {
            let phase = i as f64 / samples as f64;
            let f = ideal_feet(robot, phase.min(1.0 - 1e-12), step_length_m, step_height_m);
            vec![
                phase * period_s,
                f.feet_m[0].0,
                f.feet_m[0].1,
                f.feet_m[1].0,
                f.feet_m[1].1,
            ]
        })
        .collect();
    (columns, rows)
}

/// Figures 19, 20, 21: the right hip, knee and ankle over one period, the ideal trajectory
/// beside the CPG's output (`label` names the CPG column, e.g. `pretrained` or `learned`).
pub fn fig19_21(
    robot: &RobotParams,
    cpg: &Cpg,
    step_length_m: f64,
    period_s: f64,
    step_height_m: f64,
    samples: usize,
    label: &str,
) -> Result<[FigureData; 3], ControlError> {
    let kinds = [JointKind::Hip, JointKind::Knee, JointKind::Ankle];
    let mut figures: [FigureData; 3] = kinds.map(|k| {
        let name = k.name();
        (
            vec![
                "t_s".into(),
                format!("ideal_{name}_rad"),
                format!("{label}_{name}_rad"),
            ],
            Vec::new(),
        )
    });
    for i in 0..=samples {
        let phase = (i as f64 / samples as f64).min(1.0 - 1e-12);
        let ideal = ideal_joints(robot, phase, step_length_m, step_height_m)
            .map_err(|e| ControlError::Gait(e.to_string()))?;
        let out = cpg.peek(phase, period_s, step_length_m)?;
        for (f, kind) in figures.iter_mut().zip(kinds) {
            let j = joint_index(Leg::Right, kind);
            f.1.push(vec![phase * period_s, ideal[j], out[j]]);
        }
    }
    Ok(figures)
}
