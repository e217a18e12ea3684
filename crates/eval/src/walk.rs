//! The figures of a frozen walk (learning off, sigma 0; section 4.3), from the controller's
//! records of every control period: Figures 15-18 (the feet, from the encoders, as the
//! paper's hardware plots), 22-23 (body height and posture over the paper's 18 s walk), the
//! learned side of Figures 19-21 (the right leg's commands over one gait period, beside the
//! ideal gait and the CPG's own output), and the figure of a walk on the robot.

use crate::{EvalError, Figure};
use biped_control::checkpoint::Checkpoint;
use biped_control::cpg::Cpg;
use biped_control::{Scenario, StepRecord};
use biped_report::{Panel, PlotSpec, Table};
use biped_robot::{joint_index, JointKind, Leg};

/// The walk figures are plotted over this first stretch of the walk (the paper's Figures 22
/// and 23 show an 18 s walk); their CSV files hold the whole walk.
pub const PLOT_WINDOW_S: f64 = 18.0;

/// One of the walk's figures: its file name, table, plot, and the stretch of x plotted.
pub struct WalkFigure {
    /// The file stem (`fig15`).
    pub name: &'static str,
    /// The whole walk, a row every control period.
    pub table: Table,
    /// How it is plotted.
    pub spec: PlotSpec,
    /// The plot shows x (time) up to this ([`PLOT_WINDOW_S`]).
    pub x_max: f64,
}

impl WalkFigure {
    fn new(name: &'static str, table: &Table, spec: &PlotSpec) -> WalkFigure {
        WalkFigure {
            name,
            table: table.clone(),
            spec: spec.clone(),
            x_max: PLOT_WINDOW_S,
        }
    }
}

/// The columns `cols` of `table`, which must have them all.
fn pick(table: &Table, cols: &[&str]) -> Result<Table, EvalError> {
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| table.column_index(c).expect("known column"))
        .collect();
    Ok(Table::new(
        cols.iter().copied(),
        table
            .rows
            .iter()
            .map(|row| idx.iter().map(|&i| row[i]).collect())
            .collect(),
    )?)
}

/// A plot of one foot: x relative to the hip above, height below.
fn foot_plot(title: &str, x: &str, y: &str) -> PlotSpec {
    PlotSpec::new(
        title,
        "t (s)",
        vec![
            Panel::new("x relative to hip (m)").series(&[x]),
            Panel::new("height above ground (m)").series(&[y]),
        ],
    )
}

/// Figures 15-18 (the feet, from the encoders, as the paper's hardware plots) and 22-23
/// (body height and posture) of a walk's records; the plots show its first 18 s.
pub fn walk_figures(
    checkpoint: &Checkpoint,
    records: &[StepRecord],
) -> Result<Vec<WalkFigure>, EvalError> {
    let mut feet = Table::new(
        ["t_s", "right_x_m", "right_y_m", "left_x_m", "left_y_m"],
        Vec::new(),
    )?;
    let mut height = Table::new(["t_s", "body_height_m"], Vec::new())?;
    let threshold = checkpoint.scenario.posture.threshold_rad;
    let mut posture = Table::new(["t_s", "posture_rad", "minus_threshold_rad"], Vec::new())?;
    for r in records {
        let s = &r.ctx.sensors;
        feet.push_row(vec![
            r.ctx.time_s,
            s.feet[0].x_m,
            s.feet[0].y_m,
            s.feet[1].x_m,
            s.feet[1].y_m,
        ])?;
        height.push_row(vec![r.ctx.time_s, s.body_height_m])?;
        posture.push_row(vec![r.ctx.time_s, s.posture_rad, -threshold])?;
    }
    Ok(vec![
        WalkFigure::new(
            "fig15",
            &pick(&feet, &["t_s", "right_x_m", "right_y_m"])?,
            &foot_plot(
                "Figure 15: right foot (first 18 s; the CSV has the whole walk)",
                "right_x_m",
                "right_y_m",
            ),
        ),
        WalkFigure::new(
            "fig16",
            &pick(&feet, &["t_s", "left_x_m", "left_y_m"])?,
            &foot_plot("Figure 16: left foot (first 18 s)", "left_x_m", "left_y_m"),
        ),
        WalkFigure::new(
            "fig17",
            &pick(&feet, &["t_s", "right_x_m", "left_x_m"])?,
            &PlotSpec::new(
                "Figure 17: feet x (first 18 s)",
                "t (s)",
                vec![Panel::new("x relative to hip (m)")],
            ),
        ),
        WalkFigure::new(
            "fig18",
            &pick(&feet, &["t_s", "right_y_m", "left_y_m"])?,
            &PlotSpec::new(
                "Figure 18: feet y (first 18 s)",
                "t (s)",
                vec![Panel::new("height above ground (m)")],
            ),
        ),
        WalkFigure::new(
            "fig22",
            &height,
            &PlotSpec::new(
                "Figure 22: body height (first 18 s, as the paper's)",
                "t (s)",
                vec![Panel::new("hip height (m)")],
            ),
        ),
        WalkFigure::new(
            "fig23",
            &posture,
            &PlotSpec::new(
                "Figure 23: body posture, first 18 s (the -pi/20 line: the posture guardian's threshold)",
                "t (s)",
                vec![Panel::new("posture (rad, positive leaning back)")
                    .series(&["posture_rad"])
                    .reference_line(-threshold, "-pi/20")],
            ),
        ),
    ])
}

/// The records of one gait period from the middle of the walk, starting at a phase-0
/// boundary at or before the middle; `None` when the walk was shorter than one period.
fn middle_period<'a>(scenario: &Scenario, records: &'a [StepRecord]) -> Option<&'a [StepRecord]> {
    let g = &scenario.gait;
    let dt = scenario.robot.control_period_s;
    let per_period = (g.period_s / dt).round() as usize;
    if records.len() < per_period + 1 {
        return None;
    }
    let mid = records.len() / 2;
    let mut start = mid.saturating_sub(per_period);
    while start > 0 && records[start].ctx.phase > dt / g.period_s {
        start -= 1;
    }
    Some(&records[start..(start + per_period).min(records.len())])
}

/// The learned side of Figures 19-21: the right leg's commands over one gait period from the
/// middle of the walk (or the last full period before a fall), with the ideal gait beside.
/// Empty when the walk was shorter than one period. With `pretrained` a fourth column holds
/// that CPG's output at the same gait states (the controller before learning).
pub fn learned_command_figures(
    scenario: &Scenario,
    records: &[StepRecord],
    pretrained: Option<&Cpg>,
) -> Result<Vec<Figure>, EvalError> {
    let mut figs = Vec::new();
    let Some(span) = middle_period(scenario, records) else {
        return Ok(figs);
    };
    let g = &scenario.gait;
    for (number, kind) in [
        (19, JointKind::Hip),
        (20, JointKind::Knee),
        (21, JointKind::Ankle),
    ] {
        let name = kind.name();
        let j = joint_index(Leg::Right, kind);
        let mut columns = vec![
            "t_s".to_string(),
            format!("ideal_{name}_rad"),
            format!("learned_{name}_rad"),
            format!("learned_cpg_{name}_rad"),
        ];
        if pretrained.is_some() {
            columns.push(format!("pretrained_cpg_{name}_rad"));
        }
        let mut table = Table::new(columns, Vec::new())?;
        for r in span {
            let ideal = biped_control::gait::ideal_joints(
                &scenario.robot,
                r.ctx.phase,
                r.ctx.step_length_m,
                g.step_height_m,
            )?;
            let mut row = vec![
                r.ctx.time_s - span[0].ctx.time_s,
                ideal[j],
                r.targets_rad[j],
                r.ctx.cpg_rad[j],
            ];
            if let Some(cpg) = pretrained {
                row.push(cpg.peek(r.ctx.phase, r.ctx.period_s, r.ctx.step_length_m)?[j]);
            }
            table.push_row(row)?;
        }
        let spec = PlotSpec::new(
            format!("Figure {number}: ideal vs learned commands, right {name}"),
            "t (s)",
            vec![Panel::new(format!("{name} (rad)"))],
        );
        figs.push((format!("fig{number}"), table, spec));
    }
    Ok(figs)
}

/// The figure of a walk on the robot (`biped eval --hw`, section 4.3's hardware walks): its
/// posture, body height and feet from the encoders, a row every control period of `records`
/// (the walk's records; none gives an empty table).
pub fn robot_walk_figure(records: &[StepRecord]) -> Result<(Table, PlotSpec), EvalError> {
    let mut table = Table::new(
        [
            "t_s",
            "posture_rad",
            "body_height_m",
            "right_x_m",
            "right_y_m",
            "left_x_m",
            "left_y_m",
        ],
        Vec::new(),
    )?;
    for r in records {
        let x = &r.ctx.sensors;
        table.push_row(vec![
            r.ctx.time_s,
            x.posture_rad,
            x.body_height_m,
            x.feet[0].x_m,
            x.feet[0].y_m,
            x.feet[1].x_m,
            x.feet[1].y_m,
        ])?;
    }
    let spec = PlotSpec::new(
        "Walk on the robot (from its encoders)",
        "t (s)",
        vec![
            Panel::new("posture (rad)").series(&["posture_rad"]),
            Panel::new("feet (m)").series(&["right_x_m", "left_x_m", "right_y_m", "left_y_m"]),
        ],
    );
    Ok((table, spec))
}
