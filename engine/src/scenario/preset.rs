//! The built-in scenarios, defined once for every command line and binding that offers them:
//! [`Preset`] (which scenario, with its one-line and long descriptions) and [`Param`] (its
//! parameters, each with its name, help and default in [`Params::DEFAULT`]). `quad-cli` builds
//! both command lines from these (`bench run --scenario hover-fault --rotor 1 --delta 0.4`, and
//! one subcommand per preset for `fault-injector`), the Python package its keyword arguments.
//!
//! ```
//! use quad_engine::scenario::preset::{Params, Preset};
//! let p = Params { delta: 0.6, ..Params::DEFAULT };
//! let s = Preset::HoverFault.scenario(&p).unwrap();
//! assert_eq!(s, quad_engine::scenario::Scenario::hover_fault(1, 0.6, 1.0, 20.0).unwrap());
//! ```

use crate::scenario::{Scenario, ScenarioError};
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
    pub fn value_name(self) -> &'static str {
        match self {
            Param::Rotor => "ROTOR",
            Param::Delta => "DELTA",
            Param::At => "AT",
            Param::From => "FROM",
            Param::To => "TO",
            Param::Duration => "DURATION",
        }
    }

    pub fn help(self) -> &'static str {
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
    pub fn text(self, p: &Params) -> String {
        match self {
            Param::Rotor => p.rotor.to_string(),
            Param::Delta => p.delta.to_string(),
            Param::At => p.at.to_string(),
            Param::From => p.from.to_string(),
            Param::To => p.to.to_string(),
            Param::Duration => p.duration.to_string(),
        }
    }

    /// The default of [`Params::DEFAULT`] as text, made once (a command line keeps a `&'static str`).
    pub fn default_text(self) -> &'static str {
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
}
