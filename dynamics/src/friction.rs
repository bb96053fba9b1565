//! Joint friction as a ladder of models, simplest first: Coulomb + viscous, + Stribeck, + stiction
//! that holds a joint.

use std::fmt;
use std::str::FromStr;

use crate::{InvalidParameter, UnknownName};

/// Which friction model a joint uses. Each level adds one phenomenon to the one before it.
///
/// With τ_c = [`JointFriction::coulomb_nm`], b = [`JointFriction::viscous_nm_s_per_rad`],
/// ω_s = [`JointFriction::smoothing_rad_s`], τ_s = [`JointFriction::breakaway_nm`],
/// v_s = [`JointFriction::stribeck_velocity_rad_s`] and the Stribeck curve
/// `g(q̇) = τ_c + (τ_s − τ_c)·exp(−(q̇/v_s)²)`, the friction torque opposing the motion is:
///
/// ```text
/// CoulombViscous   τ_f = τ_c·tanh(q̇/ω_s) + b·q̇
/// Stribeck         τ_f = g(q̇)·tanh(q̇/ω_s) + b·q̇
/// Stiction         τ_f = b·q̇ + f,  f the stick-slip friction resolved with the whole leg
///                  (slipping: f = (τ_m + g(q̇))·sgn(q̇); stuck: what holds, |f| ≤ τ_m + τ_s)
/// ```
///
/// τ_m = η·N·k·I_nl is the motor's own no-load friction. At the first two levels it stays a
/// separate smoothed Coulomb term, `τ_m·tanh(q̇/ω_s)`, as it always was; at `Stiction` it is part
/// of the dry friction that sticks. See [`JointFriction`] for the parameters and
/// `docs/model.md` for the figures.
///
/// The names (`Display`, `FromStr`) are exact and lowercase, for the log format:
/// `coulomb_viscous`, `stribeck`, `stiction`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FrictionModel {
    /// Coulomb friction with its sign smoothed by tanh over ω_s, plus viscous friction:
    /// `τ_f = τ_c·tanh(q̇/ω_s) + b·q̇`. Smooth; never holds a loaded joint: under a load L below
    /// τ_c + τ_m it creeps at `q̇ = ω_s·atanh(L/(τ_c + τ_m))` (viscous friction aside). The
    /// default, and the model before the ladder (same numbers, bit for bit).
    #[default]
    CoulombViscous,
    /// Stribeck friction: breakaway τ_s above Coulomb at low speed, decaying to τ_c with speed,
    /// sign smoothed as before: `τ_f = (τ_c + (τ_s − τ_c)·exp(−(q̇/v_s)²))·tanh(q̇/ω_s) + b·q̇`.
    /// Smooth. The curve peaks just below τ_s when ω_s ≪ v_s (0.997·τ_s at ω_s = v_s/50 for
    /// τ_c = 0.05, τ_s = 0.09 N·m); at the defaults, ω_s = v_s/2, the smoothing eats most of the
    /// excess (the peak reaches 40 % of it), so lower ω_s with this level, as far as the step
    /// allows. Like `CoulombViscous` it creeps under load.
    Stribeck,
    /// Stick-slip friction that holds a joint (Karnopp's idea made continuous; see
    /// [`JointFriction::stick_time_constant_secs`] and `stiction.rs`). A joint whose dry
    /// friction can hold it against its load is stuck: its velocity relaxes as `q̈ = −q̇/T_s`
    /// (exactly 0 at rest), the friction being whatever achieves that given the other joints (a
    /// constraint solve on the coupled M(q)), up to the breakaway τ_m + τ_s and never pushing
    /// along the motion. Otherwise it slips with `(τ_m + g(q̇))·sgn(q̇)`, the Stribeck curve
    /// without smoothing. ω_s is not used.
    Stiction,
}

impl FrictionModel {
    /// Every level, simplest first.
    pub const ALL: [Self; 3] = [Self::CoulombViscous, Self::Stribeck, Self::Stiction];

    /// The level's name in the log format.
    pub fn name(self) -> &'static str {
        match self {
            Self::CoulombViscous => "coulomb_viscous",
            Self::Stribeck => "stribeck",
            Self::Stiction => "stiction",
        }
    }
}

impl fmt::Display for FrictionModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FrictionModel {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownName {
                what: "friction model",
                name: s.to_owned(),
                expected: "coulomb_viscous, stribeck, stiction",
            })
    }
}

/// Friction at the joint, beyond the motor's own no-load friction; the level is
/// [`JointFriction::model`], the equations are on [`FrictionModel`].
///
/// The defaults are the model before the ladder: no joint friction, `CoulombViscous`, ω_s =
/// 0.05 rad/s. The fields a level does not use are ignored by it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    /// Coulomb (sliding) friction τ_c, N·m. Default 0.
    pub coulomb_nm: f64,
    /// Viscous friction b, N·m·s/rad. Default 0.
    pub viscous_nm_s_per_rad: f64,
    /// Speed ω_s over which the Coulomb term (and the motor's I_nl) changes sign, rad/s, at the
    /// `CoulombViscous` and `Stribeck` levels. Default 0.05 rad/s: smooth enough for RK4 at the
    /// control rate (the blend acts as a damping τ/ω_s, whose time constant must stay well above
    /// the tick).
    pub smoothing_rad_s: f64,
    /// The friction model. Default [`FrictionModel::CoulombViscous`].
    pub model: FrictionModel,
    /// Breakaway (static) friction τ_s, N·m, at the `Stribeck` and `Stiction` levels; at least
    /// `coulomb_nm` there ([`JointFriction::validate`]). Default 0.
    pub breakaway_nm: f64,
    /// Stribeck velocity v_s, the speed over which friction falls from τ_s to τ_c, rad/s.
    /// Default 0.1 rad/s, a placeholder of the usual order for a geared joint: fit it.
    pub stribeck_velocity_rad_s: f64,
    /// Stick time constant T_s of the `Stiction` level, s: a stuck joint's residual velocity
    /// decays as `exp(−t/T_s)` (the friction drives it to rest; it never gains energy), so a joint
    /// that sticks at speed v travels a further v·T_s at most. Default 2 ms.
    ///
    /// It is a numerical constant, not a physical one. A stuck joint's velocity has the
    /// eigenvalue −1/T_s; RK4 with step h keeps it monotone for any h/T_s (its factor
    /// 1 − z + z²/2 − z³/6 + z⁴/24 is positive for every z), but its fourth stage,
    /// q̇·(1 − z + z²/2 − z³/4), changes sign above z = h/T_s ≈ 1.30, and a loaded joint whose
    /// stage velocity points against its load is let go for that stage: above that ratio a
    /// stuck joint creeps at a steady speed instead of settling (seen at 8 ms steps with
    /// T_s = 5 ms). Steps above 1.25·T_s are refused ([`JointFriction::max_rk4_step_secs`]):
    /// 2.5 ms at the default, which covers the recorder's 2 ms and 1 ms ticks. Stable is not
    /// accurate, so the recorder's sim leg and the analyzer's replay cut every interval to
    /// T_s/4 ([`JointFriction::substep_secs`]: 0.5 ms, four RK4 steps per 500 Hz tick).
    ///
    /// Why 2 ms and not the 8 ms it was: a real joint (and MuJoCo's `frictionloss`, which
    /// relaxes in ~0.5 ms) sticks within a fraction of a millisecond, and the band below
    /// widens with T_s; at 8 ms it was as wide as the Stribeck dip, and fits bent their
    /// parameters to make up for it (the figures: `SUBSTEP_OVER_STICK_TIME_CONSTANT`,
    /// docs/sysid.md).
    ///
    /// Against ideal Coulomb friction with stick, T_s costs: a joint stuck from the speed
    /// v ≤ (τ_m + τ_s)·T_s/M̃_jj lands at most (τ_m + τ_s)·T_s²/(2·M̃_jj) further (M̃_jj ≥
    /// 0.0075 kg·m² on this leg, the rotor alone: 1e-3 rad for τ_m + τ_s = 0.227 N·m, half an
    /// encoder count); and a joint reversing under a load L above breakaway F = τ_m + τ_s fades
    /// its friction out over the last 2F·T_s/M̃_jj of speed before the reversal, which delays
    /// the reversal by up to about T_s for L near F, less (as F/L) for larger loads. Smaller is
    /// closer (down to h/1.25 for the step h in use).
    pub stick_time_constant_secs: f64,
}

impl Default for JointFriction {
    fn default() -> Self {
        Self {
            coulomb_nm: 0.0,
            viscous_nm_s_per_rad: 0.0,
            smoothing_rad_s: 0.05,
            model: FrictionModel::CoulombViscous,
            breakaway_nm: 0.0,
            stribeck_velocity_rad_s: 0.1,
            stick_time_constant_secs: 0.002,
        }
    }
}

/// How much longer than T_s an RK4 step may be (a stuck joint's fourth-stage velocity changes
/// sign at 1.30).
const MAX_STEP_OVER_STICK_TIME_CONSTANT: f64 = 1.25;

/// The step a caller that sub-steps freely (the analyzer's replay, the recorder's sim leg) cuts
/// to, over T_s. Stable is not accurate: at h = T_s RK4 relaxes a stuck joint by 0.375 per step
/// where the model says e^−1 = 0.368, and a stop or a reversal within the step moves by up to
/// a step. On MuJoCo draw 12's 30 s sysid recording fitted at `stiction` with T_s = 2 ms, 2 ms
/// steps (h = T_s) gave 8 of the 15 drive parameters within 5 % and a fitted RMS of 6.6e-4 rad;
/// 0.5 ms steps (h = T_s/4) gave 13 and 5.3e-4 rad (docs/sysid.md).
const SUBSTEP_OVER_STICK_TIME_CONSTANT: f64 = 0.25;

/// Where tanh is ±1 to the last bit: 1 − tanh|x| ≈ 2·e^(−2|x|) is below half an ulp of 1
/// (2^−54) from |x| = 19.06 on, and at 20 it is 8.5e−18. libm still evaluates an `expm1` up to
/// |x| = 22, and a moving joint spends most of its time here (|q̇| above 1 rad/s at the default
/// ω_s of 0.05 rad/s): tanh and its `expm1` were a seventh of the analyzer's time on an hour's
/// sine recording.
const TANH_SATURATED_ABOVE: f64 = 20.0;

/// From here up to [`TANH_SATURATED_ABOVE`] tanh is `1 − 2/(e^(2|x|) + 1)`: one `exp` where libm
/// takes an `expm1` and a division, within 2.2e-16 of libm's (a few ulps of the result, which is
/// at least 0.46 here). Below it the subtraction would cancel (the relative error grows as
/// 2e-16/|x|), so libm's tanh stays; a joint spends little time that slow (|q̇| < 0.025 rad/s at
/// ω_s = 0.05). On the hour's sine recording this made the k-step replay 0.92× the time.
const TANH_BY_EXP_ABOVE: f64 = 0.5;

/// tanh(x): ±1 exactly where it is (libm's value to the bit), by one `exp` between
/// [`TANH_BY_EXP_ABOVE`] and there, libm's tanh below (`smooth_sign_is_tanh` checks all three
/// against libm).
fn smooth_sign(x: f64) -> f64 {
    let a = x.abs();
    if a >= TANH_SATURATED_ABOVE {
        1f64.copysign(x)
    } else if a >= TANH_BY_EXP_ABOVE {
        (1.0 - 2.0 / ((2.0 * a).exp() + 1.0)).copysign(x)
    } else {
        x.tanh()
    }
}

impl JointFriction {
    /// Below this speed a `Stiction` joint counts as at rest, and its friction may hold it
    /// against a load from either side, rad/s: 1e-6 rad/s (a residual velocity that
    /// small travels 1e-8 rad before T_s stops it). Elsewhere the friction never pushes along the
    /// motion.
    pub const AT_REST_RAD_S: f64 = 1e-6;

    /// The smoothed sign tanh(q̇/ω_s).
    pub fn smooth_sign(&self, qd_rad_s: f64) -> f64 {
        smooth_sign(qd_rad_s / self.smoothing_rad_s)
    }

    /// The Stribeck curve `g(q̇) = τ_c + (τ_s − τ_c)·exp(−(q̇/v_s)²)`, N·m: the magnitude of the
    /// dry friction when sliding at `qd_rad_s` (τ_s at rest, τ_c fast).
    pub fn stribeck_curve_nm(&self, qd_rad_s: f64) -> f64 {
        let x = qd_rad_s / self.stribeck_velocity_rad_s;
        self.coulomb_nm + (self.breakaway_nm - self.coulomb_nm) * (-x * x).exp()
    }

    /// Friction torque opposing the motion is `−friction_torque_nm(q̇)`, N·m (the equations on
    /// [`FrictionModel`]). For `Stiction` this is the slipping branch,
    /// `g(q̇)·sgn(q̇) + b·q̇` with sgn(0) = 0: what holds a stuck joint depends on the rest of the
    /// leg, and only [`crate::Plant`] resolves it.
    pub fn friction_torque_nm(&self, qd_rad_s: f64) -> f64 {
        match self.model {
            FrictionModel::CoulombViscous | FrictionModel::Stribeck => {
                self.smoothed_torque_nm(qd_rad_s, self.smooth_sign(qd_rad_s))
            }
            FrictionModel::Stiction => {
                self.stribeck_curve_nm(qd_rad_s) * sign(qd_rad_s)
                    + self.viscous_nm_s_per_rad * qd_rad_s
            }
        }
    }

    /// [`JointFriction::friction_torque_nm`] of the smoothed levels given their smoothed sign
    /// `s` = tanh(q̇/ω_s), which the drive shares with the motor's own friction (one tanh, not
    /// two, on the hot path).
    pub(crate) fn smoothed_torque_nm(&self, qd_rad_s: f64, s: f64) -> f64 {
        let dry_nm = match self.model {
            FrictionModel::Stribeck => self.stribeck_curve_nm(qd_rad_s),
            FrictionModel::CoulombViscous | FrictionModel::Stiction => self.coulomb_nm,
        };
        dry_nm * s + self.viscous_nm_s_per_rad * qd_rad_s
    }

    /// The longest RK4 step this joint's friction allows, s: 1.25·T_s for `Stiction`, none
    /// otherwise.
    pub fn max_rk4_step_secs(&self) -> Option<f64> {
        (self.model == FrictionModel::Stiction)
            .then_some(MAX_STEP_OVER_STICK_TIME_CONSTANT * self.stick_time_constant_secs)
    }

    /// The RK4 step a caller that may sub-step should use, s: T_s/4 for `Stiction` (0.5 ms at
    /// the default), none otherwise.
    pub fn substep_secs(&self) -> Option<f64> {
        (self.model == FrictionModel::Stiction)
            .then_some(SUBSTEP_OVER_STICK_TIME_CONSTANT * self.stick_time_constant_secs)
    }

    /// Checks the numbers the level uses: friction torques finite and ≥ 0, speeds and T_s
    /// finite and > 0, and τ_s ≥ τ_c at the `Stribeck` and `Stiction` levels (a fit that needs a
    /// bound-free parameter can fit the excess τ_s − τ_c ≥ 0 instead).
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        InvalidParameter::non_negative("friction.coulomb_nm", self.coulomb_nm)?;
        InvalidParameter::non_negative("friction.viscous_nm_s_per_rad", self.viscous_nm_s_per_rad)?;
        match self.model {
            FrictionModel::CoulombViscous => {
                InvalidParameter::positive("friction.smoothing_rad_s", self.smoothing_rad_s)
            }
            FrictionModel::Stribeck | FrictionModel::Stiction => {
                if self.model == FrictionModel::Stribeck {
                    InvalidParameter::positive("friction.smoothing_rad_s", self.smoothing_rad_s)?;
                } else {
                    InvalidParameter::positive(
                        "friction.stick_time_constant_secs",
                        self.stick_time_constant_secs,
                    )?;
                }
                InvalidParameter::positive(
                    "friction.stribeck_velocity_rad_s",
                    self.stribeck_velocity_rad_s,
                )?;
                InvalidParameter::non_negative("friction.breakaway_nm", self.breakaway_nm)?;
                InvalidParameter::require(
                    "friction.breakaway_nm",
                    self.breakaway_nm,
                    self.breakaway_nm >= self.coulomb_nm,
                    format!("≥ friction.coulomb_nm = {}", self.coulomb_nm),
                )
            }
        }
    }
}

/// sgn with sgn(0) = 0.
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_sign_is_tanh() {
        // Every 2^-16 from 0 to the saturation, both signs: odd to the bit, libm's own value
        // below TANH_BY_EXP_ABOVE, within 2.2e-16 of it above (1 ulp of 1), and never
        // decreasing (also across the switch).
        let mut previous = -1.0;
        let mut x = -TANH_SATURATED_ABOVE;
        while x <= TANH_SATURATED_ABOVE {
            let got = smooth_sign(x);
            assert_eq!(smooth_sign(-x).to_bits(), (-got).to_bits(), "x = {x}");
            if x.abs() < TANH_BY_EXP_ABOVE {
                assert_eq!(got.to_bits(), x.tanh().to_bits(), "x = {x}");
            } else {
                assert!(
                    (got - x.tanh()).abs() <= 2.3e-16,
                    "x = {x}: {got} against {}",
                    x.tanh()
                );
            }
            assert!(got >= previous, "x = {x}: {got} after {previous}");
            previous = got;
            x += 1.0 / 65536.0;
        }
        assert_eq!(smooth_sign(0.0).to_bits(), 0f64.to_bits());
        assert_eq!(smooth_sign(-0.0).to_bits(), (-0f64).to_bits());
    }

    #[test]
    fn tanh_is_one_to_the_bit_where_it_is_cut_short() {
        // Every 2^-20 from 20 to 22 (where libm's own cut-off is) and a few beyond.
        let mut x = TANH_SATURATED_ABOVE;
        while x <= 30.0 {
            for v in [x, -x] {
                assert_eq!(smooth_sign(v).to_bits(), v.tanh().to_bits(), "x = {v}");
            }
            x += if x < 22.0 { 1.0 / 1048576.0 } else { 0.25 };
        }
        assert_eq!(smooth_sign(f64::INFINITY), 1.0);
        assert_eq!(smooth_sign(f64::NEG_INFINITY), -1.0);
        assert!(smooth_sign(f64::NAN).is_nan());
        // Below the cut it is not yet 1.
        assert!(smooth_sign(18.0) < 1.0);
    }

    #[test]
    fn names_round_trip_exactly() {
        for m in FrictionModel::ALL {
            assert_eq!(m.to_string().parse::<FrictionModel>(), Ok(m));
        }
        assert_eq!(FrictionModel::Stribeck.to_string(), "stribeck");
        assert_eq!(FrictionModel::CoulombViscous.to_string(), "coulomb_viscous");
        assert_eq!(FrictionModel::Stiction.to_string(), "stiction");
        let e = "Stiction".parse::<FrictionModel>().unwrap_err();
        assert_eq!(e.name, "Stiction");
        assert!(
            e.to_string()
                .contains("coulomb_viscous, stribeck, stiction")
        );
        assert_eq!(FrictionModel::default(), FrictionModel::CoulombViscous);
    }

    #[test]
    fn coulomb_viscous_is_the_formula_before_the_ladder() {
        let f = JointFriction {
            coulomb_nm: 0.05,
            viscous_nm_s_per_rad: 0.01,
            smoothing_rad_s: 0.02,
            // Fields of other levels must not matter.
            breakaway_nm: 0.3,
            stribeck_velocity_rad_s: 0.7,
            ..JointFriction::default()
        };
        // tanh as this file computes it (`smooth_sign_is_tanh` holds it to libm's within 1 ulp
        // of 1): the formula is what is checked here, to the bit.
        for qd in [-3.0, -0.01, 0.0, 1e-9, 0.02, 5.0] {
            let before = 0.05 * smooth_sign(qd / 0.02f64) + 0.01 * qd;
            assert_eq!(f.friction_torque_nm(qd).to_bits(), before.to_bits());
        }
    }

    #[test]
    fn stribeck_curve_runs_from_breakaway_to_coulomb() {
        let f = JointFriction {
            coulomb_nm: 0.05,
            breakaway_nm: 0.08,
            stribeck_velocity_rad_s: 0.1,
            ..JointFriction::default()
        };
        assert_eq!(f.stribeck_curve_nm(0.0), 0.08);
        assert!((f.stribeck_curve_nm(1.0) - 0.05).abs() < 1e-12);
        // At one Stribeck velocity the excess is down to 1/e.
        let at_vs = f.stribeck_curve_nm(0.1);
        assert!((at_vs - (0.05 + 0.03 / std::f64::consts::E)).abs() < 1e-15);
        assert_eq!(f.stribeck_curve_nm(-0.1), at_vs);
    }

    #[test]
    fn validate_checks_what_the_level_uses() {
        let below = JointFriction {
            coulomb_nm: 0.05,
            breakaway_nm: 0.02,
            ..JointFriction::default()
        };
        // Unused at CoulombViscous…
        assert!(below.validate().is_ok());
        // …and an error where it is used, naming the field and both numbers.
        for model in [FrictionModel::Stribeck, FrictionModel::Stiction] {
            let e = JointFriction { model, ..below }.validate().unwrap_err();
            assert_eq!(e.field, "friction.breakaway_nm");
            assert_eq!(e.value, 0.02);
            assert!(e.to_string().contains("0.05"), "{e}");
        }
        let no_tc = JointFriction {
            model: FrictionModel::Stiction,
            stick_time_constant_secs: 0.0,
            ..JointFriction::default()
        };
        assert_eq!(
            no_tc.validate().unwrap_err().field,
            "friction.stick_time_constant_secs"
        );
        let nan = JointFriction {
            viscous_nm_s_per_rad: f64::NAN,
            ..JointFriction::default()
        };
        assert_eq!(
            nan.validate().unwrap_err().field,
            "friction.viscous_nm_s_per_rad"
        );
        for model in FrictionModel::ALL {
            let f = JointFriction {
                model,
                ..JointFriction::default()
            };
            assert!(f.validate().is_ok(), "{model} defaults");
        }
    }

    #[test]
    fn only_stiction_limits_the_step() {
        assert_eq!(JointFriction::default().max_rk4_step_secs(), None);
        let s = JointFriction {
            model: FrictionModel::Stiction,
            ..JointFriction::default()
        };
        assert_eq!(s.max_rk4_step_secs(), Some(1.25 * 0.002));
        assert_eq!(s.substep_secs(), Some(0.25 * 0.002));
    }
}
