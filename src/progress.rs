//! The run's progress bar: simulated time, percent done, steps per second and time left, drawn on
//! standard error when it is a terminal, and nowhere else (a pipe or a log file gets the OpenFOAM-style
//! log only, byte for byte as without the bar). Log lines go through [`Progress::println`], which
//! lifts the bar while the line is written so the two never tear.
//!
//! A leaf module (indicatif only): the time loops take a `&Progress` and call [`Progress::step`].

use std::cell::Cell;
use std::io::Write;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Positions of the bar from start to end time.
const TICKS: u64 = 10_000;

/// A run's progress bar (hidden when standard error is not a terminal).
pub struct Progress {
    bar: ProgressBar,
    start: Cell<f64>,
    end: Cell<f64>,
    steps: Cell<u64>,
    clock: Instant,
}

impl Default for Progress {
    fn default() -> Self {
        Progress::new()
    }
}

impl Progress {
    /// A bar on standard error, drawn only if it is a terminal.
    pub fn new() -> Progress {
        Progress::with_target(ProgressDrawTarget::stderr())
    }

    /// A bar that never draws (library callers, tests).
    pub fn hidden() -> Progress {
        Progress::with_target(ProgressDrawTarget::hidden())
    }

    fn with_target(target: ProgressDrawTarget) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(TICKS), target);
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} [{bar:30}] {percent:>3}% {msg} | {elapsed} elapsed, {eta} left",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress {
            bar,
            start: Cell::new(0.0),
            end: Cell::new(0.0),
            steps: Cell::new(0),
            clock: Instant::now(),
        }
    }

    /// True when the bar is drawn.
    pub fn is_visible(&self) -> bool {
        !self.bar.is_hidden()
    }

    /// Sets the run's simulated time range (s).
    pub fn begin(&self, start: f64, end: f64) {
        self.start.set(start);
        self.end.set(end);
        self.bar.set_position(0);
        self.bar.set_message(format!("t = {start}"));
    }

    /// Records a finished step at simulated time `t` (s).
    pub fn step(&self, t: f64) {
        self.steps.set(self.steps.get() + 1);
        if self.bar.is_hidden() {
            return;
        }
        let (a, b) = (self.start.get(), self.end.get());
        let f = if b > a {
            ((t - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.bar.set_position((f * TICKS as f64).round() as u64);
        let rate = self.steps.get() as f64 / self.clock.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_message(format!(
            "t = {t:.6} s of {b}, step {} ({rate:.1}/s)",
            self.steps.get()
        ));
    }

    /// Writes a log line to standard output (a closed pipe is ignored: `| head` must not stop a
    /// run).
    pub fn println(&self, s: &str) {
        if self.bar.is_hidden() {
            let _ = writeln!(std::io::stdout(), "{s}");
        } else {
            self.bar.suspend(|| {
                let _ = writeln!(std::io::stdout(), "{s}");
            });
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hidden_bar_counts_steps_and_draws_nothing() {
        let p = Progress::hidden();
        p.begin(0.0, 1.0);
        p.step(0.5);
        p.step(1.0);
        assert!(!p.is_visible());
        assert_eq!(p.steps.get(), 2);
    }
}
