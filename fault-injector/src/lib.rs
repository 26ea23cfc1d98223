//! `fault-injector` owns what happens to the vehicle from outside the loop: timed rotor faults
//! (`delta_i` of eq. 20) and reference changes, grouped into a [`Scenario`]. It provides the
//! paper's section-5 presets and their one command line ([`preset`], used by `bench` and by the
//! `fault-injector` binary), and applies a schedule tick by tick with a [`ScheduleCursor`], so
//! that the in-process runner and the fault-injector process change the world at exactly the
//! same tick. [`file`] reads scenario files (TOML; errors name the line and field) and writes
//! them (reading back bit for bit: how a co-simulation hands the fault-injector process its
//! scenario), and, with the default `process` feature, [`process`] is the fault-injector
//! process over iceoryx2.
//!
//! ```
//! use fault_injector::Scenario;
//! let s = Scenario::hover_fault(1, 0.4, 1.0, 20.0).unwrap();
//! assert_eq!(s.faults[0].tick, 1000);
//! assert!(Scenario::hover_fault(1, 1.5, 1.0, 20.0).is_err());
//! ```

pub mod file;
pub mod preset;
#[cfg(feature = "process")]
pub mod process;
pub mod scenario;
pub mod schedule;

pub use scenario::{FaultEvent, ReferenceEvent, Scenario, ScheduleCursor, tick_of};
