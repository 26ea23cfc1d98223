//! The plant's per-tick logic without any I/O: the world state, the event schedule it applies by
//! tick number, and the step from `x_k` to `x_{k+1}` under the command that answers tick k.
//!
//! The order of events at tick k is the in-process runner's (`bench::runner`): apply every
//! fault and reference event due at k, publish `x_k`, take the command for tick k (or hold the
//! last one on a deadline miss), integrate `x_{k+1} = step(x_k, U_k, delta_k)` (RK4, eqs. 5-10
//! with `Gamma = Lambda Delta U`, eqs. 18-21), log the tick. [`PlantCore::begin_tick`] and
//! [`PlantCore::finish_tick`] allocate nothing, which `tests/alloc.rs` checks.

use crate::actuator::saturate;
use crate::integrator::{StepConfig, step};
use quad_wire::ipc::{
    ASAP, CLOCK_LOCKSTEP, CommandV1, EVENT_FAULT, EVENT_REFERENCE, EventV1, NONE, ReferenceV1,
    STATE_PREVIOUS_MISSED, StateV1,
};
use quad_wire::{Input, Reference, State, Vehicle};

/// One event waiting for its tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pending {
    /// Tick at which it takes effect.
    pub tick: u64,
    pub event: EventV1,
}

/// What the plant did at one tick: one CSV row of its log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRow {
    pub tick: u64,
    /// `x_k`.
    pub x: State,
    /// Squared voltages applied over the tick (after saturation), V^2.
    pub u: Input,
    pub delta: [f64; 4],
    pub reference: Reference,
    /// Algorithm code of the command applied (0: none yet, hover voltage held).
    pub algorithm: u8,
    /// Controller instance of the command applied ([`NONE`] if none).
    pub controller_id: u64,
    /// Tick the applied command answered (`tick` unless held).
    pub command_tick: u64,
    /// The command for this tick did not arrive in time: the last one was held.
    pub miss: bool,
    /// Monotonic ns: tick start, state publish, command publish (controller), command taken (plant).
    pub tick_start_ns: u64,
    pub state_publish_ns: u64,
    pub command_publish_ns: u64,
    pub command_receive_ns: u64,
    /// Controller compute time, ns (0 if held).
    pub compute_ns: u64,
}

/// Something the log should say besides the row: a fault or reference taking effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Notice {
    Fault {
        tick: u64,
        rotor: usize,
        delta: f64,
        source: u64,
        seq: u64,
    },
    Reference {
        tick: u64,
        r: [f64; 4],
        source: u64,
        seq: u64,
    },
    /// The pending-event table was full: the event was refused.
    Refused { source: u64, seq: u64 },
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
    last_u: Input,
    last_algorithm: u8,
    last_controller: u64,
    last_command_tick: u64,
    last_missed: bool,
    pub misses: u64,
    pub events_applied: u64,
    last_event: (u64, u64),
    pub plant_id: u64,
    pub clock: u8,
}

/// Most events that may wait for their tick at once.
pub const MAX_PENDING: usize = quad_wire::ipc::MAX_SCHEDULE_EVENTS + 64;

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
            last_u: Input::repeat(vehicle.hover_squared_voltage()),
            last_algorithm: 0,
            last_controller: NONE,
            last_command_tick: NONE,
            last_missed: false,
            misses: 0,
            events_applied: 0,
            last_event: (NONE, NONE),
            plant_id: std::process::id() as u64,
            clock: CLOCK_LOCKSTEP,
        }
    }

    /// Queues a fault or reference event. Events are kept in tick order, and events of one
    /// tick in arrival order (as `Scenario::add_fault` keeps them). An [`ASAP`] event, or one
    /// whose tick has passed, takes effect at the next tick boundary. Refuses (returns `Err`)
    /// other kinds, and events beyond [`MAX_PENDING`].
    pub fn push_event(&mut self, e: &EventV1) -> Result<(), Notice> {
        if e.kind != EVENT_FAULT && e.kind != EVENT_REFERENCE {
            return Ok(());
        }
        let refused = Notice::Refused {
            source: e.source,
            seq: e.seq,
        };
        if self.pending.len() >= MAX_PENDING {
            return Err(refused);
        }
        if e.kind == EVENT_FAULT
            && (e.rotor as usize >= quad_wire::ROTORS || quad_wire::check_delta(e.delta).is_err())
        {
            return Err(refused);
        }
        if e.kind == EVENT_REFERENCE && !e.r.iter().all(|v| v.is_finite()) {
            return Err(refused);
        }
        let tick = if e.tick == ASAP {
            self.tick
        } else {
            e.tick.max(self.tick)
        };
        let at = self.pending.partition_point(|p| p.tick <= tick);
        self.pending.insert(at, Pending { tick, event: *e });
        Ok(())
    }

    /// Events still waiting.
    pub fn pending(&self) -> &[Pending] {
        &self.pending
    }

    /// Applies every event due at the current tick; calls `notice` for each one applied.
    /// Returns whether the reference changed.
    pub fn begin_tick(&mut self, mut notice: impl FnMut(Notice)) -> bool {
        let mut n = 0;
        let mut reference_changed = false;
        while n < self.pending.len() && self.pending[n].tick <= self.tick {
            let e = self.pending[n].event;
            match e.kind {
                EVENT_FAULT => {
                    self.delta[e.rotor as usize] = e.delta;
                    notice(Notice::Fault {
                        tick: self.tick,
                        rotor: e.rotor as usize,
                        delta: e.delta,
                        source: e.source,
                        seq: e.seq,
                    });
                }
                _ => {
                    self.reference = Reference::from(e.r);
                    self.reference_seq += 1;
                    self.reference_tick = self.tick;
                    reference_changed = true;
                    notice(Notice::Reference {
                        tick: self.tick,
                        r: e.r,
                        source: e.source,
                        seq: e.seq,
                    });
                }
            }
            self.events_applied += 1;
            self.last_event = (e.source, e.seq);
            n += 1;
        }
        if n > 0 {
            self.pending.drain(..n);
        }
        reference_changed
    }

    /// The state message for the current tick.
    pub fn state_message(&self, publish_ns: u64, flags: u8) -> StateV1 {
        let mut f = flags;
        if self.last_missed {
            f |= STATE_PREVIOUS_MISSED;
        }
        StateV1 {
            tick: self.tick,
            sim_time_ns: self.tick * 1_000_000,
            publish_ns,
            plant_id: self.plant_id,
            x: self.x.into(),
            u_applied: self.last_u.into(),
            delta: self.delta,
            applied_command_tick: self.last_command_tick,
            applied_controller_id: self.last_controller,
            misses: self.misses,
            events_applied: self.events_applied,
            last_event_source: self.last_event.0,
            last_event_seq: self.last_event.1,
            reference_seq: self.reference_seq,
            duration_ticks: self.duration_ticks,
            applied_algorithm: self.last_algorithm,
            clock: self.clock,
            flags: f,
            _pad: [0; 5],
        }
    }

    /// The reference message for the reference in force.
    pub fn reference_message(&self) -> ReferenceV1 {
        ReferenceV1 {
            seq: self.reference_seq,
            tick: self.reference_tick,
            r: self.reference.into(),
            plant_id: self.plant_id,
        }
    }

    /// Ends the current tick: applies `command` (which must answer this tick) or, if `None`,
    /// holds the last one and counts a deadline miss; integrates one tick; returns the log row.
    /// `times` = (tick start, state publish, command receive) in monotonic ns.
    pub fn finish_tick(&mut self, command: Option<&CommandV1>, times: (u64, u64, u64)) -> LogRow {
        let (mut cpub, mut compute) = (0, 0);
        match command {
            Some(c) => {
                self.last_u = saturate(&self.vehicle, &Input::from(c.u));
                self.last_algorithm = c.algorithm;
                self.last_controller = c.controller_id;
                self.last_command_tick = c.tick;
                self.last_missed = false;
                cpub = c.publish_ns;
                compute = c.compute_ns;
            }
            None => {
                self.misses += 1;
                self.last_missed = true;
            }
        }
        let row = LogRow {
            tick: self.tick,
            x: self.x,
            u: self.last_u,
            delta: self.delta,
            reference: self.reference,
            algorithm: self.last_algorithm,
            controller_id: self.last_controller,
            command_tick: self.last_command_tick,
            miss: command.is_none(),
            tick_start_ns: times.0,
            state_publish_ns: times.1,
            command_publish_ns: cpub,
            command_receive_ns: if command.is_some() { times.2 } else { 0 },
            compute_ns: compute,
        };
        self.x = step(
            &self.vehicle,
            &self.x,
            &self.last_u,
            &self.delta,
            &self.step,
        );
        self.tick += 1;
        row
    }

    /// Whether every tick of the run has been done.
    pub fn done(&self) -> bool {
        self.tick >= self.duration_ticks
    }
}
