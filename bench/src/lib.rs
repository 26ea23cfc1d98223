//! `bench` owns the experiments and the timing tools, one module per concern, over the engine
//! ([`quad_sim`]: the in-process loop, metrics, threshold search) and the three-process session
//! ([`quad_cosim`]):
//! - [`timing`]: the machine's own limits (bare timer, iceoryx2 ping-pong), the canaries that
//!   tell the VM's stalls from the loop's, latency histograms, and the benches built on them:
//!   `bench step` (the hot path per call), `bench lockstep` (the deterministic loop's real-time
//!   factor) and `bench loop` (the realtime loop's lateness, latency and misses), with the
//!   settings each ran under;
//! - [`paper`]: the paper's printed numbers and one criterion per claim ([`paper::claims`]),
//!   the in-process comparison of section 5 on every rotor (`bench compare`), the
//!   fault-tolerance map, and `bench paper` (section 5 end to end through the three processes,
//!   the figures and `report.md`);
//! - [`watch`]: `bench watch`, a live read-only terminal view of a running co-simulation;
//! - [`progress`]: the progress bars of the long commands;
//! - [`cli`]: the command line; the `bench` binary only parses and dispatches to it.

pub mod cli;
pub mod paper;
pub mod progress;
pub mod timing;
pub mod watch;
