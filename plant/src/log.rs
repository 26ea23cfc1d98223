//! The plant's per-tick log, kept off the 1 kHz path: the tick loop pushes fixed-size items into
//! a preallocated single-producer single-consumer ring (two atomics, no lock, no allocation), and
//! a writer thread formats them as CSV. The ring is sized for the whole run when its length is
//! known, so it cannot fill; if it ever does, the tick loop waits for room rather than dropping a
//! row, and counts the wait.

use crate::core::{LogRow, Notice};
use quad_wire::ipc::NONE;
use quad_wire::{Algorithm, TickRecord, write_csv_columns};
use std::cell::UnsafeCell;
use std::io::{self, Write};
use std::mem::MaybeUninit;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// One item of the log.
#[derive(Clone, Copy, Debug)]
pub enum LogItem {
    Row(LogRow),
    Notice(Notice),
}

/// A bounded SPSC ring of `Copy` items.
pub struct Ring<T: Copy> {
    slots: Box<[UnsafeCell<MaybeUninit<T>>]>,
    head: AtomicUsize,
    tail: AtomicUsize,
    closed: AtomicBool,
    /// Times the producer found the ring full and waited.
    pub stalls: AtomicU64,
}

unsafe impl<T: Copy + Send> Sync for Ring<T> {}
unsafe impl<T: Copy + Send> Send for Ring<T> {}

impl<T: Copy> Ring<T> {
    /// A ring holding up to `capacity` items (allocated here, once).
    pub fn new(capacity: usize) -> Arc<Self> {
        let capacity = capacity.max(2);
        Arc::new(Self {
            slots: (0..capacity)
                .map(|_| UnsafeCell::new(MaybeUninit::uninit()))
                .collect(),
            head: AtomicUsize::new(0),
            tail: AtomicUsize::new(0),
            closed: AtomicBool::new(false),
            stalls: AtomicU64::new(0),
        })
    }

    /// Producer side (one thread only): pushes, or returns the item if the ring is full.
    pub fn try_push(&self, v: T) -> Result<(), T> {
        let head = self.head.load(Ordering::Relaxed);
        let tail = self.tail.load(Ordering::Acquire);
        if head - tail == self.slots.len() {
            return Err(v);
        }
        unsafe { (*self.slots[head % self.slots.len()].get()).write(v) };
        self.head.store(head + 1, Ordering::Release);
        Ok(())
    }

    /// Producer side: pushes, waiting (yielding) while the ring is full. Never drops.
    pub fn push(&self, mut v: T) {
        loop {
            match self.try_push(v) {
                Ok(()) => return,
                Err(back) => {
                    v = back;
                    self.stalls.fetch_add(1, Ordering::Relaxed);
                    std::thread::yield_now();
                }
            }
        }
    }

    /// Consumer side (one thread only).
    pub fn pop(&self) -> Option<T> {
        let tail = self.tail.load(Ordering::Relaxed);
        let head = self.head.load(Ordering::Acquire);
        if tail == head {
            return None;
        }
        let v = unsafe { (*self.slots[tail % self.slots.len()].get()).assume_init() };
        self.tail.store(tail + 1, Ordering::Release);
        Some(v)
    }

    /// Producer side: no more items will come.
    pub fn close(&self) {
        self.closed.store(true, Ordering::Release);
    }

    pub fn is_closed(&self) -> bool {
        self.closed.load(Ordering::Acquire)
    }
}

/// The CSV header: the `bench run` columns (`t`, 12 states, `U1..U4`, `delta1..delta4`,
/// `controller`, `X_ref..psi_ref`), then `source` (controller instance that answered, `none`
/// before the first command), `miss` (1: the command for this tick was late and the previous one
/// was held), `command_tick`, and monotonic timestamps in ns: `tick_start_ns`,
/// `state_publish_ns`, `command_publish_ns`, `command_receive_ns`, and the controller's
/// `compute_ns`.
pub fn csv_header() -> String {
    let mut h = vec![TickRecord::csv_header()];
    for s in [
        "source",
        "miss",
        "command_tick",
        "tick_start_ns",
        "state_publish_ns",
        "command_publish_ns",
        "command_receive_ns",
        "compute_ns",
    ] {
        h.push(s.into());
    }
    h.join(",")
}

/// Writes one row in the same number format as `quad_wire::TickRecord::write_csv` (shortest
/// round-trip floats, so the file reads back to the same bits).
pub fn write_row(w: &mut impl Write, r: &LogRow) -> io::Result<()> {
    let controller = Algorithm::from_code(r.algorithm);
    write_csv_columns(w, r.tick, &r.x, &r.u, &r.delta, controller, &r.reference)?;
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
        ",{},{},{},{},{},{},{}",
        u8::from(r.miss),
        ct,
        r.tick_start_ns,
        r.state_publish_ns,
        r.command_publish_ns,
        r.command_receive_ns,
        r.compute_ns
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
        Notice::Refused { source, seq } => format!(
            "plant: refused event {seq} from injector {source} (invalid, or too many pending events)"
        ),
    }
}

/// Totals the writer thread reports when it ends.
#[derive(Clone, Copy, Debug, Default)]
pub struct WriterStats {
    pub rows: u64,
    pub notices: u64,
}

/// Starts the writer thread: drains `ring` into `out` (CSV) and prints notices to stdout, until
/// the ring is closed and empty; then flushes.
pub fn spawn_writer(
    ring: Arc<Ring<LogItem>>,
    mut out: Option<Box<dyn Write + Send>>,
) -> std::thread::JoinHandle<io::Result<WriterStats>> {
    std::thread::Builder::new()
        .name("plant-log".into())
        .spawn(move || {
            // The writer only uses CPU time nobody else wants, so it never delays the tick
            // loop or the controller (SCHED_IDLE needs no privilege).
            unsafe {
                let p = libc::sched_param { sched_priority: 0 };
                libc::sched_setscheduler(0, libc::SCHED_IDLE, &p);
            }
            let mut stats = WriterStats::default();
            if let Some(w) = out.as_mut() {
                writeln!(w, "{}", csv_header())?;
            }
            loop {
                let mut any = false;
                while let Some(item) = ring.pop() {
                    any = true;
                    match item {
                        LogItem::Row(r) => {
                            stats.rows += 1;
                            if let Some(w) = out.as_mut() {
                                write_row(w, &r)?;
                            }
                        }
                        LogItem::Notice(n) => {
                            stats.notices += 1;
                            println!("{}", notice_line(&n));
                        }
                    }
                }
                if !any {
                    if ring.is_closed() && ring.pop().is_none() {
                        // Re-check after seeing `closed`: items pushed before close are visible.
                        if let Some(w) = out.as_mut() {
                            w.flush()?;
                        }
                        return Ok(stats);
                    }
                    std::thread::sleep(std::time::Duration::from_millis(2));
                }
            }
        })
        .expect("spawn the log writer thread")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_keeps_order_and_refuses_when_full() {
        let r = Ring::new(3);
        for i in 0..3 {
            r.try_push(i).unwrap();
        }
        assert_eq!(r.try_push(9), Err(9));
        assert_eq!(r.pop(), Some(0));
        r.try_push(3).unwrap();
        assert_eq!(
            (r.pop(), r.pop(), r.pop(), r.pop()),
            (Some(1), Some(2), Some(3), None)
        );
    }

    #[test]
    fn ring_across_threads_loses_nothing() {
        let r = Ring::new(16);
        let c = r.clone();
        let t = std::thread::spawn(move || {
            let mut sum = 0u64;
            let mut n = 0;
            while n < 10_000 {
                if let Some(v) = c.pop() {
                    sum += v;
                    n += 1;
                }
            }
            sum
        });
        for i in 0..10_000u64 {
            r.push(i);
        }
        assert_eq!(t.join().unwrap(), (0..10_000u64).sum());
    }

    #[test]
    fn row_prefix_matches_bench_csv() {
        use quad_wire::{Input, Reference, State, TickRecord};
        let row = LogRow {
            tick: 1234,
            x: State::from_fn(|i, _| i as f64 * 0.1 + 1e-17),
            u: Input::new(1.0, 2.5, 3.0, 52.5),
            delta: [1.0, 0.4, 1.0, 1.0],
            reference: Reference::new(1.0, 1.0, 0.0, 0.0),
            algorithm: Algorithm::Lqri.code(),
            controller_id: 77,
            command_tick: 1234,
            miss: false,
            tick_start_ns: 1,
            state_publish_ns: 2,
            command_publish_ns: 3,
            command_receive_ns: 4,
            compute_ns: 5,
        };
        let rec = TickRecord {
            tick: row.tick,
            x: row.x,
            u: row.u,
            delta: row.delta,
            reference: row.reference,
            controller: Algorithm::Lqri,
        };
        let mut a = Vec::new();
        rec.write_csv(&mut a).unwrap();
        let mut b = Vec::new();
        write_row(&mut b, &row).unwrap();
        let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
        assert!(
            b.starts_with(&format!("{a},77,0,1234,1,2,3,4,5")),
            "{a}\n{b}"
        );
        assert!(csv_header().starts_with(&TickRecord::csv_header()));
    }
}
