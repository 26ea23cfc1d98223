//! `bench` owns the experiments. Its modules:
//! - [`runner`]: the in-process closed loop, the plant's and the controller's cores joined by a
//!   direct transport; every co-simulation result is checked against it;
//! - [`metrics`]: the stability verdict and the peak deviations that turn a trajectory into the
//!   paper's claims;
//! - [`threshold`]: the bisection for the deepest tolerable rotor fault;
//! - [`claims`]: the paper's printed numbers and one criterion per claim, which both
//!   `bench compare` and `bench paper` judge by;
//! - [`report`]: the in-process comparison of section 5 on every rotor (`bench compare`);
//! - [`baseline`]: the machine's own timing limits, measured as the loop measures itself: bare
//!   timer lateness and raw iceoryx2 ping-pong with the loop's messages (the `ipc-echo` binary);
//! - [`canary`]: a sleeping thread on another CPU that records stalls of the whole machine, to
//!   tell the loop's own misses from the VM's;
//! - [`error`]: why an in-process experiment could not be carried out;
//! - [`step`]: per-call timing of the hot path on the engine's own code, with allocations per
//!   call (`bench step`);
//! - [`latency`]: latency histograms, their summary (the keys of every timing `--json`) and
//!   `.hgrm` files;
//! - [`cosim`]: starts the `plant`, `controller` and `fault-injector` processes as a user would,
//!   reads the plant's log back (csv, by header name) and derives the faults and switches from it;
//! - [`lockstep`]: real-time factor of the deterministic loop, blocking and spinning, beside
//!   the in-process runner (`bench lockstep`);
//! - [`loop_timing`]: the realtime loop's lateness, latency, compute and attributed misses,
//!   from the plant log's stamps, beside the machine's limits (`bench loop`);
//! - [`settings`]: how the plant and the controller wait and where they run, checked before a
//!   run (refusals with the reason) and named beside every timing figure;
//! - [`map`]: the fault-tolerance map, thresholds by rotor and by fault time, bisected in
//!   parallel;
//! - [`paper`]: `bench paper`, section 5 end to end through the three processes, with the
//!   figures and `report.md`;
//! - [`watch`]: `bench watch`, a live read-only terminal view of a running co-simulation.
//!
//! The `bench` binary is a thin command line over them.
//!
//! ```
//! use bench::runner::{RunConfig, run};
//! use controller::{Algorithm, Design};
//! use fault_injector::Scenario;
//! let design = Design::new(&quad_wire::Vehicle::DRAGANFLY_X_PRO).unwrap();
//! let scenario = Scenario::hover_fault(1, 0.6, 1.0, 5.0).unwrap();
//! let records = run(&design, &scenario, &RunConfig::new(Algorithm::Lqri)).unwrap();
//! assert_eq!(records.len(), 5000);
//! ```

pub mod baseline;
pub mod canary;
pub mod claims;
pub mod cosim;
pub mod error;
pub mod latency;
pub mod lockstep;
pub mod loop_timing;
pub mod map;
pub mod metrics;
pub mod paper;
pub mod report;
pub mod runner;
pub mod settings;
pub mod step;
pub mod threshold;
pub mod watch;
