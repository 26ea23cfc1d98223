//! The fixed-gain designs of section 4: the LQR inner loop `K1` (section 4.1, eq. 50), the
//! tracking gain `Kg` (section 4.2) and the LQR+I baseline (section 4.3, eqs. 57-62).

use super::l1::{L1Design, L1Params};
use super::linear::HoverModel;
use super::matrix::{fro, put, rows, rows_fixed, spectral_abscissa, to_fixed};
use super::riccati;
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use nalgebra::{Matrix4, SMatrix};
use quad_wire::Vehicle;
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

/// Why a design could not be made.
#[derive(Debug)]
pub struct DesignError(pub String);

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "controller design failed: {}", self.0)
    }
}

impl std::error::Error for DesignError {}

impl From<String> for DesignError {
    fn from(s: String) -> Self {
        Self(s)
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
            return Err(DesignError(format!(
                "LQR weights must be positive, got {weights:?}"
            )));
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
            return Err(DesignError("A - B K1 is not Hurwitz".into()));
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
            return Err(DesignError("the LQR+I closed loop is not Hurwitz".into()));
        }
        let kp = Mat::from_fn(4, 12, |i, j| aug.k[(i, j)]);
        let ki = Mat::from_fn(4, 4, |i, j| aug.k[(i, 12 + j)]);
        if !(fro(&kg).is_finite() && fro(&kp).is_finite()) {
            return Err(DesignError("non-finite gains".into()));
        }

        let l1 = L1Design::new(&acl, b, c, &kg, l1)?;

        Ok(Self {
            l1,
            vehicle: *vehicle,
            weights,
            k1: to_fixed(&k1),
            kg: to_fixed(&kg),
            kp: to_fixed(&kp),
            ki: to_fixed(&ki),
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
