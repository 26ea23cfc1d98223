//! The iceoryx2 plumbing every process shares: the domain and its service names, node creation
//! without iceoryx2's "no config file" warning, opening each service with the same QoS on every
//! side, signal handling, and the monotonic clock.
//!
//! **Naming.** Every service of a domain `D` is named `quad/D/<service>` (see [`ServiceNames`])
//! under iceoryx2's default global prefix, so two domains never share a service (iceoryx2 keys a
//! service by a hash of its name) and `iox2 service list` shows them all with no extra setup.

pub mod messages;
pub mod rt;

use iceoryx2::config::Config;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
pub use iceoryx2::port::update_connections::UpdateConnections;
pub use iceoryx2::prelude::PortFactory;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::builder::request_response::{
    RequestResponseOpenError, RequestResponseOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe, request_response};
pub use messages::*;
use std::fmt::Debug;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::Duration;

/// The domain used when `--domain` is not given.
pub const DEFAULT_DOMAIN: &str = "quad";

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

/// Schedules longer than this are refused (the fault service keeps them all as history).
pub const MAX_SCHEDULE_EVENTS: usize = 1000;

/// Checks a domain name: 1-64 characters of `A-Z a-z 0-9 _ -`.
///
/// ```
/// assert!(quad_wire::ipc::check_domain("quad").is_ok());
/// assert!(quad_wire::ipc::check_domain("a/b").is_err());
/// ```
pub fn check_domain(domain: &str) -> Result<String, String> {
    if !domain.is_empty()
        && domain.len() <= 64
        && domain
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        Ok(domain.to_string())
    } else {
        Err(format!(
            "domain must be 1-64 characters of A-Z a-z 0-9 _ -, got '{domain}'"
        ))
    }
}

/// The service names of one domain.
#[derive(Clone, Debug)]
pub struct ServiceNames {
    pub domain: String,
}

impl ServiceNames {
    pub fn new(domain: &str) -> Self {
        Self {
            domain: domain.to_string(),
        }
    }
    fn name(&self, s: &str) -> String {
        format!("quad/{}/{s}", self.domain)
    }
    /// Plant -> controller: [`StateV1`], every tick.
    pub fn state(&self) -> String {
        self.name("state")
    }
    /// Plant -> controller: [`ReferenceV1`], when it changes.
    pub fn reference(&self) -> String {
        self.name("reference")
    }
    /// Controller -> plant: [`CommandV1`], every tick.
    pub fn command(&self) -> String {
        self.name("command")
    }
    /// Fault injector -> plant: [`EventV1`] (faults, reference changes, schedules).
    pub fn events(&self) -> String {
        self.name("events")
    }
    /// `controller select` -> controller: request-response.
    pub fn select(&self) -> String {
        self.name("controller/select")
    }
    /// Event: a new state was published.
    pub fn state_ready(&self) -> String {
        self.name("state/ready")
    }
    /// Event: a new command was published.
    pub fn command_ready(&self) -> String {
        self.name("command/ready")
    }
    /// Every name, for documentation and tests.
    pub fn all(&self) -> [String; 7] {
        [
            self.state(),
            self.reference(),
            self.command(),
            self.events(),
            self.select(),
            self.state_ready(),
            self.command_ready(),
        ]
    }
}

/// iceoryx2's configuration: the built-in defaults, passed explicitly to every node so that
/// iceoryx2 neither searches for a config file nor warns that it found none.
pub fn config() -> Config {
    Config::default()
}

/// One process's connection to a domain: its iceoryx2 node and the service names.
pub struct Domain {
    pub node: Node<Ipc>,
    pub names: ServiceNames,
}

fn service_name(s: &str) -> Result<ServiceName, String> {
    ServiceName::new(s).map_err(|e| format!("invalid service name '{s}': {e:?}"))
}

/// How many times to retry an open that raced with a peer creating or removing the service.
const OPEN_RETRIES: usize = 50;

impl Domain {
    /// Creates the node `quad/<domain>/<role>`. Installs the SIGINT/SIGTERM handler first (see
    /// [`shutdown_requested`]); iceoryx2's own handler is disabled.
    pub fn join(domain: &str, role: &str) -> Result<Self, String> {
        let domain = check_domain(domain)?;
        install_signal_handlers();
        let node_name = format!("quad/{domain}/{role}");
        let node = NodeBuilder::new()
            .name(
                &NodeName::new(&node_name)
                    .map_err(|e| format!("invalid node name '{node_name}': {e:?}"))?,
            )
            .config(&config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(|e| format!("cannot create the iceoryx2 node '{node_name}': {e}"))?;
        Ok(Self {
            node,
            names: ServiceNames::new(&domain),
        })
    }

    fn pubsub<T: Debug + ZeroCopySend + 'static>(
        &self,
        name: &str,
        history: usize,
        buffer: usize,
        max_publishers: usize,
    ) -> Result<PubSub<T>, String> {
        let sn = service_name(name)?;
        let type_name = unsafe { <T as ZeroCopySend>::type_name() };
        let mut last = String::new();
        for _ in 0..OPEN_RETRIES {
            match self
                .node
                .service_builder(&sn)
                .publish_subscribe::<T>()
                .history_size(history)
                .subscriber_max_buffer_size(buffer)
                .max_publishers(max_publishers)
                .max_subscribers(8)
                .max_nodes(16)
                .open_or_create()
            {
                Ok(s) => return Ok(s),
                Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    PublishSubscribeOpenError::IncompatibleTypes,
                )) => {
                    return Err(format!(
                        "service '{name}' carries a different message type or version than this binary's {type_name}: rebuild all three binaries from the same source"
                    ));
                }
                Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    e @ (PublishSubscribeOpenError::DoesNotSupportRequestedAmountOfPublishers
                    | PublishSubscribeOpenError::DoesNotSupportRequestedAmountOfSubscribers
                    | PublishSubscribeOpenError::DoesNotSupportRequestedMinHistorySize
                    | PublishSubscribeOpenError::DoesNotSupportRequestedMinBufferSize
                    | PublishSubscribeOpenError::IncompatibleMessagingPattern),
                )) => {
                    return Err(format!(
                        "service '{name}' was created with other settings ({e:?}): rebuild all three binaries from the same source"
                    ));
                }
                Err(e) => {
                    last = e.to_string();
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        }
        Err(format!("cannot open service '{name}': {last}"))
    }

    /// [`ServiceNames::state`]: history 1, so a late controller gets the state it must answer.
    pub fn state_service(&self) -> Result<PubSub<StateV1>, String> {
        self.pubsub(&self.names.state(), 1, 64, 2)
    }
    /// [`ServiceNames::reference`]: history 1, the reference in force.
    pub fn reference_service(&self) -> Result<PubSub<ReferenceV1>, String> {
        self.pubsub(&self.names.reference(), 1, 16, 2)
    }
    /// [`ServiceNames::command`].
    pub fn command_service(&self) -> Result<PubSub<CommandV1>, String> {
        self.pubsub(&self.names.command(), 0, 64, 4)
    }
    /// [`ServiceNames::events`]: history of a whole schedule, for a plant that starts later.
    pub fn events_service(&self) -> Result<PubSub<EventV1>, String> {
        self.pubsub(
            &self.names.events(),
            MAX_SCHEDULE_EVENTS + 1,
            MAX_SCHEDULE_EVENTS + 64,
            8,
        )
    }

    /// [`ServiceNames::select`].
    pub fn select_service(&self) -> Result<SelectService, String> {
        let name = self.names.select();
        let sn = service_name(&name)?;
        let mut last = String::new();
        for _ in 0..OPEN_RETRIES {
            match self
                .node
                .service_builder(&sn)
                .request_response::<SelectRequestV1, SelectResponseV1>()
                .max_clients(8)
                .max_servers(2)
                .open_or_create()
            {
                Ok(s) => return Ok(s),
                Err(RequestResponseOpenOrCreateError::RequestResponseOpenError(
                    RequestResponseOpenError::IncompatibleRequestOrResponseType,
                )) => {
                    return Err(format!(
                        "service '{name}' carries a different message version than this binary's quad::SelectRequestV1/SelectResponseV1: rebuild all binaries from the same source"
                    ));
                }
                Err(e) => {
                    last = e.to_string();
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        }
        Err(format!("cannot open service '{name}': {last}"))
    }

    fn event(&self, name: &str) -> Result<EventService, String> {
        let sn = service_name(name)?;
        let mut last = String::new();
        for _ in 0..OPEN_RETRIES {
            match self
                .node
                .service_builder(&sn)
                .event()
                .max_notifiers(8)
                .max_listeners(8)
                .open_or_create()
            {
                Ok(s) => return Ok(s),
                Err(e) => {
                    last = e.to_string();
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        }
        Err(format!("cannot open service '{name}': {last}"))
    }

    /// [`ServiceNames::state_ready`].
    pub fn state_ready_service(&self) -> Result<EventService, String> {
        self.event(&self.names.state_ready())
    }
    /// [`ServiceNames::command_ready`].
    pub fn command_ready_service(&self) -> Result<EventService, String> {
        self.event(&self.names.command_ready())
    }
}

/// A wake-up pair: the notifier the peer uses and the listener this process blocks on.
pub fn listener(s: &EventService) -> Result<Listener<Ipc>, String> {
    s.listener_builder()
        .create()
        .map_err(|e| format!("cannot create a listener: {e}"))
}

/// See [`listener`].
pub fn notifier(s: &EventService) -> Result<Notifier<Ipc>, String> {
    s.notifier_builder()
        .create()
        .map_err(|e| format!("cannot create a notifier: {e}"))
}

/// Blocks on `l` for at most `timeout` and drains its notifications; errors count as a wake-up.
pub fn wait_for(l: &Listener<Ipc>, timeout: Duration) {
    if l.timed_wait(|_| {}, timeout).is_err() {
        std::thread::yield_now();
    }
}

static SHUTDOWN: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(sig: libc::c_int) {
    SIGNAL.store(sig, Ordering::SeqCst);
    SHUTDOWN.store(true, Ordering::SeqCst);
}

/// Installs SIGINT and SIGTERM handlers that only set a flag (async-signal-safe); the process
/// loops poll [`shutdown_requested`] and return normally, so logs are flushed and iceoryx2
/// resources are released by their destructors.
pub fn install_signal_handlers() {
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return;
    }
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = on_signal as *const () as usize;
        libc::sigemptyset(&mut sa.sa_mask);
        sa.sa_flags = 0;
        libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut());
        libc::sigaction(libc::SIGTERM, &sa, std::ptr::null_mut());
    }
}

/// Whether SIGINT or SIGTERM arrived.
pub fn shutdown_requested() -> bool {
    SHUTDOWN.load(Ordering::Relaxed)
}

/// The signal that requested shutdown, by name.
pub fn shutdown_signal() -> &'static str {
    match SIGNAL.load(Ordering::Relaxed) {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        _ => "signal",
    }
}

/// `CLOCK_MONOTONIC` in nanoseconds (system-wide on Linux, so comparable across processes).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Removes what a domain may have left in `/dev/shm` and `/tmp/iceoryx2` after a crash (files
/// whose names contain the domain's hashed service ids cannot be told apart by name, so this
/// asks iceoryx2 to clean up dead nodes instead). Returns how many dead nodes were cleaned.
pub fn cleanup_dead_nodes() -> usize {
    let cfg = config();
    let mut n = 0;
    let _ = Node::<Ipc>::list(&cfg, |state| {
        if let NodeState::Dead(v) = state
            && v.try_remove_stale_resources().is_ok()
        {
            n += 1;
        }
        CallbackProgression::Continue
    });
    n
}

/// "PublishSubscribe quad::StateV1 history 1" from iceoryx2's debug form of a static config.
fn summarise_pattern(debug: &str) -> String {
    let kind = debug.split('(').next().unwrap_or(debug).to_string();
    let mut parts = vec![kind];
    for chunk in debug.split("payload: TypeDetail").skip(1) {
        if let Some(t) = chunk
            .split("data: \"")
            .nth(1)
            .and_then(|t| t.split('"').next())
        {
            parts.push(t.to_string());
        }
    }
    if let Some(h) = debug
        .split("history_size: ")
        .nth(1)
        .and_then(|t| t.split(',').next())
    {
        parts.push(format!("history {h}"));
    }
    parts.join(" ")
}

/// The services of a domain that exist now (as `iox2 service list` would show them).
pub fn list_services(domain: &str) -> Vec<String> {
    list_services_detailed(Some(domain))
        .into_iter()
        .map(|(n, _)| n)
        .collect()
}

/// Every `quad/...` service that exists now (of one domain, or of all), with its messaging
/// pattern; the same listing `iox2 service list` makes, with the same configuration.
pub fn list_services_detailed(domain: Option<&str>) -> Vec<(String, String)> {
    let prefix = match domain {
        Some(d) => format!("quad/{d}/"),
        None => "quad/".to_string(),
    };
    let mut out = Vec::new();
    let _ = Ipc::list(&config(), |s| {
        let name = s.static_details.name().to_string();
        if name.starts_with(&prefix) {
            out.push((
                name,
                summarise_pattern(&format!("{:?}", s.static_details.messaging_pattern())),
            ));
        }
        CallbackProgression::Continue
    });
    out.sort();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Same field layout as an older plant might have, under an older version name.
    #[derive(Clone, Copy, Debug, ZeroCopySend)]
    #[repr(C)]
    #[type_name("quad::StateV0")]
    struct OldState {
        tick: u64,
        x: [f64; 12],
    }

    #[test]
    fn a_mismatched_message_version_fails_at_open_with_a_clear_error() {
        let domain = format!("wire-test-{}", std::process::id());
        let d = Domain::join(&domain, "test").unwrap();
        let _state = d.state_service().unwrap();
        let err = match d.pubsub::<OldState>(&d.names.state(), 1, 64, 2) {
            Ok(_) => panic!("opened a StateV1 service as StateV0"),
            Err(e) => e,
        };
        assert!(
            err.contains("quad::StateV0") && err.contains("rebuild"),
            "{err}"
        );
        assert_eq!(list_services(&domain), vec![d.names.state()]);
    }

    #[test]
    fn domains_are_checked_and_named_into_every_service() {
        assert!(check_domain("").is_err());
        assert!(check_domain("has space").is_err());
        let n = ServiceNames::new("lab-2");
        assert!(n.all().iter().all(|s| s.starts_with("quad/lab-2/")));
    }
}
