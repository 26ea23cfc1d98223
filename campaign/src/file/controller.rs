//! The `[[controller]]` entries of a campaign file: the algorithm, a label, and the L1 options.
//! The L1 options' keys, kinds, ranges and defaults are the engine's table ([`L1Option`]): a
//! key is an option's name, its value checked by the option's setter, so a campaign file takes
//! exactly the options `--l1-*` and `quadl1`'s `l1_*` take.

use super::Source;
use crate::campaign::ControllerSpec;
use crate::error::CampaignError;
use quad_engine::control::Design;
use quad_engine::control::design::{L1Option, L1OptionKind, L1Params, Weights};
use quad_engine::{Algorithm, Vehicle};
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;
use toml::{Spanned, Value};

/// The key of a `[[controller]]` entry's algorithm.
const ALGORITHM: &str = "algorithm";
/// The key of its label.
const NAME: &str = "name";

/// Every key a `[[controller]]` entry takes: its algorithm, its label, then the L1 options in
/// the table's order.
pub(crate) const CONTROLLER_KEYS: [&str; 2 + L1Option::ALL.len()] = {
    let mut keys = [""; 2 + L1Option::ALL.len()];
    keys[0] = ALGORITHM;
    keys[1] = NAME;
    let mut i = 0;
    while i < L1Option::ALL.len() {
        keys[2 + i] = L1Option::NAMES[i];
        i += 1;
    }
    keys
};

/// One `[[controller]]` table as written: each key's value with its place in the file.
pub(super) type RawController = BTreeMap<String, Spanned<Value>>;

/// A `[[controller]]` entry's keys sorted out: the algorithm and the label with their places,
/// the L1 options in the order the file gives them.
struct Entry<'a> {
    algorithm: Option<&'a Spanned<Value>>,
    name: Option<&'a Spanned<Value>>,
    l1: Vec<(L1Option, &'a Spanned<Value>)>,
}

/// Sorts out the keys of `c` in the order of the file, refusing the first unknown one.
fn entry<'a>(src: &Source, c: &'a RawController) -> Result<Entry<'a>, CampaignError> {
    let mut keys: Vec<(&str, &Spanned<Value>)> = c.iter().map(|(k, v)| (k.as_str(), v)).collect();
    keys.sort_by_key(|(_, v)| v.span().start);
    let mut e = Entry {
        algorithm: None,
        name: None,
        l1: Vec::new(),
    };
    for (key, v) in keys {
        match (key, L1Option::from_name(key)) {
            (ALGORITHM, _) => e.algorithm = Some(v),
            (NAME, _) => e.name = Some(v),
            (_, Some(o)) => e.l1.push((o, v)),
            (_, None) => {
                let why = format!(
                    "unknown key (a [[controller]] takes {})",
                    CONTROLLER_KEYS.join(", ")
                );
                return Err(src.field(&v.span(), key, why));
            }
        }
    }
    Ok(e)
}

/// The string value of `key`.
fn text<'a>(src: &Source, key: &str, v: &'a Spanned<Value>) -> Result<&'a str, CampaignError> {
    match v.get_ref() {
        Value::String(s) => Ok(s),
        other => Err(src.field(&v.span(), key, format!("must be a string, got {other}"))),
    }
}

pub(super) fn controllers(
    src: &Source,
    list: &[Spanned<RawController>],
    vehicle: &Vehicle,
) -> Result<Vec<ControllerSpec>, CampaignError> {
    if list.is_empty() {
        return Err(CampaignError::Syntax {
            origin: src.origin.to_string(),
            line: None,
            message:
                "no [[controller]]: name at least one (algorithm = \"lqr\", \"lqri\" or \"l1\")"
                    .into(),
        });
    }
    let mut out: Vec<ControllerSpec> = Vec::with_capacity(list.len());
    for entry in list {
        let (spec, span) = controller(src, entry, vehicle)?;
        if out.iter().any(|c| c.name == spec.name) {
            let why = format!("controller name '{}' is used twice", spec.name);
            return Err(src.field(&span, NAME, why));
        }
        out.push(spec);
    }
    Ok(out)
}

/// One `[[controller]]` entry, designed, and the place of its label (or of the entry).
fn controller(
    src: &Source,
    raw: &Spanned<RawController>,
    vehicle: &Vehicle,
) -> Result<(ControllerSpec, Range<usize>), CampaignError> {
    let e = entry(src, raw.get_ref())?;
    let Some(a) = e.algorithm else {
        let why = "missing: every [[controller]] names its algorithm (lqr, lqri or l1)";
        return Err(src.field(&raw.span(), ALGORITHM, why));
    };
    let algorithm: Algorithm = text(src, ALGORITHM, a)?
        .parse()
        .map_err(|why: String| src.field(&a.span(), ALGORITHM, why))?;
    let l1 = l1_params(src, &e.l1, algorithm)?;
    let design = Design::with_params(vehicle, Weights::default(), l1)
        .map_err(|why| src.field(&a.span(), ALGORITHM, why))?;
    let name = match e.name {
        None => algorithm.name().to_string(),
        Some(n) => match text(src, NAME, n)? {
            s if s.trim().is_empty() => {
                return Err(src.field(&n.span(), NAME, "must not be empty"));
            }
            s => s.to_string(),
        },
    };
    let spec = ControllerSpec {
        name,
        algorithm,
        l1,
        design: Arc::new(design),
    };
    Ok((spec, e.name.map_or(raw.span(), Spanned::span)))
}

/// The L1 options of a `[[controller]]` entry (only an `l1` entry may give any), each set by
/// its option's setter, which checks its kind and range; the error names the key and its line.
fn l1_params(
    src: &Source,
    given: &[(L1Option, &Spanned<Value>)],
    a: Algorithm,
) -> Result<L1Params, CampaignError> {
    let mut p = L1Params::default();
    if let (Some((o, v)), false) = (given.first(), a == Algorithm::L1) {
        let why = format!("an L1 option, but this controller's algorithm is {a}");
        return Err(src.field(&v.span(), o.name(), why));
    }
    for &(o, v) in given {
        let set = match (o.kind(), v.get_ref()) {
            (L1OptionKind::Number(_), Value::Float(x)) => o.set_number(&mut p, *x),
            (L1OptionKind::Number(_), Value::Integer(i)) => o.set_number(&mut p, *i as f64),
            (L1OptionKind::Text(_), Value::String(s)) => o.set(&mut p, s),
            (kind, other) => {
                let why = format!("must be {kind}, got {other}");
                return Err(src.field(&v.span(), o.name(), why));
            }
        };
        set.map_err(|e| src.field(&v.span(), o.name(), e.problem))?;
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quad_engine::control::design::L1OptionKind;

    /// `docs/campaigns.md`, whose table of L1 options must be the engine's.
    const DOCS: &str = include_str!("../../../docs/campaigns.md");
    const BEGIN: &str = "<!-- l1-options -->\n";
    const END: &str = "<!-- /l1-options -->";

    /// The table of L1 options as `docs/campaigns.md` shows it, from the engine's table.
    fn l1_table() -> String {
        let default = L1Params::default();
        let mut t = String::from("| key | meaning | values | default |\n|---|---|---|---|\n");
        for o in L1Option::ALL {
            let values = match o.kind() {
                L1OptionKind::Number(range) => range.to_string(),
                L1OptionKind::Text(words) => words
                    .iter()
                    .map(|w| format!("`{w}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
            };
            let (key, help, value) = (o.name(), o.help(), o.get(&default));
            t.push_str(&format!("| `{key}` | {help} | {values} | `{value}` |\n"));
        }
        t
    }

    #[test]
    fn the_docs_list_the_l1_options_of_the_engine_s_table() {
        let start = DOCS
            .find(BEGIN)
            .expect("docs/campaigns.md marks its L1 table")
            + BEGIN.len();
        let len = DOCS[start..].find(END).expect("the L1 table's end marker");
        let want = l1_table();
        if std::env::var_os("UPDATE_DOCS").is_some() {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/campaigns.md");
            let page = format!("{}{want}{}", &DOCS[..start], &DOCS[start + len..]);
            std::fs::write(path, page).expect("docs/campaigns.md is writable");
        }
        assert_eq!(
            &DOCS[start..start + len],
            want,
            "docs/campaigns.md: put this between the markers (or `UPDATE_DOCS=1 cargo test -p \
             quad-campaign --lib l1_options`, then the test again):\n{want}"
        );
        for key in [ALGORITHM, NAME] {
            let row = format!("| `[[controller]] {key}` |");
            assert!(DOCS.contains(&row), "docs/campaigns.md has no row {row}");
        }
    }

    #[test]
    fn an_entry_takes_every_option_of_the_table_and_nothing_else() {
        let mut text = String::from("algorithm = \"l1\"\n");
        let mut p = L1Params::default();
        for o in L1Option::ALL {
            let value = match o.kind() {
                L1OptionKind::Number(_) => "0.25".to_string(),
                // Not the default (the first word), a word the option takes.
                L1OptionKind::Text(words) => format!("\"{}\"", words[1]),
            };
            o.set(&mut p, value.trim_matches('"')).unwrap();
            text.push_str(&format!("{} = {value}\n", o.name()));
        }
        let raw: RawController = toml::from_str(&text).unwrap();
        let src = Source {
            text: &text,
            origin: "t.toml",
        };
        let e = entry(&src, &raw).unwrap();
        assert_eq!(e.l1.len(), L1Option::ALL.len(), "{text}");
        assert_eq!(l1_params(&src, &e.l1, Algorithm::L1).unwrap(), p);
        let bad = format!("{text}kk = 1\n");
        let raw: RawController = toml::from_str(&bad).unwrap();
        let src = Source {
            text: &bad,
            origin: "t.toml",
        };
        let msg = entry(&src, &raw).err().unwrap().to_string();
        assert!(
            msg.contains("field `kk`") && msg.contains("epsilon"),
            "{msg}"
        );
    }
}
