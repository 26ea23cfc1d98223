//! The plant's per-tick rules, written once and free of I/O: the world between two ticks, the
//! events it applies by tick number, and the step from `x_k` to `x_{k+1}` under the command that
//! answers tick k. The in-process runner (`crate::sim::runner`) and the plant process (the
//! `plant` crate) both drive it through [`run_tick`] and a [`PlantPort`]; they differ only in
//! how messages travel (a direct call, or iceoryx2).
//!
//! The order of a tick is described once, in the README's "One tick" section; in code it is
//! [`run_tick`]. [`PlantCore::begin_tick`] and [`PlantCore::finish_tick`] allocate nothing, which
//! the plant's `tests/alloc.rs` checks.
//!
//! The core speaks the wire's plain-data messages ([`EventV1`], [`StateV1`], [`ReferenceV1`],
//! [`CommandV1`]) so that both transports hand it exactly the same values; every code in them is
//! turned into a typed value at entry ([`Event::from_message`], [`PlantCore::finish_tick`]), and
//! an unknown code is refused with a [`Notice`], never guessed.
//!
//! Beside the tick: `event` reads the events service's messages ([`Event`], [`Refusal`]),
//! `notice` holds what the plant reports besides the row ([`Notice`]), and `row` the row it
//! logs each tick ([`LogRow`], the columns of `crate::record::columns::LOG_COLUMNS`).

mod event;
mod notice;
mod row;

pub use event::{Change, Due, Event, Message, Pending, Refusal, ScheduleEnd};
pub use notice::{CommandRefusal, Notice};
pub use row::LogRow;

use crate::messages::{
    ClockMode, CommandV1, EventV1, NONE, ReferenceV1, STATE_FAILSAFE, STATE_PREVIOUS_MISSED,
    StateV1,
};
use crate::plant::actuator::saturate;
use crate::plant::effects::{EffectError, Effects, EffectsState};
use crate::plant::integrator::{StepConfig, step, step_in_air};
use crate::{Algorithm, Input, Reference, State, Tick, Vehicle};

/// Checks a command before it may reach a rotor: every squared voltage finite and a known
/// algorithm. (Finite values outside `[0, v_max^2]` are saturated, eq. 18, not refused.)
#[inline]
pub fn check_command(c: &CommandV1) -> Result<Algorithm, CommandRefusal> {
    if !c.u.iter().all(|u| u.is_finite()) {
        return Err(CommandRefusal::NonFinite);
    }
    Algorithm::try_from_code(c.algorithm).map_err(|_| CommandRefusal::UnknownAlgorithm(c.algorithm))
}

/// What the plant applies once the applied command is older than the timeout. The plant holds
/// no control law: these are actuator-level inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailsafeAction {
    /// Keep the last command (what a plant without a watchdog does).
    HoldLast,
    /// Every rotor at the hover squared voltage `v_h^2` (eq. 49): what the plant applies before
    /// the first command; keeps a fault-free vehicle at rest.
    Hover,
    /// Every rotor at 0 V.
    MotorsOff,
}

impl FailsafeAction {
    /// The name used on the command line and in the log.
    pub fn name(self) -> &'static str {
        match self {
            Self::HoldLast => "hold-last",
            Self::Hover => "hover",
            Self::MotorsOff => "motors-off",
        }
    }
}

/// The command watchdog: past `timeout_ticks` ticks without a new valid command the plant
/// applies `action` until a valid command comes again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Watchdog {
    pub timeout_ticks: u64,
    pub action: FailsafeAction,
}

/// The default command timeout, ticks (ms).
pub const DEFAULT_COMMAND_TIMEOUT_TICKS: u64 = 10;

impl Default for Watchdog {
    fn default() -> Self {
        Self {
            timeout_ticks: DEFAULT_COMMAND_TIMEOUT_TICKS,
            action: FailsafeAction::Hover,
        }
    }
}

/// What the transport must deliver at the start of a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickStart {
    /// The reference to publish before the state: at the first tick and whenever it changed.
    pub reference: Option<ReferenceV1>,
}

/// The simulated world between two ticks.
#[derive(Clone, Debug)]
pub struct PlantCore {
    pub vehicle: Vehicle,
    pub step: StepConfig,
    /// The next tick to run.
    pub tick: u64,
    pub duration_ticks: u64,
    pub x: State,
    pub delta: [f64; 4],
    pub reference: Reference,
    pub reference_seq: u64,
    pub reference_tick: u64,
    pending: Vec<Pending>,
    schedule: Option<ScheduleEnd>,
    last_u: Input,
    last_algorithm: Option<Algorithm>,
    last_controller: Option<u64>,
    last_command_tick: Option<u64>,
    last_missed: bool,
    pub misses: u64,
    /// Commands refused (NaN, infinite, unknown algorithm).
    pub rejected_commands: u64,
    /// The command watchdog.
    pub watchdog: Watchdog,
    /// The tick from which the failsafe is applied, while it is.
    failsafe_since: Option<u64>,
    /// Times the watchdog fired.
    pub failsafes: u64,
    pub events_applied: u64,
    last_event: Option<(u64, u64)>,
    pub plant_id: u64,
    pub clock: ClockMode,
    /// Sensor noise, rotor dynamics and wind (all off: the paper's plant).
    effects: EffectsState,
}

/// Most events that may wait for their tick at once.
pub const MAX_PENDING: usize = crate::messages::MAX_SCHEDULE_EVENTS + 64;

impl PlantCore {
    /// At hover at the origin, no fault, zero reference, before tick 0. Before the first
    /// command arrives the plant holds the hover voltage (eq. 49).
    pub fn new(vehicle: Vehicle, step: StepConfig, duration_ticks: u64) -> Self {
        Self {
            vehicle,
            step,
            tick: 0,
            duration_ticks,
            x: State::zeros(),
            delta: [1.0; 4],
            reference: Reference::zeros(),
            reference_seq: 0,
            reference_tick: 0,
            pending: Vec::with_capacity(MAX_PENDING),
            schedule: None,
            last_u: Input::repeat(vehicle.hover_squared_voltage()),
            last_algorithm: None,
            last_controller: None,
            last_command_tick: None,
            last_missed: false,
            misses: 0,
            rejected_commands: 0,
            watchdog: Watchdog::default(),
            failsafe_since: None,
            failsafes: 0,
            events_applied: 0,
            last_event: None,
            plant_id: std::process::id() as u64,
            clock: ClockMode::Lockstep,
            effects: EffectsState::new(
                &Effects::OFF,
                Input::repeat(vehicle.hover_squared_voltage()),
            ),
        }
    }

    /// Sets the plant effects for the run (before its first tick: the noise and the wind are
    /// keyed by tick from 0, and the rotors start at the hover voltage the plant holds).
    pub fn set_effects(&mut self, effects: &Effects) -> Result<(), EffectError> {
        effects.check()?;
        if self.tick != 0 {
            return Err(EffectError {
                name: "effects".into(),
                problem: format!(
                    "must be set before the first tick, not at tick {}",
                    self.tick
                ),
            });
        }
        self.effects = EffectsState::new(effects, self.last_u);
        Ok(())
    }

    /// The plant effects of the run.
    pub fn effects(&self) -> &Effects {
        &self.effects.effects
    }

    /// The effects' state at the current tick: the rotors' delivered voltages, the air, the
    /// gyro bias.
    pub fn effects_state(&self) -> &EffectsState {
        &self.effects
    }

    /// Takes one message of the events service: queues a fault or reference event, or records
    /// the end of the schedule (the first one seen; the run length is taken from it unless the
    /// plant was given one). Refuses invalid events, with the reason, in a [`Notice`].
    pub fn receive_event(&mut self, e: &EventV1) -> Result<(), Notice> {
        let refused = |why| Notice::Refused {
            source: e.source,
            seq: e.seq,
            why,
        };
        match Event::from_message(e).map_err(refused)? {
            Message::Event(ev) => self.push_event(ev).map_err(refused),
            Message::EndOfSchedule(end) => {
                if self.schedule.is_none() {
                    self.schedule = Some(end);
                    if self.duration_ticks == 0 {
                        self.duration_ticks = end.duration_ticks;
                    }
                }
                Ok(())
            }
        }
    }

    /// Queues an event. Events are kept in tick order, and events of one tick in arrival order
    /// (as the scenario lists them). An event whose tick has passed takes effect at the next
    /// tick boundary.
    pub fn push_event(&mut self, event: Event) -> Result<(), Refusal> {
        if self.pending.len() >= MAX_PENDING {
            return Err(Refusal::TooManyPending);
        }
        let tick = match event.due {
            Due::NextTick => self.tick,
            Due::At(t) => t.max(self.tick),
        };
        if self.duration_ticks > 0 && tick >= self.duration_ticks {
            return Err(Refusal::AfterEnd {
                tick,
                duration_ticks: self.duration_ticks,
            });
        }
        let at = self.pending.partition_point(|p| p.tick <= tick);
        self.pending.insert(at, Pending { tick, event });
        Ok(())
    }

    /// Events still waiting.
    pub fn pending(&self) -> &[Pending] {
        &self.pending
    }

    /// The end-of-schedule marker, once it has arrived.
    pub fn schedule(&self) -> Option<ScheduleEnd> {
        self.schedule
    }

    /// Starts the current tick: applies every event due at it (calling `notice` for each) and
    /// says whether the reference must be published before the state.
    #[inline]
    pub fn begin_tick(&mut self, mut notice: impl FnMut(Notice)) -> TickStart {
        let due = self.pending.partition_point(|p| p.tick <= self.tick);
        let mut reference_changed = self.tick == 0;
        for i in 0..due {
            let e = self.pending[i].event;
            reference_changed |= self.apply(&e);
            notice(self.applied_notice(&e));
        }
        if due > 0 {
            self.pending.drain(..due);
        }
        self.effects.begin(self.tick);
        TickStart {
            reference: reference_changed.then(|| self.reference_message()),
        }
    }

    /// Applies one event now; true if it changed the reference.
    #[inline]
    fn apply(&mut self, e: &Event) -> bool {
        self.events_applied += 1;
        self.last_event = Some((e.source, e.seq));
        match e.change {
            Change::Fault { rotor, delta } => {
                self.delta[rotor] = delta;
                false
            }
            Change::Reference(r) => {
                self.reference = r;
                self.reference_seq += 1;
                self.reference_tick = self.tick;
                true
            }
        }
    }

    #[inline]
    fn applied_notice(&self, e: &Event) -> Notice {
        let (tick, source, seq) = (self.tick, e.source, e.seq);
        match e.change {
            Change::Fault { rotor, delta } => Notice::Fault {
                tick,
                rotor,
                delta,
                source,
                seq,
            },
            Change::Reference(r) => Notice::Reference {
                tick,
                r: r.into(),
                source,
                seq,
            },
        }
    }

    /// The state message for the current tick.
    #[inline]
    pub fn state_message(&self, publish_ns: u64, flags: u8) -> StateV1 {
        let mut f = flags;
        if self.last_missed {
            f |= STATE_PREVIOUS_MISSED;
        }
        if self.failsafe_since.is_some() {
            f |= STATE_FAILSAFE;
        }
        StateV1 {
            tick: self.tick,
            sim_time_ns: Tick(self.tick).nanos(),
            publish_ns,
            plant_id: self.plant_id,
            // What the controllers are given: the true state, or it measured through the
            // sensor noise (`crate::plant::effects::noise`).
            x: self.effects.measure(&self.x).into(),
            u_applied: self.last_u.into(),
            delta: self.delta,
            applied_command_tick: self.last_command_tick.unwrap_or(NONE),
            applied_controller_id: self.last_controller.unwrap_or(NONE),
            misses: self.misses,
            events_applied: self.events_applied,
            last_event_source: self.last_event.map_or(NONE, |(source, _)| source),
            last_event_seq: self.last_event.map_or(NONE, |(_, seq)| seq),
            reference_seq: self.reference_seq,
            duration_ticks: self.duration_ticks,
            applied_algorithm: self.last_algorithm.map_or(0, Algorithm::code),
            clock: self.clock.into(),
            flags: f,
            _pad: [0; 5],
        }
    }

    /// The reference message for the reference in force.
    #[inline]
    pub fn reference_message(&self) -> ReferenceV1 {
        ReferenceV1 {
            seq: self.reference_seq,
            tick: self.reference_tick,
            r: self.reference.into(),
            plant_id: self.plant_id,
        }
    }

    /// Ends the current tick: applies `command` if it is valid ([`check_command`]; a refusal
    /// is reported through `notice` and counted), else holds the last valid one (no command at
    /// all is a deadline miss); past the watchdog's timeout applies its failsafe instead;
    /// integrates one tick (RK4, eqs. 5-10 with `Gamma = Lambda Delta U`, eqs. 18-21); returns
    /// the log row. `times` = (tick start, state publish, command receive) in monotonic ns.
    #[inline]
    pub fn finish_tick(
        &mut self,
        command: Option<&CommandV1>,
        times: (u64, u64, u64),
        mut notice: impl FnMut(Notice),
    ) -> LogRow {
        let valid = command.and_then(|c| match check_command(c) {
            Ok(a) => Some((c, a)),
            Err(why) => {
                self.rejected_commands += 1;
                notice(Notice::RejectedCommand {
                    tick: self.tick,
                    controller: c.controller_id,
                    why,
                });
                None
            }
        });
        match valid {
            Some((c, algorithm)) => self.take_command(c, algorithm, &mut notice),
            None => self.hold(command.is_none(), &mut notice),
        }
        let mut row = LogRow {
            tick: self.tick,
            x: self.x,
            u: self.last_u,
            delta: self.delta,
            reference: self.reference,
            algorithm: self.last_algorithm,
            controller_id: self.last_controller,
            command_tick: self.last_command_tick,
            miss: command.is_none(),
            failsafe: self.failsafe_since.is_some(),
            tick_start_ns: times.0,
            state_publish_ns: times.1,
            tick_deadline_ns: 0,
            state_receive_ns: 0,
            command_publish_ns: 0,
            command_receive_ns: 0,
            compute_ns: 0,
        };
        if let Some((c, _)) = valid {
            row.answer_stamps(c, times.2);
        }
        // The rotors deliver the command through their dynamics, and the wind acts through
        // the drag (`crate::plant::effects`); with both off, the paper's step.
        let delivered = self.effects.deliver(&self.last_u);
        self.effects.draw_ahead(self.tick + 1);
        self.x = match self.effects.air() {
            None => step(&self.vehicle, &self.x, &delivered, &self.delta, &self.step),
            Some(air) => step_in_air(
                &self.vehicle,
                &self.x,
                &delivered,
                &self.delta,
                air,
                &self.step,
            ),
        };
        self.tick += 1;
        row
    }

    /// No valid command for this tick: hold the last one (`missed`: none came in time, a
    /// deadline miss), or apply the failsafe once the held command is older than the timeout.
    #[inline]
    fn hold(&mut self, missed: bool, notice: &mut impl FnMut(Notice)) {
        if missed {
            self.misses += 1;
            self.last_missed = true;
        }
        let age = self
            .last_command_tick
            .map_or(self.tick + 1, |t| self.tick - t);
        if self.failsafe_since.is_some() || age <= self.watchdog.timeout_ticks {
            return;
        }
        self.failsafe_since = Some(self.tick);
        self.failsafes += 1;
        let action = self.watchdog.action;
        match action {
            FailsafeAction::HoldLast => {}
            FailsafeAction::Hover => {
                self.last_u = Input::repeat(self.vehicle.hover_squared_voltage());
            }
            FailsafeAction::MotorsOff => self.last_u = Input::zeros(),
        }
        self.last_algorithm = None;
        self.last_controller = None;
        notice(Notice::Failsafe {
            tick: self.tick,
            command_tick: self.last_command_tick,
            action,
        });
    }

    #[inline]
    fn take_command(
        &mut self,
        c: &CommandV1,
        algorithm: Algorithm,
        notice: &mut impl FnMut(Notice),
    ) {
        if let Some(since) = self.failsafe_since.take() {
            notice(Notice::Resumed {
                tick: self.tick,
                since,
                controller: c.controller_id,
            });
        }
        self.last_u = saturate(&self.vehicle, &Input::from(c.u));
        self.last_algorithm = Some(algorithm);
        self.last_controller = Some(c.controller_id);
        self.last_command_tick = Some(c.tick);
        self.last_missed = false;
    }

    /// Whether every tick of the run has been done.
    #[inline]
    pub fn done(&self) -> bool {
        self.tick >= self.duration_ticks
    }
}

/// What the transport got for the command of a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reply {
    /// The command, and when the plant took it (monotonic ns; 0 in-process).
    Command(CommandV1, u64),
    /// No command in time: hold the last one (a deadline miss).
    Missed,
    /// The run is being stopped (a signal): no row for this tick.
    Stopped,
}

/// How the plant's messages travel: a direct call in-process, iceoryx2 between processes.
pub trait PlantPort {
    type Error;
    /// Moves the events that have arrived since the last tick into the core.
    fn receive_events(&mut self, core: &mut PlantCore) -> Result<(), Self::Error>;
    /// Delivers the reference in force (before the state that names it).
    fn publish_reference(&mut self, r: &ReferenceV1) -> Result<(), Self::Error>;
    /// The monotonic clock (ns) used for the state's publish stamp; 0 where time is not real.
    fn now_ns(&self) -> u64;
    /// Delivers `x_k`.
    fn publish_state(&mut self, s: &StateV1) -> Result<(), Self::Error>;
    /// Waits for the command that answers `tick`, as the clock allows.
    fn command(&mut self, tick: u64) -> Result<Reply, Self::Error>;
    /// Something for the log besides the row.
    fn notice(&mut self, n: Notice);
}

/// One plant tick in the one order both transports share (the README's "One tick"):
/// 1. the events that arrived are queued, and every event due at k is applied;
/// 2. the reference is published if it changed (and at tick 0), then the state `x_k`;
/// 3. the command that answers k is taken, or the last one held (a miss);
/// 4. the command is saturated, `x_{k+1}` integrated, and the row returned for the log.
///
/// Returns `None` if the port stopped the run before the tick's command.
#[inline]
pub fn run_tick<P: PlantPort>(
    core: &mut PlantCore,
    port: &mut P,
    tick_start_ns: u64,
) -> Result<Option<LogRow>, P::Error> {
    port.receive_events(core)?;
    let start = core.begin_tick(|n| port.notice(n));
    if let Some(r) = start.reference {
        port.publish_reference(&r)?;
    }
    let publish_ns = port.now_ns();
    port.publish_state(&core.state_message(publish_ns, 0))?;
    let (command, receive_ns) = match port.command(core.tick)? {
        Reply::Command(c, at) => (Some(c), at),
        Reply::Missed => (None, 0),
        Reply::Stopped => return Ok(None),
    };
    let times = (tick_start_ns, publish_ns, receive_ns);
    Ok(Some(
        core.finish_tick(command.as_ref(), times, |n| port.notice(n)),
    ))
}
