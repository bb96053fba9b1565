//! The rows the viewer draws, kept as the segments are analysed, so that `--save` and the
//! viewer hold a bounded number of rows however long the recording (`engine.rs` drops each
//! segment's ticks once summed).
//!
//! Each series keeps the rows whose key is a multiple of its stride. The stride starts at 1
//! and doubles whenever the rows kept exceed the series' budget, dropping every other row:
//!
//! ```text
//! stride = the least power of two with ⌈keys / stride⌉ ≤ budget
//! ```
//!
//! which is what a pass over the whole recording would pick, without knowing its length
//! before the end (a file cut off by a crash has no summary to give it). The key is the tick
//! for the plots and the open loop, and the frame for the 3D leg: a frame every n-th tick, as
//! the recorder writes `/tf`.

use minibot_log::JOINT_COUNT;

/// The most rows a plot's entity gets: a line of 600 000 points is more than a screen shows
/// (an hour at 1 kHz thinned to 125 Hz still has ~125 points per second of zoom).
pub const MAX_PLOT_ROWS: usize = 600_000;
/// The open-loop trace drifts slowly: its row budget is this much smaller than the other
/// plots' (it only matters for a model whose open loop stays with an hour's measurement: one
/// that loses it is drawn for ~10 s past that, every tick).
pub const OPEN_LOOP_THINNING: usize = 4;
/// The most frames of the 3D leg: 2.2 h at 50 Hz; a longer recording's leg is drawn at 25 Hz
/// (then 12.5 Hz, …).
pub const MAX_LEG_FRAMES: usize = 400_000;

/// What the viewer needs beyond the analysis's options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewerRowsOptions {
    /// The 3D leg is drawn every this many ticks (the file's `/tf` is written every n-th).
    pub leg_ticks_per_frame: u64,
}

/// Rows at the keys that are multiples of a stride which doubles to stay within a budget (the
/// module doc).
#[derive(Debug, Clone)]
pub struct ThinnedRows<R> {
    budget: usize,
    stride: u64,
    /// The ticks' log times, ns.
    pub log_time_nanos: Vec<i64>,
    pub rows: Vec<R>,
    keys: Vec<u64>,
}

impl<R> ThinnedRows<R> {
    pub fn new(budget: usize) -> Self {
        Self {
            budget: budget.max(1),
            stride: 1,
            log_time_nanos: Vec::new(),
            rows: Vec::new(),
            keys: Vec::new(),
        }
    }

    /// The stride the rows are kept at now.
    #[cfg(test)]
    pub fn stride(&self) -> u64 {
        self.stride
    }

    /// Keeps the row at `key` (rising from one call to the next) if its key is a multiple of
    /// the stride (`row` is called only then); doubles the stride while the rows exceed the
    /// budget.
    pub fn push(&mut self, key: u64, log_time_nanos: i64, row: impl FnOnce() -> R) {
        if !key.is_multiple_of(self.stride) {
            return;
        }
        self.keys.push(key);
        self.log_time_nanos.push(log_time_nanos);
        self.rows.push(row());
        while self.rows.len() > self.budget {
            self.stride *= 2;
            let stride = self.stride;
            let rows = std::mem::take(&mut self.rows);
            let log_times = std::mem::take(&mut self.log_time_nanos);
            let keys = std::mem::take(&mut self.keys);
            for ((key, log_time), row) in keys.into_iter().zip(log_times).zip(rows) {
                if key.is_multiple_of(stride) {
                    self.keys.push(key);
                    self.log_time_nanos.push(log_time);
                    self.rows.push(row);
                }
            }
        }
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// The keys of the rows kept.
    pub fn keys(&self) -> &[u64] {
        &self.keys
    }
}

/// A plot row: every joint's measured and k-step predicted angle, rad, and duty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotRow {
    pub measured_q_rad: [f64; JOINT_COUNT],
    pub predicted_q_rad: [f64; JOINT_COUNT],
    pub duty: [f32; JOINT_COUNT],
}

/// A frame of the 3D leg: the measured and the k-step predicted angles, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegRow {
    pub measured_q_rad: [f64; JOINT_COUNT],
    pub predicted_q_rad: [f64; JOINT_COUNT],
}

/// The open loop as far as it was predicted (`OpenLoopExtent::Drawn`).
#[derive(Debug, Clone)]
pub struct DrawnOpenLoop {
    /// Its angles, rad.
    pub rows: ThinnedRows<[f64; JOINT_COUNT]>,
    /// The ticks predicted, and the last one's time from the first tick's, s.
    pub ticks: usize,
    pub last_secs: Option<f64>,
}

impl DrawnOpenLoop {
    pub fn new() -> Self {
        Self {
            rows: ThinnedRows::new(MAX_PLOT_ROWS / OPEN_LOOP_THINNING),
            ticks: 0,
            last_secs: None,
        }
    }

    /// The prediction `q_rad` of tick `k`.
    pub fn push(&mut self, k: usize, t_secs: f64, log_time_nanos: i64, q_rad: [f64; JOINT_COUNT]) {
        self.ticks += 1;
        self.last_secs = Some(t_secs);
        self.rows.push(k as u64, log_time_nanos, || q_rad);
    }
}

impl Default for DrawnOpenLoop {
    fn default() -> Self {
        Self::new()
    }
}

/// What the viewer draws of an analysis.
#[derive(Debug, Clone)]
pub struct ViewerRows {
    /// The joint plots and the duties.
    pub plots: ThinnedRows<PlotRow>,
    /// The 3D leg, keyed by frame.
    pub leg: ThinnedRows<LegRow>,
    pub open_loop: DrawnOpenLoop,
    leg_ticks_per_frame: u64,
}

impl ViewerRows {
    pub fn new(options: ViewerRowsOptions) -> Self {
        Self {
            plots: ThinnedRows::new(MAX_PLOT_ROWS),
            leg: ThinnedRows::new(MAX_LEG_FRAMES),
            open_loop: DrawnOpenLoop::new(),
            leg_ticks_per_frame: options.leg_ticks_per_frame.max(1),
        }
    }

    /// Tick `k` (logged at `log_time_nanos`): `row` gives its plot row, asked for only when a
    /// plot or the leg keeps it.
    pub fn push_tick(&mut self, k: usize, log_time_nanos: i64, row: impl Fn() -> PlotRow) {
        let k = k as u64;
        self.plots.push(k, log_time_nanos, &row);
        if !k.is_multiple_of(self.leg_ticks_per_frame) {
            return;
        }
        self.leg
            .push(k / self.leg_ticks_per_frame, log_time_nanos, || {
                let r = row();
                LegRow {
                    measured_q_rad: r.measured_q_rad,
                    predicted_q_rad: r.predicted_q_rad,
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stride_doubles_to_the_least_power_of_two_within_the_budget() {
        for (n, budget) in [
            (10, 10),
            (11, 10),
            (1000, 7),
            (3_600_000, MAX_PLOT_ROWS),
            (1, 1),
        ] {
            let mut rows = ThinnedRows::new(budget);
            let mut held = 0;
            for k in 0..n {
                rows.push(k, 10 * k as i64, || k);
                held = held.max(rows.len());
            }
            let stride = (0..)
                .map(|p| 1u64 << p)
                .find(|s| n.div_ceil(*s) <= budget as u64)
                .unwrap();
            let expected: Vec<u64> = (0..n).step_by(stride as usize).collect();
            assert_eq!(rows.stride(), stride, "{n} keys, budget {budget}");
            assert_eq!(rows.keys(), expected, "{n} keys, budget {budget}");
            assert_eq!(rows.rows, expected);
            let times: Vec<i64> = expected.iter().map(|&k| 10 * k as i64).collect();
            assert_eq!(rows.log_time_nanos, times);
            assert!(held <= budget, "held {held} rows of budget {budget}");
        }
        // An hour at 1 kHz: every 8th tick, 450 000 rows.
        let n: u64 = 3_600_000;
        let mut rows = ThinnedRows::new(MAX_PLOT_ROWS);
        (0..n).for_each(|k| rows.push(k, 0, || ()));
        assert_eq!((rows.stride(), rows.len()), (8, 450_000));
    }

    #[test]
    fn the_leg_is_drawn_every_nth_tick_and_thinned_by_frames() {
        let mut rows = ViewerRows::new(ViewerRowsOptions {
            leg_ticks_per_frame: 5,
        });
        let row = PlotRow {
            measured_q_rad: [1.0; JOINT_COUNT],
            predicted_q_rad: [2.0; JOINT_COUNT],
            duty: [0.5; JOINT_COUNT],
        };
        for k in 0..500usize {
            rows.push_tick(k, 3 * k as i64, || row);
        }
        assert_eq!(rows.plots.len(), 500);
        let ticks: Vec<i64> = (0..500).step_by(5).map(|k| 3 * k).collect();
        assert_eq!(rows.leg.log_time_nanos, ticks);
        assert_eq!(rows.leg.keys(), (0..100).collect::<Vec<u64>>());
        assert_eq!(rows.leg.rows[0].predicted_q_rad, [2.0; JOINT_COUNT]);
        // Past its budget the leg keeps every second frame: every 10th tick.
        let mut long = ViewerRows::new(ViewerRowsOptions {
            leg_ticks_per_frame: 5,
        });
        let ticks = 5 * (MAX_LEG_FRAMES + 1);
        for k in 0..ticks {
            long.push_tick(k, k as i64, || row);
        }
        assert_eq!(long.leg.len(), MAX_LEG_FRAMES.div_ceil(2) + 1);
        assert!(long.leg.log_time_nanos.iter().all(|t| t % 10 == 0));
    }
}
