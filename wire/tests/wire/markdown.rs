//! Reading the repository's Markdown: a document by its path, a section under a heading, the
//! first table of a section, and one failure listing every disagreement.

use std::path::PathBuf;

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// A file of the repository (`docs/protocol.md`), read at test time.
pub fn read(path: &str) -> String {
    let full = root().join(path);
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

/// `docs/protocol.md`.
pub fn doc() -> String {
    read("docs/protocol.md")
}

/// Fails with every disagreement of `document` with the code, one per line.
pub fn assert_agrees_in(document: &str, what: &str, errors: &[String]) {
    assert!(
        errors.is_empty(),
        "{document} disagrees with the code ({what}):\n  {}",
        errors.join("\n  ")
    );
}

/// [`assert_agrees_in`] `docs/protocol.md`.
pub fn assert_agrees(what: &str, errors: &[String]) {
    assert_agrees_in("docs/protocol.md", what, errors);
}

/// The lines under the heading `heading` (exactly, e.g. `### StateV1`), up to the next heading.
pub fn section<'a>(doc: &'a str, heading: &str) -> Result<Vec<&'a str>, String> {
    let mut lines = doc.lines();
    if !lines.any(|l| l.trim_end() == heading) {
        return Err(format!("no heading `{heading}`"));
    }
    Ok(lines.take_while(|l| !l.starts_with('#')).collect())
}

/// The cells of one table row: split on unescaped `|`, trimmed, one pair of backticks removed.
pub fn cells(line: &str) -> Vec<String> {
    let line = line.trim().replace("\\|", "\u{0}");
    let inner = line.strip_prefix('|').unwrap_or(&line);
    let inner = inner.strip_suffix('|').unwrap_or(inner);
    inner
        .split('|')
        .map(|c| {
            let c = c.trim().replace('\u{0}', "|");
            match c.strip_prefix('`').and_then(|c| c.strip_suffix('`')) {
                Some(inner) if !inner.contains('`') => inner.to_string(),
                _ => c,
            }
        })
        .collect()
}

/// The first table of a section: its header cells, its rows, and the first non-empty line
/// after it.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    pub after: Option<String>,
}

fn first_table(lines: &[&str]) -> Option<Table> {
    let start = lines.iter().position(|l| l.trim_start().starts_with('|'))?;
    let len = lines[start..]
        .iter()
        .take_while(|l| l.trim_start().starts_with('|'))
        .count();
    let table = &lines[start..start + len];
    let header = cells(table[0]);
    // table[1] is the `|---|` separator.
    let rows = table.iter().skip(2).map(|l| cells(l)).collect();
    let after = lines[start + len..]
        .iter()
        .find(|l| !l.trim().is_empty())
        .map(|l| l.trim().to_string());
    Some(Table {
        header,
        rows,
        after,
    })
}

/// The table under `heading`, with its header checked against `columns`.
pub fn table_under(doc: &str, heading: &str, columns: &[&str]) -> Result<Table, String> {
    let lines = section(doc, heading)?;
    let t = first_table(&lines).ok_or_else(|| format!("no table under `{heading}`"))?;
    if t.header != columns {
        return Err(format!(
            "the table under `{heading}` has the columns {:?}, expected {columns:?}",
            t.header
        ));
    }
    for (i, row) in t.rows.iter().enumerate() {
        if row.len() != columns.len() {
            return Err(format!(
                "row {} of the table under `{heading}` has {} cells, expected {}: {row:?}",
                i + 1,
                row.len(),
                columns.len()
            ));
        }
    }
    Ok(t)
}

/// The text with every run of white space (line breaks included) one space, so that a phrase
/// is found wherever the prose wraps it.
pub fn flat(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The prose of `text` (fenced code blocks left out, white space made one space) cut at every
/// backtick: the text between spans at even indices, the spans (inline code) at odd ones.
pub fn prose_pieces(text: &str) -> Vec<String> {
    let mut prose = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            prose.push_str(line);
            prose.push('\n');
        }
    }
    // A piece's white space at its ends is kept as one space: "`A` in `b`" cuts to " in ".
    prose
        .split('`')
        .map(|p| {
            let inner = flat(p);
            let lead = if p.starts_with(char::is_whitespace) && !inner.is_empty() {
                " "
            } else {
                ""
            };
            let trail = if p.ends_with(char::is_whitespace) && !inner.is_empty() {
                " "
            } else {
                ""
            };
            if inner.is_empty() && !p.is_empty() {
                " ".to_string()
            } else {
                format!("{lead}{inner}{trail}")
            }
        })
        .collect()
}

/// Every span written in backticks (inline code), outside fenced code blocks.
pub fn code_spans(text: &str) -> Vec<String> {
    prose_pieces(text).into_iter().skip(1).step_by(2).collect()
}
