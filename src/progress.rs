//! Progress bars on stderr (indicatif), hidden when stderr is not a terminal or with --quiet.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar of `len` steps with a message; hidden when `quiet`.
pub fn bar(len: u64, template: &str, quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(
        Some(len),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    let style = ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    pb.set_style(style);
    pb
}

/// The phases of pre-training, one bar each, fed by the library's progress callback.
pub struct PhaseBars {
    quiet: bool,
    current: Option<(String, ProgressBar)>,
}

impl PhaseBars {
    pub fn new(quiet: bool) -> Self {
        PhaseBars {
            quiet,
            current: None,
        }
    }

    /// Report `fraction` done of phase `name`.
    pub fn update(&mut self, name: &str, fraction: f64) {
        let same = self.current.as_ref().is_some_and(|(n, _)| n == name);
        if !same {
            if let Some((_, pb)) = self.current.take() {
                pb.finish();
            }
            let pb = bar(
                1000,
                &format!("pretrain {name:<8} [{{bar:40}}] {{percent:>3}}% {{elapsed}}"),
                self.quiet,
            );
            self.current = Some((name.to_string(), pb));
        }
        if let Some((_, pb)) = &self.current {
            pb.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }

    pub fn finish(&mut self) {
        if let Some((_, pb)) = self.current.take() {
            pb.finish();
        }
    }
}
