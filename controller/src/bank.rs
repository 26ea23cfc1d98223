//! The control-law interface, the list of algorithms, and the bank that runs one of them while
//! the others track it (bumpless transfer).

use crate::design::Design;
use crate::l1::L1;
use crate::lqr::Lqr;
use crate::lqri::LqrI;
pub use quad_wire::Algorithm;
use quad_wire::{Input, Reference, State};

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

/// Every algorithm, designed once; one is active, the others track the applied command.
#[derive(Clone, Debug)]
pub struct ControllerBank {
    active: Algorithm,
    lqr: Lqr,
    lqri: LqrI,
    l1: L1,
}

impl ControllerBank {
    /// Builds every algorithm from one design.
    pub fn new(design: &Design, active: Algorithm) -> Self {
        Self {
            active,
            lqr: Lqr::new(design),
            lqri: LqrI::new(design),
            l1: L1::new(design),
        }
    }

    /// The algorithm whose command is applied.
    pub fn active(&self) -> Algorithm {
        self.active
    }

    /// Makes `algorithm` the active one from the next [`command`](Self::command) on.
    pub fn select(&mut self, algorithm: Algorithm) {
        self.active = algorithm;
    }

    fn law(&mut self, a: Algorithm) -> &mut dyn ControlLaw {
        match a {
            Algorithm::Lqr => &mut self.lqr,
            Algorithm::Lqri => &mut self.lqri,
            Algorithm::L1 => &mut self.l1,
        }
    }

    /// One tick: the active law computes the command, every other law tracks it.
    pub fn command(&mut self, x: &State, r: &Reference) -> Input {
        let active = self.active;
        let u = self.law(active).command(x, r);
        for a in Algorithm::ALL {
            if a != active {
                self.law(a).track(x, r, &u);
            }
        }
        u
    }

    /// Resets every law.
    pub fn reset(&mut self) {
        for a in Algorithm::ALL {
            self.law(a).reset();
        }
    }
}
