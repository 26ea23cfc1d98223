//! One controller as the [`super::Arbiter`] knows it ([`Peer`]), and its answer to the
//! current tick.

use crate::messages::CommandV1;
use crate::plant::core::CommandRefusal;

/// A controller's answer to the current tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Answer {
    /// None yet.
    Awaited,
    /// A command the plant may apply, and when the plant took it (monotonic ns).
    Valid(CommandV1, u64),
    /// A command the plant refused: it answers the tick but is never applied.
    Refused(CommandRefusal),
}

/// One controller the plant has heard from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peer {
    /// `CommandV1::controller_id` (its process id).
    pub id: u64,
    pub priority: u8,
    /// Answering: the plant waits for its answer each tick.
    pub present: bool,
    /// Ticks answered since it (re)joined, hiccups included.
    pub streak: u64,
    /// The last tick it answered in time.
    pub last_answer: u64,
    /// It was reported gone (or never seen): its next answer is reported as a join.
    pub(super) reported_gone: bool,
    /// When it became present by an answer to the tick just left (monotonic ns), until it
    /// answers the current tick.
    pub(super) caught_up_ns: Option<u64>,
    /// It was found behind: its answers to the tick just left do not make it present.
    pub(super) behind: bool,
    /// Realtime: the answers in a row to the tick just left, published before its deadline,
    /// and the last tick so answered ([`super::ADMIT_TICKS`]).
    pub(super) proving: (u64, u64),
    /// Realtime: present by its proof (`Arbiter::late_answer`), and no tick answered in time
    /// since.
    pub(super) admitted: bool,
    /// Its answer to the current tick.
    pub(super) answer: Answer,
}

impl Peer {
    /// A controller heard from for the first time, by its command `c`: not yet waited for.
    pub(super) fn first_heard(c: &CommandV1) -> Self {
        Self {
            id: c.controller_id,
            priority: c.priority,
            present: false,
            streak: 0,
            last_answer: c.tick,
            reported_gone: true,
            caught_up_ns: None,
            behind: false,
            proving: (0, 0),
            admitted: false,
            answer: Answer::Awaited,
        }
    }

    pub(super) fn answered(&self) -> bool {
        self.answer != Answer::Awaited
    }

    pub(super) fn valid_answer(&self) -> Option<(CommandV1, u64)> {
        match self.answer {
            Answer::Valid(c, at) => Some((c, at)),
            _ => None,
        }
    }

    /// It answers (again): waited for from now on. True if it comes back after it was reported
    /// gone (or is new): then it starts a new streak.
    pub(super) fn answers_again(&mut self, priority: u8) -> bool {
        self.present = true;
        self.priority = priority;
        if !self.reported_gone {
            return false;
        }
        self.reported_gone = false;
        self.streak = 0;
        true
    }
}
