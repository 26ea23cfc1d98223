//! The controller process: answers every state the plant publishes on a domain with
//! [`ControllerCore::answer`] (the same per-state rules as the in-process runner), stamps the
//! command with its timing, and serves `controller select` requests over iceoryx2. A switch
//! happens at a tick boundary and is bumpless where the law has a state to align
//! ([`quad_engine::control::ControllerBank`] keeps every standby law tracking the applied command).

use iceoryx2::port::publisher::PublisherCreateError;
use quad_engine::Vehicle;
use quad_engine::control::core::{Answer, ControllerCore, Granted, MAX_REQUESTS, Stamps, Switch};
use quad_engine::control::design::{Design, L1Params};
use quad_engine::control::swap::SwapSchedule;
use quad_wire::ipc::{
    self, ASAP, ActiveSelect, ClockMode, CommandV1, Domain, Ipc, NONE, PubSub, ReferenceV1,
    STATE_FINAL, SelectResponseV1, SelectStatus, StateV1, failed, monotonic_ns, shutdown_requested,
};
use quad_wire::{Algorithm, TICK_PERIOD_NS};
use std::time::{Duration, Instant};

/// How to run the controller process.
#[derive(Clone, Debug)]
pub struct ControllerConfig {
    pub domain: String,
    /// Algorithm active at tick 0.
    pub algorithm: Algorithm,
    /// Scheduled swaps (the same semantics as `quad_engine::sim::runner::RunConfig::swaps`).
    pub swaps: SwapSchedule,
    /// Priority written into every command: the plant applies the highest-priority live
    /// controller's (warm standby); distinct per domain.
    pub priority: u8,
    /// Keep serving after the plant's run ends (wait for the next plant) instead of exiting.
    pub persist: bool,
    /// Busy-poll for states instead of blocking on the plant's wake-up event (lower latency,
    /// one core busy).
    pub spin: bool,
    /// Sleep until this long before the next state is due, then busy-poll for it
    /// ([`AnswerLoop::idle`]), ns; `None`: block on the plant's event.
    pub wake_before_ns: Option<u64>,
    /// SCHED_FIFO priority for the answer loop, where permitted.
    pub fifo_priority: Option<i32>,
    /// Pin the answer loop to this CPU.
    pub cpu: Option<usize>,
    /// L1 tunables (the other laws take theirs from the paper).
    pub l1: L1Params,
}

impl ControllerConfig {
    pub fn new(domain: &str, algorithm: Algorithm) -> Self {
        Self {
            domain: domain.into(),
            algorithm,
            swaps: SwapSchedule::none(),
            priority: 100,
            persist: false,
            spin: false,
            wake_before_ns: None,
            fifo_priority: None,
            cpu: None,
            l1: L1Params::default(),
        }
    }
}

impl ControllerConfig {
    /// Checks the real-time settings before anything starts: `--fifo` in 1-99, `--cpu` one
    /// this process may use, and no busy-polling (`--spin`) at SCHED_FIFO while the kernel
    /// throttles real-time threads (it would stop the answers for 50 ms each second).
    pub fn check(&self) -> Result<(), ProcessError> {
        let who = self.spin.then_some("controller (--spin)");
        Ok(ipc::rt::check_settings(self.fifo_priority, self.cpu, who)?)
    }
}

/// Why the controller process could not run.
#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    #[error("design: {0}")]
    Design(String),
    #[error(transparent)]
    Ipc(#[from] quad_wire::ipc::IpcError),
    #[error(
        "another controller with priority {priority} is already running on domain {domain}; give this one another --priority"
    )]
    PriorityTaken { domain: String, priority: u8 },
    #[error(
        "domain {domain} already has {max} controllers, the most its plant tells apart; stop one first (or use another --domain)"
    )]
    TooManyControllers { domain: String, max: usize },
}

/// How long a state may wait for the reference it names (the plant publishes the reference
/// first; only a late joiner waits, for the history): tries, and the pause between them.
const REFERENCE_TRIES: u32 = 2000;
const REFERENCE_POLL: Duration = Duration::from_micros(50);

/// `--spin`: how long after the last state the loop busy-polls before it blocks (more than a
/// realtime period, so a 1 kHz plant keeps it spinning).
const SPIN_BUDGET: Duration = Duration::from_millis(2);

/// `--wake-before-us`: states this far apart (nine tenths of a period) come from a plant that
/// ticks once a period.
const PACED: u64 = TICK_PERIOD_NS * 9 / 10;

/// The one-line report of a switch.
pub fn describe_switch(s: &Switch) -> String {
    format!("controller: {s}")
}

/// The process's iceoryx2 ports on one domain.
struct Ports {
    domain: Domain,
    state_service: PubSub<StateV1>,
    state: iceoryx2::port::subscriber::Subscriber<Ipc, StateV1, ()>,
    reference: iceoryx2::port::subscriber::Subscriber<Ipc, ReferenceV1, ()>,
    command: iceoryx2::port::publisher::Publisher<Ipc, CommandV1, ()>,
    select: iceoryx2::port::server::Server<
        Ipc,
        quad_wire::ipc::SelectRequestV1,
        (),
        SelectResponseV1,
        (),
    >,
    state_ready: iceoryx2::port::listener::Listener<Ipc>,
    command_ready: iceoryx2::port::notifier::Notifier<Ipc>,
    /// The claim on this controller's priority on the domain (held, never sent on).
    _priority: iceoryx2::port::publisher::Publisher<Ipc, u64, ()>,
}

impl Ports {
    fn open(domain: &str, priority: u8) -> Result<Self, ProcessError> {
        let d = Domain::join(domain, "controller")?;
        // A controller killed with -9 still holds its priority claim until iceoryx2's dead-node
        // cleanup removes it: clean first, so that it can be restarted at once.
        let _ = d.node.try_cleanup_dead_nodes();
        let claim = d
            .priority_service(priority)?
            .publisher_builder()
            .create()
            .map_err(|_| ProcessError::PriorityTaken {
                domain: d.names.domain.clone(),
                priority,
            })?;
        let state_service = d.state_service()?;
        let select_service = d.select_service()?;
        let ports =
            Self {
                state: ipc::subscriber(&state_service, "cannot create the state subscriber")?,
                reference: ipc::subscriber(
                    &d.reference_service()?,
                    "cannot create the reference subscriber",
                )?,
                command: d.command_service()?.publisher_builder().create().map_err(
                    |e| match e {
                        PublisherCreateError::ExceedsMaxSupportedPublishers => {
                            ProcessError::TooManyControllers {
                                domain: d.names.domain.clone(),
                                max: ipc::MAX_CONTROLLERS,
                            }
                        }
                        e => failed("cannot create the command publisher")(e).into(),
                    },
                )?,
                select: select_service
                    .server_builder()
                    .create()
                    .map_err(failed("cannot create the select server"))?,
                state_ready: ipc::listener(&d.state_ready_service()?)?,
                command_ready: ipc::notifier(&d.command_ready_service()?)?,
                state_service,
                domain: d,
                _priority: claim,
            };
        Ok(ports)
    }

    fn name(&self) -> &str {
        &self.domain.names.domain
    }

    /// Whether the plant has gone ([`ipc::Domain::plant_gone`]).
    fn plant_gone(&self) -> bool {
        self.domain.plant_gone(&self.state_service)
    }
}

/// The answer loop's state between two iterations.
struct AnswerLoop<'a> {
    cfg: &'a ControllerConfig,
    ports: Ports,
    core: ControllerCore,
    /// Reply channels of waiting `select` requests, by request id.
    replies: Vec<(u64, ActiveSelect)>,
    next_request: u64,
    granted: Vec<Granted>,
    plant: Option<u64>,
    last_state: Instant,
    switches: Vec<Switch>,
    /// The state-ready wait, with its budget against a client that floods the event.
    wake_ups: ipc::WakeUps,
    /// The last state's publish stamp (`u64::MAX` before the first, which is not taken as
    /// paced), and when the next is due (one period later) if the plant ticks once a period:
    /// the last two states came at least [`PACED`] apart.
    last_publish_ns: u64,
    due_ns: Option<u64>,
}

/// What to do after the run of one plant ended.
#[derive(PartialEq)]
enum Next {
    Continue,
    Exit,
}

/// Runs the controller process until the plant's run ends (or SIGINT / SIGTERM). Returns the
/// switches made.
pub fn run(cfg: &ControllerConfig) -> Result<Vec<Switch>, ProcessError> {
    let design = Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Default::default(), cfg.l1)
        .map_err(|e| ProcessError::Design(e.to_string()))?;
    cfg.check()?;
    let ports = Ports::open(&cfg.domain, cfg.priority)?;
    apply_settings(cfg, ports.name());
    let mut core = ControllerCore::new(&design, cfg.algorithm, cfg.swaps.clone());
    core.id = std::process::id() as u64;
    let mut l = AnswerLoop {
        core,
        cfg,
        ports,
        replies: Vec::with_capacity(MAX_REQUESTS),
        next_request: 0,
        granted: Vec::with_capacity(MAX_REQUESTS),
        plant: None,
        last_state: Instant::now(),
        switches: Vec::new(),
        wake_ups: ipc::WakeUps::default(),
        last_publish_ns: u64::MAX,
        due_ns: None,
    };
    l.run()?;
    Ok(l.switches)
}

/// Applies `--cpu` and `--fifo` and says what the controller is doing.
fn apply_settings(cfg: &ControllerConfig, domain: &str) {
    let mut applied = Vec::new();
    if cfg.spin {
        applied.push("busy-polling".to_string());
    }
    let settings = [
        cfg.cpu.map(ipc::rt::set_affinity),
        cfg.fifo_priority.map(ipc::rt::set_fifo_priority),
    ];
    for r in settings.into_iter().flatten() {
        match r {
            Ok(t) => applied.push(t),
            Err(e) => println!("controller: {e}"),
        }
    }
    let hosts = Algorithm::LAWS.map(Algorithm::name).join(", ");
    let applied = applied.iter().map(|a| format!(", {a}")).collect::<String>();
    println!(
        "controller: {} active (hosts {hosts}){applied}; waiting for a plant on domain {domain}",
        cfg.algorithm
    );
}

impl AnswerLoop<'_> {
    fn run(&mut self) -> Result<(), ProcessError> {
        loop {
            if shutdown_requested() {
                println!(
                    "controller: {}; answered {} states, exiting",
                    ipc::shutdown_signal(),
                    self.core.answered()
                );
                return Ok(());
            }
            self.receive_requests()?;
            self.receive_references()?;
            let sample = self
                .ports
                .state
                .receive()
                .map_err(failed("receiving the state"))?;
            let Some(sample) = sample else {
                if self.idle()? == Next::Exit {
                    return Ok(());
                }
                continue;
            };
            let receive_ns = monotonic_ns();
            self.wake_ups.progress();
            self.last_state = Instant::now();
            let s: StateV1 = *sample;
            drop(sample);
            if s.flags & STATE_FINAL != 0 {
                if self.run_ended(&s) == Next::Exit {
                    return Ok(());
                }
                continue;
            }
            self.follow_plant(&s);
            self.drop_abandoned();
            self.answer(&s, receive_ns)?;
            if self.cfg.wake_before_ns.is_some() {
                self.expect_next(&s);
            }
        }
    }

    /// No state waiting: notice a plant that went away, then wait for the next state.
    fn idle(&mut self) -> Result<Next, ProcessError> {
        if self.plant.is_some() && self.last_state.elapsed() > Duration::from_secs(1) {
            self.last_state = Instant::now();
            if self.ports.plant_gone() {
                let last = self.core.last_tick().unwrap_or(0);
                println!(
                    "controller: the plant on domain {} went away after tick {last}; answered {} states",
                    self.ports.name(),
                    self.core.answered()
                );
                return Ok(self.next_run());
            }
        }
        if let (Some(before), Some(due)) = (self.cfg.wake_before_ns, self.due_ns) {
            let now = monotonic_ns();
            if now + before < due {
                ipc::rt::sleep_until(due - before);
                return Ok(Next::Continue);
            }
            if now < due + TICK_PERIOD_NS {
                std::hint::spin_loop();
                return Ok(Next::Continue);
            }
            // A period past due: the plant is late, stalled or gone; its event wakes this loop.
            self.due_ns = None;
        }
        // Busy-polling stops while the plant is quiet (stalled, descheduled, between runs),
        // leaving the CPU to it; its next state's event wakes this loop.
        if self.cfg.spin && self.last_state.elapsed() < SPIN_BUDGET {
            std::hint::spin_loop();
        } else {
            self.wake_ups
                .wait(&self.ports.state_ready, Duration::from_millis(20));
        }
        Ok(Next::Continue)
    }

    /// `--wake-before-us`: when the state after `s` is due, if the plant ticks once a period
    /// (realtime, paced lockstep; unpaced lockstep answers at once and is never slept for).
    /// The state's notification is taken here, after the answer: the loop busy-polls instead
    /// of waiting on the event, which would otherwise hold a stale wake-up.
    fn expect_next(&mut self, s: &StateV1) {
        let paced = s.publish_ns.saturating_sub(self.last_publish_ns) >= PACED;
        self.last_publish_ns = s.publish_ns;
        self.due_ns = paced.then_some(s.publish_ns + TICK_PERIOD_NS);
        let _ = ipc::wait_for(&self.ports.state_ready, Duration::ZERO);
    }

    /// The plant's end-of-run state.
    fn run_ended(&mut self, s: &StateV1) -> Next {
        if self.plant.is_some_and(|p| p != s.plant_id) {
            return Next::Continue;
        }
        let requests = std::mem::take(&mut self.replies);
        let active = self.core.active().code();
        self.core.take_requests(|r| {
            if let Some(reply) = find_reply(&requests, r.id) {
                let _ = reply.send_copy(response(
                    SelectStatus::RunEnded,
                    NONE,
                    r.requested_after,
                    (active, active),
                    None,
                ));
            }
        });
        if self.plant.is_none() {
            return Next::Continue;
        }
        println!(
            "controller: the plant's run ended after tick {}; answered {} states",
            s.tick.saturating_sub(1),
            self.core.answered()
        );
        self.next_run()
    }

    fn next_run(&mut self) -> Next {
        if !self.cfg.persist {
            return Next::Exit;
        }
        self.plant = None;
        self.core.restart();
        println!(
            "controller: waiting for a plant on domain {}",
            self.ports.name()
        );
        Next::Continue
    }

    /// A state from a plant not seen before starts a new run.
    fn follow_plant(&mut self, s: &StateV1) {
        if self.plant == Some(s.plant_id) {
            return;
        }
        if self.plant.is_some() || self.core.answered() > 0 {
            self.core.restart();
        }
        self.plant = Some(s.plant_id);
        let clock = match ClockMode::try_from(s.clock) {
            Ok(ClockMode::Realtime) => "realtime clock".to_string(),
            Ok(ClockMode::Lockstep) => "lockstep clock".to_string(),
            Err(e) => e.to_string(),
        };
        println!(
            "controller: answering plant {} on domain {} from tick {} ({clock})",
            s.plant_id,
            self.ports.name(),
            s.tick
        );
    }

    fn receive_references(&mut self) -> Result<(), ProcessError> {
        while let Some(r) = self
            .ports
            .reference
            .receive()
            .map_err(failed("receiving the reference"))?
        {
            self.core.add_reference(&r);
        }
        Ok(())
    }

    /// Forgets the `select` requests whose caller has gone (it gave up waiting and said so):
    /// they are never carried out.
    fn drop_abandoned(&mut self) {
        if self.replies.is_empty() {
            return;
        }
        let core = &mut self.core;
        self.replies.retain(|(id, reply)| {
            let connected = reply.is_connected();
            if !connected && core.cancel_request(*id) {
                println!(
                    "controller: a select request was abandoned by its caller; not carried out"
                );
            }
            connected
        });
    }

    /// Queues each new `select` request with the core (an unknown algorithm, or the outside
    /// law's code, which this process does not host, is answered now).
    fn receive_requests(&mut self) -> Result<(), ProcessError> {
        while let Some(req) = self
            .ports
            .select
            .receive()
            .map_err(failed("receiving select requests"))?
        {
            let (at_tick, code) = (req.at_tick, req.algorithm);
            let active = self.core.active().code();
            let Some(algorithm) = Algorithm::from_code(code).filter(|a| a.is_law()) else {
                let _ = req.send_copy(response(
                    SelectStatus::Unknown,
                    NONE,
                    None,
                    (active, active),
                    None,
                ));
                continue;
            };
            let at = (at_tick != ASAP).then_some(at_tick);
            let id = self.next_request;
            self.next_request += 1;
            if self.core.request_switch(id, at, algorithm).is_ok() {
                self.replies.push((id, req));
            } else {
                println!(
                    "controller: {MAX_REQUESTS} switch requests already waiting; request refused"
                );
            }
        }
        Ok(())
    }

    /// Answers one state: the core's command, stamped and published, then (off the answer's
    /// path) the switch line and the replies to the requests carried out.
    fn answer(&mut self, s: &StateV1, receive_ns: u64) -> Result<(), ProcessError> {
        let (answer, compute_ns) = self.answer_with_reference(s)?;
        let stamps = Stamps {
            controller_id: std::process::id() as u64,
            priority: self.cfg.priority,
            state_publish_ns: s.publish_ns,
            receive_ns,
            compute_ns,
            publish_ns: monotonic_ns(),
        };
        self.ports
            .command
            .send_copy(answer.message(&stamps))
            .map_err(failed("publishing the command"))?;
        let _ = self.ports.command_ready.notify();
        if let Some(sw) = answer.switch {
            println!("{}", describe_switch(&sw));
            self.switches.push(sw);
        }
        self.reply_granted(&answer);
        Ok(())
    }

    /// [`ControllerCore::answer`], waiting (briefly) for the reference the state names: the
    /// plant sends it before the state, but after a late join it comes from the history.
    /// Returns the answer and the time the core took for it, ns.
    fn answer_with_reference(&mut self, s: &StateV1) -> Result<(Answer, u64), ProcessError> {
        self.granted.clear();
        let mut tries = 0;
        loop {
            let granted = &mut self.granted;
            let t0 = monotonic_ns();
            match self.core.answer(s, |g| granted.push(g)) {
                Ok(a) => return Ok((a, monotonic_ns() - t0)),
                Err(missing) if tries == REFERENCE_TRIES || shutdown_requested() => {
                    println!(
                        "controller: reference {} named by tick {} never arrived; keeping the last one",
                        missing.seq, missing.tick
                    );
                    self.core.keep_reference(missing.seq);
                }
                Err(_) => {
                    tries += 1;
                    std::thread::sleep(REFERENCE_POLL);
                    self.receive_references()?;
                }
            }
        }
    }

    fn reply_granted(&mut self, answer: &Answer) {
        for g in self.granted.drain(..) {
            let Some(i) = self.replies.iter().position(|(id, _)| *id == g.request.id) else {
                continue;
            };
            let (_, reply) = self.replies.swap_remove(i);
            let previous = answer.switch.map_or(g.request.algorithm, |w| w.from);
            let status = if g.late {
                SelectStatus::Late
            } else {
                SelectStatus::Ok
            };
            let _ = reply.send_copy(response(
                status,
                g.tick,
                g.request.requested_after,
                (answer.algorithm.code(), previous.code()),
                answer.switch.as_ref(),
            ));
        }
    }
}

fn find_reply(replies: &[(u64, ActiveSelect)], id: u64) -> Option<&ActiveSelect> {
    replies.iter().find(|(i, _)| *i == id).map(|(_, r)| r)
}

/// A `select` answer; `codes` = (active, previous) algorithm codes.
fn response(
    status: SelectStatus,
    effective_tick: u64,
    requested_after: Option<u64>,
    codes: (u8, u8),
    switch: Option<&Switch>,
) -> SelectResponseV1 {
    SelectResponseV1 {
        effective_tick,
        requested_after_tick: requested_after.unwrap_or(NONE),
        jump: switch.map_or(0.0, |w| w.jump),
        step: switch.map_or(0.0, |w| w.step),
        status: status.into(),
        active: codes.0,
        previous: codes.1,
        _pad: [0; 5],
    }
}
