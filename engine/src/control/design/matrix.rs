//! Small helpers between faer's dynamic matrices (design time) and nalgebra's fixed-size ones
//! (hot path), plus the norms the solvers report.

use super::error::DesignError;
use faer::Mat;
use nalgebra::SMatrix;

/// Copies a faer matrix into a fixed-size nalgebra matrix. Panics on a shape mismatch, which
/// is a programming error at design time, never a runtime input.
pub fn to_fixed<const R: usize, const C: usize>(m: &Mat<f64>) -> SMatrix<f64, R, C> {
    assert_eq!((m.nrows(), m.ncols()), (R, C), "design matrix shape");
    SMatrix::from_fn(|i, j| m[(i, j)])
}

/// Copies a fixed-size nalgebra matrix into a faer matrix.
pub fn from_fixed<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

/// Frobenius norm.
pub fn fro(m: &Mat<f64>) -> f64 {
    m.norm_l2()
}

/// The rows of a matrix as nested vectors, for JSON output.
pub fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The rows of a fixed-size matrix as nested vectors, for JSON output.
pub fn rows_fixed<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

/// `(M + M^T) / 2`.
pub fn symmetrise(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// Block-diagonal or block matrix assembly: copies `block` into `dst` at `(r, c)`.
pub fn put(dst: &mut Mat<f64>, r: usize, c: usize, block: &Mat<f64>) {
    for i in 0..block.nrows() {
        for j in 0..block.ncols() {
            dst[(r + i, c + j)] = block[(i, j)];
        }
    }
}

/// Largest real part of the eigenvalues: negative means Hurwitz.
pub fn spectral_abscissa(m: &Mat<f64>) -> Result<f64, DesignError> {
    let ev = m
        .eigenvalues()
        .map_err(|e| DesignError::Eigenvalues(format!("{e:?}")))?;
    Ok(ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}
