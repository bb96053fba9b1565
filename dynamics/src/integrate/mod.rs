//! Explicit Runge-Kutta integrators for `ẏ = f(t, y)` on fixed-size states.

mod dopri5;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Options, IntegrationStats};
pub use rk4::rk4_step;
