//! The iceoryx2 plumbing every process shares, one concern per module: [`settings`] (the table
//! of every service: name, payload type and QoS), [`names`] (the domain and its service names),
//! [`open`] (node creation without iceoryx2's "no config file" warning, and opening each
//! service with its settings), [`protocol_file`] (`wire/protocol.json`, the table and the
//! messages for clients in other languages), [`signals`] (SIGINT/SIGTERM as a shutdown
//! request), [`clock`] (the monotonic clock), [`cleanup`] (listing services, removing what
//! crashed processes left), [`liveness`] (which processes have a live node), [`rt`] (real-time
//! process settings) and [`error`] ([`IpcError`]). Everything is re-exported here, at
//! `quad_wire::ipc::*`.
//!
//! **Naming.** Every service of a domain `D` is named `quad/D/<service>` (see [`ServiceNames`])
//! under iceoryx2's default global prefix, so two domains never share a service (iceoryx2 keys a
//! service by a hash of its name) and `iox2 service list` shows them all with no extra setup.

pub mod cleanup;
pub mod clock;
pub mod error;
pub mod liveness;
pub mod names;
pub mod open;
pub mod protocol_file;
pub mod rt;
pub mod settings;
pub mod signals;

use iceoryx2::prelude::ipc;
use iceoryx2::service::port_factory::{event, publish_subscribe, request_response};

/// The wire types, here too, so that a process names everything it speaks from one module.
pub use crate::messages::*;
pub use cleanup::{cleanup_dead_nodes, list_services, list_services_detailed};
pub use clock::monotonic_ns;
pub use error::{IpcError, failed};
pub use iceoryx2::port::update_connections::UpdateConnections;
/// iceoryx2's port types, for a client that names the ports it opens.
pub use iceoryx2::port::{
    listener::Listener, notifier::Notifier, publisher::Publisher, subscriber::Subscriber,
};
pub use iceoryx2::prelude::PortFactory;
pub use liveness::alive_node_pids;
pub use names::{DEFAULT_DOMAIN, ServiceNames, check_domain};
pub use open::{
    DEAD_NODE_WAIT, Domain, FLOODED_STEP, OPEN_ATTEMPTS, OPEN_RETRY_DELAY, SPURIOUS_WAKE_UPS,
    WakeUps, config, listener, notifier, publisher, subscriber, wait_for,
};
pub use protocol_file::{PROTOCOL_FILE, REGENERATE, protocol_json};
pub use signals::{install_signal_handlers, shutdown_requested, shutdown_signal};

/// The iceoryx2 service flavour used throughout (inter-process, single-threaded ports).
pub type Ipc = ipc::Service;

/// A publish-subscribe service of this crate.
pub type PubSub<T> = publish_subscribe::PortFactory<Ipc, T, ()>;
/// The controller's request-response service for `controller select`.
pub type SelectService =
    request_response::PortFactory<Ipc, SelectRequestV1, (), SelectResponseV1, ()>;
/// A `controller select` request the controller holds until the switch has happened.
pub type ActiveSelect =
    iceoryx2::active_request::ActiveRequest<Ipc, SelectRequestV1, (), SelectResponseV1, ()>;
/// An event service (wake-ups).
pub type EventService = event::PortFactory<Ipc>;

/// The payload type name iceoryx2 compares at open (`quad::StateV1`).
pub(crate) fn type_name<T: iceoryx2::prelude::ZeroCopySend>() -> &'static str {
    // SAFETY: the contract of `type_name` is that every type sharing the name has the same
    // layout. This crate's messages keep it (`#[repr(C)]`, and the version in the name is bumped
    // with every layout change, see `messages`); and here the name is only described (in errors,
    // the settings table and `wire/protocol.json`), never used to reinterpret memory.
    unsafe { <T as iceoryx2::prelude::ZeroCopySend>::type_name() }
}
