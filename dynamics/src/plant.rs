//! A leg model with its drives: what is simulated, and what the recorder's sim leg is.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::leg_model::solve_spd;
use crate::stiction::{self, StickSlipJoint};
use crate::{
    FrictionModel, JointActuator, JointAngles, JointFriction, LegModel, SimError, rk4_step,
};

/// Joint angles and velocities of one leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegState {
    /// Relative joint angles θ1, θ2, θ3, rad.
    pub q_rad: Vector3<f64>,
    /// Joint velocities, rad/s.
    pub qd_rad_s: Vector3<f64>,
}

impl LegState {
    /// A state from angles and velocities.
    pub fn new(q_rad: Vector3<f64>, qd_rad_s: Vector3<f64>) -> Self {
        Self { q_rad, qd_rad_s }
    }

    /// The state as the ODE vector `[q; q̇]`.
    pub fn to_vector(&self) -> SVector<f64, 6> {
        SVector::<f64, 6>::from_fn(|i, _| {
            if i < 3 {
                self.q_rad[i]
            } else {
                self.qd_rad_s[i - 3]
            }
        })
    }

    /// The state from the ODE vector `[q; q̇]`.
    pub fn from_vector(x: &SVector<f64, 6>) -> Self {
        Self {
            q_rad: x.fixed_rows::<3>(0).into_owned(),
            qd_rad_s: x.fixed_rows::<3>(3).into_owned(),
        }
    }
}

/// What drives the joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Joint torques applied directly, N·m (an ideal torque source per joint).
    Torque(Vector3<f64>),
    /// PWM duty per joint in [−1, 1], through the motor and driver model.
    Duty(Vector3<f64>),
}

/// A leg model, optionally with a drive (motor, bridge, friction, rotor inertia) per joint.
///
/// Without actuators it is the rigid-body model alone (the paper's case). With actuators,
/// `(M + diag(N²·J_m))·q̈ = τ − C·q̇ − G` where τ comes from the motor model for a duty command,
/// or is the given torque less friction for a torque command. The dry friction of joints at the
/// [`FrictionModel::Stiction`] level is resolved with the whole leg (`stiction.rs`): it is part
/// of τ, but depends on the other joints through the coupled M.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant<M> {
    /// The rigid-body leg.
    pub model: M,
    /// One drive per joint, if any.
    pub actuators: Option<[JointActuator; 3]>,
}

impl<M: LegModel> Plant<M> {
    /// The rigid-body model alone: torque commands only.
    pub fn rigid(model: M) -> Self {
        Self {
            model,
            actuators: None,
        }
    }

    /// The model with a drive on every joint.
    pub fn with_actuators(model: M, actuators: [JointActuator; 3]) -> Self {
        Self {
            model,
            actuators: Some(actuators),
        }
    }

    /// Checks that the plant can take this kind of command.
    pub fn check(&self, command: &Command) -> Result<(), SimError> {
        match (command, &self.actuators) {
            (Command::Duty(_), None) => Err(SimError::DutyWithoutActuators),
            _ => Ok(()),
        }
    }

    /// The torque the drives apply at the joints, friction included, N·m: the τ of
    /// `(M + diag(N²·J_m))·q̈ + C·q̇ + G = τ`.
    pub fn joint_torque_nm(
        &self,
        state: &LegState,
        command: &Command,
    ) -> Result<Vector3<f64>, SimError> {
        Ok(self.resolve(state, command, None, None)?.0)
    }

    /// The drives' reflected rotor inertias N²·J_m (zero without actuators), kg·m².
    pub fn armature_kg_m2(&self) -> Vector3<f64> {
        match &self.actuators {
            Some(a) => Vector3::from_fn(|i, _| a[i].reflected_inertia_kg_m2()),
            None => Vector3::zeros(),
        }
    }

    /// Joint accelerations, rad/s².
    pub fn acceleration(
        &self,
        state: &LegState,
        command: &Command,
    ) -> Result<Vector3<f64>, SimError> {
        Ok(self.resolve(state, command, None, None)?.1)
    }

    /// Joint torques τ (friction included) and accelerations q̈, with `external_nm` (a contact:
    /// the simulated leg's hard stops) added to τ when given:
    /// `(M + diag(N²·J_m))·q̈ = τ + τ_ext − C·q̇ − G`.
    fn resolve(
        &self,
        state: &LegState,
        command: &Command,
        external_nm: Option<&Vector3<f64>>,
        angles: Option<&JointAngles>,
    ) -> Result<(Vector3<f64>, Vector3<f64>), SimError> {
        let (q, qd) = (&state.q_rad, &state.qd_rad_s);
        let mut applied = self.applied_torque_nm(state, command)?;
        if let Some(external) = external_nm {
            applied += external;
        }
        let armature = self.armature_kg_m2();
        let terms = match angles {
            Some(angles) => self.model.dynamics_terms_at(angles, qd),
            None => self.model.dynamics_terms(q, qd),
        };
        // `LegModel::forward_dynamics_with_armature`'s operations, on terms that may come from
        // known angles.
        let mass = terms.mass_matrix + Matrix3::from_diagonal(&armature);
        let rhs = applied - terms.coriolis_torque_nm - terms.gravity_torque_nm;
        let Some(joints) = self.stick_slip_joints(qd) else {
            return Ok((applied, solve_spd(&mass, &rhs)));
        };
        let (dry_friction, qdd) = stiction::resolve(&mass, &rhs, qd, &joints);
        Ok((applied - dry_friction, qdd))
    }

    /// The command's torque at each joint less its friction, except the dry friction of
    /// stick-slip joints, which [`Plant::resolve`] adds.
    pub(crate) fn applied_torque_nm(
        &self,
        state: &LegState,
        command: &Command,
    ) -> Result<Vector3<f64>, SimError> {
        match (command, &self.actuators) {
            (Command::Torque(tau), None) => Ok(*tau),
            (Command::Torque(tau), Some(a)) => Ok(Vector3::from_fn(|i, _| {
                let qd = state.qd_rad_s[i];
                let f = &a[i].friction;
                if f.model == FrictionModel::Stiction {
                    return tau[i] - f.viscous_nm_s_per_rad * qd;
                }
                let s = f.smooth_sign(qd);
                let motor_friction = a[i].motor.efficiency
                    * a[i].motor.gear_ratio
                    * a[i].motor.torque_constant_nm_per_a
                    * a[i].motor.no_load_current_a
                    * s;
                tau[i] - motor_friction - f.smoothed_torque_nm(qd, s)
            })),
            (Command::Duty(duty), Some(a)) => Ok(Vector3::from_fn(|i, _| {
                let qd = state.qd_rad_s[i];
                if a[i].friction.model == FrictionModel::Stiction {
                    a[i].drive_torque_nm(duty[i], qd) - a[i].friction.viscous_nm_s_per_rad * qd
                } else {
                    a[i].joint_torque_nm(duty[i], qd)
                }
            })),
            (Command::Duty(_), None) => Err(SimError::DutyWithoutActuators),
        }
    }

    /// The stick-slip joints' bounds at these velocities, or `None` if no joint has one.
    fn stick_slip_joints(&self, qd_rad_s: &Vector3<f64>) -> Option<[Option<StickSlipJoint>; 3]> {
        let a = self.actuators.as_ref()?;
        if a.iter()
            .all(|a| a.friction.model != FrictionModel::Stiction)
        {
            return None;
        }
        Some(std::array::from_fn(|i| {
            let bound_nm = a[i].stiction_bound_nm(qd_rad_s[i])?;
            Some(StickSlipJoint {
                bound_nm,
                rest_bound_nm: a[i].stiction_bound_nm(0.0)?,
                time_constant_secs: a[i].friction.stick_time_constant_secs,
            })
        }))
    }

    /// The longest fixed RK4 step the joints' friction allows (the shortest of
    /// [`crate::JointFriction::max_rk4_step_secs`]), and the joint that sets it; `None` if no
    /// joint limits the step.
    pub fn max_rk4_step_secs(&self) -> Option<(usize, f64)> {
        self.shortest(JointFriction::max_rk4_step_secs)
    }

    /// The RK4 step a caller that sub-steps (the analyzer's replay, the recorder's sim leg)
    /// should cut every interval to (the shortest of [`crate::JointFriction::substep_secs`]),
    /// and the joint that sets it; `None` if no joint asks for one.
    pub fn substep_secs(&self) -> Option<(usize, f64)> {
        self.shortest(JointFriction::substep_secs)
    }

    fn shortest(&self, step: impl Fn(&JointFriction) -> Option<f64>) -> Option<(usize, f64)> {
        self.actuators
            .as_ref()?
            .iter()
            .enumerate()
            .filter_map(|(j, a)| step(&a.friction).map(|h| (j, h)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Checks that a fixed step suits every joint's friction ([`Plant::max_rk4_step_secs`]).
    pub fn check_rk4_step(&self, dt_secs: f64) -> Result<(), SimError> {
        match self.max_rk4_step_secs() {
            Some((joint, max_step_secs)) if dt_secs > max_step_secs => {
                Err(SimError::StepTooLongForStiction {
                    joint,
                    step_secs: dt_secs,
                    max_step_secs,
                })
            }
            _ => Ok(()),
        }
    }

    /// `ẋ` for `x = [q; q̇]` under a command held constant. The command must suit the plant
    /// (see [`Plant::check`]); an unsuitable one gives NaN, which the integrators report.
    pub fn derivative(&self, x: &SVector<f64, 6>, command: &Command) -> SVector<f64, 6> {
        let state = LegState::from_vector(x);
        let qdd = match (command, &self.actuators) {
            // The rigid model under torque: the paper's case, and the hot path of its benchmark.
            (Command::Torque(tau), None) => {
                self.model
                    .forward_dynamics(&state.q_rad, &state.qd_rad_s, tau)
            }
            _ => self
                .acceleration(&state, command)
                .unwrap_or_else(|_| Vector3::repeat(f64::NAN)),
        };
        SVector::<f64, 6>::from_fn(|i, _| if i < 3 { x[i + 3] } else { qdd[i - 3] })
    }

    /// `ẋ` as [`Plant::derivative`] with an external joint torque `external_nm` added to the
    /// drives' (`(M + diag(N²·J_m))·q̈ = τ + τ_ext − C·q̇ − G`): a contact such as a hard stop.
    /// A caller that has no external torque calls [`Plant::derivative`], which this equals
    /// for `τ_ext = 0` up to the sign of zeros.
    pub fn derivative_with_external(
        &self,
        x: &SVector<f64, 6>,
        command: &Command,
        external_nm: &Vector3<f64>,
    ) -> SVector<f64, 6> {
        let state = LegState::from_vector(x);
        let qdd = self
            .resolve(&state, command, Some(external_nm), None)
            .map(|(_, qdd)| qdd)
            .unwrap_or_else(|_| Vector3::repeat(f64::NAN));
        SVector::<f64, 6>::from_fn(|i, _| if i < 3 { x[i + 3] } else { qdd[i - 3] })
    }

    /// `ẋ` when the duty changes within a step (an actuation delay moves each duty's start
    /// off the tick): the drive torques of the `duties`, each weighted by the fraction of the
    /// step it acts (the weights sum to 1), friction as for a duty command. Over a step of h
    /// split at s into duties a then b this is
    ///
    /// ```text
    /// τ_drive = (s/h)·τ(a, q̇) + (1 − s/h)·τ(b, q̇),   τ(d, q̇) = η·N·k·i(d, q̇)
    /// ```
    ///
    /// which gives the step's velocity change of the switched torque to first order and its
    /// position change to within s·(h − s)/2·Δq̈ to leading order, Δq̈ the jump in acceleration
    /// at the switch (an offset that does not accumulate: the per-step terms telescope), at the
    /// cost of one RK4 step instead of two. Tested at 2 ms (`tests/all/delay_blend.rs`): sliding,
    /// within it (plus 1e-6 rad where it is tiny); near zero speed, where the tanh friction
    /// changes on the scale of the step's velocity change, at most 8.5e-5 rad (a twentieth of an
    /// encoder count). One duty is
    /// exactly [`Command::Duty`]. Without actuators the result is NaN, like an unsuitable
    /// command.
    pub fn derivative_blended(
        &self,
        x: &SVector<f64, 6>,
        duties: &[(Vector3<f64>, f64)],
    ) -> SVector<f64, 6> {
        match self.blended_command(x, duties) {
            Some(command) => self.derivative(x, &command),
            None => SVector::<f64, 6>::repeat(f64::NAN),
        }
    }

    /// [`Plant::derivative_blended`] with the sines and cosines of x's angles taken from
    /// `angles` (whose `q_rad` are x's angles): for an integrator that knows them near this
    /// state ([`JointAngles::moved_to`]). With [`JointAngles::new`] it is
    /// [`Plant::derivative_blended`] to the bit.
    pub fn derivative_blended_at(
        &self,
        x: &SVector<f64, 6>,
        duties: &[(Vector3<f64>, f64)],
        angles: &JointAngles,
    ) -> SVector<f64, 6> {
        debug_assert_eq!(angles.q_rad, x.fixed_rows::<3>(0));
        let qdd = self
            .blended_command(x, duties)
            .and_then(|command| {
                let state = LegState::from_vector(x);
                self.resolve(&state, &command, None, Some(angles)).ok()
            })
            .map_or(Vector3::repeat(f64::NAN), |(_, qdd)| qdd);
        SVector::<f64, 6>::from_fn(|i, _| if i < 3 { x[i + 3] } else { qdd[i - 3] })
    }

    /// The command [`Plant::derivative_blended`] applies at state `x`: [`Command::Duty`] for
    /// one duty, else the blended drive torques as a [`Command::Torque`] (on a driven plant a
    /// torque command takes off the same friction a duty command does). `None` without
    /// actuators. For callers that add an external torque too (the sim's hard stops).
    pub fn blended_command(
        &self,
        x: &SVector<f64, 6>,
        duties: &[(Vector3<f64>, f64)],
    ) -> Option<Command> {
        match (duties, &self.actuators) {
            ([(duty, _)], _) => Some(Command::Duty(*duty)),
            (_, Some(a)) => Some(Command::Torque(Vector3::from_fn(|i, _| {
                duties
                    .iter()
                    .map(|(d, w)| w * a[i].drive_torque_nm(d[i], x[i + 3]))
                    .sum::<f64>()
            }))),
            (_, None) => None,
        }
    }

    /// One RK4 step of `dt_secs` with the command held: the control loop's view of the leg.
    /// A step longer than a stick-slip joint allows is refused
    /// ([`SimError::StepTooLongForStiction`]).
    pub fn step_rk4(
        &self,
        state: &LegState,
        command: &Command,
        dt_secs: f64,
    ) -> Result<LegState, SimError> {
        self.check(command)?;
        self.check_rk4_step(dt_secs)?;
        let x = rk4_step(
            |_, x| self.derivative(x, command),
            0.0,
            &state.to_vector(),
            dt_secs,
        );
        if x.iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite { t_secs: 0.0 });
        }
        Ok(LegState::from_vector(&x))
    }

    /// Kinetic energy of links and rotors, J.
    pub fn kinetic_energy(&self, state: &LegState) -> f64 {
        let rotors: f64 = (0..3)
            .map(|i| 0.5 * self.armature_kg_m2()[i] * state.qd_rad_s[i].powi(2))
            .sum();
        self.model.kinetic_energy(&state.q_rad, &state.qd_rad_s) + rotors
    }
}
