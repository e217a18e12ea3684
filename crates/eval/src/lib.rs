//! Evaluation of a learned controller, as a library: what `biped eval`, `biped learn`,
//! `biped pretrain`, `biped figures`, `biped bench` and `biped ablate` measure and draw of the
//! walks and the learning of Benbrahim & Franklin (1997), sections 4.1 and 4.3, without the
//! command line.
//!
//! - [`recording`]: a robot whose true state can be read ([`Observed`], the simulator),
//!   recording its ground truth and stick-figure skeletons for the evaluation (the learner
//!   never sees them), and measuring the gait from them;
//! - [`frozen`]: the checkpoint's controller with learning off, the walk it learned, a walk on
//!   any robot recording the controller's record of every control period, and the
//!   confirmation walks of a run's final controller (cost of transport, obstacle hits), and
//!   the frozen walk's posture on a slope (our figure beside the paper's);
//! - [`summary`]: the figures of frozen walks that the summaries report (average walk, falls,
//!   obstacle hits per step, posture interventions);
//! - [`walk`]: Figures 15-18 and 22-23 (feet, body height, posture of a frozen walk), the
//!   learned side of Figures 19-21 (the commands over one gait period), and the figure of a
//!   walk on the robot;
//! - [`pictures`]: the stick-figure frames of the chronophotographs and the GIF, and how they
//!   are drawn;
//! - [`learning`]: the learning curve (Figure 13 in simulation, 14 on hardware) and the
//!   posture intervention frequency (Figure 24) of section 4.3;
//! - [`algorithms`]: Figures 11 and 25-27 with what ours shows, which need no learning run;
//! - [`columns`]: the column means and extremes the figures' words quote;
//! - [`pretraining`]: Figure 11 (the ideal foot positions of section 4.1) and Figures 19-21 of
//!   a checkpoint's CPG against the ideal gait.
//!
//! It walks robots and builds tables, plots and frames; writing them is the caller's (the
//! `biped` binary writes through its output directory), so nothing here touches the file
//! system, and nothing here prints.

pub mod algorithms;
pub mod columns;
mod error;
pub mod frozen;
pub mod learning;
pub mod pictures;
pub mod pretraining;
pub mod recording;
pub mod summary;
pub mod walk;

pub use error::EvalError;
pub use frozen::{
    checkpoint_controller, checkpoint_schedule, slope_posture_figure, walk_recorded,
    SLOPE_FIGURE_DEG,
};
pub use learning::{first_average, learning_figures};
pub use recording::{Observed, Recording, RecordingSim};
pub use summary::weight_n;
pub use walk::{learned_command_figures, walk_figures, WalkFigure, PLOT_WINDOW_S};

/// A figure's file stem (`fig13`), table and plot.
pub type Figure = (String, biped_report::Table, biped_report::PlotSpec);
