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
    #[inline]
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Lqr => "lqr",
            Algorithm::Lqri => "lqri",
            Algorithm::L1 => "l1",
        }
    }

    /// The wire code (`repr(u8)`), 0 is never used.
    #[inline]
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The algorithm for a wire code.
    #[inline]
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.code() == code)
    }

    /// The algorithm for a wire code, or an error that names the code.
    ///
    /// ```
    /// use quad_wire::Algorithm;
    /// assert_eq!(Algorithm::try_from_code(3), Ok(Algorithm::L1));
    /// assert_eq!(
    ///     Algorithm::try_from_code(0).unwrap_err().to_string(),
    ///     "unknown algorithm code 0"
    /// );
    /// ```
    #[inline]
    pub fn try_from_code(code: u8) -> Result<Self, UnknownAlgorithmCode> {
        Self::from_code(code).ok_or(UnknownAlgorithmCode(code))
    }

    fn expected() -> String {
        Self::ALL.map(Algorithm::name).join(", ")
    }
}

/// A wire code that names no [`Algorithm`] (see [`Algorithm::try_from_code`]).
///
/// Hand-written (no derive macro), like `quad_wire::InputError`, so that this part of the crate
/// needs no dependency.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownAlgorithmCode(pub u8);

impl fmt::Display for UnknownAlgorithmCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown algorithm code {}", self.0)
    }
}

impl std::error::Error for UnknownAlgorithmCode {}

impl TryFrom<u8> for Algorithm {
    type Error = UnknownAlgorithmCode;
    #[inline]
    fn try_from(code: u8) -> Result<Self, UnknownAlgorithmCode> {
        Self::try_from_code(code)
    }
}

impl From<Algorithm> for u8 {
    #[inline]
    fn from(a: Algorithm) -> u8 {
        a.code()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_unknown_codes_are_named() {
        for a in Algorithm::ALL {
            assert_eq!(Algorithm::try_from_code(a.code()), Ok(a));
            assert_eq!(Algorithm::try_from(u8::from(a)), Ok(a));
        }
        for code in [0, 4, u8::MAX] {
            assert_eq!(
                Algorithm::try_from_code(code),
                Err(UnknownAlgorithmCode(code))
            );
        }
        assert_eq!(
            Algorithm::try_from(9).unwrap_err().to_string(),
            "unknown algorithm code 9"
        );
    }
}
