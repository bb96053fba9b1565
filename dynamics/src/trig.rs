//! sin and cos together, in about the time libm takes for one of them.
//!
//! The model needs three sin/cos pairs per evaluation and `f64::sin_cos` calls libm's `sin`
//! and `cos` separately; that alone took most of a forward-dynamics call. Here: reduce by
//! multiples of π/2 with a three-part π/2 (Cody-Waite), then evaluate the Taylor series of sin
//! and cos on [−π/4, π/4] to the 15th/16th power, where the first omitted terms are below
//! (π/4)^17/17! ≈ 5e-17 and (π/4)^18/18! ≈ 2e-18. Accurate to a few ulp for |x| ≤ 1e5 rad; beyond, libm is used.

use std::f64::consts::FRAC_2_PI;

// π/2 = P1 + P2 + P3, P1 and P2 with trailing zero bits so k·P1 and k·P2 are exact for the
// k this range needs (|k| < 2^17).
const P1: f64 = 1.570_796_326_734_125_6; // 0x3FF921FB54400000
const P2: f64 = 6.077_100_506_303_966e-11; // 0x3DD0B4611A600000
const P3: f64 = 2.022_266_248_795_950_6e-21; // 0x3BA3198A2E037073

/// `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= 1e5) {
        return x.sin_cos();
    }
    // Round to the nearest integer by the 1.5·2^52 trick: `f64::round` is a libm call on the
    // baseline x86-64 target (no SSE4.1).
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    let k = (x * FRAC_2_PI + ROUNDER) - ROUNDER;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let r2 = r * r;
    // Horner forms of the Taylor series: sin r = r·(1 − r²/3! + r⁴/5! − …), cos r = 1 − r²/2! + …
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0
                                + r2 * (1.0 / 6_227_020_800.0
                                    + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0
                                    + r2 * (1.0 / 20_922_789_888_000.0))))))));
    // Quadrant q = k mod 4: sin(r + qπ/2) = (s, c, −s, −c)[q], cos = (c, −s, −c, s)[q];
    // without branches, which the integrators would mispredict.
    let q = (k as i64) & 3;
    let (a, b) = if q & 1 == 1 { (c, s) } else { (s, c) };
    let sin_sign = 1.0 - 2.0 * (q >> 1) as f64;
    let cos_sign = 1.0 - 2.0 * ((q ^ (q >> 1)) & 1) as f64;
    (a * sin_sign, b * cos_sign)
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    #[test]
    fn matches_libm_to_a_few_ulp() {
        let mut worst = 0.0f64;
        let mut x = -1e5;
        // A non-round stride so the samples fall everywhere within the quadrants.
        while x < 1e5 {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.123_456_789_1;
        }
        for x in [
            0.0,
            1e-300,
            -1e-8,
            std::f64::consts::FRAC_PI_4,
            25.2395,
            -3.141_592_653_589_793,
        ] {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "largest difference from libm {worst:e}");
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert_eq!(sin_cos(1e6), 1e6f64.sin_cos());
    }
}
