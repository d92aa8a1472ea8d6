//! When a run writes: its snapshots (VTU fields and crack surfaces) and the rows of its time series
//! each keep a schedule of their own, by step count or by simulated time.
//!
//! A schedule by time writes at the first step at or after each multiple of its interval, so a
//! snapshot asked for at 1 ms lands within one step after 1 ms, never before it, and the error
//! does not grow along the run (rounding the interval to a whole number of steps would drift by
//! the rounding at every output). The first (t = 0) and last steps are always written; a last
//! step that is also due is written once.

/// When something is written during a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Schedule {
    /// Every this many steps.
    Steps(u64),
    /// At the first step at or after each multiple of `interval` (s), at the step `dt` (s).
    Time { interval: f64, dt: f64 },
}

/// Outputs over a run that asks for no schedule.
pub const DEFAULT_COUNT: u64 = 20;

/// Relative slack on a multiple of the interval: a step at 0.999 999 999 of it counts as at it
/// (a step time is a product of rounded floats).
const SLACK: f64 = 1e-9;

impl Schedule {
    /// The schedule of `every` steps or of `interval` seconds at the step `dt`; with neither,
    /// [`DEFAULT_COUNT`] outputs over `total` steps.
    pub fn new(every: Option<u64>, interval: Option<f64>, dt: f64, total: u64) -> Self {
        match (every, interval) {
            (Some(n), _) => Schedule::Steps(n.max(1)),
            (None, Some(interval)) => Schedule::Time { interval, dt },
            (None, None) => Schedule::Steps((total / DEFAULT_COUNT).max(1)),
        }
    }

    /// How many intervals have passed by step `s`.
    fn passed(interval: f64, dt: f64, s: u64) -> f64 {
        (s as f64 * dt / interval + SLACK).floor()
    }

    /// Whether step `s` (≥ 1) is one this schedule writes at (the last step aside).
    pub fn due(&self, s: u64) -> bool {
        match *self {
            Schedule::Steps(n) => s.is_multiple_of(n.max(1)),
            Schedule::Time { interval, dt } => {
                s >= 1 && Self::passed(interval, dt, s) > Self::passed(interval, dt, s - 1)
            }
        }
    }

    /// How many times a run of `total` steps writes, the first and last steps included.
    pub fn count(&self, total: u64) -> u64 {
        let due = match *self {
            Schedule::Steps(n) => total / n.max(1),
            Schedule::Time { interval, dt } => {
                let k = Self::passed(interval, dt, total);
                if k.is_finite() { k as u64 } else { u64::MAX }
            }
        };
        let last_due = total > 0 && self.due(total);
        due.saturating_add(1)
            .saturating_add(u64::from(!last_due && total > 0))
    }

    /// Whether the schedule is one a run makes (a checkpoint's, read back).
    pub fn is_valid(&self) -> bool {
        match *self {
            Schedule::Steps(n) => n > 0,
            Schedule::Time { interval, dt } => {
                interval.is_finite() && interval > 0.0 && dt.is_finite() && dt > 0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Schedule;

    fn steps_written(s: Schedule, total: u64) -> Vec<u64> {
        (1..=total).filter(|&k| s.due(k) || k == total).collect()
    }

    #[test]
    fn a_time_schedule_writes_at_the_first_step_at_or_after_each_multiple_without_drift() {
        // 1 ms at a step of 0.081 ms: 12.35 steps an interval; rounding to 12 steps would put
        // the twentieth snapshot at 19.4 ms
        let dt = 8.1e-5;
        let s = Schedule::Time { interval: 1e-3, dt };
        let total = (0.02f64 / dt).ceil() as u64;
        let at = steps_written(s, total);
        assert_eq!(at.len(), 20, "{at:?}");
        for (k, &step) in at.iter().enumerate() {
            let t = step as f64 * dt;
            let asked = (k + 1) as f64 * 1e-3;
            assert!(
                t >= asked * (1.0 - 1e-9) && t < asked + dt,
                "{k}: {t} for {asked}"
            );
        }
        // the end time a multiple of the interval: the last snapshot is the due one, once
        assert_eq!(s.count(total), 21);
    }

    #[test]
    fn an_interval_that_is_a_whole_number_of_steps_lands_on_its_steps() {
        let s = Schedule::Time {
            interval: 0.3,
            dt: 0.1,
        };
        assert_eq!(steps_written(s, 10), vec![3, 6, 9, 10]);
        assert_eq!(s.count(10), 5);
        let n = Schedule::Steps(4);
        assert_eq!(steps_written(n, 10), vec![4, 8, 10]);
        assert_eq!(n.count(10), 4);
        assert_eq!(n.count(8), 3);
    }

    #[test]
    fn schedules_a_run_cannot_make_are_invalid() {
        assert!(!Schedule::Steps(0).is_valid());
        for (interval, dt) in [
            (0.0, 1.0),
            (-1.0, 1.0),
            (f64::NAN, 1.0),
            (1.0, 0.0),
            (1.0, f64::INFINITY),
        ] {
            assert!(!Schedule::Time { interval, dt }.is_valid());
        }
        assert!(Schedule::new(None, None, 1.0, 100) == Schedule::Steps(5));
    }
}
