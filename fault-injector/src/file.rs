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
//! Every error names the file's line and the field that is wrong.

use crate::scenario::{Scenario, tick_of};
use quad_wire::{Reference, check_delta, check_rotor};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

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

fn at_tick(
    text: &str,
    whole: &Range<usize>,
    at: &Option<Spanned<f64>>,
    tick: &Option<Spanned<u64>>,
    what: &str,
) -> Result<u64, String> {
    match (at, tick) {
        (Some(a), None) => tick_of(*a.get_ref())
            .map_err(|e| format!("line {}, field `at`: {e}", line_of(text, &a.span()))),
        (None, Some(t)) => Ok(*t.get_ref()),
        (Some(a), Some(_)) => Err(format!(
            "line {}, {what}: give `at` (seconds) or `tick`, not both",
            line_of(text, &a.span())
        )),
        (None, None) => Err(format!(
            "line {}, {what}: missing field `at` (seconds) or `tick`",
            line_of(text, whole)
        )),
    }
}

/// Parses a scenario file's text. `origin` names the file in errors.
pub fn parse(text: &str, origin: &str) -> Result<Scenario, String> {
    let f: File = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, &s));
        match line {
            Some(l) => format!("{origin}: line {l}: {}", e.message().trim()),
            None => format!("{origin}: {}", e.message().trim()),
        }
    })?;
    let err = |m: String| format!("{origin}: {m}");
    let duration = *f.duration.get_ref();
    let mut s = Scenario::hover(duration).map_err(|e| {
        err(format!(
            "line {}, field `duration`: {e}",
            line_of(text, &f.duration.span())
        ))
    })?;
    s.name = f.name.unwrap_or_else(|| "scenario".into());
    for entry in &f.fault {
        let whole = entry.span();
        let e = entry.get_ref();
        let tick = at_tick(text, &whole, &e.at, &e.tick, "[[fault]]").map_err(err)?;
        let rotor = *e.rotor.get_ref();
        let r = usize::try_from(rotor).unwrap_or(0);
        check_rotor(r).map_err(|m| {
            err(format!(
                "line {}, field `rotor`: {m}",
                line_of(text, &e.rotor.span())
            ))
        })?;
        check_delta(*e.delta.get_ref()).map_err(|m| {
            err(format!(
                "line {}, field `delta`: {m}",
                line_of(text, &e.delta.span())
            ))
        })?;
        s.add_fault(tick, r, *e.delta.get_ref()).map_err(err)?;
    }
    for entry in &f.reference {
        let whole = entry.span();
        let e = entry.get_ref();
        let tick = at_tick(text, &whole, &e.at, &e.tick, "[[reference]]").map_err(err)?;
        let mut r = [0.0; 4];
        for (i, (name, v)) in [("x", &e.x), ("y", &e.y), ("z", &e.z), ("psi", &e.psi)]
            .into_iter()
            .enumerate()
        {
            if let Some(v) = v {
                let val = *v.get_ref();
                if !val.is_finite() || val.abs() > 1e4 {
                    return Err(err(format!(
                        "line {}, field `{name}`: must be a finite number within 1e4, got {val}",
                        line_of(text, &v.span())
                    )));
                }
                r[i] = val;
            }
        }
        s.add_reference(tick, Reference::from(r));
    }
    if s.faults.len() + s.references.len() > quad_wire_max() {
        return Err(err(format!(
            "too many events ({}), at most {}",
            s.faults.len() + s.references.len(),
            quad_wire_max()
        )));
    }
    Ok(s)
}

fn quad_wire_max() -> usize {
    1000
}

/// Reads and parses a scenario file.
pub fn load(path: &std::path::Path) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read scenario file {}: {e}", path.display()))?;
    parse(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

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
        .unwrap_err();
        assert!(e.contains("line 5") && e.contains("`delta`"), "{e}");
        let e = parse(
            "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 7\ndelta = 0.5\n",
            "f.toml",
        )
        .unwrap_err();
        assert!(e.contains("line 4") && e.contains("`rotor`"), "{e}");
        let e = parse(
            "duration = 5.0\n[[fault]]\nrotor = 1\ndelta = 0.5\n",
            "f.toml",
        )
        .unwrap_err();
        assert!(e.contains("line 2") && e.contains("`at`"), "{e}");
        let e = parse(
            "duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = \"x\"\n",
            "f.toml",
        )
        .unwrap_err();
        assert!(e.contains("line 5"), "{e}");
        let e = parse("duration = 5.0\nbogus = 1\n", "f.toml").unwrap_err();
        assert!(e.contains("line 2") && e.contains("bogus"), "{e}");
        let e = parse("duration = -1\n", "f.toml").unwrap_err();
        assert!(e.contains("line 1") && e.contains("`duration`"), "{e}");
        let e = parse("duration = 5.0\n[[reference]]\nat = 1\nx = nan\n", "f.toml").unwrap_err();
        assert!(e.contains("line 4") && e.contains("`x`"), "{e}");
        assert!(!e.contains('\n'));
    }
}
