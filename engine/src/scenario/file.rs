//! Scenario files (TOML): a run length, timed rotor faults and timed reference changes.
//!
//! ```toml
//! name = "fault-and-step"   # optional
//! duration = 20.0           # s
//!
//! [[fault]]
//! at = 1.0                  # s (or `tick = 1000`)
//! rotor = 1                 # 1-4
//! delta = 0.4               # in (0, 1], eq. 20
//!
//! [[reference]]
//! at = 5.0
//! x = 1.0                   # m (NED); y, z in m and psi in rad default to 0
//! y = 1.0
//! ```
//!
//! Every error names the file's line and the field that is wrong. An event at or after the end
//! of the run (`at` >= `duration`, or `tick` >= the run's ticks) is refused, naming its `at` or
//! `tick`: it would never take effect.
//!
//! [`write`] is the inverse of [`parse`]: it writes every event by its `tick` and every number
//! in Rust's shortest round-trip form, so the file reads back to the same scenario bit for bit
//! (how a co-simulation hands its scenario to the fault-injector process).

use crate::scenario::{Scenario, ScenarioError, tick_of};
use crate::{InputError, Reference, check_delta, check_rotor};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Most events (faults plus reference changes) a file may hold: the most a schedule may.
pub const MAX_EVENTS: usize = crate::messages::MAX_SCHEDULE_EVENTS;

/// Why a scenario file was refused. Every variant names the file (`origin`, as given to
/// [`parse`], or the path given to [`load`]) and, where the text is at fault, the line and the
/// field, so `Display` is the complete one-line message, e.g.
/// `` scenario.toml: line 5, field `delta`: rotor fault delta must be in (0, 1] (eq. 20), got 1.5 ``.
///
/// Inner errors are part of the message and deliberately not exposed through `source()`, so
/// that an error chain printer (`anyhow`'s `{:#}`) does not print them twice.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioFileError {
    /// The file could not be read.
    #[error("cannot read scenario file {}: {error}", .path.display())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The text is not valid TOML, or does not have the scenario's shape (unknown field,
    /// missing `duration`, wrong type).
    #[error("{origin}: {}{message}", line_prefix(*.line))]
    Syntax {
        origin: String,
        line: Option<usize>,
        message: String,
    },
    /// A field has a value the scenario cannot use.
    #[error("{origin}: line {line}, field `{field}`: {problem}")]
    Field {
        origin: String,
        line: usize,
        field: &'static str,
        problem: FieldError,
    },
    /// A `[[fault]]` or `[[reference]]` entry gives both `at` and `tick`.
    #[error("{origin}: line {line}, {table}: give `at` (seconds) or `tick`, not both")]
    AtAndTick {
        origin: String,
        line: usize,
        table: &'static str,
    },
    /// A `[[fault]]` or `[[reference]]` entry gives neither `at` nor `tick`.
    #[error("{origin}: line {line}, {table}: missing field `at` (seconds) or `tick`")]
    MissingTime {
        origin: String,
        line: usize,
        table: &'static str,
    },
    /// The scenario refused an event.
    #[error("{origin}: {problem}")]
    Scenario {
        origin: String,
        problem: ScenarioError,
    },
    /// More than [`MAX_EVENTS`] events.
    #[error("{origin}: too many events ({count}), at most {max}")]
    TooManyEvents {
        origin: String,
        count: usize,
        max: usize,
    },
}

/// What is wrong with one field's value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FieldError {
    /// A time or duration the scenario refuses.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A bad rotor number or fault fraction.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A reference coordinate that is not finite or beyond 1e4.
    #[error("must be a finite number within 1e4, got {0}")]
    OutOfRange(f64),
}

impl ScenarioFileError {
    /// The 1-based line the error points at, when it points at one.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Syntax { line, .. } => *line,
            Self::Field { line, .. }
            | Self::AtAndTick { line, .. }
            | Self::MissingTime { line, .. } => Some(*line),
            Self::Read { .. } | Self::Scenario { .. } | Self::TooManyEvents { .. } => None,
        }
    }
}

fn line_prefix(line: Option<usize>) -> String {
    line.map(|l| format!("line {l}: ")).unwrap_or_default()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    duration: Spanned<f64>,
    #[serde(default)]
    fault: Vec<Spanned<FaultEntry>>,
    #[serde(default)]
    reference: Vec<Spanned<ReferenceEntry>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultEntry {
    at: Option<Spanned<f64>>,
    tick: Option<Spanned<u64>>,
    rotor: Spanned<i64>,
    delta: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceEntry {
    at: Option<Spanned<f64>>,
    tick: Option<Spanned<u64>>,
    x: Option<Spanned<f64>>,
    y: Option<Spanned<f64>>,
    z: Option<Spanned<f64>>,
    psi: Option<Spanned<f64>>,
}

fn line_of(text: &str, span: &Range<usize>) -> usize {
    text[..span.start.min(text.len())].matches('\n').count() + 1
}

/// The text being parsed and the name it goes by in errors.
struct Source<'a> {
    text: &'a str,
    origin: &'a str,
}

impl Source<'_> {
    fn field(
        &self,
        span: &Range<usize>,
        field: &'static str,
        problem: impl Into<FieldError>,
    ) -> ScenarioFileError {
        ScenarioFileError::Field {
            origin: self.origin.to_string(),
            line: line_of(self.text, span),
            field,
            problem: problem.into(),
        }
    }

    fn at_tick(
        &self,
        whole: &Range<usize>,
        at: &Option<Spanned<f64>>,
        tick: &Option<Spanned<u64>>,
        table: &'static str,
    ) -> Result<u64, ScenarioFileError> {
        match (at, tick) {
            (Some(a), None) => tick_of(*a.get_ref()).map_err(|e| self.field(&a.span(), "at", e)),
            (None, Some(t)) => Ok(*t.get_ref()),
            (Some(a), Some(_)) => Err(ScenarioFileError::AtAndTick {
                origin: self.origin.to_string(),
                line: line_of(self.text, &a.span()),
                table,
            }),
            (None, None) => Err(ScenarioFileError::MissingTime {
                origin: self.origin.to_string(),
                line: line_of(self.text, whole),
                table,
            }),
        }
    }

    /// [`Self::at_tick`], refusing a tick at or after the end of a run of `duration_ticks`
    /// (the error names the `at` or `tick` line).
    fn tick_within(
        &self,
        whole: &Range<usize>,
        at: &Option<Spanned<f64>>,
        tick: &Option<Spanned<u64>>,
        table: &'static str,
        duration_ticks: u64,
    ) -> Result<u64, ScenarioFileError> {
        let t = self.at_tick(whole, at, tick, table)?;
        if t < duration_ticks {
            return Ok(t);
        }
        let (span, field) = match (at, tick) {
            (Some(a), _) => (a.span(), "at"),
            (None, Some(k)) => (k.span(), "tick"),
            (None, None) => (whole.clone(), "at"),
        };
        let what = if table == "[[fault]]" {
            "fault"
        } else {
            "reference change"
        };
        Err(self.field(
            &span,
            field,
            ScenarioError::AfterEnd {
                what,
                tick: t,
                duration_ticks,
            },
        ))
    }
}

/// Parses a scenario file's text. `origin` names the file in errors.
pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioFileError> {
    let src = Source { text, origin };
    let f: File = toml::from_str(text).map_err(|e| ScenarioFileError::Syntax {
        origin: origin.to_string(),
        line: e.span().map(|s| line_of(text, &s)),
        message: e.message().trim().to_string(),
    })?;
    let scenario_err = |problem| ScenarioFileError::Scenario {
        origin: origin.to_string(),
        problem,
    };
    let duration = *f.duration.get_ref();
    let mut s =
        Scenario::hover(duration).map_err(|e| src.field(&f.duration.span(), "duration", e))?;
    s.name = f.name.unwrap_or_else(|| "scenario".into());
    for entry in &f.fault {
        let whole = entry.span();
        let e = entry.get_ref();
        let tick = src.tick_within(&whole, &e.at, &e.tick, "[[fault]]", s.duration_ticks)?;
        let rotor = *e.rotor.get_ref();
        let r = usize::try_from(rotor).unwrap_or(0);
        check_rotor(r).map_err(|m| src.field(&e.rotor.span(), "rotor", m))?;
        check_delta(*e.delta.get_ref()).map_err(|m| src.field(&e.delta.span(), "delta", m))?;
        s.add_fault(tick, r, *e.delta.get_ref())
            .map_err(scenario_err)?;
    }
    for entry in &f.reference {
        let whole = entry.span();
        let e = entry.get_ref();
        let tick = src.tick_within(&whole, &e.at, &e.tick, "[[reference]]", s.duration_ticks)?;
        let mut r = [0.0; 4];
        for (i, (name, v)) in [("x", &e.x), ("y", &e.y), ("z", &e.z), ("psi", &e.psi)]
            .into_iter()
            .enumerate()
        {
            if let Some(v) = v {
                let val = *v.get_ref();
                if !val.is_finite() || val.abs() > 1e4 {
                    return Err(src.field(&v.span(), name, FieldError::OutOfRange(val)));
                }
                r[i] = val;
            }
        }
        s.add_reference(tick, Reference::from(r));
    }
    let count = s.faults.len() + s.references.len();
    if count > MAX_EVENTS {
        return Err(ScenarioFileError::TooManyEvents {
            origin: origin.to_string(),
            count,
            max: MAX_EVENTS,
        });
    }
    Ok(s)
}

/// Why a scenario could not be written as a file that reads back to it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The TOML serializer refused a value (a tick beyond TOML's 64-bit signed integers).
    #[error("cannot write scenario {name} as TOML: {message}")]
    Toml { name: String, message: String },
    /// The scenario's faults or reference changes are not in tick order, as
    /// [`Scenario::add_fault`] and [`Scenario::add_reference`] keep them: a file lists them in
    /// any order and reads back sorted, so it would not be the same scenario.
    #[error(
        "scenario {name}: its {what} are not in tick order, so a file would not read back the same"
    )]
    Unsorted { name: String, what: &'static str },
    /// The file would be refused when read back (an event at or after the end of the run, a bad
    /// rotor or delta, a reference coordinate beyond 1e4, too many events): the reader's
    /// message, naming the line and field, as `<name>.toml`.
    #[error("scenario {name} cannot be sent as a file: {problem}")]
    Unreadable {
        name: String,
        problem: ScenarioFileError,
    },
    /// The file reads back to another scenario (not expected after the checks above).
    #[error("scenario {name} does not read back the same from its file")]
    NotTheSame { name: String },
}

#[derive(Serialize)]
struct FileOut<'a> {
    name: &'a str,
    duration: f64,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    fault: Vec<FaultOut>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    reference: Vec<ReferenceOut>,
}

#[derive(Serialize)]
struct FaultOut {
    tick: u64,
    rotor: usize,
    delta: f64,
}

#[derive(Serialize)]
struct ReferenceOut {
    tick: u64,
    x: f64,
    y: f64,
    z: f64,
    psi: f64,
}

/// The scenario file of `s`: [`parse`] reads it back to `s`, bit for bit (every event by its
/// `tick`, every coordinate of a reference given, so that a `-0.0` stays one). Refuses, naming
/// what is wrong, a scenario no file can carry ([`WriteError`]): checked by reading the text
/// back before it is returned.
pub fn write(s: &Scenario) -> Result<String, WriteError> {
    let name = || s.name.clone();
    let sorted = |ticks: &mut dyn Iterator<Item = u64>, what| {
        let v: Vec<u64> = ticks.collect();
        match v.is_sorted() {
            true => Ok(()),
            false => Err(WriteError::Unsorted { name: name(), what }),
        }
    };
    sorted(&mut s.faults.iter().map(|e| e.tick), "faults")?;
    sorted(
        &mut s.references.iter().map(|e| e.tick),
        "reference changes",
    )?;
    let file = FileOut {
        name: &s.name,
        duration: s.duration_ticks as f64 / crate::TICKS_PER_SECOND as f64,
        fault: s
            .faults
            .iter()
            .map(|e| FaultOut {
                tick: e.tick,
                rotor: e.rotor + 1,
                delta: e.delta,
            })
            .collect(),
        reference: s
            .references
            .iter()
            .map(|e| {
                let [x, y, z, psi] = e.r.into();
                ReferenceOut {
                    tick: e.tick,
                    x,
                    y,
                    z,
                    psi,
                }
            })
            .collect(),
    };
    let text = toml::to_string(&file).map_err(|e| WriteError::Toml {
        name: name(),
        message: e.to_string().trim().to_string(),
    })?;
    let back =
        parse(&text, &format!("{}.toml", s.name)).map_err(|problem| WriteError::Unreadable {
            name: name(),
            problem,
        })?;
    if back != *s {
        return Err(WriteError::NotTheSame { name: name() });
    }
    Ok(text)
}

/// Reads and parses a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioFileError> {
    let text = std::fs::read_to_string(path).map_err(|error| ScenarioFileError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    parse(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::FaultEvent;
    use proptest::prelude::*;

    #[test]
    fn a_file_gives_the_same_scenario_as_the_preset() {
        let text = "name = \"intermittent\"\nduration = 20.0\n\n[[reference]]\nat = 0\nx = 1.0\ny = 1.0\n\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = 0.4\n\n[[fault]]\ntick = 3000\nrotor = 1\ndelta = 1.0\n";
        let s = parse(text, "t.toml").unwrap();
        let p = Scenario::intermittent(1, 0.4, 1.0, 3.0, 20.0).unwrap();
        assert_eq!(s, p);
    }

    #[test]
    fn errors_name_the_line_and_field() {
        let e = parse(
            "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = 1.5\n",
            "f.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 5") && e.contains("`delta`"), "{e}");
        let e = parse(
            "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 7\ndelta = 0.5\n",
            "f.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 4") && e.contains("`rotor`"), "{e}");
        let e = parse(
            "duration = 5.0\n[[fault]]\nrotor = 1\ndelta = 0.5\n",
            "f.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 2") && e.contains("`at`"), "{e}");
        let e = parse(
            "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = \"x\"\n",
            "f.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 5"), "{e}");
        let e = parse("duration = 5.0\nbogus = 1\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("bogus"), "{e}");
        let e = parse("duration = -1\n", "f.toml").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("`duration`"), "{e}");
        let e = parse("duration = 5.0\n[[reference]]\nat = 1\nx = nan\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("`x`"), "{e}");
        assert!(!e.contains('\n'));
    }

    #[test]
    fn errors_are_typed_and_keep_their_exact_text() {
        let e = parse(
            "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = 1.5\n",
            "scenario.toml",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "scenario.toml: line 5, field `delta`: rotor fault delta must be in (0, 1] (eq. 20), got 1.5"
        );
        assert!(matches!(
            e,
            ScenarioFileError::Field {
                line: 5,
                field: "delta",
                problem: FieldError::Input(InputError::Delta(d)),
                ..
            } if d == 1.5
        ));
        assert_eq!(e.line(), Some(5));

        let e = parse(
            "duration = 5.0\n[[fault]]\nat = -1\nrotor = 2\ndelta = 0.5\n",
            "a.toml",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.toml: line 3, field `at`: time must be a finite number of seconds >= 0, got -1"
        );
        let e = parse(
            "duration = 5.0\n[[reference]]\nat = 1.0\ntick = 3\n",
            "a.toml",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.toml: line 3, [[reference]]: give `at` (seconds) or `tick`, not both"
        );
        assert!(matches!(
            e,
            ScenarioFileError::AtAndTick {
                line: 3,
                table: "[[reference]]",
                ..
            }
        ));
        let e = parse("duration = 0.0001\n", "a.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.toml: line 1, field `duration`: duration must be at least one tick (1 ms), got 0.0001 s"
        );
        let e = parse("name = 3\nduration = 1.0\n", "a.toml").unwrap_err();
        assert!(
            matches!(e, ScenarioFileError::Syntax { line: Some(1), .. }),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("a.toml: line 1: "), "{e}");
        let e = parse("name = \"no duration\"\n", "a.toml").unwrap_err();
        assert!(matches!(e, ScenarioFileError::Syntax { .. }), "{e:?}");
        assert!(e.to_string().contains("duration"), "{e}");
    }

    #[test]
    fn events_at_or_after_the_end_name_their_line_and_field() {
        let e = parse(
            "duration = 20.0\n[[fault]]\nat = 30.0\nrotor = 1\ndelta = 0.4\n",
            "late.toml",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "late.toml: line 3, field `at`: fault at tick 30000 (t = 30 s) is at or after the end of the run (duration 20 s, last tick 19999)"
        );
        assert!(matches!(
            e,
            ScenarioFileError::Field {
                line: 3,
                field: "at",
                problem: FieldError::Scenario(ScenarioError::AfterEnd { tick: 30_000, .. }),
                ..
            }
        ));
        let e = parse(
            "duration = 2.0\n\n[[reference]]\nx = 1.0\ntick = 2000\n",
            "late.toml",
        )
        .unwrap_err();
        assert_eq!(e.line(), Some(5));
        assert!(
            e.to_string()
                .contains("field `tick`: reference change at tick 2000"),
            "{e}"
        );
        // The last tick of the run is still in it.
        let s = parse(
            "duration = 2.0\n[[reference]]\ntick = 1999\nx = 1.0\n",
            "ok.toml",
        )
        .unwrap();
        assert_eq!(s.references[0].tick, 1999);
    }

    #[test]
    fn too_many_events_are_refused() {
        let mut text = String::from("duration = 5.0\n");
        for k in 0..=MAX_EVENTS {
            text.push_str(&format!("[[reference]]\ntick = {k}\nx = 1.0\n"));
        }
        let e = parse(&text, "big.toml").unwrap_err();
        assert!(
            matches!(e, ScenarioFileError::TooManyEvents { count, max, .. } if count == MAX_EVENTS + 1 && max == MAX_EVENTS),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "big.toml: too many events (1001), at most 1000"
        );
    }

    /// Every number of `s` as bits, so that `-0.0` and `0.0` differ.
    fn bits(s: &Scenario) -> Vec<u64> {
        let mut v = vec![s.duration_ticks];
        for f in &s.faults {
            v.extend([f.tick, f.rotor as u64, f.delta.to_bits()]);
        }
        for r in &s.references {
            v.push(r.tick);
            v.extend(r.r.iter().map(|c| c.to_bits()));
        }
        v
    }

    fn assert_reads_back(s: &Scenario) {
        let text = write(s).unwrap();
        let back = parse(&text, "w.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(&back, s, "{text}");
        assert_eq!(bits(&back), bits(s), "{text}");
    }

    #[test]
    fn every_preset_reads_back_from_its_file_bit_for_bit() {
        use crate::scenario::preset::{Params, Preset};
        for p in Preset::ALL {
            for params in [
                Params::DEFAULT,
                Params {
                    rotor: 2,
                    delta: 0.35,
                    at: 0.001,
                    from: 0.1234,
                    to: 9.87654,
                    duration: 10.0,
                },
            ] {
                assert_reads_back(&p.scenario(&params).unwrap());
            }
        }
        let text = write(&Scenario::hover_fault(1, 0.4, 1.0, 20.0).unwrap()).unwrap();
        assert_eq!(
            text,
            "name = \"hover-fault\"\nduration = 20.0\n\n[[fault]]\ntick = 1000\nrotor = 1\ndelta = 0.4\n"
        );
    }

    #[test]
    fn a_scenario_no_file_can_carry_is_refused_by_name() {
        let late = Scenario::hover_fault(1, 0.4, 30.0, 20.0).unwrap();
        let e = write(&late).unwrap_err();
        assert!(matches!(e, WriteError::Unreadable { .. }), "{e:?}");
        assert_eq!(
            e.to_string(),
            "scenario hover-fault cannot be sent as a file: hover-fault.toml: line 5, field `tick`: fault at tick 30000 (t = 30 s) is at or after the end of the run (duration 20 s, last tick 19999)"
        );
        let mut unsorted = Scenario::hover(5.0).unwrap();
        unsorted.add_fault(2000, 1, 0.5).unwrap();
        unsorted.faults.push(FaultEvent {
            tick: 1000,
            rotor: 0,
            delta: 1.0,
        });
        assert_eq!(
            write(&unsorted).unwrap_err().to_string(),
            "scenario hover: its faults are not in tick order, so a file would not read back the same"
        );
        let mut far = Scenario::hover(1.0).unwrap();
        far.add_reference(0, Reference::new(f64::NAN, 0.0, 0.0, 0.0));
        let e = write(&far).unwrap_err().to_string();
        assert!(e.contains("field `x`") && e.contains("NaN"), "{e}");
    }

    fn unit() -> impl Strategy<Value = f64> {
        // Every double in (0, 1] the eq. 20 check accepts, down to the smallest ones.
        prop_oneof![
            (1u64..=1 << 53).prop_map(|k| k as f64 / (1u64 << 53) as f64),
            (1u64..u64::MAX)
                .prop_map(|b| f64::from_bits(b >> 2))
                .prop_filter("in (0, 1]", |d| *d > 0.0 && *d <= 1.0),
            Just(1.0),
        ]
    }

    fn coordinate() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(-0.0),
            Just(0.0),
            -1e4..=1e4f64,
            Just(1e-300),
            Just(-1.0 / 3.0)
        ]
    }

    proptest::proptest! {
        #[test]
        fn random_scenarios_read_back_from_their_file_bit_for_bit(
            name in "[a-z0-9 \"\\\\-]{0,16}",
            duration_ticks in 1u64..10_000_000,
            faults in proptest::collection::vec((0.0..1.0f64, 1usize..=4, unit()), 0..12),
            refs in proptest::collection::vec((0.0..1.0f64, [coordinate(), coordinate(), coordinate(), coordinate()]), 0..12),
        ) {
            let mut s = Scenario::hover(crate::Tick(duration_ticks).seconds()).unwrap();
            s.name = name;
            let tick = |f: f64| ((f * duration_ticks as f64) as u64).min(duration_ticks - 1);
            for (at, rotor, delta) in faults {
                s.add_fault(tick(at), rotor, delta).unwrap();
            }
            for (at, r) in refs {
                s.add_reference(tick(at), Reference::from(r));
            }
            assert_reads_back(&s);
        }
    }

    #[test]
    fn an_unreadable_file_is_named() {
        let path = std::env::temp_dir().join(format!("fi-missing-{}.toml", std::process::id()));
        let e = load(&path).unwrap_err();
        assert!(matches!(e, ScenarioFileError::Read { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("cannot read scenario file {}: ", path.display())),
            "{msg}"
        );
    }
}
