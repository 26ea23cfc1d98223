//! The `plant` process: the simulated quadrotor and its 1 kHz clock.

use clap::{Parser, ValueEnum};
use plant::process::{Clock, PlantConfig, report, run};
use plant::realtime::WaitStrategy;
use quad_wire::ipc::DEFAULT_DOMAIN;
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
enum ClockArg {
    /// Wait for every command (deterministic), as fast as possible or paced with --rate.
    Lockstep,
    /// Tick k starts at t0 + k ms; a late command is a deadline miss (the last one is held).
    Realtime,
}

#[derive(Clone, Copy, ValueEnum)]
enum FailsafeArg {
    /// Keep applying the last command.
    HoldLast,
    /// Every rotor at the hover voltage v_h (eq. 49), as before the first command.
    Hover,
    /// Every rotor at 0 V.
    MotorsOff,
}

#[derive(Clone, Copy, ValueEnum)]
enum WaitArg {
    Sleep,
    Hybrid,
    Spin,
}

/// The simulated quadrotor: steps the world 1 ms per tick, publishes the state, applies the
/// command that answers it and the faults the fault injector schedules.
#[derive(Parser)]
#[command(
    version,
    about,
    after_help = "Examples:\n  plant --domain quad --clock lockstep --log run.csv\n  plant --domain quad --clock realtime --wait hybrid --log rt.csv"
)]
struct Cli {
    /// Domain: every service is named quad/<domain>/..., so two runs never cross.
    #[arg(long, default_value = DEFAULT_DOMAIN)]
    domain: String,
    /// Clock mode.
    #[arg(long, value_enum)]
    clock: ClockArg,
    /// Write one CSV row per tick to this file.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Lockstep: pace at this real-time factor (0 = as fast as possible).
    #[arg(long, default_value_t = 0.0)]
    rate: f64,
    /// How to wait. Realtime: for each deadline and command. Lockstep: spin busy-polls for
    /// each command (IPC speed, one core busy); sleep and hybrid block on the controller's event.
    #[arg(long, value_enum, default_value = "hybrid")]
    wait: WaitArg,
    /// Realtime, hybrid wait: spin for this many microseconds before each deadline.
    #[arg(long, default_value_t = 300)]
    spin_margin_us: u64,
    /// Run length in seconds (default: the fault injector's scenario says).
    #[arg(long)]
    duration: Option<f64>,
    /// Realtime: run the tick loop at this SCHED_FIFO priority (1-99), where permitted.
    #[arg(long)]
    fifo: Option<i32>,
    /// Pin the tick loop to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Realtime: lock memory (mlockall), where permitted.
    #[arg(long)]
    mlockall: bool,
    /// Realtime: the command watchdog fires when the applied command is older than this many
    /// milliseconds (ticks); then --failsafe is applied until a controller answers again.
    #[arg(long, default_value_t = quad_engine::plant::core::DEFAULT_COMMAND_TIMEOUT_TICKS)]
    command_timeout: u64,
    /// What the watchdog applies (the plant holds no control law).
    #[arg(long, value_enum, default_value = "hover")]
    failsafe: FailsafeArg,
    /// A returning higher-priority controller takes over after answering this many ticks in a
    /// row (it tracks the applied command meanwhile).
    #[arg(long, default_value_t = quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS)]
    takeover_ticks: u64,
    /// Start without a fault injector's schedule; the run lasts --duration (or until stopped).
    /// Live `fault-injector set` / `reference` events are still applied.
    #[arg(long)]
    no_injector: bool,
    /// RK4 substeps per 1 ms tick.
    #[arg(long, default_value_t = 1)]
    substeps: u32,
}

fn main() {
    let cli = quad_cli::parse_or_exit::<Cli>("plant");
    let clock = match cli.clock {
        ClockArg::Lockstep => {
            if !(cli.rate.is_finite() && cli.rate >= 0.0) {
                quad_cli::fail("plant", &format!("--rate must be >= 0, got {}", cli.rate));
            }
            Clock::Lockstep { rate: cli.rate }
        }
        ClockArg::Realtime => Clock::Realtime,
    };
    let mut cfg = PlantConfig::new(&cli.domain, clock);
    cfg.wait = match cli.wait {
        WaitArg::Sleep => WaitStrategy::Sleep,
        WaitArg::Hybrid => WaitStrategy::Hybrid,
        WaitArg::Spin => WaitStrategy::Spin,
    };
    cfg.spin_margin_ns = cli.spin_margin_us.min(1000) * 1000;
    cfg.log = cli.log;
    if let Some(d) = cli.duration {
        match quad_wire_tick(d) {
            Ok(t) => cfg.duration_ticks = Some(t),
            Err(e) => quad_cli::fail("plant", &e),
        }
    }
    if cli.substeps == 0 {
        quad_cli::fail("plant", &"--substeps must be at least 1");
    }
    cfg.step.substeps = cli.substeps;
    cfg.fifo_priority = cli.fifo;
    cfg.cpu = cli.cpu;
    cfg.mlockall = cli.mlockall;
    if cli.command_timeout == 0 {
        quad_cli::fail("plant", &"--command-timeout must be at least 1 ms");
    }
    cfg.watchdog = quad_engine::plant::core::Watchdog {
        timeout_ticks: cli.command_timeout,
        action: match cli.failsafe {
            FailsafeArg::HoldLast => quad_engine::plant::core::FailsafeAction::HoldLast,
            FailsafeArg::Hover => quad_engine::plant::core::FailsafeAction::Hover,
            FailsafeArg::MotorsOff => quad_engine::plant::core::FailsafeAction::MotorsOff,
        },
    };
    cfg.takeover_ticks = cli.takeover_ticks;
    cfg.no_injector = cli.no_injector;
    match run(&cfg) {
        Ok(s) => println!("{}", report(&s)),
        Err(e) => quad_cli::fail("plant", &e),
    }
}

fn quad_wire_tick(seconds: f64) -> Result<u64, String> {
    if seconds.is_finite() && seconds > 0.0 && seconds < 1e7 {
        Ok((seconds * quad_wire::TICKS_PER_SECOND as f64).round() as u64)
    } else {
        Err(format!(
            "--duration must be a positive number of seconds, got {seconds}"
        ))
    }
}
