//! The `sysid` excitation: what `analyzer fit` needs to tell the drive's gain, back-EMF, friction
//! and inertia apart, in open loop and inside the duty limit.
//!
//! A cycle of [`CYCLE_SECS`]: [`EXCITE_SECS`] of a multisine per joint, then a rest at duty 0
//! (the leg coasts down: friction and inertia without the drive). Successive cycles scale the
//! multisine by [`LEVELS`], so the same speeds are reached at different duties: that separates
//! the gain·(V_s − V_0) of the duty from the gain·k·N·|d| of the back-EMF. Joint j's multisine is
//!
//! ```text
//! d_j(t) = A_j · level · clamp(Σ_m sin(2π·f_m,j·t + φ_m) / √M, −1, 1)
//! f_m,j = HARMONICS[m] · f_j · (1 + 0.13·j),   φ_m = −π·m·(m − 1)/M  (Schroeder phases: low crest)
//! ```
//!
//! with f_j the `--frequency` and A_j the `--amplitude` (≤ the duty limit, which the loop
//! enforces anyway). The 13 % frequency offset between joints keeps their commands uncorrelated.
//! Zero mean and the rests keep the leg swinging about where gravity hangs it.

/// Length of one excitation + rest cycle, s.
pub const CYCLE_SECS: f64 = 5.0;
/// Excitation part of each cycle, s (the rest is duty 0).
pub const EXCITE_SECS: f64 = 4.0;
/// Amplitude scale of successive cycles.
pub const LEVELS: [f64; 4] = [1.0, 0.55, 0.8, 0.35];
/// Multiples of the base frequency in the multisine.
pub const HARMONICS: [f64; 5] = [1.0, 2.0, 3.0, 5.0, 8.0];

/// Duty of joint `joint` at `t_secs` with amplitude `amplitude` and base frequency `frequency_hz`.
pub fn sysid_duty(t_secs: f64, joint: usize, amplitude: f64, frequency_hz: f64) -> f64 {
    if t_secs < 0.0 {
        return 0.0;
    }
    let cycle = (t_secs / CYCLE_SECS).floor();
    let in_cycle = t_secs - cycle * CYCLE_SECS;
    if in_cycle >= EXCITE_SECS {
        return 0.0;
    }
    let level = LEVELS[(cycle as usize) % LEVELS.len()];
    let m_count = HARMONICS.len() as f64;
    let base = frequency_hz * (1.0 + 0.13 * joint as f64);
    let sum: f64 = HARMONICS
        .iter()
        .enumerate()
        .map(|(m, h)| {
            let m = m as f64;
            let phase = -std::f64::consts::PI * m * (m - 1.0) / m_count;
            (std::f64::consts::TAU * h * base * t_secs + phase).sin()
        })
        .sum();
    amplitude * level * (sum / m_count.sqrt()).clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stays_within_the_amplitude_rests_and_changes_level() {
        let a = 0.4;
        let mut peak_by_cycle = [0.0f64; 4];
        for k in 0..20_000 {
            let t = k as f64 * 1e-3;
            for j in 0..3 {
                let d = sysid_duty(t, j, a, 0.5);
                assert!(d.abs() <= a + 1e-12, "t {t} joint {j}: {d}");
                if t % CYCLE_SECS >= EXCITE_SECS {
                    assert_eq!(d, 0.0, "rest at t {t}");
                }
                let c = (t / CYCLE_SECS) as usize % 4;
                peak_by_cycle[c] = peak_by_cycle[c].max(d.abs());
            }
        }
        // Each level reaches most of its amplitude: the excitation is not stuck near zero.
        for (c, peak) in peak_by_cycle.iter().enumerate() {
            assert!(*peak > 0.8 * a * LEVELS[c], "cycle {c}: peak {peak}");
        }
    }

    #[test]
    fn joints_are_not_the_same_signal() {
        let (mut dot, mut n0, mut n1) = (0.0, 0.0, 0.0);
        for k in 0..20_000 {
            let t = k as f64 * 1e-3;
            let (a, b) = (sysid_duty(t, 0, 1.0, 0.5), sysid_duty(t, 1, 1.0, 0.5));
            dot += a * b;
            n0 += a * a;
            n1 += b * b;
        }
        let correlation = dot / (n0 * n1).sqrt();
        assert!(correlation.abs() < 0.3, "correlation {correlation}");
    }
}
