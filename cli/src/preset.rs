//! The scenario presets on the command line ([`quad_engine::scenario::preset`] is their one
//! definition): [`PresetArgs`], one `--scenario NAME` option and every parameter, as `bench
//! run`, `bench cosim` and `bench lockstep` take them (`bench run --scenario hover-fault --rotor
//! 1 --delta 0.4 --at 1 --duration 20`); [`PresetCommand`], one subcommand per preset taking
//! only its own parameters, as `fault-injector` takes them (`fault-injector --domain D
//! hover-fault --rotor 1 --delta 0.4 --at 1`).

use clap::ArgMatches;
use clap::builder::{Arg, Command, PossibleValue, PossibleValuesParser};
use clap::error::ErrorKind;
use quad_engine::scenario::preset::{PRESETS, Param, Params, Preset};
use quad_engine::scenario::{Scenario, ScenarioError};

/// The values `--scenario` takes: the presets' names, each with its one-line description.
fn preset_parser() -> PossibleValuesParser {
    PossibleValuesParser::new(Preset::ALL.map(|p| PossibleValue::new(p.name()).help(p.about())))
}

/// The clap option of parameter `p`, with its help and default.
pub fn param_arg(p: Param) -> Arg {
    let a = Arg::new(p.name())
        .long(p.name())
        .value_name(p.value_name())
        .help(p.help())
        .default_value(p.default_text());
    match p {
        Param::Rotor => a.value_parser(clap::value_parser!(usize)),
        _ => a
            .value_parser(clap::value_parser!(f64))
            .allow_negative_numbers(true),
    }
}

/// The parameters given in `m` (matches of arguments made by [`param_arg`]), the defaults for
/// those it does not define.
pub fn params_from(m: &ArgMatches) -> Params {
    let mut p = Params::DEFAULT;
    let f64_of = |param: Param| m.try_get_one::<f64>(param.name()).ok().flatten().copied();
    if let Some(r) = m.try_get_one::<usize>(Param::Rotor.name()).ok().flatten() {
        p.rotor = *r;
    }
    for (param, field) in [
        (Param::Delta, &mut p.delta),
        (Param::At, &mut p.at),
        (Param::From, &mut p.from),
        (Param::To, &mut p.to),
        (Param::Duration, &mut p.duration),
    ] {
        if let Some(v) = f64_of(param) {
            *field = v;
        }
    }
    p
}

/// `--scenario NAME` and every parameter, for a command that takes one preset among its
/// options (`bench run`, `bench cosim`, `bench lockstep`): flatten it into a clap derive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PresetArgs {
    pub preset: Preset,
    pub params: Params,
}

/// The id of the `--scenario` option of [`PresetArgs`].
const SCENARIO: &str = "scenario";

impl PresetArgs {
    /// The ids of its options (`scenario`, `rotor`, ...), for an option that excludes them.
    pub fn arg_ids() -> impl Iterator<Item = &'static str> {
        std::iter::once(SCENARIO).chain(Param::ALL.map(Param::name))
    }

    /// The scenario these arguments name (see [`Preset::scenario`]).
    pub fn scenario(&self) -> Result<Scenario, ScenarioError> {
        self.preset.scenario(&self.params)
    }
}

impl clap::Args for PresetArgs {
    fn augment_args(cmd: Command) -> Command {
        let scenario = Arg::new(SCENARIO)
            .long(SCENARIO)
            .value_name("SCENARIO")
            .help("Scenario preset.")
            .value_parser(preset_parser())
            .default_value(Preset::HoverFault.name());
        cmd.arg(scenario).args(Param::ALL.map(param_arg))
    }
    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl clap::FromArgMatches for PresetArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let preset = m
            .try_get_one::<String>(SCENARIO)
            .ok()
            .flatten()
            .and_then(|name| Preset::from_name(name))
            .ok_or_else(|| {
                clap::Error::raw(ErrorKind::MissingRequiredArgument, "no --scenario given")
            })?;
        Ok(Self {
            preset,
            params: params_from(m),
        })
    }
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

/// One subcommand per preset, each taking only its own parameters (`fault-injector
/// hover-fault --rotor 1 --delta 0.4 --at 1`): flatten it into a clap derive's subcommands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PresetCommand {
    pub preset: Preset,
    pub params: Params,
}

impl PresetCommand {
    /// The scenario of this subcommand (see [`Preset::scenario`]).
    pub fn scenario(&self) -> Result<Scenario, ScenarioError> {
        self.preset.scenario(&self.params)
    }
}

impl clap::Subcommand for PresetCommand {
    fn augment_subcommands(mut cmd: Command) -> Command {
        for p in Preset::ALL {
            let sub = Command::new(p.name())
                .about(p.about())
                .long_about(p.long_about())
                .args(p.params().iter().map(|a| param_arg(*a)));
            cmd = cmd.subcommand(sub);
        }
        cmd
    }
    fn augment_subcommands_for_update(cmd: Command) -> Command {
        Self::augment_subcommands(cmd)
    }
    fn has_subcommand(name: &str) -> bool {
        Preset::from_name(name).is_some()
    }
}

impl clap::FromArgMatches for PresetCommand {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let Some((name, sub)) = m.subcommand() else {
            return Err(clap::Error::raw(
                ErrorKind::MissingSubcommand,
                format!("no preset given (one of {})", PRESETS.join(", ")),
            ));
        };
        let preset = Preset::from_name(name).ok_or_else(|| {
            clap::Error::raw(
                ErrorKind::InvalidSubcommand,
                format!(
                    "unknown preset '{name}' (expected one of {})",
                    PRESETS.join(", ")
                ),
            )
        })?;
        Ok(Self {
            preset,
            params: params_from(sub),
        })
    }
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args, FromArgMatches, Subcommand};

    fn args(words: &[&str]) -> Result<PresetArgs, clap::Error> {
        let cmd = PresetArgs::augment_args(Command::new("bench"));
        PresetArgs::from_arg_matches(&cmd.try_get_matches_from(words)?)
    }

    fn command(words: &[&str]) -> Result<PresetCommand, clap::Error> {
        let cmd = PresetCommand::augment_subcommands(Command::new("fault-injector"));
        PresetCommand::from_arg_matches(&cmd.try_get_matches_from(words)?)
    }

    #[test]
    fn both_command_lines_give_the_same_scenarios() {
        let cases: [(&[&str], &[&str], Scenario); 4] = [
            (
                &["--scenario", "hover", "--duration", "5"],
                &["hover", "--duration", "5"],
                Scenario::hover(5.0).unwrap(),
            ),
            (
                &["--delta", "0.6", "--at", "0.5", "--duration", "4"],
                &[
                    "hover-fault",
                    "--delta",
                    "0.6",
                    "--at",
                    "0.5",
                    "--duration",
                    "4",
                ],
                Scenario::hover_fault(1, 0.6, 0.5, 4.0).unwrap(),
            ),
            (
                &["--scenario", "step"],
                &["step"],
                Scenario::step(20.0).unwrap(),
            ),
            (
                &[
                    "--scenario",
                    "intermittent",
                    "--rotor",
                    "2",
                    "--delta",
                    "0.5",
                ],
                &["intermittent", "--rotor", "2", "--delta", "0.5"],
                Scenario::intermittent(2, 0.5, 1.0, 3.0, 20.0).unwrap(),
            ),
        ];
        for (bench, injector, want) in cases {
            let b = args(&[&["bench"], bench].concat()).unwrap();
            let i = command(&[&["fault-injector"], injector].concat()).unwrap();
            assert_eq!(b.scenario().unwrap(), want, "{bench:?}");
            assert_eq!(i.scenario().unwrap(), want, "{injector:?}");
        }
    }

    #[test]
    fn the_defaults_are_params_default_on_both_command_lines() {
        let b = args(&["bench"]).unwrap();
        assert_eq!(b.preset, Preset::HoverFault);
        assert_eq!(b.params, Params::DEFAULT);
        let i = command(&["fault-injector", "intermittent"]).unwrap();
        assert_eq!(i.params, Params::DEFAULT);
        // Negative numbers reach the scenario's checks, which name them.
        let b = args(&["bench", "--at", "-1"]).unwrap();
        assert_eq!(b.params.at, -1.0);
        assert_eq!(b.scenario(), Err(ScenarioError::Time(-1.0)));
    }

    #[test]
    fn a_subcommand_takes_only_its_own_parameters() {
        let e = command(&["fault-injector", "hover", "--rotor", "2"]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::UnknownArgument, "{e}");
        assert!(e.to_string().contains("--rotor"), "{e}");
        let e = command(&["fault-injector", "hover-fault", "--delta", "x"]).unwrap_err();
        assert!(e.to_string().contains("--delta"), "{e}");
        let e = args(&["bench", "--scenario", "spiral"]).unwrap_err();
        assert!(e.to_string().contains("spiral"), "{e}");
        let e = command(&["fault-injector"]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::MissingSubcommand, "{e}");
        assert!(PresetCommand::has_subcommand("step"));
        assert!(!PresetCommand::has_subcommand("scenario"));
    }

    #[test]
    fn the_help_says_what_each_preset_does_and_what_the_paper_ran() {
        let cmd = PresetCommand::augment_subcommands(Command::new("fault-injector"));
        let about = |name: &str| {
            cmd.find_subcommand(name)
                .and_then(|c| c.get_long_about())
                .map(|a| a.to_string())
                .unwrap_or_default()
        };
        let i = about("intermittent");
        assert!(
            i.contains("rotor 1 at 0.4 from 1 to 3 s")
                && i.contains("section 5.2 case (eq. 64) is rotor 2 at 0.5 from 1 to 3 s"),
            "{i}"
        );
        let short = Preset::Intermittent.about();
        assert!(
            short.contains("the paper's 5.2: --rotor 2 --delta 0.5"),
            "{short}"
        );
        assert!(about("hover-fault").contains("section 5.1"));
        assert_eq!(
            PRESETS,
            ["hover", "hover-fault", "step", "intermittent"],
            "the names users type"
        );
        for (i, p) in Param::ALL.into_iter().enumerate() {
            assert_eq!(p as usize, i, "{p:?}: Param::ALL is in declaration order");
        }
        assert_eq!(Param::Rotor.default_text(), "1");
        assert_eq!(Param::Delta.default_text(), "0.4");
        assert_eq!(Param::Duration.default_text(), "20");
    }
}
