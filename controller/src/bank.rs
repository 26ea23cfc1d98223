//! The control-law interface, the list of algorithms, and the bank that runs one of them while
//! the others track it (bumpless transfer).

use crate::design::Design;
use crate::lqr::Lqr;
use crate::lqri::LqrI;
use quad_wire::{Input, Reference, State};
use std::fmt;
use std::str::FromStr;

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

/// The algorithms a controller process can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Algorithm {
    /// LQR inner loop with the tracking gain Kg (section 4.1).
    Lqr = 1,
    /// LQR with integral action (section 4.3), the paper's baseline.
    Lqri = 2,
}

impl Algorithm {
    /// Every algorithm, in a stable order.
    pub const ALL: [Algorithm; 2] = [Algorithm::Lqr, Algorithm::Lqri];

    /// The name used on command lines and in logs.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Lqr => "lqr",
            Algorithm::Lqri => "lqri",
        }
    }

    /// The wire code (`repr(u8)`), 0 is never used.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The algorithm for a wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.code() == code)
    }

    fn expected() -> String {
        Self::ALL.map(Algorithm::name).join(", ")
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| format!("unknown controller '{s}' (expected one of: {})", Self::expected()))
    }
}

/// Every algorithm, designed once; one is active, the others track the applied command.
#[derive(Clone, Debug)]
pub struct ControllerBank {
    active: Algorithm,
    lqr: Lqr,
    lqri: LqrI,
}

impl ControllerBank {
    /// Builds every algorithm from one design.
    pub fn new(design: &Design, active: Algorithm) -> Self {
        Self { active, lqr: Lqr::new(design), lqri: LqrI::new(design) }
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
