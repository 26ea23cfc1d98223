//! Timing, measured as the loop measures itself and beside the machine's own limits:
//! [`baseline`] (bare timer lateness and raw iceoryx2 ping-pong with the loop's messages, the
//! `ipc-echo` binary), [`canary`] (a sleeping thread on another CPU that records stalls of the
//! whole machine), [`latency`] (histograms, their summary: the keys of every timing `--json`,
//! and `.hgrm` files), [`step`] (per-call timing of the hot path with allocations per call),
//! [`lockstep`] (real-time factor of the deterministic loop, blocking and spinning, beside the
//! in-process runner and each mode's ping-pong round trip), [`loop_timing`] (the realtime loop's lateness, latency, compute and
//! attributed misses from the plant log's stamps), [`markdown`] (the README's tables, with the
//! command, CPU model and date) and [`settings`] (how the plant and the controller wait and
//! where they run, checked before a run and named beside every figure).

pub mod baseline;
pub mod canary;
pub mod latency;
pub mod lockstep;
pub mod loop_timing;
pub mod markdown;
pub mod settings;
pub mod step;
