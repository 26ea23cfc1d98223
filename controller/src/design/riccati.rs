//! Continuous algebraic Riccati equation `A^T X + X A - X B R^-1 B^T X + Q = 0` (eq. 44).
//!
//! Solved in two stages, both on faer's dense decompositions:
//! 1. the matrix sign function of the Hamiltonian `H = [A, -G; -Q, -A^T]`, `G = B R^-1 B^T`,
//!    by the scaled Newton iteration `Z <- (c Z + Z^-1 / c) / 2`, `c = sqrt(|Z^-1| / |Z|)`
//!    (LU inverses); the stabilising
//!    solution is the least-squares solution of `[W12; W22 + I] X = -[W11 + I; W21]`
//!    (column-pivoted QR), `W = sign(H)`;
//! 2. Newton-Kleinman refinement from that stabilising guess: each step solves the Lyapunov
//!    equation `(A - B K)^T X + X (A - B K) + Q + K^T R K = 0`, which drives the residual to
//!    rounding level.

use super::lyapunov;
use super::matrix::{fro, put, symmetrise};
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use faer::prelude::*;

/// A solved Riccati equation.
#[derive(Clone, Debug)]
pub struct Riccati {
    /// The stabilising solution `X = X^T >= 0`.
    pub x: Mat<f64>,
    /// The optimal gain `K = R^-1 B^T X` (eq. 43), for `u = -K x`.
    pub k: Mat<f64>,
    /// `||residual||_F / (2 ||A^T X||_F + ||X G X||_F + ||Q||_F)`.
    pub relative_residual: f64,
    /// Sign-function iterations used.
    pub sign_iterations: usize,
}

/// The Riccati residual `A^T X + X A - X B R^-1 B^T X + Q` and its relative size.
pub fn residual(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>, x: &Mat<f64>) -> f64 {
    let rinv = r.partial_piv_lu().inverse();
    let g = b * &rinv * b.transpose();
    let atx = a.transpose() * x;
    let xgx = x * &g * x;
    let res = &atx + atx.transpose() - &xgx + q;
    fro(&res) / (2.0 * fro(&atx) + fro(&xgx) + fro(q)).max(f64::MIN_POSITIVE)
}

/// Solves the CARE for `(A, B, Q, R)` and returns the stabilising solution and LQR gain.
///
/// ```
/// use faer::Mat;
/// // Double integrator, Q = I, R = 1: K = [1, sqrt(3)].
/// let a = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 1 { 1.0 } else { 0.0 });
/// let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
/// let sol = controller::design::riccati::solve(&a, &b, &Mat::identity(2, 2), &Mat::identity(1, 1)).unwrap();
/// assert!((sol.k[(0, 0)] - 1.0).abs() < 1e-12 && (sol.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
/// ```
pub fn solve(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>) -> Result<Riccati, String> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.nrows() != n || r.nrows() != m || r.ncols() != m {
        return Err("Riccati: inconsistent matrix shapes".into());
    }
    let rinv = r.partial_piv_lu().inverse();
    let g = b * &rinv * b.transpose();

    // Hamiltonian.
    let mut h = Mat::<f64>::zeros(2 * n, 2 * n);
    put(&mut h, 0, 0, a);
    put(&mut h, 0, n, &(-&g));
    put(&mut h, n, 0, &(-q));
    put(&mut h, n, n, &(-(a.transpose().to_owned())));

    // Scaled Newton iteration for sign(H).
    let mut z = h;
    let mut iterations = 0;
    loop {
        iterations += 1;
        let zinv = z.partial_piv_lu().inverse();
        let c = (fro(&zinv) / fro(&z)).sqrt();
        let next = Mat::from_fn(2 * n, 2 * n, |i, j| {
            0.5 * (c * z[(i, j)] + zinv[(i, j)] / c)
        });
        let change = fro(&(&next - &z)) / fro(&next);
        z = next;
        if !change.is_finite() {
            return Err(
                "Riccati: the Hamiltonian has eigenvalues on the imaginary axis \
                        (is (A, B) stabilisable and (Q, A) detectable?)"
                    .into(),
            );
        }
        if change < 1e-13 || iterations >= 100 {
            break;
        }
    }

    // [W12; W22 + I] X = -[W11 + I; W21]
    let lhs = Mat::from_fn(2 * n, n, |i, j| {
        z[(i, n + j)] + if i == n + j { 1.0 } else { 0.0 }
    });
    let rhs = Mat::from_fn(2 * n, n, |i, j| {
        -(z[(i, j)] + if i == j { 1.0 } else { 0.0 })
    });
    let mut x = symmetrise(&lhs.col_piv_qr().solve_lstsq(&rhs));

    // Newton-Kleinman refinement.
    for _ in 0..3 {
        let k = &rinv * b.transpose() * &x;
        let acl = a - b * &k;
        let qk = q + k.transpose() * r * &k;
        let next = lyapunov::solve(&acl, &qk)?.p;
        let change = fro(&(&next - &x)) / fro(&next).max(f64::MIN_POSITIVE);
        x = next;
        if change < 1e-15 {
            break;
        }
    }
    let k = &rinv * b.transpose() * &x;
    let relative_residual = residual(a, b, q, r, &x);
    if !relative_residual.is_finite() {
        return Err("Riccati: no finite stabilising solution".into());
    }
    Ok(Riccati {
        x,
        k,
        relative_residual,
        sign_iterations: iterations,
    })
}
