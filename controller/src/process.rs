//! The controller process: answers every state the plant publishes with the active algorithm's
//! command, stamped with the tick it answers and its timing; serves `controller select`
//! requests (switch at a tick boundary, bumpless: [`ControllerBank`] keeps every standby law
//! tracking the applied command); and the `controller select` client.
//!
//! Order at each state `x_k`, as in `bench::runner`: scheduled swaps due at k (`--swap`) and
//! `select` requests due at k switch the bank, then the bank computes `U_k` from `x_k` and the
//! reference in force at k (the plant names it in `StateV1::reference_seq`).

use crate::bank::{Algorithm, ControllerBank};
use crate::design::Design;
use quad_wire::ipc::{
    self, ASAP, ActiveSelect, COMMAND_SWITCHED, CommandV1, Domain, NONE, PortFactory, ReferenceV1,
    SELECT_LATE, SELECT_OK, SELECT_RUN_ENDED, SELECT_UNKNOWN, STATE_FINAL, SelectRequestV1,
    SelectResponseV1, StateV1, monotonic_ns, shutdown_requested,
};
use quad_wire::{Input, Reference, State, Vehicle};
use std::time::Duration;

/// How to run the controller process.
#[derive(Clone, Debug)]
pub struct ControllerConfig {
    pub domain: String,
    /// Algorithm active at tick 0.
    pub algorithm: Algorithm,
    /// Scheduled swaps `(tick, algorithm)`, applied at the start of that tick (deterministic,
    /// the semantics of `bench::runner::RunConfig::swaps`).
    pub swaps: Vec<(u64, Algorithm)>,
    /// Priority written into every command (higher wins; for later failover).
    pub priority: u8,
    /// Keep serving after the plant's run ends (wait for the next plant) instead of exiting.
    pub persist: bool,
    /// Busy-poll for states instead of blocking on the plant's wake-up event (lower latency,
    /// one core busy).
    pub spin: bool,
    /// SCHED_FIFO priority for the answer loop, where permitted.
    pub fifo_priority: Option<i32>,
    /// Pin the answer loop to this CPU.
    pub cpu: Option<usize>,
    /// L1 tunables (the other laws take theirs from the paper).
    pub l1: crate::design::L1Params,
}

impl ControllerConfig {
    pub fn new(domain: &str, algorithm: Algorithm) -> Self {
        Self {
            domain: domain.into(),
            algorithm,
            swaps: Vec::new(),
            priority: 100,
            persist: false,
            spin: false,
            fifo_priority: None,
            cpu: None,
            l1: crate::design::L1Params::default(),
        }
    }
}

/// One switch of the active algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch {
    pub tick: u64,
    pub from: Algorithm,
    pub to: Algorithm,
    /// Largest `|U_new - U_old|` at the switch tick (old = what the previous law would have
    /// commanded at the same tick), V^2.
    pub jump: f64,
    /// Largest `|U_k - U_{k-1}|` at the switch tick, V^2.
    pub step: f64,
}

/// The controller's per-state logic without I/O: the bank, the pending switches, the
/// reference table.
pub struct ControllerCore {
    design: Design,
    initial: Algorithm,
    pub bank: ControllerBank,
    swaps: Vec<(u64, Algorithm)>,
    next_swap: usize,
    last_u: Option<Input>,
    references: Vec<ReferenceV1>,
    pub reference: Reference,
    pub reference_seq: u64,
    pub answered: u64,
}

impl ControllerCore {
    pub fn new(design: Design, algorithm: Algorithm, swaps: &[(u64, Algorithm)]) -> Self {
        let mut swaps = swaps.to_vec();
        swaps.sort_by_key(|s| s.0);
        Self {
            bank: ControllerBank::new(&design, algorithm),
            design,
            initial: algorithm,
            swaps,
            next_swap: 0,
            last_u: None,
            references: Vec::with_capacity(64),
            reference: Reference::zeros(),
            reference_seq: 0,
            answered: 0,
        }
    }

    /// Back to the start (a new plant run).
    pub fn restart(&mut self) {
        self.bank = ControllerBank::new(&self.design, self.initial);
        self.next_swap = 0;
        self.last_u = None;
        self.references.clear();
        self.reference = Reference::zeros();
        self.reference_seq = 0;
        self.answered = 0;
    }

    /// Stores a reference the plant published (seq 0 is the zero reference).
    pub fn add_reference(&mut self, r: &ReferenceV1) {
        if self.references.len() == self.references.capacity() {
            self.references.remove(0);
        }
        self.references.push(*r);
    }

    /// Makes the reference with `seq` the one in force; false if it has not arrived.
    pub fn use_reference(&mut self, seq: u64) -> bool {
        if seq == self.reference_seq {
            return true;
        }
        match self.references.iter().rev().find(|r| r.seq == seq) {
            Some(r) => {
                self.reference = Reference::from(r.r);
                self.reference_seq = seq;
                true
            }
            None => false,
        }
    }

    /// The scheduled swap due at `tick`, if any (consumes every one due).
    pub fn due_swap(&mut self, tick: u64) -> Option<Algorithm> {
        let mut a = None;
        while let Some(&(t, alg)) = self.swaps.get(self.next_swap) {
            if t > tick {
                break;
            }
            a = Some(alg);
            self.next_swap += 1;
        }
        a
    }

    /// Computes the command for `x` at `tick`, switching to `switch_to` first if given.
    pub fn command(
        &mut self,
        tick: u64,
        x: &State,
        switch_to: Option<Algorithm>,
    ) -> (Input, Option<Switch>) {
        let r = self.reference;
        let mut switch = None;
        let u = match switch_to {
            Some(to) if to != self.bank.active() => {
                let from = self.bank.active();
                // What the old law would have commanded at this tick, on a copy of the bank
                // (only at a switch).
                let mut shadow = self.bank.clone();
                let u_old = shadow.command(x, &r);
                self.bank.select(to);
                let u = self.bank.command(x, &r);
                let jump = (u - u_old).amax();
                let step = self.last_u.map(|p| (u - p).amax()).unwrap_or(0.0);
                switch = Some(Switch {
                    tick,
                    from,
                    to,
                    jump,
                    step,
                });
                u
            }
            _ => self.bank.command(x, &r),
        };
        self.last_u = Some(u);
        self.answered += 1;
        (u, switch)
    }
}

struct PendingSelect {
    request: ActiveSelect,
    requested_after: u64,
    at_tick: u64,
    algorithm: Algorithm,
    late: bool,
}

fn e2s<E: std::fmt::Display>(what: &'static str) -> impl Fn(E) -> String {
    move |e| format!("{what}: {e}")
}

/// The one-line report of a switch.
pub fn describe_switch(s: &Switch) -> String {
    format!(
        "controller: switched {} -> {} at tick {} (t = {:.3} s): command jump {:.3e} V^2 (vs. {} at the same tick), step {:.3e} V^2 (vs. the previous tick)",
        s.from,
        s.to,
        s.tick,
        s.tick as f64 / 1000.0,
        s.jump,
        s.from,
        s.step
    )
}

/// Runs the controller process until the plant's run ends (or SIGINT / SIGTERM). Returns the
/// switches made.
pub fn run(cfg: &ControllerConfig) -> Result<Vec<Switch>, String> {
    let design = Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Default::default(), cfg.l1)
        .map_err(|e| format!("design: {e}"))?;
    let mut core = ControllerCore::new(design, cfg.algorithm, &cfg.swaps);
    let d = Domain::join(&cfg.domain, "controller")?;
    let dom = d.names.domain.clone();
    let state_svc = d.state_service()?;
    let reference_svc = d.reference_service()?;
    let command_svc = d.command_service()?;
    let select_svc = d.select_service()?;
    let state_sub = state_svc
        .subscriber_builder()
        .create()
        .map_err(e2s("cannot create the state subscriber"))?;
    let reference_sub = reference_svc
        .subscriber_builder()
        .create()
        .map_err(e2s("cannot create the reference subscriber"))?;
    let command_pub = command_svc
        .publisher_builder()
        .create()
        .map_err(e2s("cannot create the command publisher"))?;
    let server = select_svc.server_builder().create().map_err(e2s(
        "cannot create the select server (is another controller serving this domain?)",
    ))?;
    let state_ready = ipc::listener(&d.state_ready_service()?)?;
    let command_ready = ipc::notifier(&d.command_ready_service()?)?;
    if select_svc.dynamic_config().number_of_servers() > 1 {
        return Err(format!(
            "another controller is already running on domain {dom}; use another --domain"
        ));
    }
    let id = std::process::id() as u64;
    let mut applied = Vec::new();
    if cfg.spin {
        applied.push("busy-polling".to_string());
    }
    for r in [
        cfg.cpu.map(ipc::rt::set_affinity),
        cfg.fifo_priority.map(ipc::rt::set_fifo_priority),
    ]
    .into_iter()
    .flatten()
    {
        match r {
            Ok(t) => applied.push(t),
            Err(e) => println!("controller: {e}"),
        }
    }
    let hosts = Algorithm::ALL.map(Algorithm::name).join(", ");
    println!(
        "controller: {} active (hosts {hosts}){}; waiting for a plant on domain {dom}",
        cfg.algorithm,
        if applied.is_empty() {
            String::new()
        } else {
            format!(", {}", applied.join(", "))
        }
    );

    let mut switches = Vec::new();
    let mut pending: Vec<PendingSelect> = Vec::with_capacity(8);
    let mut plant: Option<u64> = None;
    let mut expected_tick = 0u64;
    let mut last_state = std::time::Instant::now();
    loop {
        if shutdown_requested() {
            println!(
                "controller: {}; answered {} states, exiting",
                ipc::shutdown_signal(),
                core.answered
            );
            break;
        }
        // Select requests.
        while let Some(req) = server.receive().map_err(e2s("receiving select requests"))? {
            let SelectRequestV1 {
                at_tick, algorithm, ..
            } = *req;
            match Algorithm::from_code(algorithm) {
                None => {
                    let _ = req.send_copy(SelectResponseV1 {
                        effective_tick: NONE,
                        requested_after_tick: NONE,
                        jump: 0.0,
                        step: 0.0,
                        status: SELECT_UNKNOWN,
                        active: core.bank.active().code(),
                        previous: core.bank.active().code(),
                        _pad: [0; 5],
                    });
                }
                Some(a) => {
                    let late = at_tick != ASAP && plant.is_some() && at_tick < expected_tick;
                    pending.push(PendingSelect {
                        request: req,
                        requested_after: if plant.is_some() && expected_tick > 0 {
                            expected_tick - 1
                        } else {
                            NONE
                        },
                        at_tick,
                        algorithm: a,
                        late,
                    });
                }
            }
        }
        while let Some(r) = reference_sub
            .receive()
            .map_err(e2s("receiving the reference"))?
        {
            core.add_reference(&r);
        }
        let Some(sample) = state_sub.receive().map_err(e2s("receiving the state"))? else {
            if plant.is_some() && last_state.elapsed() > Duration::from_secs(1) {
                last_state = std::time::Instant::now();
                // A plant that was killed cannot say goodbye; iceoryx2 notices once its dead
                // node is cleaned up.
                let _ = d.node.try_cleanup_dead_nodes();
                if state_svc.dynamic_config().number_of_publishers() == 0 {
                    println!(
                        "controller: the plant on domain {dom} went away after tick {}; answered {} states",
                        expected_tick.saturating_sub(1),
                        core.answered
                    );
                    if !cfg.persist {
                        break;
                    }
                    plant = None;
                    core.restart();
                    println!("controller: waiting for a plant on domain {dom}");
                }
            }
            if cfg.spin {
                std::hint::spin_loop();
            } else {
                ipc::wait_for(&state_ready, Duration::from_millis(20));
            }
            continue;
        };
        let receive_ns = monotonic_ns();
        last_state = std::time::Instant::now();
        let s: StateV1 = *sample;
        drop(sample);
        if s.flags & STATE_FINAL != 0 {
            if plant == Some(s.plant_id) || plant.is_none() {
                for p in pending.drain(..) {
                    let _ = p.request.send_copy(SelectResponseV1 {
                        effective_tick: NONE,
                        requested_after_tick: p.requested_after,
                        jump: 0.0,
                        step: 0.0,
                        status: SELECT_RUN_ENDED,
                        active: core.bank.active().code(),
                        previous: core.bank.active().code(),
                        _pad: [0; 5],
                    });
                }
                if plant.is_some() {
                    println!(
                        "controller: the plant's run ended after tick {}; answered {} states",
                        s.tick.saturating_sub(1),
                        core.answered
                    );
                    if !cfg.persist {
                        break;
                    }
                    plant = None;
                    core.restart();
                    println!("controller: waiting for a plant on domain {dom}");
                }
            }
            continue;
        }
        if plant != Some(s.plant_id) {
            if plant.is_some() || core.answered > 0 {
                core.restart();
            }
            plant = Some(s.plant_id);
            println!(
                "controller: answering plant {} on domain {dom} from tick {} ({})",
                s.plant_id,
                s.tick,
                if s.clock == ipc::CLOCK_REALTIME {
                    "realtime"
                } else {
                    "lockstep"
                }
            );
        }
        expected_tick = s.tick + 1;
        // The reference in force at this tick.
        let mut tries = 0;
        while !core.use_reference(s.reference_seq) {
            // The plant sends it before the state; after a late join it comes from the history.
            tries += 1;
            if tries > 2000 || shutdown_requested() {
                println!(
                    "controller: reference {} named by tick {} never arrived; keeping the last one",
                    s.reference_seq, s.tick
                );
                core.reference_seq = s.reference_seq;
                break;
            }
            while let Some(r) = reference_sub
                .receive()
                .map_err(e2s("receiving the reference"))?
            {
                core.add_reference(&r);
            }
            std::thread::sleep(Duration::from_micros(50));
        }
        // Switches due at this tick: scheduled first, then requests (the last one wins).
        let mut switch_to = core.due_swap(s.tick);
        let mut answering: Vec<usize> = Vec::new();
        for (i, p) in pending.iter().enumerate() {
            if p.at_tick == ASAP || p.at_tick <= s.tick {
                switch_to = Some(p.algorithm);
                answering.push(i);
            }
        }
        let t_compute = monotonic_ns();
        let (u, switch) = core.command(s.tick, &State::from(s.x), switch_to);
        let compute_ns = monotonic_ns() - t_compute;
        let cmd = CommandV1 {
            tick: s.tick,
            u: u.into(),
            controller_id: id,
            state_publish_ns: s.publish_ns,
            receive_ns,
            publish_ns: monotonic_ns(),
            compute_ns,
            algorithm: core.bank.active().code(),
            priority: cfg.priority,
            flags: if switch.is_some() {
                COMMAND_SWITCHED
            } else {
                0
            },
            _pad: [0; 5],
        };
        command_pub
            .send_copy(cmd)
            .map_err(e2s("publishing the command"))?;
        let _ = command_ready.notify();
        // Off the answer's path: report the switch, answer the requests.
        if let Some(sw) = switch {
            println!("{}", describe_switch(&sw));
            switches.push(sw);
        }
        if switch_to.is_some() {
            for i in answering.into_iter().rev() {
                let p = pending.remove(i);
                let previous = switch.map(|w| w.from).unwrap_or(p.algorithm);
                let _ = p.request.send_copy(SelectResponseV1 {
                    effective_tick: s.tick,
                    requested_after_tick: p.requested_after,
                    jump: switch.map(|w| w.jump).unwrap_or(0.0),
                    step: switch.map(|w| w.step).unwrap_or(0.0),
                    status: if p.late || (p.at_tick != ASAP && p.at_tick < s.tick) {
                        SELECT_LATE
                    } else {
                        SELECT_OK
                    },
                    active: core.bank.active().code(),
                    previous: previous.code(),
                    _pad: [0; 5],
                });
            }
        }
    }
    Ok(switches)
}

/// The `controller select` client: asks the controller of `domain` to switch to `algorithm`
/// at `at_tick` (or [`ASAP`]) and returns the printed answer.
pub fn select(
    domain: &str,
    algorithm: Algorithm,
    at_tick: u64,
    timeout: Duration,
) -> Result<String, String> {
    let d = Domain::join(domain, "select")?;
    let dom = d.names.domain.clone();
    let svc = d.select_service()?;
    let client = svc
        .client_builder()
        .create()
        .map_err(e2s("cannot create the select client"))?;
    let started = std::time::Instant::now();
    let mut said = false;
    while svc.dynamic_config().number_of_servers() == 0 {
        if !said {
            println!("controller select: waiting for a controller on domain {dom}");
            said = true;
        }
        if shutdown_requested() {
            return Err("interrupted while waiting for a controller".into());
        }
        if started.elapsed() > timeout {
            return Err(format!("no controller on domain {dom} within {timeout:?}"));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let pending = client
        .send_copy(SelectRequestV1 {
            at_tick,
            algorithm: algorithm.code(),
            _pad: [0; 7],
        })
        .map_err(e2s("sending the select request"))?;
    loop {
        if let Some(r) = pending.receive().map_err(e2s("receiving the answer"))? {
            let name = |c: u8| {
                Algorithm::from_code(c)
                    .map(|a| a.name().to_string())
                    .unwrap_or_else(|| format!("code {c}"))
            };
            return match r.status {
                SELECT_OK | SELECT_LATE if r.active == r.previous => Ok(format!(
                    "controller on domain {dom}: {} already active at tick {}",
                    name(r.active),
                    r.effective_tick
                )),
                SELECT_OK | SELECT_LATE => Ok(format!(
                    "controller on domain {dom}: switched {} -> {} at tick {} (t = {:.3} s{}){}: command jump {:.3e} V^2, step {:.3e} V^2",
                    name(r.previous),
                    name(r.active),
                    r.effective_tick,
                    r.effective_tick as f64 / 1000.0,
                    if r.requested_after_tick == NONE {
                        String::new()
                    } else {
                        format!("; requested after tick {}", r.requested_after_tick)
                    },
                    if r.status == SELECT_LATE {
                        " (the requested tick had passed)"
                    } else {
                        ""
                    },
                    r.jump,
                    r.step
                )),
                SELECT_UNKNOWN => Err(format!(
                    "the controller on domain {dom} does not host {algorithm}"
                )),
                SELECT_RUN_ENDED => Err(format!(
                    "the run on domain {dom} ended before the switch to {algorithm}"
                )),
                s => Err(format!("unexpected answer status {s}")),
            };
        }
        if !pending.is_connected() {
            return Err(format!(
                "the controller on domain {dom} went away before answering"
            ));
        }
        if shutdown_requested() {
            return Err("interrupted while waiting for the answer".into());
        }
        if started.elapsed() > timeout {
            return Err(format!("no answer from the controller within {timeout:?}"));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
