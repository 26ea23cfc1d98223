//! The row the plant logs at each tick, and its cells: one value per column of
//! [`LOG_COLUMNS`], written and read back through the columns' one definition.

use crate::messages::CommandV1;
use crate::record::RecordCells;
use crate::record::columns::{self, Cell, LOG_COLUMNS, LogField, RecordField, parse};
use crate::{Algorithm, Input, Reference, State};
use std::io::{self, Write};

/// What the plant did at one tick: one row of its log. Each field is the value of a column of
/// [`LOG_COLUMNS`], where the column's meaning is stated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LogRow {
    /// `t` (written as the tick's time).
    pub tick: u64,
    /// `x_k`: `U` .. `psi`.
    pub x: State,
    /// `U1` .. `U4`, V^2.
    pub u: Input,
    /// `delta1` .. `delta4`.
    pub delta: [f64; 4],
    /// `X_ref` .. `psi_ref`.
    pub reference: Reference,
    /// `controller` (`None`: no command yet, or the failsafe).
    pub algorithm: Option<Algorithm>,
    /// `source`.
    pub controller_id: Option<u64>,
    /// `command_tick`.
    pub command_tick: Option<u64>,
    /// `miss`.
    pub miss: bool,
    /// `failsafe`.
    pub failsafe: bool,
    /// `tick_start_ns`.
    pub tick_start_ns: u64,
    /// `state_publish_ns`.
    pub state_publish_ns: u64,
    /// `tick_deadline_ns`.
    pub tick_deadline_ns: u64,
    /// `state_receive_ns`.
    pub state_receive_ns: u64,
    /// `command_publish_ns`.
    pub command_publish_ns: u64,
    /// `command_receive_ns`.
    pub command_receive_ns: u64,
    /// `compute_ns`.
    pub compute_ns: u64,
}

impl LogRow {
    /// A row with a value of its own in every column (for the tests of a log's writers and
    /// readers).
    pub fn example() -> Self {
        LogRow {
            tick: 1234,
            x: State::from_fn(|i, _| i as f64 * 0.1 + 1e-17),
            u: Input::new(1.0, 2.5, 3.0, 52.5),
            delta: [1.0, 0.4, 1.0, 1.0],
            reference: Reference::new(1.0, 1.0, 0.0, 0.0),
            algorithm: Some(Algorithm::Lqri),
            controller_id: Some(77),
            command_tick: Some(1234),
            miss: false,
            failsafe: true,
            tick_start_ns: 1,
            state_publish_ns: 2,
            tick_deadline_ns: 7,
            state_receive_ns: 6,
            command_publish_ns: 3,
            command_receive_ns: 4,
            compute_ns: 5,
        }
    }

    /// Records the stamps of `c`, the answer to this row's state, taken by the plant at
    /// `receive_ns`: the applied command's, or after a miss the late one's.
    #[inline]
    pub fn answer_stamps(&mut self, c: &CommandV1, receive_ns: u64) {
        self.state_receive_ns = c.receive_ns;
        self.command_publish_ns = c.publish_ns;
        self.command_receive_ns = receive_ns;
        self.compute_ns = c.compute_ns;
    }

    /// The `bench run` columns of the row; `initial` names the algorithm of ticks at which no
    /// command had arrived yet.
    #[inline]
    pub fn record(&self, initial: Algorithm) -> crate::TickRecord {
        crate::TickRecord {
            tick: self.tick,
            x: self.x,
            u: self.u,
            delta: self.delta,
            reference: self.reference,
            controller: self.algorithm.unwrap_or(initial),
        }
    }

    /// The value of one column of [`LOG_COLUMNS`].
    pub fn cell(&self, field: LogField) -> Cell {
        match field {
            LogField::Record(f) => self.record_cells().cell(f),
            LogField::Source => Cell::Instance(self.controller_id),
            LogField::Miss => Cell::Flag(self.miss),
            LogField::CommandTick => Cell::Tick(self.command_tick),
            LogField::TickStartNs => Cell::Nanos(self.tick_start_ns),
            LogField::StatePublishNs => Cell::Nanos(self.state_publish_ns),
            LogField::TickDeadlineNs => Cell::Nanos(self.tick_deadline_ns),
            LogField::StateReceiveNs => Cell::Nanos(self.state_receive_ns),
            LogField::CommandPublishNs => Cell::Nanos(self.command_publish_ns),
            LogField::CommandReceiveNs => Cell::Nanos(self.command_receive_ns),
            LogField::ComputeNs => Cell::Nanos(self.compute_ns),
            LogField::Failsafe => Cell::Flag(self.failsafe),
        }
    }

    /// Sets one column's value from its text in a log; the error says what is wrong with it.
    pub fn set(&mut self, field: LogField, text: &str) -> Result<(), String> {
        match field {
            LogField::Record(f) => self.set_record(f, text)?,
            LogField::Source => self.controller_id = parse::instance(text)?,
            LogField::Miss => self.miss = parse::flag(text)?,
            LogField::CommandTick => self.command_tick = parse::tick(text)?,
            LogField::TickStartNs => self.tick_start_ns = parse::nanos(text)?,
            LogField::StatePublishNs => self.state_publish_ns = parse::nanos(text)?,
            LogField::TickDeadlineNs => self.tick_deadline_ns = parse::nanos(text)?,
            LogField::StateReceiveNs => self.state_receive_ns = parse::nanos(text)?,
            LogField::CommandPublishNs => self.command_publish_ns = parse::nanos(text)?,
            LogField::CommandReceiveNs => self.command_receive_ns = parse::nanos(text)?,
            LogField::ComputeNs => self.compute_ns = parse::nanos(text)?,
            LogField::Failsafe => self.failsafe = parse::flag(text)?,
        }
        Ok(())
    }

    fn set_record(&mut self, field: RecordField, text: &str) -> Result<(), String> {
        match field {
            RecordField::Time => self.tick = parse::time(text)?.0,
            RecordField::State(i) => self.x[i] = parse::float(text)?,
            RecordField::Input(i) => self.u[i] = parse::float(text)?,
            RecordField::Delta(i) => self.delta[i] = parse::float(text)?,
            RecordField::Controller => self.algorithm = parse::algorithm(text)?,
            RecordField::Reference(i) => self.reference[i] = parse::float(text)?,
        }
        Ok(())
    }

    /// Writes the row as one line of the log (without the newline), in the order of
    /// [`LOG_COLUMNS`]: its first columns are byte for byte those of [`Self::record`]'s
    /// `write_csv` once a command has come.
    pub fn write_csv(&self, w: &mut impl Write) -> io::Result<()> {
        columns::write_row(w, &LOG_COLUMNS, |f| self.cell(f))
    }

    fn record_cells(&self) -> RecordCells<'_> {
        RecordCells {
            tick: self.tick,
            x: &self.x,
            u: &self.u,
            delta: &self.delta,
            controller: self.algorithm,
            reference: &self.reference,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_reads_back_to_the_value_written() {
        let row = LogRow::example();
        let mut back = LogRow::default();
        for c in &LOG_COLUMNS {
            let cell = row.cell(c.field);
            assert_eq!(cell.kind(), c.kind, "{}", c.name);
            back.set(c.field, &cell.to_string()).unwrap();
        }
        assert_eq!(back, row);
    }

    #[test]
    fn the_first_columns_are_those_of_bench_run() {
        let row = LogRow::example();
        let (mut log, mut bench) = (Vec::new(), Vec::new());
        row.write_csv(&mut log).unwrap();
        row.record(Algorithm::L1).write_csv(&mut bench).unwrap();
        let (log, bench) = (
            String::from_utf8(log).unwrap(),
            String::from_utf8(bench).unwrap(),
        );
        assert_eq!(log, format!("{bench},77,0,1234,1,2,7,6,3,4,5,1"));
        let none = LogRow {
            algorithm: None,
            controller_id: None,
            command_tick: None,
            ..row
        };
        let mut log = Vec::new();
        none.write_csv(&mut log).unwrap();
        let log = String::from_utf8(log).unwrap();
        assert!(log.contains(",none,1,1,0,0,none,0,-1,"), "{log}");
    }
}
