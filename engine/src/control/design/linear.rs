//! The small-perturbation model about hover (eqs. 45-49) and the output matrix (eq. 56).
//!
//! `delta_x_dot = A delta_x + B delta_u` with `B = B_m Lambda`: the paper's `B_m` (eq. 47) maps
//! thrust and moments `[T L M N]` to the state, and the inputs are squared voltages, so the
//! input matrix of the LQR design is `B_m Lambda` (see `docs/paper-notes.md`, "B versus B_m").

use crate::Vehicle;
use crate::state::ix;
use faer::Mat;

/// The hover linearisation of the vehicle.
#[derive(Clone, Debug)]
pub struct HoverModel {
    /// State matrix `A` (eq. 46), 12 x 12.
    pub a: Mat<f64>,
    /// Wrench input matrix `B_m` (eq. 47), 12 x 4: `[T L M N]` to the state.
    pub b_m: Mat<f64>,
    /// Control allocation `Lambda` (eq. 19), 4 x 4.
    pub lambda: Mat<f64>,
    /// Squared-voltage input matrix `B = B_m Lambda`, 12 x 4.
    pub b: Mat<f64>,
    /// Output matrix `C` (eq. 56), 4 x 12: `y = [X Y Z psi]`.
    pub c: Mat<f64>,
    /// Hover squared voltage per rotor `v_h^2` (eq. 48), V^2.
    pub u_hover: f64,
}

impl HoverModel {
    /// Builds the linearisation for a vehicle.
    pub fn new(v: &Vehicle) -> Self {
        let mut a = Mat::<f64>::zeros(12, 12);
        // Eq. 46: gravity couples attitude into body acceleration...
        a[(ix::U, ix::THETA)] = -v.g;
        a[(ix::V, ix::PHI)] = v.g;
        // ...and at hover position and Euler angles integrate the body velocities and rates.
        for i in 0..6 {
            a[(ix::X + i, ix::U + i)] = 1.0;
        }
        let mut b_m = Mat::<f64>::zeros(12, 4);
        b_m[(ix::W, 0)] = -1.0 / v.mass;
        b_m[(ix::P, 1)] = 1.0 / v.ix;
        b_m[(ix::Q, 2)] = 1.0 / v.iy;
        b_m[(ix::R, 3)] = 1.0 / v.iz;
        let (kf, lk, kt) = (v.kf, v.arm * v.kf, v.ktau);
        let lam = [
            [kf, kf, kf, kf],
            [0.0, -lk, 0.0, lk],
            [lk, 0.0, -lk, 0.0],
            [kt, -kt, kt, -kt],
        ];
        let lambda = Mat::from_fn(4, 4, |i, j| lam[i][j]);
        let b = &b_m * &lambda;
        let mut c = Mat::<f64>::zeros(4, 12);
        for (row, &col) in ix::OUTPUT.iter().enumerate() {
            c[(row, col)] = 1.0;
        }
        Self {
            a,
            b_m,
            lambda,
            b,
            c,
            u_hover: v.hover_squared_voltage(),
        }
    }
}
