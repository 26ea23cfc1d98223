//! [`PROTOCOL_FILE`], `wire/protocol.json`: the services' table of [`super::settings`], the
//! open-retry rule, the messages' layouts and the wire's constants ([`crate::protocol`]) as
//! JSON, for clients in other languages. The Python example reads it at start-up and opens
//! every service with its settings; the committed file is [`protocol_json`]'s output, which a
//! test of this crate checks (and rewrites on request, saying how).

use super::names::DEFAULT_DOMAIN;
use super::open::{DEAD_NODE_WAIT, OPEN_ATTEMPTS, OPEN_RETRY_DELAY};
use super::settings::{self, ServiceSettings};
use crate::Algorithm;
use crate::protocol::{self, MessageLayout};

/// The committed file, from the repository's root.
pub const PROTOCOL_FILE: &str = "wire/protocol.json";

/// How to rewrite [`PROTOCOL_FILE`] after a change of the table, the messages or the constants.
pub const REGENERATE: &str =
    "QUAD_WRITE_PROTOCOL_FILE=1 cargo test -p quad-wire --test wire protocol_file";

/// A JSON string (the names here hold no control characters).
fn string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// `{"k": v, ...}` of already formatted values, on one line.
fn object<'a>(entries: impl IntoIterator<Item = (&'a str, String)>) -> String {
    let each: Vec<String> = entries
        .into_iter()
        .map(|(k, v)| format!("{}: {v}", string(k)))
        .collect();
    format!("{{{}}}", each.join(", "))
}

/// `"name": {...}` entries, one a line, indented.
fn block(entries: Vec<(String, String)>) -> String {
    let each: Vec<String> = entries
        .into_iter()
        .map(|(k, v)| format!("    {}: {v}", string(&k)))
        .collect();
    format!("{{\n{}\n  }}", each.join(",\n"))
}

fn service(s: &ServiceSettings) -> String {
    let mut entries = vec![("pattern", string(s.pattern.name()))];
    entries.extend(s.types.iter().map(|(what, t)| (*what, string(&t.name))));
    let settings = s.settings.iter().map(|(k, v)| (*k, v.to_string()));
    entries.push(("settings", object(settings)));
    object(entries)
}

fn message(m: &MessageLayout) -> String {
    let fields: Vec<String> = m
        .fields
        .iter()
        .map(|f| {
            let (name, ty) = (string(f.name), string(f.ty));
            format!("[{name}, {ty}, {}, {}]", f.offset, f.size)
        })
        .collect();
    object([
        ("size", m.size.to_string()),
        ("align", m.align.to_string()),
        ("fields", format!("[{}]", fields.join(", "))),
    ])
}

/// The text of [`PROTOCOL_FILE`].
pub fn protocol_json() -> String {
    let about = format!(
        "The services of a domain D, each named quad/D/<service>, with the settings every \
         process opens them with (quad_wire::ipc::settings), how to retry an open that races \
         with a peer, the messages' layouts and the wire's constants (quad_wire::protocol); \
         docs/protocol.md explains them. Generated, do not edit: {REGENERATE}"
    );
    let open = object([
        ("attempts", OPEN_ATTEMPTS.to_string()),
        ("retry_delay_ms", OPEN_RETRY_DELAY.as_millis().to_string()),
        ("dead_node_wait_ms", DEAD_NODE_WAIT.as_millis().to_string()),
    ]);
    let services = settings::all()
        .iter()
        .map(|s| (s.name.to_string(), service(s)))
        .collect();
    let messages = protocol::layouts()
        .iter()
        .map(|m| (m.name.to_string(), message(m)))
        .collect();
    let constants = protocol::constants()
        .iter()
        .map(|c| (c.name.to_string(), c.value.to_string()))
        .collect();
    let algorithms = Algorithm::ALL
        .iter()
        .map(|a| (a.name().to_string(), a.code().to_string()))
        .collect();
    let top = [
        ("about", string(&about)),
        ("default_domain", string(DEFAULT_DOMAIN)),
        ("open", open),
        ("services", block(services)),
        ("messages", block(messages)),
        ("constants", block(constants)),
        ("algorithms", block(algorithms)),
    ];
    let each: Vec<String> = top
        .iter()
        .map(|(k, v)| format!("  {}: {v}", string(k)))
        .collect();
    format!("{{\n{}\n}}\n", each.join(",\n"))
}
