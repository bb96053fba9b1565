//! Boundaries every `interval` of log time, counted from the first tick: where the writer closes a
//! chunk on the virtual clock (`flush_on_log_time`) and where a split recording begins its next
//! part. One rule for both, so a part boundary and a chunk boundary fall the same way.

use std::time::Duration;

pub(super) struct LogTimeGrid {
    interval_nanos: u64,
    /// The next boundary; set by the first tick.
    next_nanos: Option<u64>,
}

impl LogTimeGrid {
    pub fn new(interval: Duration) -> LogTimeGrid {
        LogTimeGrid {
            interval_nanos: (interval.as_nanos() as u64).max(1),
            next_nanos: None,
        }
    }

    /// Whether a tick at `log_time_nanos` is the first at or past the next boundary. The first
    /// tick puts the first boundary one interval after itself; after a gap longer than the
    /// interval there is one boundary, not one per interval skipped.
    pub fn crossed(&mut self, log_time_nanos: u64) -> bool {
        let next = *self
            .next_nanos
            .get_or_insert(log_time_nanos + self.interval_nanos);
        if log_time_nanos < next {
            return false;
        }
        let skipped = (log_time_nanos - next) / self.interval_nanos;
        self.next_nanos = Some(next + (skipped + 1) * self.interval_nanos);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundaries_every_interval_from_the_first_tick() {
        let mut grid = LogTimeGrid::new(Duration::from_secs(1));
        let s = 1_000_000_000;
        assert!(!grid.crossed(5 * s)); // first tick: sets the first boundary at 6 s
        assert!(!grid.crossed(6 * s - 1));
        assert!(grid.crossed(6 * s));
        assert!(!grid.crossed(6 * s + 1));
        // A 3.5 s gap: one boundary, the next one on the grid after it.
        assert!(grid.crossed(10 * s + s / 2));
        assert!(!grid.crossed(11 * s - 1));
        assert!(grid.crossed(11 * s));
    }
}
