//! The L1 adaptive output-feedback controller (paper sections 3 and 4.2), wrapped around the
//! LQR inner loop `u1 = -K1 x`:
//!
//! - the state predictor (eq. 29) with the matched / unmatched split `B`, `B_um` (eqs. 27, 52);
//! - the projection-based adaptive laws (eqs. 31-35, projection of eqs. 65-66) with the bounds
//!   of eqs. 53-55, driven by the prediction error `x_tilde = x_hat - x` and the running
//!   L-infinity norm of the state (eq. 30);
//! - the control law (eqs. 38-41): `H_D(s) = 1/s`, `K = k I`, in the stable form
//!   `u2_dot = -k (Delta_hat u2 + eta1_hat + eta2m_hat - Kg r)` (see `docs/paper-notes.md`).
//!
//! [`L1::adaptation_step`] is the unit the bench times: predictor advance, adaptive laws and
//! filter update for one tick. Everything is fixed-size nalgebra; nothing allocates.

pub mod projection;

use crate::design::{Design, L1Design};
use crate::law::{Algorithm, ControlLaw, to_rotors};
use nalgebra::{SMatrix, SVector, Vector4};
use projection::Projection;
use quad_wire::{DT, Input, Reference, State};

/// The adaptive estimates (eqs. 31-35).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimates {
    /// Diagonal of `Delta_hat` (eq. 31, bounds of eq. 55).
    pub delta: Vector4<f64>,
    /// `theta_hat_1` (eq. 32, bound of eq. 53).
    pub theta1: Vector4<f64>,
    /// `sigma_hat_1` (eq. 33, bound of eq. 53).
    pub sigma1: Vector4<f64>,
    /// `theta_hat_2` (eq. 34, bound of eq. 54).
    pub theta2: SVector<f64, 8>,
    /// `sigma_hat_2` (eq. 35, bound of eq. 54).
    pub sigma2: SVector<f64, 8>,
}

impl Estimates {
    /// No fault, no uncertainty.
    pub fn nominal() -> Self {
        Self {
            delta: Vector4::repeat(1.0),
            theta1: Vector4::zeros(),
            sigma1: Vector4::zeros(),
            theta2: SVector::zeros(),
            sigma2: SVector::zeros(),
        }
    }
}

/// The L1 controller and its state.
#[derive(Clone, Debug)]
pub struct L1 {
    d: L1Design,
    k1: SMatrix<f64, 4, 12>,
    u_hover: f64,
    u_max: f64,
    theta1: Projection,
    sigma1: Projection,
    theta2: Projection,
    sigma2: Projection,
    delta: Projection,
    delta_center: f64,
    /// `eta_2m` low-pass factor per tick (0 for the static DC gain).
    eta2m_decay: f64,

    started: bool,
    x_hat: State,
    x_linf: f64,
    est: Estimates,
    eta1: Vector4<f64>,
    eta2: SVector<f64, 8>,
    eta2m: Vector4<f64>,
    /// Filter state `u2` (eq. 38).
    u2: Vector4<f64>,
    /// The adaptive part of the command actually applied last tick (after saturation).
    u2_applied: Vector4<f64>,
}

impl L1 {
    /// From a design.
    pub fn new(design: &Design) -> Self {
        let d = design.l1.clone();
        let p = d.params;
        let half = 0.5 * (1.0 - p.delta_min);
        let eta2m_decay = match p.eta2m {
            crate::design::Eta2m::LowPass(w) => (-w * DT).exp(),
            _ => 0.0,
        };
        Self {
            k1: design.k1,
            u_hover: design.u_hover,
            u_max: design.vehicle.u_max(),
            theta1: Projection::new(p.theta1_max, p.epsilon),
            sigma1: Projection::new(p.sigma1_max, p.epsilon),
            theta2: Projection::new(p.theta2_max, p.epsilon),
            sigma2: Projection::new(p.sigma2_max, p.epsilon),
            delta: Projection::new(half, p.epsilon),
            delta_center: p.delta_min + half,
            eta2m_decay,
            d,
            started: false,
            x_hat: State::zeros(),
            x_linf: 0.0,
            est: Estimates::nominal(),
            eta1: Vector4::zeros(),
            eta2: SVector::zeros(),
            eta2m: Vector4::zeros(),
            u2: Vector4::zeros(),
            u2_applied: Vector4::zeros(),
        }
    }

    /// Current estimates.
    pub fn estimates(&self) -> &Estimates {
        &self.est
    }

    /// Predictor state `x_hat`.
    pub fn predictor_state(&self) -> &State {
        &self.x_hat
    }

    /// `||x||_{L_inf}` so far (eq. 30).
    pub fn state_linf(&self) -> f64 {
        self.x_linf
    }

    /// Filter output `u2` for the current tick.
    pub fn u2(&self) -> Vector4<f64> {
        self.u2
    }

    /// One adaptation step at tick k, given the measured state `x_k` and the reference `r_k`:
    ///
    /// 1. advance the predictor (eq. 29) from k-1 to k with the estimates of k-1 and the `u2`
    ///    applied over that tick (ZOH or Euler, as designed);
    /// 2. update `||x||_{L_inf}` (eq. 30) and `x_tilde = x_hat - x`;
    /// 3. adaptive laws (eqs. 31-35) with projection (eq. 65), forward Euler over 1 ms;
    /// 4. `eta_1`, `eta_2`, `eta_2m` (eq. 40) and the filter update (eqs. 38-39).
    ///
    /// Returns `u2_k`. A non-finite measurement freezes the adaptation for the tick.
    pub fn adaptation_step(&mut self, x: &State, r: &Reference) -> Vector4<f64> {
        if !x.iter().all(|v| v.is_finite()) || !r.iter().all(|v| v.is_finite()) {
            return self.u2;
        }
        let d = &self.d;
        let p = d.params;

        // 1. Predictor, eq. 29.
        if self.started {
            let matched = self.est.delta.component_mul(&self.u2_applied) + self.eta1;
            self.x_hat = d.phi * self.x_hat + d.gamma_m * matched + d.gamma_um * self.eta2;
        } else {
            self.x_hat = *x;
            self.started = true;
        }

        // 2. Eq. 30 and the prediction error.
        self.x_linf = self.x_linf.max(x.amax());
        let x_tilde = self.x_hat - x;
        let g_m = d.bt_p * x_tilde; // (x_tilde^T P B)^T
        let g_um = d.bumt_p * x_tilde; // (x_tilde^T P B_um)^T

        // 3. Adaptive laws, eqs. 31-35.
        let h = p.gamma * DT;
        let norm = self.x_linf;
        for i in 0..4 {
            let dc = self.est.delta[i] - self.delta_center;
            self.est.delta[i] =
                self.delta_center + self.delta.step_scalar(dc, -g_m[i] * self.u2_applied[i], h);
            self.est.theta1[i] = self
                .theta1
                .step_scalar(self.est.theta1[i], -g_m[i] * norm, h);
            self.est.sigma1[i] = self.sigma1.step_scalar(self.est.sigma1[i], -g_m[i], h);
        }
        for j in 0..8 {
            self.est.theta2[j] = self
                .theta2
                .step_scalar(self.est.theta2[j], -g_um[j] * norm, h);
            self.est.sigma2[j] = self.sigma2.step_scalar(self.est.sigma2[j], -g_um[j], h);
        }

        // 4. eta estimates, eq. 40, and the low-pass filter, eqs. 38-39 (H_D = 1/s, K = k I).
        self.eta1 = self.est.theta1 * norm + self.est.sigma1;
        self.eta2 = self.est.theta2 * norm + self.est.sigma2;
        let eta2m_target = d.eta2m_gain * self.eta2;
        self.eta2m = self.eta2m * self.eta2m_decay + eta2m_target * (1.0 - self.eta2m_decay);
        let eta_hat = self.est.delta.component_mul(&self.u2) + self.eta1 + self.eta2m - d.kg * r;
        self.u2 -= eta_hat * (p.k * DT);
        self.u2
    }

    /// `u2` that was effectively applied, given the rotor command and the state.
    fn applied_u2(&self, x: &State, applied: &Input) -> Vector4<f64> {
        applied.add_scalar(-self.u_hover) + self.k1 * x
    }
}

impl ControlLaw for L1 {
    fn algorithm(&self) -> Algorithm {
        Algorithm::L1
    }

    fn command(&mut self, x: &State, r: &Reference) -> Input {
        let u2 = self.adaptation_step(x, r);
        let u = to_rotors(&(u2 - self.k1 * x), self.u_hover, self.u_max);
        let applied = self.applied_u2(x, &u);
        if applied.iter().all(|v| v.is_finite()) {
            self.u2_applied = applied;
        }
        u
    }

    fn track(&mut self, x: &State, r: &Reference, applied: &Input) {
        self.adaptation_step(x, r);
        let a = self.applied_u2(x, applied);
        if a.iter().all(|v| v.is_finite()) {
            self.u2_applied = a;
            self.u2 = a;
        }
    }

    fn reset(&mut self) {
        self.started = false;
        self.x_hat = State::zeros();
        self.x_linf = 0.0;
        self.est = Estimates::nominal();
        self.eta1 = Vector4::zeros();
        self.eta2 = SVector::zeros();
        self.eta2m = Vector4::zeros();
        self.u2 = Vector4::zeros();
        self.u2_applied = Vector4::zeros();
    }
}
