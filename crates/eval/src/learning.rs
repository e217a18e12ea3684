//! The figures of a learning run (sections 4.2-4.3), from its episodes: the learning curve
//! (Figure 13 in simulation, Figure 14 on hardware, where the dead time of the restarts
//! after falls is counted apart) and the posture intervention frequency (Figure 24).

use crate::EvalError;
use biped_control::learning::Progress;
use biped_report::{Panel, PlotSpec, Table};

/// Mean walk of the first `n` episodes: the pre-trained controller, before learning has had
/// much effect.
pub fn first_average(p: &Progress, n: usize) -> f64 {
    let head = &p.rows[..p.rows.len().min(n)];
    if head.is_empty() {
        0.0
    } else {
        head.iter().map(|r| r.walk_s).sum::<f64>() / head.len() as f64
    }
}

/// The learning curve (`fig13`, or `fig14` on hardware), then `fig24`, each averaged over the
/// last `n_avg` episodes.
pub fn learning_figures(
    p: &Progress,
    n_avg: usize,
    hardware: bool,
) -> Result<[(&'static str, Table, PlotSpec); 2], EvalError> {
    let mut curve = if hardware {
        Table::new(
            [
                "walking_time_h",
                "average_walk_s",
                "longest_walk_s",
                "dead_time_h",
            ],
            Vec::new(),
        )?
    } else {
        Table::new(
            ["learning_time_h", "average_walk_s", "longest_walk_s"],
            Vec::new(),
        )?
    };
    // With foot placement on, Figure 24 also says how often it acts and how much (its
    // columns only then, so the paper's architecture keeps its figure as it was).
    let foot_placement = p.rows.iter().any(|r| r.foot_placement.is_some());
    let mut columns = vec![
        "learning_time_h",
        "posture_intervention_fraction",
        "episode_posture_intervention_fraction",
    ];
    if foot_placement {
        columns.extend([
            "episode_foot_placement_fraction",
            "episode_foot_placement_mean_abs_change_m",
        ]);
    }
    let mut posture = Table::new(columns, Vec::new())?;
    let (mut longest, mut dead) = (0.0f64, 0.0);
    for (i, row) in p.rows.iter().enumerate() {
        longest = longest.max(row.walk_s);
        dead += row.dead_time_s;
        let tail = &p.rows[(i + 1).saturating_sub(n_avg)..=i];
        let avg = tail.iter().map(|r| r.walk_s).sum::<f64>() / tail.len() as f64;
        let frac = tail
            .iter()
            .map(|r| r.posture_fraction * r.walk_s)
            .sum::<f64>()
            / tail.iter().map(|r| r.walk_s).sum::<f64>().max(1e-9);
        let t_h = row.end_s / 3600.0;
        if hardware {
            curve.push_row(vec![t_h, avg, longest, dead / 3600.0])?;
        } else {
            curve.push_row(vec![t_h, avg, longest])?;
        }
        let mut cells = vec![t_h, frac, row.posture_fraction];
        if foot_placement {
            let (share, size) = row.foot_placement.unwrap_or((0.0, 0.0));
            cells.extend([share, size]);
        }
        posture.push_row(cells)?;
    }
    let (name, title, x) = if hardware {
        (
            "fig14",
            "Figure 14: learning curve on the robot",
            "walking time (h)",
        )
    } else {
        (
            "fig13",
            "Figure 13: CPG learning curve (simulator)",
            "learning time (simulated h)",
        )
    };
    let curve_spec = PlotSpec::new(
        title,
        x,
        vec![Panel::new("walk time (s)").series(&["average_walk_s", "longest_walk_s"])],
    );
    let series: &[&str] = if foot_placement {
        &[
            "posture_intervention_fraction",
            "episode_foot_placement_fraction",
        ]
    } else {
        &["posture_intervention_fraction"]
    };
    let posture_spec = PlotSpec::new(
        format!("Figure 24: posture constraint intervention frequency (average of the last {n_avg} episodes)"),
        "learning time (h)",
        vec![Panel::new("fraction of control periods").series(series)],
    );
    Ok([(name, curve, curve_spec), ("fig24", posture, posture_spec)])
}
