//! `quad-sim` owns the co-simulation's engine as a library, with no IPC: the plant's and the
//! controller's per-tick cores ([`plant::core`], [`controller::core`]) joined by a direct
//! transport in one thread ([`runner`]), the verdict and the peak deviations that turn a
//! trajectory into the paper's claims ([`metrics`]), the bisection for the deepest tolerable
//! rotor fault ([`threshold`]) and why an experiment could not be carried out ([`error`]). The
//! `plant`, `controller` and `fault-injector` processes run exactly these cores over iceoryx2,
//! so every co-simulation result is checked against this crate; nothing in its dependency tree
//! knows iceoryx2, and it builds wherever the model does (a test, a sweep, a binding to another
//! language). Read [`runner`] first: it is the whole in-process loop.
//!
//! ```
//! use quad_sim::runner::{RunConfig, run};
//! use controller::{Algorithm, Design};
//! use fault_injector::Scenario;
//! let design = Design::new(&quad_wire::Vehicle::DRAGANFLY_X_PRO).unwrap();
//! let scenario = Scenario::hover_fault(1, 0.6, 1.0, 5.0).unwrap();
//! let records = run(&design, &scenario, &RunConfig::new(Algorithm::Lqri)).unwrap();
//! assert_eq!(records.len(), 5000);
//! ```

pub mod error;
pub mod metrics;
pub mod runner;
pub mod threshold;
