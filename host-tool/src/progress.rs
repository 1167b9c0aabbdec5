//! Progress of long work: a bar on stderr when it is a terminal, nothing
//! when it is piped or the work is short.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Work of fewer steps than this shows no bar.
const WORTH_SHOWING: u64 = 20_000;

/// A bar, or nothing.
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// No bar.
    pub fn none() -> Self {
        Self(None)
    }

    /// A bar of `total` steps labelled `label`, if the work is long and
    /// stderr a terminal (indicatif draws nothing elsewhere).
    pub fn new(label: &str, total: u64) -> Self {
        if total < WORTH_SHOWING {
            return Self::none();
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        if bar.is_hidden() {
            return Self::none();
        }
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_message(label.to_string());
        Self(Some(bar))
    }

    /// `steps` more done.
    pub fn advance(&self, steps: u64) {
        if let Some(bar) = &self.0 {
            bar.inc(steps);
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = self.0.take() {
            bar.finish_and_clear();
        }
    }
}
