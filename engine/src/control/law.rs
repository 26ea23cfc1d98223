//! What every control algorithm is and how its command reaches the rotors.
//!
//! This module owns the [`ControlLaw`] interface that the laws ([`crate::control::lqr`],
//! [`crate::control::lqri`], [`crate::control::l1`]) implement and that [`crate::control::bank`] drives, the
//! [`Algorithm`] names, and [`to_rotors`], the last step every law shares: the command is a
//! deviation `u` from hover, and the rotors receive the squared voltages
//! `U = clip(u0 + u, 0, v_max^2)` with `u0 = v_h^2` the hover squared voltage (paper eqs. 48-49).
//! The laws depend on this module only, never on each other or on the bank.

pub use crate::Algorithm;
use crate::{Input, Reference, State};

/// One control algorithm at 1 kHz.
///
/// Implementations work on fixed-size nalgebra values and must not allocate, lock or log.
pub trait ControlLaw {
    /// Which algorithm this is.
    fn algorithm(&self) -> Algorithm;

    /// Computes the commanded squared voltages `U` for this tick from the measured state and
    /// the reference, and advances the law's internal state by one tick. The result is already
    /// saturated to `[0, v_max^2]`.
    fn command(&mut self, x: &State, r: &Reference) -> Input;

    /// Advances the internal state by one tick as if `applied` had been this law's own output
    /// (standby tracking, so that a later switch to this law does not make the command jump).
    fn track(&mut self, x: &State, r: &Reference, applied: &Input);

    /// Returns to the state at start-up (hover, no history).
    fn reset(&mut self);
}

/// The rotor command from a deviation `u` about hover: `U = clip(u_hover + u, 0, u_max)`
/// (eqs. 48-49), per rotor, in V^2. A non-finite deviation falls back to hover so that a NaN
/// never reaches a rotor.
///
/// ```
/// use quad_engine::control::law::to_rotors;
/// use quad_engine::Input;
/// let u = to_rotors(&Input::new(1.0, -100.0, 100.0, f64::NAN), 50.0, 144.0);
/// assert_eq!(u, Input::new(51.0, 0.0, 144.0, 50.0));
/// ```
#[inline(always)]
pub fn to_rotors(u: &Input, u_hover: f64, u_max: f64) -> Input {
    u.map(|ui| {
        if ui.is_finite() {
            (u_hover + ui).clamp(0.0, u_max)
        } else {
            u_hover
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn to_rotors_adds_hover_and_saturates() {
        let (h, max) = (52.5, 144.0);
        let u = to_rotors(&Input::new(0.0, 10.0, -52.5, -52.5 - 1e-9), h, max);
        assert_eq!(u, Input::new(h, h + 10.0, 0.0, 0.0));
        let u = to_rotors(&Input::new(91.5, 91.6, -1e9, 1e9), h, max);
        assert_eq!(u, Input::new(max, max, 0.0, max));
    }

    #[test]
    fn a_non_finite_deviation_falls_back_to_hover() {
        let u = to_rotors(
            &Input::new(f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 3.0),
            40.0,
            144.0,
        );
        assert_eq!(u, Input::new(40.0, 40.0, 40.0, 43.0));
    }
}
