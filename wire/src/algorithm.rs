//! Names of the control algorithms, shared by every process (the plant logs which one answered
//! each tick; the controller process hosts them).

use std::fmt;
use std::str::FromStr;

/// The algorithms a controller process can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Algorithm {
    /// LQR inner loop with the tracking gain Kg (section 4.1).
    Lqr = 1,
    /// LQR with integral action (section 4.3), the paper's baseline.
    Lqri = 2,
    /// L1 adaptive output feedback around the LQR inner loop (sections 3, 4.2).
    L1 = 3,
}

impl Algorithm {
    /// Every algorithm, in a stable order.
    pub const ALL: [Algorithm; 3] = [Algorithm::Lqr, Algorithm::Lqri, Algorithm::L1];

    /// The name used on command lines and in logs.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Lqr => "lqr",
            Algorithm::Lqri => "lqri",
            Algorithm::L1 => "l1",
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
            .ok_or_else(|| {
                format!(
                    "unknown controller '{s}' (expected one of: {})",
                    Self::expected()
                )
            })
    }
}
