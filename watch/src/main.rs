//! `bench-watch`, run as `bench watch`: a live terminal view of a running co-simulation (read
//! only). It is a binary of its own so that the terminal library is linked only here.

use clap::Parser;

/// A live terminal view of a running co-simulation (read only): tick, clock, controller,
/// faults, position error, loop latency and misses. Leave with q or Ctrl-C.
#[derive(Parser)]
#[command(
    name = "bench watch",
    version,
    about,
    after_help = "Example:\n  bench watch --domain quad"
)]
struct WatchArgs {
    /// The co-simulation's domain.
    #[arg(long, default_value = quad_wire::ipc::DEFAULT_DOMAIN)]
    domain: String,
}

fn main() {
    let a = quad_cli::parse_or_exit::<WatchArgs>("bench watch");
    if let Err(e) = watch(&a.domain) {
        quad_cli::fail("bench watch", &format!("{e:#}"));
    }
}

fn watch(domain: &str) -> anyhow::Result<()> {
    if domain.is_empty() {
        anyhow::bail!("--domain must not be empty");
    }
    quad_wire::ipc::check_domain(domain)?;
    quad_watch::live::run(domain)
}
