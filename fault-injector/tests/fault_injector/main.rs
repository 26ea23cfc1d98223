//! The fault-injector binary's integration tests, one binary (one link) with a module per
//! concern: its command line and its domain.

mod cli;
mod domain;
