//! The fault-injector process: sends a scenario's timed fault and reference events to the plant
//! (the whole schedule up front, then an end-of-schedule marker, kept as service history so a
//! plant that starts later gets all of it), and live one-shot changes (`set`, `reference`),
//! which the plant applies at the next tick boundary or at a stated tick.

use crate::scenario::Scenario;
use crate::schedule::event;
pub use crate::schedule::schedule_events;
use quad_wire::ipc::{
    self, ASAP, Domain, EventKind, EventV1, MAX_SCHEDULE_EVENTS, PortFactory, PubSub, STATE_FINAL,
    StateV1, UpdateConnections, failed, shutdown_requested,
};
use std::time::Duration;

/// Why the fault injector could not do what it was asked.
#[derive(Debug, thiserror::Error)]
pub enum InjectorError {
    #[error(transparent)]
    Ipc(#[from] quad_wire::ipc::IpcError),
    #[error("the scenario has {0} events, at most {MAX_SCHEDULE_EVENTS} fit in a schedule")]
    TooManyEvents(usize),
    #[error("interrupted {0}")]
    Interrupted(&'static str),
    #[error("the plant's run ended at tick {0} before the event took effect")]
    RunEnded(u64),
    #[error("the plant did not apply the event within {0:?} (is its run still going?)")]
    NotApplied(Duration),
}

fn describe_faults(s: &StateV1) -> String {
    let faulty: Vec<String> = s
        .delta
        .iter()
        .enumerate()
        .filter(|(_, d)| **d != 1.0)
        .map(|(i, d)| format!("rotor {} delta {d}", i + 1))
        .collect();
    if faulty.is_empty() {
        "no rotor fault".into()
    } else {
        faulty.join(", ")
    }
}

struct Link {
    d: Domain,
    state_svc: PubSub<StateV1>,
}

fn join(domain: &str, role: &str) -> Result<Link, InjectorError> {
    let d = Domain::join(domain, role)?;
    let state_svc = d.state_service()?;
    Ok(Link { d, state_svc })
}

/// Sends `scenario` to the plant of `domain` and stays until the plant's run ends (the
/// schedule lives in this process's publisher history).
pub fn run_schedule(domain: &str, scenario: &Scenario) -> Result<(), InjectorError> {
    if scenario.faults.len() + scenario.references.len() > MAX_SCHEDULE_EVENTS {
        return Err(InjectorError::TooManyEvents(
            scenario.faults.len() + scenario.references.len(),
        ));
    }
    let link = join(domain, "fault-injector")?;
    let dom = link.d.names.domain.clone();
    let events = link.d.events_service()?;
    let publisher = events
        .publisher_builder()
        .create()
        .map_err(failed("cannot create the events publisher"))?;
    let states = link
        .state_svc
        .subscriber_builder()
        .create()
        .map_err(failed("cannot create the state subscriber"))?;
    let id = std::process::id() as u64;
    for e in schedule_events(scenario, id) {
        publisher
            .send_copy(e)
            .map_err(failed("publishing the schedule"))?;
    }
    println!(
        "fault-injector: {} schedule ({} fault and {} reference events, {} ticks) on domain {dom}; waiting for a plant",
        scenario.name,
        scenario.faults.len(),
        scenario.references.len(),
        scenario.duration_ticks
    );
    let mut plant: Option<u64> = None;
    let mut polls = 0u64;
    loop {
        if shutdown_requested() {
            println!("fault-injector: {}; exiting", ipc::shutdown_signal());
            return Ok(());
        }
        // A late-joining plant gets the history when the publisher updates its connections.
        let _ = publisher.update_connections();
        while let Some(s) = states.receive().map_err(failed("receiving the state"))? {
            if s.flags & STATE_FINAL != 0 {
                if plant == Some(s.plant_id) {
                    println!(
                        "fault-injector: the plant's run ended at tick {} ({}); exiting",
                        s.tick,
                        describe_faults(&s)
                    );
                    return Ok(());
                }
                continue;
            }
            if plant != Some(s.plant_id) {
                plant = Some(s.plant_id);
                println!(
                    "fault-injector: plant {} running on domain {dom} (tick {}, {})",
                    s.plant_id,
                    s.tick,
                    describe_faults(&s)
                );
            }
        }
        polls += 1;
        if plant.is_some() && polls.is_multiple_of(50) {
            // A plant killed with SIGKILL is noticed once its dead node is cleaned up.
            let _ = link.d.node.try_cleanup_dead_nodes();
        }
        if plant.is_some() && link.state_svc.dynamic_config().number_of_publishers() == 0 {
            println!("fault-injector: the plant on domain {dom} went away; exiting");
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits for a live plant on the domain and returns its latest state.
fn wait_for_plant(
    link: &Link,
    states: &iceoryx2::port::subscriber::Subscriber<ipc::Ipc, StateV1, ()>,
    who: &str,
) -> Result<StateV1, InjectorError> {
    let mut said = false;
    loop {
        let mut last = None;
        while let Some(s) = states.receive().map_err(failed("receiving the state"))? {
            last = Some(*s);
        }
        if let Some(s) = last
            && s.flags & STATE_FINAL == 0
        {
            return Ok(s);
        }
        if !said {
            println!(
                "{who}: waiting for a running plant on domain {}",
                link.d.names.domain
            );
            said = true;
        }
        if shutdown_requested() {
            return Err(InjectorError::Interrupted("while waiting for a plant"));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Sends one live event and waits until the plant has applied it; returns the tick.
fn one_shot(
    domain: &str,
    mut e: EventV1,
    timeout: Duration,
) -> Result<(StateV1, u64), InjectorError> {
    let link = join(domain, "fault-injector-live")?;
    let events = link.d.events_service()?;
    let publisher = events
        .publisher_builder()
        .create()
        .map_err(failed("cannot create the events publisher"))?;
    let states = link
        .state_svc
        .subscriber_builder()
        .create()
        .map_err(failed("cannot create the state subscriber"))?;
    let before = wait_for_plant(&link, &states, "fault-injector")?;
    e.source = std::process::id() as u64;
    e.seq = 1;
    publisher
        .send_copy(e)
        .map_err(failed("sending the event"))?;
    let started = std::time::Instant::now();
    loop {
        while let Some(s) = states.receive().map_err(failed("receiving the state"))? {
            if s.plant_id != before.plant_id {
                continue;
            }
            if s.last_event_source == e.source && s.last_event_seq == e.seq
                || (s.events_applied > before.events_applied && applied(&s, &e))
            {
                return Ok((*s, s.tick));
            }
            if s.flags & STATE_FINAL != 0 {
                return Err(InjectorError::RunEnded(s.tick));
            }
        }
        if shutdown_requested() {
            return Err(InjectorError::Interrupted("before the event took effect"));
        }
        if started.elapsed() > timeout {
            return Err(InjectorError::NotApplied(timeout));
        }
        let _ = publisher.update_connections();
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn applied(s: &StateV1, e: &EventV1) -> bool {
    e.kind == u32::from(EventKind::Fault) && s.delta[e.rotor as usize] == e.delta
}

/// `fault-injector set`: rotor `rotor` (0-based) at `delta`, at `at_tick` or [`ASAP`].
pub fn set_fault(
    domain: &str,
    rotor: usize,
    delta: f64,
    at_tick: Option<u64>,
    timeout: Duration,
) -> Result<String, InjectorError> {
    let mut e = event(EventKind::Fault, at_tick.unwrap_or(ASAP), 0, 0);
    e.rotor = rotor as u32;
    e.delta = delta;
    let (s, tick) = one_shot(domain, e, timeout)?;
    Ok(format!(
        "fault-injector: rotor {} delta {delta} in force from tick {tick} (t = {:.3} s) on domain {domain}; now {}",
        rotor + 1,
        tick as f64 / 1000.0,
        describe_faults(&s)
    ))
}

/// `fault-injector reference`: the new reference `r = [X Y Z psi]`.
pub fn set_reference(
    domain: &str,
    r: [f64; 4],
    at_tick: Option<u64>,
    timeout: Duration,
) -> Result<String, InjectorError> {
    let mut e = event(EventKind::Reference, at_tick.unwrap_or(ASAP), 0, 0);
    e.r = r;
    let (_, tick) = one_shot(domain, e, timeout)?;
    Ok(format!(
        "fault-injector: reference X {} Y {} Z {} psi {} in force from tick {tick} (t = {:.3} s) on domain {domain}",
        r[0],
        r[1],
        r[2],
        r[3],
        tick as f64 / 1000.0
    ))
}

/// `fault-injector status`: the fault state of the running plant (what a late joiner learns
/// from the state service's history).
pub fn status(domain: &str) -> Result<String, InjectorError> {
    let link = join(domain, "fault-injector-status")?;
    let states = link
        .state_svc
        .subscriber_builder()
        .create()
        .map_err(failed("cannot create the state subscriber"))?;
    let s = wait_for_plant(&link, &states, "fault-injector")?;
    Ok(format!(
        "fault-injector: plant {} on domain {domain} at tick {}: {} (delta = {:?}), {} events applied, {} deadline misses",
        s.plant_id,
        s.tick,
        describe_faults(&s),
        s.delta,
        s.events_applied,
        s.misses
    ))
}
