//! Matrix exponential for the zero-order-hold discretisation of the L1 predictor: scaling and
//! squaring with a Taylor series. At `dt = 1 ms` the scaled argument is tiny, so 20 terms are
//! exact to rounding.

use super::matrix::fro;
use faer::Mat;

/// `exp(M)` for a square matrix.
pub fn expm(m: &Mat<f64>) -> Mat<f64> {
    let n = m.nrows();
    let norm = fro(m);
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scaled = Mat::from_fn(n, n, |i, j| m[(i, j)] / 2f64.powi(squarings));
    let mut result = Mat::<f64>::identity(n, n);
    let mut term = Mat::<f64>::identity(n, n);
    for k in 1..=20 {
        term = &term * &scaled;
        let inv_k = 1.0 / k as f64;
        term = Mat::from_fn(n, n, |i, j| term[(i, j)] * inv_k);
        result = &result + &term;
    }
    for _ in 0..squarings {
        result = &result * &result;
    }
    result
}

/// Zero-order-hold discretisation of `x_dot = A x + B u` over `dt`: returns `(Phi, Gamma)` with
/// `x[k+1] = Phi x[k] + Gamma u[k]`, from `exp([A B; 0 0] dt)`.
pub fn zoh(a: &Mat<f64>, b: &Mat<f64>, dt: f64) -> (Mat<f64>, Mat<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let aug = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)] * dt,
        (true, false) => b[(i, j - n)] * dt,
        _ => 0.0,
    });
    let e = expm(&aug);
    (
        Mat::from_fn(n, n, |i, j| e[(i, j)]),
        Mat::from_fn(n, m, |i, j| e[(i, n + j)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_of_a_rotation_generator() {
        let w = 3.0;
        let m = Mat::from_fn(2, 2, |i, j| [[0.0, -w], [w, 0.0]][i][j]);
        let e = expm(&m);
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-13 && (e[(1, 0)] - w.sin()).abs() < 1e-13);
    }

    #[test]
    fn zoh_of_an_integrator_is_dt() {
        let (phi, gamma) = zoh(&Mat::zeros(1, 1), &Mat::identity(1, 1), 1e-3);
        assert!((phi[(0, 0)] - 1.0).abs() < 1e-15 && (gamma[(0, 0)] - 1e-3).abs() < 1e-18);
    }
}
