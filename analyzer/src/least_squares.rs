//! The pieces of least squares the analyzer uses in more than one place: a forward-difference
//! Jacobian and the normal equations. The state fit of every prediction window (a few unknowns,
//! a short simulation: sequential), the model fit (a dozen parameters, each column a replay of the
//! whole recording: columns in parallel) and the fit's covariance all use these.
//!
//! ```text
//! J[:, c] ≈ (r(x + h_c·e_c) − r(x)) / h_c          (forward difference, h_c = step(c, x_c))
//! J[:, c] ≈ (r(x + h·e_c) − r(x − h·e_c)) / 2h      (central, where x − h is allowed)
//! JᵀJ·δ = −Jᵀr                                      (the Gauss-Newton step; LM adds λ·diag)
//! ```
//!
//! Columns are stored one `Vec` per unknown (`jac[c][i] = ∂r_i/∂x_c`), the layout every user
//! here takes dot products of.

use dynamics::nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// One Jacobian column: a failed evaluation (a prediction that is not finite) gives zeros, so the
/// step simply does not move that unknown.
fn column(
    c: usize,
    x: &[f64],
    r0: &[f64],
    step: &impl Fn(usize, f64) -> f64,
    eval: &impl Fn(&[f64]) -> Option<Vec<f64>>,
) -> Vec<f64> {
    let h = step(c, x[c]);
    let mut xc = x.to_vec();
    xc[c] += h;
    match eval(&xc) {
        Some(r) => r.iter().zip(r0).map(|(a, b)| (a - b) / h).collect(),
        None => vec![0.0; r0.len()],
    }
}

/// Forward-difference columns ∂r/∂x_c for each of `columns`, one after the other.
pub fn jacobian_columns(
    columns: &[usize],
    x: &[f64],
    r0: &[f64],
    step: impl Fn(usize, f64) -> f64,
    eval: impl Fn(&[f64]) -> Option<Vec<f64>>,
) -> Vec<Vec<f64>> {
    columns
        .iter()
        .map(|&c| column(c, x, r0, &step, &eval))
        .collect()
}

/// As [`jacobian_columns`], the columns computed in parallel (each is an independent simulation).
pub fn jacobian_columns_parallel(
    columns: &[usize],
    x: &[f64],
    r0: &[f64],
    step: impl Fn(usize, f64) -> f64 + Sync,
    eval: impl Fn(&[f64]) -> Option<Vec<f64>> + Sync,
) -> Vec<Vec<f64>> {
    columns
        .par_iter()
        .map(|&c| column(c, x, r0, &step, &eval))
        .collect()
}

/// Central-difference columns ∂r/∂x_c for each of `columns`, in parallel; a column whose
/// unknown may not go down by `h` (`can_go_down(c)` false: it sits at a bound) is a forward
/// difference instead. A failed evaluation gives zeros.
pub fn central_columns_parallel(
    columns: &[usize],
    x: &[f64],
    r0: &[f64],
    h: f64,
    can_go_down: impl Fn(usize) -> bool + Sync,
    eval: impl Fn(&[f64]) -> Option<Vec<f64>> + Sync,
) -> Vec<Vec<f64>> {
    // Every evaluation is its own task, so both sides of all columns share the cores.
    let tasks: Vec<(usize, f64)> = columns
        .iter()
        .flat_map(|&c| {
            let down = can_go_down(c);
            [(c, h), (c, if down { -h } else { 0.0 })]
        })
        .collect();
    let results: Vec<Option<Vec<f64>>> = tasks
        .par_iter()
        .map(|&(c, dx)| {
            if dx == 0.0 {
                return Some(r0.to_vec());
            }
            let mut xc = x.to_vec();
            xc[c] += dx;
            eval(&xc)
        })
        .collect();
    results
        .chunks(2)
        .zip(tasks.chunks(2))
        .map(|(pair, t)| match (&pair[0], &pair[1]) {
            (Some(up), Some(down)) => {
                let span = t[0].1 - t[1].1;
                up.iter().zip(down).map(|(a, b)| (a - b) / span).collect()
            }
            _ => vec![0.0; r0.len()],
        })
        .collect()
}

/// JᵀJ from the Jacobian's columns.
pub fn normal_matrix(jac: &[Vec<f64>]) -> DMatrix<f64> {
    let p = jac.len();
    DMatrix::from_fn(p, p, |a, b| dot(&jac[a], &jac[b]))
}

/// The weakest direction of the column-normalised JᵀJ (the columns' correlation matrix
/// D⁻¹·JᵀJ·D⁻¹, D = diag(JᵀJ)^½): its smallest eigenvalue, and the column with the largest share
/// of that eigenvector, the parameter most nearly a combination of the others. A zero (or not
/// finite) column is its own weakest direction, with eigenvalue 0. `None` without columns.
pub fn weakest_direction(jac: &[Vec<f64>]) -> Option<(usize, f64)> {
    let a = normal_matrix(jac);
    let n = a.nrows();
    if let Some(zero) = (0..n).position(|k| !(a[(k, k)] > 0.0 && a[(k, k)].is_finite())) {
        return Some((zero, 0.0));
    }
    let d = DVector::from_fn(n, |k, _| 1.0 / a[(k, k)].sqrt());
    let corr = DMatrix::from_fn(n, n, |x, y| a[(x, y)] * d[x] * d[y]);
    let eig = corr.symmetric_eigen();
    let (k_min, &lambda_min) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let v = eig.eigenvectors.column(k_min);
    let worst = (0..n).max_by(|&x, &y| v[x].abs().total_cmp(&v[y].abs()))?;
    Some((worst, lambda_min))
}

/// Jᵀr.
pub fn gradient(jac: &[Vec<f64>], r: &[f64]) -> DVector<f64> {
    DVector::from_fn(jac.len(), |a, _| dot(&jac[a], r))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Σ r².
pub fn sum_of_squares(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// r(x) = (x0², x0·x1, 3·x1): J = [[2x0, x1, 0], [0, x0, 3]] by columns.
    fn residuals(x: &[f64]) -> Option<Vec<f64>> {
        Some(vec![x[0] * x[0], x[0] * x[1], 3.0 * x[1]])
    }

    #[test]
    fn forward_differences_match_the_analytic_jacobian_in_both_forms() {
        let x = [1.5, -2.0];
        let r0 = residuals(&x).unwrap();
        let step = |_: usize, v: f64| 1e-7 * v.abs().max(1.0);
        let seq = jacobian_columns(&[0, 1], &x, &r0, step, residuals);
        let par = jacobian_columns_parallel(&[0, 1], &x, &r0, step, residuals);
        assert_eq!(seq, par);
        let want = [[3.0, -2.0, 0.0], [0.0, 1.5, 3.0]];
        for c in 0..2 {
            for i in 0..3 {
                assert_relative_eq!(seq[c][i], want[c][i], epsilon = 1e-5);
            }
        }
        let a = normal_matrix(&seq);
        assert_relative_eq!(a[(0, 1)], -3.0, epsilon = 1e-4);
        assert_relative_eq!(
            gradient(&seq, &r0)[1],
            1.5 * -3.0 + 3.0 * -6.0,
            epsilon = 1e-4
        );
    }

    #[test]
    fn central_differences_are_exact_for_a_quadratic_and_one_sided_at_a_bound() {
        let x = [1.5, -2.0];
        let r0 = residuals(&x).unwrap();
        // r is quadratic in x: central differences are exact up to rounding at any step.
        let cols = central_columns_parallel(&[0, 1], &x, &r0, 0.25, |_| true, residuals);
        let want = [[3.0, -2.0, 0.0], [0.0, 1.5, 3.0]];
        for c in 0..2 {
            for i in 0..3 {
                assert_relative_eq!(cols[c][i], want[c][i], epsilon = 1e-12);
            }
        }
        // Unknown 0 may not go down: forward, off by h for the x0² term.
        let one_sided = central_columns_parallel(&[0], &x, &r0, 0.25, |c| c != 0, residuals);
        assert_relative_eq!(one_sided[0][0], 3.0 + 0.25, epsilon = 1e-12);
    }

    #[test]
    fn a_failed_evaluation_gives_a_zero_column() {
        let cols = jacobian_columns(&[0], &[1.0], &[1.0], |_, _| 1e-3, |_| None);
        assert_eq!(cols, vec![vec![0.0]]);
    }
}
