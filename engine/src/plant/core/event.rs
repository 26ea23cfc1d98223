//! The events service's messages, read: a fault or reference change due at a tick, the end of
//! a schedule, or a refusal that says why a message cannot be applied.

use super::MAX_PENDING;
use crate::Reference;
use crate::messages::{ASAP, EventKind, EventV1};

/// When an event takes effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Due {
    /// At the boundary of this tick (or the next one the plant reaches, if it has passed).
    At(u64),
    /// At the next tick boundary the plant reaches.
    NextTick,
}

/// What an event changes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// Rotor `rotor` (0-based) keeps the fraction `delta` of its thrust and torque (eq. 20).
    Fault { rotor: usize, delta: f64 },
    /// The reference for `y = [X Y Z psi]`.
    Reference(Reference),
}

/// A fault or reference event, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    pub due: Due,
    pub change: Change,
    /// The fault-injector instance that sent it, and its sequence number there.
    pub source: u64,
    pub seq: u64,
}

/// The end-of-schedule marker: every timed event of a schedule came before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScheduleEnd {
    pub source: u64,
    /// Events of the schedule.
    pub len: u64,
    /// Run length the schedule asks for, ticks.
    pub duration_ticks: u64,
}

/// An event message, read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    Event(Event),
    EndOfSchedule(ScheduleEnd),
}

/// Why a message was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    UnknownKind(u32),
    Rotor(u32),
    Delta,
    Reference,
    TooManyPending,
    /// The event's tick is at or after the end of the run: it could never take effect.
    AfterEnd {
        tick: u64,
        duration_ticks: u64,
    },
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UnknownKind(k) => write!(f, "unknown event kind code {k}"),
            Self::Rotor(r) => write!(f, "rotor index {r} is not 0-3"),
            Self::Delta => f.write_str("rotor fault delta outside (0, 1] (eq. 20)"),
            Self::Reference => f.write_str("reference with a non-finite entry"),
            Self::TooManyPending => write!(f, "more than {MAX_PENDING} events waiting"),
            Self::AfterEnd {
                tick,
                duration_ticks,
            } => write!(
                f,
                "due at tick {tick}, at or after the end of the run ({duration_ticks} ticks)"
            ),
        }
    }
}

impl Event {
    /// Reads an event message; refuses unknown kinds, rotors outside 0-3, `delta` outside
    /// `(0, 1]` and non-finite references.
    pub fn from_message(e: &EventV1) -> Result<Message, Refusal> {
        let due = if e.tick == ASAP {
            Due::NextTick
        } else {
            Due::At(e.tick)
        };
        let kind = EventKind::try_from(e.kind).map_err(|_| Refusal::UnknownKind(e.kind))?;
        let change = match kind {
            EventKind::Fault => {
                if e.rotor as usize >= crate::ROTORS {
                    return Err(Refusal::Rotor(e.rotor));
                }
                if crate::check_delta(e.delta).is_err() {
                    return Err(Refusal::Delta);
                }
                Change::Fault {
                    rotor: e.rotor as usize,
                    delta: e.delta,
                }
            }
            EventKind::Reference => {
                if !e.r.iter().all(|v| v.is_finite()) {
                    return Err(Refusal::Reference);
                }
                Change::Reference(Reference::from(e.r))
            }
            EventKind::EndOfSchedule => {
                return Ok(Message::EndOfSchedule(ScheduleEnd {
                    source: e.source,
                    len: e.schedule_len,
                    duration_ticks: e.duration_ticks,
                }));
            }
        };
        Ok(Message::Event(Event {
            due,
            change,
            source: e.source,
            seq: e.seq,
        }))
    }
}

/// One event waiting for its tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pending {
    /// Tick at which it takes effect.
    pub tick: u64,
    pub event: Event,
}
