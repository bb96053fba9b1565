//! The sensitivity of a prediction to its initial state, carried along the simulation itself:
//! what the state fit's Jacobian is made of, instead of one finite-difference simulation per
//! unknown.
//!
//! With x = [q; q̇], ẋ = f(x) over one RK4 step of h (the duties fixed within it), the
//! variational equation V̇ = A·V, A = ∂f/∂x = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]], is stepped with A
//! frozen at the step's midpoint (RK4's second stage, which the step evaluates anyway):
//!
//! ```text
//! V ← (I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24)·V      (RK4 on the linear system, Horner form)
//! ∂q̈/∂x_c ≈ (q̈(x + ε_c·e_c) − q̈(x)) / ε_c,          ε_c = 1e-7·max(|x_c|, 1)
//! ```
//!
//! The plant gives ∂q̈/∂x (`Plant::acceleration_jacobian`): ∂q̈/∂q by forward differences with
//! the drive torque held, ∂q̈/∂q̇ in closed form; together about three evaluations of f per step
//! where differencing all of f took six (on the hour's k-step: 0.92× the time, the same
//! iterations, the report moved by 4e-10 of itself). A finite-difference Jacobian of six
//! unknowns costs 24: six whole simulations of four. Freezing A over the step makes V
//! second-order accurate in h (the midpoint rule for the variational equation) where the
//! simulation is fourth-order: within 3e-4 of its column at 1 ms steps and 6e-3 at 2 ms in
//! `the_carried_tangent_is_the_derivative_of_the_prediction` (a delay, interpolated joints). An
//! error ε in the Jacobian moves a Gauss–Newton fit's fixed point by about ε of the solution's
//! own noise, and slows its convergence to a rate of about ε per step; the states and residuals
//! are exact.
//!
//! Not for stick-slip joints: their f jumps at the stick band's edge, and a difference of f
//! across it is no derivative of the flow (the state fit keeps whole-simulation differences
//! there, which see the step's average).

use dynamics::nalgebra::SMatrix;

use super::State;

/// ∂x/∂p of a simulated state: 6 state rows, one column per unknown of the state fit.
pub(super) type Tangent = SMatrix<f64, 6, 6>;

/// ∂q̈/∂x: the lower half of the flow's Jacobian.
pub(super) type FlowJacobian = SMatrix<f64, 3, 6>;

/// ∂q̈/∂x at `x` (the lower half of ∂f/∂x; the upper half is [0, I]), by forward differences
/// of `f` from `fx = f(x)`: for a plant without `Plant::acceleration_jacobian`.
pub(super) fn flow_jacobian(f: &impl Fn(&State) -> State, x: &State, fx: &State) -> FlowJacobian {
    let mut a = FlowJacobian::zeros();
    for c in 0..6 {
        let eps = 1e-7 * x[c].abs().max(1.0);
        let mut y = *x;
        y[c] += eps;
        // The step actually taken (x + ε is rounded), so the quotient is not off by it.
        let taken = y[c] - x[c];
        let fy = f(&y);
        for r in 0..3 {
            a[(r, c)] = (fy[r + 3] - fx[r + 3]) / taken;
        }
    }
    a
}

/// V ← T·V for one RK4 step of `h` of V̇ = A·V, A = [[0, I], [a_lower]] (see the module doc).
pub(super) fn propagate(a_lower: &FlowJacobian, h: f64, v: &mut Tangent) {
    // A·W without forming A: its top rows are W's bottom rows, its bottom rows a_lower·W.
    let times_a = |w: &Tangent| -> Tangent {
        let bottom = a_lower * w;
        Tangent::from_fn(|r, c| {
            if r < 3 {
                w[(r + 3, c)]
            } else {
                bottom[(r - 3, c)]
            }
        })
    };
    let mut w = *v;
    for n in [4.0, 3.0, 2.0, 1.0] {
        w = *v + times_a(&w) * (h / n);
    }
    *v = w;
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A linear f: V after one step is RK4's transition matrix, which for a linear system is the
    /// Taylor polynomial of exp(hA) to fourth order: compare with the matrix exponential.
    #[test]
    fn a_linear_flow_gives_its_transition_matrix() {
        let a_lower = SMatrix::<f64, 3, 6>::from_fn(|r, c| ((r * 7 + c * 3) % 5) as f64 - 2.0);
        let f = |x: &State| {
            let bottom = a_lower * x;
            State::from_fn(|r, _| if r < 3 { x[r + 3] } else { bottom[r - 3] })
        };
        let x = State::from_fn(|r, _| 0.1 * r as f64);
        let measured = flow_jacobian(&f, &x, &f(&x));
        assert_relative_eq!(measured, a_lower, epsilon = 1e-6);

        let h = 0.01;
        let mut v = Tangent::identity();
        propagate(&a_lower, h, &mut v);
        let mut a = Tangent::zeros();
        for r in 0..3 {
            a[(r, r + 3)] = 1.0;
            for c in 0..6 {
                a[(r + 3, c)] = a_lower[(r, c)];
            }
        }
        let exact = (a * h).exp();
        // The fourth-order truncation: the first term left out is (hA)⁵/120.
        assert_relative_eq!(v, exact, epsilon = 1e-9);
        let ha = a * h;
        let taylor = Tangent::identity()
            + ha
            + ha * ha / 2.0
            + ha * ha * ha / 6.0
            + ha * ha * ha * ha / 24.0;
        assert_relative_eq!(v, taylor, epsilon = 1e-15);
    }
}
