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
//! The services, the protocol file and the prose need the `ipc` feature: `cargo test -p quad-wire --features ipc --test wire`
//! (a workspace-wide `cargo test` has it, through the plant and the controller).

mod constants;
mod markdown;
mod messages;
#[cfg(feature = "ipc")]
mod numbers;
#[cfg(feature = "ipc")]
mod open_errors;
#[cfg(feature = "ipc")]
mod prose;
#[cfg(feature = "ipc")]
mod protocol_file;
#[cfg(feature = "ipc")]
mod services;

#[cfg(not(feature = "ipc"))]
#[test]
#[ignore = "the services and the prose need the ipc feature: cargo test -p quad-wire --features ipc --test wire"]
fn services_and_prose_need_the_ipc_feature() {}
