//! The writer thread: it drains the ring into the CSV file, one whole row per write, and prints
//! the notices (within [`super::CONTROLLER_NOTICES_PER_SECOND`]).

use super::notices::{NoticeBudget, notice_line};
use super::ring::{LogItem, LogReceiver};
use quad_engine::plant::arbiter::Decision;
use quad_engine::plant::core::LogRow;
use quad_engine::record::answers::{self, ANSWER_COLUMNS};
use quad_engine::record::columns::{self, LOG_COLUMNS};
use std::io::{self, Write};
use std::time::{Duration, Instant};

/// The CSV header: the names of [`LOG_COLUMNS`], comma-separated (no newline).
pub fn csv_header() -> String {
    columns::header(&LOG_COLUMNS)
}

/// Writes one row of the log (with its newline), as the writer thread does: formatted whole
/// into `line` (emptied first), then written to `out` in one piece, so that a file cut short
/// holds whole rows only.
fn format_row(line: &mut Vec<u8>, r: &LogRow, out: &mut (impl Write + ?Sized)) -> io::Result<()> {
    line.clear();
    r.write_csv(line)?;
    line.push(b'\n');
    out.write_all(line)
}

/// The answer table's header: the names of [`ANSWER_COLUMNS`], comma-separated (no newline).
pub fn answers_header() -> String {
    columns::header(&ANSWER_COLUMNS)
}

/// Writes the answer table's rows of one tick's record, formatted whole into `line` first.
fn format_answers(
    line: &mut Vec<u8>,
    d: &Decision,
    out: &mut (impl Write + ?Sized),
) -> io::Result<()> {
    line.clear();
    answers::write_decision(line, d)?;
    out.write_all(line)
}

/// Writes one row of the log (with its newline), as the writer thread does.
pub fn write_row(w: &mut impl Write, r: &LogRow) -> io::Result<()> {
    format_row(&mut Vec::new(), r, w)
}

/// Totals the writer thread reports when it ends.
#[derive(Clone, Copy, Debug, Default)]
pub struct WriterStats {
    pub rows: u64,
    pub notices: u64,
    /// Ticks of the answer table.
    pub answer_ticks: u64,
}

/// How often the writer hands what it has written to the kernel (at the latest): after a
/// kill -9 of the plant the file holds every row up to about this long before the kill.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(50);

/// How long the writer sleeps when it found the ring empty.
const IDLE_WAIT: Duration = Duration::from_millis(2);

/// Starts the writer thread: drains `rx` into `out` (CSV), the arbiter's records into
/// `answers` (the answer table) and prints notices to stdout, until the sender is gone and
/// the ring is empty; then flushes.
///
/// Each row is formatted whole, then written in one piece, and the buffer is flushed at least
/// every [`FLUSH_INTERVAL`] (and whenever the ring is empty): a write never ends inside a row,
/// so a file cut by kill -9 holds whole rows only.
pub fn spawn_writer(
    rx: LogReceiver,
    out: Option<Box<dyn Write + Send>>,
    answers: Option<Box<dyn Write + Send>>,
) -> std::thread::JoinHandle<io::Result<WriterStats>> {
    std::thread::Builder::new()
        .name("plant-log".into())
        .spawn(move || {
            lower_priority();
            Writer::new(out, answers).run(rx)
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
    answers: Option<Box<dyn Write + Send>>,
    line: Vec<u8>,
    stats: WriterStats,
    flushed: Instant,
    budget: NoticeBudget,
}

impl Writer {
    fn new(out: Option<Box<dyn Write + Send>>, answers: Option<Box<dyn Write + Send>>) -> Self {
        Self {
            out,
            answers,
            line: Vec::with_capacity(1024),
            stats: WriterStats::default(),
            flushed: Instant::now(),
            budget: NoticeBudget::default(),
        }
    }

    fn run(mut self, mut rx: LogReceiver) -> io::Result<WriterStats> {
        if let Some(w) = self.out.as_mut() {
            writeln!(w, "{}", csv_header())?;
            w.flush()?;
        }
        if let Some(w) = self.answers.as_mut() {
            writeln!(w, "{}", answers_header())?;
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
                std::thread::sleep(IDLE_WAIT);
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
            LogItem::Answers(d) => {
                self.stats.answer_ticks += 1;
                if let Some(w) = self.answers.as_mut() {
                    format_answers(&mut self.line, &d, w.as_mut())?;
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
        self.flushed = Instant::now();
        for w in [&mut self.out, &mut self.answers].into_iter().flatten() {
            w.flush()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::ring::{channel, tests::refused};
    use super::super::tests::sample_row;
    use super::*;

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
        let writer = spawn_writer(rx, Some(Box::new(out.clone())), None);
        // The notice first, into the empty ring: one that finds it more than half full is
        // dropped (ring.rs).
        tx.push(refused(1));
        let mut row = sample_row();
        for k in 0..100 {
            row.tick = k;
            tx.push(LogItem::Row(row));
        }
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

    #[test]
    fn the_arbiters_records_go_to_the_answer_table() {
        use quad_engine::plant::arbiter::Arbiter;
        let path = super::super::tests::temp("answers");
        let file = std::fs::File::create(&path).unwrap();
        let (mut tx, rx) = channel(8);
        let writer = spawn_writer(rx, None, Some(Box::new(file)));
        let mut a = Arbiter::new(0);
        for k in 0..3 {
            a.begin(k);
            let c = quad_wire::ipc::CommandV1::unstamped(k, [1.0; 4], 9, 1, 5);
            a.offer(&c, true, 100 + k);
            a.end(Some(9), |_| {});
            tx.push(LogItem::Answers(*a.decided().unwrap()));
        }
        tx.close();
        let stats = writer.join().unwrap().unwrap();
        assert_eq!((stats.rows, stats.answer_ticks), (0, 3));
        let rows = super::super::read_answers(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let got: Vec<(u64, Option<u64>, &str, u64)> = rows
            .iter()
            .map(|r| (r.tick, r.controller, r.rule.as_str(), r.receive_ns))
            .collect();
        assert_eq!(
            got,
            [
                (0, Some(9), "settled", 100),
                (1, Some(9), "kept", 101),
                (2, Some(9), "kept", 102)
            ]
        );
    }

    #[test]
    fn the_first_columns_are_bench_runs_and_carry_the_same_values() {
        let row = sample_row();
        let mut bench = Vec::new();
        row.record(quad_wire::Algorithm::Lqri)
            .write_csv(&mut bench)
            .unwrap();
        let mut log = Vec::new();
        write_row(&mut log, &row).unwrap();
        let (bench, log) = (
            String::from_utf8(bench).unwrap(),
            String::from_utf8(log).unwrap(),
        );
        let header = quad_engine::TickRecord::csv_header();
        assert!(csv_header().starts_with(&format!("{header},source,")));
        assert!(log.starts_with(&format!("{bench},")), "{bench}\n{log}");
    }
}
