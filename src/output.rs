//! Where a command's outputs go: a directory holding `scenario.json` (the scenario as run,
//! seed included), `summary.json`, figure CSVs with plots beside them, and checkpoints. Every
//! file is written atomically by `biped_report`, so an interrupted run never leaves half a
//! file, and a failing run leaves what it had completed.

use anyhow::{Context, Result};
use biped_control::Scenario;
use biped_report::{plot_table, PlotSpec, Table};
use std::path::{Path, PathBuf};

pub struct OutDir {
    dir: PathBuf,
}

impl OutDir {
    /// The requested directory, or `results/runs/<command>-<scenario>-seed<N>`; created if
    /// missing.
    pub fn prepare(
        requested: Option<&Path>,
        command: &str,
        scenario: &str,
        seed: u64,
    ) -> Result<OutDir> {
        let dir = match requested {
            Some(d) => d.to_path_buf(),
            None => PathBuf::from("results")
                .join("runs")
                .join(format!("{command}-{scenario}-seed{seed}")),
        };
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
        Ok(OutDir { dir })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    pub fn json<T: serde::Serialize + ?Sized>(&self, name: &str, value: &T) -> Result<()> {
        biped_report::write_json(self.file(name), value)?;
        Ok(())
    }

    /// `scenario.json`: the scenario as run, with the run's seed.
    pub fn scenario(&self, scenario: &Scenario, seed: u64) -> Result<()> {
        let mut s = scenario.clone();
        s.seed = seed;
        self.json("scenario.json", &s)
    }

    pub fn csv(&self, name: &str, table: &Table) -> Result<()> {
        biped_report::write_csv(self.file(name), table)?;
        Ok(())
    }

    /// `name.csv` with every row, and its plot `name.png` of the rows whose first column is
    /// at most `x_max` (a whole walk of dense oscillations does not read as a plot; the
    /// paper's walk figures show 18 s).
    pub fn figure_window(
        &self,
        name: &str,
        table: &Table,
        spec: &PlotSpec,
        x_max: f64,
    ) -> Result<()> {
        self.csv(&format!("{name}.csv"), table)?;
        let window = Table::new(
            table.columns.clone(),
            table
                .rows
                .iter()
                .filter(|r| r[0] <= x_max)
                .cloned()
                .collect(),
        )?;
        if let Some(warning) = plot_table(self.file(&format!("{name}.png")), &window, spec)? {
            eprintln!("warning: {name}.png has no text: {warning}");
        }
        Ok(())
    }

    /// `name.csv` and its plot `name.png`. A missing font only costs the plot its text (the
    /// CSV is the data); the warning is printed once per plot.
    pub fn figure(&self, name: &str, table: &Table, spec: &PlotSpec) -> Result<()> {
        self.figure_window(name, table, spec, f64::INFINITY)
    }
}
