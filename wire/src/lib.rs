//! `quad-wire` owns what every process of the co-simulation must agree on to talk: the fixed
//! 1 kHz tick and the one rule by which seconds become ticks ([`Tick`]), the algorithm codes
//! ([`Algorithm`]), and the `#[repr(C)]` messages the plant, the controllers and the fault
//! injector exchange ([`messages`], versioned type names such as `quad::StateV1`; their
//! layouts and constants as data in [`protocol`]).
//!
//! Without features the crate needs only `thiserror`: the engine (`quad-engine`) passes the
//! messages by value without the IPC stack. Behind the `ipc` feature the messages derive
//! iceoryx2's `ZeroCopySend` and [`ipc`] adds the shared plumbing: domains, service names and
//! their settings (one table, also committed as `wire/protocol.json` for clients in other
//! languages), node creation, signals and the monotonic clock.

pub mod algorithm;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod messages;
pub mod protocol;

pub use algorithm::Algorithm;

/// Ticks per second at the fixed step: the clock of the whole co-simulation is 1 kHz.
pub const TICKS_PER_SECOND: u64 = 1000;

/// The fixed simulation and control step, s: `1 / TICKS_PER_SECOND` (1 ms).
pub const DT: f64 = 1.0 / TICKS_PER_SECOND as f64;

/// The fixed step in nanoseconds of the monotonic clock (1 000 000 ns).
pub const TICK_PERIOD_NS: u64 = 1_000_000_000 / TICKS_PER_SECOND;

/// The longest time that names a tick, s: 1e9 s (about 32 years) keeps every tick and its
/// nanosecond stamp far inside `u64`.
pub const MAX_SECONDS: f64 = 1e9;

/// A tick number of the fixed step, and the simulated time it stands for: the one place
/// ticks become seconds and seconds become ticks.
///
/// ```
/// use quad_wire::Tick;
/// assert_eq!(Tick(1500).seconds(), 1.5);
/// assert_eq!(Tick(3).to_string(), "0.003 s");
/// assert_eq!(Tick::from_seconds(1.0004), Ok(Tick(1000)));
/// assert_eq!(Tick::from_seconds(1.0005), Ok(Tick(1001)));
/// assert!(Tick::from_seconds(-1.0).is_err());
/// assert!(Tick::from_seconds(f64::NAN).is_err());
/// assert_eq!(Tick::of_time(1.5), Ok(Tick(1500)));
/// assert!(Tick::of_time(1.0004).is_err());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Tick(pub u64);

/// A time that names no tick: negative, not a number, or beyond [`MAX_SECONDS`]
/// ([`Tick::from_seconds`]), or not a multiple of 1 ms ([`Tick::of_time`]).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum TickError {
    #[error("a time must be a finite number of seconds in [0, {MAX_SECONDS:e}], got {0}")]
    OutOfRange(f64),
    #[error("{0} s is not the time of a tick (a multiple of 1 ms)")]
    NotATick(f64),
}

impl Tick {
    /// Simulated time at the start of the tick, s (`tick / 1000`, correctly rounded).
    #[inline]
    pub fn seconds(self) -> f64 {
        self.0 as f64 / TICKS_PER_SECOND as f64
    }

    /// Simulated time at the start of the tick, ns (`tick * 1 ms`).
    #[inline]
    pub fn nanos(self) -> u64 {
        self.0 * TICK_PERIOD_NS
    }

    /// The tick a time in seconds takes effect at: the nearest tick (halves away from zero),
    /// for any finite time in `[0, MAX_SECONDS]`. Every option, file and binding that takes a
    /// time in seconds converts it here.
    pub fn from_seconds(seconds: f64) -> Result<Tick, TickError> {
        if (0.0..=MAX_SECONDS).contains(&seconds) {
            Ok(Tick((seconds * TICKS_PER_SECOND as f64).round() as u64))
        } else {
            Err(TickError::OutOfRange(seconds))
        }
    }

    /// The tick whose time [`Tick::seconds`] is exactly `seconds` (a logged `t` read back).
    pub fn of_time(seconds: f64) -> Result<Tick, TickError> {
        let tick = Tick::from_seconds(seconds)?;
        if tick.seconds() == seconds {
            Ok(tick)
        } else {
            Err(TickError::NotATick(seconds))
        }
    }
}

impl std::fmt::Display for Tick {
    /// The simulated time to the millisecond, e.g. `1.500 s`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3} s", self.seconds())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_period_constants_agree() {
        assert_eq!(DT, 1e-3);
        assert_eq!(TICK_PERIOD_NS, 1_000_000);
        assert_eq!(Tick(TICKS_PER_SECOND).seconds(), 1.0);
        assert_eq!(Tick(7).nanos(), 7 * TICK_PERIOD_NS);
    }

    #[test]
    fn every_tick_time_reads_back_to_its_tick() {
        for k in [
            0u64,
            1,
            999,
            1000,
            1001,
            123_456_789,
            (MAX_SECONDS as u64) * 1000,
        ] {
            assert_eq!(Tick::of_time(Tick(k).seconds()), Ok(Tick(k)), "tick {k}");
            assert_eq!(
                Tick::from_seconds(Tick(k).seconds()),
                Ok(Tick(k)),
                "tick {k}"
            );
        }
    }

    #[test]
    fn out_of_range_times_are_refused() {
        for s in [
            -1e-9,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            MAX_SECONDS * 1.0001,
        ] {
            assert!(Tick::from_seconds(s).is_err(), "{s}");
        }
        assert_eq!(
            Tick::from_seconds(-2.0).unwrap_err().to_string(),
            "a time must be a finite number of seconds in [0, 1e9], got -2"
        );
    }
}
