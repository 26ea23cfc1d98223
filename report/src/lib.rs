//! `quad-report` owns what writes a report, with figures: the paper's section 5 reproduced
//! (`bench paper`, `bench compare`) and the Monte Carlo campaigns (`bench campaign`), run by its
//! `bench-report` binary. It is a crate and a binary of its own so that the plotting library and
//! the campaigns' Parquet files are linked only here, not into the timing tools of `bench`.
//! - [`paper`]: the paper's printed numbers and one criterion per claim ([`paper::claims`]),
//!   the in-process comparison of section 5 on every rotor ([`paper::compare`]), the
//!   fault-tolerance map, the figures and `report.md`;
//! - [`cli`]: the command line of `paper`, `compare` and `campaign`;
//! - [`progress`]: the progress bars of the long commands.

pub mod cli;
pub mod paper;
pub mod progress;
