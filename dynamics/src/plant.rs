//! A leg model with its drives: what is simulated, and what the recorder's sim leg is.

use nalgebra::{SVector, Vector3};

use crate::{JointActuator, LegModel, SimError, rk4_step};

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
/// or is the given torque less friction for a torque command.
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

    /// The torque the drives apply at the joints, N·m.
    pub fn joint_torque_nm(
        &self,
        state: &LegState,
        command: &Command,
    ) -> Result<Vector3<f64>, SimError> {
        match (command, &self.actuators) {
            (Command::Torque(tau), None) => Ok(*tau),
            (Command::Torque(tau), Some(a)) => Ok(Vector3::from_fn(|i, _| {
                let qd = state.qd_rad_s[i];
                let f = &a[i].friction;
                let motor_friction = a[i].motor.efficiency
                    * a[i].motor.gear_ratio
                    * a[i].motor.torque_constant_nm_per_a
                    * a[i].motor.no_load_current_a
                    * f.smooth_sign(qd);
                tau[i] - motor_friction - f.friction_torque_nm(qd)
            })),
            (Command::Duty(duty), Some(a)) => Ok(Vector3::from_fn(|i, _| {
                a[i].joint_torque_nm(duty[i], state.qd_rad_s[i])
            })),
            (Command::Duty(_), None) => Err(SimError::DutyWithoutActuators),
        }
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
        let tau = self.joint_torque_nm(state, command)?;
        Ok(self.model.forward_dynamics_with_armature(
            &state.q_rad,
            &state.qd_rad_s,
            &tau,
            &self.armature_kg_m2(),
        ))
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

    /// One RK4 step of `dt_secs` with the command held: the control loop's view of the leg.
    pub fn step_rk4(
        &self,
        state: &LegState,
        command: &Command,
        dt_secs: f64,
    ) -> Result<LegState, SimError> {
        self.check(command)?;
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
