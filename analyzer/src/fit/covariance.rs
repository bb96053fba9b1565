//! Standard errors of a least-squares fit whose residuals come in correlated blocks.
//!
//! The cluster-robust ("sandwich") covariance with one cluster per
//! prediction window, `A⁻¹·(Σ_w g_w·g_wᵀ)·A⁻¹·W/(W − P)` with `A = JᵀJ` and `g_w = J_wᵀ·r_w`:
//! errors within a window are strongly correlated (one wrong initial velocity spoils all of
//! them), so the textbook `σ²·A⁻¹` would be too optimistic; the larger of the two is reported.

use dynamics::nalgebra::{DMatrix, DVector};

use crate::least_squares::{normal_matrix, weakest_direction};

/// The two estimates of the parameters' covariance, in the units of the Jacobian's columns.
#[derive(Debug, Clone)]
pub struct Covariance {
    /// Cluster-robust: `A⁻¹·(Σ_w g_w·g_wᵀ)·A⁻¹·W/(W − P)`.
    pub sandwich: DMatrix<f64>,
    /// Textbook: `σ²·A⁻¹`, σ² = S/(n − P).
    pub classic: DMatrix<f64>,
}

impl Covariance {
    /// Both estimates, or `None` when JᵀJ is singular.
    pub fn new(
        jac: &[Vec<f64>],
        r: &[f64],
        sum_sq: f64,
        windows: &[std::ops::Range<usize>],
    ) -> Option<Self> {
        let p = jac.len();
        let a = normal_matrix(jac);
        let a_inv = a.try_inverse()?;
        let mut b = DMatrix::<f64>::zeros(p, p);
        for w in windows {
            let g = DVector::from_fn(p, |k, _| {
                jac[k][w.clone()]
                    .iter()
                    .zip(&r[w.clone()])
                    .map(|(x, y)| x * y)
                    .sum::<f64>()
            });
            b += &g * g.transpose();
        }
        let clusters = windows.len() as f64;
        let correction = if clusters > p as f64 {
            clusters / (clusters - p as f64)
        } else {
            f64::INFINITY
        };
        let sandwich = &a_inv * b * &a_inv * correction;
        let dof = (r.len() as f64 - p as f64).max(1.0);
        let classic = &a_inv * (sum_sq / dof);
        Some(Self { sandwich, classic })
    }

    /// Per parameter the larger of the two standard errors.
    pub fn standard_errors(&self) -> Vec<f64> {
        (0..self.sandwich.nrows())
            .map(|k| {
                self.sandwich[(k, k)]
                    .max(self.classic[(k, k)])
                    .max(0.0)
                    .sqrt()
            })
            .collect()
    }

    /// The parameters' correlation matrix, from the cluster-robust covariance (the one that
    /// knows the errors within a window are shared).
    pub fn correlation(&self) -> DMatrix<f64> {
        let c = &self.sandwich;
        let d: Vec<f64> = (0..c.nrows()).map(|k| c[(k, k)].max(0.0).sqrt()).collect();
        DMatrix::from_fn(c.nrows(), c.ncols(), |a, b| {
            let den = d[a] * d[b];
            if den > 0.0 { c[(a, b)] / den } else { 0.0 }
        })
    }
}

/// The covariance of the parameters the data determine, and which those are.
///
/// JᵀJ can be exactly singular after a fit: a parameter left where it no longer moves the
/// prediction (a Stribeck velocity driven to its floor makes its breakaway act on no tick) has
/// a zero column, or one that is exactly a combination of others. Its error is then unbounded,
/// but that says nothing about the rest. So, while JᵀJ is singular, the column that is zero or
/// has the largest share of the weakest direction of the column-normalised JᵀJ is set aside,
/// and the others are estimated without it. Returns the indices (into `jac`) kept, ascending,
/// and their covariance (`None` when none is left).
pub fn of_the_determined(
    jac: &[Vec<f64>],
    r: &[f64],
    sum_sq: f64,
    windows: &[std::ops::Range<usize>],
) -> (Vec<usize>, Option<Covariance>) {
    let mut kept: Vec<usize> = (0..jac.len()).collect();
    while !kept.is_empty() {
        let cols: Vec<Vec<f64>> = kept.iter().map(|&k| jac[k].clone()).collect();
        if let Some(c) = Covariance::new(&cols, r, sum_sq, windows) {
            return (kept, Some(c));
        }
        let (worst, _) = weakest_direction(&cols).expect("kept is not empty");
        kept.remove(worst);
    }
    (kept, None)
}

/// Standard errors of the parameters, in the units of the Jacobian's columns (infinite when
/// JᵀJ is singular).
#[cfg(test)]
pub fn standard_errors(
    jac: &[Vec<f64>],
    r: &[f64],
    sum_sq: f64,
    windows: &[std::ops::Range<usize>],
) -> Vec<f64> {
    match Covariance::new(jac, r, sum_sq, windows) {
        Some(c) => c.standard_errors(),
        None => vec![f64::INFINITY; jac.len()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn independent_residuals_give_the_textbook_error() {
        // One parameter, four residuals each its own window: both estimates are 1/3.
        let jac = vec![vec![1.0; 4]];
        let r = [1.0, -1.0, 1.0, -1.0];
        let windows: Vec<_> = (0..4).map(|k| k..k + 1).collect();
        let std = standard_errors(&jac, &r, 4.0, &windows);
        assert_relative_eq!(std[0], (1.0f64 / 3.0).sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn two_parameters_that_share_a_column_direction_are_correlated() {
        // Columns (1, 1, 1, 1) and (1, 1, 1, 0.9): nearly the same direction, so their
        // estimates trade off (correlation close to −1).
        let jac = vec![vec![1.0; 4], vec![1.0, 1.0, 1.0, 0.9]];
        let r = [0.1, -0.2, 0.15, -0.05];
        let windows: Vec<_> = (0..4).map(|k| k..k + 1).collect();
        let c = Covariance::new(&jac, &r, 0.075, &windows).unwrap();
        let rho = c.correlation();
        assert_relative_eq!(rho[(0, 0)], 1.0, epsilon = 1e-12);
        assert!(rho[(0, 1)] < -0.9, "{rho}");
    }

    #[test]
    fn a_zero_column_is_set_aside_and_the_others_keep_their_errors() {
        // Regression (seed 12's `stiction` fit, MuJoCo leg): one parameter at a point where it
        // moved nothing made JᵀJ singular, and every parameter was reported ±∞.
        let x = vec![1.0, 2.0, 3.0, 4.0];
        let zero = vec![0.0; 4];
        let r = [0.1, -0.2, 0.15, -0.05];
        let windows: Vec<_> = (0..4).map(|k| k..k + 1).collect();
        let (kept, c) = of_the_determined(&[x.clone(), zero, x.clone()], &r, 0.075, &windows);
        // Columns 0 and 2 are the same: one of them goes too, the other keeps the error it
        // has alone.
        assert_eq!(kept.len(), 1, "{kept:?}");
        assert_ne!(kept[0], 1);
        let alone = standard_errors(&[x], &r, 0.075, &windows);
        assert_relative_eq!(c.unwrap().standard_errors()[0], alone[0], epsilon = 1e-12);
        // A regular problem keeps every column, with the same covariance as before.
        let jac = vec![vec![1.0; 4], vec![1.0, 1.0, 1.0, 0.9]];
        let (kept, c) = of_the_determined(&jac, &r, 0.075, &windows);
        assert_eq!(kept, vec![0, 1]);
        assert_eq!(
            c.unwrap().standard_errors(),
            standard_errors(&jac, &r, 0.075, &windows)
        );
    }

    #[test]
    fn correlated_residuals_widen_the_error() {
        // Two windows whose residuals share a sign: the sandwich (1) beats the textbook (1/3).
        let jac = vec![vec![1.0; 4]];
        let r = [1.0, 1.0, -1.0, -1.0];
        let std = standard_errors(&jac, &r, 4.0, &[0..2, 2..4]);
        assert_relative_eq!(std[0], 1.0, epsilon = 1e-12);
    }
}
