//! The built-in scenarios and their command line, defined once for every binary that offers
//! them: [`Preset`] (which scenario) and [`Param`] (its parameters, each with its help and its
//! default in [`Params::DEFAULT`]). Both command lines are built from these with clap's builder:
//!
//! - [`PresetArgs`], one `--scenario NAME` option and every parameter, as `bench run`,
//!   `bench cosim` and `bench lockstep` take them
//!   (`bench run --scenario hover-fault --rotor 1 --delta 0.4 --at 1 --duration 20`);
//! - [`PresetCommand`], one subcommand per preset taking only its own parameters, as
//!   `fault-injector` takes them (`fault-injector --domain D hover-fault --rotor 1 --delta 0.4
//!   --at 1`).
//!
//! ```
//! use fault_injector::preset::{Params, Preset};
//! let p = Params { delta: 0.6, ..Params::DEFAULT };
//! let s = Preset::HoverFault.scenario(&p).unwrap();
//! assert_eq!(s, fault_injector::Scenario::hover_fault(1, 0.6, 1.0, 20.0).unwrap());
//! ```

use crate::scenario::{Scenario, ScenarioError};
use clap::ArgMatches;
use clap::builder::{Arg, Command, EnumValueParser, PossibleValue};
use clap::error::ErrorKind;
use std::sync::OnceLock;

/// A built-in scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    Hover,
    HoverFault,
    Step,
    Intermittent,
}

/// The presets' names, as both command lines spell them.
pub const PRESETS: [&str; Preset::ALL.len()] = {
    let mut names = [""; Preset::ALL.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = Preset::ALL[i].name();
        i += 1;
    }
    names
};

impl Preset {
    pub const ALL: [Preset; 4] = [
        Preset::Hover,
        Preset::HoverFault,
        Preset::Step,
        Preset::Intermittent,
    ];

    /// The name on the command line: `hover`, `hover-fault`, `step`, `intermittent`.
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Hover => "hover",
            Preset::HoverFault => "hover-fault",
            Preset::Step => "step",
            Preset::Intermittent => "intermittent",
        }
    }

    /// The preset called `name`, if there is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// What the preset does and which case of the paper it is, in one line (the subcommand
    /// list of `fault-injector --help`, the values of `bench run --help`'s `--scenario`).
    pub fn about(self) -> &'static str {
        match self {
            Preset::Hover => "Hover at the origin, no fault (a schedule with no events)",
            Preset::HoverFault => {
                "From hover, rotor --rotor drops to --delta at --at s (the paper's 5.1: rotor 1 at 1 s, delta 0.8 down to 0.3)"
            }
            Preset::Step => "A 1 m step in X and Y at t = 0, no fault (the paper's Fig. 6)",
            Preset::Intermittent => {
                "The 1 m XY step, rotor --rotor at --delta for --from <= t < --to (the paper's 5.2: --rotor 2 --delta 0.5)"
            }
        }
    }

    /// [`Preset::about`] with the defaults spelled out (`fault-injector PRESET --help`).
    pub fn long_about(self) -> &'static str {
        match self {
            Preset::Hover => {
                "Hover at the origin for --duration s, no fault (a schedule with no events)."
            }
            Preset::HoverFault => {
                "From hover, rotor --rotor drops to --delta at --at s and stays there; by default rotor 1 to 0.4 at 1 s. The paper's section 5.1 (eq. 63) is rotor 1 from 1 s at delta 0.8, 0.6, 0.4, 0.35 and 0.3."
            }
            Preset::Step => "A 1 m step demand in X and Y at t = 0, no fault: the paper's Fig. 6.",
            Preset::Intermittent => {
                "The 1 m XY step, with rotor --rotor at --delta for --from <= t < --to; by default rotor 1 at 0.4 from 1 to 3 s. The paper's section 5.2 case (eq. 64) is rotor 2 at 0.5 from 1 to 3 s during the step: --rotor 2 --delta 0.5."
            }
        }
    }

    /// The parameters the preset uses, in the order its subcommand lists them.
    pub fn params(self) -> &'static [Param] {
        match self {
            Preset::Hover | Preset::Step => &[Param::Duration],
            Preset::HoverFault => &[Param::Rotor, Param::Delta, Param::At, Param::Duration],
            Preset::Intermittent => &[
                Param::Rotor,
                Param::Delta,
                Param::From,
                Param::To,
                Param::Duration,
            ],
        }
    }

    /// The scenario of this preset with parameters `p` (those it does not use are ignored).
    /// Events at or after the end of the run are not refused here: see
    /// [`Scenario::check_within_run`].
    pub fn scenario(self, p: &Params) -> Result<Scenario, ScenarioError> {
        match self {
            Preset::Hover => Scenario::hover(p.duration),
            Preset::HoverFault => Scenario::hover_fault(p.rotor, p.delta, p.at, p.duration),
            Preset::Step => Scenario::step(p.duration),
            Preset::Intermittent => {
                Scenario::intermittent(p.rotor, p.delta, p.from, p.to, p.duration)
            }
        }
    }
}

impl clap::ValueEnum for Preset {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }
    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()).help(self.about()))
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One parameter of the presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Param {
    Rotor,
    Delta,
    At,
    From,
    To,
    Duration,
}

/// The values of every parameter of the presets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Faulty rotor, 1-4.
    pub rotor: usize,
    /// Fraction of thrust and torque the faulty rotor keeps, in (0, 1] (eq. 20).
    pub delta: f64,
    /// When the hover fault starts, s.
    pub at: f64,
    /// When the intermittent fault starts, s.
    pub from: f64,
    /// When the intermittent fault ends, s.
    pub to: f64,
    /// Run length, s.
    pub duration: f64,
}

impl Params {
    /// The defaults of both command lines.
    pub const DEFAULT: Params = Params {
        rotor: 1,
        delta: 0.4,
        at: 1.0,
        from: 1.0,
        to: 3.0,
        duration: 20.0,
    };

    /// The parameters given in `m` (matches of arguments made by [`Param::arg`]), the
    /// defaults for those it does not define.
    pub fn from_matches(m: &ArgMatches) -> Self {
        let mut p = Self::DEFAULT;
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
}

impl Default for Params {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Param {
    pub const ALL: [Param; 6] = [
        Param::Rotor,
        Param::Delta,
        Param::At,
        Param::From,
        Param::To,
        Param::Duration,
    ];

    /// The option's name: `--rotor`, `--delta`, ...
    pub fn name(self) -> &'static str {
        match self {
            Param::Rotor => "rotor",
            Param::Delta => "delta",
            Param::At => "at",
            Param::From => "from",
            Param::To => "to",
            Param::Duration => "duration",
        }
    }

    /// The placeholder of the option's value in the help: `--rotor <ROTOR>`.
    fn value_name(self) -> &'static str {
        match self {
            Param::Rotor => "ROTOR",
            Param::Delta => "DELTA",
            Param::At => "AT",
            Param::From => "FROM",
            Param::To => "TO",
            Param::Duration => "DURATION",
        }
    }

    fn help(self) -> &'static str {
        match self {
            Param::Rotor => "Faulty rotor (1-4).",
            Param::Delta => {
                "Fraction of thrust and torque the faulty rotor keeps, in (0, 1] (eq. 20)."
            }
            Param::At => "When the fault starts (hover-fault), s.",
            Param::From => "When the fault starts (intermittent), s.",
            Param::To => "When the fault ends (intermittent), s.",
            Param::Duration => "Run length, s.",
        }
    }

    /// The value of this parameter in `p`, as the command line writes it.
    fn text(self, p: &Params) -> String {
        match self {
            Param::Rotor => p.rotor.to_string(),
            Param::Delta => p.delta.to_string(),
            Param::At => p.at.to_string(),
            Param::From => p.from.to_string(),
            Param::To => p.to.to_string(),
            Param::Duration => p.duration.to_string(),
        }
    }

    /// The default of [`Params::DEFAULT`] as text, made once (clap keeps a `&'static str`).
    fn default_text(self) -> &'static str {
        static TEXTS: OnceLock<Vec<String>> = OnceLock::new();
        let texts = TEXTS.get_or_init(|| {
            Param::ALL
                .iter()
                .map(|p| p.text(&Params::DEFAULT))
                .collect()
        });
        // `Param::ALL` lists the variants in declaration order.
        texts[self as usize].as_str()
    }

    /// The clap option of this parameter, with its help and default.
    pub fn arg(self) -> Arg {
        let a = Arg::new(self.name())
            .long(self.name())
            .value_name(self.value_name())
            .help(self.help())
            .default_value(self.default_text());
        match self {
            Param::Rotor => a.value_parser(clap::value_parser!(usize)),
            _ => a
                .value_parser(clap::value_parser!(f64))
                .allow_negative_numbers(true),
        }
    }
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
            .value_parser(EnumValueParser::<Preset>::new())
            .default_value(Preset::HoverFault.name());
        cmd.arg(scenario).args(Param::ALL.map(Param::arg))
    }
    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl clap::FromArgMatches for PresetArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let preset = m
            .try_get_one::<Preset>(SCENARIO)
            .ok()
            .flatten()
            .copied()
            .ok_or_else(|| {
                clap::Error::raw(ErrorKind::MissingRequiredArgument, "no --scenario given")
            })?;
        Ok(Self {
            preset,
            params: Params::from_matches(m),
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
                .args(p.params().iter().map(|a| a.arg()));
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
            params: Params::from_matches(sub),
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
