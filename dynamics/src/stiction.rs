//! The stick-slip solve of the `Stiction` friction level: which joints stick, and with what
//! friction, on the coupled leg.
//!
//! The leg obeys `M̃·q̈ = r − f`, with M̃ = M(q) + diag(N²·J_m), r the applied torques less
//! C·q̇ and G (viscous friction included), and f the dry friction of the stick-slip joints (zero
//! on the others). Stick-slip joint i has a dry-friction bound F_i = τ_m + g(q̇_i) (F⁰_i =
//! τ_m + τ_s at rest) and a stick time constant T_i. Its friction
//!
//! - aims at the acceleration `a*_i = a⁰_i − q̇_i/T_i`, where a⁰ is what the joints would do if
//!   the stick-slip ones were at rest now (the programme below with a* = 0 and bounds ±F⁰):
//!   a⁰_i = 0 if its friction can hold it, its breakaway acceleration if not. A joint that can
//!   be held relaxes to rest: at rest q̈_i = 0 exactly (Karnopp's stuck joint), and a residual
//!   velocity decays as exp(−t/T_i) instead of creeping on. A joint that cannot is aimed at its
//!   breakaway, which keeps its friction switching within 2F·T_i/M̃_ii of q̇ = 0 when it reverses
//!   under a load above breakaway (aimed at rest instead, it would lose its friction over the
//!   last |load|·T_i/M̃_ii of speed before every reversal: three times the trajectory error);
//! - may not exceed its bound, `|f_i| ≤ F_i`, and may not push along the motion, `f_i·q̇_i ≥ 0`,
//!   so friction never adds energy: `dE/dt = −Σ f_i·q̇_i − Σ b_i·q̇_i² ≤ 0` at zero drive. The
//!   exception is rest, `|q̇_i| ≤ v_0` = [`crate::JointFriction::AT_REST_RAD_S`] = 1e-6 rad/s,
//!   where it may hold either way: that keeps a stuck joint whose residual velocity is still
//!   decaying from being let go (and kicked, see below) each time its load changes sign, and it
//!   can add at most `F_i·v_0·T_i` per stop (a stuck joint travels at most v_0·T_i in the band):
//!   1e-8 J for F = 1 N·m.
//!
//! M̃ is not diagonal, so one joint's friction moves the others. The friction is the admissible
//! one closest to the aim in the leg's kinetic metric (Gauss's principle of least constraint):
//!
//! ```text
//! f = argmin ½·(q̈(f) − a*)ᵀ·M̃·(q̈(f) − a*)   over lo ≤ f ≤ hi,   q̈(f) = M̃⁻¹·(r − f)
//!   = argmin ½·fᵀ·A·f − fᵀ·(A·r − a*),         A = M̃⁻¹
//! lo_i = −F_i if q̇_i ≤ v_0 else 0,   hi_i = F_i if q̇_i ≥ −v_0 else 0   (stick-slip joints)
//! lo_i = hi_i = 0                                                    (the others)
//! ```
//!
//! A strictly convex quadratic programme over a box: one solution, continuous in (q, q̇, r, F)
//! wherever the box is. Its optimality conditions are the stick-slip rules: a joint whose f_i is
//! inside its bounds is stuck (q̈_i = a*_i exactly); one at a bound slips. A joint sliding fast
//! has a*_i far beyond what F_i can do, so it sits at its bound: friction `F_i·sgn(q̇_i)`, the
//! Stribeck slip branch without smoothing. Between the two the friction is linear in q̇ (a
//! viscous-like band, slope M̃_ii/T_i, width ≈ F_i·T_i/M̃_ii), so the right-hand side is Lipschitz
//! in the state except where the box jumps, at q̇_i = ±v_0:
//!
//! - a joint stopping under a load its friction can hold switches there from "no friction" (the
//!   load alone decelerates it faster than the aim) to "hold". It crosses once per stop (then it
//!   decays to rest from the holding side, and RK4 never flips the sign of an exponential
//!   decay), so it does not chatter. The RK4 step across it ends with a speed of at most
//!   h·|load|/M̃_ii, which the hold absorbs: the joint settles up to h·T_i·|load|/M̃_ii from
//!   where the continuous model stops it (3.4e-5 rad for the thigh under 0.107 N·m at h = 2 ms,
//!   T_s = 2 ms, and 8.6e-6 rad at the 0.5 ms sub-step; an encoder count is 2 mrad), and T + V
//!   may rise by ½·M̃_ii·(h·q̈_i)² on that one tick (measured at most 1.9e-7 J at 2 ms with the
//!   earlier T_s of 8 ms);
//! - a joint reversing under a load above breakaway has its friction flip by F_i there. RK4's
//!   stages straddle it: a first-order error per reversal (docs/model.md has the figures).
//!
//! Both are Coulomb's own discontinuity: exact dissipation and a hold at rest cannot both be
//! continuous at q̇ = 0 (a continuous friction that holds a loaded joint at rest pushes along the
//! motion just beside it). Classical Karnopp has the same jumps, twice as large at a reversal.
//!
//! Each programme has at most three unknowns: the active set (each joint free, at its lower or
//! at its upper bound) that the unconstrained solution suggests is tried first and kept if it
//! satisfies the optimality conditions, which it does when every joint sticks or every joint
//! slides; otherwise all 27 sets are tried and the feasible one with the lowest cost is the
//! solution (exact: the optimum is the feasible point of its own active set).

use nalgebra::{Matrix3, Vector3};

use crate::JointFriction;
use crate::leg_model::{inverse_spd, solve_spd};

const AT_REST_RAD_S: f64 = JointFriction::AT_REST_RAD_S;

/// The dry friction of one stick-slip joint at the current state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StickSlipJoint {
    /// The slip bound F = τ_m + g(q̇) ≥ 0 at the joint's velocity, N·m.
    pub bound_nm: f64,
    /// The breakaway bound F⁰ = τ_m + τ_s, at rest, N·m.
    pub rest_bound_nm: f64,
    /// T_s, s.
    pub time_constant_secs: f64,
}

/// Where one unknown of the box programme sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Lower,
    Upper,
    Free,
}

/// The dry friction `f` of the stick-slip joints and the accelerations `q̈` of
/// `mass·q̈ = rhs − f` (module docs), N·m and rad/s².
pub(crate) fn resolve(
    mass: &Matrix3<f64>,
    rhs: &Vector3<f64>,
    qd_rad_s: &Vector3<f64>,
    joints: &[Option<StickSlipJoint>; 3],
) -> (Vector3<f64>, Vector3<f64>) {
    let a = inverse_spd(mass);
    let qdd_free = a * rhs;
    let a_rest = rest_accelerations(&a, &qdd_free, rhs, joints);
    let mut aim = Vector3::zeros();
    let mut lo = Vector3::zeros();
    let mut hi = Vector3::zeros();
    for (i, joint) in joints.iter().enumerate() {
        if let Some(j) = joint {
            let qd = qd_rad_s[i];
            aim[i] = a_rest[i] - qd / j.time_constant_secs;
            lo[i] = if qd > AT_REST_RAD_S { 0.0 } else { -j.bound_nm };
            hi[i] = if qd < -AT_REST_RAD_S { 0.0 } else { j.bound_nm };
        }
    }
    // The friction that would meet the aim on every joint, bounds aside: r − M̃·a*.
    let unconstrained = rhs - mass * aim;
    let (f, sides) = box_qp(&a, &(qdd_free - aim), &unconstrained, &lo, &hi);
    let mut qdd = qdd_free - a * f;
    for i in 0..3 {
        if sides[i] == Side::Free {
            // Stuck: exactly the aim, so a joint at rest stays at rest without rounding creep.
            qdd[i] = aim[i];
        }
    }
    (f, qdd)
}

/// a⁰: the accelerations if every stick-slip joint were at rest now (module docs), given
/// `a` = M̃⁻¹ and the accelerations `qdd_free` = M̃⁻¹·r without dry friction.
fn rest_accelerations(
    a: &Matrix3<f64>,
    qdd_free: &Vector3<f64>,
    rhs: &Vector3<f64>,
    joints: &[Option<StickSlipJoint>; 3],
) -> Vector3<f64> {
    let bound = Vector3::from_fn(|i, _| joints[i].map_or(0.0, |j| j.rest_bound_nm));
    let (f_rest, sides) = box_qp(a, qdd_free, rhs, &-bound, &bound);
    let mut a_rest = qdd_free - a * f_rest;
    for i in 0..3 {
        if sides[i] == Side::Free {
            // Held: exactly zero.
            a_rest[i] = 0.0;
        }
    }
    a_rest
}

/// `argmin ½·fᵀ·a·f − fᵀ·g` over `lo ≤ f ≤ hi`, with `guess` the unconstrained minimiser
/// (a⁻¹·g); `a` symmetric positive definite. Also says which unknowns are free.
fn box_qp(
    a: &Matrix3<f64>,
    g: &Vector3<f64>,
    guess: &Vector3<f64>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
) -> (Vector3<f64>, [Side; 3]) {
    let fixed = |i: usize| lo[i] == hi[i];
    let natural: [Side; 3] = std::array::from_fn(|i| {
        if fixed(i) || guess[i] <= lo[i] {
            Side::Lower
        } else if guess[i] >= hi[i] {
            Side::Upper
        } else {
            Side::Free
        }
    });
    if let Some(f) = candidate(a, g, lo, hi, &natural)
        && satisfies_kkt(a, g, &f, lo, hi, &natural)
    {
        return (f, natural);
    }
    let mut best: Option<(f64, Vector3<f64>, [Side; 3])> = None;
    for code in 0..27 {
        let sides: [Side; 3] = std::array::from_fn(|i| match (code / 3usize.pow(i as u32)) % 3 {
            0 => Side::Lower,
            1 => Side::Upper,
            _ => Side::Free,
        });
        if (0..3).any(|i| fixed(i) && sides[i] != Side::Lower) {
            continue;
        }
        if let Some(f) = candidate(a, g, lo, hi, &sides) {
            let cost = 0.5 * f.dot(&(a * f)) - f.dot(g);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, f, sides));
            }
        }
    }
    // The all-at-lower-bound set is always feasible, so there is a best.
    let (_, f, sides) = best.expect("the lower-bound active set is feasible");
    (f, sides)
}

/// The minimiser with the `sides` that are not free held at their bounds, if it lies within
/// the box (to rounding, then clamped into it).
fn candidate(
    a: &Matrix3<f64>,
    g: &Vector3<f64>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
    sides: &[Side; 3],
) -> Option<Vector3<f64>> {
    let mut f = Vector3::zeros();
    for i in 0..3 {
        match sides[i] {
            Side::Lower => f[i] = lo[i],
            Side::Upper => f[i] = hi[i],
            Side::Free => {}
        }
    }
    if sides.contains(&Side::Free) {
        // a_FF·f_F = g_F − a_FC·f_C, padded with the identity to one SPD 3×3 system.
        let mut m = Matrix3::identity();
        let mut b = Vector3::zeros();
        for i in (0..3).filter(|&i| sides[i] == Side::Free) {
            b[i] = g[i];
            for j in 0..3 {
                if sides[j] == Side::Free {
                    m[(i, j)] = a[(i, j)];
                } else {
                    b[i] -= a[(i, j)] * f[j];
                }
            }
        }
        let x = solve_spd(&m, &b);
        for i in (0..3).filter(|&i| sides[i] == Side::Free) {
            let slack = 1e-12 * lo[i].abs().max(hi[i].abs());
            if !(x[i] >= lo[i] - slack && x[i] <= hi[i] + slack) {
                return None;
            }
            f[i] = x[i].clamp(lo[i], hi[i]);
        }
    }
    Some(f)
}

/// At a bound, the unknown's gradient `g − a·f` must point out of the box.
fn satisfies_kkt(
    a: &Matrix3<f64>,
    g: &Vector3<f64>,
    f: &Vector3<f64>,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
    sides: &[Side; 3],
) -> bool {
    let af = a * f;
    let w = g - af;
    let tol = 1e-12 * (g.amax() + af.amax());
    (0..3).all(|i| {
        lo[i] == hi[i]
            || match sides[i] {
                Side::Free => true,
                Side::Upper => w[i] >= -tol,
                Side::Lower => w[i] <= tol,
            }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A coupled SPD matrix like the leg's M̃.
    fn mass() -> Matrix3<f64> {
        Matrix3::new(
            0.02, 0.003, -0.001, 0.003, 0.012, 0.002, -0.001, 0.002, 0.008,
        )
    }

    fn stick(bound_nm: f64) -> Option<StickSlipJoint> {
        Some(StickSlipJoint {
            bound_nm,
            rest_bound_nm: bound_nm,
            time_constant_secs: 0.005,
        })
    }

    #[test]
    fn loads_below_breakaway_are_held_exactly_at_rest() {
        let rhs = Vector3::new(0.1, -0.05, 0.02);
        let (f, qdd) = resolve(&mass(), &rhs, &Vector3::zeros(), &[stick(0.2); 3]);
        assert_eq!(qdd, Vector3::zeros());
        assert!((f - rhs).amax() < 1e-15, "{f:?}");
    }

    #[test]
    fn a_load_above_breakaway_slips_at_the_bound() {
        let rhs = Vector3::new(0.3, -0.05, 0.02);
        let (f, qdd) = resolve(&mass(), &rhs, &Vector3::zeros(), &[stick(0.2); 3]);
        assert_eq!(f[0], 0.2);
        assert!(qdd[0] > 0.0);
        // The others stay stuck although joint 0 accelerates: the solve holds them against the
        // coupling, with friction that differs from their own load.
        assert_eq!((qdd[1], qdd[2]), (0.0, 0.0));
        assert!((f[1] - rhs[1]).abs() > 1e-3);
        // And the dynamics hold: M̃·q̈ = r − f.
        assert!((mass() * qdd - (rhs - f)).amax() < 1e-15);
    }

    #[test]
    fn matches_brute_force_minimisation_over_random_cases() {
        let mut seed = 17u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let m = mass();
        let a = inverse_spd(&m);
        let v0 = AT_REST_RAD_S;
        // Coordinate-wise minimality of ½·(q̈(f) − aim)ᵀ·M̃·(q̈(f) − aim) over a box: for a
        // convex programme over a box that is the optimum.
        let is_minimum = |rhs: &Vector3<f64>,
                          aim: &Vector3<f64>,
                          f: &Vector3<f64>,
                          lo: &Vector3<f64>,
                          hi: &Vector3<f64>| {
            let cost = |f: &Vector3<f64>| {
                let e = a * (rhs - f) - aim;
                0.5 * e.dot(&(m * e))
            };
            (0..3).all(|i| {
                // f from the solver is within its box; recomputed from q̈ it is so to rounding.
                f[i] >= lo[i] - 1e-12
                    && f[i] <= hi[i] + 1e-12
                    && [-1e-4, 1e-4].iter().all(|step| {
                        let mut g = *f;
                        g[i] = (g[i] + step).clamp(lo[i], hi[i]);
                        cost(&g) >= cost(f) - 1e-14 * (1.0 + cost(f))
                    })
            })
        };
        for case in 0..3000 {
            let rhs = Vector3::new(next(), next(), next()) * 0.4;
            let qd = Vector3::new(next(), next(), next()) * if case % 3 == 0 { 1e-6 } else { 0.05 };
            let joints = [stick(0.15), None, stick(0.1 + 0.1 * next().abs())];
            let (f, qdd) = resolve(&m, &rhs, &qd, &joints);
            assert!((m * qdd - (rhs - f)).amax() < 1e-12);
            assert_eq!(f[1], 0.0);
            // The rest programme: aim 0, bounds ±F⁰.
            let f0 = Vector3::from_fn(|i, _| joints[i].map_or(0.0, |j| j.rest_bound_nm));
            let a_rest = rest_accelerations(&a, &(a * rhs), &rhs, &joints);
            let f_rest = Vector3::from_fn(|i, _| {
                if joints[i].is_some() {
                    (rhs - m * a_rest)[i]
                } else {
                    0.0
                }
            });
            let rest_aim =
                Vector3::from_fn(|i, _| if joints[i].is_some() { 0.0 } else { a_rest[i] });
            assert!(
                is_minimum(&rhs, &rest_aim, &f_rest, &-f0, &f0),
                "rest programme, case {case}: f {f_rest:?} a {a_rest:?} bounds {f0:?}"
            );
            // The programme proper.
            let aim = Vector3::from_fn(|i, _| {
                joints[i].map_or(qdd[i], |j| a_rest[i] - qd[i] / j.time_constant_secs)
            });
            let lo = Vector3::from_fn(|i, _| {
                joints[i].map_or(0.0, |j| if qd[i] > v0 { 0.0 } else { -j.bound_nm })
            });
            let hi = Vector3::from_fn(|i, _| {
                joints[i].map_or(0.0, |j| if qd[i] < -v0 { 0.0 } else { j.bound_nm })
            });
            assert!(is_minimum(&rhs, &aim, &f, &lo, &hi), "case {case}: {f:?}");
            for i in [0, 2] {
                assert!(
                    f[i] * qd[i] >= 0.0 || qd[i].abs() <= v0,
                    "friction pushes along the motion"
                );
            }
        }
    }
}
