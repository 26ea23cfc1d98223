//! The numbers README.md and docs/protocol.md write without a constant's name beside them,
//! each checked against what the code has: the errors they quote (built here from the code's
//! own error type), the plant's notice summary (against its format string), iceoryx2's
//! defaults, the services' limits (`quad_wire::ipc::settings`), the crates table (each
//! manifest's `description`), and the few literals of other crates the prose relies on (by
//! their code in the named file).

use crate::markdown::{assert_agrees_in, flat, read, table_under};
use quad_wire::ipc::settings::{self, Difference};
use quad_wire::ipc::{IpcError, MAX_CONTROLLERS};

/// Each phrase of `doc` that is not in it (white space as one space).
fn missing(doc: &str, phrases: &[String]) -> Vec<String> {
    let text = flat(&read(doc));
    let absent = phrases.iter().filter(|p| !text.contains(&flat(p)));
    absent
        .map(|p| format!("no \"{p}\" (the code's numbers)"))
        .collect()
}

/// The two errors docs/protocol.md quotes, as the code words them.
fn quoted_errors() -> [String; 2] {
    let (service, domain) = ("quad/D/state".to_string(), "D".to_string());
    let other_type = IpcError::IncompatibleType {
        service: service.clone(),
        domain: domain.clone(),
        differences: vec![Difference {
            setting: "payload",
            existing: "quad::StateV0 (104 bytes, alignment 8)".into(),
            required: settings::STATE.describe().types[0].1.to_string(),
            at_least: false,
        }],
    };
    let fewer = IpcError::IncompatibleSettings {
        service,
        domain,
        differences: vec![Difference {
            setting: "max_subscribers",
            existing: "8".into(),
            required: settings::STATE.settings.max_subscribers.to_string(),
            at_least: true,
        }],
        reason: String::new(),
    };
    [other_type.to_string(), fewer.to_string()]
}

#[test]
fn the_protocol_states_the_numbers_of_the_code() {
    let defaults = iceoryx2::config::Config::default().defaults;
    let (pubsub, event, rr) = (
        &defaults.publish_subscribe,
        &defaults.event,
        &defaults.request_response,
    );
    let mut phrases = quoted_errors().to_vec();
    phrases.extend([
        format!(
            "**Max nodes** is {}, fewer than iceoryx2's default of {} for publish-subscribe",
            settings::STATE.settings.max_nodes,
            pubsub.max_nodes
        ),
        format!(
            "subscriber max borrowed samples {}",
            pubsub.subscriber_max_borrowed_samples
        ),
        format!("iceoryx2's default for event services, {}", event.max_nodes),
        format!(
            "iceoryx2's default for request-response services, {}",
            rr.max_nodes
        ),
        format!(
            "{} active requests per client, response buffer {}",
            rr.max_active_requests_per_client, rr.max_response_buffer_size
        ),
        format!(
            "`domain D already has {MAX_CONTROLLERS} controllers, the most its plant tells apart"
        ),
    ]);
    // What the prose calls iceoryx2's defaults the table states as such.
    assert_eq!(settings::STATE_READY.settings.max_nodes, event.max_nodes);
    assert_eq!(settings::SELECT.settings.max_nodes, rr.max_nodes);
    assert_agrees_in(
        "docs/protocol.md",
        "numbers",
        &missing("docs/protocol.md", &phrases),
    );
}

#[test]
fn the_readme_states_the_numbers_of_the_code() {
    let phrases = [format!(
        "`domain D already has {MAX_CONTROLLERS} controllers, the most its plant tells apart"
    )];
    assert_agrees_in("README.md", "numbers", &missing("README.md", &phrases));
}

/// Literals of other crates the prose states, and the code that has them there: (document,
/// phrase, file, code). A change of the code fails here until the prose follows.
const LITERALS: [(&str, &str, &str, &str); 4] = [
    (
        "docs/protocol.md",
        "finds the command after its 5 ms wait times out",
        "plant/src/process/ipc_port.rs",
        "(Clock::Lockstep { .. }, _) => self.wake_ups.wait(l, Duration::from_millis(5))",
    ),
    (
        "docs/protocol.md",
        "blocks on the listener's file descriptor with a 20 ms timeout",
        "controller/src/process.rs",
        ".wait(&self.ports.state_ready, Duration::from_millis(20))",
    ),
    (
        "README.md",
        "`controller run --priority P` (0-255, higher wins, default `DEFAULT_PRIORITY` (100))",
        "controller/src/args.rs",
        "(0-255, higher wins). #[arg(long, default_value_t = DEFAULT_PRIORITY)] pub priority: u8,",
    ),
    (
        "docs/protocol.md",
        "The reference controller checks once a second.",
        "controller/src/process.rs",
        "self.last_state.elapsed() > Duration::from_secs(1)",
    ),
];

#[test]
fn the_literals_the_prose_states_are_in_the_code() {
    for (doc, phrase, file, code) in LITERALS {
        let source = flat(&read(file));
        assert!(
            source.contains(&flat(code)),
            "{file} no longer has `{code}`, which {doc} states as \"{phrase}\": update the prose"
        );
        assert_agrees_in(doc, "literals", &missing(doc, &[phrase.to_string()]));
    }
}

/// Whether `line` is an output of the format string `fmt` (`{...}` matches anything).
fn matches_format(line: &str, fmt: &str) -> bool {
    let parts: Vec<&str> = fmt
        .split('{')
        .enumerate()
        .map(|(i, p)| {
            if i == 0 {
                p
            } else {
                p.split_once('}').map_or(p, |(_, rest)| rest)
            }
        })
        .collect();
    let mut rest = line;
    for (i, part) in parts.iter().enumerate() {
        match rest.find(part) {
            Some(at) if i > 0 || at == 0 => rest = &rest[at + part.len()..],
            _ => return false,
        }
    }
    parts
        .last()
        .is_none_or(|p| p.is_empty() || line.ends_with(p))
}

#[test]
fn the_quoted_notice_summary_is_what_the_plant_prints() {
    let log = flat(&read("plant/src/log/notices.rs"));
    let fmt = log
        .split("\"plant: {total} more notices")
        .nth(1)
        .and_then(|f| f.split('"').next())
        .map(|f| format!("plant: {{total}} more notices{f}"))
        .expect("plant/src/log/notices.rs prints a summary of the notices held");
    let limit = crate::prose::source_consts("CONTROLLER_NOTICES_PER_SECOND");
    let fmt = fmt.replace("{CONTROLLER_NOTICES_PER_SECOND}", &limit[0].1);
    let kinds = log
        .split("const LIMITED")
        .nth(1)
        .and_then(|l| l.split("];").next())
        .unwrap_or("")
        .to_string();
    let doc = read("docs/protocol.md");
    let quoted: Vec<String> = crate::markdown::code_spans(&doc)
        .into_iter()
        .filter(|s| s.contains("more notices"))
        .collect();
    assert!(!quoted.is_empty(), "docs/protocol.md quotes no summary");
    for q in quoted {
        assert!(
            matches_format(&q, &fmt),
            "docs/protocol.md quotes `{q}`, the plant prints `{fmt}`"
        );
        let named = q
            .split("): ")
            .nth(1)
            .and_then(|k| k.split(';').next())
            .unwrap_or("");
        for kind in named.split(", ") {
            let kind = kind.trim_start_matches(|c: char| c.is_ascii_digit() || c == ' ');
            assert!(
                kinds.contains(&format!("\"{kind}\"")),
                "`{kind}` is not a kind of LIMITED: {kinds}"
            );
        }
    }
    assert!(
        matches_format("a 1 b 2 c", "a {x} b {} c") && !matches_format("a 1 c", "a {x} b {} c")
    );
}

#[test]
fn the_readme_lists_every_crate_with_its_description() {
    let manifest = read("Cargo.toml");
    let members = manifest
        .split("members = [")
        .nth(1)
        .and_then(|m| m.split(']').next())
        .expect("members");
    let readme = read("README.md");
    let t = table_under(&readme, "## Layout", &["directory", "crate", "owns"])
        .unwrap_or_else(|e| panic!("README.md: {e}"));
    let mut want = Vec::new();
    for dir in members
        .split(',')
        .map(|m| m.trim().trim_matches('"'))
        .filter(|d| !d.is_empty())
    {
        let text = read(&format!("{dir}/Cargo.toml"));
        let field = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key))
                .map(|v| v.trim_matches('"').replace("\\\"", "\""))
        };
        let (name, description) = (field("name = "), field("description = "));
        want.push(vec![
            format!("{dir}/"),
            name.unwrap_or_default(),
            description.unwrap_or_default(),
        ]);
    }
    assert_eq!(
        t.rows, want,
        "README.md's layout table: (directory, crate, description) of each member, in order"
    );
}

/// The field `field` of the paper's vehicle, `Vehicle::DRAGANFLY_X_PRO` in
/// `engine/src/vehicle.rs`, read from its source.
fn vehicle(field: &str) -> f64 {
    let source = read("engine/src/vehicle.rs");
    let body = source
        .split("DRAGANFLY_X_PRO: Vehicle = Vehicle {")
        .nth(1)
        .and_then(|b| b.split('}').next())
        .expect("engine/src/vehicle.rs defines DRAGANFLY_X_PRO");
    body.lines()
        .find_map(|l| l.trim().strip_prefix(&format!("{field}: ")))
        .and_then(|v| v.trim_end_matches(',').parse().ok())
        .unwrap_or_else(|| panic!("DRAGANFLY_X_PRO has no number `{field}`"))
}

#[test]
fn the_voltage_limits_and_the_timeout_are_the_vehicles_and_the_plants() {
    let v_max = vehicle("v_max");
    let u_max = format!("{:.2}", v_max * v_max);
    // v_h^2 = m g / (4 k_f) (eqs. 48-49).
    let hover = format!(
        "{:.2}",
        vehicle("mass") * vehicle("g") / (4.0 * vehicle("kf"))
    );
    let protocol = [
        format!("saturated to `[0, {v_max}^2]` = `[0, {u_max}]`"),
        format!("`[0, v_max^2] = [0, {v_max}^2] = [0, {u_max}]` V^2"),
        format!("`v_h^2 = m g / (4 k_f)` is {hover} V^2"),
        format!("finite `u` outside `[0, {u_max}]` V^2"),
        format!("every rotor at `v_h^2` = {hover} V^2"),
    ];
    let readme = [format!(
        "`--command-timeout {}`",
        constant("DEFAULT_COMMAND_TIMEOUT_TICKS")
    )];
    for (doc, phrases) in [
        ("docs/protocol.md", &protocol[..]),
        ("README.md", &readme[..]),
    ] {
        assert_agrees_in(doc, "the vehicle's numbers", &missing(doc, phrases));
    }
}

/// The value of the one `const name` of the sources, as a number.
fn constant(name: &str) -> u64 {
    let c = crate::prose::source_consts(name);
    match c.as_slice() {
        [(_, v)] => v
            .replace('_', "")
            .parse()
            .unwrap_or_else(|_| panic!("{name} = {v}")),
        _ => panic!("`{name}`: declared as {c:?}, not once"),
    }
}

/// The number `field: N,` of the preset parameters' defaults (`Params::DEFAULT` in
/// `engine/src/scenario/preset.rs`).
fn preset_default(field: &str) -> String {
    let source = read("engine/src/scenario/preset.rs");
    let body = source
        .split("pub const DEFAULT: Params = Params {")
        .nth(1)
        .and_then(|b| b.split('}').next())
        .expect("engine/src/scenario/preset.rs defines Params::DEFAULT");
    let value = body
        .lines()
        .find_map(|l| l.trim().strip_prefix(&format!("{field}: ")))
        .unwrap_or_else(|| panic!("Params::DEFAULT has no `{field}`"));
    let v: f64 = value.trim_end_matches(',').parse().expect("a number");
    v.to_string()
}

#[test]
fn the_readme_states_the_defaults_of_the_code() {
    let takeover = constant("DEFAULT_TAKEOVER_TICKS");
    let d = preset_default;
    let phrases = [
        format!(
            "| {takeover} ticks ({} s) |",
            quad_wire::Tick(takeover).seconds()
        ),
        format!(
            "if it answers again within {} ticks",
            constant("REJOIN_GRACE_TICKS")
        ),
        format!(
            "with the same defaults: rotor {}, delta {}, at {} s, from {} s to {} s, {} s)",
            d("rotor"),
            d("delta"),
            d("at"),
            d("from"),
            d("to"),
            d("duration")
        ),
    ];
    assert_agrees_in("README.md", "defaults", &missing("README.md", &phrases));
}
