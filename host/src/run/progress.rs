//! Progress reporting: an indicatif bar with simulated time, steps per second and ETA on a
//! terminal; plain log lines every few seconds otherwise (CI logs, pipes); or nothing.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar on a terminal, lines otherwise.
    Auto,
    /// Plain lines on standard error.
    Lines,
    /// Nothing.
    Quiet,
}

const TICKS: u64 = 1000;

/// A live reporter.
#[derive(Debug)]
pub struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    started: Instant,
    last_line: Instant,
    first_step: u64,
}

impl Progress {
    /// Starts reporting for a run that has taken `first_step` steps already.
    pub fn new(mode: ProgressMode, first_step: u64) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (mode == ProgressMode::Auto && terminal).then(|| {
            let b = ProgressBar::new(TICKS);
            let style =
                ProgressStyle::with_template("{bar:40.cyan/blue} {percent:>3}%  {msg}  ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar());
            b.set_style(style);
            b.enable_steady_tick(Duration::from_millis(250));
            b
        });
        let lines = bar.is_none() && mode != ProgressMode::Quiet;
        let now = Instant::now();
        Progress {
            bar,
            lines,
            started: now,
            last_line: now,
            first_step,
        }
    }

    /// Steps per second since the start.
    pub fn rate(&self, steps: u64) -> f64 {
        let s = self.started.elapsed().as_secs_f64();
        if s > 0.0 {
            steps.saturating_sub(self.first_step) as f64 / s
        } else {
            0.0
        }
    }

    /// Reports `fraction` done at simulated `time` and `steps`.
    pub fn update(&mut self, fraction: f64, time: f64, steps: u64) {
        let rate = self.rate(steps);
        if let Some(b) = &self.bar {
            b.set_position((fraction.clamp(0.0, 1.0) * TICKS as f64) as u64);
            b.set_message(format!("t = {time:.4}  step {steps}  {rate:.0} steps/s"));
        } else if self.lines && self.last_line.elapsed() >= Duration::from_secs(5) {
            self.last_line = Instant::now();
            let eta = if fraction > 0.0 {
                self.started.elapsed().as_secs_f64() * (1.0 - fraction) / fraction
            } else {
                f64::NAN
            };
            crate::note!(
                "{:5.1}%  t = {time:.4}  step {steps}  {rate:.0} steps/s  ETA {eta:.0} s",
                100.0 * fraction
            );
        }
    }

    /// Prints a note without breaking the bar.
    pub fn note(&self, text: &str) {
        match &self.bar {
            Some(b) => b.println(text),
            None if self.lines => crate::note!("{text}"),
            None => {}
        }
    }

    /// Removes the bar.
    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
