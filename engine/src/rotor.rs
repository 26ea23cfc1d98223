//! The rotors: how many there are, and the checks of a rotor number and of a rotor-fault
//! fraction `delta_i` (eq. 20) that every scenario, file and message goes through.

/// Number of rotors.
pub const ROTORS: usize = 4;

/// A rotor number or rotor-fault fraction that [`check_rotor`] or [`check_delta`] refused.
///
/// Hand-written (no derive macro) so that these checks need no dependency. The `Display` text
/// is the one-line message the binaries print.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputError {
    /// A rotor-fault fraction outside `(0, 1]` (eq. 20), or not a number.
    Delta(f64),
    /// A rotor number other than 1, 2, 3 or 4.
    Rotor(usize),
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Delta(delta) => {
                write!(
                    f,
                    "rotor fault delta must be in (0, 1] (eq. 20), got {delta}"
                )
            }
            Self::Rotor(rotor) => write!(f, "rotor must be 1, 2, 3 or 4, got {rotor}"),
        }
    }
}

impl std::error::Error for InputError {}

/// Checks that a rotor-fault fraction is inside the paper's range `(0, 1]` (eq. 20).
///
/// ```
/// use quad_engine::rotor::InputError;
/// assert!(quad_engine::rotor::check_delta(0.4).is_ok());
/// assert_eq!(quad_engine::rotor::check_delta(0.0), Err(InputError::Delta(0.0)));
/// assert!(quad_engine::rotor::check_delta(f64::NAN).is_err());
/// assert_eq!(
///     quad_engine::rotor::check_delta(1.5).unwrap_err().to_string(),
///     "rotor fault delta must be in (0, 1] (eq. 20), got 1.5"
/// );
/// ```
pub fn check_delta(delta: f64) -> Result<f64, InputError> {
    if delta.is_finite() && delta > 0.0 && delta <= 1.0 {
        Ok(delta)
    } else {
        Err(InputError::Delta(delta))
    }
}

/// Checks a 1-based rotor number and returns its 0-based index.
///
/// ```
/// use quad_engine::rotor::InputError;
/// assert_eq!(quad_engine::rotor::check_rotor(1), Ok(0));
/// assert_eq!(quad_engine::rotor::check_rotor(5), Err(InputError::Rotor(5)));
/// assert_eq!(
///     quad_engine::rotor::check_rotor(0).unwrap_err().to_string(),
///     "rotor must be 1, 2, 3 or 4, got 0"
/// );
/// ```
pub fn check_rotor(rotor: usize) -> Result<usize, InputError> {
    if (1..=ROTORS).contains(&rotor) {
        Ok(rotor - 1)
    } else {
        Err(InputError::Rotor(rotor))
    }
}
