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

use super::error::DesignError;
use super::lyapunov;
use super::matrix::{fro, put, symmetrise};
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use faer::prelude::*;

/// Largest relative residual (see [`residual`]) accepted as a solution: anything above it means
/// the iteration did not converge, whatever the cause.
pub const MAX_RELATIVE_RESIDUAL: f64 = 1e-6;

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
/// let sol = quad_engine::control::design::riccati::solve(&a, &b, &Mat::identity(2, 2), &Mat::identity(1, 1)).unwrap();
/// assert!((sol.k[(0, 0)] - 1.0).abs() < 1e-12 && (sol.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
/// ```
///
/// Fails with [`DesignError::RiccatiShape`] on inconsistent shapes,
/// [`DesignError::RiccatiImaginaryAxis`] when the sign iteration breaks down, and
/// [`DesignError::RiccatiNotConverged`] when the result does not solve the equation to
/// [`MAX_RELATIVE_RESIDUAL`]; the Newton-Kleinman refinement passes on the Lyapunov solver's
/// errors ([`DesignError::LyapunovSingular`] when the iterate is not stabilising at all).
pub fn solve(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
) -> Result<Riccati, DesignError> {
    check_shapes(a, b, q, r)?;
    let rinv = r.partial_piv_lu().inverse();
    let g = b * &rinv * b.transpose();
    let (w, iterations) = sign_function_iteration(hamiltonian(a, &g, q))?;
    let guess = stabilising_solution(&w);
    let x = newton_kleinman_refinement(a, b, q, r, &rinv, guess)?;
    let k = &rinv * b.transpose() * &x;
    let relative_residual = residual(a, b, q, r, &x);
    if relative_residual.is_nan() || relative_residual > MAX_RELATIVE_RESIDUAL {
        return Err(DesignError::RiccatiNotConverged {
            residual: relative_residual,
            sign_iterations: iterations,
            max: MAX_RELATIVE_RESIDUAL,
        });
    }
    Ok(Riccati {
        x,
        k,
        relative_residual,
        sign_iterations: iterations,
    })
}

/// [`DesignError::RiccatiShape`] unless `A` is `n x n`, `B` is `n x m`, `Q` is `n x n` and
/// `R` is `m x m`.
fn check_shapes(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>) -> Result<(), DesignError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n
        || b.nrows() != n
        || q.nrows() != n
        || q.ncols() != n
        || r.nrows() != m
        || r.ncols() != m
    {
        return Err(DesignError::RiccatiShape {
            a: (a.nrows(), a.ncols()),
            b: (b.nrows(), b.ncols()),
            q: (q.nrows(), q.ncols()),
            r: (r.nrows(), r.ncols()),
        });
    }
    Ok(())
}

/// The Hamiltonian `H = [A, -G; -Q, -A^T]`, `G = B R^-1 B^T`.
fn hamiltonian(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut h = Mat::<f64>::zeros(2 * n, 2 * n);
    put(&mut h, 0, 0, a);
    put(&mut h, 0, n, &(-g));
    put(&mut h, n, 0, &(-q));
    put(&mut h, n, n, &(-(a.transpose().to_owned())));
    h
}

/// `sign(H)` by the scaled Newton iteration `Z <- (c Z + Z^-1 / c) / 2`,
/// `c = sqrt(|Z^-1| / |Z|)`, with the number of iterations used; stops when the relative change
/// drops below `1e-13` or after 100 iterations. Fails with
/// [`DesignError::RiccatiImaginaryAxis`] when the iteration breaks down (eigenvalues of `H` on
/// the imaginary axis make `Z` singular).
fn sign_function_iteration(h: Mat<f64>) -> Result<(Mat<f64>, usize), DesignError> {
    let size = h.nrows();
    let mut z = h;
    let mut iterations = 0;
    loop {
        iterations += 1;
        let zinv = z.partial_piv_lu().inverse();
        let c = (fro(&zinv) / fro(&z)).sqrt();
        let next = Mat::from_fn(size, size, |i, j| 0.5 * (c * z[(i, j)] + zinv[(i, j)] / c));
        let change = fro(&(&next - &z)) / fro(&next);
        z = next;
        if !change.is_finite() {
            return Err(DesignError::RiccatiImaginaryAxis);
        }
        if change < 1e-13 || iterations >= 100 {
            return Ok((z, iterations));
        }
    }
}

/// The stabilising solution from `W = sign(H)`: the least-squares solution of
/// `[W12; W22 + I] X = -[W11 + I; W21]` (column-pivoted QR), symmetrised.
fn stabilising_solution(w: &Mat<f64>) -> Mat<f64> {
    let n = w.nrows() / 2;
    let lhs = Mat::from_fn(2 * n, n, |i, j| {
        w[(i, n + j)] + if i == n + j { 1.0 } else { 0.0 }
    });
    let rhs = Mat::from_fn(2 * n, n, |i, j| {
        -(w[(i, j)] + if i == j { 1.0 } else { 0.0 })
    });
    symmetrise(&lhs.col_piv_qr().solve_lstsq(&rhs))
}

/// At most three Newton-Kleinman steps from the stabilising guess `x`: each solves the Lyapunov
/// equation `(A - B K)^T X + X (A - B K) + Q + K^T R K = 0` with `K = R^-1 B^T X`, stopping
/// early once the relative change drops below `1e-15`. Passes on the Lyapunov solver's errors.
fn newton_kleinman_refinement(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    rinv: &Mat<f64>,
    mut x: Mat<f64>,
) -> Result<Mat<f64>, DesignError> {
    for _ in 0..3 {
        let k = rinv * b.transpose() * &x;
        let acl = a - b * &k;
        let qk = q + k.transpose() * r * &k;
        let next = lyapunov::solve(&acl, &qk)?.p;
        let change = fro(&(&next - &x)) / fro(&next).max(f64::MIN_POSITIVE);
        x = next;
        if change < 1e-15 {
            break;
        }
    }
    Ok(x)
}
