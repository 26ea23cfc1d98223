//! What README.md and docs/*.md name in the code, checked against it:
//! - every repository path in backticks or in a link exists;
//! - every Rust path in backticks (`quad_engine::plant::core`, `ipc::WakeUps`) resolves to a
//!   module or an item of the workspace's sources;
//! - "`NAME` in `path`", "`path`, `item`": the file declares it;
//! - "`NAME` (N)" (a constant with its value, `FLOODED_STEP` (100 us) for a duration): the
//!   constant's value in the sources is N;
//! - the numbers written without a constant's name are [`crate::numbers`]'s.
//!
//! The constants are read from the sources (`const NAME: T = literal;`), so that a document can
//! state a number of any crate without this crate depending on it.

use crate::markdown::{assert_agrees_in, code_spans, flat, read, root};
use std::path::{Path, PathBuf};

/// The documents checked: the README, every Markdown file of `docs/`, and the Python example
/// (its comments name paths too).
pub fn documents() -> Vec<String> {
    let mut docs = vec!["README.md".to_string()];
    let mut more: Vec<String> = std::fs::read_dir(root().join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("docs/{n}"))
        .collect();
    more.sort();
    docs.extend(more);
    docs.push("examples/python-lqr-controller/lqr_controller.py".into());
    docs
}

/// Every `.rs` file under `dir`, build output and hidden directories left out.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let (path, name) = (e.path(), e.file_name().to_string_lossy().into_owned());
        if name.starts_with('.') || name == "target" {
            continue;
        }
        if path.is_dir() {
            rust_files(&path, out);
        } else if name.ends_with(".rs") {
            out.push(path);
        }
    }
}

/// The top-level entries of the repository (what a repository path starts with).
fn top_level() -> Vec<String> {
    std::fs::read_dir(root())
        .expect("the repository")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n != "target" && n != ".git")
        .collect()
}

/// Whether `span` is meant as a path of the repository: one word, starting with a top-level
/// entry and naming something below it (`plant/src/log/notices.rs`, `docs/figures`, `.ci/run`), and
/// not a service's name (`controller/select`).
fn repository_path(span: &str, top: &[String]) -> bool {
    let plain = !span.contains(|c: char| c.is_whitespace() || "<>*$:{}()[]'\"".contains(c));
    let first = span.split('/').next().unwrap_or("");
    let service = quad_wire::ipc::settings::all()
        .iter()
        .any(|s| s.name == span);
    plain && !service && span.contains('/') && top.iter().any(|t| t == first)
}

/// Link targets `[text](target)` that are repository paths (no scheme, no anchor only).
fn link_targets(text: &str) -> Vec<String> {
    text.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .map(|t| t.split('#').next().unwrap_or("").to_string())
        .filter(|t| !t.is_empty() && !t.contains("://") && !t.starts_with('<'))
        .collect()
}

/// Each repository path `doc` names in backticks or in a link that does not exist.
fn missing_paths(doc: &str) -> Vec<String> {
    let (top, text) = (top_level(), read(doc));
    let base = Path::new(doc).parent().unwrap_or(Path::new(""));
    let mut missing = Vec::new();
    for span in code_spans(&text)
        .iter()
        .filter(|s| repository_path(s, &top))
    {
        if !root().join(span).exists() {
            missing.push(format!("`{span}` does not exist"));
        }
    }
    for link in link_targets(&text) {
        if !root().join(base).join(&link).exists() {
            missing.push(format!("the link ({link}) leads nowhere"));
        }
    }
    missing.dedup();
    missing
}

#[test]
fn every_path_the_prose_names_exists() {
    for doc in documents() {
        assert_agrees_in(&doc, "repository paths", &missing_paths(&doc));
    }
}

/// The workspace's crates: (Rust name, source directory).
fn crates() -> Vec<(String, PathBuf)> {
    let manifest = read("Cargo.toml");
    let members = manifest
        .split("members = [")
        .nth(1)
        .and_then(|m| m.split(']').next())
        .expect("the workspace's members");
    let dirs = members.split(',').map(|m| m.trim().trim_matches('"'));
    dirs.filter(|d| !d.is_empty())
        .filter_map(|d| {
            let text = read(&format!("{d}/Cargo.toml"));
            let name = text.lines().find_map(|l| l.strip_prefix("name = "))?;
            Some((
                name.trim_matches('"').replace('-', "_"),
                root().join(d).join("src"),
            ))
        })
        .collect()
}

/// Whether `source` declares `name` (`fn name`, `struct name`, `const name: ...`, ...).
fn declares(source: &str, name: &str) -> bool {
    let kinds = [
        "fn",
        "struct",
        "enum",
        "const",
        "static",
        "trait",
        "type",
        "mod",
        "macro_rules!",
    ];
    kinds.iter().any(|k| {
        source.match_indices(&format!("{k} {name}")).any(|(i, m)| {
            let next = source[i + m.len()..].chars().next().unwrap_or(' ');
            !(next.is_alphanumeric() || next == '_')
        })
    })
}

/// Whether `source` re-exports `name` (`pub use a::{name, ...}`, or a glob).
fn re_exports(source: &str, name: &str) -> bool {
    source.split("pub use ").skip(1).any(|u| {
        let stmt = u.split(';').next().unwrap_or("");
        stmt.contains('*')
            || stmt
                .split(|c: char| !c.is_alphanumeric() && c != '_')
                .any(|w| w == name)
    })
}

/// Why the Rust path `path` (segments after the crate) does not resolve from `dir`, if not.
fn unresolved(crate_dir: &Path, segments: &[&str]) -> Option<String> {
    let mut dir = crate_dir.to_path_buf();
    let lib = dir.join("lib.rs");
    let mut file = if lib.exists() {
        lib
    } else {
        dir.join("main.rs")
    };
    let mut crate_files = Vec::new();
    rust_files(crate_dir, &mut crate_files);
    let crate_text: String = crate_files
        .iter()
        .filter_map(|f| std::fs::read_to_string(f).ok())
        .collect();
    for (i, seg) in segments.iter().enumerate() {
        let module = [dir.join(format!("{seg}.rs")), dir.join(seg).join("mod.rs")];
        if let Some(m) = module.iter().find(|m| m.exists()) {
            (file, dir) = (m.clone(), dir.join(seg));
            continue;
        }
        let source = std::fs::read_to_string(&file).unwrap_or_default();
        let here =
            declares(&source, seg) || (re_exports(&source, seg) && declares(&crate_text, seg));
        if !here {
            return Some(format!("no module or item `{seg}` in {}", file.display()));
        }
        // Associated items, variants: named somewhere in the crate.
        for rest in &segments[i + 1..] {
            if !crate_text
                .split(|c: char| !c.is_alphanumeric() && c != '_')
                .any(|w| w == *rest)
            {
                return Some(format!("no `{rest}` in the crate"));
            }
        }
        return None;
    }
    None
}

/// Each Rust path in backticks of `doc` that does not resolve, with why.
fn rust_path_errors(doc: &str) -> Vec<String> {
    let crates = crates();
    let mut errors = Vec::new();
    for span in code_spans(&read(doc)) {
        let path = span.trim_end_matches("()");
        let ok = |s: &str| s.chars().all(|c| c.is_alphanumeric() || c == '_') && !s.is_empty();
        let segments: Vec<&str> = path.split("::").collect();
        if segments.len() < 2 || !segments.iter().all(|s| ok(s)) {
            continue;
        }
        // `ipc::X` is `quad_wire::ipc::X`, as the processes import it.
        let (name, rest) = match segments[0] {
            "ipc" => ("quad_wire", &segments[..]),
            c => (c, &segments[1..]),
        };
        let Some((_, dir)) = crates.iter().find(|(n, _)| n == name) else {
            continue;
        };
        if let Some(why) = unresolved(dir, rest) {
            errors.push(format!("`{span}`: {why}"));
        }
    }
    errors.dedup();
    errors
}

#[test]
fn every_rust_path_the_prose_names_resolves() {
    for doc in documents() {
        assert_agrees_in(&doc, "Rust paths", &rust_path_errors(&doc));
    }
}

/// `const NAME: T = VALUE;` of the workspace's sources: (file from the root, VALUE).
pub fn source_consts(name: &str) -> Vec<(String, String)> {
    let mut files = Vec::new();
    rust_files(&root(), &mut files);
    let decl = format!("const {name}: ");
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for (i, _) in text.match_indices(&decl) {
            let Some(value) = text[i..]
                .split_once(" = ")
                .and_then(|(_, v)| v.split(';').next())
            else {
                continue;
            };
            let rel = f.strip_prefix(root()).unwrap_or(&f).display().to_string();
            out.push((rel, flat(value)));
        }
    }
    out
}

/// The ways prose may write a constant's value: `20`, `65,536` or `65536` (`1 << 16`), a
/// `Duration` as `100 us`, a constant named `..._NS` in ns or, where exact, ms, us or s.
fn forms(name: &str, value: &str) -> Vec<String> {
    let number = |s: &str| s.trim().replace('_', "").parse::<u64>().ok();
    let shifted = value
        .split_once("<<")
        .and_then(|(a, b)| Some(number(a)? << number(b)?));
    let units = [
        ("from_secs(", 1_000_000_000),
        ("from_millis(", 1_000_000),
        ("from_micros(", 1_000),
        ("from_nanos(", 1),
    ];
    let duration = units
        .iter()
        .find_map(|(f, ns)| Some(number(value.split(f).nth(1)?.strip_suffix(')')?)? * ns));
    let mut out = Vec::new();
    let ns = match (number(value).or(shifted), duration) {
        (Some(n), _) if name.ends_with("_NS") => n,
        (Some(n), _) => {
            let digits = n.to_string();
            let mut grouped = String::new();
            for (i, c) in digits.chars().enumerate() {
                if i > 0 && (digits.len() - i) % 3 == 0 {
                    grouped.push(',');
                }
                grouped.push(c);
            }
            return vec![digits, grouped];
        }
        (None, Some(ns)) => ns,
        (None, None) => return out,
    };
    for (unit, per) in [
        ("s", 1_000_000_000),
        ("ms", 1_000_000),
        ("us", 1_000),
        ("ns", 1),
    ] {
        if ns % per == 0 {
            out.push(format!("{} {unit}", ns / per));
        }
    }
    out
}

/// Whether `text` is written as a value: a number (`8`, `65,536`, `0.5`), with a unit or not
/// (`100 us`); not a remark in parentheses (`K1` (4x12, ...)).
fn a_value(text: &str) -> bool {
    let (number, unit) = text.split_once(' ').unwrap_or((text, ""));
    number.starts_with(|c: char| c.is_ascii_digit())
        && number
            .chars()
            .all(|c| c.is_ascii_digit() || ",._".contains(c))
        && unit.chars().all(|c| c.is_ascii_alphabetic())
}

/// "`NAME` (N)" and "`NAME` in `file`" of one document: each disagreement.
pub fn constant_errors(text: &str) -> Vec<String> {
    let pieces: Vec<String> = crate::markdown::prose_pieces(text);
    let mut errors = Vec::new();
    for i in (1..pieces.len()).step_by(2) {
        let (span, after) = (&pieces[i], pieces.get(i + 1).map_or("", String::as_str));
        let name = span.rsplit("::").next().unwrap_or(span);
        let upper = name.len() > 1
            && name
                .chars()
                .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_');
        let stated = after.strip_prefix(" (").and_then(|a| a.split(')').next());
        if upper && let Some(stated) = stated.filter(|v| a_value(v)) {
            let decls = source_consts(name);
            let mut values: Vec<Vec<String>> = decls.iter().map(|(_, v)| forms(name, v)).collect();
            values.dedup();
            match values.as_slice() {
                [v] if v.iter().any(|v| v == stated) => {}
                [v] if !v.is_empty() => errors.push(format!(
                    "`{name}` ({stated}): the code has {} ({})",
                    v[0], decls[0].0
                )),
                [] => errors.push(format!(
                    "`{name}` ({stated}): no such constant in the sources"
                )),
                _ => errors.push(format!(
                    "`{name}` ({stated}): declared as {decls:?}, not one literal"
                )),
            }
        }
        let file = pieces.get(i + 2).map(String::as_str).unwrap_or("");
        if after == " in " && file.ends_with(".rs") {
            let source = std::fs::read_to_string(root().join(file)).unwrap_or_default();
            if !declares(&source, name) {
                errors.push(format!("`{span}` in `{file}`: {file} does not declare it"));
            }
        }
        if span.ends_with(".rs") && (after == ", " || after == " ") {
            let item = file.trim_end_matches("()");
            let ident = item
                .split("::")
                .all(|s| !s.is_empty() && s.chars().all(|c| c.is_alphanumeric() || c == '_'));
            let source = std::fs::read_to_string(root().join(span)).unwrap_or_default();
            if ident && !item.split("::").all(|s| declares(&source, s)) {
                errors.push(format!("`{span}`, `{item}`: {span} does not declare it"));
            }
        }
    }
    errors
}

#[test]
fn every_constant_the_prose_names_has_its_value_and_its_place() {
    for doc in documents() {
        assert_agrees_in(&doc, "constants", &constant_errors(&read(&doc)));
    }
}

#[test]
fn a_wrong_value_or_place_of_a_constant_is_caught() {
    let errors = constant_errors(
        "at most `MAX_CONTROLLERS` (9), `MAX_CONTROLLERS` in `wire/src/ipc/open.rs`, \
         (`plant/src/log/notices.rs`, `no_such_function`), `FLOODED_STEP` (100 us), `NOT_A_CONSTANT_X` (3), `K1` (4x12), `ALL` ()",
    );
    assert_eq!(
        errors,
        [
            "`MAX_CONTROLLERS` (9): the code has 8 (wire/src/messages.rs)",
            "`MAX_CONTROLLERS` in `wire/src/ipc/open.rs`: wire/src/ipc/open.rs does not declare it",
            "`plant/src/log/notices.rs`, `no_such_function`: plant/src/log/notices.rs does not declare it",
            "`NOT_A_CONSTANT_X` (3): no such constant in the sources",
        ]
    );
    let top = top_level();
    assert!(
        repository_path("plant/src/log/notices.rs", &top) && !repository_path("quad/D/state", &top)
    );
    assert!(unresolved(&root().join("engine/src"), &["plant", "core", "PlantCore"]).is_none());
    assert!(unresolved(&root().join("plant/src"), &["core"]).is_some());
}
