//! The `bench` binary's timing subcommands (`bench step`, `bench lockstep`, `bench loop`): their
//! arguments and tables, over the library's `bench::step`, `bench::lockstep` and
//! `bench::loop_timing`.

pub mod timing;
