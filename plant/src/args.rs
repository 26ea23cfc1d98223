//! The `plant` command line as a type: [`PlantArgs`] is what the binary parses and what every
//! launcher (`quad_cosim`'s session, `bench`, the tests) fills in; [`PlantArgs::to_args`] is
//! the argument list that parses back to the same value, and [`PlantArgs::config`] the
//! process's configuration the arguments describe, each value checked with an error naming
//! its option.
//!
//! ```
//! use clap::Parser;
//! use plant::args::{ClockKind, PlantArgs};
//! let mut a = PlantArgs::new("quad", ClockKind::Realtime);
//! a.fifo = Some(80);
//! let argv = [vec!["plant".to_string()], a.to_args()].concat();
//! assert_eq!(PlantArgs::try_parse_from(argv).unwrap(), a);
//! ```

use crate::process::{Clock, PlantConfig};
use crate::realtime::WaitStrategy;
use clap::{Parser, ValueEnum};
use quad_cli::effects::EffectArgs;
use quad_engine::plant::arbiter::DEFAULT_TAKEOVER_TICKS;
use quad_engine::plant::core::{DEFAULT_COMMAND_TIMEOUT_TICKS, FailsafeAction, Watchdog};
use quad_engine::plant::effects::EffectError;
use quad_engine::plant::integrator::StepConfig;
use quad_wire::ipc::DEFAULT_DOMAIN;
use quad_wire::{TICK_PERIOD_NS, Tick, TickError};
use std::path::PathBuf;

/// The plant's clock, as `--clock` names it (lockstep's pace is `--rate`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ClockKind {
    /// Wait for every command (deterministic), as fast as possible or paced with --rate.
    Lockstep,
    /// Tick k starts at t0 + k ms; a late command is a deadline miss (the last one is held).
    Realtime,
}

/// What the command watchdog applies, as `--failsafe` names it (the plant holds no control
/// law): one to one with [`FailsafeAction`], whose names these are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Failsafe {
    /// Keep applying the last command.
    HoldLast,
    /// Every rotor at the hover voltage v_h (eq. 49), as before the first command.
    Hover,
    /// Every rotor at 0 V.
    MotorsOff,
}

impl From<Failsafe> for FailsafeAction {
    fn from(f: Failsafe) -> Self {
        match f {
            Failsafe::HoldLast => FailsafeAction::HoldLast,
            Failsafe::Hover => FailsafeAction::Hover,
            Failsafe::MotorsOff => FailsafeAction::MotorsOff,
        }
    }
}

impl From<FailsafeAction> for Failsafe {
    fn from(a: FailsafeAction) -> Self {
        match a {
            FailsafeAction::HoldLast => Failsafe::HoldLast,
            FailsafeAction::Hover => Failsafe::Hover,
            FailsafeAction::MotorsOff => Failsafe::MotorsOff,
        }
    }
}

/// Writes the name a [`ValueEnum`] value takes on the command line (the `Display` of the
/// option enums: one spelling, clap's).
pub(crate) fn write_value(v: &impl ValueEnum, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
    match v.to_possible_value() {
        Some(p) => f.write_str(p.get_name()),
        None => Ok(()),
    }
}

impl std::fmt::Display for ClockKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write_value(self, f)
    }
}

impl std::fmt::Display for Failsafe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write_value(self, f)
    }
}

/// `--wait`'s default.
pub const DEFAULT_WAIT: WaitStrategy = WaitStrategy::Hybrid;
/// `--spin-margin-us`'s default: the hybrid wait spins this long before each deadline, us.
pub const DEFAULT_SPIN_MARGIN_US: u64 = 300;
/// The largest spin margin, us: one tick (a larger `--spin-margin-us` is taken as this).
pub const MAX_SPIN_MARGIN_US: u64 = TICK_PERIOD_NS / 1000;

/// The simulated quadrotor: steps the world 1 ms per tick, publishes the state, applies the
/// command that answers it and the faults the fault injector schedules.
#[derive(Clone, Debug, PartialEq, Parser)]
#[command(
    name = "plant",
    version,
    about,
    after_help = "Examples:\n  plant --domain quad --clock lockstep --log run.csv\n  plant --domain quad --clock realtime --wait hybrid --log rt.csv"
)]
pub struct PlantArgs {
    /// Domain: every service is named quad/<domain>/..., so two runs never cross.
    #[arg(long, default_value = DEFAULT_DOMAIN)]
    pub domain: String,
    /// Clock mode.
    #[arg(long, value_enum)]
    pub clock: ClockKind,
    /// Write one CSV row per tick to this file.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Lockstep: pace at this real-time factor (0 = as fast as possible).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub rate: f64,
    /// How to wait. Realtime: for each deadline and command. Lockstep: spin busy-polls for
    /// each command (IPC speed, one core busy); sleep and hybrid block on the controller's event.
    #[arg(long, value_enum, default_value_t = DEFAULT_WAIT)]
    pub wait: WaitStrategy,
    /// Realtime, hybrid wait: spin for this many microseconds before each deadline (at most
    /// one tick, 1000).
    #[arg(long, default_value_t = DEFAULT_SPIN_MARGIN_US)]
    pub spin_margin_us: u64,
    /// Run length in seconds, rounded to the nearest tick (default: the fault injector's
    /// scenario says).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Realtime: run the tick loop at this SCHED_FIFO priority (1-99), where permitted.
    #[arg(long, allow_negative_numbers = true)]
    pub fifo: Option<i32>,
    /// Pin the tick loop to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Realtime: lock memory (mlockall), where permitted.
    #[arg(long)]
    pub mlockall: bool,
    /// Hold the CPU latency limit (/dev/cpu_dma_latency) at 0 us while the plant runs, where
    /// permitted: idle CPUs poll instead of halting, every CPU of the machine.
    #[arg(long)]
    pub poll_idle: bool,
    /// The command watchdog fires when the applied command is older than this many
    /// milliseconds (ticks): realtime, late or missing answers; either clock, refused ones.
    /// Then --failsafe is applied until a controller answers again.
    #[arg(long, default_value_t = DEFAULT_COMMAND_TIMEOUT_TICKS)]
    pub command_timeout: u64,
    /// What the watchdog applies (the plant holds no control law).
    #[arg(long, value_enum, default_value_t = Failsafe::from(Watchdog::default().action))]
    pub failsafe: Failsafe,
    /// A returning higher-priority controller takes over after answering this many ticks in a
    /// row (it tracks the applied command meanwhile).
    #[arg(long, default_value_t = DEFAULT_TAKEOVER_TICKS)]
    pub takeover_ticks: u64,
    /// Start without a fault injector's schedule; the run lasts --duration (or until stopped).
    /// Live `fault-injector set` / `reference` events are still applied.
    #[arg(long)]
    pub no_injector: bool,
    /// RK4 substeps per 1 ms tick.
    #[arg(long, default_value_t = StepConfig::default().substeps)]
    pub substeps: u32,
    /// The plant effects beyond the paper (sensor noise, rotor lag, wind); all off by default.
    #[command(flatten)]
    pub effects: EffectArgs,
}

/// A plant argument whose value cannot be used (clap has parsed it; this is its meaning).
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum ArgsError {
    #[error("--rate must be >= 0, got {0}")]
    Rate(f64),
    #[error("--duration: {0}")]
    Duration(TickError),
    #[error("--duration must be at least one tick (1 ms), got {0} s")]
    NoTick(f64),
    #[error("--substeps must be at least 1")]
    Substeps,
    #[error("--command-timeout must be at least 1 ms")]
    CommandTimeout,
    #[error("--effect: {0}")]
    Effect(EffectError),
}

impl PlantArgs {
    /// The plant on `domain` with `clock`, every other option at its default (what
    /// `plant --domain D --clock C` parses to).
    pub fn new(domain: &str, clock: ClockKind) -> Self {
        Self {
            domain: domain.into(),
            clock,
            log: None,
            rate: 0.0,
            wait: DEFAULT_WAIT,
            spin_margin_us: DEFAULT_SPIN_MARGIN_US,
            duration: None,
            fifo: None,
            cpu: None,
            mlockall: false,
            poll_idle: false,
            command_timeout: DEFAULT_COMMAND_TIMEOUT_TICKS,
            failsafe: Watchdog::default().action.into(),
            takeover_ticks: DEFAULT_TAKEOVER_TICKS,
            no_injector: false,
            substeps: StepConfig::default().substeps,
            effects: EffectArgs::default(),
        }
    }

    /// The arguments (after the program name) that parse back to `self`: `--domain` and
    /// `--clock`, then every option that is not at its default.
    pub fn to_args(&self) -> Vec<String> {
        let d = Self::new(&self.domain, self.clock);
        let mut a = vec![
            format!("--domain={}", self.domain),
            format!("--clock={}", self.clock),
        ];
        if let Some(p) = &self.log {
            a.push(format!("--log={}", p.display()));
        }
        if self.rate != d.rate {
            a.push(format!("--rate={}", self.rate));
        }
        if self.wait != d.wait {
            a.push(format!("--wait={}", self.wait));
        }
        if self.spin_margin_us != d.spin_margin_us {
            a.push(format!("--spin-margin-us={}", self.spin_margin_us));
        }
        a.extend(self.duration.map(|s| format!("--duration={s}")));
        a.extend(self.fifo.map(|p| format!("--fifo={p}")));
        a.extend(self.cpu.map(|c| format!("--cpu={c}")));
        a.extend(self.mlockall.then(|| "--mlockall".to_string()));
        a.extend(self.poll_idle.then(|| "--poll-idle".to_string()));
        if self.command_timeout != d.command_timeout {
            a.push(format!("--command-timeout={}", self.command_timeout));
        }
        if self.failsafe != d.failsafe {
            a.push(format!("--failsafe={}", self.failsafe));
        }
        if self.takeover_ticks != d.takeover_ticks {
            a.push(format!("--takeover-ticks={}", self.takeover_ticks));
        }
        a.extend(self.no_injector.then(|| "--no-injector".to_string()));
        if self.substeps != d.substeps {
            a.push(format!("--substeps={}", self.substeps));
        }
        a.extend(self.effects.to_args());
        a
    }

    /// The process's configuration: each value checked (a lockstep `--rate` >= 0, a
    /// `--duration` of at least one tick by [`Tick::from_seconds`], at least one substep, a
    /// command timeout of at least 1 ms, the plant effects checked together, an error naming
    /// the setting); the real-time settings are checked when the plant starts
    /// ([`PlantConfig::check`]).
    pub fn config(&self) -> Result<PlantConfig, ArgsError> {
        let clock = match self.clock {
            ClockKind::Lockstep if self.rate.is_finite() && self.rate >= 0.0 => {
                Clock::Lockstep { rate: self.rate }
            }
            ClockKind::Lockstep => return Err(ArgsError::Rate(self.rate)),
            ClockKind::Realtime => Clock::Realtime,
        };
        if self.substeps == 0 {
            return Err(ArgsError::Substeps);
        }
        if self.command_timeout == 0 {
            return Err(ArgsError::CommandTimeout);
        }
        let effects = self.effects.effects().map_err(ArgsError::Effect)?;
        Ok(PlantConfig {
            domain: self.domain.clone(),
            clock,
            wait: self.wait,
            spin_margin_ns: self.spin_margin_us.min(MAX_SPIN_MARGIN_US) * 1000,
            log: self.log.clone(),
            duration_ticks: self.duration.map(duration_ticks).transpose()?,
            fifo_priority: self.fifo,
            cpu: self.cpu,
            mlockall: self.mlockall,
            poll_idle: self.poll_idle,
            step: StepConfig {
                substeps: self.substeps,
                ..StepConfig::default()
            },
            watchdog: Watchdog {
                timeout_ticks: self.command_timeout,
                action: self.failsafe.into(),
            },
            takeover_ticks: self.takeover_ticks,
            no_injector: self.no_injector,
            effects,
        })
    }
}

/// `--duration` in ticks: the one rule ([`Tick::from_seconds`]), and at least one tick.
fn duration_ticks(seconds: f64) -> Result<u64, ArgsError> {
    match Tick::from_seconds(seconds) {
        Ok(Tick(0)) => Err(ArgsError::NoTick(seconds)),
        Ok(t) => Ok(t.0),
        Err(e) => Err(ArgsError::Duration(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use proptest::prelude::*;
    use quad_engine::plant::effects::Effects;

    fn parse(args: &[String]) -> Result<PlantArgs, clap::Error> {
        PlantArgs::try_parse_from(std::iter::once("plant".to_string()).chain(args.iter().cloned()))
    }

    /// A value with every option away from its default.
    fn everything() -> PlantArgs {
        PlantArgs {
            domain: "d-1".into(),
            clock: ClockKind::Realtime,
            log: Some("/tmp/run one.csv".into()),
            rate: 2.5,
            wait: WaitStrategy::Spin,
            spin_margin_us: 50,
            duration: Some(1.5),
            fifo: Some(80),
            cpu: Some(1),
            mlockall: true,
            poll_idle: true,
            command_timeout: 100,
            failsafe: Failsafe::MotorsOff,
            takeover_ticks: 7,
            no_injector: true,
            substeps: 4,
            effects: EffectArgs {
                pairs: vec!["noise_rate=0.004".into(), "seed=9".into()],
                published_effects: true,
            },
        }
    }

    #[test]
    fn every_option_round_trips_and_the_defaults_are_the_parsers() {
        let all = everything();
        let argv = all.to_args();
        assert_eq!(parse(&argv).unwrap(), all);
        // Every option of the command line is written for it.
        for arg in PlantArgs::command().get_arguments() {
            let Some(long) = arg.get_long() else { continue };
            assert!(
                argv.iter()
                    .any(|a| a == &format!("--{long}") || a.starts_with(&format!("--{long}="))),
                "--{long} missing from {argv:?}"
            );
        }
        let words = ["--domain", "quad", "--clock", "lockstep"].map(String::from);
        assert_eq!(
            parse(&words).unwrap(),
            PlantArgs::new("quad", ClockKind::Lockstep)
        );
        assert_eq!(
            PlantArgs::new("quad", ClockKind::Lockstep).to_args(),
            ["--domain=quad", "--clock=lockstep"]
        );
    }

    #[test]
    fn the_failsafe_names_are_the_engines() {
        for a in [
            FailsafeAction::HoldLast,
            FailsafeAction::Hover,
            FailsafeAction::MotorsOff,
        ] {
            let f = Failsafe::from(a);
            assert_eq!(f.to_string(), a.name());
            assert_eq!(FailsafeAction::from(f), a);
        }
        assert_eq!(WaitStrategy::Hybrid.to_string(), "hybrid");
        assert_eq!(ClockKind::Realtime.to_string(), "realtime");
    }

    #[test]
    fn values_that_cannot_be_used_are_named() {
        let mut a = PlantArgs::new("quad", ClockKind::Lockstep);
        a.rate = -1.0;
        assert_eq!(
            a.config().unwrap_err().to_string(),
            "--rate must be >= 0, got -1"
        );
        // Realtime has no pace: --rate is not looked at.
        a.clock = ClockKind::Realtime;
        assert!(a.config().is_ok());
        for (seconds, message) in [
            (
                -2.0,
                "--duration: a time must be a finite number of seconds in [0, 1e9], got -2",
            ),
            (
                f64::NAN,
                "--duration: a time must be a finite number of seconds in [0, 1e9], got NaN",
            ),
            (
                0.0004,
                "--duration must be at least one tick (1 ms), got 0.0004 s",
            ),
        ] {
            a.duration = Some(seconds);
            assert_eq!(a.config().unwrap_err().to_string(), message);
        }
        a.duration = Some(1.0005);
        assert_eq!(a.config().unwrap().duration_ticks, Some(1001));
        a.substeps = 0;
        assert_eq!(a.config().unwrap_err(), ArgsError::Substeps);
        a.substeps = 1;
        a.command_timeout = 0;
        assert_eq!(a.config().unwrap_err(), ArgsError::CommandTimeout);
        a.command_timeout = 1;
        // Each setting parses on its own; together they are checked by the engine.
        a.effects.pairs = vec!["turbulence=1".into()];
        assert_eq!(
            a.config().unwrap_err().to_string(),
            "--effect: plant effect `turbulence`: needs a mean wind (wind_speed > 0), which carries the turbulence past the vehicle"
        );
        a.effects.published_effects = true;
        assert!(a.config().is_ok());
        let bad = parse(&["--clock=lockstep", "--effect", "wind_from=400"].map(String::from));
        let bad = bad.unwrap_err().to_string();
        assert!(
            bad.contains("plant effect `wind_from`: must be in [0, 360) degrees, got 400"),
            "{bad}"
        );
    }

    #[test]
    fn the_configuration_is_what_the_arguments_say() {
        let c = everything().config().unwrap();
        assert_eq!(c.clock, Clock::Realtime);
        assert_eq!(
            (c.wait, c.spin_margin_ns, c.duration_ticks),
            (WaitStrategy::Spin, 50_000, Some(1500))
        );
        assert_eq!(
            (
                c.fifo_priority,
                c.cpu,
                c.mlockall,
                c.poll_idle,
                c.step.substeps
            ),
            (Some(80), Some(1), true, true, 4)
        );
        assert_eq!(c.watchdog.action, FailsafeAction::MotorsOff);
        assert_eq!(
            (c.watchdog.timeout_ticks, c.takeover_ticks, c.no_injector),
            (100, 7, true)
        );
        let mut e = Effects::published();
        (e.noise.rate, e.seed) = (0.004, 9);
        assert_eq!(c.effects, e);
        let mut wide = PlantArgs::new("quad", ClockKind::Lockstep);
        wide.spin_margin_us = 5000;
        wide.rate = 2.0;
        let c = wide.config().unwrap();
        assert_eq!(
            (c.clock, c.spin_margin_ns),
            (Clock::Lockstep { rate: 2.0 }, TICK_PERIOD_NS)
        );
    }

    fn any_plant() -> impl Strategy<Value = PlantArgs> {
        let clock = prop_oneof![Just(ClockKind::Lockstep), Just(ClockKind::Realtime)];
        let wait = prop_oneof![
            Just(WaitStrategy::Sleep),
            Just(WaitStrategy::Hybrid),
            Just(WaitStrategy::Spin)
        ];
        let failsafe = prop_oneof![
            Just(Failsafe::HoldLast),
            Just(Failsafe::Hover),
            Just(Failsafe::MotorsOff)
        ];
        let numbers = (
            -1e3..1e3f64,
            any::<u64>(),
            proptest::option::of(-1e6..1e6f64),
            proptest::option::of(any::<i32>()),
            proptest::option::of(any::<usize>()),
            any::<u64>(),
            any::<u64>(),
            any::<u32>(),
        );
        let flags = (
            any::<bool>(),
            any::<bool>(),
            any::<bool>(),
            proptest::option::of("[a-z/._ -]{1,12}"),
        );
        // Any of the published settings, in any order, from the published values or not.
        let pairs = Effects::published().to_pairs();
        let effects = (
            proptest::sample::subsequence(pairs.clone(), 0..=pairs.len()).prop_shuffle(),
            any::<bool>(),
        )
            .prop_map(|(pairs, published_effects)| EffectArgs {
                pairs,
                published_effects,
            });
        let args = ("[a-z0-9-]{1,12}", clock, wait, failsafe, numbers, flags);
        (args, effects).prop_map(
            |(
                (domain, clock, wait, failsafe, n, (mlockall, poll_idle, no_injector, log)),
                effects,
            )| {
                PlantArgs {
                    domain,
                    clock,
                    log: log.map(PathBuf::from),
                    rate: n.0,
                    wait,
                    spin_margin_us: n.1,
                    duration: n.2,
                    fifo: n.3,
                    cpu: n.4,
                    mlockall,
                    poll_idle,
                    command_timeout: n.5,
                    failsafe,
                    takeover_ticks: n.6,
                    no_injector,
                    substeps: n.7,
                    effects,
                }
            },
        )
    }

    proptest! {
        #[test]
        fn any_arguments_parse_back_to_themselves(a in any_plant()) {
            prop_assert_eq!(parse(&a.to_args()).unwrap(), a);
        }
    }
}
