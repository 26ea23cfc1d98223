//! The fixed-gain designs of section 4: the LQR inner loop `K1` (section 4.1, eq. 50), the
//! tracking gain `Kg` (section 4.2) and the LQR+I baseline (section 4.3, eqs. 57-62).

use super::error::DesignError;
use super::l1::{L1Design, L1Params};
use super::linear::HoverModel;
use super::matrix::{fro, put, rows, rows_fixed, spectral_abscissa, to_fixed};
use super::riccati;
use crate::Vehicle;
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use nalgebra::{Matrix4, SMatrix};
use serde_json::{Value, json};

/// LQR weights (the paper's values are the defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// State weight of the inner loop, `Q = q I12` (section 4.1: 100).
    pub q_state: f64,
    /// Input weight, `R = r I4` (section 4.1: 1).
    pub r_input: f64,
    /// Integral-state weight of LQR+I, `Q = diag(q I12, q_int I4)` (section 4.3: 1000).
    pub q_integral: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            q_state: 100.0,
            r_input: 1.0,
            q_integral: 1000.0,
        }
    }
}

/// Smallest reciprocal condition number (smallest over largest singular value) accepted for
/// the LQR+I integral gain `Ki`: below it, `Ki^-1` of the bumpless back-calculation would
/// amplify rounding errors by more than 1e10.
pub const KI_MIN_RCOND: f64 = 1e-10;

/// `Ki^-1`, for the LQR+I back-calculation `e_i = -Ki^-1 (u + Kp x)` (standby tracking).
///
/// Fails with [`DesignError::SingularKi`] when `Ki` is singular, non-finite or its reciprocal
/// condition number is below [`KI_MIN_RCOND`], instead of silently disabling bumpless transfer.
///
/// ```
/// use quad_engine::control::design::{DesignError, lqr::invert_ki};
/// use nalgebra::Matrix4;
/// let ki = Matrix4::from_diagonal(&nalgebra::Vector4::new(2.0, 4.0, 5.0, 10.0));
/// assert!((invert_ki(&ki).unwrap() * ki - Matrix4::identity()).norm() < 1e-15);
/// let singular = Matrix4::from_diagonal(&nalgebra::Vector4::new(2.0, 4.0, 0.0, 10.0));
/// assert!(matches!(invert_ki(&singular), Err(DesignError::SingularKi { .. })));
/// ```
pub fn invert_ki(ki: &Matrix4<f64>) -> Result<Matrix4<f64>, DesignError> {
    let singular = |rcond| DesignError::SingularKi {
        rcond,
        min_rcond: KI_MIN_RCOND,
    };
    if !ki.iter().all(|v| v.is_finite()) {
        return Err(singular(f64::NAN));
    }
    let sv = ki.singular_values();
    let rcond = if sv.max() > 0.0 {
        sv.min() / sv.max()
    } else {
        0.0
    };
    if rcond.is_nan() || rcond < KI_MIN_RCOND {
        return Err(singular(rcond));
    }
    match ki.try_inverse() {
        Some(inv) if inv.iter().all(|v| v.is_finite()) => Ok(inv),
        _ => Err(singular(rcond)),
    }
}

/// Every gain the controllers need, computed from the vehicle model at start-up.
#[derive(Clone, Debug)]
pub struct Design {
    /// The vehicle the design is for.
    pub vehicle: Vehicle,
    /// LQR weights used.
    pub weights: Weights,
    /// The hover linearisation (design-time, faer).
    pub model: HoverModel,
    /// Inner-loop gain `K1` (eq. 50), `u1 = -K1 x`, in V^2 per state unit. Rows are rotors.
    pub k1: SMatrix<f64, 4, 12>,
    /// Tracking gain `Kg = -(C (A - B K1)^-1 B)^-1` (section 4.2).
    pub kg: Matrix4<f64>,
    /// LQR+I state gain `Kp` (eq. 62).
    pub kp: SMatrix<f64, 4, 12>,
    /// LQR+I integral gain `Ki` (eq. 62), `u = -Kp x - Ki e_i`, `e_i = int (r - y)`.
    pub ki: Matrix4<f64>,
    /// `Ki^-1`, for bumpless standby tracking of LQR+I. A design only exists when `Ki` is
    /// invertible and well conditioned (see [`invert_ki`]).
    pub ki_inv: Matrix4<f64>,
    /// `A_m = A - B K1`, the closed inner loop (section 3.1).
    pub a_m: SMatrix<f64, 12, 12>,
    /// Input matrix `B = B_m Lambda` in V^2.
    pub b: SMatrix<f64, 12, 4>,
    /// Hover squared voltage `v_h^2` (eq. 48).
    pub u_hover: f64,
    /// Largest real part of the eigenvalues of `A - B K1` (negative: Hurwitz).
    pub inner_loop_abscissa: f64,
    /// Largest real part of the eigenvalues of the LQR+I closed loop.
    pub lqri_abscissa: f64,
    /// Relative residual of the inner-loop Riccati equation.
    pub k1_riccati_residual: f64,
    /// Relative residual of the LQR+I Riccati equation.
    pub lqri_riccati_residual: f64,
    /// The L1 adaptive controller around `K1` (sections 3, 4.2).
    pub l1: L1Design,
}

impl Design {
    /// Designs all fixed gains for a vehicle with the paper's weights.
    pub fn new(vehicle: &Vehicle) -> Result<Self, DesignError> {
        Self::with_weights(vehicle, Weights::default())
    }

    /// Designs all fixed gains with the given weights, and the L1 controller with its defaults.
    pub fn with_weights(vehicle: &Vehicle, weights: Weights) -> Result<Self, DesignError> {
        Self::with_params(vehicle, weights, L1Params::default())
    }

    /// Designs every controller with the given LQR weights and L1 parameters.
    pub fn with_params(
        vehicle: &Vehicle,
        weights: Weights,
        l1: L1Params,
    ) -> Result<Self, DesignError> {
        if !(weights.q_state > 0.0 && weights.r_input > 0.0 && weights.q_integral > 0.0) {
            return Err(DesignError::Weights(weights));
        }
        let model = HoverModel::new(vehicle);
        let (a, b, c) = (&model.a, &model.b, &model.c);
        let eye = |n: usize, s: f64| Mat::from_fn(n, n, |i, j| if i == j { s } else { 0.0 });
        let r = eye(4, weights.r_input);

        // Section 4.1: inner loop, Q = 100 I, R = I.
        let inner = riccati::solve(a, b, &eye(12, weights.q_state), &r)?;
        let k1 = inner.k.clone();
        let acl = a - b * &k1;
        let inner_loop_abscissa = spectral_abscissa(&acl)?;
        if inner_loop_abscissa >= 0.0 {
            return Err(DesignError::NotHurwitz {
                closed_loop: "A - B K1",
                abscissa: inner_loop_abscissa,
            });
        }

        // Section 4.2: Kg = -(C (A - B K1)^-1 B)^-1.
        let dc = c * acl.partial_piv_lu().inverse() * b;
        let kg = -(dc.partial_piv_lu().inverse());

        // Section 4.3: augmented plant (eq. 60), Q = diag(100 I12, 1000 I4), R = I4.
        let mut a_aug = Mat::<f64>::zeros(16, 16);
        put(&mut a_aug, 0, 0, a);
        put(&mut a_aug, 12, 0, &(-c));
        let mut b_aug = Mat::<f64>::zeros(16, 4);
        put(&mut b_aug, 0, 0, b);
        let mut q_aug = eye(16, weights.q_state);
        for i in 12..16 {
            q_aug[(i, i)] = weights.q_integral;
        }
        let aug = riccati::solve(&a_aug, &b_aug, &q_aug, &r)?;
        let lqri_abscissa = spectral_abscissa(&(&a_aug - &b_aug * &aug.k))?;
        if lqri_abscissa >= 0.0 {
            return Err(DesignError::NotHurwitz {
                closed_loop: "the LQR+I closed loop",
                abscissa: lqri_abscissa,
            });
        }
        let kp = Mat::from_fn(4, 12, |i, j| aug.k[(i, j)]);
        let ki = Mat::from_fn(4, 4, |i, j| aug.k[(i, 12 + j)]);
        for (name, gain) in [("Kg", &kg), ("Kp", &kp), ("Ki", &ki)] {
            if !fro(gain).is_finite() {
                return Err(DesignError::NonFiniteGain(name));
            }
        }
        let ki = to_fixed(&ki);
        let ki_inv = invert_ki(&ki)?;

        let l1 = L1Design::new(&acl, b, c, &kg, l1)?;

        Ok(Self {
            l1,
            vehicle: *vehicle,
            weights,
            k1: to_fixed(&k1),
            kg: to_fixed(&kg),
            kp: to_fixed(&kp),
            ki,
            ki_inv,
            a_m: to_fixed(&acl),
            b: to_fixed(b),
            u_hover: model.u_hover,
            inner_loop_abscissa,
            lqri_abscissa,
            k1_riccati_residual: inner.relative_residual,
            lqri_riccati_residual: aug.relative_residual,
            model,
        })
    }

    /// The design as JSON (the output of `controller design --json`).
    pub fn to_json(&self) -> Value {
        json!({
            "vehicle": {
                "mass": self.vehicle.mass, "g": self.vehicle.g,
                "Ix": self.vehicle.ix, "Iy": self.vehicle.iy, "Iz": self.vehicle.iz,
                "kf": self.vehicle.kf, "ktau": self.vehicle.ktau, "arm": self.vehicle.arm,
                "v_max": self.vehicle.v_max,
            },
            "weights": {
                "Q": self.weights.q_state, "R": self.weights.r_input,
                "Q_integral": self.weights.q_integral,
            },
            "units": "u = U - u_hover in V^2; u1 = -K1 x; LQR+I u = -Kp x - Ki e_i",
            "v_hover": self.vehicle.hover_voltage(),
            "u_hover": self.u_hover,
            "delta_physical_limit": self.vehicle.physical_delta_limit(),
            "A": rows(&self.model.a),
            "B_m": rows(&self.model.b_m),
            "Lambda": rows(&self.model.lambda),
            "B": rows(&self.model.b),
            "C": rows(&self.model.c),
            "K1": rows_fixed(&self.k1),
            "Kg": rows_fixed(&self.kg),
            "Kp": rows_fixed(&self.kp),
            "Ki": rows_fixed(&self.ki),
            "inner_loop_spectral_abscissa": self.inner_loop_abscissa,
            "lqri_spectral_abscissa": self.lqri_abscissa,
            "K1_riccati_relative_residual": self.k1_riccati_residual,
            "lqri_riccati_relative_residual": self.lqri_riccati_residual,
            "L1": self.l1.to_json(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    #[test]
    fn a_singular_ki_is_refused_by_name() {
        // Rank 3: the last row is the sum of the first two.
        let mut ki = Matrix4::new(
            3.0, 1.0, 0.0, 2.0, //
            -1.0, 4.0, 1.0, 0.0, //
            0.0, 2.0, 5.0, 1.0, //
            0.0, 0.0, 0.0, 0.0,
        );
        let (r0, r1) = (ki.row(0).into_owned(), ki.row(1).into_owned());
        ki.set_row(3, &(r0 + r1));
        let e = invert_ki(&ki).unwrap_err();
        assert!(
            matches!(e, DesignError::SingularKi { rcond, .. } if rcond < KI_MIN_RCOND),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(msg.contains("Ki") && msg.contains("singular"), "{msg}");
        // All zeros, non-finite, and merely badly conditioned are refused the same way.
        for bad in [
            Matrix4::zeros(),
            Matrix4::from_element(f64::NAN),
            Matrix4::from_diagonal(&Vector4::new(1.0, 1.0, 1.0, 1e-12)),
        ] {
            let e = invert_ki(&bad).unwrap_err();
            assert!(matches!(e, DesignError::SingularKi { .. }), "{bad}: {e:?}");
            assert!(e.to_string().contains("Ki"), "{e}");
        }
    }

    #[test]
    fn the_designed_ki_is_well_conditioned_and_inverted() {
        let d = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
        assert!((d.ki_inv * d.ki - Matrix4::identity()).amax() < 1e-9);
        let sv = d.ki.singular_values();
        assert!(sv.min() / sv.max() >= KI_MIN_RCOND, "{sv}");
    }

    #[test]
    fn bad_weights_are_refused_by_name() {
        let w = Weights {
            r_input: 0.0,
            ..Weights::default()
        };
        let e = Design::with_weights(&Vehicle::DRAGANFLY_X_PRO, w).unwrap_err();
        assert_eq!(e, DesignError::Weights(w));
        assert!(
            e.to_string().contains("LQR weights must be positive"),
            "{e}"
        );
    }
}
