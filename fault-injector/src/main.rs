//! The `fault-injector` process: the presets (`quad_engine::scenario::preset`, the same as `bench`'s),
//! scenario files, and live faults and reference changes on a running simulation.

use clap::{Parser, Subcommand};
use fault_injector::process::{run_schedule, set_fault, set_reference, status};
use quad_cli::preset::PresetCommand;
use quad_wire::ipc::DEFAULT_DOMAIN;
use std::path::PathBuf;
use std::time::Duration;

/// Rotor faults and reference changes for the plant of a domain.
#[derive(Parser)]
#[command(
    version,
    about,
    after_help = "Examples:\n  fault-injector --domain quad hover-fault --rotor 1 --delta 0.4 --at 1\n  fault-injector --domain quad scenario my-run.toml\n  fault-injector --domain quad set --rotor 2 --delta 0.5"
)]
struct Cli {
    /// Domain: every service is named quad/<domain>/...
    #[arg(long, default_value = DEFAULT_DOMAIN, global = true)]
    domain: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The presets: one subcommand each (`quad_engine::scenario::preset`).
    #[command(flatten)]
    Preset(PresetCommand),
    /// A scenario file (TOML): duration, [[fault]] and [[reference]] events.
    Scenario { file: PathBuf },
    /// A live fault on a running plant, at the next tick (or --at-tick).
    Set {
        #[arg(long)]
        rotor: usize,
        #[arg(long, allow_negative_numbers = true)]
        delta: f64,
        #[arg(long)]
        at_tick: Option<u64>,
        /// Give up after this many seconds (waiting for a plant, then for the event).
        #[arg(long, default_value_t = 10.0)]
        timeout: f64,
    },
    /// A live reference change on a running plant, at the next tick (or --at-tick).
    Reference {
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        x: f64,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        y: f64,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        z: f64,
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        psi: f64,
        #[arg(long)]
        at_tick: Option<u64>,
        /// Give up after this many seconds (waiting for a plant, then for the event).
        #[arg(long, default_value_t = 10.0)]
        timeout: f64,
    },
    /// Print the running plant's fault state.
    Status {
        /// Give up after this many seconds without a running plant.
        #[arg(long, default_value_t = 2.0)]
        timeout: f64,
    },
}

fn timeout(s: f64) -> anyhow::Result<Duration> {
    if s.is_finite() && s > 0.0 {
        Ok(Duration::from_secs_f64(s.min(1e6)))
    } else {
        anyhow::bail!("--timeout must be a positive number of seconds, got {s}")
    }
}

fn main() {
    let cli = quad_cli::parse_or_exit::<Cli>("fault-injector");
    if let Err(e) = dispatch(cli) {
        quad_cli::fail("fault-injector", &format!("{e:#}"));
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    let d = &cli.domain;
    let scenario = match cli.command {
        Command::Preset(p) => p.scenario()?,
        Command::Scenario { file } => quad_engine::scenario::file::load(&file)?,
        Command::Set {
            rotor,
            delta,
            at_tick,
            timeout: t,
        } => {
            let r = quad_engine::check_rotor(rotor)?;
            let delta = quad_engine::check_delta(delta)?;
            println!("{}", set_fault(d, r, delta, at_tick, timeout(t)?)?);
            return Ok(());
        }
        Command::Reference {
            x,
            y,
            z,
            psi,
            at_tick,
            timeout: t,
        } => {
            for (n, v) in [("x", x), ("y", y), ("z", z), ("psi", psi)] {
                if !v.is_finite() || v.abs() > 1e4 {
                    anyhow::bail!("--{n} must be a finite number within 1e4, got {v}");
                }
            }
            println!(
                "{}",
                set_reference(d, [x, y, z, psi], at_tick, timeout(t)?)?
            );
            return Ok(());
        }
        Command::Status { timeout: t } => {
            println!("{}", status(d, timeout(t)?)?);
            return Ok(());
        }
    };
    scenario.check_within_run()?;
    Ok(run_schedule(d, &scenario)?)
}
