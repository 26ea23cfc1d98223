//! The plant's per-tick log, kept off the 1 kHz path: the tick loop pushes fixed-size items into
//! a preallocated single-producer single-consumer ring ([`channel`]), and a writer thread
//! ([`spawn_writer`]) formats them as CSV.
//!
//! Why a bounded SPSC ring at 1 kHz: the tick loop has a 1 ms budget and must neither allocate
//! (no page faults, no allocator lock) nor take a lock the writer might hold while it formats or
//! waits on the disk. A bounded ring allocated once up front, with one producer and one consumer,
//! needs only two atomics per item. The `rtrb` crate provides it with the "one producer, one
//! consumer" rule enforced by the types: [`LogSender`] and [`LogReceiver`] are `Send` but not
//! `Clone`, and pushing or popping takes `&mut self`, so safe code cannot race two producers.
//!
//! The ring is sized for the whole run when its length is known, so it cannot fill; if it ever
//! does, the tick loop waits for room rather than dropping a row, and counts the wait.

use crate::core::{LogRow, Notice};
use quad_wire::ipc::NONE;
use quad_wire::{TickRecord, write_csv_columns};
use rtrb::{Consumer, Producer, RingBuffer};
use std::io::{self, Write};
use std::sync::atomic::{Ordering, fence};

/// One item of the log. Rows are by far the most items, and the ring is preallocated: boxing
/// the row to shrink the enum would allocate on the tick.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum LogItem {
    Row(LogRow),
    Notice(Notice),
}

/// A log ring holding up to `capacity` items (at least 2; allocated here, once): the tick
/// loop's end and the writer thread's end.
pub fn channel(capacity: usize) -> (LogSender, LogReceiver) {
    let (tx, rx) = RingBuffer::new(capacity.max(2));
    (LogSender { tx, stalls: 0 }, LogReceiver { rx })
}

/// The producer end of the log ring (the tick loop). Dropping it, or [`LogSender::close`],
/// tells the writer that no more items will come.
pub struct LogSender {
    tx: Producer<LogItem>,
    stalls: u64,
}

impl LogSender {
    /// Pushes `item` if there is room: `false` if the ring is full (nothing was pushed; the
    /// caller still has its copy of the item).
    #[must_use]
    pub fn try_push(&mut self, item: LogItem) -> bool {
        self.tx.push(item).is_ok()
    }

    /// Pushes `item`, waiting (yielding) while the ring is full: never drops an item and never
    /// allocates. Each wait is counted in [`LogSender::stalls`].
    pub fn push(&mut self, item: LogItem) {
        while !self.try_push(item) {
            self.stalls += 1;
            std::thread::yield_now();
        }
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

/// The CSV header: the `bench run` columns (`t`, 12 states, `U1..U4`, `delta1..delta4`,
/// `controller`, `X_ref..psi_ref`), then `source` (controller instance that answered, `none`
/// before the first command), `miss` (1: the command for this tick was late and the previous one
/// was held), `command_tick`, and monotonic timestamps in ns: `tick_start_ns`,
/// `state_publish_ns`, `tick_deadline_ns` (the tick's absolute deadline; 0 without a period),
/// then the answer to this tick's state (`state_receive_ns` by the
/// controller, `command_publish_ns`, `command_receive_ns` by the plant) and the controller's
/// `compute_ns`; after a miss these describe the late answer if it came within the next tick
/// (not applied), else 0; last `failsafe` (1: the watchdog's failsafe input was applied).
pub fn csv_header() -> String {
    let mut h = vec![TickRecord::csv_header()];
    for s in [
        "source",
        "miss",
        "command_tick",
        "tick_start_ns",
        "state_publish_ns",
        "tick_deadline_ns",
        "state_receive_ns",
        "command_publish_ns",
        "command_receive_ns",
        "compute_ns",
        "failsafe",
    ] {
        h.push(s.into());
    }
    h.join(",")
}

/// Writes one row in the same number format as `quad_wire::TickRecord::write_csv` (shortest
/// round-trip floats, so the file reads back to the same bits).
pub fn write_row(w: &mut impl Write, r: &LogRow) -> io::Result<()> {
    write_csv_columns(w, r.tick, &r.x, &r.u, &r.delta, r.algorithm, &r.reference)?;
    if r.controller_id == NONE {
        write!(w, ",none")?;
    } else {
        write!(w, ",{}", r.controller_id)?;
    }
    let ct = if r.command_tick == NONE {
        -1
    } else {
        r.command_tick as i64
    };
    writeln!(
        w,
        ",{},{},{},{},{},{},{},{},{},{}",
        u8::from(r.miss),
        ct,
        r.tick_start_ns,
        r.state_publish_ns,
        r.tick_deadline_ns,
        r.state_receive_ns,
        r.command_publish_ns,
        r.command_receive_ns,
        r.compute_ns,
        u8::from(r.failsafe)
    )
}

/// The human-readable line for a notice.
pub fn notice_line(n: &Notice) -> String {
    match *n {
        Notice::Fault {
            tick,
            rotor,
            delta,
            source,
            seq,
        } => format!(
            "plant: fault took effect at tick {tick} (t = {:.3} s): rotor {} delta {delta} (injector {source} event {seq})",
            tick as f64 / 1000.0,
            rotor + 1
        ),
        Notice::Reference {
            tick,
            r,
            source,
            seq,
        } => format!(
            "plant: reference took effect at tick {tick} (t = {:.3} s): X {} Y {} Z {} psi {} (injector {source} event {seq})",
            tick as f64 / 1000.0,
            r[0],
            r[1],
            r[2],
            r[3]
        ),
        Notice::Refused { source, seq, why } => {
            format!("plant: refused event {seq} from injector {source}: {why}")
        }
        _ => controller_notice_line(n),
    }
}

/// The line for a notice about commands and controllers (see [`notice_line`]).
fn controller_notice_line(n: &Notice) -> String {
    match *n {
        Notice::RejectedCommand {
            tick,
            controller,
            why,
        } => format!(
            "plant: refused the command of controller {controller} for tick {tick}: {why}; the last valid command is held"
        ),
        Notice::Failsafe {
            tick,
            command_tick,
            action,
        } => {
            let last = if command_tick == NONE {
                "no command has come".to_string()
            } else {
                format!("the last command answered tick {command_tick}")
            };
            format!(
                "plant: command watchdog fired at tick {tick} (t = {:.3} s): {last}; failsafe {} applied until a controller answers",
                tick as f64 / 1000.0,
                action.name()
            )
        }
        Notice::ControllerJoined {
            tick,
            controller,
            priority,
        } => format!(
            "plant: controller {controller} (priority {priority}) answering from tick {tick} (t = {:.3} s)",
            tick as f64 / 1000.0
        ),
        Notice::ControllerLeft {
            tick,
            controller,
            dead,
        } => format!(
            "plant: controller {controller} {} at tick {tick} (t = {:.3} s); not waited for until it answers again",
            if dead {
                "is dead (iceoryx2 dead-node detection)"
            } else {
                "stopped answering"
            },
            tick as f64 / 1000.0
        ),
        Notice::PriorityTaken {
            tick,
            controller,
            priority,
            holder,
        } => format!(
            "plant: ignoring controller {controller} from tick {tick}: priority {priority} is held by controller {holder}"
        ),
        Notice::SourceChanged { tick, from, to } => {
            let from = if from == NONE {
                "none".to_string()
            } else {
                from.to_string()
            };
            format!(
                "plant: applied command from controller {to} from tick {tick} (t = {:.3} s), was {from}",
                tick as f64 / 1000.0
            )
        }
        Notice::Resumed {
            tick,
            since,
            controller,
        } => format!(
            "plant: commands resumed at tick {tick} (t = {:.3} s) from controller {controller}, after {} ticks of failsafe",
            tick as f64 / 1000.0,
            tick - since
        ),
        // The event notices: [`notice_line`] describes them.
        other => format!("plant: {other:?}"),
    }
}

/// Most notices about controllers, their commands and the events (joins, departures, changes
/// of the applied source, refused commands, priority conflicts, faults and references taking
/// effect, refused events) printed per second of simulated time; the others of that second are
/// counted and summarised in one line when the next second's first one comes, or at the end.
/// A client that misbehaves every tick cannot flood the plant's output; every tick is in the
/// log anyway. The watchdog's notices are always printed.
pub const CONTROLLER_NOTICES_PER_SECOND: u32 = 20;

/// The kinds of notice [`CONTROLLER_NOTICES_PER_SECOND`] limits, as the summary names them.
const LIMITED: [&str; 8] = [
    "refused commands",
    "changes of the applied controller",
    "controllers answering",
    "controllers gone",
    "priority conflicts",
    "faults taking effect",
    "references taking effect",
    "refused events",
];

/// Which limited kind a notice is, and its tick (a refused event carries none: it counts in
/// the current second).
fn limited_kind(n: &Notice, second: u64) -> Option<(usize, u64)> {
    match *n {
        Notice::RejectedCommand { tick, .. } => Some((0, tick)),
        Notice::SourceChanged { tick, .. } => Some((1, tick)),
        Notice::ControllerJoined { tick, .. } => Some((2, tick)),
        Notice::ControllerLeft { tick, .. } => Some((3, tick)),
        Notice::PriorityTaken { tick, .. } => Some((4, tick)),
        Notice::Fault { tick, .. } => Some((5, tick)),
        Notice::Reference { tick, .. } => Some((6, tick)),
        Notice::Refused { .. } => Some((7, second * quad_wire::TICKS_PER_SECOND)),
        Notice::Failsafe { .. } | Notice::Resumed { .. } => None,
    }
}

/// The rate limit of [`CONTROLLER_NOTICES_PER_SECOND`], by simulated second (1000 ticks).
#[derive(Debug, Default)]
pub struct NoticeBudget {
    second: u64,
    printed: u32,
    held: [u64; LIMITED.len()],
}

impl NoticeBudget {
    /// Whether to print `n`, and before it the summary of a second that is over, if notices
    /// were held in it.
    pub fn admit(&mut self, n: &Notice) -> (Option<String>, bool) {
        let Some((kind, tick)) = limited_kind(n, self.second) else {
            return (None, true);
        };
        let second = tick / quad_wire::TICKS_PER_SECOND;
        let summary = if second != self.second {
            let s = self.summary();
            (self.second, self.printed) = (second, 0);
            s
        } else {
            None
        };
        if self.printed < CONTROLLER_NOTICES_PER_SECOND {
            self.printed += 1;
            (summary, true)
        } else {
            self.held[kind] += 1;
            (summary, false)
        }
    }

    /// The summary of the notices held in the current second (none if none), and a reset.
    pub fn summary(&mut self) -> Option<String> {
        let total: u64 = self.held.iter().sum();
        if total == 0 {
            return None;
        }
        let kinds: Vec<String> = LIMITED
            .iter()
            .zip(self.held)
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{n} {k}"))
            .collect();
        self.held = [0; LIMITED.len()];
        Some(format!(
            "plant: {total} more notices from t = {} s to {} s not printed (at most {CONTROLLER_NOTICES_PER_SECOND} a second): {}; the log has every tick",
            self.second,
            self.second + 1,
            kinds.join(", ")
        ))
    }
}

/// Totals the writer thread reports when it ends.
#[derive(Clone, Copy, Debug, Default)]
pub struct WriterStats {
    pub rows: u64,
    pub notices: u64,
}

/// How often the writer hands what it has written to the kernel (at the latest): after a
/// kill -9 of the plant the file holds every row up to about this long before the kill.
pub const FLUSH_INTERVAL: std::time::Duration = std::time::Duration::from_millis(50);

/// Starts the writer thread: drains `rx` into `out` (CSV) and prints notices to stdout, until
/// the sender is gone and the ring is empty; then flushes.
///
/// Each row is formatted whole, then written in one piece, and the buffer is flushed at least
/// every [`FLUSH_INTERVAL`] (and whenever the ring is empty): a write never ends inside a row,
/// so a file cut by kill -9 holds whole rows only.
pub fn spawn_writer(
    rx: LogReceiver,
    out: Option<Box<dyn Write + Send>>,
) -> std::thread::JoinHandle<io::Result<WriterStats>> {
    std::thread::Builder::new()
        .name("plant-log".into())
        .spawn(move || {
            lower_priority();
            Writer::new(out).run(rx)
        })
        .expect("spawn the log writer thread")
}

/// The writer only uses CPU time nobody else wants, so it never delays the tick loop or the
/// controller (SCHED_IDLE needs no privilege).
fn lower_priority() {
    let p = libc::sched_param { sched_priority: 0 };
    // SAFETY: `sched_setscheduler` only reads the `sched_param` it is given, which is a valid,
    // initialised local that outlives the call; pid 0 is the calling thread. A failure
    // (ignored) leaves the thread at its normal policy.
    unsafe {
        libc::sched_setscheduler(0, libc::SCHED_IDLE, &p);
    }
}

/// The writer thread's state: the file, one formatted row, and when it last flushed.
struct Writer {
    out: Option<Box<dyn Write + Send>>,
    line: Vec<u8>,
    stats: WriterStats,
    flushed: std::time::Instant,
    budget: NoticeBudget,
}

impl Writer {
    fn new(out: Option<Box<dyn Write + Send>>) -> Self {
        Self {
            out,
            line: Vec::with_capacity(1024),
            stats: WriterStats::default(),
            flushed: std::time::Instant::now(),
            budget: NoticeBudget::default(),
        }
    }

    fn run(mut self, mut rx: LogReceiver) -> io::Result<WriterStats> {
        if let Some(w) = self.out.as_mut() {
            writeln!(w, "{}", csv_header())?;
            w.flush()?;
        }
        loop {
            // Read before draining: if the sender was already gone, this drain takes its last
            // items, and an empty ring afterwards means the log is complete.
            let closed = rx.is_abandoned();
            let mut any = false;
            while let Some(item) = rx.pop() {
                any = true;
                self.take(item)?;
                if self.flushed.elapsed() >= FLUSH_INTERVAL {
                    self.flush()?;
                }
            }
            if any || closed {
                self.flush()?;
            }
            if closed {
                if let Some(s) = self.budget.summary() {
                    println!("{s}");
                }
                return Ok(self.stats);
            }
            if !any {
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        }
    }

    fn take(&mut self, item: LogItem) -> io::Result<()> {
        match item {
            LogItem::Row(r) => {
                self.stats.rows += 1;
                if let Some(w) = self.out.as_mut() {
                    self.line.clear();
                    write_row(&mut self.line, &r)?;
                    w.write_all(&self.line)?;
                }
            }
            LogItem::Notice(n) => {
                self.stats.notices += 1;
                let (summary, print) = self.budget.admit(&n);
                if let Some(s) = summary {
                    println!("{s}");
                }
                if print {
                    println!("{}", notice_line(&n));
                }
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.flushed = std::time::Instant::now();
        match self.out.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(seq: u64) -> LogItem {
        LogItem::Notice(Notice::Refused {
            source: 1,
            seq,
            why: crate::core::Refusal::TooManyPending,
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
    fn controller_notices_are_limited_per_simulated_second_and_summarised() {
        let mut b = NoticeBudget::default();
        let change = |tick| Notice::SourceChanged {
            tick,
            from: 1,
            to: 2,
        };
        let mut printed = 0;
        for tick in 0..1000 {
            let (summary, print) = b.admit(&change(tick));
            assert!(summary.is_none());
            printed += usize::from(print);
        }
        assert_eq!(printed, CONTROLLER_NOTICES_PER_SECOND as usize);
        // The watchdog is always printed, and does not end the second.
        let fired = Notice::Failsafe {
            tick: 1500,
            command_tick: 3,
            action: crate::core::FailsafeAction::Hover,
        };
        assert_eq!(b.admit(&fired), (None, true));
        let (summary, print) = b.admit(&Notice::RejectedCommand {
            tick: 1001,
            controller: 3,
            why: crate::core::CommandRefusal::NonFinite,
        });
        let summary = summary.unwrap();
        assert!(print);
        assert!(
            summary.contains("980 more notices")
                && summary.contains("980 changes of the applied controller")
                && summary.contains("from t = 0 s to 1 s"),
            "{summary}"
        );
        assert_eq!(b.summary(), None, "nothing held in the second second");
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
    fn ring_across_threads_loses_nothing_and_counts_stalls() {
        let n = 10_000u64;
        // Far smaller than what is pushed, so the producer must wait for the consumer.
        let (mut tx, mut rx) = channel(16);
        let t = std::thread::spawn(move || {
            let mut next = 0u64;
            loop {
                let closed = rx.is_abandoned();
                while let Some(seq) = seq_of(rx.pop()) {
                    assert_eq!(seq, next, "out of order");
                    next += 1;
                }
                if closed {
                    return next;
                }
                std::thread::yield_now();
            }
        });
        for i in 0..n {
            tx.push(refused(i));
        }
        let stalls = tx.stalls();
        drop(tx);
        assert_eq!(t.join().unwrap(), n);
        assert!(stalls > 0, "10000 items through 16 slots never waited");
    }

    #[test]
    fn the_writer_drains_everything_and_ends_when_the_sender_is_gone() {
        #[derive(Clone, Default)]
        struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);
        impl Write for Shared {
            fn write(&mut self, b: &[u8]) -> io::Result<usize> {
                self.0.lock().unwrap().extend_from_slice(b);
                Ok(b.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let out = Shared::default();
        let (mut tx, rx) = channel(4);
        let writer = spawn_writer(rx, Some(Box::new(out.clone())));
        let mut row = sample_row();
        for k in 0..100 {
            row.tick = k;
            tx.push(LogItem::Row(row));
        }
        tx.push(refused(1));
        tx.close();
        let stats = writer.join().unwrap().unwrap();
        assert_eq!((stats.rows, stats.notices), (100, 1));
        let text = String::from_utf8(out.0.lock().unwrap().clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 101);
        assert_eq!(lines[0], csv_header());
        let mut last = Vec::new();
        row.tick = 99;
        write_row(&mut last, &row).unwrap();
        assert_eq!(format!("{}\n", lines[100]).as_bytes(), &last[..]);
    }

    fn sample_row() -> LogRow {
        use quad_wire::{Input, Reference, State};
        LogRow {
            tick: 1234,
            x: State::from_fn(|i, _| i as f64 * 0.1 + 1e-17),
            u: Input::new(1.0, 2.5, 3.0, 52.5),
            delta: [1.0, 0.4, 1.0, 1.0],
            reference: Reference::new(1.0, 1.0, 0.0, 0.0),
            algorithm: Some(quad_wire::Algorithm::Lqri),
            controller_id: 77,
            command_tick: 1234,
            miss: false,
            failsafe: false,
            tick_start_ns: 1,
            state_publish_ns: 2,
            tick_deadline_ns: 7,
            state_receive_ns: 6,
            command_publish_ns: 3,
            command_receive_ns: 4,
            compute_ns: 5,
        }
    }

    #[test]
    fn row_prefix_matches_bench_csv() {
        let row = sample_row();
        let rec = TickRecord {
            tick: row.tick,
            x: row.x,
            u: row.u,
            delta: row.delta,
            reference: row.reference,
            controller: quad_wire::Algorithm::Lqri,
        };
        let mut a = Vec::new();
        rec.write_csv(&mut a).unwrap();
        let mut b = Vec::new();
        write_row(&mut b, &row).unwrap();
        let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
        assert!(
            b.starts_with(&format!("{a},77,0,1234,1,2,7,6,3,4,5")),
            "{a}\n{b}"
        );
        assert!(csv_header().starts_with(&TickRecord::csv_header()));
    }
}
