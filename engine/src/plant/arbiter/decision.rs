//! The arbiter's record of one tick ([`Decision`]): every controller it knew of at that tick
//! (at most [`MAX_CONTROLLERS`]) with what became of its answer ([`Fate`]) and the plant's
//! stamps, the rule that chose the applied answer ([`Rule`]), and why the highest-priority
//! controller that counted was not applied ([`Decision::bypass`]). A fixed-size `Copy` value:
//! the 1 kHz tick builds it without allocating.

use super::MAX_CONTROLLERS;
use crate::plant::core::CommandRefusal;

/// Which rule of the module doc chose the applied answer of a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// The source (the controller applied at the previous tick, or before ticks without a
    /// valid answer) answered validly: kept.
    Kept,
    /// A settled controller (one that has answered `takeover_ticks` ticks in a row) of the
    /// highest priority among the settled valid answers took over.
    Settled,
    /// As [`Rule::Settled`], by a controller back from a hiccup within
    /// [`super::REJOIN_GRACE_TICKS`]: its streak was kept over the ticks it missed.
    Grace,
    /// No settled controller answered validly, and one controller did: its answer.
    Only,
    /// No settled controller answered validly: the highest priority of several valid answers.
    Highest,
    /// No valid answer: the plant holds the last command (then the watchdog's failsafe).
    None,
}

impl Rule {
    pub const ALL: [Rule; 6] = [
        Self::Kept,
        Self::Settled,
        Self::Grace,
        Self::Only,
        Self::Highest,
        Self::None,
    ];

    /// Its name in the plant's answer table and in `bench cosim`'s summary.
    pub fn name(self) -> &'static str {
        match self {
            Self::Kept => "kept",
            Self::Settled => "settled",
            Self::Grace => "grace",
            Self::Only => "only",
            Self::Highest => "highest",
            Self::None => "none",
        }
    }
}

/// What became of one controller's answer to a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    /// Its command was applied.
    Applied,
    /// Valid and in time, but another controller's was chosen.
    NotChosen,
    /// It answered the tick after its deadline (realtime), or after the plant had decided the
    /// tick (the answer came during the next one).
    Late,
    /// Waited for (present), no answer.
    Absent,
    /// Refused by the plant (`crate::plant::core::check_command`): never applied.
    Refused(CommandRefusal),
    /// Ignored: another present controller has its priority.
    PriorityTaken { holder: u64 },
    /// It answered only another tick than this one (not the tick just left).
    OtherTick,
}

impl Fate {
    /// Its name in the plant's answer table and in `bench cosim`'s summary.
    pub fn name(self) -> &'static str {
        match self {
            Self::Applied => "applied",
            Self::NotChosen => "not-chosen",
            Self::Late => "late",
            Self::Absent => "absent",
            Self::Refused(CommandRefusal::NonFinite) => "refused-non-finite",
            Self::Refused(CommandRefusal::UnknownAlgorithm(_)) => "refused-algorithm",
            Self::PriorityTaken { .. } => "priority-taken",
            Self::OtherTick => "other-tick",
        }
    }
}

/// One controller at one tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    /// `CommandV1::controller_id` (its process id).
    pub id: u64,
    pub priority: u8,
    pub fate: Fate,
    /// The tick its (first) answer answered, if it answered.
    pub answer_tick: Option<u64>,
    /// Its own stamp of the answer (`CommandV1::publish_ns`; 0: no answer).
    pub publish_ns: u64,
    /// When the plant took the answer (monotonic ns, the plant's clock; 0: no answer).
    pub receive_ns: u64,
    /// Valid answers in a row before this tick: the count the rule compares with
    /// `takeover_ticks`.
    pub streak: u64,
    /// Ticks since its last answer before this tick (1: it answered the tick before).
    pub away: u64,
    /// Further answers to this tick, ignored.
    pub duplicates: u32,
}

impl Entry {
    fn awaited(id: u64, priority: u8, streak: u64, away: u64) -> Self {
        Self {
            id,
            priority,
            fate: Fate::Absent,
            answer_tick: None,
            publish_ns: 0,
            receive_ns: 0,
            streak,
            away,
            duplicates: 0,
        }
    }

    /// Whether it counts for "the highest-priority controller" of [`Decision::bypass`]: it
    /// answered this tick (applied, valid, late or refused) or was waited for.
    fn counts(&self) -> bool {
        !matches!(self.fate, Fate::PriorityTaken { .. } | Fate::OtherTick)
    }
}

/// Why the highest-priority controller that counted at a tick was not applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Why {
    /// Its answer came after the deadline or after the decision, by this many ns.
    Late { by_ns: u64 },
    /// It was waited for, and did not answer; `away` ticks since its last answer (within
    /// [`super::REJOIN_GRACE_TICKS`]: still waited for).
    Absent { away: u64 },
    /// Its answer was refused.
    Refused(CommandRefusal),
    /// Its answer was valid, but its streak (`n`) was short of `takeover_ticks` (`of`).
    Streak { n: u64, of: u64 },
}

impl Why {
    /// Its name: its fate's, or `streak`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Late { .. } => Fate::Late.name(),
            Self::Absent { .. } => Fate::Absent.name(),
            Self::Refused(r) => Fate::Refused(r).name(),
            Self::Streak { .. } => "streak",
        }
    }
}

impl std::fmt::Display for Why {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Late { by_ns } => write!(f, "late by {} us", by_ns / 1000),
            Self::Absent { away } => write!(f, "absent ({away} ticks since its last answer)"),
            Self::Refused(r) => write!(f, "refused ({r})"),
            Self::Streak { n, of } => write!(f, "streak {n} of {of}"),
        }
    }
}

/// The arbiter's record of one tick (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub tick: u64,
    pub rule: Rule,
    /// The controller whose answer was applied.
    pub applied: Option<u64>,
    /// The rule's `takeover_ticks`.
    pub takeover_ticks: u64,
    /// The tick's deadline (monotonic ns; `u64::MAX` in lockstep), set by the plant.
    pub deadline_ns: u64,
    /// When the plant decided the tick (monotonic ns), set by the plant.
    pub decided_ns: u64,
    /// Set by the plant: the watchdog's failsafe was applied over the tick.
    pub failsafe: bool,
    entries: [Option<Entry>; MAX_CONTROLLERS],
}

impl Decision {
    pub(super) fn new(tick: u64, takeover_ticks: u64) -> Self {
        Self {
            tick,
            rule: Rule::None,
            applied: None,
            takeover_ticks,
            deadline_ns: u64::MAX,
            decided_ns: 0,
            failsafe: false,
            entries: [None; MAX_CONTROLLERS],
        }
    }

    /// The controllers of the tick, in the order the plant first heard of them this tick.
    pub fn entries(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter().flatten()
    }

    /// Controller `id`'s entry.
    pub fn entry(&self, id: u64) -> Option<&Entry> {
        self.entries().find(|e| e.id == id)
    }

    /// Controller `id`'s entry, added (waited for, no answer yet) if it has none and there is
    /// room.
    pub(super) fn entry_mut(&mut self, id: u64, priority: u8) -> Option<&mut Entry> {
        let i = self
            .entries
            .iter()
            .position(|e| e.is_some_and(|e| e.id == id))
            .or_else(|| self.entries.iter().position(Option::is_none))?;
        Some(self.entries[i].get_or_insert(Entry::awaited(id, priority, 0, 0)))
    }

    /// Adds a controller waited for at this tick.
    pub(super) fn await_peer(&mut self, id: u64, priority: u8, streak: u64, away: u64) {
        if let Some(e) = self.entry_mut(id, priority) {
            *e = Entry::awaited(id, priority, streak, away);
        }
    }

    /// Marks the entry of the applied controller, if any.
    pub(super) fn mark_applied(&mut self, applied: Option<u64>) {
        self.applied = applied;
        let applied = self
            .entries
            .iter_mut()
            .flatten()
            .find(|e| Some(e.id) == applied);
        if let Some(e) = applied {
            e.fate = Fate::Applied;
        }
    }

    /// The rule's name in the plant's answer table: [`Rule::name`], except that a tick without
    /// a valid answer is `held` (the last command) or `failsafe` (the watchdog's).
    pub fn rule_name(&self) -> &'static str {
        Self::rule_name_of(self.rule, self.failsafe)
    }

    /// [`Decision::rule_name`] of a tick decided by `rule`, with the failsafe or not.
    pub fn rule_name_of(rule: Rule, failsafe: bool) -> &'static str {
        match (rule, failsafe) {
            (Rule::None, false) => "held",
            (Rule::None, true) => "failsafe",
            (rule, _) => rule.name(),
        }
    }

    /// How late an answer the plant took at `receive_ns` was: after the deadline, or where
    /// the tick had none (lockstep), after the decision.
    pub fn late_by_ns(&self, receive_ns: u64) -> u64 {
        let limit = if self.deadline_ns == u64::MAX {
            self.decided_ns
        } else {
            self.deadline_ns
        };
        receive_ns.saturating_sub(limit)
    }

    /// Where the applied controller is not the highest-priority one that counted (answered or
    /// was waited for), that controller and why it was not applied; `None` when it was, or
    /// when no controller counted.
    pub fn bypass(&self) -> Option<(Entry, Why)> {
        let top = self
            .entries()
            .filter(|e| e.counts())
            .max_by_key(|e| e.priority)?;
        let why = match top.fate {
            Fate::Applied => return None,
            Fate::NotChosen => Why::Streak {
                n: top.streak,
                of: self.takeover_ticks,
            },
            Fate::Late => Why::Late {
                by_ns: self.late_by_ns(top.receive_ns),
            },
            Fate::Absent => Why::Absent { away: top.away },
            Fate::Refused(r) => Why::Refused(r),
            Fate::PriorityTaken { .. } | Fate::OtherTick => return None,
        };
        Some((*top, why))
    }
}
