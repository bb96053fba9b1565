//! The joint angle a logged count stands for at its sample time.
//!
//! A count is a cell of the encoder's position, `[b_c, b_c + r)` with r the resolution
//! (1 / |counts_per_rad|). The sample time is the kernel timestamp of the last edge applied, when
//! an edge came since the previous tick, else the read time (`LegJoints::sample_offset_nanos`). So:
//! - after an edge the shaft was **on a boundary**: the one entered going up is the cell's lower
//!   end, the one entered going down its upper end, a whole count apart for the same count;
//! - without an edge it was **somewhere in the cell**: its centre is the best estimate.
//!
//! Taken as `counts / counts_per_rad` (the cell's lower end), every sample while moving down is one
//! count below the shaft and every sample moving up exact: an error of ±½ count that follows
//! sign(q̇), which a model fit reads as a lead of ½·r/|q̇| (0.5 ms at 2 rad/s, 2 mrad counts) — the
//! size of the actuation delay it is trying to find. Relative to the cell's centre C:
//!
//! ```text
//! q = C − r/2   the last edge moved the angle up (the count rose since the previous tick)
//! q = C + r/2   the last edge moved it down (the count fell)
//! q = C         no edge since the previous tick, or the count came back to where it was
//! ```
//!
//! The same holds in every decoding mode and with `encoder_inverted` (the count is always a cell
//! of the joint angle). Where C lies against `counts / counts_per_rad` does depend on them (x4
//! counts ⌊p⌋, x2 and x1 are centred differently, an inverted encoder's cells are closed at the
//! other end), so C is taken as `counts / counts_per_rad`: a constant offset of at most one count
//! for the whole recording, which the zero pose at start leaves open anyway.
//!
//! What is left: a reversal within one tick (up two counts, down one) is read as the count's net
//! direction, and an edge exactly at the read time as no edge: both rare at the loop rates used.

/// Angles at each tick's sample time, rad, from one joint's `counts`, whether an edge came in each
/// tick (`sample_time != log_time`), and the calibration's `counts_per_rad`.
pub fn sampled_angles_rad(
    counts: &[i64],
    edge_in_tick: impl Fn(usize) -> bool,
    counts_per_rad: f64,
) -> Vec<f64> {
    sampled_angles_rad_after(None, counts, edge_in_tick, counts_per_rad)
}

/// As [`sampled_angles_rad`] for ticks that follow one whose count was `previous` (a block of a
/// recording read in blocks; `None` for the first tick of the recording).
pub fn sampled_angles_rad_after(
    previous: Option<i64>,
    counts: &[i64],
    edge_in_tick: impl Fn(usize) -> bool,
    counts_per_rad: f64,
) -> Vec<f64> {
    let half_count_rad = 0.5 / counts_per_rad.abs();
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            let centre = c as f64 / counts_per_rad;
            let before = match k.checked_sub(1) {
                Some(prev) => Some(counts[prev]),
                None => previous,
            };
            let moved = match before {
                Some(before) if edge_in_tick(k) => centre - before as f64 / counts_per_rad,
                _ => 0.0,
            };
            if moved > 0.0 {
                centre - half_count_rad
            } else if moved < 0.0 {
                centre + half_count_rad
            } else {
                centre
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EncoderDecoding;

    /// Counts (`decoding` of the ×4 position, negated when inverted, as the recorder logs them)
    /// of a shaft swept up then down through several cells, read when each boundary is crossed
    /// and once between crossings: the angles must be the shaft's own at the edges, and within
    /// half a count between them, up to one constant offset.
    fn sweep(decoding: EncoderDecoding, inverted: bool) {
        let per_cycle = f64::from(decoding.counts_per_cycle());
        let x4_per_count = 4.0 / per_cycle;
        let counts_per_rad = 500.0 / x4_per_count; // 500 ×4 counts per rad
        let sign = if inverted { -1.0 } else { 1.0 };
        // Positions in ×4 counts: boundaries of this mode's counts, and midpoints between.
        // x4 counts change at integer p, x2 and x1 at p ≡ 1 (mod 2 and mod 4).
        let first = if decoding == EncoderDecoding::X4 {
            0.0
        } else {
            1.0
        };
        let boundaries: Vec<f64> = (0..12).map(|b| first + b as f64 * x4_per_count).collect();
        let mut positions = Vec::new(); // (×4 position, at an edge)
        let eps = 1e-9;
        // The wired position p moves opposite to the joint when inverted: sweep p up then down.
        for &b in &boundaries {
            positions.push((b + eps, true));
            positions.push((b + 0.5 * x4_per_count, false));
        }
        for &b in boundaries.iter().rev() {
            positions.push((b - eps, true));
            positions.push((b - 0.5 * x4_per_count, false));
        }
        let counts: Vec<i64> = positions
            .iter()
            .map(|&(p, _)| sign as i64 * decoding.counts_at(p))
            .collect();
        let edges: Vec<bool> = positions.iter().map(|&(_, e)| e).collect();
        let q = sampled_angles_rad(&counts, |k| edges[k], counts_per_rad);
        // The joint angle of ×4 position p: sign·p/500.
        let truth: Vec<f64> = positions.iter().map(|&(p, _)| sign * p / 500.0).collect();
        let offset = q[2] - truth[2];
        let count_rad = 1.0 / counts_per_rad;
        for k in 2..q.len() {
            let error = q[k] - truth[k] - offset;
            let bound = if edges[k] {
                1e-6
            } else {
                0.5 * count_rad + 1e-6
            };
            assert!(
                error.abs() <= bound,
                "{decoding} inverted {inverted}: sample {k} (edge {}) off by {error:e} rad",
                edges[k]
            );
        }
        assert!(
            offset.abs() <= count_rad + 1e-9,
            "constant offset {offset:e}"
        );
    }

    #[test]
    fn edge_samples_are_the_boundary_crossed_in_every_mode_and_direction() {
        for decoding in [
            EncoderDecoding::X4,
            EncoderDecoding::X2,
            EncoderDecoding::X1,
        ] {
            for inverted in [false, true] {
                sweep(decoding, inverted);
            }
        }
    }

    #[test]
    fn the_count_alone_is_a_count_off_going_down() {
        // Regression: counts / counts_per_rad put every downward edge a whole count below the
        // shaft (and upward ones exact): the sign(q̇)-following error that read as a lead.
        let counts = [0, 1, 2, 1, 0];
        let q = sampled_angles_rad(&counts, |_| true, 1.0);
        let plain: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
        // Shaft on boundaries 1, 2 (up) then 2, 1 (down): the same boundary, the same angle.
        assert_eq!(q[2], q[3], "boundary 2 crossed up and down");
        assert_ne!(plain[2], plain[3], "the plain count differs by one there");
        assert_eq!(q[1], q[4], "boundary 1 crossed up and down");
    }

    #[test]
    fn angles_converted_in_blocks_are_the_angles_converted_whole() {
        let counts: Vec<i64> = (0..40).map(|k: i64| (k * 7 % 11) - (k / 3)).collect();
        let edges: Vec<bool> = (0..40).map(|k| k % 3 != 1).collect();
        let whole = sampled_angles_rad(&counts, |k| edges[k], 100.0);
        for cut in [1, 13, 39] {
            let mut blocks = sampled_angles_rad(&counts[..cut], |k| edges[k], 100.0);
            blocks.extend(sampled_angles_rad_after(
                Some(counts[cut - 1]),
                &counts[cut..],
                |k| edges[cut + k],
                100.0,
            ));
            assert_eq!(blocks, whole, "cut at {cut}");
        }
        // An edge in the block's first tick is read against the count before it.
        let after = sampled_angles_rad_after(Some(4), &[5], |_| true, 1.0);
        assert_eq!(after, [4.5]);
    }
}
