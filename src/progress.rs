//! What a run shows while it runs: a [`Status`] about every half second of wall time, handed to a
//! hook — the terminal's live line ([`TerminalLine`]), a Python callback — that may stop the run.
//! The hook is looked at once a step (one clock read); the status is built only when it is due.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How often, in wall time, a running run reports its status.
pub const STATUS_EVERY: Duration = Duration::from_millis(500);

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// Steps taken and planned.
    pub step: u64,
    pub total: u64,
    /// Simulated time (s) now and at the end.
    pub time: f64,
    pub end_time: f64,
    /// Wall time since this run (or resume) started (s).
    pub wall_s: f64,
    /// Steps per second of wall time since this run started.
    pub steps_per_s: f64,
    /// Wall time still to go at that rate (s; infinite before the first step).
    pub eta_s: f64,
    /// The first injection's fluid pressure (Pa), when the model injects into fractures.
    pub injection_pressure: Option<f64>,
    /// Broken joints now.
    pub broken_joints: usize,
    /// The last status of a run that reached its end.
    pub done: bool,
}

/// Decides when a status is due: at most one every [`STATUS_EVERY`], and always the last.
pub(crate) struct Clock {
    start: Instant,
    last: Instant,
    first_step: u64,
}

impl Clock {
    pub(crate) fn new(first_step: u64) -> Clock {
        let now = Instant::now();
        Clock {
            start: now,
            last: now,
            first_step,
        }
    }

    /// Whether a status is due now (and, if so, the next one half a second later).
    pub(crate) fn due(&mut self) -> bool {
        let now = Instant::now();
        if now.duration_since(self.last) >= STATUS_EVERY {
            self.last = now;
            true
        } else {
            false
        }
    }

    pub(crate) fn status(&self, model: &hfdem_coupling::Model, total: u64, done: bool) -> Status {
        let step = model.integrator.steps;
        let wall_s = self.start.elapsed().as_secs_f64();
        let taken = step.saturating_sub(self.first_step) as f64;
        let steps_per_s = if wall_s > 0.0 { taken / wall_s } else { 0.0 };
        let left = total.saturating_sub(step) as f64;
        Status {
            step,
            total,
            time: model.time(),
            end_time: total as f64 * model.dt(),
            wall_s,
            steps_per_s,
            eta_s: if left == 0.0 {
                0.0
            } else if steps_per_s > 0.0 {
                left / steps_per_s
            } else {
                f64::INFINITY
            },
            injection_pressure: model
                .fracture
                .as_ref()
                .filter(|f| !f.injection_dof.is_empty())
                .map(|f| f.injection_pressure()),
            broken_joints: model.joints.as_ref().map_or(0, |j| j.broken_count()),
            done,
        }
    }
}

/// `h:mm:ss` (or `m:ss` under an hour; `--` when not finite).
pub fn clock_text(s: f64) -> String {
    if !s.is_finite() || s < 0.0 {
        return "--".into();
    }
    let s = s.round() as u64;
    let (h, m, sec) = (s / 3600, s / 60 % 60, s % 60);
    if h > 0 {
        format!("{h}:{m:02}:{sec:02}")
    } else {
        format!("{m}:{sec:02}")
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "t {:.4e} / {:.4e} s ({:.1} %) · step {}/{} · {:.0} steps/s · ETA {}",
            self.time,
            self.end_time,
            if self.total > 0 {
                100.0 * self.step as f64 / self.total as f64
            } else {
                100.0
            },
            self.step,
            self.total,
            self.steps_per_s,
            clock_text(self.eta_s)
        )?;
        if let Some(p) = self.injection_pressure {
            write!(f, " · injection {:.3} MPa", p / 1e6)?;
        }
        write!(f, " · {} broken", self.broken_joints)
    }
}

/// The live status line on a terminal (stderr), redrawn in place at each status; nothing when
/// stderr is not a terminal (a log file, a pipe, CI).
pub struct TerminalLine {
    bar: indicatif::ProgressBar,
}

impl TerminalLine {
    /// The line, if stderr is a terminal.
    pub fn new() -> Option<TerminalLine> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let bar = indicatif::ProgressBar::with_draw_target(
            None,
            indicatif::ProgressDrawTarget::stderr_with_hz(4),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template("{msg}") {
            bar.set_style(style);
        }
        Some(TerminalLine { bar })
    }

    pub fn show(&self, s: &Status) {
        self.bar.set_message(s.to_string());
    }

    /// Clears the line (the run's summary follows).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// Leaves the last line standing (the run stopped; its error follows).
    pub fn abandon(&self) {
        self.bar.abandon();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_text_reads_as_a_clock() {
        assert_eq!(clock_text(0.4), "0:00");
        assert_eq!(clock_text(61.0), "1:01");
        assert_eq!(clock_text(3725.0), "1:02:05");
        assert_eq!(clock_text(f64::INFINITY), "--");
    }
}
