//! The plant's answer table, beside its log (`<log>.answers.csv`): its columns, defined once
//! ([`ANSWER_COLUMNS`]), and its rows, one per (tick, controller) of the arbiter's record of
//! the tick ([`crate::plant::arbiter::Decision`]), each with the tick's rule. A tick at which
//! the plant knew of no controller has one row, with controller `none`.

use super::columns::{self, Cell, Column, Kind, parse};
use crate::plant::arbiter::{Decision, Entry, Fate, Rule, Why};
use crate::plant::core::CommandRefusal;
use std::io::{self, Write};

/// The values of the answer table's columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnswerField {
    Time,
    Controller,
    Priority,
    Answer,
    AnswerTick,
    PublishNs,
    ReceiveNs,
    LateNs,
    Streak,
    Away,
    Duplicates,
    Rule,
    Applied,
    Bypassed,
    Why,
}

const fn column(
    name: &'static str,
    unit: &'static str,
    kind: Kind,
    field: AnswerField,
    meaning: &'static str,
) -> Column<AnswerField> {
    Column {
        name,
        unit,
        kind,
        meaning,
        field,
    }
}

/// The answer table's columns, in order.
pub const ANSWER_COLUMNS: [Column<AnswerField>; 15] = [
    column(
        "t",
        "s",
        Kind::Time,
        AnswerField::Time,
        "simulated time of the tick, as in the log",
    ),
    column(
        "controller",
        "-",
        Kind::Instance,
        AnswerField::Controller,
        "controller instance (its pid); `none`: the plant knew of no controller at this tick",
    ),
    column(
        "priority",
        "-",
        Kind::Count,
        AnswerField::Priority,
        "its priority",
    ),
    column(
        "answer",
        "-",
        Kind::Name,
        AnswerField::Answer,
        "what became of its answer to the tick (the answers below)",
    ),
    column(
        "answer_tick",
        "-",
        Kind::Tick,
        AnswerField::AnswerTick,
        "tick its answer answered (this one, the one before for a late answer, another for \
         `other-tick`); -1: no answer",
    ),
    column(
        "command_publish_ns",
        "ns",
        Kind::Nanos,
        AnswerField::PublishNs,
        "the answer's own publish stamp (controller); 0: no answer",
    ),
    column(
        "command_receive_ns",
        "ns",
        Kind::Nanos,
        AnswerField::ReceiveNs,
        "when the plant took the answer (plant); 0: no answer",
    ),
    column(
        "late_ns",
        "ns",
        Kind::Nanos,
        AnswerField::LateNs,
        "for a `late` answer, command_receive_ns after the tick's deadline (lockstep: after \
         the plant decided the tick); else 0",
    ),
    column(
        "streak",
        "-",
        Kind::Count,
        AnswerField::Streak,
        "its valid answers in a row before this tick, the count the takeover rule compares with \
         `--takeover-ticks`",
    ),
    column(
        "away",
        "-",
        Kind::Count,
        AnswerField::Away,
        "ticks since its last answer before this tick (1: it answered the tick before)",
    ),
    column(
        "duplicates",
        "-",
        Kind::Count,
        AnswerField::Duplicates,
        "further answers of it to this tick, ignored",
    ),
    column(
        "rule",
        "-",
        Kind::Name,
        AnswerField::Rule,
        "the rule that chose the tick's applied answer (the rules below)",
    ),
    column(
        "applied",
        "-",
        Kind::Instance,
        AnswerField::Applied,
        "controller whose answer was applied at the tick (the log's `source`); `none`: no valid \
         answer (the log names the held command's controller, or `none` under the failsafe)",
    ),
    column(
        "bypassed",
        "-",
        Kind::Instance,
        AnswerField::Bypassed,
        "the highest-priority controller that answered or was waited for, where it was not \
         the one applied; `none` otherwise",
    ),
    column(
        "why",
        "-",
        Kind::Name,
        AnswerField::Why,
        "why `bypassed` was not applied: its answer (`late`, `absent`, `refused-...`), or \
         `streak` (valid, but its streak was short of `--takeover-ticks`); `none` with no \
         bypassed controller",
    ),
];

/// Every answer (a [`Fate`]) with its meaning, as the table names them.
pub const ANSWERS: [(Fate, &str); 8] = [
    (Fate::Applied, "its command was applied"),
    (
        Fate::NotChosen,
        "valid and in time, but another controller's was chosen",
    ),
    (
        Fate::Late,
        "it answered after the tick's deadline (realtime) or after the plant had decided the \
         tick (during the next one)",
    ),
    (Fate::Absent, "waited for (present), no answer"),
    (
        Fate::Refused(CommandRefusal::NonFinite),
        "refused: a squared voltage is NaN or infinite",
    ),
    (
        Fate::Refused(CommandRefusal::UnknownAlgorithm(0)),
        "refused: an algorithm code the plant does not know",
    ),
    (
        Fate::PriorityTaken { holder: 0 },
        "ignored: another present controller has its priority",
    ),
    (
        Fate::OtherTick,
        "it answered only another tick than this one and the one before",
    ),
];

/// Every rule as the table names it ([`Decision::rule_name_of`] of the rule and whether the
/// failsafe was applied), with its meaning (the arbiter's module doc).
pub const RULES: [(Rule, bool, &str); 7] = [
    (
        Rule::Kept,
        false,
        "the source answered validly: the controller applied at the previous tick, or before \
         ticks without a valid answer (still present, not refused)",
    ),
    (
        Rule::Settled,
        false,
        "another settled controller took over: the highest priority among those that have \
         answered `--takeover-ticks` ticks in a row (or are the source)",
    ),
    (
        Rule::Grace,
        false,
        "as `settled`, by a controller back within the rejoin grace of its last answer, its \
         streak kept",
    ),
    (
        Rule::Only,
        false,
        "no settled controller answered validly, and one controller did",
    ),
    (
        Rule::Highest,
        false,
        "no settled controller answered validly, and several did: the highest priority",
    ),
    (
        Rule::None,
        false,
        "no valid answer: the last command was held",
    ),
    (
        Rule::None,
        true,
        "no valid answer: the watchdog's failsafe input was applied",
    ),
];

/// The names of the `rule` column.
pub fn rule_names() -> impl Iterator<Item = &'static str> + Clone {
    RULES.iter().map(|&(r, f, _)| Decision::rule_name_of(r, f))
}

/// The cell of `field` in the row of `entry` (`None`: the row of a tick without one).
pub fn cell(d: &Decision, entry: Option<&Entry>, field: AnswerField) -> Cell {
    let bypass = d.bypass();
    let number = |f: fn(&Entry) -> u64| Cell::Count(entry.map_or(0, f));
    match field {
        AnswerField::Time => Cell::Time(crate::Tick(d.tick)),
        AnswerField::Controller => Cell::Instance(entry.map(|e| e.id)),
        AnswerField::Priority => number(|e| e.priority.into()),
        AnswerField::Answer => Cell::Name(entry.map_or("none", |e| e.fate.name())),
        AnswerField::AnswerTick => Cell::Tick(entry.and_then(|e| e.answer_tick)),
        AnswerField::PublishNs => Cell::Nanos(entry.map_or(0, |e| e.publish_ns)),
        AnswerField::ReceiveNs => Cell::Nanos(entry.map_or(0, |e| e.receive_ns)),
        AnswerField::LateNs => Cell::Nanos(match entry {
            Some(e) if e.fate == Fate::Late => d.late_by_ns(e.receive_ns),
            _ => 0,
        }),
        AnswerField::Streak => number(|e| e.streak),
        AnswerField::Away => number(|e| e.away),
        AnswerField::Duplicates => number(|e| e.duplicates.into()),
        AnswerField::Rule => Cell::Name(d.rule_name()),
        AnswerField::Applied => Cell::Instance(d.applied),
        AnswerField::Bypassed => Cell::Instance(bypass.map(|(e, _)| e.id)),
        AnswerField::Why => Cell::Name(bypass.map_or("none", |(_, w)| Why::name(w))),
    }
}

/// Writes the rows of one tick's record, each with its newline.
pub fn write_decision(w: &mut impl Write, d: &Decision) -> io::Result<()> {
    let mut any = false;
    for e in d.entries() {
        columns::write_row(w, &ANSWER_COLUMNS, |f| cell(d, Some(e), f))?;
        w.write_all(b"\n")?;
        any = true;
    }
    if !any {
        columns::write_row(w, &ANSWER_COLUMNS, |f| cell(d, None, f))?;
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// One row of the answer table read back: names as text.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AnswerRow {
    pub tick: u64,
    pub controller: Option<u64>,
    pub priority: u64,
    pub answer: String,
    pub answer_tick: Option<u64>,
    pub publish_ns: u64,
    pub receive_ns: u64,
    pub late_ns: u64,
    pub streak: u64,
    pub away: u64,
    pub duplicates: u64,
    pub rule: String,
    pub applied: Option<u64>,
    pub bypassed: Option<u64>,
    pub why: String,
}

impl AnswerRow {
    /// Sets one column's value from its text; the error says what is wrong with it.
    pub fn set(&mut self, field: AnswerField, text: &str) -> Result<(), String> {
        let count = |t: &str| {
            t.parse::<u64>()
                .map_err(|_| format!("'{t}' is not a whole number"))
        };
        match field {
            AnswerField::Time => self.tick = parse::time(text)?.0,
            AnswerField::Controller => self.controller = parse::instance(text)?,
            AnswerField::Priority => self.priority = count(text)?,
            AnswerField::Answer => self.answer = known(text, answer_names())?,
            AnswerField::AnswerTick => self.answer_tick = parse::tick(text)?,
            AnswerField::PublishNs => self.publish_ns = parse::nanos(text)?,
            AnswerField::ReceiveNs => self.receive_ns = parse::nanos(text)?,
            AnswerField::LateNs => self.late_ns = parse::nanos(text)?,
            AnswerField::Streak => self.streak = count(text)?,
            AnswerField::Away => self.away = count(text)?,
            AnswerField::Duplicates => self.duplicates = count(text)?,
            AnswerField::Rule => self.rule = known(text, rule_names())?,
            AnswerField::Applied => self.applied = parse::instance(text)?,
            AnswerField::Bypassed => self.bypassed = parse::instance(text)?,
            AnswerField::Why => self.why = known(text, why_names())?,
        }
        Ok(())
    }
}

/// The names of the `answer` column: every answer's, and `none`.
pub fn answer_names() -> impl Iterator<Item = &'static str> + Clone {
    ANSWERS.iter().map(|(f, _)| f.name()).chain(["none"])
}

/// The names of the `why` column: the answers a bypassed controller may have, `streak`, and
/// `none`.
pub fn why_names() -> impl Iterator<Item = &'static str> + Clone {
    let late = Why::Late { by_ns: 0 };
    let absent = Why::Absent { away: 0 };
    let refused = [
        CommandRefusal::NonFinite,
        CommandRefusal::UnknownAlgorithm(0),
    ]
    .map(Why::Refused);
    let streak = Why::Streak { n: 0, of: 0 };
    [late, absent, refused[0], refused[1], streak]
        .map(Why::name)
        .into_iter()
        .chain(["none"])
}

fn known(
    text: &str,
    mut names: impl Iterator<Item = &'static str> + Clone,
) -> Result<String, String> {
    if names.clone().any(|n| n == text) {
        return Ok(text.to_string());
    }
    let list: Vec<&str> = names.by_ref().collect();
    Err(format!("'{text}' is not one of {}", list.join(", ")))
}

#[cfg(test)]
mod tests;
