//! Checks `docs/protocol.md`, the protocol written for authors of their own controller process,
//! against the code, so that the document cannot go stale:
//! - every message table (`### StateV1`, ...): the rows are the struct's fields in order, each
//!   with the type, offset and size of the `#[repr(C)]` layout, and the `Size: N bytes,
//!   alignment A.` line under it;
//! - the constants table and the algorithm codes table: names, values and types;
//! - the service tables: names, payload types and every QoS setting, read back from services
//!   opened the way the processes open them (`quad_wire::ipc::Domain`).
//!
//! The messages and services need the `ipc` feature:
//! `cargo test -p quad-wire --features ipc --test protocol_doc` (a workspace-wide `cargo test`
//! has it, through the plant and the controller).

use quad_wire::Algorithm;
use std::collections::BTreeMap;

/// The document, read at test time.
fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

/// Fails with every disagreement, one per line.
fn assert_agrees(what: &str, errors: &[String]) {
    assert!(
        errors.is_empty(),
        "docs/protocol.md disagrees with the code ({what}):\n  {}",
        errors.join("\n  ")
    );
}

/// The lines under the heading `heading` (exactly, e.g. `### StateV1`), up to the next heading.
fn section<'a>(doc: &'a str, heading: &str) -> Result<Vec<&'a str>, String> {
    let mut lines = doc.lines();
    if !lines.any(|l| l.trim_end() == heading) {
        return Err(format!("no heading `{heading}`"));
    }
    Ok(lines.take_while(|l| !l.starts_with('#')).collect())
}

/// The cells of one table row: split on unescaped `|`, trimmed, one pair of backticks removed.
fn cells(line: &str) -> Vec<String> {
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
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    /// Read by the message checks (the `Size:` line), which need the `ipc` feature.
    #[cfg_attr(not(feature = "ipc"), allow(dead_code))]
    after: Option<String>,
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
fn table_under(doc: &str, heading: &str, columns: &[&str]) -> Result<Table, String> {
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

#[test]
fn the_algorithm_codes_are_the_codes_of_the_code() {
    let doc = doc();
    let t = match table_under(&doc, "### Algorithm codes", &["code", "name", "algorithm"]) {
        Ok(t) => t,
        Err(e) => return assert_agrees("algorithm codes", &[e]),
    };
    let documented: BTreeMap<String, String> = t
        .rows
        .iter()
        .map(|r| (r[0].clone(), r[1].clone()))
        .collect();
    let code: BTreeMap<String, String> = Algorithm::ALL
        .iter()
        .map(|a| (a.code().to_string(), a.name().to_string()))
        .collect();
    let mut errors = Vec::new();
    if documented != code {
        errors.push(format!(
            "algorithm codes: the doc lists (code, name) {documented:?}, quad_wire::Algorithm::ALL has {code:?}"
        ));
    }
    if t.rows.len() != documented.len() {
        errors.push("algorithm codes: a code is listed twice".to_string());
    }
    assert_agrees("algorithm codes", &errors);
}

#[cfg(not(feature = "ipc"))]
#[test]
#[ignore = "the messages and services need the ipc feature: cargo test -p quad-wire --features ipc --test protocol_doc"]
fn messages_constants_and_services_need_the_ipc_feature() {}

#[cfg(feature = "ipc")]
mod ipc {
    use super::{Table, assert_agrees, cells, doc, section, table_under};
    use iceoryx2::prelude::ZeroCopySend;
    use quad_wire::ipc::*;
    use std::collections::BTreeMap;
    use std::fmt::Debug;

    /// One field as the code lays it out.
    struct Field {
        name: &'static str,
        ty: &'static str,
        offset: usize,
        size: usize,
    }

    /// One message as the code lays it out.
    struct Layout {
        name: &'static str,
        size: usize,
        align: usize,
        fields: Vec<Field>,
    }

    fn field_size<T, F>(_: fn(&T) -> &F) -> usize {
        std::mem::size_of::<F>()
    }

    fn field_type<T, F>(_: fn(&T) -> &F) -> &'static str {
        std::any::type_name::<F>()
    }

    /// The layout of message `$t` whose fields are, in this order, `$f...`. The list must name
    /// every field: the destructuring below does not compile if the struct has one more.
    macro_rules! layout {
        ($t:ident { $($f:ident),+ $(,)? }) => {{
            fn every_field_is_listed(m: &$t) {
                let $t { $($f: _),+ } = m;
            }
            let _ = every_field_is_listed;
            Layout {
                name: stringify!($t),
                size: std::mem::size_of::<$t>(),
                align: std::mem::align_of::<$t>(),
                fields: vec![$(Field {
                    name: stringify!($f),
                    ty: field_type(|m: &$t| &m.$f),
                    offset: std::mem::offset_of!($t, $f),
                    size: field_size(|m: &$t| &m.$f),
                }),+],
            }
        }};
    }

    /// The six messages, each with its fields in declaration order.
    fn layouts() -> Vec<Layout> {
        vec![
            layout!(StateV1 {
                tick,
                sim_time_ns,
                publish_ns,
                plant_id,
                x,
                u_applied,
                delta,
                applied_command_tick,
                applied_controller_id,
                misses,
                events_applied,
                last_event_source,
                last_event_seq,
                reference_seq,
                duration_ticks,
                applied_algorithm,
                clock,
                flags,
                _pad,
            }),
            layout!(ReferenceV1 {
                seq,
                tick,
                r,
                plant_id,
            }),
            layout!(CommandV1 {
                tick,
                u,
                controller_id,
                state_publish_ns,
                receive_ns,
                publish_ns,
                compute_ns,
                algorithm,
                priority,
                flags,
                _pad,
            }),
            layout!(EventV1 {
                kind,
                rotor,
                tick,
                delta,
                r,
                source,
                seq,
                schedule_len,
                duration_ticks,
            }),
            layout!(SelectRequestV1 {
                at_tick,
                algorithm,
                _pad,
            }),
            layout!(SelectResponseV1 {
                effective_tick,
                requested_after_tick,
                jump,
                step,
                status,
                active,
                previous,
                _pad,
            }),
        ]
    }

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

    fn check_layout(l: &Layout, t: &Table, errors: &mut Vec<String>) {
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
            let name = f.name;
            if row[1] != f.ty {
                errors.push(format!(
                    "{t_name}.{name}: type in the doc `{}`, in the code `{}`",
                    row[1], f.ty
                ));
            }
            match row[2].parse::<usize>() {
                Ok(o) if o == f.offset => {}
                Ok(o) => errors.push(format!(
                    "{t_name}.{name}: offset in the doc {o}, in the code (offset_of!) {}",
                    f.offset
                )),
                Err(_) => errors.push(format!(
                    "{t_name}.{name}: offset `{}` is not a number (the code has {})",
                    row[2], f.offset
                )),
            }
            match row[3].parse::<usize>() {
                Ok(s) if s == f.size => {}
                Ok(s) => errors.push(format!(
                    "{t_name}.{name}: size in the doc {s}, in the code (size_of) {}",
                    f.size
                )),
                Err(_) => errors.push(format!(
                    "{t_name}.{name}: size `{}` is not a number (the code has {})",
                    row[3], f.size
                )),
            }
        }
        let expected = format!("Size: {} bytes, alignment {}.", l.size, l.align);
        match &t.after {
            Some(line) if *line == expected => {}
            Some(line) => errors.push(format!(
                "{t_name}: the line under the table is `{line}`, the code gives `{expected}` (size_of, align_of)"
            )),
            None => errors.push(format!(
                "{t_name}: no `{expected}` line under the table"
            )),
        }
        // The document says every message has explicit padding only: the fields tile the
        // struct.
        let mut end = 0;
        for f in &l.fields {
            if f.offset != end {
                errors.push(format!(
                    "{t_name}.{}: starts at {} after a field ending at {end}: implicit padding, which the doc says there is none of",
                    f.name, f.offset
                ));
            }
            end = f.offset + f.size;
        }
        if end != l.size {
            errors.push(format!(
                "{t_name}: the fields end at {end}, the struct is {} bytes: implicit trailing padding",
                l.size
            ));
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
        let offset = std::mem::offset_of!(CommandV1, controller_id);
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

    /// Name, value and type of a constant.
    macro_rules! constants {
        ($($c:ident),+ $(,)?) => {
            vec![$((stringify!($c), $c as u128, std::any::type_name_of_val(&$c))),+]
        };
    }

    #[test]
    fn the_constants_table_has_the_values_of_the_code() {
        let code: Vec<(&str, u128, &str)> = constants![
            CLOCK_LOCKSTEP,
            CLOCK_REALTIME,
            STATE_FINAL,
            STATE_PREVIOUS_MISSED,
            STATE_FAILSAFE,
            NONE,
            COMMAND_SWITCHED,
            EVENT_FAULT,
            EVENT_REFERENCE,
            EVENT_END_OF_SCHEDULE,
            ASAP,
            SELECT_OK,
            SELECT_UNKNOWN,
            SELECT_LATE,
            SELECT_RUN_ENDED,
            MAX_SCHEDULE_EVENTS,
        ];
        let doc = doc();
        let t = match table_under(
            &doc,
            "### Constants",
            &["constant", "value", "type", "meaning"],
        ) {
            Ok(t) => t,
            Err(e) => return assert_agrees("constants", &[e]),
        };
        let mut errors = Vec::new();
        for row in &t.rows {
            let name = row[0].as_str();
            let Some(&(_, value, ty)) = code.iter().find(|c| c.0 == name) else {
                errors.push(format!(
                    "constant {name}: in the doc, not among the constants this test knows (add it to the test's list)"
                ));
                continue;
            };
            match row[1].parse::<u128>() {
                Ok(v) if v == value => {}
                Ok(v) => errors.push(format!(
                    "constant {name}: value in the doc {v}, in the code {value}"
                )),
                Err(_) => errors.push(format!(
                    "constant {name}: value `{}` is not a decimal number (the code has {value})",
                    row[1]
                )),
            }
            if row[2] != ty {
                errors.push(format!(
                    "constant {name}: type in the doc `{}`, in the code `{ty}`",
                    row[2]
                ));
            }
        }
        for (name, value, _) in &code {
            let n = t.rows.iter().filter(|r| r[0] == *name).count();
            if n != 1 {
                errors.push(format!(
                    "constant {name} (= {value}): listed {n} times in the doc, expected once"
                ));
            }
        }
        assert_agrees("constants", &errors);
    }

    /// The priority that stands for `<P>` when the test opens the priority claim service.
    const SOME_PRIORITY: u8 = 7;

    /// A service name of the doc (`quad/<domain>/...`, `<P>`) for the test's domain.
    fn concrete(pattern: &str, domain: &str) -> String {
        pattern
            .replace("<domain>", domain)
            .replace("<P>", &SOME_PRIORITY.to_string())
    }

    /// Compares the doc's rows (service pattern first, then the columns named in `columns`)
    /// with the services opened, keyed by name; `skip` columns are prose and not compared.
    fn compare_services(
        what: &str,
        t: &Table,
        columns: &[&str],
        skip: &[&str],
        domain: &str,
        opened: &BTreeMap<String, Vec<String>>,
        errors: &mut Vec<String>,
    ) {
        let mut seen = Vec::new();
        for row in &t.rows {
            let name = concrete(&row[0], domain);
            seen.push(name.clone());
            let Some(values) = opened.get(&name) else {
                errors.push(format!(
                    "{what} `{}`: in the doc, but no such service is opened by quad_wire::ipc::Domain",
                    row[0]
                ));
                continue;
            };
            let compared = columns
                .iter()
                .enumerate()
                .skip(1)
                .filter(|(_, c)| !skip.contains(c));
            for ((i, column), value) in compared.zip(values) {
                if row[i] != *value {
                    errors.push(format!(
                        "{what} `{}`: {column} in the doc `{}`, in the code `{value}`",
                        row[0], row[i]
                    ));
                }
            }
        }
        for name in opened.keys() {
            if !seen.contains(name) {
                errors.push(format!(
                    "{what} `{name}`: opened by the code, not in the doc"
                ));
            }
        }
    }

    fn pubsub_row<T: Debug + ZeroCopySend>(
        s: &PubSub<T>,
        errors: &mut Vec<String>,
    ) -> (String, Vec<String>) {
        let c = s.static_config();
        let types = c.message_type_details();
        let name = s.name().as_str().to_string();
        let header = types.user_header.type_name().to_string();
        if header != "()" {
            errors.push(format!(
                "`{name}`: the doc says every user header is `()`, the service has `{header}`"
            ));
        }
        let values = vec![
            types.payload.type_name().to_string(),
            c.history_size().to_string(),
            c.subscriber_max_buffer_size().to_string(),
            c.max_publishers().to_string(),
            c.max_subscribers().to_string(),
            c.max_nodes().to_string(),
        ];
        (name, values)
    }

    fn event_row(s: &EventService) -> (String, Vec<String>) {
        let c = s.static_config();
        let values = vec![
            c.max_notifiers().to_string(),
            c.max_listeners().to_string(),
            c.max_nodes().to_string(),
        ];
        (s.name().as_str().to_string(), values)
    }

    #[test]
    fn the_service_tables_have_the_settings_the_processes_open_with() {
        let domain = format!("protocol-doc-{}", std::process::id());
        let d = Domain::join_quietly(&domain, "protocol-doc").expect("join a test domain");
        let doc = doc();
        let mut errors = Vec::new();

        // Publish-subscribe.
        let state = d.state_service().expect("state");
        let reference = d.reference_service().expect("reference");
        let command = d.command_service().expect("command");
        let events = d.events_service().expect("events");
        let priority = d.priority_service(SOME_PRIORITY).expect("priority");
        let opened: BTreeMap<String, Vec<String>> = [
            pubsub_row(&state, &mut errors),
            pubsub_row(&reference, &mut errors),
            pubsub_row(&command, &mut errors),
            pubsub_row(&events, &mut errors),
            pubsub_row(&priority, &mut errors),
        ]
        .into_iter()
        .collect();
        let columns = [
            "service",
            "payload",
            "publishers -> subscribers",
            "history",
            "subscriber buffer",
            "max publishers",
            "max subscribers",
            "max nodes",
        ];
        match table_under(&doc, "### Publish-subscribe services", &columns) {
            Ok(t) => compare_services(
                "publish-subscribe service",
                &t,
                &columns,
                &["publishers -> subscribers"],
                &domain,
                &opened,
                &mut errors,
            ),
            Err(e) => errors.push(e),
        }

        // Events.
        let state_ready = d.state_ready_service().expect("state/ready");
        let command_ready = d.command_ready_service().expect("command/ready");
        let schedule = d
            .schedule_sender_service()
            .expect("fault-injector/schedule");
        let opened: BTreeMap<String, Vec<String>> = [
            event_row(&state_ready),
            event_row(&command_ready),
            event_row(&schedule),
        ]
        .into_iter()
        .collect();
        let columns = [
            "service",
            "notifier -> listener",
            "max notifiers",
            "max listeners",
            "max nodes",
        ];
        match table_under(&doc, "### Event services", &columns) {
            Ok(t) => compare_services(
                "event service",
                &t,
                &columns,
                &["notifier -> listener"],
                &domain,
                &opened,
                &mut errors,
            ),
            Err(e) => errors.push(e),
        }

        // Request-response.
        let select = d.select_service().expect("controller/select");
        let c = select.static_config();
        let values = vec![
            c.request_message_type_details()
                .payload
                .type_name()
                .to_string(),
            c.response_message_type_details()
                .payload
                .type_name()
                .to_string(),
            c.max_clients().to_string(),
            c.max_servers().to_string(),
            c.max_nodes().to_string(),
        ];
        let opened = BTreeMap::from([(select.name().as_str().to_string(), values)]);
        let columns = [
            "service",
            "request",
            "response",
            "client -> server",
            "max clients",
            "max servers",
            "max nodes",
        ];
        match table_under(&doc, "### Request-response service", &columns) {
            Ok(t) => compare_services(
                "request-response service",
                &t,
                &columns,
                &["client -> server"],
                &domain,
                &opened,
                &mut errors,
            ),
            Err(e) => errors.push(e),
        }

        // Every service the names module knows is in one of the tables.
        for name in d.names.all() {
            let pattern = name.replacen(&format!("quad/{domain}/"), "`quad/<domain>/", 1) + "`";
            if !doc.contains(&pattern) {
                errors.push(format!(
                    "service {pattern} (ServiceNames::all) is not in the doc"
                ));
            }
        }
        assert_agrees("services", &errors);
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
}
