//! The iceoryx2 plumbing every process shares, one concern per module: [`names`] (the domain
//! and its service names), [`open`] (node creation without iceoryx2's "no config file" warning,
//! and opening each service with the same QoS on every side), [`signals`] (SIGINT/SIGTERM as a
//! shutdown request), [`clock`] (the monotonic clock), [`cleanup`] (listing services, removing
//! what crashed processes left), [`liveness`] (which processes have a live node), [`rt`] (real-time process settings) and [`error`] ([`IpcError`]). Everything is re-exported here, at `quad_wire::ipc::*`.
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
pub mod rt;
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
    Domain, FLOODED_STEP, SPURIOUS_WAKE_UPS, WakeUps, config, listener, notifier, publisher,
    subscriber, wait_for,
};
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
