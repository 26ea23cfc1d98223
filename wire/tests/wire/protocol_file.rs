//! `wire/protocol.json`, the file clients in other languages read (the Python example does, at
//! start-up), is the output of `quad_wire::ipc::protocol_json` for the code as it is: the
//! services' table, the open-retry rule, the layouts and the constants. Set
//! `QUAD_WRITE_PROTOCOL_FILE=1` to rewrite it (`quad_wire::ipc::REGENERATE`).

use crate::markdown::root;
use quad_wire::ipc::{PROTOCOL_FILE, REGENERATE, protocol_json};

#[test]
fn the_committed_protocol_file_is_generated_from_the_code() {
    let path = root().join(PROTOCOL_FILE);
    let want = protocol_json();
    if std::env::var_os("QUAD_WRITE_PROTOCOL_FILE").is_some() {
        std::fs::write(&path, &want)
            .unwrap_or_else(|e| panic!("cannot write {PROTOCOL_FILE}: {e}"));
    }
    let got = std::fs::read_to_string(&path).unwrap_or_default();
    if got != want {
        let line = got
            .lines()
            .zip(want.lines())
            .position(|(g, w)| g != w)
            .unwrap_or(got.lines().count().min(want.lines().count()));
        panic!(
            "{PROTOCOL_FILE} differs from the code from line {}:\n  committed: {}\n  the code:  {}\n\
             regenerate it: {REGENERATE}",
            line + 1,
            got.lines().nth(line).unwrap_or("(nothing)"),
            want.lines().nth(line).unwrap_or("(nothing)")
        );
    }
}

#[test]
fn the_protocol_file_is_json_with_every_service_of_the_table() {
    let j: serde_json::Value = serde_json::from_str(&protocol_json()).expect("JSON");
    for s in quad_wire::ipc::settings::all() {
        let entry = &j["services"][s.name];
        assert_eq!(entry["pattern"], s.pattern.name(), "{}", s.name);
        for (setting, value) in &s.settings {
            assert_eq!(entry["settings"][setting], *value, "{}: {setting}", s.name);
        }
        for (what, t) in &s.types {
            assert_eq!(entry[what], t.name.as_str(), "{}: {what}", s.name);
        }
    }
    for c in quad_wire::protocol::constants() {
        assert_eq!(j["constants"][c.name], c.value, "{}", c.name);
    }
}
