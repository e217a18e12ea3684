//! The table of `bench`'s and `ablate`'s runs. One run start to end, and what its final
//! controller does frozen, is `biped_run::outcome`'s; this writes the runs as CSV and
//! markdown.
//!
//! Not a command: `bench` and `ablate` share it, and it imports no command module.

use crate::output::OutDir;
use anyhow::Result;
use biped_report::Table;
pub use biped_run::RunResult;

/// `biped_run::learn_once`, stopped by SIGINT or SIGTERM at the next control period (the
/// sweep keeps the finished runs).
pub fn learn_once(
    name: &str,
    scenario: &biped_control::Scenario,
    seed: u64,
    max_sim_hours: f64,
    robustness_episodes: u64,
) -> Result<RunResult> {
    Ok(biped_run::learn_once(
        name,
        scenario,
        seed,
        max_sim_hours,
        robustness_episodes,
        crate::signal::flag(),
    )?)
}

/// The table of runs, as CSV columns (booleans as 0/1, missing values as NaN) and markdown.
pub fn write_runs(out: &OutDir, name: &str, runs: &[RunResult]) -> Result<()> {
    let mut table = Table::new(
        [
            "run",
            "seed",
            "learned",
            "learned_first",
            "sim_hours_to_learn",
            "continue_sim_hours",
            "sim_hours",
            "wall_seconds",
            "pretrain_wall_seconds",
            "episodes",
            "longest_walk_s",
            "first_episodes_average_walk_s",
            "shortest_confirmation_walk_s",
            "cost_of_transport",
            "obstacle_hits_per_step",
            "peak_current_a",
            "robustness_pass_fraction",
        ],
        Vec::new(),
    )?;
    let mut md = String::from(
        "| variant | seed | learned | sim hours to learn | wall s | episodes | longest walk s | \
         confirmation walks s | cost of transport | obstacle hits per step | robustness |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let or_nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let or_dash =
        |x: Option<f64>, digits: usize| x.map_or("-".to_string(), |v| format!("{v:.digits$}"));
    for (i, r) in runs.iter().enumerate() {
        let shortest = r.confirmation_walks_s.iter().copied().reduce(f64::min);
        table.push_row(vec![
            i as f64,
            r.seed as f64,
            r.learned as u8 as f64,
            r.learned_first as u8 as f64,
            or_nan(r.sim_hours_to_learn),
            r.continue_sim_hours,
            r.sim_hours,
            r.wall_seconds,
            r.pretrain_wall_seconds,
            r.episodes as f64,
            r.longest_walk_s,
            r.first_episodes_average_walk_s,
            or_nan(shortest),
            or_nan(r.cost_of_transport),
            or_nan(r.obstacle_hits_per_step),
            r.peak_current_a,
            or_nan(r.robustness_pass_fraction),
        ])?;
        let walks: Vec<String> = r
            .confirmation_walks_s
            .iter()
            .map(|w| format!("{w:.1}"))
            .collect();
        md.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} | {} | {:.1} | {} | {} | {} | {} |\n",
            r.variant,
            r.seed,
            match (r.learned, r.learned_first) {
                (true, _) => "yes",
                (false, true) => "first only",
                (false, false) => "no",
            },
            or_dash(r.sim_hours_to_learn, 3),
            r.wall_seconds,
            r.episodes,
            r.longest_walk_s,
            walks.join(", "),
            or_dash(r.cost_of_transport, 2),
            or_dash(r.obstacle_hits_per_step, 3),
            or_dash(r.robustness_pass_fraction, 3),
        ));
    }
    out.csv(&format!("{name}.csv"), &table)?;
    out.write(&format!("{name}.md"), md.as_bytes())?;
    out.json(&format!("{name}.json"), runs)?;
    Ok(())
}
