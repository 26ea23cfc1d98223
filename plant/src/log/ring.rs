//! The ring between the tick loop and the writer thread.
//!
//! Why a bounded SPSC ring at 1 kHz: the tick loop has a 1 ms budget and must neither allocate
//! (no page faults, no allocator lock) nor take a lock the writer might hold while it formats or
//! waits on the disk. A bounded ring allocated once up front, with one producer and one consumer,
//! needs only two atomics per item. The `rtrb` crate provides it with the "one producer, one
//! consumer" rule enforced by the types: [`LogSender`] and [`LogReceiver`] are `Send` but not
//! `Clone`, and pushing or popping takes `&mut self`, so safe code cannot race two producers.
//!
//! The ring is sized for the whole run's rows when its length is known, so rows cannot fill it;
//! if it ever fills, the tick loop waits for room rather than dropping a row, and counts the
//! wait. It waits in short sleeps ([`FULL_WAIT`]), not yields: at SCHED_FIFO a yield lets no
//! thread of lower priority run on its CPU, so a writer there (SCHED_IDLE) would never drain
//! the ring and the loop would spin until the kernel's RT throttling (a controller below it on
//! that CPU starved too: hundreds of failsafe ticks). The rate-limited notices
//! ([`is_rate_limited`]: refused events and commands, controllers coming and going, faults and
//! references taking effect) come as fast as clients send, so they are kept to half the ring
//! ([`LogSender::push`]): one that finds the ring more than half full is dropped and counted,
//! never waited for, so a flood of events (a client on another CPU sending them as fast as it
//! can while the writer gets no CPU time) cannot make the loop wait or take the rows' room.
//! The watchdog's notices are kept as rows are.

use super::notices::is_rate_limited;
use quad_engine::plant::arbiter::Decision;
use quad_engine::plant::core::{LogRow, Notice};
use rtrb::{Consumer, Producer, RingBuffer};
use std::sync::atomic::{Ordering, fence};
use std::time::Duration;

/// How long [`LogSender::push`] sleeps while the ring is full, before it looks again.
pub const FULL_WAIT: Duration = Duration::from_micros(50);

/// One item of the log. Rows and the arbiter's records (one each per tick) are by far the most
/// items, and the ring is preallocated: boxing them to shrink the enum would allocate on the
/// tick.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum LogItem {
    Row(LogRow),
    Notice(Notice),
    /// The arbiter's record of a tick: its rows of the answer table.
    Answers(Decision),
}

/// A log ring holding up to `capacity` items (at least 2; allocated here, once): the tick
/// loop's end and the writer thread's end.
pub fn channel(capacity: usize) -> (LogSender, LogReceiver) {
    let (tx, rx) = RingBuffer::new(capacity.max(2));
    let sender = LogSender {
        tx,
        stalls: 0,
        dropped_notices: 0,
    };
    (sender, LogReceiver { rx })
}

/// The producer end of the log ring (the tick loop). Dropping it, or [`LogSender::close`],
/// tells the writer that no more items will come.
pub struct LogSender {
    tx: Producer<LogItem>,
    stalls: u64,
    dropped_notices: u64,
}

impl LogSender {
    /// Pushes `item` if there is room: `false` if the ring is full (nothing was pushed; the
    /// caller still has its copy of the item).
    #[must_use]
    pub fn try_push(&mut self, item: LogItem) -> bool {
        self.tx.push(item).is_ok()
    }

    /// Pushes `item`, waiting ([`FULL_WAIT`] at a time) while the ring is full: never drops
    /// a row or an arbiter's record, and never allocates. Each wait is counted in
    /// [`LogSender::stalls`]. A rate-limited notice that finds the ring more than half full
    /// is dropped instead, and counted in [`LogSender::dropped_notices`] (see the module doc).
    pub fn push(&mut self, item: LogItem) {
        let droppable = matches!(item, LogItem::Notice(n) if is_rate_limited(&n));
        if droppable && self.tx.slots() * 2 < self.tx.buffer().capacity() {
            self.dropped_notices += 1;
            return;
        }
        while !self.try_push(item) {
            self.stalls += 1;
            std::thread::sleep(FULL_WAIT);
        }
    }

    /// Rate-limited notices dropped because the ring was more than half full (0: none was).
    pub fn dropped_notices(&self) -> u64 {
        self.dropped_notices
    }

    /// Times [`LogSender::push`] found the ring full and waited (0: it never did).
    pub fn stalls(&self) -> u64 {
        self.stalls
    }

    /// No more items will come (the same as dropping the sender).
    pub fn close(self) {
        drop(self);
    }
}

/// The consumer end of the log ring (the writer thread).
pub struct LogReceiver {
    rx: Consumer<LogItem>,
}

impl LogReceiver {
    /// The oldest item not yet taken, if any.
    pub fn pop(&mut self) -> Option<LogItem> {
        self.rx.pop().ok()
    }

    /// Whether the sender is gone (closed or dropped). Once this returns `true`, every item the
    /// sender pushed is visible to [`LogReceiver::pop`].
    pub fn is_abandoned(&self) -> bool {
        if self.rx.is_abandoned() {
            // `is_abandoned` reads the shared reference count with a relaxed load; this fence
            // pairs with the release decrement of the dropped sender, so its pushes happen
            // before the pops that follow (rtrb's documented pattern, rtrb issue 114).
            fence(Ordering::Acquire);
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// An item that carries a sequence number: a refused event.
    pub fn refused(seq: u64) -> LogItem {
        LogItem::Notice(Notice::Refused {
            source: 1,
            seq,
            why: quad_engine::plant::core::Refusal::TooManyPending,
        })
    }

    fn seq_of(item: Option<LogItem>) -> Option<u64> {
        match item {
            Some(LogItem::Notice(Notice::Refused { seq, .. })) => Some(seq),
            Some(other) => panic!("unexpected item {other:?}"),
            None => None,
        }
    }

    #[test]
    fn ring_keeps_order_and_refuses_when_full() {
        let (mut tx, mut rx) = channel(3);
        for i in 0..3 {
            assert!(tx.try_push(refused(i)));
        }
        assert!(!tx.try_push(refused(9)), "a full ring took a fourth item");
        assert_eq!(seq_of(rx.pop()), Some(0));
        assert!(tx.try_push(refused(3)));
        assert_eq!(
            (
                seq_of(rx.pop()),
                seq_of(rx.pop()),
                seq_of(rx.pop()),
                seq_of(rx.pop())
            ),
            (Some(1), Some(2), Some(3), None)
        );
        assert_eq!(tx.stalls(), 0);
        assert!(!rx.is_abandoned());
        tx.close();
        assert!(rx.is_abandoned());
    }

    #[test]
    fn notices_take_half_the_ring_at_most_and_rows_wait_for_room() {
        let (mut tx, mut rx) = channel(8);
        for i in 0..10 {
            tx.push(refused(i));
        }
        // Notices fill the ring to one past half; the other five are dropped, not waited for.
        assert_eq!((tx.dropped_notices(), tx.stalls()), (5, 0));
        assert_eq!(seq_of(rx.pop()), Some(0));
        tx.push(refused(10));
        assert_eq!(tx.dropped_notices(), 5, "half full again: kept");
        tx.push(refused(11));
        assert_eq!(tx.dropped_notices(), 6, "more than half full: dropped");
        let watchdog = LogItem::Notice(Notice::Failsafe {
            tick: 3,
            command_tick: None,
            action: quad_engine::plant::core::FailsafeAction::Hover,
        });
        tx.push(watchdog);
        assert_eq!(tx.dropped_notices(), 6, "the watchdog's notice is kept");
        let row = LogItem::Row(LogRow::example());
        for _ in 0..2 {
            tx.push(row);
        }
        assert!(!tx.try_push(row), "rows take the rest of the ring");
        tx.push(refused(12));
        assert_eq!((tx.dropped_notices(), tx.stalls()), (7, 0));
    }

    #[test]
    fn ring_across_threads_loses_no_row_and_counts_stalls() {
        let n = 10_000u64;
        // Far smaller than what is pushed, so the producer must wait for the consumer.
        let (mut tx, mut rx) = channel(16);
        let t = std::thread::spawn(move || {
            let mut next = 0u64;
            loop {
                let closed = rx.is_abandoned();
                while let Some(item) = rx.pop() {
                    let LogItem::Row(r) = item else {
                        panic!("unexpected item {item:?}")
                    };
                    assert_eq!(r.tick, next, "out of order");
                    next += 1;
                }
                if closed {
                    return next;
                }
                std::thread::yield_now();
            }
        });
        for tick in 0..n {
            tx.push(LogItem::Row(LogRow {
                tick,
                ..LogRow::example()
            }));
        }
        let stalls = tx.stalls();
        drop(tx);
        assert_eq!(t.join().unwrap(), n);
        assert!(stalls > 0, "10000 items through 16 slots never waited");
    }
}
