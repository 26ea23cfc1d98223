//! The `controller` command: prints the design, runs the controller process, and asks a running
//! controller to switch algorithm.

use anyhow::Result;
use clap::{Parser, Subcommand};
use controller::process::ControllerConfig;
use controller::select::select;
use quad_engine::Vehicle;
use quad_engine::control::Algorithm;
use quad_engine::control::design::Design;
use quad_engine::control::swap::{Swap, SwapSchedule};
use quad_wire::ipc::{ASAP, DEFAULT_DOMAIN};
use std::time::Duration;

/// Controllers for the L1 fault-tolerant quadrotor (LQR, LQR+I, L1).
#[derive(Parser)]
#[command(
    version,
    about,
    after_help = "Examples:\n  controller run --domain quad --algorithm lqri\n  controller select --domain quad lqr\n  controller design --json | jq .K1"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compute every gain from the vehicle model and print it.
    #[command(after_help = "Example:\n  controller design --json")]
    Design {
        /// Print JSON (K1, Kg, Kp, Ki, v_hover, the L1 design, ...) instead of a summary.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        l1: quad_cli::l1::L1Args,
    },
    /// Run the controller process: answer every state of the plant on the domain.
    #[command(
        after_help = "Examples:\n  controller run --domain quad --algorithm lqri\n  controller run --domain quad --algorithm lqri --swap 5:lqr --swap 10:lqri"
    )]
    Run {
        /// Domain: every service is named quad/<domain>/...
        #[arg(long, default_value = DEFAULT_DOMAIN)]
        domain: String,
        /// Algorithm active from tick 0.
        #[arg(long, default_value = "lqri")]
        algorithm: Algorithm,
        /// Switch at a tick boundary: SECONDS:ALGORITHM, rounded to the nearest 1 ms tick
        /// (repeatable, any order, at most one per tick; deterministic in lockstep).
        #[arg(long)]
        swap: Vec<Swap>,
        /// Priority stamped on every command (0-255, higher wins).
        #[arg(long, default_value_t = 100)]
        priority: u8,
        /// After the plant's run ends, wait for the next plant instead of exiting.
        #[arg(long)]
        persist: bool,
        /// Busy-poll for states instead of blocking (lower latency, one core busy).
        #[arg(long)]
        spin: bool,
        /// Run the answer loop at this SCHED_FIFO priority (1-99), where permitted.
        #[arg(long)]
        fifo: Option<i32>,
        /// Pin the answer loop to this CPU.
        #[arg(long)]
        cpu: Option<usize>,
        #[command(flatten)]
        l1: quad_cli::l1::L1Args,
    },
    /// Ask the running controller to switch algorithm; prints the answer.
    #[command(
        after_help = "Examples:\n  controller select --domain quad lqr\n  controller select --domain quad lqri --at-tick 8000"
    )]
    Select {
        #[arg(long, default_value = DEFAULT_DOMAIN)]
        domain: String,
        /// Algorithm to make active.
        algorithm: Algorithm,
        /// Switch at this tick's boundary (default: the next tick the controller answers).
        #[arg(long)]
        at_tick: Option<u64>,
        /// Give up after this many seconds.
        #[arg(long, default_value_t = 10.0)]
        timeout: f64,
    },
}

fn main() {
    let cli = quad_cli::parse_or_exit::<Cli>("controller");
    if let Err(e) = run(cli) {
        quad_cli::fail("controller", &format!("{e:#}"));
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Design { json, l1 } => {
            let design =
                Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Default::default(), l1.params())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&design.to_json())?);
            } else {
                print_summary(&design);
            }
        }
        Command::Run {
            domain,
            algorithm,
            swap,
            priority,
            persist,
            spin,
            fifo,
            cpu,
            l1,
        } => {
            let mut cfg = ControllerConfig::new(&domain, algorithm);
            cfg.swaps = SwapSchedule::new(swap)?;
            cfg.priority = priority;
            cfg.persist = persist;
            cfg.spin = spin;
            cfg.fifo_priority = fifo;
            cfg.cpu = cpu;
            cfg.l1 = l1.params();
            controller::process::run(&cfg)?;
        }
        Command::Select {
            domain,
            algorithm,
            at_tick,
            timeout,
        } => {
            if !(timeout.is_finite() && timeout > 0.0) {
                anyhow::bail!("--timeout must be a positive number of seconds, got {timeout}");
            }
            let answer = select(
                &domain,
                algorithm,
                at_tick.unwrap_or(ASAP),
                Duration::from_secs_f64(timeout.min(1e6)),
            )?;
            println!("{answer}");
        }
    }
    Ok(())
}

fn print_summary(d: &Design) {
    println!(
        "v_hover = {:.4} V (u_hover = {:.4} V^2)",
        d.vehicle.hover_voltage(),
        d.u_hover
    );
    println!("K1 (u1 = -K1 x, rows = rotors, columns = U V W P Q R X Y Z phi theta psi):");
    for i in 0..4 {
        let row: Vec<String> = (0..12).map(|j| format!("{:8.3}", d.k1[(i, j)])).collect();
        println!("  {}", row.join(" "));
    }
    println!("A - B K1 spectral abscissa = {:.4}", d.inner_loop_abscissa);
    println!(
        "Riccati relative residuals: K1 {:.2e}, LQR+I {:.2e}",
        d.k1_riccati_residual, d.lqri_riccati_residual
    );
}
