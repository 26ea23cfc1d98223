//! [`IpcError`]: what can go wrong in the shared plumbing, one variant per cause, each with the
//! one-line message the binaries print.

use super::PROTOCOL_FILE;
use super::settings::Difference;
use crate::messages::UnknownCode;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::ListenerCreateError;
use iceoryx2::port::notifier::NotifierCreateError;
use iceoryx2::prelude::SemanticStringError;
use iceoryx2::service::service_name::ServiceNameError;
use std::io;

/// An error of the iceoryx2 plumbing (domains, nodes, services, ports, signals, process
/// settings).
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// A domain name that [`super::check_domain`] refused.
    #[error("domain must be 1-64 characters of A-Z a-z 0-9 _ -, got '{domain}'")]
    InvalidDomain { domain: String },

    /// A service name iceoryx2 refused.
    #[error("invalid service name '{name}': {source:?}")]
    InvalidServiceName {
        name: String,
        source: ServiceNameError,
    },

    /// A node name iceoryx2 refused.
    #[error("invalid node name '{name}': {source:?}")]
    InvalidNodeName {
        name: String,
        source: SemanticStringError,
    },

    /// iceoryx2 could not create the node.
    #[error("cannot create the iceoryx2 node '{name}': {source}")]
    CreateNode {
        name: String,
        source: NodeCreationFailure,
    },

    /// The service exists with other message types (another name, size or alignment) than
    /// this binary's: a process built from other sources, or a client with other layouts.
    #[error(
        "service '{service}' exists with other message types than this binary's: {}; every process on domain {domain} must speak the same message versions: stop the one built from other sources (an old build, or a client with other layouts) and rebuild it from this source, or update the client's messages to docs/protocol.md ({PROTOCOL_FILE})",
        list(.differences)
    )]
    IncompatibleType {
        service: String,
        domain: String,
        differences: Vec<Difference>,
    },

    /// The service exists with settings (publishers, subscribers, history, buffer, nodes,
    /// notifiers, ...) this binary cannot use: it was created by a process that opens it with
    /// other numbers. `differences` names each setting with both values (empty where iceoryx2
    /// refused a setting this crate does not state; `reason` is iceoryx2's error).
    #[error(
        "service '{service}' exists with other settings than this binary opens it with: {}; it was created by a process with other settings (an old build or client, or a client of your own with other numbers): stop every process on domain {domain} and start again, or give that client the settings of {PROTOCOL_FILE}",
        list_or(.differences, .reason)
    )]
    IncompatibleSettings {
        service: String,
        domain: String,
        differences: Vec<Difference>,
        reason: String,
    },

    /// Opening the service kept failing (it raced with peers creating or removing it, or
    /// iceoryx2 failed); `reason` is iceoryx2's last error.
    #[error("cannot open service '{service}': {reason}")]
    Open { service: String, reason: String },

    /// iceoryx2 could not create an event listener.
    #[error("cannot create a listener: {0}")]
    CreateListener(ListenerCreateError),

    /// iceoryx2 could not create an event notifier.
    #[error("cannot create a notifier: {0}")]
    CreateNotifier(NotifierCreateError),

    /// The SIGINT/SIGTERM handlers could not be installed.
    #[error("cannot install the SIGINT/SIGTERM handlers: {0}")]
    Signals(io::Error),

    /// A SCHED_FIFO priority outside 1-99.
    #[error("SCHED_FIFO priority must be 1-99, got {priority}")]
    FifoPriorityRange { priority: i32 },

    /// The kernel refused SCHED_FIFO.
    #[error(
        "SCHED_FIFO priority {priority} not permitted ({source}); running at normal priority (needs CAP_SYS_NICE or an rtprio limit)"
    )]
    FifoPriority { priority: i32, source: io::Error },

    /// A CPU number the affinity mask cannot hold.
    #[error("CPU {cpu} out of range")]
    CpuOutOfRange { cpu: usize },

    /// A CPU this process may not run on (not online, or outside its affinity mask).
    #[error("--cpu {cpu}: this process may run only on CPUs {allowed}")]
    CpuNotAllowed { cpu: usize, allowed: String },

    /// A busy-polling thread at SCHED_FIFO while the kernel throttles real-time threads.
    #[error(
        "{who} would busy-poll at SCHED_FIFO while RT throttling is on (kernel.sched_rt_runtime_us = {runtime_us} of sched_rt_period_us = {period_us}): the kernel stops such a thread for {stop_ms} ms every {period_ms} ms, a stall of {stop_ms} ticks. Drop the SCHED_FIFO priority of the spinning side, use a blocking or hybrid wait, or turn throttling off (sysctl -w kernel.sched_rt_runtime_us=-1)"
    )]
    BusyPollThrottled {
        who: String,
        runtime_us: i64,
        period_us: i64,
        stop_ms: i64,
        period_ms: i64,
    },

    /// The kernel refused the CPU affinity.
    #[error("cannot pin to CPU {cpu} ({source}); running unpinned")]
    Affinity { cpu: usize, source: io::Error },

    /// The kernel refused `mlockall`.
    #[error(
        "mlockall not permitted ({source}); memory not locked (needs CAP_IPC_LOCK or a memlock limit)"
    )]
    LockMemory { source: io::Error },

    /// The CPU latency limit could not be held (`--poll-idle`).
    #[error(
        "cannot hold {path} at 0 us ({source}); idle CPUs keep halting (needs root, or write access to {path})"
    )]
    PollIdle {
        path: &'static str,
        source: io::Error,
    },

    /// A message field carried a code this binary does not know.
    #[error(transparent)]
    UnknownCode(#[from] UnknownCode),

    /// An iceoryx2 port operation failed: creating a publisher, subscriber, server or client,
    /// or sending or receiving on one. `what` says which, in the process's words.
    #[error("{what}: {message}")]
    Port { what: &'static str, message: String },
}

/// Differences, one after the other.
fn list(differences: &[Difference]) -> String {
    let each: Vec<String> = differences.iter().map(Difference::to_string).collect();
    each.join(", ")
}

/// The differences, or iceoryx2's reason where none was found.
fn list_or(differences: &[Difference], reason: &str) -> String {
    if differences.is_empty() {
        reason.to_string()
    } else {
        list(differences)
    }
}

/// The error mapper for one port operation: `.map_err(failed("publishing the state"))?`.
pub fn failed<E: std::fmt::Display>(what: &'static str) -> impl Fn(E) -> IpcError {
    move |e| IpcError::Port {
        what,
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_keep_their_texts() {
        let e = IpcError::IncompatibleSettings {
            service: "quad/d/state".into(),
            domain: "d".into(),
            differences: vec![Difference {
                setting: "max_subscribers",
                existing: "8".into(),
                required: "12".into(),
                at_least: true,
            }],
            reason: "DoesNotSupportRequestedAmountOfSubscribers".into(),
        };
        assert_eq!(
            e.to_string(),
            "service 'quad/d/state' exists with other settings than this binary opens it with: max_subscribers 8 (this binary needs at least 12); it was created by a process with other settings (an old build or client, or a client of your own with other numbers): stop every process on domain d and start again, or give that client the settings of wire/protocol.json"
        );
        let e = IpcError::Open {
            service: "quad/d/x".into(),
            reason: "busy".into(),
        };
        assert_eq!(e.to_string(), "cannot open service 'quad/d/x': busy");
        let e = IpcError::FifoPriority {
            priority: 80,
            source: io::Error::from_raw_os_error(libc::EPERM),
        };
        let text = e.to_string();
        assert!(
            text.starts_with("SCHED_FIFO priority 80 not permitted (")
                && text.ends_with(
                    "); running at normal priority (needs CAP_SYS_NICE or an rtprio limit)"
                ),
            "{text}"
        );
        assert!(std::error::Error::source(&e).is_some());
    }

    #[test]
    fn errors_travel_between_threads_and_into_anyhow() {
        // `anyhow::Error::msg` and `Box<dyn Error + Send + Sync>` need exactly these bounds.
        fn bounds<T: std::error::Error + Send + Sync + 'static>() {}
        bounds::<IpcError>();
        bounds::<UnknownCode>();
    }
}
