//! `quad-wire`'s integration tests: the prose and the committed protocol file checked against
//! the code, so that neither can go stale, and the errors of opening a service that exists
//! with other settings.
//! - [`messages`], [`constants`]: `docs/protocol.md`'s message tables (field order, types,
//!   offsets, sizes, the `Size:` line, the type names) and its constants and algorithm codes;
//! - [`services`]: its service tables and the README's, against the services opened the way
//!   the processes open them;
//! - [`protocol_file`]: `wire/protocol.json` against the table it is generated from;
//! - [`prose`]: every repository path and Rust path README.md and docs/*.md name, and every
//!   constant they state with its value or its place;
//! - [`numbers`]: the numbers they state without a constant's name (limits, QoS, the quoted
//!   errors and notices, the crates table);
//! - [`open_errors`]: a service created by hand with other settings, and the error naming it.
//!
//! `cargo test -p quad-wire --test wire`: the crate's dev-dependency on itself gives these
//! tests the `ipc` feature.

mod constants;
mod markdown;
mod messages;
mod numbers;
mod open_errors;
mod prose;
mod protocol_file;
mod services;
