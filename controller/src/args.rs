//! The `controller` command line as a type: [`ControllerArgs`] is what the binary parses, and
//! what every launcher (`quad_cosim`'s session, `bench`, the tests) fills in; each command's
//! `to_args` ([`RunArgs::to_args`], ...) is the argument list, its subcommand first, that
//! parses back to the same value.
//!
//! ```
//! use clap::Parser;
//! use controller::args::{ControllerArgs, ControllerCommand, RunArgs};
//! use quad_engine::control::Algorithm;
//! let mut run = RunArgs::new("quad", Algorithm::L1);
//! run.spin = true;
//! let argv = [vec!["controller".to_string()], run.to_args()].concat();
//! let parsed = ControllerArgs::try_parse_from(argv).unwrap();
//! assert_eq!(parsed.command, ControllerCommand::Run(run));
//! ```

use crate::process::ControllerConfig;
use clap::{Parser, Subcommand};
use quad_cli::l1::L1Args;
use quad_engine::control::Algorithm;
use quad_engine::control::swap::{Swap, SwapError, SwapSchedule};
use quad_wire::ipc::DEFAULT_DOMAIN;

/// `run --algorithm`'s default.
pub const DEFAULT_ALGORITHM: Algorithm = Algorithm::Lqri;
/// `run --priority`'s default: the priority stamped on every command.
pub const DEFAULT_PRIORITY: u8 = 100;
/// `select --timeout`'s default, s.
pub const DEFAULT_SELECT_TIMEOUT: f64 = 10.0;

/// Controllers for the L1 fault-tolerant quadrotor (LQR, LQR+I, L1).
#[derive(Clone, Debug, PartialEq, Parser)]
#[command(
    name = "controller",
    version,
    about,
    after_help = "Examples:\n  controller run --domain quad --algorithm lqri\n  controller select --domain quad lqr\n  controller design --json | jq .K1"
)]
pub struct ControllerArgs {
    #[command(subcommand)]
    pub command: ControllerCommand,
}

/// The `controller` subcommands.
#[derive(Clone, Debug, PartialEq, Subcommand)]
pub enum ControllerCommand {
    /// Compute every gain from the vehicle model and print it.
    #[command(after_help = "Example:\n  controller design --json")]
    Design(DesignArgs),
    /// Run the controller process: answer every state of the plant on the domain.
    #[command(
        after_help = "Examples:\n  controller run --domain quad --algorithm lqri\n  controller run --domain quad --algorithm lqri --swap 5:lqr --swap 10:lqri"
    )]
    Run(RunArgs),
    /// Ask the running controller to switch algorithm; prints the answer.
    #[command(
        after_help = "Examples:\n  controller select --domain quad lqr\n  controller select --domain quad lqri --at-tick 8000"
    )]
    Select(SelectArgs),
}

/// `controller design`.
#[derive(Clone, Debug, clap::Args)]
pub struct DesignArgs {
    /// Print JSON (K1, Kg, Kp, Ki, v_hover, the L1 design, ...) instead of a summary.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub l1: L1Args,
}

/// `controller run`.
#[derive(Clone, Debug, clap::Args)]
pub struct RunArgs {
    /// Domain: every service is named quad/<domain>/...
    #[arg(long, default_value = DEFAULT_DOMAIN)]
    pub domain: String,
    /// Algorithm active from tick 0.
    #[arg(long, default_value_t = DEFAULT_ALGORITHM)]
    pub algorithm: Algorithm,
    /// Switch at a tick boundary: SECONDS:ALGORITHM, rounded to the nearest 1 ms tick
    /// (repeatable, any order, at most one per tick; deterministic in lockstep).
    #[arg(long)]
    pub swap: Vec<Swap>,
    /// Priority stamped on every command (0-255, higher wins).
    #[arg(long, default_value_t = DEFAULT_PRIORITY)]
    pub priority: u8,
    /// After the plant's run ends, wait for the next plant instead of exiting.
    #[arg(long)]
    pub persist: bool,
    /// Busy-poll for states instead of blocking (lower latency, one core busy).
    #[arg(long)]
    pub spin: bool,
    /// Against a plant that ticks once a period (realtime, or paced lockstep): after each
    /// answer, sleep until this many microseconds before the next state is due, then
    /// busy-poll for it (for at most a period past due); without it, block on the plant's
    /// wake-up event.
    #[arg(long)]
    pub wake_before_us: Option<u64>,
    /// Run the answer loop at this SCHED_FIFO priority (1-99), where permitted.
    #[arg(long, allow_negative_numbers = true)]
    pub fifo: Option<i32>,
    /// Pin the answer loop to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    #[command(flatten)]
    pub l1: L1Args,
}

/// `controller select`.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct SelectArgs {
    #[arg(long, default_value = DEFAULT_DOMAIN)]
    pub domain: String,
    /// Algorithm to make active.
    pub algorithm: Algorithm,
    /// Switch at this tick's boundary (default: the next tick the controller answers).
    #[arg(long)]
    pub at_tick: Option<u64>,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = DEFAULT_SELECT_TIMEOUT, allow_negative_numbers = true)]
    pub timeout: f64,
}

/// The L1 options as the parser made them: [`L1Args`] compares by the arguments it writes
/// (every one of its options, so two values are equal exactly when they parse alike).
fn same_l1(a: &L1Args, b: &L1Args) -> bool {
    a.to_args() == b.to_args()
}

impl PartialEq for DesignArgs {
    fn eq(&self, o: &Self) -> bool {
        let Self { json, l1 } = self;
        *json == o.json && same_l1(l1, &o.l1)
    }
}

impl PartialEq for RunArgs {
    fn eq(&self, o: &Self) -> bool {
        // Destructured, so that a new option cannot be left out of the comparison.
        let Self {
            domain,
            algorithm,
            swap,
            priority,
            persist,
            spin,
            wake_before_us,
            fifo,
            cpu,
            l1,
        } = self;
        (domain, algorithm, swap, priority) == (&o.domain, &o.algorithm, &o.swap, &o.priority)
            && (persist, spin, wake_before_us) == (&o.persist, &o.spin, &o.wake_before_us)
            && (fifo, cpu) == (&o.fifo, &o.cpu)
            && same_l1(l1, &o.l1)
    }
}

impl ControllerArgs {
    /// The arguments (after the program name) that parse back to `self`.
    pub fn to_args(&self) -> Vec<String> {
        match &self.command {
            ControllerCommand::Design(a) => a.to_args(),
            ControllerCommand::Run(a) => a.to_args(),
            ControllerCommand::Select(a) => a.to_args(),
        }
    }
}

impl DesignArgs {
    /// `design`, then `--json` if asked for and the L1 options.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec!["design".to_string()];
        a.extend(self.json.then(|| "--json".to_string()));
        a.extend(self.l1.to_args());
        a
    }
}

impl RunArgs {
    /// `controller run --domain D --algorithm A`, every other option at its default.
    pub fn new(domain: &str, algorithm: Algorithm) -> Self {
        Self {
            domain: domain.into(),
            algorithm,
            swap: Vec::new(),
            priority: DEFAULT_PRIORITY,
            persist: false,
            spin: false,
            wake_before_us: None,
            fifo: None,
            cpu: None,
            l1: L1Args::default(),
        }
    }

    /// `run --domain D --algorithm A`, each swap, every other option not at its default, and
    /// the L1 options.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec![
            "run".to_string(),
            format!("--domain={}", self.domain),
            format!("--algorithm={}", self.algorithm),
        ];
        a.extend(self.swap.iter().map(|s| format!("--swap={s}")));
        if self.priority != DEFAULT_PRIORITY {
            a.push(format!("--priority={}", self.priority));
        }
        a.extend(self.persist.then(|| "--persist".to_string()));
        a.extend(self.spin.then(|| "--spin".to_string()));
        a.extend(
            self.wake_before_us
                .map(|us| format!("--wake-before-us={us}")),
        );
        a.extend(self.fifo.map(|p| format!("--fifo={p}")));
        a.extend(self.cpu.map(|c| format!("--cpu={c}")));
        a.extend(self.l1.to_args());
        a
    }

    /// The scheduled swaps, checked (at most one per tick).
    pub fn swaps(&self) -> Result<SwapSchedule, SwapError> {
        SwapSchedule::new(self.swap.clone())
    }

    /// The process's configuration these arguments describe.
    pub fn config(&self) -> Result<ControllerConfig, SwapError> {
        let mut cfg = ControllerConfig::new(&self.domain, self.algorithm);
        cfg.swaps = self.swaps()?;
        cfg.priority = self.priority;
        cfg.persist = self.persist;
        cfg.spin = self.spin;
        cfg.wake_before_ns = self.wake_before_us.map(|us| us.saturating_mul(1000));
        cfg.fifo_priority = self.fifo;
        cfg.cpu = self.cpu;
        cfg.l1 = self.l1.params();
        Ok(cfg)
    }
}

impl SelectArgs {
    /// `controller select --domain D A`, every other option at its default.
    pub fn new(domain: &str, algorithm: Algorithm) -> Self {
        Self {
            domain: domain.into(),
            algorithm,
            at_tick: None,
            timeout: DEFAULT_SELECT_TIMEOUT,
        }
    }

    /// `select --domain D`, the options not at their defaults, then the algorithm.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec!["select".to_string(), format!("--domain={}", self.domain)];
        a.extend(self.at_tick.map(|t| format!("--at-tick={t}")));
        if self.timeout.to_bits() != DEFAULT_SELECT_TIMEOUT.to_bits() {
            a.push(format!("--timeout={}", self.timeout));
        }
        a.push(self.algorithm.to_string());
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: Vec<String>) -> ControllerCommand {
        let argv = std::iter::once("controller".to_string()).chain(args);
        ControllerArgs::try_parse_from(argv).unwrap().command
    }

    fn l1_away_from_defaults() -> L1Args {
        let mut l1 = L1Args::default().params();
        l1.k = 250.5;
        l1.gamma = 3.0;
        l1.epsilon = 0.2;
        l1.delta_min = 0.25;
        l1.sigma2_max = 1.0;
        l1.eta2m = "off".parse().unwrap();
        l1.adaptation = "gradient".parse().unwrap();
        l1.discretisation = "euler".parse().unwrap();
        L1Args::from(l1)
    }

    #[test]
    fn run_round_trips_at_its_defaults_and_with_every_option_set() {
        let d = RunArgs::new("quad", Algorithm::Lqri);
        assert_eq!(parse(d.to_args()), ControllerCommand::Run(d.clone()));
        let words = ["controller", "run", "--domain", "quad"];
        assert_eq!(
            ControllerArgs::try_parse_from(words).unwrap().command,
            ControllerCommand::Run(d.clone())
        );
        let all = RunArgs {
            domain: "d-1".into(),
            algorithm: Algorithm::L1,
            swap: vec!["2.5:lqr".parse().unwrap(), "1:lqri".parse().unwrap()],
            priority: 7,
            persist: true,
            spin: true,
            wake_before_us: Some(40),
            fifo: Some(79),
            cpu: Some(3),
            l1: l1_away_from_defaults(),
        };
        assert_eq!(parse(all.to_args()), ControllerCommand::Run(all.clone()));
        // Each option alone away from its default also round-trips, and is a different value.
        let mut each: Vec<RunArgs> = Vec::new();
        let with = |f: &dyn Fn(&mut RunArgs)| {
            let mut a = d.clone();
            f(&mut a);
            a
        };
        each.push(with(&|a| a.domain = "other".into()));
        each.push(with(&|a| a.algorithm = Algorithm::Lqr));
        each.push(with(&|a| a.swap = all.swap.clone()));
        each.push(with(&|a| a.priority = 200));
        each.push(with(&|a| a.persist = true));
        each.push(with(&|a| a.spin = true));
        each.push(with(&|a| a.wake_before_us = Some(0)));
        each.push(with(&|a| a.fifo = Some(80)));
        each.push(with(&|a| a.cpu = Some(0)));
        each.push(with(&|a| a.l1 = l1_away_from_defaults()));
        for a in each {
            assert_ne!(a, d);
            assert_eq!(parse(a.to_args()), ControllerCommand::Run(a.clone()));
        }
    }

    #[test]
    fn design_and_select_round_trip() {
        for json in [false, true] {
            let mut a = DesignArgs {
                json,
                l1: L1Args::default(),
            };
            assert_eq!(parse(a.to_args()), ControllerCommand::Design(a.clone()));
            a.l1 = l1_away_from_defaults();
            assert_eq!(parse(a.to_args()), ControllerCommand::Design(a.clone()));
        }
        let s = SelectArgs::new("quad", Algorithm::Lqr);
        assert_eq!(s.to_args(), ["select", "--domain=quad", "lqr"]);
        assert_eq!(parse(s.to_args()), ControllerCommand::Select(s.clone()));
        let all = SelectArgs {
            domain: "d-2".into(),
            algorithm: Algorithm::L1,
            at_tick: Some(8000),
            timeout: 0.5,
        };
        assert_eq!(parse(all.to_args()), ControllerCommand::Select(all.clone()));
        let whole = ControllerArgs {
            command: ControllerCommand::Select(all),
        };
        let argv = [vec!["controller".to_string()], whole.to_args()].concat();
        assert_eq!(ControllerArgs::try_parse_from(argv).unwrap(), whole);
    }

    #[test]
    fn run_arguments_become_the_processes_configuration() {
        let mut a = RunArgs::new("d", Algorithm::L1);
        a.swap = vec!["1:lqr".parse().unwrap()];
        a.fifo = Some(80);
        let c = a.config().unwrap();
        assert_eq!(
            (c.algorithm, c.fifo_priority, c.priority),
            (Algorithm::L1, Some(80), 100)
        );
        assert_eq!(c.swaps.swaps().len(), 1);
        a.swap.push("1:lqri".parse().unwrap());
        assert!(matches!(a.config(), Err(SwapError::SameTick { .. })));
    }
}
