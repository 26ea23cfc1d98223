//! The controller's per-state rules, written once and free of I/O: which reference is in force,
//! which switch is due (scheduled `--swap`s first, then `controller select` requests; the last
//! one due wins), the bank's command, and the record of a switch. The in-process runner
//! (`crate::sim::runner`) and the controller process ([`crate::process`]) both call
//! [`ControllerCore::answer`] for every state; the order of a whole tick is in the README's
//! "One tick" section.
//!
//! Like the plant's core, it speaks the wire's plain-data messages ([`StateV1`], [`ReferenceV1`],
//! [`CommandV1`]), so both transports hand it the same values. [`ControllerCore::answer`]
//! allocates nothing (`tests/alloc.rs`).

use crate::control::bank::{ControllerBank, Standby};
use crate::control::design::Design;
use crate::control::swap::SwapSchedule;
use crate::messages::{COMMAND_SWITCHED, CommandV1, ReferenceV1, StateV1};
use crate::{Algorithm, Input, Reference, State};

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

impl std::fmt::Display for Switch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "switched {} -> {} at tick {} (t = {:.3} s): command jump {:.3e} V^2 (vs. {} at the same tick), step {:.3e} V^2 (vs. the previous tick)",
            self.from,
            self.to,
            self.tick,
            crate::Tick(self.tick).seconds(),
            self.jump,
            self.from,
            self.step
        )
    }
}

/// A `controller select` request waiting for its tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SwitchRequest {
    /// The caller's handle for the request (the process keeps the reply channel under it).
    pub id: u64,
    /// Switch at this tick's boundary, or (`None`) at the next state answered.
    pub at_tick: Option<u64>,
    pub algorithm: Algorithm,
    /// The last tick answered when the request arrived (`None`: none yet).
    pub requested_after: Option<u64>,
}

/// A request that was carried out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Granted {
    pub request: SwitchRequest,
    /// The tick whose command first came from the requested algorithm.
    pub tick: u64,
    /// The requested tick had already passed.
    pub late: bool,
}

/// The answer to one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Answer {
    pub tick: u64,
    pub u: Input,
    pub algorithm: Algorithm,
    pub switch: Option<Switch>,
}

/// The stamps a transport adds to an answer (all 0 in-process).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stamps {
    pub controller_id: u64,
    pub priority: u8,
    pub state_publish_ns: u64,
    pub receive_ns: u64,
    pub publish_ns: u64,
    pub compute_ns: u64,
}

impl Answer {
    /// The command message for the plant.
    #[inline]
    pub fn message(&self, s: &Stamps) -> CommandV1 {
        CommandV1 {
            tick: self.tick,
            u: self.u.into(),
            controller_id: s.controller_id,
            state_publish_ns: s.state_publish_ns,
            receive_ns: s.receive_ns,
            publish_ns: s.publish_ns,
            compute_ns: s.compute_ns,
            algorithm: self.algorithm.code(),
            priority: s.priority,
            flags: if self.switch.is_some() {
                COMMAND_SWITCHED
            } else {
                0
            },
            _pad: [0; 5],
        }
    }
}

/// The state names a reference this controller has not received.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("state {tick} names reference {seq}, which has not arrived")]
pub struct MissingReference {
    pub tick: u64,
    pub seq: u64,
}

/// More `controller select` requests are waiting than the controller keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{MAX_REQUESTS} switch requests are already waiting")]
pub struct TooManyRequests;

/// Most `controller select` requests waiting at once.
pub const MAX_REQUESTS: usize = 16;
/// References kept for lookup by sequence number.
const REFERENCES_KEPT: usize = 64;

/// The bank as it was before a tick's command, to redo that tick as tracking if the plant
/// applied another command (warm standby). Plain fixed-size data: no heap.
#[derive(Clone)]
struct Rewind {
    bank: ControllerBank,
    x: State,
    r: Reference,
    tick: u64,
}

/// The controller between two states: the bank, the switches to come, the references.
pub struct ControllerCore {
    /// This controller's instance id, as stamped on its commands (`CommandV1::controller_id`;
    /// 0 in-process): a state whose applied command is not this one's makes it a standby.
    pub id: u64,
    rewind: Option<Rewind>,
    design: Design,
    initial: Algorithm,
    bank: ControllerBank,
    swaps: SwapSchedule,
    next_swap: usize,
    requests: Vec<SwitchRequest>,
    last_u: Option<Input>,
    last_tick: Option<u64>,
    references: Vec<ReferenceV1>,
    reference: Reference,
    reference_seq: u64,
    answered: u64,
}

impl ControllerCore {
    /// `algorithm` active at tick 0, then the swaps of `swaps`; the standby laws track (a
    /// `controller select` may come at any tick).
    pub fn new(design: &Design, algorithm: Algorithm, swaps: SwapSchedule) -> Self {
        Self::with_standby(design, algorithm, swaps, Standby::Track)
    }

    /// As [`ControllerCore::new`], the standby laws doing `standby`: [`Standby::Idle`] only
    /// where no switch can come (an in-process run without swaps).
    pub fn with_standby(
        design: &Design,
        algorithm: Algorithm,
        swaps: SwapSchedule,
        standby: Standby,
    ) -> Self {
        Self {
            id: 0,
            rewind: None,
            bank: ControllerBank::with_standby(design, algorithm, standby),
            design: design.clone(),
            initial: algorithm,
            swaps,
            next_swap: 0,
            requests: Vec::with_capacity(MAX_REQUESTS),
            last_u: None,
            last_tick: None,
            references: Vec::with_capacity(REFERENCES_KEPT),
            reference: Reference::zeros(),
            reference_seq: 0,
            answered: 0,
        }
    }

    /// Back to the start, for a new plant run (pending requests are kept for the caller to
    /// answer with [`Self::take_requests`]).
    pub fn restart(&mut self) {
        self.bank = ControllerBank::new(&self.design, self.initial);
        self.rewind = None;
        self.next_swap = 0;
        self.last_u = None;
        self.last_tick = None;
        self.references.clear();
        self.reference = Reference::zeros();
        self.reference_seq = 0;
        self.answered = 0;
    }

    /// The algorithm whose command is sent.
    pub fn active(&self) -> Algorithm {
        self.bank.active()
    }

    /// States answered since the start of the run.
    pub fn answered(&self) -> u64 {
        self.answered
    }

    /// The last tick answered.
    pub fn last_tick(&self) -> Option<u64> {
        self.last_tick
    }

    /// Stores a reference the plant published (seq 0 is the zero reference).
    pub fn add_reference(&mut self, r: &ReferenceV1) {
        if self.references.len() == REFERENCES_KEPT {
            self.references.remove(0);
        }
        self.references.push(*r);
    }

    /// Makes reference `seq` the one in force even though it never arrived (the last one stays
    /// in force); the caller says so on its output.
    pub fn keep_reference(&mut self, seq: u64) {
        self.reference_seq = seq;
    }

    #[inline]
    fn use_reference(&mut self, seq: u64) -> bool {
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

    /// Queues a `controller select` request.
    pub fn request_switch(
        &mut self,
        id: u64,
        at_tick: Option<u64>,
        algorithm: Algorithm,
    ) -> Result<(), TooManyRequests> {
        if self.requests.len() == MAX_REQUESTS {
            return Err(TooManyRequests);
        }
        self.requests.push(SwitchRequest {
            id,
            at_tick,
            algorithm,
            requested_after: self.last_tick,
        });
        Ok(())
    }

    /// Removes the waiting request `id` (its caller gave up): it will not be carried out.
    /// Returns whether it was waiting.
    pub fn cancel_request(&mut self, id: u64) -> bool {
        let before = self.requests.len();
        self.requests.retain(|r| r.id != id);
        self.requests.len() != before
    }

    /// Removes every waiting request (the run ended) and passes each to `f`.
    pub fn take_requests(&mut self, mut f: impl FnMut(SwitchRequest)) {
        for r in self.requests.drain(..) {
            f(r);
        }
    }

    /// Answers state `s`: the reference it names, the switch due at its tick (a scheduled swap,
    /// then each request due, the last one winning), the bank's command (the active law
    /// commands, the others track it). Calls `granted` for each request carried out. Changes
    /// nothing if the named reference has not arrived.
    #[inline]
    pub fn answer(
        &mut self,
        s: &StateV1,
        mut granted: impl FnMut(Granted),
    ) -> Result<Answer, MissingReference> {
        if !self.use_reference(s.reference_seq) {
            return Err(MissingReference {
                tick: s.tick,
                seq: s.reference_seq,
            });
        }
        let tick = s.tick;
        let mut switch_to = self.swaps.due(&mut self.next_swap, tick);
        let mut i = 0;
        while i < self.requests.len() {
            let r = self.requests[i];
            if r.at_tick.is_some_and(|t| t > tick) {
                i += 1;
                continue;
            }
            switch_to = Some(r.algorithm);
            self.requests.remove(i);
            granted(Granted {
                request: r,
                tick,
                late: r.at_tick.is_some_and(|t| t < tick),
            });
        }
        let x = State::from(s.x);
        self.follow_applied(s);
        let standby = s.applied_controller_id != self.id;
        let (u, switch) = self.command(tick, &x, switch_to, standby);
        self.last_u = Some(u);
        self.last_tick = Some(tick);
        self.answered += 1;
        Ok(Answer {
            tick,
            u,
            algorithm: self.bank.active(),
            switch,
        })
    }

    /// Warm standby: if the plant applied another controller's command (or its failsafe) over
    /// the previous tick instead of this one's, redo that tick from the bank as it was, as
    /// tracking of what was applied (`StateV1::u_applied`), so that every law continues from
    /// what the vehicle received, as the standby laws of one bank do.
    #[inline]
    fn follow_applied(&mut self, s: &StateV1) {
        let Some(prev) = self.rewind.take() else {
            return;
        };
        let applied = Input::from(s.u_applied);
        if prev.tick + 1 != s.tick
            || s.applied_controller_id == self.id
            || self.last_u == Some(applied)
        {
            // Its own command was applied, or another equal to it: nothing to redo.
            return;
        }
        self.bank = prev.bank;
        self.bank.track(&prev.x, &prev.r, &applied);
        self.last_u = Some(applied);
    }

    /// Keeps the bank before this tick's command when this controller is a standby (its last
    /// command was not the one applied), for [`Self::follow_applied`] at the next tick.
    #[inline]
    fn keep_for_rewind(&mut self, standby: bool, tick: u64, x: &State) {
        if standby {
            self.rewind = Some(Rewind {
                bank: self.bank.clone(),
                x: *x,
                r: self.reference,
                tick,
            });
        }
    }

    /// The bank's command, switching to `switch_to` first if it is not already active.
    #[inline]
    fn command(
        &mut self,
        tick: u64,
        x: &State,
        switch_to: Option<Algorithm>,
        standby: bool,
    ) -> (Input, Option<Switch>) {
        let r = self.reference;
        let Some(to) = switch_to.filter(|&to| to != self.bank.active()) else {
            self.keep_for_rewind(standby, tick, x);
            return (self.bank.command(x, &r), None);
        };
        let from = self.bank.active();
        // What the old law would have commanded at this tick, on a copy of the bank (plain
        // fixed-size data, no heap; only at a switch).
        let u_old = self.bank.clone().command(x, &r);
        self.bank.select(to);
        self.keep_for_rewind(standby, tick, x);
        let u = self.bank.command(x, &r);
        let switch = Switch {
            tick,
            from,
            to,
            jump: (u - u_old).amax(),
            step: self.last_u.map_or(0.0, |p| (u - p).amax()),
        };
        (u, Some(switch))
    }
}
