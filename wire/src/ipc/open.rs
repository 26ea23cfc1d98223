//! Joining a domain (node creation with the explicit built-in iceoryx2 configuration) and
//! opening each service with its entry of [`super::settings`], the same on every side, through
//! one open-with-retry loop; a service that exists with other types or settings is reported
//! with what differs.

use super::error::IpcError;
use super::error::failed;
use super::names::{ServiceNames, check_domain};
use super::settings::{self, EventSpec, PubSubSpec, ServiceSettings};
use super::signals::try_install_signal_handlers;
use super::{EventService, Ipc, PubSub, SelectService};
use crate::messages::{
    CommandV1, EventV1, ReferenceV1, SelectRequestV1, SelectResponseV1, StateV1,
};
use iceoryx2::config::Config;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::fmt::{Debug, Display};
use std::time::Duration;

/// iceoryx2's configuration: the built-in defaults, passed explicitly to every node so that
/// iceoryx2 neither searches for a config file nor warns that it found none.
///
/// The first call also sets iceoryx2's *global* configuration to the same defaults: iceoryx2
/// falls back to `Config::global_config()` where no configuration is passed, notably when it
/// removes the stale resources of a dead node whose details it cannot read (after `kill -9`),
/// and that lookup prints "No config file was loaded" (or, worse, loads a config file in
/// `./config/` that the simulation does not use). An empty file is iceoryx2's defaults (every
/// section is `#[serde(default)]`), so the global one is loaded from `/dev/null`.
pub fn config() -> Config {
    static GLOBAL: std::sync::Once = std::sync::Once::new();
    GLOBAL.call_once(|| {
        if let Ok(empty) = iceoryx2::prelude::FilePath::new(b"/dev/null") {
            let _ = Config::setup_global_config_from_file(&empty);
        }
    });
    Config::default()
}

/// One process's connection to a domain: its iceoryx2 node and the service names.
pub struct Domain {
    pub node: Node<Ipc>,
    pub names: ServiceNames,
}

fn service_name(s: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(s).map_err(|source| IpcError::InvalidServiceName {
        name: s.to_string(),
        source,
    })
}

/// How long [`Domain::join`] waits for another process's cleanup of each dead node.
pub const DEAD_NODE_WAIT: Duration = Duration::from_millis(500);

/// How many times to try an open that races with a peer creating or removing the service.
pub const OPEN_ATTEMPTS: usize = 50;
/// The pause between two tries.
pub const OPEN_RETRY_DELAY: Duration = Duration::from_millis(20);

/// Why one try to open a service failed.
enum OpenFailure {
    /// The service exists in a form this binary cannot use: trying again cannot help.
    Fatal(IpcError),
    /// A race with a peer that creates or removes the service (or a passing iceoryx2 error):
    /// try again; iceoryx2's message is kept for the final error.
    Transient(String),
}

/// Calls `attempt` until it opens the service, fails fatally, or [`OPEN_ATTEMPTS`] tries have
/// failed transiently; the one retry loop of every opener.
fn open_with_retry<S>(
    service: &str,
    mut attempt: impl FnMut() -> Result<S, OpenFailure>,
) -> Result<S, IpcError> {
    let mut last = String::new();
    for _ in 0..OPEN_ATTEMPTS {
        match attempt() {
            Ok(s) => return Ok(s),
            Err(OpenFailure::Fatal(e)) => return Err(e),
            Err(OpenFailure::Transient(reason)) => {
                last = reason;
                std::thread::sleep(OPEN_RETRY_DELAY);
            }
        }
    }
    Err(IpcError::Open {
        service: service.to_string(),
        reason: last,
    })
}

/// Whether iceoryx2's open error says the existing service offers less or other than asked
/// for: its three patterns name every such error `DoesNotSupport...` or `Incompatible...`,
/// and `VersionMismatch` for a service of another iceoryx2 version.
fn is_mismatch(debug: &str) -> bool {
    ["DoesNotSupport", "Incompatible", "VersionMismatch"]
        .iter()
        .any(|m| debug.contains(m))
}

impl Domain {
    /// Creates the node `quad/<domain>/<role>`. Installs the SIGINT/SIGTERM handler first (see
    /// [`super::shutdown_requested`]); iceoryx2's own handler is disabled.
    pub fn join(domain: &str, role: &str) -> Result<Self, IpcError> {
        check_domain(domain)?;
        try_install_signal_handlers()?;
        Self::join_quietly(domain, role)
    }

    /// [`Domain::join`] without installing the signal handlers: for a library caller (the
    /// bench's baselines) whose process keeps its own reaction to SIGINT / SIGTERM.
    pub fn join_quietly(domain: &str, role: &str) -> Result<Self, IpcError> {
        let domain = check_domain(domain)?;
        let node_name = format!("quad/{domain}/{role}");
        let name = NodeName::new(&node_name).map_err(|source| IpcError::InvalidNodeName {
            name: node_name.clone(),
            source,
        })?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(|source| IpcError::CreateNode {
                name: node_name.clone(),
                source,
            })?;
        // iceoryx2 cleans up dead nodes when a node is created, but skips those another
        // process is cleaning up at that moment (peers started together after a `kill -9`);
        // a service opened then still lists them, and iceoryx2 warns that it found a dead node.
        // Waiting for those cleanups first keeps the start quiet.
        let _ = node.blocking_cleanup_dead_nodes(DEAD_NODE_WAIT);
        Ok(Self {
            node,
            names: ServiceNames::new(&domain),
        })
    }

    /// Why one try to open `service` as `wanted` failed with iceoryx2's error `e`: where the
    /// service exists with other types or settings, fatally, naming each difference (read
    /// from the existing service's static configuration); anything else is a race, and
    /// transient.
    fn open_failure(
        &self,
        name: &ServiceName,
        wanted: &ServiceSettings,
        e: impl Debug + Display,
    ) -> OpenFailure {
        let reason = format!("{e:?}");
        if !is_mismatch(&reason) {
            return OpenFailure::Transient(e.to_string());
        }
        let existing = match Ipc::details(name, &config(), wanted.pattern.iceoryx2()) {
            Ok(Some(d)) => ServiceSettings::of_existing(d.static_details.messaging_pattern()),
            // It went away meanwhile: the next try creates it.
            _ => return OpenFailure::Transient(e.to_string()),
        };
        let (service, domain) = (name.as_str().to_string(), self.names.domain.clone());
        let differences = existing.map_or_else(Vec::new, |x| wanted.differences(&x));
        OpenFailure::Fatal(if differences.iter().any(|d| !d.at_least) {
            IpcError::IncompatibleType {
                service,
                domain,
                differences,
            }
        } else {
            IpcError::IncompatibleSettings {
                service,
                domain,
                differences,
                reason,
            }
        })
    }

    fn pubsub<T: Debug + ZeroCopySend + 'static>(
        &self,
        name: &str,
        spec: &PubSubSpec<T>,
    ) -> Result<PubSub<T>, IpcError> {
        let (sn, s, wanted) = (service_name(name)?, spec.settings, spec.describe());
        open_with_retry(name, || {
            self.node
                .service_builder(&sn)
                .publish_subscribe::<T>()
                .history_size(s.history_size)
                .subscriber_max_buffer_size(s.subscriber_max_buffer_size)
                .max_publishers(s.max_publishers)
                .max_subscribers(s.max_subscribers)
                .max_nodes(s.max_nodes)
                .open_or_create()
                .map_err(|e| self.open_failure(&sn, &wanted, e))
        })
    }

    /// [`ServiceNames::state`], [`settings::STATE`].
    pub fn state_service(&self) -> Result<PubSub<StateV1>, IpcError> {
        self.pubsub(&self.names.state(), &settings::STATE)
    }
    /// [`ServiceNames::reference`], [`settings::REFERENCE`].
    pub fn reference_service(&self) -> Result<PubSub<ReferenceV1>, IpcError> {
        self.pubsub(&self.names.reference(), &settings::REFERENCE)
    }
    /// [`ServiceNames::command`], [`settings::COMMAND`].
    pub fn command_service(&self) -> Result<PubSub<CommandV1>, IpcError> {
        self.pubsub(&self.names.command(), &settings::COMMAND)
    }
    /// [`ServiceNames::events`], [`settings::EVENTS`].
    pub fn events_service(&self) -> Result<PubSub<EventV1>, IpcError> {
        self.pubsub(&self.names.events(), &settings::EVENTS)
    }

    /// [`ServiceNames::controller_priority`], [`settings::PRIORITY`].
    pub fn priority_service(&self, priority: u8) -> Result<PubSub<u64>, IpcError> {
        self.pubsub(
            &self.names.controller_priority(priority),
            &settings::PRIORITY,
        )
    }

    /// [`ServiceNames::select`], [`settings::SELECT`].
    pub fn select_service(&self) -> Result<SelectService, IpcError> {
        let name = self.names.select();
        let spec = &settings::SELECT;
        let (sn, s, wanted) = (service_name(&name)?, spec.settings, spec.describe());
        open_with_retry(&name, || {
            self.node
                .service_builder(&sn)
                .request_response::<SelectRequestV1, SelectResponseV1>()
                .max_clients(s.max_clients)
                .max_servers(s.max_servers)
                .max_nodes(s.max_nodes)
                .open_or_create()
                .map_err(|e| self.open_failure(&sn, &wanted, e))
        })
    }

    fn event(&self, name: &str, spec: &EventSpec) -> Result<EventService, IpcError> {
        let (sn, s, wanted) = (service_name(name)?, spec.settings, spec.describe());
        open_with_retry(name, || {
            self.node
                .service_builder(&sn)
                .event()
                .max_notifiers(s.max_notifiers)
                .max_listeners(s.max_listeners)
                .max_nodes(s.max_nodes)
                .open_or_create()
                .map_err(|e| self.open_failure(&sn, &wanted, e))
        })
    }

    /// [`ServiceNames::schedule_sender`], [`settings::SCHEDULE_SENDER`]: no listener is ever
    /// needed; a second notifier is refused by iceoryx2 (`ExceedsMaxSupportedNotifiers`).
    pub fn schedule_sender_service(&self) -> Result<EventService, IpcError> {
        self.event(&self.names.schedule_sender(), &settings::SCHEDULE_SENDER)
    }

    /// Whether the domain's plant has gone: nobody publishes on `states` (this domain's
    /// [`Domain::state_service`]). Dead nodes are cleaned up first, so a plant killed with
    /// SIGKILL counts as gone as soon as iceoryx2 finds its node dead. The one check of every
    /// process that follows a plant (the controller, the fault injector).
    pub fn plant_gone(&self, states: &PubSub<StateV1>) -> bool {
        let _ = self.node.try_cleanup_dead_nodes();
        states.dynamic_config().number_of_publishers() == 0
    }

    /// [`ServiceNames::state_ready`], [`settings::STATE_READY`].
    pub fn state_ready_service(&self) -> Result<EventService, IpcError> {
        self.event(&self.names.state_ready(), &settings::STATE_READY)
    }
    /// [`ServiceNames::command_ready`], [`settings::COMMAND_READY`].
    pub fn command_ready_service(&self) -> Result<EventService, IpcError> {
        self.event(&self.names.command_ready(), &settings::COMMAND_READY)
    }
}

/// A subscriber of the publish-subscribe service `s`; `what` is the error's text ("cannot
/// create the state subscriber").
pub fn subscriber<T: Debug + ZeroCopySend>(
    s: &PubSub<T>,
    what: &'static str,
) -> Result<Subscriber<Ipc, T, ()>, IpcError> {
    s.subscriber_builder().create().map_err(failed(what))
}

/// A publisher on `s`; see [`subscriber`].
pub fn publisher<T: Debug + ZeroCopySend>(
    s: &PubSub<T>,
    what: &'static str,
) -> Result<Publisher<Ipc, T, ()>, IpcError> {
    s.publisher_builder().create().map_err(failed(what))
}

/// A wake-up pair: the notifier the peer uses and the listener this process blocks on.
pub fn listener(s: &EventService) -> Result<Listener<Ipc>, IpcError> {
    s.listener_builder()
        .create()
        .map_err(IpcError::CreateListener)
}

/// See [`listener`].
pub fn notifier(s: &EventService) -> Result<Notifier<Ipc>, IpcError> {
    s.notifier_builder()
        .create()
        .map_err(IpcError::CreateNotifier)
}

/// Blocks on `l` for at most `timeout` and drains its notifications; errors count as a wake-up.
/// Returns whether it was woken (false: the timeout passed with no notification).
///
/// Not iceoryx2's `Listener::timed_wait`: on Linux it waits on a unix datagram socket with
/// `SO_RCVTIMEO`, which the kernel rounds up to whole scheduler ticks (jiffies), so a 0.7 ms
/// wait with no notification took 8 ms here (a realtime plant whose controller died stalled
/// 8 ms every few ticks). `ppoll(2)` on the same socket uses a high-resolution timer.
pub fn wait_for(l: &Listener<Ipc>, timeout: Duration) -> bool {
    // SAFETY: the descriptor belongs to the listener, which outlives this call; `ppoll` only
    // watches it and does not take ownership.
    let fd = unsafe { l.file_descriptor().native_handle() };
    let mut watched = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: one valid `pollfd` and a valid timespec, both locals that outlive the call; no
    // signal mask is passed.
    let ready = unsafe { libc::ppoll(&mut watched, 1, &ts, std::ptr::null()) };
    if ready < 0 || l.try_wait(|_| {}).is_err() {
        std::thread::yield_now();
    }
    ready != 0
}

/// Wake-ups in a row that brought nothing (no progress reported) after which
/// [`WakeUps::wait`] stops waiting on the event and sleeps in [`FLOODED_STEP`]s.
pub const SPURIOUS_WAKE_UPS: u32 = 8;
/// How long [`WakeUps::wait`] sleeps per call while the event is flooded.
pub const FLOODED_STEP: Duration = Duration::from_micros(100);
/// While flooded, every this many steps [`WakeUps::wait`] looks whether the flood is over.
const FLOOD_PROBE_STEPS: u32 = 100;

/// Waiting on a wake-up event that any process on the domain may notify ([`wait_for`]), with
/// a budget. A client that notifies as fast as it can would keep a process waking up for
/// nothing: at SCHED_FIFO that runs it into the kernel's RT throttling (here 50 ms without the
/// CPU every second: 50 missed ticks, the command watchdog). After [`SPURIOUS_WAKE_UPS`]
/// wake-ups without [`WakeUps::progress`], it sleeps in [`FLOODED_STEP`]s without reading the
/// event, and every [`FLOOD_PROBE_STEPS`] steps looks (without waiting) whether notifications
/// still pile up: bounded CPU time whatever others notify, and at most one step of extra
/// latency while they do. A wait that times out with no notification resets the count.
#[derive(Debug, Default)]
pub struct WakeUps {
    spurious: std::cell::Cell<u32>,
}

impl WakeUps {
    /// Waits for a notification on `l` for at most `timeout` (see the type).
    pub fn wait(&self, l: &Listener<Ipc>, timeout: Duration) {
        let n = self.spurious.get();
        if n < SPURIOUS_WAKE_UPS {
            let woken = wait_for(l, timeout);
            self.spurious.set(if woken { n + 1 } else { 0 });
            return;
        }
        std::thread::sleep(timeout.min(FLOODED_STEP));
        let steps = n - SPURIOUS_WAKE_UPS + 1;
        if steps >= FLOOD_PROBE_STEPS {
            let still = wait_for(l, Duration::ZERO);
            self.spurious.set(if still { SPURIOUS_WAKE_UPS } else { 0 });
        } else {
            self.spurious.set(n + 1);
        }
    }

    /// What the caller waited for came (a sample it wanted): the wake-ups were not spurious.
    pub fn progress(&self) {
        self.spurious.set(0);
    }

    /// Whether the event is taken as flooded now.
    pub fn flooded(&self) -> bool {
        self.spurious.get() >= SPURIOUS_WAKE_UPS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipc::{list_services, list_services_detailed};

    /// Same field layout as an older plant might have, under an older version name.
    #[derive(Clone, Copy, Debug, ZeroCopySend)]
    #[repr(C)]
    #[type_name("quad::StateV0")]
    struct OldState {
        tick: u64,
        x: [f64; 12],
    }

    #[test]
    fn a_flooded_wake_up_event_is_slept_past_until_progress() {
        let d = Domain::join(&format!("wakeups-{}", std::process::id()), "test").unwrap();
        let event = d.command_ready_service().unwrap();
        let (notifier, listener) = (notifier(&event).unwrap(), listener(&event).unwrap());
        let w = WakeUps::default();
        // A quiet event: a wait times out and counts nothing.
        w.wait(&listener, Duration::from_millis(1));
        assert!(!w.flooded());
        // Notifications that bring nothing: after the budget, flooded.
        for _ in 0..SPURIOUS_WAKE_UPS {
            notifier.notify().unwrap();
            w.wait(&listener, Duration::from_millis(100));
        }
        assert!(w.flooded());
        // While flooded a wait is a short sleep, even with the event idle.
        let t0 = std::time::Instant::now();
        w.wait(&listener, Duration::from_millis(100));
        assert!(
            t0.elapsed() < Duration::from_millis(50),
            "{:?}",
            t0.elapsed()
        );
        w.progress();
        assert!(!w.flooded());
    }

    #[test]
    fn a_mismatched_message_version_fails_at_open_with_a_clear_error() {
        let domain = format!("wire-test-{}", std::process::id());
        let d = Domain::join(&domain, "test").unwrap();
        let _state = d.state_service().unwrap();
        let old = PubSubSpec::<OldState>::new("state", settings::STATE.settings);
        let err = match d.pubsub(&d.names.state(), &old) {
            Ok(_) => panic!("opened a StateV1 service as StateV0"),
            Err(e) => e,
        };
        assert!(
            matches!(&err, IpcError::IncompatibleType { differences, .. }
                if differences[0].existing == "quad::StateV1 (264 bytes, alignment 8)"
                    && differences[0].required == "quad::StateV0 (104 bytes, alignment 8)"),
            "{err:?}"
        );
        assert!(err.to_string().contains("rebuild"), "{err}");
        // Other settings on the same service are refused just as clearly.
        let mut more = settings::STATE.settings;
        more.max_publishers = 100;
        let err = match d.pubsub(&d.names.state(), &PubSubSpec::<StateV1>::new("state", more)) {
            Ok(_) => panic!("opened a 2-publisher service asking for 100"),
            Err(e) => e,
        };
        assert!(
            err.to_string()
                .contains(": max_publishers 2 (this binary needs at least 100); "),
            "{err}"
        );
        assert_eq!(list_services(&domain), vec![d.names.state()]);
        assert_eq!(
            list_services_detailed(Some(&domain)),
            vec![(
                d.names.state(),
                "PublishSubscribe quad::StateV1 history 1".to_string()
            )]
        );
    }

    #[test]
    fn open_with_retry_retries_races_and_stops_at_fatal_errors() {
        let mut calls = 0;
        let r = open_with_retry("quad/t/s", || {
            calls += 1;
            if calls < 3 {
                Err(OpenFailure::Transient(format!("race {calls}")))
            } else {
                Ok(calls)
            }
        });
        assert_eq!(r.unwrap(), 3);

        let mut calls = 0;
        let r: Result<(), _> = open_with_retry("quad/t/s", || {
            calls += 1;
            Err(OpenFailure::Fatal(IpcError::InvalidDomain {
                domain: "x".into(),
            }))
        });
        assert!(matches!(r, Err(IpcError::InvalidDomain { .. })));
        assert_eq!(calls, 1);

        let mut calls = 0;
        let r: Result<(), _> = open_with_retry("quad/t/s", || {
            calls += 1;
            Err(OpenFailure::Transient(format!("race {calls}")))
        });
        assert_eq!(calls, OPEN_ATTEMPTS);
        assert_eq!(
            r.unwrap_err().to_string(),
            format!("cannot open service 'quad/t/s': race {OPEN_ATTEMPTS}")
        );
    }

    #[test]
    fn an_empty_config_file_is_the_built_in_defaults() {
        // The premise of `config`'s global setup: iceoryx2 reads /dev/null as its defaults.
        let empty = iceoryx2::prelude::FilePath::new(b"/dev/null").unwrap();
        assert_eq!(Config::from_file(&empty).unwrap(), Config::default());
        let _ = config();
        assert_eq!(Config::global_config(), &Config::default());
    }

    #[test]
    fn the_schedule_sender_marker_takes_one_notifier() {
        let domain = format!("wire-marker-{}", std::process::id());
        let d = Domain::join(&domain, "test").unwrap();
        let s = d.schedule_sender_service().unwrap();
        let first = notifier(&s).unwrap();
        assert!(matches!(
            notifier(&s),
            Err(IpcError::CreateNotifier(
                iceoryx2::port::notifier::NotifierCreateError::ExceedsMaxSupportedNotifiers
            ))
        ));
        drop(first);
        assert!(notifier(&s).is_ok());
    }

    #[test]
    fn bad_names_are_typed_errors() {
        assert!(matches!(
            Domain::join("a b", "test"),
            Err(IpcError::InvalidDomain { .. })
        ));
        assert!(matches!(
            Domain::join("ok", "bad\u{0}role"),
            Err(IpcError::InvalidNodeName { .. })
        ));
    }
}
