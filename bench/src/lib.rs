//! `bench` owns the in-process experiments and the timing tools, one module per concern, over
//! the engine ([`quad_engine`]: the in-process loop, metrics, threshold search) and the
//! three-process session ([`quad_cosim`]):
//! - [`timing`]: the machine's own limits (bare timer, iceoryx2 ping-pong), the canaries that
//!   tell the VM's stalls from the loop's, latency histograms, and the benches built on them:
//!   `bench step` (the hot path per call), `bench lockstep` (the deterministic loop's real-time
//!   factor) and `bench loop` (the realtime loop's lateness, latency and misses), with the
//!   settings each ran under;
//! - [`cli`]: the command line of `bench run`, `threshold`, `speed`, `services`, `cosim`,
//!   `step`, `lockstep` and `loop`; the `bench` binary only parses and dispatches to it.
//!
//! `bench paper`, `compare` and `campaign` (figures, Parquet: the `quad-report` crate) and
//! `bench watch` (a terminal view: `quad-watch`) are binaries of their own, which `bench` runs
//! for those subcommands, so that this one links neither a plotting nor a terminal library.

pub mod cli;
pub mod timing;
