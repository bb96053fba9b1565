//! Where the analysis cuts the recording (`engine.rs`): into segments of whole prediction
//! windows, gone through one after the other, so that what it holds at a time is a segment's
//! ticks and prediction, not the recording's.
//!
//! A segment's windows cover its ticks `a..b`; the columns around them, its view `lo..hi`, also
//! hold what the windows and the diagnosis read past those ticks, so that every figure is the
//! one a pass over the whole recording gives:
//!
//! ```text
//! lo ≤ a − MARGIN_TICKS, with t_lo < t_a − DUTY_SHIFT_SECS and t_lo + δ ≤ t_a (the duty acting
//!                            at the first window's start); the largest such lo, or 0
//! hi = b + MARGIN_TICKS      (or the recording's end)
//! ```
//!
//! (Each condition in the form its reader evaluates it, so rounding cannot tell them apart.)
//! A segment holds whole windows up to at least [`SEGMENT_TICKS`] ticks, or the rest of the
//! recording; it ends where the next window starts.

use crate::diagnosis::{DUTY_SHIFT_SECS, REACH_TICKS};

/// A segment holds whole windows up to at least this many ticks (65 s at 1 kHz), or the rest
/// of the recording: large enough that the two cores share its windows evenly, and that the
/// diagnosis's shift (its first 1000 samples) is taken from the first segment alone.
pub const SEGMENT_TICKS: usize = 1 << 16;

/// Ticks read on either side of a segment's own: the diagnosis's differences reach
/// [`REACH_TICKS`].
pub const MARGIN_TICKS: usize = REACH_TICKS + 6;

/// Whether a view from tick `lo` holds what the segment from tick `a` reads before it, with an
/// actuation delay of `delay_secs` (the module doc).
pub fn reaches(times: &[f64], lo: usize, a: usize, delay_secs: f64) -> bool {
    a - lo >= MARGIN_TICKS
        && times[lo] < times[a] - DUTY_SHIFT_SECS
        && times[lo] + delay_secs <= times[a]
}

/// The first tick of the view of the segment from tick `a`: the last tick that [`reaches`], or
/// 0 (of `times`) when none does.
pub fn view_start(times: &[f64], a: usize, delay_secs: f64) -> usize {
    let mut lo = a.saturating_sub(MARGIN_TICKS);
    while lo > 0 && !reaches(times, lo, a, delay_secs) {
        lo -= 1;
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_view_reaches_past_the_delay_and_the_duty_shift_and_no_further() {
        // At 1 kHz a delay of 30 ms reaches past the margin's ticks.
        let times: Vec<f64> = (0..2_000).map(|k| k as f64 * 1e-3).collect();
        let a = 1_000;
        for (delay_secs, back) in [(0.0, MARGIN_TICKS), (0.002, MARGIN_TICKS), (0.03, 30)] {
            let lo = view_start(&times, a, delay_secs);
            assert_eq!(a - lo, back, "delay {delay_secs}");
            assert!(reaches(&times, lo, a, delay_secs));
            assert!(!reaches(&times, lo + 1, a, delay_secs));
            assert!(times[lo] < times[a] - DUTY_SHIFT_SECS);
            assert!(times[lo] + delay_secs <= times[a]);
        }
        // Near the start the view starts at the recording's first tick.
        assert_eq!(view_start(&times, 10, 0.0), 0);
        assert_eq!(view_start(&times, 25, 0.03), 0);
    }
}
