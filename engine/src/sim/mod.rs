//! The in-process co-simulation: the plant's and the controller's per-tick cores
//! ([`crate::plant::core`], [`crate::control::core`]) joined by a direct transport in one
//! thread ([`runner`]), the verdict and the peak deviations that turn a trajectory into the
//! paper's claims ([`metrics`]), the bisection for the deepest tolerable rotor fault
//! ([`threshold`]) and why an experiment could not be carried out ([`error`]). The `plant`,
//! `controller` and `fault-injector` processes run exactly these cores over iceoryx2, so every
//! co-simulation result is checked against this module. Read [`runner`] first: it is the whole
//! in-process loop.

pub mod error;
pub mod metrics;
pub mod runner;
pub mod threshold;
