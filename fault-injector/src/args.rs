//! The `fault-injector` command line as a type: [`InjectorArgs`] is what the binary parses and
//! what every launcher (`quad_cosim`'s session, `bench`, the tests) fills in;
//! [`InjectorArgs::to_args`] is the argument list that parses back to the same value.
//!
//! ```
//! use clap::Parser;
//! use fault_injector::args::{InjectorArgs, InjectorCommand};
//! let a = InjectorArgs::new("quad", InjectorCommand::status(30.0));
//! let argv = [vec!["fault-injector".to_string()], a.to_args()].concat();
//! assert_eq!(InjectorArgs::try_parse_from(argv).unwrap(), a);
//! ```

use clap::{Parser, Subcommand};
use quad_cli::preset::PresetCommand;
use quad_wire::ipc::DEFAULT_DOMAIN;
use std::path::PathBuf;

/// The default of `set --timeout` and `reference --timeout`, s.
pub const DEFAULT_EVENT_TIMEOUT: f64 = 10.0;
/// The default of `status --timeout`, s.
pub const DEFAULT_STATUS_TIMEOUT: f64 = 2.0;

/// Rotor faults and reference changes for the plant of a domain.
#[derive(Clone, Debug, PartialEq, Parser)]
#[command(
    name = "fault-injector",
    version,
    about,
    after_help = "Examples:\n  fault-injector --domain quad hover-fault --rotor 1 --delta 0.4 --at 1\n  fault-injector --domain quad scenario my-run.toml\n  fault-injector --domain quad set --rotor 2 --delta 0.5"
)]
pub struct InjectorArgs {
    /// Domain: every service is named quad/<domain>/...
    #[arg(long, default_value = DEFAULT_DOMAIN, global = true)]
    pub domain: String,
    #[command(subcommand)]
    pub command: InjectorCommand,
}

/// The `fault-injector` subcommands.
#[derive(Clone, Debug, PartialEq, Subcommand)]
pub enum InjectorCommand {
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
        #[arg(long, default_value_t = DEFAULT_EVENT_TIMEOUT, allow_negative_numbers = true)]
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
        #[arg(long, default_value_t = DEFAULT_EVENT_TIMEOUT, allow_negative_numbers = true)]
        timeout: f64,
    },
    /// Print the running plant's fault state.
    Status {
        /// Give up after this many seconds without a running plant.
        #[arg(long, default_value_t = DEFAULT_STATUS_TIMEOUT, allow_negative_numbers = true)]
        timeout: f64,
    },
}

/// `--name=value` for an `f64` option unless it is at `default` (bit for bit, so -0 is
/// written).
fn unless_default(a: &mut Vec<String>, name: &str, v: f64, default: f64) {
    if v.to_bits() != default.to_bits() {
        a.push(format!("--{name}={v}"));
    }
}

impl InjectorCommand {
    /// `set --rotor R --delta D` at the next tick, the default timeout.
    pub fn set(rotor: usize, delta: f64) -> Self {
        Self::Set {
            rotor,
            delta,
            at_tick: None,
            timeout: DEFAULT_EVENT_TIMEOUT,
        }
    }

    /// `reference` to `[x, y, z, psi]` at the next tick, the default timeout.
    pub fn reference([x, y, z, psi]: [f64; 4]) -> Self {
        Self::Reference {
            x,
            y,
            z,
            psi,
            at_tick: None,
            timeout: DEFAULT_EVENT_TIMEOUT,
        }
    }

    /// `status --timeout S`.
    pub fn status(timeout: f64) -> Self {
        Self::Status { timeout }
    }

    /// The subcommand and its options. A preset writes the parameters it takes (its others
    /// are not on its command line: they parse to [`quad_engine::scenario::preset::Params::DEFAULT`]'s).
    pub fn to_args(&self) -> Vec<String> {
        match self {
            Self::Preset(p) => {
                let mut a = vec![p.preset.name().to_string()];
                a.extend(
                    p.preset
                        .params()
                        .iter()
                        .map(|q| format!("--{}={}", q.name(), q.text(&p.params))),
                );
                a
            }
            Self::Scenario { file } => {
                vec![
                    "scenario".to_string(),
                    "--".into(),
                    file.display().to_string(),
                ]
            }
            Self::Set {
                rotor,
                delta,
                at_tick,
                timeout,
            } => {
                let mut a = vec![
                    "set".to_string(),
                    format!("--rotor={rotor}"),
                    format!("--delta={delta}"),
                ];
                a.extend(at_tick.map(|t| format!("--at-tick={t}")));
                unless_default(&mut a, "timeout", *timeout, DEFAULT_EVENT_TIMEOUT);
                a
            }
            Self::Reference {
                x,
                y,
                z,
                psi,
                at_tick,
                timeout,
            } => {
                let mut a = vec!["reference".to_string()];
                for (name, v) in [("x", x), ("y", y), ("z", z), ("psi", psi)] {
                    unless_default(&mut a, name, *v, 0.0);
                }
                a.extend(at_tick.map(|t| format!("--at-tick={t}")));
                unless_default(&mut a, "timeout", *timeout, DEFAULT_EVENT_TIMEOUT);
                a
            }
            Self::Status { timeout } => {
                let mut a = vec!["status".to_string()];
                unless_default(&mut a, "timeout", *timeout, DEFAULT_STATUS_TIMEOUT);
                a
            }
        }
    }
}

impl InjectorArgs {
    pub fn new(domain: &str, command: InjectorCommand) -> Self {
        Self {
            domain: domain.into(),
            command,
        }
    }

    /// `--domain D`, then the subcommand and its options.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec![format!("--domain={}", self.domain)];
        a.extend(self.command.to_args());
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quad_engine::scenario::preset::{Param, Params, Preset};

    fn parse(args: &[String]) -> InjectorArgs {
        let argv = std::iter::once("fault-injector".to_string()).chain(args.iter().cloned());
        InjectorArgs::try_parse_from(argv).unwrap()
    }

    fn round_trips(command: InjectorCommand) {
        let a = InjectorArgs::new("d-1", command);
        assert_eq!(parse(&a.to_args()), a, "{:?}", a.to_args());
    }

    #[test]
    fn every_preset_round_trips_with_each_of_its_parameters_changed() {
        let away = Params {
            rotor: 3,
            delta: -0.25,
            at: 2.5,
            from: 1.5,
            to: 7.25,
            duration: 12.0,
        };
        for preset in Preset::ALL {
            let defaults = PresetCommand {
                preset,
                params: Params::DEFAULT,
            };
            round_trips(InjectorCommand::Preset(defaults));
            for param in preset.params() {
                let mut p = Params::DEFAULT;
                match param {
                    Param::Rotor => p.rotor = away.rotor,
                    Param::Delta => p.delta = away.delta,
                    Param::At => p.at = away.at,
                    Param::From => p.from = away.from,
                    Param::To => p.to = away.to,
                    Param::Duration => p.duration = away.duration,
                }
                assert_ne!(p, Params::DEFAULT, "{}", param.name());
                round_trips(InjectorCommand::Preset(PresetCommand { preset, params: p }));
            }
        }
    }

    #[test]
    fn the_live_commands_round_trip_at_defaults_and_with_every_option() {
        round_trips(InjectorCommand::set(2, 0.5));
        round_trips(InjectorCommand::Set {
            rotor: 1,
            delta: -1.5,
            at_tick: Some(8000),
            timeout: 0.25,
        });
        round_trips(InjectorCommand::reference([0.0; 4]));
        round_trips(InjectorCommand::reference([1.0, -2.0, -0.5, 0.125]));
        round_trips(InjectorCommand::Reference {
            x: 0.0,
            y: -0.0,
            z: 3.0,
            psi: 0.0,
            at_tick: Some(5),
            timeout: 30.0,
        });
        round_trips(InjectorCommand::status(DEFAULT_STATUS_TIMEOUT));
        round_trips(InjectorCommand::status(30.0));
        round_trips(InjectorCommand::Scenario {
            file: "/tmp/a run/-x.toml".into(),
        });
        let words = ["fault-injector", "status", "--domain", "quad"];
        assert_eq!(
            InjectorArgs::try_parse_from(words).unwrap(),
            InjectorArgs::new("quad", InjectorCommand::status(DEFAULT_STATUS_TIMEOUT))
        );
        assert_eq!(
            InjectorArgs::new("quad", InjectorCommand::status(2.0)).to_args(),
            ["--domain=quad", "status"]
        );
    }
}
