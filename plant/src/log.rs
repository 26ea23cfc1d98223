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

use quad_engine::plant::core::{FailsafeAction, LogRow, Notice};
use quad_engine::{Algorithm, Input, Reference};
use rtrb::{Consumer, Producer, RingBuffer};
use serde::{Deserialize, Serialize};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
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

/// One row of the plant's CSV log, a field per column, named as the header names it: the one
/// definition of the log's columns, written by [`spawn_writer`] (through [`write_row`]) and
/// read back by [`read_log`], by header name.
///
/// The columns are those of `bench run --csv` ([`quad_engine::TickRecord::csv_header`]: `t`, the
/// 12 states, `U1..U4`, `delta1..delta4`, `controller`, `X_ref..psi_ref`), then `source`
/// (controller instance that answered, `none` before the first command), `miss` (1: the
/// command for this tick was late and the previous one was held), `command_tick` (-1 before
/// the first command), and monotonic timestamps in ns: `tick_start_ns`, `state_publish_ns`,
/// `tick_deadline_ns` (the tick's absolute deadline; 0 without a period), then the answer to
/// this tick's state (`state_receive_ns` by the controller, `command_publish_ns`,
/// `command_receive_ns` by the plant) and the controller's `compute_ns`; after a miss these
/// describe the late answer if it came within the next tick (not applied), else 0; last
/// `failsafe` (1: the watchdog's failsafe input was applied). Floats are written in their
/// shortest round-trip form, so the file reads back to the same bits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct LogLine {
    /// The tick, written as its time (`t`, s).
    #[serde(rename = "t", with = "column::seconds")]
    pub tick: u64,
    pub U: f64,
    pub V: f64,
    pub W: f64,
    pub P: f64,
    pub Q: f64,
    pub R: f64,
    pub X: f64,
    pub Y: f64,
    pub Z: f64,
    pub phi: f64,
    pub theta: f64,
    pub psi: f64,
    pub U1: f64,
    pub U2: f64,
    pub U3: f64,
    pub U4: f64,
    pub delta1: f64,
    pub delta2: f64,
    pub delta3: f64,
    pub delta4: f64,
    #[serde(with = "column::algorithm")]
    pub controller: Option<Algorithm>,
    pub X_ref: f64,
    pub Y_ref: f64,
    pub Z_ref: f64,
    pub psi_ref: f64,
    #[serde(with = "column::instance")]
    pub source: Option<u64>,
    #[serde(with = "column::flag")]
    pub miss: bool,
    #[serde(with = "column::command_tick")]
    pub command_tick: Option<u64>,
    pub tick_start_ns: u64,
    pub state_publish_ns: u64,
    pub tick_deadline_ns: u64,
    pub state_receive_ns: u64,
    pub command_publish_ns: u64,
    pub command_receive_ns: u64,
    pub compute_ns: u64,
    /// Absent in logs written before the watchdog: 0.
    #[serde(with = "column::flag", default)]
    pub failsafe: bool,
}

impl From<&LogRow> for LogLine {
    // The columns' names, as the fields'.
    #[allow(non_snake_case)]
    fn from(r: &LogRow) -> Self {
        let [U, V, W, P, Q, R, X, Y, Z, phi, theta, psi] = r.x.into();
        let [U1, U2, U3, U4] = r.u.into();
        let [delta1, delta2, delta3, delta4] = r.delta;
        let [X_ref, Y_ref, Z_ref, psi_ref] = r.reference.into();
        Self {
            tick: r.tick,
            U,
            V,
            W,
            P,
            Q,
            R,
            X,
            Y,
            Z,
            phi,
            theta,
            psi,
            U1,
            U2,
            U3,
            U4,
            delta1,
            delta2,
            delta3,
            delta4,
            controller: r.algorithm,
            X_ref,
            Y_ref,
            Z_ref,
            psi_ref,
            source: r.controller_id,
            miss: r.miss,
            command_tick: r.command_tick,
            tick_start_ns: r.tick_start_ns,
            state_publish_ns: r.state_publish_ns,
            tick_deadline_ns: r.tick_deadline_ns,
            state_receive_ns: r.state_receive_ns,
            command_publish_ns: r.command_publish_ns,
            command_receive_ns: r.command_receive_ns,
            compute_ns: r.compute_ns,
            failsafe: r.failsafe,
        }
    }
}

impl LogLine {
    /// The row the plant logged (the inverse of `LogLine::from`).
    pub fn row(&self) -> LogRow {
        let x = [
            self.U, self.V, self.W, self.P, self.Q, self.R, self.X, self.Y, self.Z, self.phi,
            self.theta, self.psi,
        ];
        LogRow {
            tick: self.tick,
            x: x.into(),
            u: Input::new(self.U1, self.U2, self.U3, self.U4),
            delta: [self.delta1, self.delta2, self.delta3, self.delta4],
            reference: Reference::new(self.X_ref, self.Y_ref, self.Z_ref, self.psi_ref),
            algorithm: self.controller,
            controller_id: self.source,
            command_tick: self.command_tick,
            miss: self.miss,
            failsafe: self.failsafe,
            tick_start_ns: self.tick_start_ns,
            state_publish_ns: self.state_publish_ns,
            tick_deadline_ns: self.tick_deadline_ns,
            state_receive_ns: self.state_receive_ns,
            command_publish_ns: self.command_publish_ns,
            command_receive_ns: self.command_receive_ns,
            compute_ns: self.compute_ns,
        }
    }
}

/// How the columns of [`LogLine`] that are not plain numbers are written, and read back with
/// an error that names the column and the value.
mod column {
    use quad_wire::{Algorithm, TICKS_PER_SECOND};
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    /// `t`: the tick's time in s, which must be a tick's time exactly.
    pub mod seconds {
        use super::*;
        pub fn serialize<S: Serializer>(tick: &u64, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_f64(quad_wire::Tick(*tick).seconds())
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
            let t = f64::deserialize(d)?;
            let tick = (t * TICKS_PER_SECOND as f64).round();
            if (0.0..9e15).contains(&tick) && tick / TICKS_PER_SECOND as f64 == t {
                Ok(tick as u64)
            } else {
                Err(D::Error::custom(format!(
                    "column t: {t} is not the time of a tick (a multiple of 1 ms, >= 0)"
                )))
            }
        }
    }

    /// `controller`: the algorithm's name, or `none`.
    pub mod algorithm {
        use super::*;
        pub fn serialize<S: Serializer>(a: &Option<Algorithm>, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_str(a.map_or("none", Algorithm::name))
        }
        pub fn deserialize<'de, D>(d: D) -> Result<Option<Algorithm>, D::Error>
        where
            D: Deserializer<'de>,
        {
            let name = String::deserialize(d)?;
            match name.as_str() {
                "none" => Ok(None),
                n => n.parse().map(Some).map_err(|e: String| {
                    D::Error::custom(format!("column controller: {e}, or none"))
                }),
            }
        }
    }

    /// `source`: a controller's instance id, or `none`.
    pub mod instance {
        use super::*;
        pub fn serialize<S: Serializer>(id: &Option<u64>, s: S) -> Result<S::Ok, S::Error> {
            match id {
                Some(id) => s.serialize_u64(*id),
                None => s.serialize_str("none"),
            }
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
            let text = String::deserialize(d)?;
            match text.as_str() {
                "none" => Ok(None),
                t => t.parse().map(Some).map_err(|_| {
                    D::Error::custom(format!(
                        "column source: '{t}' is neither a controller instance id nor none"
                    ))
                }),
            }
        }
    }

    /// `command_tick`: a tick, or -1.
    pub mod command_tick {
        use super::*;
        pub fn serialize<S: Serializer>(tick: &Option<u64>, s: S) -> Result<S::Ok, S::Error> {
            match tick {
                Some(t) => s.serialize_u64(*t),
                None => s.serialize_i64(-1),
            }
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
            match i64::deserialize(d)? {
                -1 => Ok(None),
                t => u64::try_from(t).map(Some).map_err(|_| {
                    D::Error::custom(format!("column command_tick: {t} is neither a tick nor -1"))
                }),
            }
        }
    }

    /// `miss`, `failsafe`: 1 or 0.
    pub mod flag {
        use super::*;
        pub fn serialize<S: Serializer>(on: &bool, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_u8(u8::from(*on))
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
            match u8::deserialize(d)? {
                0 => Ok(false),
                1 => Ok(true),
                v => Err(D::Error::custom(format!(
                    "a miss or failsafe flag must be 0 or 1, got {v}"
                ))),
            }
        }
    }
}

/// The CSV header: the field names of [`LogLine`], comma-separated (no newline).
pub fn csv_header() -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    // Serializing a row writes the header (the field names) first; the row is dropped.
    let _ = w.serialize(LogLine::default());
    let text = w
        .into_inner()
        .map(String::from_utf8)
        .ok()
        .and_then(Result::ok);
    text.and_then(|t| t.lines().next().map(str::to_string))
        .unwrap_or_default()
}

/// The bytes of the row being formatted. [`csv::Writer`] lends its writer by shared reference
/// only, so they are taken out through a `RefCell`.
#[derive(Default)]
struct LineBuf(std::cell::RefCell<Vec<u8>>);

impl Write for LineBuf {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        self.0.get_mut().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// The CSV writer of one row at a time, without a header (see [`format_row`]).
fn row_writer() -> csv::Writer<LineBuf> {
    let buf = LineBuf(std::cell::RefCell::new(Vec::with_capacity(1024)));
    csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(buf)
}

/// Formats `r` as one line of the log (with its newline) and writes it to `out` in one piece,
/// so that a file cut short holds whole rows only.
fn format_row(
    csv: &mut csv::Writer<LineBuf>,
    r: &LogRow,
    out: &mut (impl Write + ?Sized),
) -> io::Result<()> {
    csv.serialize(LogLine::from(r))?;
    csv.flush()?;
    let mut line = csv.get_ref().0.borrow_mut();
    out.write_all(&line)?;
    line.clear();
    Ok(())
}

/// Writes one row of the log (with its newline), as the writer thread does.
pub fn write_row(w: &mut impl Write, r: &LogRow) -> io::Result<()> {
    format_row(&mut row_writer(), r, w)
}

/// The plant's log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("cannot read the plant log {}: {source}", path.display())]
    Open { path: PathBuf, source: csv::Error },
    #[error("the plant log {}: {source}", path.display())]
    Row { path: PathBuf, source: csv::Error },
}

/// Reads a plant log back into the rows the plant logged, by header name. A row that does not
/// read is an error naming the file, the line and the column.
pub fn read_log(path: &Path) -> Result<Vec<LogRow>, LogError> {
    let mut reader = csv::Reader::from_path(path).map_err(|source| LogError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    reader
        .deserialize::<LogLine>()
        .map(|line| {
            line.map(|l| l.row()).map_err(|source| LogError::Row {
                path: path.to_path_buf(),
                source,
            })
        })
        .collect()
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
            "plant: fault took effect at {}: rotor {} delta {delta} (injector {source} event {seq})",
            at(tick),
            rotor + 1
        ),
        Notice::Reference {
            tick,
            r,
            source,
            seq,
        } => format!(
            "plant: reference took effect at {}: X {} Y {} Z {} psi {} (injector {source} event {seq})",
            at(tick),
            r[0],
            r[1],
            r[2],
            r[3]
        ),
        Notice::Refused { source, seq, why } => {
            format!("plant: refused event {seq} from injector {source}: {why}")
        }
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
        } => failsafe_line(tick, command_tick, action),
        Notice::ControllerJoined {
            tick,
            controller,
            priority,
        } => format!(
            "plant: controller {controller} (priority {priority}) answering from {}",
            at(tick)
        ),
        Notice::ControllerLeft {
            tick,
            controller,
            dead,
        } => left_line(tick, controller, dead),
        Notice::PriorityTaken {
            tick,
            controller,
            priority,
            holder,
        } => format!(
            "plant: ignoring controller {controller} from tick {tick}: priority {priority} is held by controller {holder}"
        ),
        Notice::SourceChanged { tick, from, to } => {
            let from = instance(from);
            format!(
                "plant: applied command from controller {to} from {}, was {from}",
                at(tick)
            )
        }
        Notice::Resumed {
            tick,
            since,
            controller,
        } => format!(
            "plant: commands resumed at {} from controller {controller}, after {} ticks of failsafe",
            at(tick),
            tick - since
        ),
    }
}

/// `tick K (t = S s)`.
fn at(tick: u64) -> String {
    format!("tick {tick} (t = {})", quad_wire::Tick(tick))
}

/// A controller instance id, `none` for no controller.
fn instance(id: Option<u64>) -> String {
    id.map_or_else(|| "none".into(), |id| id.to_string())
}

/// [`notice_line`] of [`Notice::Failsafe`].
fn failsafe_line(tick: u64, command_tick: Option<u64>, action: FailsafeAction) -> String {
    let last = command_tick.map_or_else(
        || "no command has come".to_string(),
        |t| format!("the last command answered tick {t}"),
    );
    format!(
        "plant: command watchdog fired at {}: {last}; failsafe {} applied until a controller answers",
        at(tick),
        action.name()
    )
}

/// [`notice_line`] of [`Notice::ControllerLeft`].
fn left_line(tick: u64, controller: u64, dead: bool) -> String {
    let how = if dead {
        "is dead (iceoryx2 dead-node detection)"
    } else {
        "stopped answering"
    };
    format!(
        "plant: controller {controller} {how} at {}; not waited for until it answers again",
        at(tick)
    )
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
    line: csv::Writer<LineBuf>,
    stats: WriterStats,
    flushed: std::time::Instant,
    budget: NoticeBudget,
}

impl Writer {
    fn new(out: Option<Box<dyn Write + Send>>) -> Self {
        Self {
            out,
            line: row_writer(),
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
                    format_row(&mut self.line, &r, w.as_mut())?;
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
    use quad_engine::TickRecord;

    fn refused(seq: u64) -> LogItem {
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
    fn controller_notices_are_limited_per_simulated_second_and_summarised() {
        let mut b = NoticeBudget::default();
        let change = |tick| Notice::SourceChanged {
            tick,
            from: Some(1),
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
            command_tick: Some(3),
            action: quad_engine::plant::core::FailsafeAction::Hover,
        };
        assert_eq!(b.admit(&fired), (None, true));
        let (summary, print) = b.admit(&Notice::RejectedCommand {
            tick: 1001,
            controller: 3,
            why: quad_engine::plant::core::CommandRefusal::NonFinite,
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
        use quad_engine::{Input, Reference, State};
        LogRow {
            tick: 1234,
            x: State::from_fn(|i, _| i as f64 * 0.1 + 1e-17),
            u: Input::new(1.0, 2.5, 3.0, 52.5),
            delta: [1.0, 0.4, 1.0, 1.0],
            reference: Reference::new(1.0, 1.0, 0.0, 0.0),
            algorithm: Some(quad_wire::Algorithm::Lqri),
            controller_id: Some(77),
            command_tick: Some(1234),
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

    /// A temporary file named after the test and this process.
    fn temp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("plant-log-{name}-{}.csv", std::process::id()))
    }

    fn write_log(path: &Path, rows: &[LogRow]) {
        let mut f = std::fs::File::create(path).unwrap();
        writeln!(f, "{}", csv_header()).unwrap();
        for r in rows {
            write_row(&mut f, r).unwrap();
        }
    }

    /// Every number of a row as bits, so that `-0.0` and `0.0` (or two NaNs) are told apart.
    fn bits(r: &LogRow) -> Vec<u64> {
        let floats =
            r.x.iter()
                .chain(r.u.iter())
                .chain(&r.delta)
                .chain(r.reference.iter());
        floats.map(|v| v.to_bits()).collect()
    }

    #[test]
    fn the_log_reads_back_to_the_rows_the_plant_wrote_bit_for_bit() {
        let mut awkward = sample_row();
        awkward.tick = 0;
        awkward.x = quad_engine::State::from_fn(|i, _| match i {
            0 => -0.0,
            1 => 1.0 / 3.0,
            2 => 5e-324,
            3 => f64::MAX,
            4 => -1e-17,
            5 => f64::NAN,
            6 => f64::INFINITY,
            _ => (i as f64 + 0.1) * 1e-3 + 1e-17,
        });
        awkward.algorithm = None;
        awkward.controller_id = None;
        awkward.command_tick = None;
        awkward.miss = true;
        awkward.failsafe = true;
        let mut l1 = sample_row();
        l1.tick = 987_654_321;
        l1.algorithm = Some(quad_wire::Algorithm::L1);
        let rows = [awkward, sample_row(), l1];
        let path = temp("roundtrip");
        write_log(&path, &rows);
        let back = read_log(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back.len(), rows.len());
        for (b, r) in back.iter().zip(&rows) {
            assert_eq!(bits(b), bits(r));
            // (NaN is not equal to itself: compare the rest field by field.)
            let (mut b, mut r) = (*b, *r);
            b.x[5] = 0.0;
            r.x[5] = 0.0;
            assert_eq!(b, r);
        }
    }

    #[test]
    fn a_bad_value_is_named_with_its_line_and_column() {
        let path = temp("bad");
        write_log(&path, &[sample_row(), sample_row()]);
        let text = std::fs::read_to_string(&path).unwrap();
        for (from, to, needle) in [
            (
                ",lqri,",
                ",pid,",
                "column controller: unknown controller 'pid'",
            ),
            (",77,", ",x7,", "column source: 'x7' is neither"),
            (
                "1.234,",
                "1.2345,",
                "column t: 1.2345 is not the time of a tick",
            ),
            (",1234,1,2,7", ",-5,1,2,7", "column command_tick: -5"),
        ] {
            let lines: Vec<&str> = text.lines().collect();
            let bad = format!(
                "{}\n{}\n{}\n",
                lines[0],
                lines[1],
                lines[2].replacen(from, to, 1)
            );
            std::fs::write(&path, bad).unwrap();
            let e = read_log(&path).unwrap_err().to_string();
            assert!(
                e.contains(&path.display().to_string())
                    && e.contains("line: 3")
                    && e.contains(needle),
                "{e}"
            );
        }
        std::fs::write(&path, "t,U\n0,1\n").unwrap();
        let e = read_log(&path).unwrap_err().to_string();
        assert!(e.contains("missing field `V`"), "{e}");
        std::fs::remove_file(&path).unwrap();
        let e = read_log(&path).unwrap_err().to_string();
        assert!(e.starts_with("cannot read the plant log"), "{e}");
    }

    #[test]
    fn the_first_columns_are_bench_runs_and_carry_the_same_values() {
        let row = sample_row();
        let rec = row.record(quad_wire::Algorithm::Lqri);
        let mut a = Vec::new();
        rec.write_csv(&mut a).unwrap();
        let mut b = Vec::new();
        write_row(&mut b, &row).unwrap();
        let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
        let bench = TickRecord::csv_header();
        assert!(
            csv_header().starts_with(&format!("{bench},source,miss,")),
            "{}",
            csv_header()
        );
        let fields: Vec<&str> = b.trim_end().split(',').collect();
        let same = |x: &str, y: &str| match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(p), Ok(q)) => p.to_bits() == q.to_bits(),
            _ => x == y,
        };
        let columns = bench.split(',').count();
        for (i, v) in a.split(',').enumerate() {
            assert!(
                same(v, fields[i]),
                "column {i}: {v} vs {}\n{a}\n{b}",
                fields[i]
            );
        }
        assert_eq!(fields[columns..].join(","), "77,0,1234,1,2,7,6,3,4,5,0");
        assert_eq!(
            csv_header(),
            format!(
                "{bench},source,miss,command_tick,tick_start_ns,state_publish_ns,tick_deadline_ns,state_receive_ns,command_publish_ns,command_receive_ns,compute_ns,failsafe"
            )
        );
    }

    #[test]
    fn every_notice_has_its_line() {
        use quad_engine::plant::core::{CommandRefusal, Refusal};
        let lines = [
            Notice::Fault {
                tick: 1500,
                rotor: 1,
                delta: 0.5,
                source: 9,
                seq: 2,
            },
            Notice::Reference {
                tick: 1,
                r: [1.0, 0.0, 0.0, 0.0],
                source: 9,
                seq: 3,
            },
            Notice::Refused {
                source: 9,
                seq: 4,
                why: Refusal::TooManyPending,
            },
            Notice::RejectedCommand {
                tick: 2,
                controller: 5,
                why: CommandRefusal::NonFinite,
            },
            Notice::Failsafe {
                tick: 3,
                command_tick: None,
                action: FailsafeAction::Hover,
            },
            Notice::ControllerJoined {
                tick: 4,
                controller: 5,
                priority: 100,
            },
            Notice::ControllerLeft {
                tick: 5,
                controller: 5,
                dead: true,
            },
            Notice::PriorityTaken {
                tick: 6,
                controller: 7,
                priority: 100,
                holder: 5,
            },
            Notice::SourceChanged {
                tick: 7,
                from: None,
                to: 5,
            },
            Notice::Resumed {
                tick: 9,
                since: 3,
                controller: 5,
            },
        ]
        .map(|n| notice_line(&n));
        assert_eq!(
            lines[0],
            "plant: fault took effect at tick 1500 (t = 1.500 s): rotor 2 delta 0.5 (injector 9 event 2)"
        );
        assert!(
            lines[4].contains("no command has come; failsafe hover applied"),
            "{}",
            lines[4]
        );
        assert!(
            lines[6].contains("controller 5 is dead (iceoryx2"),
            "{}",
            lines[6]
        );
        assert!(
            lines[8].ends_with("from tick 7 (t = 0.007 s), was none"),
            "{}",
            lines[8]
        );
        assert!(
            lines[9].ends_with("after 6 ticks of failsafe"),
            "{}",
            lines[9]
        );
        assert!(
            lines
                .iter()
                .all(|l| l.starts_with("plant: ") && !l.contains('\n'))
        );
    }
}
