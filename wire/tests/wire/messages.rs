//! `docs/protocol.md`'s message tables (`### StateV1`, ...): the rows are the struct's fields
//! in order, each with the type, offset and size of the `#[repr(C)]` layout
//! (`quad_wire::protocol::layouts`), the `Size: N bytes, alignment A.` line under it, and the
//! iceoryx2 type name in the text under the heading.

use crate::markdown::{Table, assert_agrees, cells, doc, section, table_under};
use quad_wire::protocol::{MessageLayout, layouts};

const MESSAGE_COLUMNS: [&str; 5] = ["field", "type", "offset", "size", "unit / meaning"];

/// Every disagreement between the message tables of `doc` and the code.
fn layout_errors(doc: &str) -> Vec<String> {
    let mut errors = Vec::new();
    for l in layouts() {
        let heading = format!("### {}", l.name);
        match table_under(doc, &heading, &MESSAGE_COLUMNS) {
            Ok(t) => check_layout(&l, &t, &mut errors),
            Err(e) => errors.push(format!("{}: {e}", l.name)),
        }
    }
    errors
}

/// A number cell against the code's value: `what` is the column, `how` how the code has it.
fn check_number(
    at: &str,
    what: &str,
    cell: &str,
    code: usize,
    how: &str,
    errors: &mut Vec<String>,
) {
    match cell.parse::<usize>() {
        Ok(v) if v == code => {}
        Ok(v) => errors.push(format!(
            "{at}: {what} in the doc {v}, in the code ({how}) {code}"
        )),
        Err(_) => errors.push(format!(
            "{at}: {what} `{cell}` is not a number (the code has {code})"
        )),
    }
}

fn check_layout(l: &MessageLayout, t: &Table, errors: &mut Vec<String>) {
    let t_name = l.name;
    let documented: Vec<&str> = t.rows.iter().map(|r| r[0].as_str()).collect();
    let code: Vec<&str> = l.fields.iter().map(|f| f.name).collect();
    if documented != code {
        errors.push(format!(
            "{t_name}: the table's rows are the fields {documented:?}, the struct's fields are {code:?}"
        ));
    }
    for f in &l.fields {
        let Some(row) = t.rows.iter().find(|r| r[0] == f.name) else {
            continue;
        };
        let at = format!("{t_name}.{}", f.name);
        if row[1] != f.ty {
            errors.push(format!(
                "{at}: type in the doc `{}`, in the code `{}`",
                row[1], f.ty
            ));
        }
        check_number(&at, "offset", &row[2], f.offset, "offset_of!", errors);
        check_number(&at, "size", &row[3], f.size, "size_of", errors);
    }
    let expected = format!("Size: {} bytes, alignment {}.", l.size, l.align);
    match &t.after {
        Some(line) if *line == expected => {}
        Some(line) => errors.push(format!(
            "{t_name}: the line under the table is `{line}`, the code gives `{expected}` (size_of, align_of)"
        )),
        None => errors.push(format!("{t_name}: no `{expected}` line under the table")),
    }
}

#[test]
fn every_message_table_has_the_layout_of_the_code() {
    assert_agrees("message layouts", &layout_errors(&doc()));
}

/// `doc` with the offset of `field` in the table of `message` increased by one.
fn with_wrong_offset(doc: &str, message: &str, field: &str) -> String {
    let heading = format!("### {message}");
    let mut in_section = false;
    let mut changed = false;
    let lines: Vec<String> = doc
        .lines()
        .map(|line| {
            if line.starts_with('#') {
                in_section = line.trim_end() == heading;
            }
            let c = cells(line);
            if in_section && !changed && line.starts_with('|') && c[0] == field {
                let offset: usize = c[2].parse().expect("an offset");
                changed = true;
                let old = format!("| {offset} |");
                return line.replacen(&old, &format!("| {} |", offset + 1), 1);
            }
            line.to_string()
        })
        .collect();
    assert!(changed, "no row `{field}` under `{heading}`");
    lines.join("\n")
}

#[test]
fn a_wrong_offset_in_the_doc_is_caught_and_named() {
    let doc = doc();
    let wrong = with_wrong_offset(&doc, "CommandV1", "controller_id");
    let offset = std::mem::offset_of!(quad_wire::messages::CommandV1, controller_id);
    let expected = format!(
        "CommandV1.controller_id: offset in the doc {}, in the code (offset_of!) {offset}",
        offset + 1
    );
    let before = layout_errors(&doc);
    let after = layout_errors(&wrong);
    assert!(
        after.contains(&expected) && !before.contains(&expected),
        "the wrong offset was not reported as `{expected}`: {after:?}"
    );
    assert_eq!(after.len(), before.len() + 1, "{after:?}");
}

#[test]
fn each_message_heading_names_its_iceoryx2_type_name() {
    // The payload type names iceoryx2 compares, as the doc writes them under each heading.
    let doc = doc();
    let mut errors = Vec::new();
    for l in layouts() {
        let heading = format!("### {}", l.name);
        let expected = format!("type name `quad::{}`", l.name);
        match section(&doc, &heading) {
            Ok(lines) if lines.join(" ").contains(&expected) => {}
            Ok(_) => errors.push(format!("{}: no \"{expected}\" under `{heading}`", l.name)),
            Err(e) => errors.push(format!("{}: {e}", l.name)),
        }
    }
    assert_agrees("type names", &errors);
}

/// The type names the layouts are named by are the ones iceoryx2 compares.
#[cfg(feature = "ipc")]
#[test]
fn the_layouts_are_named_as_iceoryx2_names_the_payloads() {
    let names: Vec<String> = quad_wire::ipc::settings::all()
        .iter()
        .flat_map(|s| s.types.iter().map(|(_, t)| t.name.clone()))
        .filter(|n| n.starts_with("quad::"))
        .collect();
    for l in layouts() {
        let name = format!("quad::{}", l.name);
        assert!(
            names.contains(&name),
            "{name} is no service's type: {names:?}"
        );
    }
}
