//! Warm standby: which controller's command the plant applies when several answer.
//!
//! Every controller on a domain answers every state, each stamping its `priority` (distinct per
//! domain; a controller refuses to start with a priority already taken). Per tick the
//! [`Arbiter`] collects the answers to that tick and picks the one to apply:
//! - among the controllers that answered this tick, the highest priority among the *settled*
//!   ones: the *source*, and any that has answered [`Arbiter::takeover_ticks`] ticks in a row
//!   (a returning higher-priority controller first tracks the applied command for that long,
//!   then takes over);
//! - if none of those answered, the highest priority that did.
//!
//! The *source* is the controller applied last: the one applied at the previous tick, or, over
//! ticks without a valid answer (the plant holds its command, or applies the watchdog's
//! failsafe), the one applied before them, while it is present (within [`REJOIN_GRACE_TICKS`]
//! of its last answer) and its answers are not refused. A tick or two in which no controller
//! answered (a stall of the machine) thus hands nothing over: the controller flying before it
//! flies after it, whatever the streaks.
//!
//! A *refused* answer (one the plant may not apply: `crate::plant::core::check_command`) is
//! that controller's answer to the tick all the same ([`Arbiter::refuse`]): the plant does not
//! wait for another one from it, never applies it, and falls back at once on the rule above
//! among the valid answers; with none the tick is handled as one without an answer (the held
//! command, then the watchdog's failsafe). A refused answer ends the controller's streak: it
//! takes over again only after [`Arbiter::takeover_ticks`] valid answers in a row.
//!
//! A controller is *present* from its first answer until it misses one (realtime: no answer
//! published before the deadline) or is found dead (lockstep: iceoryx2's dead-node detection).
//! Its first answer must answer the current tick in time, or the tick just left:
//! - in lockstep ([`Arbiter::catch_up`]) one answer to the tick just left makes it present, so
//!   that a controller that joins while the plant waits catches up;
//! - in realtime it *proves itself* first: [`ADMIT_TICKS`] answers in a row to the tick just
//!   left, each published before that tick's deadline (a controller slower than the plant's
//!   decision, which the plant makes as soon as every present controller has answered: one on
//!   the plant's CPU below the active controller's priority answers during the plant's sleep,
//!   after the decision and before the deadline). Present, it is waited for from the tick its
//!   proof completes, and answers in time; one that misses before it has answered a tick in
//!   time is dropped at once (reported gone; the grace below is for controllers that have),
//!   and proves itself again: at most one tick waited for in vain per [`ADMIT_TICKS`].
//!
//! Never an older tick's answer, and never one published after its tick's deadline: a client
//! replaying stale commands is not waited for, so it cannot make the plant spend its ticks
//! waiting. A controller that caught up must answer the current tick
//! within [`CATCH_UP_PATIENCE_NS`] of its catch-up answer; one that does not is *behind* (it
//! answers only the tick just left): dropped ([`Arbiter::drop_behind`]), and its answers to the
//! tick just left no longer make it present (it joins again by an answer to the current
//! tick). So a client one tick behind costs the plant that one wait, not one per tick. The
//! plant waits, each tick, for every present controller (or the deadline), so the choice
//! does not depend on which answer happened to arrive first. A controller that answers again
//! within [`REJOIN_GRACE_TICKS`] had a hiccup (a late answer on a loaded machine): it stays
//! waited for meanwhile and keeps its streak, and nothing is reported. One that stays away
//! longer is reported as gone, and when it comes back it is *returning*: a new streak.
//!
//! Each tick's choice is recorded ([`Decision`], in `decision`), naming its rule ([`Rule`]):
//! - `kept`: the source answered validly;
//! - `settled`: another settled controller took over (the highest priority among the settled
//!   valid answers: the previous source did not answer validly, or a higher-priority
//!   controller completed its streak of [`Arbiter::takeover_ticks`]);
//! - `grace`: as `settled`, by a controller back within [`REJOIN_GRACE_TICKS`] of its last
//!   answer, whose streak was kept over the hiccup;
//! - `only`: no settled controller answered validly, and one controller did;
//! - `highest`: no settled controller answered validly, and several did: the highest priority;
//! - `none`: no valid answer: the held command, then the watchdog's failsafe.
//!
//! The record also says, for every controller waited for or heard from, what became of its
//! answer ([`Fate`]) with the plant's stamps, and where the applied controller is not the
//! highest-priority one, why that one was not applied ([`Why`], [`Decision::bypass`]). A
//! tick's record is finished one tick later ([`Arbiter::finished`]): an answer to it that
//! comes during the next tick marks its controller late there.
//!
//! Pure bookkeeping, no I/O, no allocation: the 1 kHz tick calls it.

mod decision;
mod peer;

pub use decision::{Decision, Entry, Fate, Rule, Why};
use peer::Answer;
pub use peer::Peer;

use crate::messages::CommandV1;
use crate::plant::core::CommandRefusal;

/// Most controllers the plant tells apart at once: the command service's publisher limit.
pub use crate::messages::MAX_CONTROLLERS;

/// The default [`Arbiter::takeover_ticks`]: 100 ticks (0.1 s).
pub const DEFAULT_TAKEOVER_TICKS: u64 = 100;

/// A controller that answers again within this many ticks of its last answer was late, not
/// gone.
pub const REJOIN_GRACE_TICKS: u64 = 10;

/// Answers in a row to the tick just left, each published before that tick's deadline, that
/// make a realtime newcomer present (see the module doc): 10 ticks (10 ms).
pub const ADMIT_TICKS: u64 = 10;

/// How long after its catch-up answer (to the tick just left) a controller may take to answer
/// the current tick before it is found behind ([`Arbiter::drop_behind`]), ns. A controller that
/// caught up has the current state already: its answer takes one computation.
pub const CATCH_UP_PATIENCE_NS: u64 = 100_000_000;

/// What became of one command offered to the [`Arbiter`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Offer {
    /// Kept as its controller's answer to the current tick.
    Kept,
    /// Kept, and the controller is new (or present again).
    Joined { id: u64, priority: u8 },
    /// For another tick (late, or not the state the plant published): ignored.
    OtherTick,
    /// Published after the tick's deadline: ignored.
    Late,
    /// A second answer of the same controller to the same tick: ignored.
    Duplicate,
    /// Another present controller has the same priority: ignored.
    PriorityTaken { id: u64, priority: u8, holder: u64 },
    /// More controllers than [`MAX_CONTROLLERS`]: ignored.
    Full,
}

/// The plant's view of the controllers on its domain.
#[derive(Clone, Debug)]
pub struct Arbiter {
    peers: [Option<Peer>; MAX_CONTROLLERS],
    tick: u64,
    /// The source (see the module doc): the controller applied last, if any.
    source: Option<u64>,
    /// Ticks in a row a controller answers before it may take over from another one.
    pub takeover_ticks: u64,
    /// Whether an answer to the tick just left makes a controller present (lockstep: a
    /// controller that joins answers the state it found, one tick behind). Default true; the
    /// realtime plant sets it false.
    pub catch_up: bool,
    /// The record of the current tick, being made.
    decision: Decision,
    /// The record of the tick just left: decided, but a late answer may still mark it.
    decided: Option<Decision>,
    /// The record finished at the last [`Arbiter::end`], until taken.
    finished: Option<Decision>,
}

impl Default for Arbiter {
    fn default() -> Self {
        Self::new(DEFAULT_TAKEOVER_TICKS)
    }
}

impl Arbiter {
    pub fn new(takeover_ticks: u64) -> Self {
        Self {
            peers: [None; MAX_CONTROLLERS],
            tick: 0,
            source: None,
            takeover_ticks,
            catch_up: true,
            decision: Decision::new(0, takeover_ticks),
            decided: None,
            finished: None,
        }
    }

    /// The same arbiter with [`Arbiter::catch_up`] set.
    pub fn with_catch_up(self, catch_up: bool) -> Self {
        Self { catch_up, ..self }
    }

    /// Starts collecting the answers to `tick`.
    #[inline]
    pub fn begin(&mut self, tick: u64) {
        self.tick = tick;
        self.decision = Decision::new(tick, self.takeover_ticks);
        for p in self.peers.iter_mut().flatten() {
            p.answer = Answer::Awaited;
            if p.present {
                let away = tick.saturating_sub(p.last_answer);
                self.decision.await_peer(p.id, p.priority, p.streak, away);
            }
        }
    }

    /// The current tick's deadline (monotonic ns; `u64::MAX`: none) and when the plant
    /// decides it, for its record (before [`Arbiter::end`]).
    #[inline]
    pub fn set_times(&mut self, deadline_ns: u64, decided_ns: u64) {
        (self.decision.deadline_ns, self.decision.decided_ns) = (deadline_ns, decided_ns);
    }

    /// The record of the tick before the last one ended, once: finished at the last
    /// [`Arbiter::end`] (see the module doc).
    #[inline]
    pub fn finished(&mut self) -> Option<Decision> {
        self.finished.take()
    }

    /// The record of the last tick ended (complete at the end of the run, when no later
    /// answer can mark it).
    pub fn decided(&self) -> Option<&Decision> {
        self.decided.as_ref()
    }

    /// The rule by which `applied` was chosen at the current tick (see the module doc).
    fn rule(&self, applied: Option<u64>) -> Rule {
        let Some(id) = applied else {
            return Rule::None;
        };
        if self.source == Some(id) {
            return Rule::Kept;
        }
        if self
            .peer(id)
            .is_some_and(|p| p.streak >= self.takeover_ticks)
        {
            let away = self.decision.entry(id).map_or(0, |e| e.away);
            return if away > 1 { Rule::Grace } else { Rule::Settled };
        }
        let valid = self
            .peers
            .iter()
            .flatten()
            .filter(|p| p.valid_answer().is_some());
        if valid.count() == 1 {
            Rule::Only
        } else {
            Rule::Highest
        }
    }

    /// Offers a received command: kept if it answers the current tick in time (`in_time`:
    /// published before the deadline) from a controller whose priority no other present one
    /// holds. `receive_ns` is when the plant took it.
    #[inline]
    pub fn offer(&mut self, c: &CommandV1, in_time: bool, receive_ns: u64) -> Offer {
        let answer = Answer::Valid(*c, receive_ns);
        self.answer(c, in_time, receive_ns, answer, Fate::NotChosen)
    }

    /// Offers a command the plant refused (see the module doc), `why`: kept as its
    /// controller's answer as [`Arbiter::offer`] would keep it, but never chosen.
    #[inline]
    pub fn refuse(
        &mut self,
        c: &CommandV1,
        why: CommandRefusal,
        in_time: bool,
        receive_ns: u64,
    ) -> Offer {
        let answer = Answer::Refused(why);
        self.answer(c, in_time, receive_ns, answer, Fate::Refused(why))
    }

    /// Takes `c` as [`Arbiter::take`] does, and records what became of it in the tick's
    /// record (`kept`: its fate if it was kept as its controller's answer).
    #[inline]
    fn answer(
        &mut self,
        c: &CommandV1,
        in_time: bool,
        receive_ns: u64,
        answer: Answer,
        kept: Fate,
    ) -> Offer {
        let before = self
            .peer(c.controller_id)
            .map(|p| (p.streak, p.last_answer));
        let offer = self.take(c, in_time, receive_ns, answer);
        let (streak, last) = before.unwrap_or((0, c.tick));
        let fate = match offer {
            Offer::Kept | Offer::Joined { .. } => kept,
            Offer::Late => Fate::Late,
            Offer::PriorityTaken { holder, .. } => Fate::PriorityTaken { holder },
            Offer::OtherTick => Fate::OtherTick,
            Offer::Duplicate | Offer::Full => {
                if let (Offer::Duplicate, Some(e)) =
                    (offer, self.decision.entry_mut(c.controller_id, c.priority))
                {
                    e.duplicates += 1;
                }
                return offer;
            }
        };
        let mut entry = Entry {
            id: c.controller_id,
            priority: c.priority,
            fate,
            answer_tick: Some(c.tick),
            publish_ns: c.publish_ns,
            receive_ns,
            streak: if matches!(offer, Offer::Joined { .. }) {
                0
            } else {
                streak
            },
            away: self.tick.saturating_sub(last),
            duplicates: 0,
        };
        if c.tick < self.tick && c.tick + 1 == self.tick {
            // An answer to the tick just left: its controller was late there.
            entry.fate = Fate::Late;
            let decided = self.decided.as_mut();
            if let Some(e) = decided.and_then(|d| d.entry_mut(c.controller_id, c.priority))
                && e.answer_tick.is_none()
            {
                *e = Entry {
                    streak: e.streak,
                    away: e.away,
                    ..entry
                };
            }
            if let Offer::Joined { id, priority } = offer {
                self.decision.await_peer(id, priority, 0, 1);
            }
            return offer;
        }
        let fresh = self.decision.entry(c.controller_id).is_none();
        if let Some(e) = self.decision.entry_mut(c.controller_id, c.priority) {
            // An answer kept, or the first word of a controller not waited for; a waited-for
            // controller's stray answers to other ticks leave it absent.
            let kept = matches!(offer, Offer::Kept | Offer::Joined { .. });
            if kept || ((fresh || fate == Fate::Late) && e.answer_tick.is_none()) {
                *e = entry;
            }
        }
        offer
    }

    fn peer(&self, id: u64) -> Option<&Peer> {
        self.peers.iter().flatten().find(|p| p.id == id)
    }

    #[inline]
    fn take(&mut self, c: &CommandV1, in_time: bool, receive_ns: u64, answer: Answer) -> Offer {
        if c.tick < self.tick {
            return self.late_answer(c, in_time, receive_ns);
        }
        if c.tick != self.tick {
            return Offer::OtherTick;
        }
        if !in_time {
            return Offer::Late;
        }
        if let Some(holder) = self.priority_holder(c) {
            return Offer::PriorityTaken {
                id: c.controller_id,
                priority: c.priority,
                holder,
            };
        }
        let Some(slot) = self.slot(c.controller_id) else {
            return Offer::Full;
        };
        let peer = slot.get_or_insert(Peer::first_heard(c));
        if peer.answered() {
            return Offer::Duplicate;
        }
        peer.answer = answer;
        peer.last_answer = c.tick;
        (peer.caught_up_ns, peer.behind, peer.admitted) = (None, false, false);
        if peer.answers_again(c.priority) {
            Offer::Joined {
                id: c.controller_id,
                priority: c.priority,
            }
        } else {
            Offer::Kept
        }
    }

    /// The present controller other than `c`'s that holds `c`'s priority, if any.
    fn priority_holder(&self, c: &CommandV1) -> Option<u64> {
        self.peers
            .iter()
            .flatten()
            .find(|p| p.present && p.id != c.controller_id && p.priority == c.priority)
            .map(|p| p.id)
    }

    /// An answer to a past tick: ignored, but an answer to the tick just left brings a
    /// controller not yet waited for closer to presence (see the module doc): with
    /// [`Arbiter::catch_up`] (lockstep) it makes it present at once (a new controller in
    /// lockstep answers the tick the plant has just left, and would otherwise never catch up);
    /// without (realtime), published before that tick's deadline (`in_time`), it counts
    /// towards [`ADMIT_TICKS`]. A controller found behind is not caught up again.
    fn late_answer(&mut self, c: &CommandV1, in_time: bool, receive_ns: u64) -> Offer {
        if c.tick + 1 != self.tick || self.priority_holder(c).is_some() {
            return Offer::OtherTick;
        }
        let catch_up = self.catch_up;
        if !catch_up && !in_time {
            // Published after its tick's deadline: no proof, and no slot for a stranger.
            if let Some(p) = self
                .peers
                .iter_mut()
                .flatten()
                .find(|p| p.id == c.controller_id)
            {
                p.proving = (0, c.tick);
            }
            return Offer::OtherTick;
        }
        let Some(slot) = self.slot(c.controller_id) else {
            return Offer::OtherTick;
        };
        let peer = slot.get_or_insert(Peer::first_heard(c));
        if peer.behind || peer.present {
            return Offer::OtherTick;
        }
        if !catch_up {
            let (n, last) = peer.proving;
            peer.proving = match (n > 0 && last == c.tick, n > 0 && last + 1 == c.tick) {
                // Another answer to the same tick: the proof neither grows nor restarts.
                (true, _) => (n, last),
                (_, true) => (n + 1, c.tick),
                _ => (1, c.tick),
            };
            if peer.proving.0 < ADMIT_TICKS {
                return Offer::OtherTick;
            }
            // Its last answer is this one: a miss at the next tick is one tick away.
            (peer.proving, peer.admitted, peer.last_answer) = ((0, 0), true, c.tick);
        }
        if peer.answers_again(c.priority) {
            if catch_up {
                peer.caught_up_ns = Some(receive_ns);
            }
            Offer::Joined {
                id: c.controller_id,
                priority: c.priority,
            }
        } else {
            Offer::OtherTick
        }
    }

    /// The slot of controller `id`: its own, else a free one, else one of a controller that is
    /// not present.
    fn slot(&mut self, id: u64) -> Option<&mut Option<Peer>> {
        let i = self
            .peers
            .iter()
            .position(|p| p.is_some_and(|p| p.id == id))
            .or_else(|| self.peers.iter().position(Option::is_none))
            .or_else(|| {
                self.peers
                    .iter()
                    .position(|p| p.is_some_and(|p| !p.present))
            })?;
        if self.peers[i].is_some_and(|p| p.id != id) {
            self.peers[i] = None;
        }
        Some(&mut self.peers[i])
    }

    /// Whether a present controller has not answered the current tick yet.
    #[inline]
    pub fn waiting(&self) -> bool {
        self.peers
            .iter()
            .flatten()
            .any(|p| p.present && !p.answered())
    }

    /// Whether any controller answered the current tick (a refused answer included).
    #[inline]
    pub fn any_answer(&self) -> bool {
        self.peers.iter().flatten().any(Peer::answered)
    }

    /// Whether any controller is present.
    #[inline]
    pub fn any_present(&self) -> bool {
        self.peers.iter().flatten().any(|p| p.present)
    }

    /// The present controllers that have not answered the current tick.
    pub fn missing(&self) -> impl Iterator<Item = &Peer> {
        self.peers
            .iter()
            .flatten()
            .filter(|p| p.present && !p.answered())
    }

    /// Drops each controller that caught up more than [`CATCH_UP_PATIENCE_NS`] before `now_ns`
    /// and has not answered the current tick: it is behind (see the module doc). `dropped` is
    /// called for each.
    pub fn drop_behind(&mut self, now_ns: u64, mut dropped: impl FnMut(u64)) {
        for p in self.peers.iter_mut().flatten() {
            let Some(since) = p.caught_up_ns else {
                continue;
            };
            if p.present && !p.answered() && now_ns.saturating_sub(since) > CATCH_UP_PATIENCE_NS {
                (p.present, p.reported_gone, p.behind) = (false, true, true);
                p.caught_up_ns = None;
                dropped(p.id);
            }
        }
    }

    /// The command to apply among the valid answers so far (see the module doc), with the time
    /// the plant took it.
    #[inline]
    pub fn choice(&self) -> Option<(CommandV1, u64)> {
        let valid = || {
            self.peers
                .iter()
                .flatten()
                .filter(|p| p.valid_answer().is_some())
        };
        let settled = valid()
            .filter(|p| Some(p.id) == self.source || p.streak >= self.takeover_ticks)
            .max_by_key(|p| p.priority);
        settled
            .or_else(|| valid().max_by_key(|p| p.priority))
            .and_then(Peer::valid_answer)
    }

    /// Ends the tick: `applied` is the controller whose command was applied, if any (none: the
    /// source stays the source while it is present and not refused). Controllers that
    /// answered validly extend their streak, those refused start again from none; present ones
    /// that did not answer stay waited for until [`REJOIN_GRACE_TICKS`] ticks have passed
    /// since their last answer (a hiccup: a faster standby must not lock a settled controller
    /// out), then are not; `gone` is called for each one absent that long (once).
    #[inline]
    pub fn end(&mut self, applied: Option<u64>, mut gone: impl FnMut(u64)) {
        self.decision.rule = self.rule(applied);
        self.decision.mark_applied(applied);
        self.finished = self.decided.replace(self.decision);
        let tick = self.tick;
        for p in self.peers.iter_mut().flatten() {
            match p.answer {
                Answer::Valid(..) => p.streak += 1,
                Answer::Refused(_) => p.streak = 0,
                Answer::Awaited => {}
            }
            if p.answered() {
                continue;
            }
            if p.admitted {
                // Present by its answers after the decision, it did not answer a tick in time
                // once waited for: dropped at once, to prove itself again.
                (p.present, p.reported_gone, p.admitted) = (false, true, false);
                p.proving = (0, 0);
                gone(p.id);
                continue;
            }
            // Within the grace it had a hiccup: still waited for (until the deadline), so that
            // its next answer in time counts even when another controller answers sooner.
            let away = tick.saturating_sub(p.last_answer);
            p.present &= away + 1 < REJOIN_GRACE_TICKS;
            if !p.reported_gone && away >= REJOIN_GRACE_TICKS {
                p.reported_gone = true;
                gone(p.id);
            }
        }
        let holds = |id: &u64| {
            self.peer(*id)
                .is_some_and(|p| p.present && !matches!(p.answer, Answer::Refused(_)))
        };
        self.source = applied.or(self.source.filter(holds));
    }

    /// Controller `id` is gone (found dead): not present, not waited for, and returning if
    /// it answers again.
    pub fn gone(&mut self, id: u64) {
        for p in self.peers.iter_mut().flatten() {
            if p.id == id {
                p.present = false;
                p.reported_gone = true;
            }
        }
    }

    /// The source (see the module doc): the controller applied last, if any.
    pub fn source(&self) -> Option<u64> {
        self.source
    }
}

#[cfg(test)]
mod tests;
