//! The `controller select` client: asks the controller of a domain, over the request-response
//! service `quad/D/controller/select`, to switch algorithm at a tick boundary, and returns the
//! answer once the switch has happened.

use iceoryx2::prelude::PortFactory;
use quad_wire::Algorithm;
use quad_wire::ipc::{
    Domain, NONE, SelectRequestV1, SelectResponseV1, SelectService, SelectStatus, failed,
    shutdown_requested,
};
use std::time::{Duration, Instant};

/// Why a switch was not confirmed.
#[derive(Debug, thiserror::Error)]
pub enum SelectError {
    #[error(transparent)]
    Ipc(#[from] quad_wire::ipc::IpcError),
    #[error("no controller on domain {domain} within {timeout:?}")]
    NoController { domain: String, timeout: Duration },
    #[error(
        "no answer from {} within {timeout:?} (the request is dropped, never carried out later)",
        if *expected == 1 { "the controller".to_string() } else { format!("{} of the {expected} controllers", expected - answered) }
    )]
    NoAnswer {
        timeout: Duration,
        answered: usize,
        expected: usize,
    },
    #[error("the controller on domain {domain} does not host {algorithm}")]
    Unknown {
        domain: String,
        algorithm: Algorithm,
    },
    #[error("the run on domain {domain} ended before the switch to {algorithm}")]
    RunEnded {
        domain: String,
        algorithm: Algorithm,
    },
    #[error("the controller on domain {0} went away before answering")]
    Gone(String),
    #[error("interrupted while waiting for {0}")]
    Interrupted(&'static str),
    #[error("the controller's answer: {0}")]
    Status(#[from] quad_wire::ipc::UnknownCode),
}

/// Asks the controller of `domain` to switch to `algorithm` at `at_tick` (or
/// [`quad_wire::ipc::ASAP`]) and returns the answer as a line to print.
pub fn select(
    domain: &str,
    algorithm: Algorithm,
    at_tick: u64,
    timeout: Duration,
) -> Result<String, SelectError> {
    let d = Domain::join(domain, "select")?;
    let dom = d.names.domain.clone();
    let svc = d.select_service()?;
    let client = svc
        .client_builder()
        .create()
        .map_err(failed("cannot create the select client"))?;
    let started = Instant::now();
    wait_for_controller(&svc, &dom, started, timeout)?;
    let pending = client
        .send_copy(SelectRequestV1 {
            at_tick,
            algorithm: algorithm.code(),
            _pad: [0; 7],
        })
        .map_err(failed("sending the select request"))?;
    // Every controller of the domain (the active one and its warm standbys) gets the request
    // and answers once it has switched.
    let expected = pending.number_of_server_connections().max(1);
    let mut lines = Vec::with_capacity(expected);
    loop {
        while let Some(r) = pending.receive().map_err(failed("receiving the answer"))? {
            lines.push(describe(&dom, algorithm, &r)?);
        }
        if lines.len() >= expected {
            return Ok(lines.join("\n"));
        }
        if !pending.is_connected() {
            return Err(SelectError::Gone(dom));
        }
        if shutdown_requested() {
            return Err(SelectError::Interrupted("the answer"));
        }
        if started.elapsed() > timeout {
            return Err(SelectError::NoAnswer {
                timeout,
                answered: lines.len(),
                expected,
            });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn wait_for_controller(
    svc: &SelectService,
    domain: &str,
    started: Instant,
    timeout: Duration,
) -> Result<(), SelectError> {
    let mut said = false;
    while svc.dynamic_config().number_of_servers() == 0 {
        if !said {
            println!("controller select: waiting for a controller on domain {domain}");
            said = true;
        }
        if shutdown_requested() {
            return Err(SelectError::Interrupted("a controller"));
        }
        if started.elapsed() > timeout {
            return Err(SelectError::NoController {
                domain: domain.to_string(),
                timeout,
            });
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}

fn name(code: u8) -> String {
    Algorithm::from_code(code).map_or_else(|| format!("code {code}"), |a| a.name().to_string())
}

/// The line for an answer, or the error it reports.
fn describe(
    domain: &str,
    algorithm: Algorithm,
    r: &SelectResponseV1,
) -> Result<String, SelectError> {
    let dom = domain.to_string();
    let status = SelectStatus::try_from(r.status)?;
    match status {
        SelectStatus::Ok | SelectStatus::Late if r.active == r.previous => Ok(format!(
            "controller on domain {dom}: {} already active at tick {}",
            name(r.active),
            r.effective_tick
        )),
        SelectStatus::Ok | SelectStatus::Late => {
            let after = if r.requested_after_tick == NONE {
                String::new()
            } else {
                format!("; requested after tick {}", r.requested_after_tick)
            };
            let late = if status == SelectStatus::Late {
                " (the requested tick had passed)"
            } else {
                ""
            };
            Ok(format!(
                "controller on domain {dom}: switched {} -> {} at tick {} (t = {:.3} s{after}){late}: command jump {:.3e} V^2, step {:.3e} V^2",
                name(r.previous),
                name(r.active),
                r.effective_tick,
                quad_wire::Tick(r.effective_tick).seconds(),
                r.jump,
                r.step
            ))
        }
        SelectStatus::Unknown => Err(SelectError::Unknown {
            domain: dom,
            algorithm,
        }),
        SelectStatus::RunEnded => Err(SelectError::RunEnded {
            domain: dom,
            algorithm,
        }),
    }
}
