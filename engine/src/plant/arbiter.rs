//! Warm standby: which controller's command the plant applies when several answer.
//!
//! Every controller on a domain answers every state, each stamping its `priority` (distinct per
//! domain; a controller refuses to start with a priority already taken). Per tick the
//! [`Arbiter`] collects the answers to that tick and picks the one to apply:
//! - among the controllers that answered this tick, the highest priority among the *settled*
//!   ones: the controller applied at the previous tick, and any that has answered
//!   [`Arbiter::takeover_ticks`] ticks in a row (a returning higher-priority controller first
//!   tracks the applied command for that long, then takes over);
//! - if none of those answered, the highest priority that did.
//!
//! A controller is *present* from its first answer until it misses one (realtime: no answer
//! published before the deadline) or is found dead (lockstep: iceoryx2's dead-node detection).
//! Its first answer must answer the current tick in time; only in lockstep
//! ([`Arbiter::catch_up`]) does an answer to the tick just left count too, so that a controller
//! that joins while the plant waits catches up. Never an older tick's answer, and never a late
//! one in realtime: a client replaying stale commands is not waited for, so it cannot make
//! the plant spend its ticks waiting;
//! the plant waits, each tick, for every present controller (or the deadline), so the choice
//! does not depend on which answer happened to arrive first. A controller that answers again
//! within [`REJOIN_GRACE_TICKS`] had a hiccup (a late answer on a loaded machine): it stays
//! waited for meanwhile and keeps its streak, and nothing is reported. One that stays away longer is reported as gone, and when it
//! comes back it is *returning*: a new streak. Pure bookkeeping, no I/O, no allocation: the
//! 1 kHz tick calls it.

use crate::messages::CommandV1;

/// Most controllers the plant tells apart at once: the command service's publisher limit.
pub use crate::messages::MAX_CONTROLLERS;

/// The default [`Arbiter::takeover_ticks`]: 100 ticks (0.1 s).
pub const DEFAULT_TAKEOVER_TICKS: u64 = 100;

/// A controller that answers again within this many ticks of its last answer was late, not
/// gone.
pub const REJOIN_GRACE_TICKS: u64 = 10;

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
    reported_gone: bool,
    /// Its answer to the current tick, and when the plant took it (monotonic ns).
    answer: Option<(CommandV1, u64)>,
}

impl Peer {
    /// A controller heard from for the first time, by its command `c`: not yet waited for.
    fn first_heard(c: &CommandV1) -> Self {
        Self {
            id: c.controller_id,
            priority: c.priority,
            present: false,
            streak: 0,
            last_answer: c.tick,
            reported_gone: true,
            answer: None,
        }
    }

    /// It answers (again): waited for from now on. True if it comes back after it was reported
    /// gone (or is new): then it starts a new streak.
    fn answers_again(&mut self, priority: u8) -> bool {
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
    /// The controller whose command was applied at the previous tick, if any.
    applied: Option<u64>,
    /// Ticks in a row a controller answers before it may take over from another one.
    pub takeover_ticks: u64,
    /// Whether an answer to the tick just left makes a controller present (lockstep: a
    /// controller that joins answers the state it found, one tick behind). Default true; the
    /// realtime plant sets it false.
    pub catch_up: bool,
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
            applied: None,
            takeover_ticks,
            catch_up: true,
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
        for p in self.peers.iter_mut().flatten() {
            p.answer = None;
        }
    }

    /// Offers a received command: kept if it answers the current tick in time (`in_time`:
    /// published before the deadline) from a controller whose priority no other present one
    /// holds. `receive_ns` is when the plant took it.
    #[inline]
    pub fn offer(&mut self, c: &CommandV1, in_time: bool, receive_ns: u64) -> Offer {
        if c.tick < self.tick {
            return self.late_answer(c);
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
        if peer.answer.is_some() {
            return Offer::Duplicate;
        }
        peer.answer = Some((*c, receive_ns));
        peer.last_answer = c.tick;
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

    /// An answer to a past tick: ignored, but with [`Arbiter::catch_up`] an answer to the tick
    /// just left makes a controller not yet waited for present (a new controller in lockstep
    /// answers the tick the plant has just left, and would otherwise never catch up).
    fn late_answer(&mut self, c: &CommandV1) -> Offer {
        if !self.catch_up || c.tick + 1 != self.tick || self.priority_holder(c).is_some() {
            return Offer::OtherTick;
        }
        let Some(slot) = self.slot(c.controller_id) else {
            return Offer::OtherTick;
        };
        let peer = slot.get_or_insert(Peer::first_heard(c));
        if !peer.present && peer.answers_again(c.priority) {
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
            .any(|p| p.present && p.answer.is_none())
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
            .filter(|p| p.present && p.answer.is_none())
    }

    /// The command to apply among the answers so far (see the module doc), with the time the
    /// plant took it.
    #[inline]
    pub fn choice(&self) -> Option<(CommandV1, u64)> {
        let answered = || self.peers.iter().flatten().filter(|p| p.answer.is_some());
        let settled = answered()
            .filter(|p| Some(p.id) == self.applied || p.streak >= self.takeover_ticks)
            .max_by_key(|p| p.priority);
        settled
            .or_else(|| answered().max_by_key(|p| p.priority))
            .and_then(|p| p.answer)
    }

    /// Ends the tick: `applied` is the controller whose command was applied, if any.
    /// Controllers that answered extend their streak; present ones that did not stay waited
    /// for until [`REJOIN_GRACE_TICKS`] ticks have passed since their last answer (a hiccup:
    /// a faster standby must not lock a settled controller out), then are not; `gone` is
    /// called for each one absent that long (once).
    #[inline]
    pub fn end(&mut self, applied: Option<u64>, mut gone: impl FnMut(u64)) {
        self.applied = applied;
        let tick = self.tick;
        for p in self.peers.iter_mut().flatten() {
            if p.answer.is_some() {
                p.streak += 1;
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

    /// The controller whose command was applied at the previous tick, if any.
    pub fn applied(&self) -> Option<u64> {
        self.applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(tick: u64, id: u64, priority: u8) -> CommandV1 {
        CommandV1::unstamped(tick, [id as f64; 4], id, 1, priority)
    }

    /// One tick in which `answers` = (id, priority) answer in time; returns the applied id.
    fn tick(a: &mut Arbiter, k: u64, answers: &[(u64, u8)]) -> Option<u64> {
        a.begin(k);
        for &(id, p) in answers {
            a.offer(&command(k, id, p), true, 0);
        }
        let applied = a.choice().map(|(c, _)| c.controller_id);
        a.end(applied, |_| {});
        applied
    }

    #[test]
    fn the_highest_priority_applies_and_a_standby_takes_over_at_once() {
        let mut a = Arbiter::new(5);
        assert_eq!(tick(&mut a, 0, &[(1, 200), (2, 100)]), Some(1));
        assert_eq!(tick(&mut a, 1, &[(1, 200), (2, 100)]), Some(1));
        // 1 dies during tick 2: the plant waits for it until the deadline, then applies 2.
        a.begin(2);
        a.offer(&command(2, 2, 100), true, 0);
        assert!(a.waiting());
        assert_eq!(a.missing().map(|p| p.id).collect::<Vec<_>>(), vec![1]);
        assert_eq!(a.choice().unwrap().0.controller_id, 2);
        a.end(Some(2), |id| panic!("{id} reported gone after one tick"));
        // 1 is waited for until the grace has passed since its last answer (tick 1), then not,
        // and reported gone then.
        let mut gone = Vec::new();
        for k in 3..3 + REJOIN_GRACE_TICKS {
            a.begin(k);
            a.offer(&command(k, 2, 100), true, 0);
            assert_eq!(a.waiting(), k - 1 < REJOIN_GRACE_TICKS, "tick {k}");
            assert_eq!(a.choice().unwrap().0.controller_id, 2);
            a.end(Some(2), |id| gone.push((k, id)));
        }
        assert_eq!(gone, vec![(1 + REJOIN_GRACE_TICKS, 1)]);
    }

    #[test]
    fn a_late_answer_is_a_hiccup_and_keeps_the_streak() {
        let mut a = Arbiter::new(3);
        for k in 0..5 {
            tick(&mut a, k, &[(1, 200), (2, 100)]);
        }
        // Tick 5: the primary is late; tick 6 it answers again and is applied at once, even
        // when the standby answers first: it is still waited for.
        assert_eq!(tick(&mut a, 5, &[(2, 100)]), Some(2));
        a.begin(6);
        a.offer(&command(6, 2, 100), true, 0);
        assert!(a.waiting(), "the primary is waited for after its hiccup");
        assert_eq!(a.offer(&command(6, 1, 200), true, 0), Offer::Kept);
        assert!(!a.waiting());
        assert_eq!(a.choice().unwrap().0.controller_id, 1);
    }

    #[test]
    fn a_returning_higher_priority_controller_takes_over_after_its_streak() {
        let mut a = Arbiter::new(3);
        assert_eq!(tick(&mut a, 0, &[(2, 100)]), Some(2));
        let applied: Vec<Option<u64>> = (1..7)
            .map(|k| tick(&mut a, k, &[(2, 100), (3, 200)]))
            .collect();
        assert_eq!(applied, [2, 2, 2, 3, 3, 3].map(Some));
    }

    #[test]
    fn alone_any_controller_applies_at_once() {
        let mut a = Arbiter::new(1000);
        assert_eq!(tick(&mut a, 0, &[(7, 5)]), Some(7));
        assert!(!a.waiting());
        assert_eq!(tick(&mut a, 1, &[]), None);
        // 7 is still waited for (its grace), but another answer is taken all the same.
        assert!(a.any_present());
        assert_eq!(tick(&mut a, 2, &[(8, 9)]), Some(8));
    }

    #[test]
    fn other_ticks_late_duplicates_and_taken_priorities_are_ignored() {
        let mut a = Arbiter::new(0);
        a.begin(4);
        assert_eq!(a.offer(&command(5, 1, 10), true, 0), Offer::OtherTick);
        // An answer to the tick just left: not used, but waited for from now on.
        let joined = Offer::Joined {
            id: 1,
            priority: 10,
        };
        assert_eq!(a.offer(&command(3, 1, 10), true, 0), joined);
        assert!(a.waiting());
        assert_eq!(a.offer(&command(3, 1, 10), true, 0), Offer::OtherTick);
        assert_eq!(a.offer(&command(4, 1, 10), false, 0), Offer::Late);
        assert_eq!(a.offer(&command(4, 1, 10), true, 0), Offer::Kept);
        assert!(!a.waiting());
        assert_eq!(a.offer(&command(4, 1, 10), true, 0), Offer::Duplicate);
        let taken = Offer::PriorityTaken {
            id: 2,
            priority: 10,
            holder: 1,
        };
        assert_eq!(a.offer(&command(4, 2, 10), true, 0), taken);
        assert_eq!(a.choice().unwrap().0.controller_id, 1);
    }

    #[test]
    fn a_dead_controller_is_not_waited_for() {
        let mut a = Arbiter::new(0);
        tick(&mut a, 0, &[(1, 2), (2, 1)]);
        a.begin(1);
        a.offer(&command(1, 2, 1), true, 0);
        assert!(a.waiting());
        a.gone(1);
        assert!(!a.waiting());
        assert_eq!(a.choice().unwrap().0.controller_id, 2);
    }
}
