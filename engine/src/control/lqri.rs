//! LQR with integral action, the paper's baseline (section 4.3, eqs. 57-62):
//! `u = -Kp x - Ki e_i`, `e_i = int_0^t (r - y) dt`.
//!
//! Discretisation: the command at tick k uses `e_i[k]`; then `e_i[k+1] = e_i[k] + dt (r_k - C x_k)`
//! (forward Euler, the same hold the plant applies to the command).

use crate::control::design::Design;
use crate::control::law::{Algorithm, ControlLaw, to_rotors};
use crate::{DT, Input, Reference, State, state::output};
use nalgebra::{Matrix4, SMatrix, Vector4};

/// The LQR+I law and its integrator state.
#[derive(Clone, Debug)]
pub struct LqrI {
    kp: SMatrix<f64, 4, 12>,
    ki: Matrix4<f64>,
    /// `Ki^-1` from the design, which refuses a singular or badly conditioned `Ki`
    /// ([`crate::control::design::DesignError::SingularKi`]), so standby tracking always works.
    ki_inv: Matrix4<f64>,
    u_hover: f64,
    u_max: f64,
    /// `e_i`, the integral of the output error (eq. 57).
    integral: Vector4<f64>,
}

impl LqrI {
    /// From a design.
    pub fn new(d: &Design) -> Self {
        Self {
            kp: d.kp,
            ki: d.ki,
            ki_inv: d.ki_inv,
            u_hover: d.u_hover,
            u_max: d.vehicle.u_max(),
            integral: Vector4::zeros(),
        }
    }

    /// The integrator state `e_i`.
    pub fn integral(&self) -> Vector4<f64> {
        self.integral
    }

    fn integrate(&mut self, x: &State, r: &Reference) {
        let next = self.integral + (r - output(x)) * DT;
        // A non-finite measurement must not poison the integrator for ever.
        if next.iter().all(|v| v.is_finite()) {
            self.integral = next;
        }
    }
}

impl ControlLaw for LqrI {
    fn algorithm(&self) -> Algorithm {
        Algorithm::Lqri
    }

    fn command(&mut self, x: &State, r: &Reference) -> Input {
        let u = -(self.kp * x) - self.ki * self.integral;
        self.integrate(x, r);
        to_rotors(&u, self.u_hover, self.u_max)
    }

    fn track(&mut self, x: &State, r: &Reference, applied: &Input) {
        // Back-calculation: choose e_i so that -Kp x - Ki e_i equals the applied deviation.
        let u_applied = applied.add_scalar(-self.u_hover);
        let e = -(self.ki_inv * (u_applied + self.kp * x));
        if e.iter().all(|v| v.is_finite()) {
            self.integral = e;
        }
        self.integrate(x, r);
    }

    fn reset(&mut self) {
        self.integral = Vector4::zeros();
    }
}
