//! A service that exists with other settings than this binary's (an old client, or a client of
//! one's own written with other numbers), created here by hand with iceoryx2's builder: the
//! open fails at once with an error naming the service, each setting with the existing and the
//! required value, and what to do; a service offering more than required opens.

use iceoryx2::prelude::*;
use quad_wire::ipc::settings::Difference;
use quad_wire::ipc::{Domain, EventService, IpcError, PubSub, StateV1};
use std::time::{Duration, Instant};

fn domain(label: &str) -> Domain {
    Domain::join_quietly(&format!("{label}-{}", std::process::id()), "open-errors").unwrap()
}

/// The state service as the Python example created it before its settings came from
/// `wire/protocol.json`: 8 subscribers.
fn state_by_hand(d: &Domain, max_subscribers: usize) -> PubSub<StateV1> {
    let name = ServiceName::new(&d.names.state()).unwrap();
    d.node
        .service_builder(&name)
        .publish_subscribe::<StateV1>()
        .history_size(1)
        .subscriber_max_buffer_size(64)
        .max_publishers(2)
        .max_subscribers(max_subscribers)
        .max_nodes(16)
        .create()
        .unwrap()
}

fn expect_err<T>(r: Result<T, IpcError>, what: &str) -> IpcError {
    match r {
        Ok(_) => panic!("{what} opened"),
        Err(e) => e,
    }
}

#[test]
fn a_state_service_with_fewer_subscribers_is_named_with_both_numbers() {
    let d = domain("fewer-subscribers");
    let _old = state_by_hand(&d, 8);
    let t0 = Instant::now();
    let e = expect_err(d.state_service(), "a state service of 8 subscribers");
    assert!(
        t0.elapsed() < Duration::from_millis(500),
        "retried: {:?}",
        t0.elapsed()
    );
    let IpcError::IncompatibleSettings {
        service,
        differences,
        ..
    } = &e
    else {
        panic!("{e:?}");
    };
    assert_eq!(service, &d.names.state());
    let want = Difference {
        setting: "max_subscribers",
        existing: "8".into(),
        required: quad_wire::ipc::settings::STATE
            .settings
            .max_subscribers
            .to_string(),
        at_least: true,
    };
    assert_eq!(differences, &[want]);
    let text = e.to_string();
    let domain = &d.names.domain;
    for part in [
        format!("service '{service}' exists with other settings"),
        "max_subscribers 8 (this binary needs at least 12)".to_string(),
        format!("stop every process on domain {domain} and start again"),
        "the settings of wire/protocol.json".to_string(),
    ] {
        assert!(text.contains(&part), "no `{part}` in: {text}");
    }
    assert!(!text.contains("rebuild"), "{text}");
}

#[test]
fn more_than_this_binary_needs_is_no_difference() {
    let d = domain("more-subscribers");
    let _roomy = state_by_hand(&d, 40);
    assert!(d.state_service().is_ok());
}

#[test]
fn a_wake_up_event_with_fewer_ports_is_named_port_by_port() {
    let d = domain("fewer-ports");
    let name = ServiceName::new(&d.names.state_ready()).unwrap();
    let _old: EventService = d
        .node
        .service_builder(&name)
        .event()
        .max_notifiers(8)
        .max_listeners(8)
        .create()
        .unwrap();
    let e = expect_err(d.state_ready_service(), "a state/ready event of 8 ports");
    let text = e.to_string();
    for part in [
        "max_notifiers 8 (this binary needs at least 12)",
        "max_listeners 8 (this binary needs at least 12)",
    ] {
        assert!(text.contains(part), "no `{part}` in: {text}");
    }
}

/// Another layout under another version name.
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("quad::StateV0")]
struct OldState {
    tick: u64,
    x: [f64; 12],
}

#[test]
fn another_message_version_is_named_with_both_types() {
    let d = domain("other-version");
    let name = ServiceName::new(&d.names.state()).unwrap();
    let _old = d
        .node
        .service_builder(&name)
        .publish_subscribe::<OldState>()
        .create()
        .unwrap();
    let e = expect_err(d.state_service(), "a quad::StateV0 service");
    assert!(matches!(e, IpcError::IncompatibleType { .. }), "{e:?}");
    let text = e.to_string();
    let part = "payload quad::StateV0 (104 bytes, alignment 8) (this binary needs quad::StateV1 (264 bytes, alignment 8))";
    assert!(text.contains(part), "no `{part}` in: {text}");
}
