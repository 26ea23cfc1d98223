//! The `bench` binary's subcommands with their own module: the timing ones (`bench step`,
//! `bench lockstep`, `bench loop`) over `bench::step`, `bench::lockstep` and
//! `bench::loop_timing`, and `bench paper` / `bench watch` over `bench::paper`, `bench::map` and
//! `bench::watch`.

pub mod paper;
pub mod timing;
