//! `quad-wire` owns what every process of the co-simulation must agree on: the Draganfly X-pro
//! constants of the paper (eqs. 14-17, 19), the layout of the 12-element state vector (eq. 11),
//! the units of the input (squared rotor voltages, V^2), and the fixed 1 kHz tick.
//!
//! [`messages`] holds the `#[repr(C)]` messages the plant, the controllers and the fault injector
//! exchange (versioned type names such as `quad::StateV1`); the in-process engine passes them by
//! value. Without features the crate needs `nalgebra` (the fixed-size vector aliases), `serde`
//! (the log row) and `thiserror`, so the engine can share it without the IPC stack. Behind the
//! `ipc` feature the messages derive iceoryx2's `ZeroCopySend` and [`ipc`] adds the shared
//! plumbing: domains, service names, node creation, signals and the monotonic clock.

pub mod algorithm;
#[cfg(feature = "alloc-counter")]
pub mod alloc_counter;
#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod messages;
pub mod record;
pub mod state;
pub mod stats;
pub mod vehicle;

pub use algorithm::Algorithm;
pub use record::{TickRecord, write_csv_columns};
pub use state::{INPUT_NAMES, Input, OUTPUT_NAMES, Output, Reference, STATE_NAMES, State};
pub use vehicle::Vehicle;

/// The fixed simulation and control step: 1 ms (1 kHz).
pub const DT: f64 = 1e-3;

/// Ticks per second at the fixed step.
pub const TICKS_PER_SECOND: u64 = 1000;

/// A tick number of the fixed step, and the simulated time it stands for: the one place
/// ticks become seconds.
///
/// ```
/// use quad_wire::Tick;
/// assert_eq!(Tick(1500).seconds(), 1.5);
/// assert_eq!(Tick(3).to_string(), "0.003 s");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Tick(pub u64);

impl Tick {
    /// Simulated time at the start of the tick, s (`tick / 1000`, correctly rounded).
    #[inline]
    pub fn seconds(self) -> f64 {
        self.0 as f64 / TICKS_PER_SECOND as f64
    }
}

impl std::fmt::Display for Tick {
    /// The simulated time to the millisecond, e.g. `1.500 s`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3} s", self.seconds())
    }
}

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
/// use quad_wire::InputError;
/// assert!(quad_wire::check_delta(0.4).is_ok());
/// assert_eq!(quad_wire::check_delta(0.0), Err(InputError::Delta(0.0)));
/// assert!(quad_wire::check_delta(f64::NAN).is_err());
/// assert_eq!(
///     quad_wire::check_delta(1.5).unwrap_err().to_string(),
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
/// use quad_wire::InputError;
/// assert_eq!(quad_wire::check_rotor(1), Ok(0));
/// assert_eq!(quad_wire::check_rotor(5), Err(InputError::Rotor(5)));
/// assert_eq!(
///     quad_wire::check_rotor(0).unwrap_err().to_string(),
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
