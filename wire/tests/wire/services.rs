//! The service tables of `docs/protocol.md` (names, payload types and every QoS setting) and
//! of the README (names, patterns, messages), and the README's `bench services` listing, read
//! back from services opened the way the processes open them (`quad_wire::ipc::Domain`).

use crate::markdown::{Table, assert_agrees, assert_agrees_in, doc, read, table_under};
use iceoryx2::prelude::ZeroCopySend;
use quad_wire::ipc::settings::{self, Pattern};
use quad_wire::ipc::*;
use std::collections::BTreeMap;
use std::fmt::Debug;

/// The priority that stands for `<P>` when the test opens the priority claim service.
const SOME_PRIORITY: u8 = 7;

/// A service name of the doc (`quad/<domain>/...`, `<P>`) for the test's domain.
fn concrete(pattern: &str, domain: &str) -> String {
    pattern
        .replace("<domain>", domain)
        .replace("<P>", &SOME_PRIORITY.to_string())
}

/// A domain of the test's own, with every service of the table opened on it.
struct Opened {
    domain: String,
    d: Domain,
    pubsub: BTreeMap<String, Vec<String>>,
    event: BTreeMap<String, Vec<String>>,
    request_response: BTreeMap<String, Vec<String>>,
    header_errors: Vec<String>,
    /// The services themselves: a service exists while one of its port factories does.
    _held: Vec<Box<dyn std::any::Any>>,
}

fn pubsub_row<T: Debug + ZeroCopySend + 'static>(
    s: PubSub<T>,
    errors: &mut Vec<String>,
    held: &mut Vec<Box<dyn std::any::Any>>,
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
    held.push(Box::new(s));
    (name, values)
}

fn event_row(s: EventService, held: &mut Vec<Box<dyn std::any::Any>>) -> (String, Vec<String>) {
    let c = s.static_config();
    let values = [c.max_notifiers(), c.max_listeners(), c.max_nodes()];
    let values = values.iter().map(ToString::to_string).collect();
    let name = s.name().as_str().to_string();
    held.push(Box::new(s));
    (name, values)
}

fn open_all(label: &str) -> Opened {
    let domain = format!("{label}-{}", std::process::id());
    let d = Domain::join_quietly(&domain, label).expect("join a test domain");
    let (mut header_errors, mut held) = (Vec::new(), Vec::new());
    let (e, h) = (&mut header_errors, &mut held);
    let pubsub = [
        pubsub_row(d.state_service().expect("state"), e, h),
        pubsub_row(d.reference_service().expect("reference"), e, h),
        pubsub_row(d.command_service().expect("command"), e, h),
        pubsub_row(d.events_service().expect("events"), e, h),
        pubsub_row(d.priority_service(SOME_PRIORITY).expect("priority"), e, h),
    ];
    let event = [
        event_row(d.state_ready_service().expect("state/ready"), h),
        event_row(d.command_ready_service().expect("command/ready"), h),
        event_row(d.schedule_sender_service().expect("schedule"), h),
    ];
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
    Opened {
        domain,
        d,
        pubsub: pubsub.into_iter().collect(),
        event: event.into_iter().collect(),
        request_response: BTreeMap::from([(select.name().as_str().to_string(), values)]),
        header_errors,
        _held: {
            held.push(Box::new(select));
            held
        },
    }
}

/// Compares the doc's rows (service pattern first, then the columns named in `columns`)
/// with the services opened, keyed by name; the `skip` column is prose and not compared.
fn compare_services(
    what: &str,
    t: &Table,
    columns: &[&str],
    skip: &str,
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
            .filter(|(_, c)| **c != skip);
        for ((i, column), value) in compared.zip(values) {
            if row[i] != *value {
                errors.push(format!(
                    "{what} `{}`: {column} in the doc `{}`, in the code `{value}`",
                    row[0], row[i]
                ));
            }
        }
    }
    for name in opened.keys().filter(|n| !seen.contains(n)) {
        errors.push(format!(
            "{what} `{name}`: opened by the code, not in the doc"
        ));
    }
}

/// One table of `docs/protocol.md`: its heading, the column that names the ports, its
/// columns, and the settings the processes open it with, per service.
type DocTable<'a> = (
    &'a str,
    &'a str,
    &'a [&'a str],
    &'a BTreeMap<String, Vec<String>>,
);

#[test]
fn the_service_tables_have_the_settings_the_processes_open_with() {
    let o = open_all("protocol-doc");
    let doc = doc();
    let mut errors = o.header_errors.clone();
    let tables: [DocTable; 3] = [
        (
            "### Publish-subscribe services",
            "publishers -> subscribers",
            &[
                "service",
                "payload",
                "publishers -> subscribers",
                "history",
                "subscriber buffer",
                "max publishers",
                "max subscribers",
                "max nodes",
            ],
            &o.pubsub,
        ),
        (
            "### Event services",
            "notifier -> listener",
            &[
                "service",
                "notifier -> listener",
                "max notifiers",
                "max listeners",
                "max nodes",
            ],
            &o.event,
        ),
        (
            "### Request-response service",
            "client -> server",
            &[
                "service",
                "request",
                "response",
                "client -> server",
                "max clients",
                "max servers",
                "max nodes",
            ],
            &o.request_response,
        ),
    ];
    for (heading, prose, columns, opened) in tables {
        match table_under(&doc, heading, columns) {
            Ok(t) => compare_services(heading, &t, columns, prose, &o.domain, opened, &mut errors),
            Err(e) => errors.push(e),
        }
    }
    assert_agrees("services", &errors);
}

/// The README's words for a pattern.
fn readme_pattern(p: Pattern) -> &'static str {
    match p {
        Pattern::PublishSubscribe => "publish-subscribe",
        Pattern::Event => "event",
        Pattern::RequestResponse => "request-response",
    }
}

#[test]
fn the_readme_names_every_service_with_its_pattern_and_message() {
    let readme = read("README.md");
    let columns = ["service", "pattern", "message", "from -> to"];
    let t = match table_under(&readme, "### Domains and services", &columns) {
        Ok(t) => t,
        Err(e) => return assert_agrees_in("README.md", "services", &[e]),
    };
    let mut errors = Vec::new();
    let table = settings::all();
    for s in &table {
        let name = format!("quad/D/{}", s.name.replace("<P>", "P"));
        let types: Vec<&str> = s.types.iter().map(|(_, t)| t.name.as_str()).collect();
        let message = if types.is_empty() {
            "-".to_string()
        } else {
            types.join(" / ")
        };
        let want = [name.as_str(), readme_pattern(s.pattern), &message];
        match t.rows.iter().find(|r| r[0] == name) {
            Some(row) if row[..3] == want => {}
            Some(row) => errors.push(format!(
                "`{name}`: the README has {:?}, the code {want:?}",
                &row[..3]
            )),
            None => errors.push(format!("`{name}`: not in the README's table")),
        }
    }
    if t.rows.len() != table.len() {
        errors.push(format!(
            "{} rows for {} services",
            t.rows.len(),
            table.len()
        ));
    }
    assert_agrees_in("README.md", "services", &errors);
}

#[test]
fn the_readme_shows_what_bench_services_lists() {
    let o = open_all("readme-services");
    let prefix = format!("quad/{}/", o.domain);
    // The services `bench services` lists on a running domain: every one of ServiceNames::all.
    let listed: Vec<String> = list_services_detailed(Some(&o.domain))
        .into_iter()
        .filter(|(n, _)| o.d.names.all().contains(n))
        .map(|(n, what)| format!("{}  {what}", n.replacen(&prefix, "quad/quad/", 1)))
        .collect();
    let readme = read("README.md");
    let block = readme
        .split("`bench services [--domain D]` lists them")
        .nth(1)
        .and_then(|rest| rest.split("```").nth(1))
        .map(|b| b.trim().lines().map(str::to_string).collect::<Vec<_>>());
    assert_eq!(block, Some(listed), "README.md, the `bench services` block");
}
