//! The services of a domain and the settings every process opens them with, in one table: a
//! constant per service ([`STATE`], [`COMMAND`], ...: its name below `quad/<domain>/`, its
//! payload type and every QoS number), listed by [`all`]. [`super::open`] opens each service
//! with its entry, [`super::names`] names it from there, `wire/protocol.json` is generated from
//! [`all`] (the Python example reads it at start-up; a test fails when it differs), and
//! `docs/protocol.md`'s service tables are checked against the services opened with it.
//!
//! Each setting is named as iceoryx2's service builders (in Rust and in Python) name the
//! method that sets it: `history_size`, `max_subscribers`, ... For every setting an opener
//! states, iceoryx2 requires the existing service to offer at least as much.

use super::type_name;
use crate::messages::{
    CommandV1, EventV1, MAX_CONTROLLERS, MAX_SCHEDULE_EVENTS, ReferenceV1, SelectRequestV1,
    SelectResponseV1, StateV1,
};
use iceoryx2::prelude::ZeroCopySend;
use iceoryx2::service::static_config::message_type_details::TypeDetail;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as ExistingPattern;
use std::marker::PhantomData;

/// Readers of the state and reference, and waiters on the wake-up events, beyond the
/// controllers: `bench watch`, fault injectors asking for the status, the plant itself.
pub const OTHER_PORTS: usize = 4;

/// Nodes of a publish-subscribe service: fewer than iceoryx2's default (20), enough for the
/// controllers and every other process.
const PUBSUB_NODES: usize = 16;
/// Nodes of an event service: iceoryx2's default, stated so that every client asks the same.
const EVENT_NODES: usize = 36;
/// Nodes of the request-response service: iceoryx2's default, stated as [`EVENT_NODES`].
const REQUEST_RESPONSE_NODES: usize = 20;

/// The settings of a publish-subscribe service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PubSubSettings {
    pub history_size: usize,
    pub subscriber_max_buffer_size: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    pub max_nodes: usize,
}

impl PubSubSettings {
    /// Each setting as `(builder method, value)`, in the order they are applied.
    pub fn settings(&self) -> Vec<(&'static str, usize)> {
        vec![
            ("history_size", self.history_size),
            (
                "subscriber_max_buffer_size",
                self.subscriber_max_buffer_size,
            ),
            ("max_publishers", self.max_publishers),
            ("max_subscribers", self.max_subscribers),
            ("max_nodes", self.max_nodes),
        ]
    }
}

/// The settings of an event service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventSettings {
    pub max_notifiers: usize,
    pub max_listeners: usize,
    pub max_nodes: usize,
}

impl EventSettings {
    /// See [`PubSubSettings::settings`].
    pub fn settings(&self) -> Vec<(&'static str, usize)> {
        vec![
            ("max_notifiers", self.max_notifiers),
            ("max_listeners", self.max_listeners),
            ("max_nodes", self.max_nodes),
        ]
    }
}

/// The settings of a request-response service.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RequestResponseSettings {
    pub max_clients: usize,
    pub max_servers: usize,
    pub max_nodes: usize,
}

impl RequestResponseSettings {
    /// See [`PubSubSettings::settings`].
    pub fn settings(&self) -> Vec<(&'static str, usize)> {
        vec![
            ("max_clients", self.max_clients),
            ("max_servers", self.max_servers),
            ("max_nodes", self.max_nodes),
        ]
    }
}

/// A publish-subscribe service carrying `T`.
pub struct PubSubSpec<T> {
    /// The name below `quad/<domain>/` (`<P>` stands for a priority).
    pub name: &'static str,
    pub settings: PubSubSettings,
    payload: PhantomData<fn() -> T>,
}

impl<T: ZeroCopySend> PubSubSpec<T> {
    pub(crate) const fn new(name: &'static str, settings: PubSubSettings) -> Self {
        Self {
            name,
            settings,
            payload: PhantomData,
        }
    }

    /// The table's row.
    pub fn describe(&self) -> ServiceSettings {
        ServiceSettings {
            name: self.name,
            pattern: Pattern::PublishSubscribe,
            types: vec![("payload", TypeSummary::of::<T>())],
            settings: self.settings.settings(),
        }
    }
}

/// An event service.
pub struct EventSpec {
    pub name: &'static str,
    pub settings: EventSettings,
}

impl EventSpec {
    /// The table's row.
    pub fn describe(&self) -> ServiceSettings {
        ServiceSettings {
            name: self.name,
            pattern: Pattern::Event,
            types: Vec::new(),
            settings: self.settings.settings(),
        }
    }
}

/// A request-response service with requests `Q` and responses `R`.
pub struct RequestResponseSpec<Q, R> {
    pub name: &'static str,
    pub settings: RequestResponseSettings,
    types: PhantomData<fn() -> (Q, R)>,
}

impl<Q: ZeroCopySend, R: ZeroCopySend> RequestResponseSpec<Q, R> {
    /// The table's row.
    pub fn describe(&self) -> ServiceSettings {
        ServiceSettings {
            name: self.name,
            pattern: Pattern::RequestResponse,
            types: vec![
                ("request", TypeSummary::of::<Q>()),
                ("response", TypeSummary::of::<R>()),
            ],
            settings: self.settings.settings(),
        }
    }
}

const fn pubsub(
    history_size: usize,
    subscriber_max_buffer_size: usize,
    max_publishers: usize,
    max_subscribers: usize,
) -> PubSubSettings {
    PubSubSettings {
        history_size,
        subscriber_max_buffer_size,
        max_publishers,
        max_subscribers,
        max_nodes: PUBSUB_NODES,
    }
}

/// Plant -> controllers, every tick; history 1, so a late controller gets the state it must
/// answer.
pub const STATE: PubSubSpec<StateV1> =
    PubSubSpec::new("state", pubsub(1, 64, 2, MAX_CONTROLLERS + OTHER_PORTS));
/// Plant -> controllers, when it changes; history 1, the reference in force.
pub const REFERENCE: PubSubSpec<ReferenceV1> =
    PubSubSpec::new("reference", pubsub(1, 16, 2, MAX_CONTROLLERS + OTHER_PORTS));
/// Controllers -> plant, every tick: one publisher per controller, [`MAX_CONTROLLERS`] at
/// most.
pub const COMMAND: PubSubSpec<CommandV1> =
    PubSubSpec::new("command", pubsub(0, 64, MAX_CONTROLLERS, 8));
/// Fault injectors -> plant: history of a whole schedule and its end marker, for a plant that
/// starts later.
pub const EVENTS: PubSubSpec<EventV1> = PubSubSpec::new(
    "events",
    pubsub(MAX_SCHEDULE_EVENTS + 1, MAX_SCHEDULE_EVENTS + 64, 8, 8),
);
/// Held by the controller of priority `<P>`: one publisher, never sent on; holding it is the
/// claim.
pub const PRIORITY: PubSubSpec<u64> =
    PubSubSpec::new("controller/priority/<P>", pubsub(0, 1, 1, 8));
/// `controller select` -> controllers.
pub const SELECT: RequestResponseSpec<SelectRequestV1, SelectResponseV1> = RequestResponseSpec {
    name: "controller/select",
    settings: RequestResponseSettings {
        max_clients: 8,
        max_servers: 8,
        max_nodes: REQUEST_RESPONSE_NODES,
    },
    types: PhantomData,
};
const WAKE_UP: EventSettings = EventSettings {
    max_notifiers: MAX_CONTROLLERS + OTHER_PORTS,
    max_listeners: MAX_CONTROLLERS + OTHER_PORTS,
    max_nodes: EVENT_NODES,
};
/// Wake-up: a new state was published.
pub const STATE_READY: EventSpec = EventSpec {
    name: "state/ready",
    settings: WAKE_UP,
};
/// Wake-up: a new command was published.
pub const COMMAND_READY: EventSpec = EventSpec {
    name: "command/ready",
    settings: WAKE_UP,
};
/// Held by the running schedule sender: one notifier (a second is refused), never notified.
pub const SCHEDULE_SENDER: EventSpec = EventSpec {
    name: "fault-injector/schedule",
    settings: EventSettings {
        max_notifiers: 1,
        max_listeners: 1,
        max_nodes: EVENT_NODES,
    },
};

/// Every service of a domain, in the order of `docs/protocol.md`.
pub fn all() -> Vec<ServiceSettings> {
    vec![
        STATE.describe(),
        REFERENCE.describe(),
        COMMAND.describe(),
        EVENTS.describe(),
        PRIORITY.describe(),
        STATE_READY.describe(),
        COMMAND_READY.describe(),
        SCHEDULE_SENDER.describe(),
        SELECT.describe(),
    ]
}

/// iceoryx2's messaging patterns, as this crate uses them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pattern {
    PublishSubscribe,
    Event,
    RequestResponse,
}

impl Pattern {
    /// iceoryx2's name of the pattern (part of a service's identity: one name may exist once
    /// per pattern).
    pub fn iceoryx2(self) -> iceoryx2::prelude::MessagingPattern {
        use iceoryx2::prelude::MessagingPattern as M;
        match self {
            Pattern::PublishSubscribe => M::PublishSubscribe,
            Pattern::Event => M::Event,
            Pattern::RequestResponse => M::RequestResponse,
        }
    }

    /// The name in `wire/protocol.json` (`publish_subscribe`: the builder method in Rust and
    /// Python).
    pub fn name(self) -> &'static str {
        match self {
            Pattern::PublishSubscribe => "publish_subscribe",
            Pattern::Event => "event",
            Pattern::RequestResponse => "request_response",
        }
    }
}

/// A type as iceoryx2 compares it at open: its type name, size and alignment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TypeSummary {
    pub name: String,
    pub size: usize,
    pub align: usize,
}

impl TypeSummary {
    fn of<T: ZeroCopySend>() -> Self {
        Self {
            name: type_name::<T>().to_string(),
            size: std::mem::size_of::<T>(),
            align: std::mem::align_of::<T>(),
        }
    }

    fn of_detail(d: &TypeDetail) -> Self {
        Self {
            name: d.type_name().to_string(),
            size: d.size(),
            align: d.alignment(),
        }
    }
}

impl std::fmt::Display for TypeSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({} bytes, alignment {})",
            self.name, self.size, self.align
        )
    }
}

/// One service's row of the table, or what an existing service was created with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceSettings {
    /// The name below `quad/<domain>/` (empty for an existing service read back).
    pub name: &'static str,
    pub pattern: Pattern,
    /// `payload`, or `request` and `response`.
    pub types: Vec<(&'static str, TypeSummary)>,
    /// See [`PubSubSettings::settings`].
    pub settings: Vec<(&'static str, usize)>,
}

impl ServiceSettings {
    /// What an existing service was created with, from its static configuration.
    pub fn of_existing(pattern: &ExistingPattern) -> Option<Self> {
        let (pattern, types, settings) = match pattern {
            ExistingPattern::PublishSubscribe(c) => (
                Pattern::PublishSubscribe,
                vec![(
                    "payload",
                    TypeSummary::of_detail(&c.message_type_details().payload),
                )],
                PubSubSettings {
                    history_size: c.history_size(),
                    subscriber_max_buffer_size: c.subscriber_max_buffer_size(),
                    max_publishers: c.max_publishers(),
                    max_subscribers: c.max_subscribers(),
                    max_nodes: c.max_nodes(),
                }
                .settings(),
            ),
            ExistingPattern::Event(c) => (
                Pattern::Event,
                Vec::new(),
                EventSettings {
                    max_notifiers: c.max_notifiers(),
                    max_listeners: c.max_listeners(),
                    max_nodes: c.max_nodes(),
                }
                .settings(),
            ),
            ExistingPattern::RequestResponse(c) => (
                Pattern::RequestResponse,
                vec![
                    (
                        "request",
                        TypeSummary::of_detail(&c.request_message_type_details().payload),
                    ),
                    (
                        "response",
                        TypeSummary::of_detail(&c.response_message_type_details().payload),
                    ),
                ],
                RequestResponseSettings {
                    max_clients: c.max_clients(),
                    max_servers: c.max_servers(),
                    max_nodes: c.max_nodes(),
                }
                .settings(),
            ),
            _ => return None,
        };
        Some(Self {
            name: "",
            pattern,
            types,
            settings,
        })
    }

    /// Where `existing` falls short of this row: each type that differs and each setting it
    /// offers less of, as [`Difference`]s.
    pub fn differences(&self, existing: &ServiceSettings) -> Vec<Difference> {
        let mut out = Vec::new();
        for ((what, want), (_, have)) in self.types.iter().zip(&existing.types) {
            if want != have {
                out.push(Difference {
                    setting: what,
                    existing: have.to_string(),
                    required: want.to_string(),
                    at_least: false,
                });
            }
        }
        for ((setting, want), (_, have)) in self.settings.iter().zip(&existing.settings) {
            if have < want {
                out.push(Difference {
                    setting,
                    existing: have.to_string(),
                    required: want.to_string(),
                    at_least: true,
                });
            }
        }
        out
    }
}

/// One way an existing service differs from what this binary opens it with.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    /// The setting (`max_subscribers`) or the type (`payload`).
    pub setting: &'static str,
    /// The existing service's value.
    pub existing: String,
    /// This binary's.
    pub required: String,
    /// A count of which the service must offer at least `required` (else: must equal it).
    pub at_least: bool,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let need = if self.at_least { "at least " } else { "" };
        write!(
            f,
            "{} {} (this binary needs {need}{})",
            self.setting, self.existing, self.required
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shortfall_is_named_with_both_values() {
        let want = STATE.describe();
        let mut have = want.clone();
        have.settings[3].1 = 8;
        have.types[0].1.name = "quad::StateV0".into();
        let d = want.differences(&have);
        assert_eq!(
            d.iter().map(|d| d.to_string()).collect::<Vec<_>>(),
            [
                "payload quad::StateV0 (264 bytes, alignment 8) (this binary needs quad::StateV1 (264 bytes, alignment 8))",
                "max_subscribers 8 (this binary needs at least 12)",
            ]
        );
        // More than needed is no difference: iceoryx2 opens it.
        have = want.clone();
        have.settings[0].1 += 1;
        assert!(want.differences(&have).is_empty());
    }

    #[test]
    fn the_nodes_called_iceoryx2_defaults_are_its_defaults() {
        let d = iceoryx2::config::Config::default().defaults;
        assert_eq!(EVENT_NODES, d.event.max_nodes);
        assert_eq!(REQUEST_RESPONSE_NODES, d.request_response.max_nodes);
        assert!(PUBSUB_NODES < d.publish_subscribe.max_nodes);
    }

    #[test]
    fn every_service_of_the_names_is_in_the_table() {
        let names: Vec<&str> = all().iter().map(|s| s.name).collect();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{names:?}");
        let n = super::super::ServiceNames::new("d");
        for full in n.all().iter().chain([&n.schedule_sender()]) {
            let short = full.strip_prefix("quad/d/").unwrap();
            assert!(names.contains(&short), "{full} is not in the table");
        }
    }
}
