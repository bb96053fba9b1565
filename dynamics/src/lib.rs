//! The Mini-Bot leg as a dynamical system.
//!
//! - [`PlanarLeg`]: the paper's Euler-Lagrange model (Table II), which reproduces its Table IV
//!   with the [`Preset::Paper`] parameters.
//! - [`SpatialLeg`]: the real geometry (side-swing hip about the body's x axis).
//! - [`LegModel`]: the one trait over both: M(q), C(q, q̇) by Christoffel symbols, G(q),
//!   forward and inverse dynamics, energies, link ends O1–O4.
//! - [`JointActuator`]: DC gearmotor + [`L298Driver`] channel (with its current limit) +
//!   [`JointFriction`], a ladder of [`FrictionModel`]s up to stiction that holds; [`Encoder`].
//! - [`Plant`] and [`Simulation`]: model + drives + commands → trajectory, integrated with
//!   RK4 at the control rate, adaptive Dormand-Prince 5(4) or adaptive DOP853 (order 8, dense
//!   output).
//!
//! SI units and radians throughout. This crate does no I/O.

// `!(x > 0.0)` is how this crate rejects NaN along with the out-of-range values; `partial_cmp`
// would hide that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

mod actuator;
mod driver;
mod encoder;
mod error;
mod friction;
mod integrate;
mod joint_angles;
mod leg_model;
mod params;
mod planar;
mod plant;
mod plant_jacobian;
mod quadruped;
mod simulate;
mod spatial;
mod stiction;

pub use actuator::{GearMotor, JointActuator, rpm_to_rad_s};
pub use driver::{DecayMode, L298Driver};
pub use encoder::Encoder;
pub use error::{InvalidParameter, SimError};
pub use friction::{FrictionModel, JointFriction};
pub use integrate::{AdaptiveOptions, Dop853, Dopri5, IntegrationStats, rk4_step};
pub use joint_angles::JointAngles;
pub use leg_model::{DynamicsTerms, LegModel};
pub use params::{
    BodyParams, LegParams, PAPER_GRAVITY_M_S2, Preset, STANDARD_GRAVITY_M_S2, UnknownName,
};
pub use planar::PlanarLeg;
pub use plant::{Command, LegState, Plant};
pub use quadruped::{LegCorner, Quadruped};
pub use simulate::{CommandSchedule, Integrator, Simulation, Trajectory};
pub use spatial::SpatialLeg;

/// Re-exported so users name the same nalgebra types as this crate.
pub use nalgebra;
pub use nalgebra::{Matrix3, Point3, Vector3};
