//! The arbiter's rules, one test per rule of its module doc, and the record of each tick
//! (`decisions`).

use super::*;

/// The reason the tests give a refused command.
const NAN: CommandRefusal = CommandRefusal::NonFinite;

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

#[test]
fn a_refused_answer_is_not_waited_for_again_and_the_next_valid_one_applies() {
    let mut a = Arbiter::new(0);
    tick(&mut a, 0, &[(1, 200), (2, 100)]);
    a.begin(1);
    assert_eq!(a.refuse(&command(1, 1, 200), NAN, true, 0), Offer::Kept);
    assert!(a.waiting(), "the standby has not answered yet");
    a.offer(&command(1, 2, 100), true, 0);
    assert!(
        !a.waiting(),
        "the refused controller is not waited for again"
    );
    assert_eq!(a.choice().unwrap().0.controller_id, 2);
    // Its corrected second answer to the same tick is a duplicate: the tick is answered.
    assert_eq!(a.offer(&command(1, 1, 200), true, 0), Offer::Duplicate);
    assert_eq!(a.choice().unwrap().0.controller_id, 2);
}

#[test]
fn with_only_refused_answers_there_is_no_choice_and_no_wait() {
    let mut a = Arbiter::new(0);
    tick(&mut a, 0, &[(7, 5)]);
    a.begin(1);
    assert!(a.waiting() && !a.any_answer());
    a.refuse(&command(1, 7, 5), NAN, true, 0);
    assert!(!a.waiting() && a.any_answer());
    assert_eq!(a.choice(), None);
    a.end(None, |id| panic!("{id} reported gone"));
    // It stays present and is applied at its next valid answer.
    assert!(a.any_present());
    assert_eq!(tick(&mut a, 2, &[(7, 5)]), Some(7));
}

#[test]
fn a_refused_answer_ends_the_streak_and_the_standby_keeps_control() {
    let mut a = Arbiter::new(3);
    for k in 0..5 {
        assert_eq!(tick(&mut a, k, &[(1, 200), (2, 100)]), Some(1));
    }
    a.begin(5);
    a.refuse(&command(5, 1, 200), NAN, true, 0);
    a.offer(&command(5, 2, 100), true, 0);
    let applied = a.choice().map(|(c, _)| c.controller_id);
    assert_eq!(applied, Some(2));
    a.end(applied, |_| {});
    // The primary answers validly again: the standby stays applied until the primary has
    // answered takeover_ticks (3) ticks in a row, then the primary takes over.
    let after: Vec<Option<u64>> = (6..11)
        .map(|k| tick(&mut a, k, &[(1, 200), (2, 100)]))
        .collect();
    assert_eq!(after, [2, 2, 2, 1, 1].map(Some));
}

/// A higher-priority newcomer (3) applied by `only` while its streak is short; `(2, 100)` is
/// the controller it took over from, settled (22 answers in a row, `takeover_ticks` 20).
fn newcomer_applied_alone(a: &mut Arbiter) {
    for k in 0..20 {
        tick(a, k, &[(2, 100)]);
    }
    for k in 20..22 {
        tick(a, k, &[(2, 100), (3, 200)]);
    }
    // 2 misses tick 22: 3 is the only answer, and the source from there on.
    assert_eq!(tick(a, 22, &[(3, 200)]), Some(3));
    assert_eq!(a.source(), Some(3));
}

#[test]
fn a_stall_without_any_answer_hands_nothing_over() {
    let mut a = Arbiter::new(20);
    newcomer_applied_alone(&mut a);
    // Ticks 23 and 24: no controller answers (the machine stalled); the plant holds 3's
    // command, and 3 stays the source although its streak (3) is short of 20.
    for k in 23..25 {
        assert_eq!(tick(&mut a, k, &[]), None);
        assert_eq!(a.source(), Some(3), "tick {k}");
    }
    // Both back: 3 is kept, not the settled 2 by its grace.
    let d = {
        tick(&mut a, 25, &[(2, 100), (3, 200)]);
        *a.decided().unwrap()
    };
    assert_eq!((d.rule, d.applied), (Rule::Kept, Some(3)));
}

#[test]
fn a_source_refused_or_away_past_the_grace_is_no_longer_the_source() {
    let mut a = Arbiter::new(20);
    newcomer_applied_alone(&mut a);
    // 3's answer to tick 23 is refused and 2 is silent: held, and 3 is no longer the source.
    a.begin(23);
    a.refuse(&command(23, 3, 200), NAN, true, 0);
    a.end(None, |_| {});
    assert_eq!(a.source(), None);
    assert_eq!(tick(&mut a, 24, &[(2, 100), (3, 200)]), Some(2));

    let mut a = Arbiter::new(20);
    newcomer_applied_alone(&mut a);
    // No answer for the rejoin grace: 3 is gone, and so is its claim to the source.
    for k in 23..23 + REJOIN_GRACE_TICKS {
        tick(&mut a, k, &[]);
    }
    assert_eq!(a.source(), None);
}

#[test]
fn a_late_refused_answer_is_late() {
    let mut a = Arbiter::new(0).with_catch_up(false);
    a.begin(3);
    assert_eq!(a.refuse(&command(3, 1, 10), NAN, false, 0), Offer::Late);
    assert!(!a.any_answer());
}

/// A controller that answers `k - 1` at tick `k`: caught up, then found behind.
#[test]
fn a_controller_one_tick_behind_is_dropped_once_after_the_patience() {
    let mut a = Arbiter::new(0);
    tick(&mut a, 0, &[(2, 100)]);
    a.begin(1);
    a.offer(&command(1, 2, 100), true, 0);
    let t0 = 1_000;
    let joined = Offer::Joined {
        id: 9,
        priority: 50,
    };
    assert_eq!(a.offer(&command(0, 9, 50), true, t0), joined);
    assert!(a.waiting(), "a controller that caught up is waited for");
    let mut dropped = Vec::new();
    a.drop_behind(t0 + CATCH_UP_PATIENCE_NS, |id| dropped.push(id));
    assert!(dropped.is_empty() && a.waiting(), "within the patience");
    a.drop_behind(t0 + CATCH_UP_PATIENCE_NS + 1, |id| dropped.push(id));
    assert_eq!(dropped, [9]);
    assert!(!a.waiting());
    a.end(Some(2), |_| {});
    // From now on its answers to the tick just left are not waited for.
    for k in 2..50 {
        a.begin(k);
        a.offer(&command(k, 2, 100), true, 0);
        assert_eq!(a.offer(&command(k - 1, 9, 50), true, t0), Offer::OtherTick);
        assert!(!a.waiting(), "tick {k}");
        a.drop_behind(u64::MAX, |id| panic!("{id} dropped again at tick {k}"));
        a.end(Some(2), |_| {});
    }
    // An answer to the current tick makes it present again, and it may catch up again.
    a.begin(50);
    assert_eq!(a.offer(&command(50, 9, 50), true, 0), joined);
    a.end(Some(2), |_| {});
    assert!(a.any_present());
}

#[test]
fn a_controller_that_catches_up_and_answers_in_time_is_not_behind() {
    let mut a = Arbiter::new(0);
    tick(&mut a, 0, &[(2, 100)]);
    a.begin(1);
    a.offer(&command(1, 2, 100), true, 0);
    a.offer(&command(0, 9, 50), true, 0);
    assert_eq!(a.offer(&command(1, 9, 50), true, 10), Offer::Kept);
    a.drop_behind(u64::MAX, |id| panic!("{id} dropped after answering"));
    a.end(Some(2), |_| {});
    // Later ticks: its answer is waited for however long the patience (only the standby
    // patience of the plant drops it).
    a.begin(2);
    a.offer(&command(2, 2, 100), true, 0);
    a.drop_behind(u64::MAX, |id| panic!("{id} dropped while not catching up"));
    assert!(a.waiting());
}

/// Realtime: at tick `k` the standby (1, priority 100) answers `k`, and the newcomer (9, 200)
/// its answer to `k - 1`, published before that tick's deadline (`in_time`), after the plant
/// decided it; returns the offer of the newcomer's answer and the applied id.
fn tick_with_newcomer_after_the_decision(
    a: &mut Arbiter,
    k: u64,
    in_time: bool,
) -> (Offer, Option<u64>) {
    a.begin(k);
    a.offer(&command(k, 1, 100), true, 0);
    let offer = a.offer(&command(k - 1, 9, 200), in_time, 0);
    let applied = a.choice().map(|(c, _)| c.controller_id);
    a.end(applied, |_| {});
    (offer, applied)
}

#[test]
fn a_realtime_newcomer_slower_than_the_decision_proves_itself_then_takes_over_and_hands_back() {
    let mut a = Arbiter::new(5).with_catch_up(false);
    tick(&mut a, 0, &[(1, 100)]);
    let joined = Offer::Joined {
        id: 9,
        priority: 200,
    };
    for k in 1..ADMIT_TICKS {
        let (offer, applied) = tick_with_newcomer_after_the_decision(&mut a, k, true);
        assert_eq!((offer, applied), (Offer::OtherTick, Some(1)), "tick {k}");
        assert!(!a.waiting());
    }
    // Its ADMIT_TICKS-th answer in a row makes it present: waited for at once.
    a.begin(ADMIT_TICKS);
    a.offer(&command(ADMIT_TICKS, 1, 100), true, 0);
    assert_eq!(a.offer(&command(ADMIT_TICKS - 1, 9, 200), true, 0), joined);
    assert!(
        a.waiting(),
        "the newcomer is waited for at the tick it joined"
    );
    assert_eq!(a.offer(&command(ADMIT_TICKS, 9, 200), true, 0), Offer::Kept);
    assert_eq!(a.choice().unwrap().0.controller_id, 1, "no streak yet");
    a.end(Some(1), |id| panic!("{id} gone"));
    // Waited for, it answers in time; after its streak (5) it takes over, and when it stops
    // the standby applies at once.
    let mut applied = Vec::new();
    for k in ADMIT_TICKS + 1..ADMIT_TICKS + 8 {
        applied.push(tick(&mut a, k, &[(1, 100), (9, 200)]).unwrap());
    }
    assert_eq!(applied, [1, 1, 1, 1, 9, 9, 9]);
    assert_eq!(tick(&mut a, ADMIT_TICKS + 8, &[(1, 100)]), Some(1));
}

#[test]
fn a_realtime_newcomer_is_not_admitted_by_answers_after_their_deadline_or_stale_ones() {
    let mut a = Arbiter::new(5).with_catch_up(false);
    tick(&mut a, 0, &[(1, 100)]);
    for k in 1..10 * ADMIT_TICKS {
        a.begin(k);
        a.offer(&command(k, 1, 100), true, 0);
        // Every other answer to the tick just left was published after its deadline: the
        // proof starts again each time; and a flood of one stale tick's commands.
        let late = a.offer(&command(k - 1, 9, 200), k % 2 == 0, 0);
        for _ in 0..5 {
            assert_eq!(a.offer(&command(0, 7, 150), true, 0), Offer::OtherTick);
        }
        assert_eq!(late, Offer::OtherTick, "tick {k}");
        assert!(!a.waiting(), "tick {k}");
        a.end(Some(1), |_| {});
    }
}

#[test]
fn a_realtime_newcomer_s_proof_is_of_ticks_in_a_row() {
    let mut a = Arbiter::new(5).with_catch_up(false);
    tick(&mut a, 0, &[(1, 100)]);
    // In time, but to every other tick only: never ten in a row.
    for k in 1..10 * ADMIT_TICKS {
        a.begin(k);
        a.offer(&command(k, 1, 100), true, 0);
        if k % 2 == 0 {
            assert_eq!(a.offer(&command(k - 1, 9, 200), true, 0), Offer::OtherTick);
        }
        assert!(!a.waiting(), "tick {k}");
        a.end(Some(1), |_| {});
    }
    // Many copies of one answer to the tick just left count once.
    let k = 10 * ADMIT_TICKS;
    a.begin(k);
    a.offer(&command(k, 1, 100), true, 0);
    for _ in 0..2 * ADMIT_TICKS {
        assert_eq!(a.offer(&command(k - 1, 9, 200), true, 0), Offer::OtherTick);
    }
    assert!(!a.waiting());
    a.end(Some(1), |_| {});
    // A proof goes on over a repeated answer: ADMIT_TICKS - 1 more ticks make it present.
    let joined = (k + 1..k + ADMIT_TICKS)
        .map(|t| tick_with_newcomer_after_the_decision(&mut a, t, true).0)
        .position(|o| matches!(o, Offer::Joined { .. }));
    assert_eq!(joined, Some(ADMIT_TICKS as usize - 2));
}

#[test]
fn a_realtime_newcomer_that_has_answered_in_time_keeps_the_grace() {
    let mut a = Arbiter::new(5).with_catch_up(false);
    tick(&mut a, 0, &[(1, 100)]);
    for k in 1..ADMIT_TICKS {
        tick_with_newcomer_after_the_decision(&mut a, k, true);
    }
    // It joins at tick k by its answer to the tick before, and answers k in time too.
    let k = ADMIT_TICKS;
    a.begin(k);
    a.offer(&command(k, 1, 100), true, 0);
    assert!(matches!(
        a.offer(&command(k - 1, 9, 200), true, 0),
        Offer::Joined { .. }
    ));
    assert!(a.waiting(), "present after its proof");
    assert_eq!(a.offer(&command(k, 9, 200), true, 0), Offer::Kept);
    a.end(Some(1), |id| panic!("{id} gone"));
    // Now a miss is a hiccup: still waited for, nothing reported.
    for t in k + 1..k + 3 {
        a.begin(t);
        a.offer(&command(t, 1, 100), true, 0);
        assert!(a.waiting(), "tick {t}: within the grace");
        a.end(Some(1), |id| panic!("{id} gone at tick {t}"));
    }
}

#[test]
fn a_realtime_newcomer_that_misses_once_present_is_dropped_at_once_and_proves_itself_again() {
    let mut a = Arbiter::new(5).with_catch_up(false);
    tick(&mut a, 0, &[(1, 100)]);
    for k in 1..ADMIT_TICKS {
        tick_with_newcomer_after_the_decision(&mut a, k, true);
    }
    // It joins at tick k and is waited for, but does not answer k in time: dropped at the
    // tick's end.
    let k = ADMIT_TICKS;
    let mut gone = Vec::new();
    a.begin(k);
    a.offer(&command(k, 1, 100), true, 0);
    assert!(matches!(
        a.offer(&command(k - 1, 9, 200), true, 0),
        Offer::Joined { .. }
    ));
    assert!(a.waiting());
    a.end(Some(1), |id| gone.push(id));
    assert_eq!(gone, [9]);
    a.begin(k + 1);
    a.offer(&command(k + 1, 1, 100), true, 0);
    assert!(!a.waiting(), "not waited for after the drop");
    a.end(Some(1), |_| {});
    // It proves itself again from scratch.
    let joined = (k + 2..k + 2 + ADMIT_TICKS)
        .map(|t| tick_with_newcomer_after_the_decision(&mut a, t, true).0)
        .position(|o| matches!(o, Offer::Joined { .. }));
    assert_eq!(joined, Some(ADMIT_TICKS as usize - 1));
}

mod decisions;
