//! Matrix exponential for the zero-order-hold discretisation of the L1 predictor.
//!
//! The exponential is nalgebra's [`nalgebra::DMatrix::exp`]: Al-Mohy and Higham's Pade
//! approximation with scaling and squaring (degree 3 to 13, chosen from norm estimates so the
//! truncation error stays below the unit roundoff). That is the method of choice for dense
//! matrices (Moler and Van Loan's "nineteen dubious ways", revisited) and, unlike a fixed-length
//! Taylor series, stays accurate for large or non-normal arguments, so it is used rather than
//! maintaining a hand-written series here. The design works on faer matrices; this module
//! converts to nalgebra and back (a 16 x 16 copy, once, at start-up).

use faer::Mat;
use nalgebra::DMatrix;

/// `exp(M)` for a square matrix. Panics if `M` is not square (a programming error at design
/// time).
pub fn expm(m: &Mat<f64>) -> Mat<f64> {
    let n = m.nrows();
    assert_eq!(m.ncols(), n, "expm of a non-square matrix");
    if n == 0 {
        return Mat::zeros(0, 0);
    }
    let e = DMatrix::from_fn(n, n, |i, j| m[(i, j)]).exp();
    Mat::from_fn(n, n, |i, j| e[(i, j)])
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

    fn mat<const R: usize, const C: usize>(v: [[f64; C]; R]) -> Mat<f64> {
        Mat::from_fn(R, C, |i, j| v[i][j])
    }

    fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
        assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
        (a - b).norm_max()
    }

    #[test]
    fn exponential_of_a_rotation_generator() {
        let w = 3.0;
        let m = Mat::from_fn(2, 2, |i, j| [[0.0, -w], [w, 0.0]][i][j]);
        let e = expm(&m);
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-13 && (e[(1, 0)] - w.sin()).abs() < 1e-13);
    }

    #[test]
    fn exponential_of_a_diagonal_matrix_is_elementwise() {
        // Includes arguments large enough to need scaling and squaring.
        let d = [-7.5, -0.3, 0.0, 1e-3, 2.0, 12.0];
        let m = Mat::from_fn(6, 6, |i, j| if i == j { d[i] } else { 0.0 });
        let e = expm(&m);
        for i in 0..6 {
            for j in 0..6 {
                let want = if i == j { d[i].exp() } else { 0.0 };
                assert!(
                    (e[(i, j)] - want).abs() <= 1e-13 * want.abs().max(1.0),
                    "exp(D)[{i}][{j}] = {}, want {want}",
                    e[(i, j)]
                );
            }
        }
    }

    #[test]
    fn exponential_of_a_nilpotent_matrix_is_its_finite_series() {
        // N strictly upper triangular, N^3 = 0: exp(N) = I + N + N^2 / 2 exactly.
        let n = mat([[0.0, 2.0, -3.0], [0.0, 0.0, 5.0], [0.0, 0.0, 0.0]]);
        let want = mat([[1.0, 2.0, 2.0], [0.0, 1.0, 5.0], [0.0, 0.0, 1.0]]);
        assert!(max_diff(&expm(&n), &want) < 1e-13, "{:?}", expm(&n));
        // A large nilpotent argument (norm 1e3), far outside a plain Taylor series' range.
        let big = mat([[0.0, 1e3], [0.0, 0.0]]);
        let want = mat([[1.0, 1e3], [0.0, 1.0]]);
        assert!(max_diff(&expm(&big), &want) < 1e-9, "{:?}", expm(&big));
    }

    #[test]
    fn exponential_of_a_jordan_block() {
        // exp([l 1; 0 l] t) = e^(l t) [1 t; 0 1].
        let (l, t) = (-4.0, 0.7);
        let e = expm(&mat([[l * t, t], [0.0, l * t]]));
        let s = (l * t).exp();
        let want = mat([[s, s * t], [0.0, s]]);
        assert!(max_diff(&e, &want) < 1e-15, "{e:?}");
    }

    #[test]
    fn zoh_of_an_integrator_is_dt() {
        let (phi, gamma) = zoh(&Mat::zeros(1, 1), &Mat::identity(1, 1), 1e-3);
        assert!((phi[(0, 0)] - 1.0).abs() < 1e-15 && (gamma[(0, 0)] - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn zoh_of_a_double_integrator_is_exact() {
        // x = [position, velocity], u = acceleration:
        // Phi = [1 dt; 0 1], Gamma = [dt^2 / 2; dt].
        let a = mat([[0.0, 1.0], [0.0, 0.0]]);
        let b = mat([[0.0], [1.0]]);
        for dt in [1e-3, 0.1, 2.0] {
            let (phi, gamma) = zoh(&a, &b, dt);
            assert!(
                max_diff(&phi, &mat([[1.0, dt], [0.0, 1.0]])) < 1e-14,
                "dt {dt}: {phi:?}"
            );
            let want = mat([[0.5 * dt * dt], [dt]]);
            assert!(max_diff(&gamma, &want) < 1e-14, "dt {dt}: {gamma:?}");
        }
    }

    #[test]
    fn zoh_of_a_first_order_lag() {
        // x_dot = -a x + b u: Phi = e^(-a dt), Gamma = b (1 - e^(-a dt)) / a.
        let (a, b, dt) = (25.0, 3.0, 1e-3);
        let (phi, gamma) = zoh(&mat([[-a]]), &mat([[b]]), dt);
        let p = (-a * dt).exp();
        assert!((phi[(0, 0)] - p).abs() < 1e-15);
        assert!((gamma[(0, 0)] - b * (1.0 - p) / a).abs() < 1e-16);
    }
}
