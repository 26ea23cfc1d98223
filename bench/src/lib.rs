//! `bench` owns the experiments: the in-process closed loop ([`runner`]) that every
//! co-simulation result is checked against, the metrics that turn a trajectory into the
//! paper's claims ([`metrics`]), and the search for the deepest tolerable rotor fault
//! ([`threshold`]). [`cosim`] starts the `plant`, `controller` and `fault-injector` processes as
//! a user would and reads the plant's log back. The `bench` binary is a thin command line over
//! them.
//!
//! ```
//! use bench::runner::{RunConfig, run};
//! use controller::{Algorithm, Design};
//! use fault_injector::Scenario;
//! let design = Design::new(&quad_wire::Vehicle::DRAGANFLY_X_PRO).unwrap();
//! let scenario = Scenario::hover_fault(1, 0.6, 1.0, 5.0).unwrap();
//! let records = run(&design, &scenario, &RunConfig::new(Algorithm::Lqri));
//! assert_eq!(records.len(), 5000);
//! ```

pub mod compute;
pub mod cosim;
pub mod metrics;
pub mod report;
pub mod runner;
pub mod threshold;
