//! Continuous algebraic Lyapunov equation `A^T P + P A + Q = 0`.
//!
//! Solved exactly through its Kronecker form `(I (x) A^T + A^T (x) I) vec(P) = -vec(Q)` with
//! faer's partially pivoted LU, followed by one step of iterative refinement. For the state
//! sizes here (n = 12 and 16, so 144 and 256 unknowns) this is a millisecond of design-time work
//! and as accurate as Bartels-Stewart.

use super::error::DesignError;
use super::matrix::{fro, symmetrise};
use faer::Mat;
use faer::prelude::*;

/// A solved Lyapunov equation with its residual.
#[derive(Clone, Debug)]
pub struct Lyapunov {
    /// The solution `P = P^T`.
    pub p: Mat<f64>,
    /// `||A^T P + P A + Q||_F / (2 ||A||_F ||P||_F + ||Q||_F)`.
    pub relative_residual: f64,
}

/// `A^T P + P A + Q` (the residual of the equation).
pub fn residual(a: &Mat<f64>, p: &Mat<f64>, q: &Mat<f64>) -> Mat<f64> {
    a.transpose() * p + p * a + q
}

/// Solves `A^T P + P A + Q = 0` for square `A` and symmetric `Q`.
///
/// Unique when no two eigenvalues of `A` sum to zero (for Hurwitz `A` and `Q > 0`, `P > 0`).
///
/// ```
/// use faer::Mat;
/// let a = Mat::from_fn(2, 2, |i, j| [[-1.0, 2.0], [0.0, -3.0]][i][j]);
/// let q = Mat::<f64>::identity(2, 2);
/// let sol = quad_engine::control::design::lyapunov::solve(&a, &q).unwrap();
/// assert!(sol.relative_residual < 1e-12);
/// ```
pub fn solve(a: &Mat<f64>, q: &Mat<f64>) -> Result<Lyapunov, DesignError> {
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return Err(DesignError::LyapunovShape {
            a: (a.nrows(), a.ncols()),
            q: (q.nrows(), q.ncols()),
        });
    }
    // Column-major vec: vec(A^T P) = (I (x) A^T) vec(P), vec(P A) = (A^T (x) I) vec(P).
    let nn = n * n;
    let mut m = Mat::<f64>::zeros(nn, nn);
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i; // element P(i, j)
            for k in 0..n {
                // (A^T P)(i, j) = sum_k A(k, i) P(k, j)
                m[(row, j * n + k)] += a[(k, i)];
                // (P A)(i, j) = sum_k P(i, k) A(k, j)
                m[(row, k * n + i)] += a[(k, j)];
            }
        }
    }
    let rhs = Mat::from_fn(nn, 1, |r, _| -q[(r % n, r / n)]);
    let lu = m.partial_piv_lu();
    let mut v = lu.solve(&rhs);
    // One step of iterative refinement.
    let r = &rhs - &m * &v;
    v = &v + lu.solve(&r);
    let p = symmetrise(&Mat::from_fn(n, n, |i, j| v[(j * n + i, 0)]));
    if !p.norm_l2().is_finite() {
        return Err(DesignError::LyapunovSingular);
    }
    let relative_residual =
        fro(&residual(a, &p, q)) / (2.0 * fro(a) * fro(&p) + fro(q)).max(f64::MIN_POSITIVE);
    Ok(Lyapunov {
        p,
        relative_residual,
    })
}
