//! The LQR inner loop with reference tracking: `U = sat(u_h + Kg r - K1 x)` (sections 4.1-4.2).

use crate::control::design::Design;
use crate::control::law::{Algorithm, ControlLaw, to_rotors};
use crate::{Input, Reference, State};
use nalgebra::{Matrix4, SMatrix};

/// Stateless LQR tracking law.
#[derive(Clone, Debug)]
pub struct Lqr {
    k1: SMatrix<f64, 4, 12>,
    kg: Matrix4<f64>,
    u_hover: f64,
    u_max: f64,
}

impl Lqr {
    /// From a design.
    pub fn new(d: &Design) -> Self {
        Self {
            k1: d.k1,
            kg: d.kg,
            u_hover: d.u_hover,
            u_max: d.vehicle.u_max(),
        }
    }
}

impl ControlLaw for Lqr {
    fn algorithm(&self) -> Algorithm {
        Algorithm::Lqr
    }

    fn command(&mut self, x: &State, r: &Reference) -> Input {
        to_rotors(&(self.kg * r - self.k1 * x), self.u_hover, self.u_max)
    }

    fn track(&mut self, _x: &State, _r: &Reference, _applied: &Input) {}

    fn reset(&mut self) {}
}
