//! `bench loop`: the timing of the real 1 kHz loop, from the stamps its messages carry (all on
//! CLOCK_MONOTONIC, one clock for every process), beside the machine's own limits measured in
//! the same invocation with the same settings ([`crate::timing::baseline`]).
//!
//! From the plant's log, per tick:
//! - **tick lateness**: tick start minus its absolute deadline `t0 + k * 1 ms`. Every tick has its
//!   own deadline and none is skipped, so a stall shows as a run of late ticks, not as one
//!   sample: the figure is free of coordinated omission by construction;
//! - **loop latency**: state published to its command taken by the plant, over the ticks
//!   answered in time: a missed tick (its answer came late or never) is left out of it, and
//!   of compute and the two deliveries, and counted in [`LoopFigures::latency_excluded`];
//! - **compute**: the controller's time for the answer (the L1 step's jitter inside the loop);
//! - **state delivery** (state published to taken by the controller) and **command delivery**
//!   (end of compute to the command taken by the plant);
//! - **deadline misses**, each attributed to the stage that was late: the one whose time
//!   exceeded its own median (over the ticks answered in time) by the most. The row of a miss
//!   carries the late answer's stamps when it came within the next tick; a miss with no answer
//!   at all is attributed to the tick start if the state itself went out after the deadline,
//!   else counted as `no_answer` (the controller was not running).

use crate::timing::latency::{Latency, histogram, record};
use hdrhistogram::Histogram;
use quad_engine::plant::core::LogRow;
use quad_wire::TICK_PERIOD_NS;
use serde::Serialize;

/// The stage of a tick that made it miss its deadline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The plant started the tick (and published the state) late.
    TickStart,
    /// The state reached the controller late (it was woken late).
    StateDelivery,
    /// The controller took long to compute the answer.
    Compute,
    /// The command was published or taken late after it was computed.
    CommandDelivery,
    /// No answer came within the next tick (the controller was not running).
    NoAnswer,
}

/// Misses by stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct MissesByStage {
    pub tick_start: u64,
    pub state_delivery: u64,
    pub compute: u64,
    pub command_delivery: u64,
    pub no_answer: u64,
}

impl MissesByStage {
    fn add(&mut self, s: Stage) {
        match s {
            Stage::TickStart => self.tick_start += 1,
            Stage::StateDelivery => self.state_delivery += 1,
            Stage::Compute => self.compute += 1,
            Stage::CommandDelivery => self.command_delivery += 1,
            Stage::NoAnswer => self.no_answer += 1,
        }
    }
    pub fn total(&self) -> u64 {
        self.tick_start
            + self.state_delivery
            + self.compute
            + self.command_delivery
            + self.no_answer
    }
}

/// The distributions of one realtime run, ns.
#[derive(Clone, Debug)]
pub struct LoopHistograms {
    pub tick_lateness: Histogram<u64>,
    pub loop_latency: Histogram<u64>,
    pub compute: Histogram<u64>,
    pub state_delivery: Histogram<u64>,
    pub command_delivery: Histogram<u64>,
    pub period: Histogram<u64>,
}

/// The ticks left out of loop latency, compute and the deliveries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Excluded {
    /// Deadline misses: their answer came after the deadline (its stamps describe the miss,
    /// not the loop) or never.
    pub missed_ticks: u64,
    /// Ticks that were not misses but carry no complete answer (no deadline, or no command
    /// stamps: the run's last tick).
    pub unanswered_ticks: u64,
}

impl Excluded {
    pub fn total(&self) -> u64 {
        self.missed_ticks + self.unanswered_ticks
    }
}

/// What the log of a realtime run says about its timing.
#[derive(Clone, Debug)]
pub struct LoopFigures {
    pub ticks: u64,
    /// The ticks left out of [`LoopHistograms::loop_latency`] (and compute, the deliveries).
    pub latency_excluded: Excluded,
    pub deadline_misses: u64,
    pub misses_by_stage: MissesByStage,
    /// Ticks `(tick, stage)` of every miss, in order.
    pub misses: Vec<(u64, Stage)>,
    /// Each tick's deadline, monotonic ns (by tick number).
    pub deadlines: Vec<u64>,
    pub histograms: LoopHistograms,
}

/// The four stage times of a tick that was answered (in time or late), ns.
fn stages(r: &LogRow) -> Option<[u64; 4]> {
    if r.command_receive_ns == 0 || r.tick_deadline_ns == 0 {
        return None;
    }
    let computed = r.state_receive_ns + r.compute_ns;
    Some([
        r.state_publish_ns.saturating_sub(r.tick_deadline_ns),
        r.state_receive_ns.saturating_sub(r.state_publish_ns),
        r.compute_ns,
        r.command_receive_ns.saturating_sub(computed),
    ])
}

/// Reads the timing of a realtime run from the plant's log (rows in tick order).
pub fn loop_figures(rows: &[LogRow]) -> LoopFigures {
    let (h, latency_excluded) = histograms(rows);
    let medians = [
        &h.tick_lateness,
        &h.state_delivery,
        &h.compute,
        &h.command_delivery,
    ]
    .map(|h| h.value_at_quantile(0.5));
    let mut by_stage = MissesByStage::default();
    let mut misses = Vec::new();
    for r in rows.iter().filter(|r| r.miss) {
        let s = attribute(r, &medians);
        by_stage.add(s);
        misses.push((r.tick, s));
    }
    LoopFigures {
        ticks: rows.len() as u64,
        latency_excluded,
        deadline_misses: misses.len() as u64,
        misses_by_stage: by_stage,
        misses,
        deadlines: rows.iter().map(|r| r.tick_deadline_ns).collect(),
        histograms: h,
    }
}

fn histograms(rows: &[LogRow]) -> (LoopHistograms, Excluded) {
    let mut excluded = Excluded::default();
    let mut h = LoopHistograms {
        tick_lateness: histogram(),
        loop_latency: histogram(),
        compute: histogram(),
        state_delivery: histogram(),
        command_delivery: histogram(),
        period: histogram(),
    };
    for w in rows.windows(2) {
        record(
            &mut h.period,
            w[1].tick_start_ns.saturating_sub(w[0].tick_start_ns),
        );
    }
    for r in rows {
        if r.tick_deadline_ns > 0 {
            record(
                &mut h.tick_lateness,
                r.tick_start_ns.saturating_sub(r.tick_deadline_ns),
            );
        }
        if r.miss {
            excluded.missed_ticks += 1;
            continue;
        }
        let Some([_, state, compute, command]) = stages(r) else {
            excluded.unanswered_ticks += 1;
            continue;
        };
        record(
            &mut h.loop_latency,
            r.command_receive_ns.saturating_sub(r.state_publish_ns),
        );
        record(&mut h.state_delivery, state);
        record(&mut h.compute, compute);
        record(&mut h.command_delivery, command);
    }
    (h, excluded)
}

/// The stage of a missed tick that exceeded its median by the most.
fn attribute(r: &LogRow, medians: &[u64; 4]) -> Stage {
    const ORDER: [Stage; 4] = [
        Stage::TickStart,
        Stage::StateDelivery,
        Stage::Compute,
        Stage::CommandDelivery,
    ];
    let Some(times) = stages(r) else {
        let next_deadline = r.tick_deadline_ns + TICK_PERIOD_NS;
        return if r.tick_deadline_ns > 0 && r.state_publish_ns >= next_deadline {
            Stage::TickStart
        } else {
            Stage::NoAnswer
        };
    };
    let excess = |i: usize| times[i] as i64 - medians[i] as i64;
    let worst = (0..4).max_by_key(|&i| excess(i)).unwrap_or(0);
    ORDER[worst]
}

/// A loop figure beside the limit it is measured against.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Comparison {
    pub figure: &'static str,
    pub value_ns: u64,
    pub limit: &'static str,
    pub limit_ns: u64,
    /// `value / limit`.
    pub ratio: f64,
    /// The target for the ratio (at most).
    pub target: f64,
}

impl Comparison {
    pub fn new(
        figure: &'static str,
        value_ns: u64,
        limit: &'static str,
        limit_ns: u64,
        target: f64,
    ) -> Self {
        Self {
            figure,
            value_ns,
            limit,
            limit_ns,
            ratio: value_ns as f64 / limit_ns.max(1) as f64,
            target,
        }
    }
    pub fn met(&self) -> bool {
        self.ratio <= self.target
    }
}

/// The loop's figures beside the machine's limits: loop latency p50 against ping-pong p50 plus
/// compute p50 (target 1.5x), tick lateness p99 against the timer's p99 (measured under the loop's conditions) (target 1.2x).
pub fn compare(loop_: &LoopFigures, timer: &Latency, ipc: &Latency) -> Vec<Comparison> {
    let lat = Latency::of(&loop_.histograms.loop_latency);
    let compute = Latency::of(&loop_.histograms.compute);
    let late = Latency::of(&loop_.histograms.tick_lateness);
    vec![
        Comparison::new(
            "loop latency p50",
            lat.p50_ns,
            "ping-pong p50 + compute p50",
            ipc.p50_ns + compute.p50_ns,
            1.5,
        ),
        Comparison::new(
            "loop latency p99",
            lat.p99_ns,
            "ping-pong p99 + compute p99",
            ipc.p99_ns + compute.p99_ns,
            f64::INFINITY,
        ),
        Comparison::new(
            "tick lateness p50",
            late.p50_ns,
            "timer p50",
            timer.p50_ns,
            f64::INFINITY,
        ),
        Comparison::new(
            "tick lateness p99",
            late.p99_ns,
            "timer p99",
            timer.p99_ns,
            1.2,
        ),
        Comparison::new(
            "tick lateness p99.9",
            late.p999_ns,
            "timer p99.9",
            timer.p999_ns,
            f64::INFINITY,
        ),
        Comparison::new(
            "tick lateness max",
            late.max_ns,
            "timer max",
            timer.max_ns,
            f64::INFINITY,
        ),
    ]
}

/// How many of the timer baseline's wake-ups were later than `budget_ns`: the misses the machine
/// alone would cause to a loop whose answer takes `1 ms - budget_ns`.
pub fn excursions(timer: &Histogram<u64>, budget_ns: u64) -> u64 {
    timer.count_between(budget_ns.saturating_add(1), u64::MAX)
}

/// A realtime run of the three processes for `bench loop`.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    pub bins: quad_cosim::Binaries,
    pub algorithm: quad_engine::control::Algorithm,
    /// The scenario the fault injector sends (its duration is the run's).
    pub scenario: quad_engine::scenario::Scenario,
    pub settings: crate::timing::settings::LoopSettings,
    /// The controller's L1 tunables.
    pub l1: quad_cli::l1::L1Args,
    /// Give up after this long.
    pub timeout: std::time::Duration,
}

/// Runs the three processes on the realtime clock and reads their timing from the plant log.
pub fn run_loop(cfg: &LoopConfig) -> Result<(LoopFigures, quad_cosim::Outcome), LoopError> {
    use quad_cosim::{CosimConfig, Session, unique_domain};
    let mut c = CosimConfig::new(
        cfg.bins.clone(),
        &unique_domain("bench-loop"),
        cfg.algorithm,
        cfg.scenario.clone(),
    );
    c.plant.clock = plant::args::ClockKind::Realtime;
    c.controller.l1 = cfg.l1;
    cfg.settings.apply_to(&mut c);
    let outcome = Session::start(c)?.finish(cfg.timeout)?;
    if let Some(what) = outcome.failure() {
        return Err(LoopError::Process(what));
    }
    Ok((loop_figures(&outcome.rows), outcome))
}

/// Why `bench loop` could not finish.
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    #[error(transparent)]
    Cosim(#[from] quad_cosim::CosimError),
    /// A process did not exit successfully (its name, how it ended, its output).
    #[error("{0}")]
    Process(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(k: u64, late: u64, state: u64, compute: u64, command: u64, miss: bool) -> LogRow {
        let deadline = 1_000_000_000 + quad_wire::Tick(k).nanos();
        let publish = deadline + late;
        let receive = publish + state;
        let mut r = LogRow {
            tick: k,
            controller_id: Some(1),
            command_tick: Some(k),
            miss,
            tick_start_ns: publish,
            state_publish_ns: publish,
            tick_deadline_ns: deadline,
            state_receive_ns: receive,
            command_publish_ns: receive + compute,
            command_receive_ns: (receive + compute).saturating_add(command),
            compute_ns: compute,
            ..Default::default()
        };
        if command == u64::MAX {
            (
                r.state_receive_ns,
                r.command_publish_ns,
                r.command_receive_ns,
                r.compute_ns,
            ) = (0, 0, 0, 0);
        }
        r
    }

    #[test]
    fn each_miss_goes_to_the_stage_that_was_late() {
        let mut rows: Vec<LogRow> = (0..100)
            .map(|k| row(k, 10_000, 20_000, 500, 5_000, false))
            .collect();
        rows[10] = row(10, 1_200_000, 20_000, 500, 5_000, true);
        rows[20] = row(20, 10_000, 1_500_000, 500, 5_000, true);
        rows[30] = row(30, 10_000, 20_000, 1_100_000, 5_000, true);
        rows[40] = row(40, 10_000, 20_000, 500, 2_000_000, true);
        rows[50] = row(50, 10_000, 0, 0, u64::MAX, true);
        rows[60] = row(60, 1_500_000, 0, 0, u64::MAX, true);
        let f = loop_figures(&rows);
        assert_eq!(f.deadline_misses, 6);
        assert_eq!(
            f.misses_by_stage,
            MissesByStage {
                tick_start: 2,
                state_delivery: 1,
                compute: 1,
                command_delivery: 1,
                no_answer: 1
            }
        );
        assert_eq!(f.misses[0], (10, Stage::TickStart));
        let lat = Latency::of(&f.histograms.loop_latency);
        assert_eq!(lat.samples, 94);
        assert_eq!(
            f.latency_excluded,
            Excluded {
                missed_ticks: 6,
                unanswered_ticks: 0
            }
        );
        assert!((lat.p50_ns as f64 - 25_500.0).abs() < 50.0, "{lat:?}");
        assert_eq!(Latency::of(&f.histograms.tick_lateness).samples, 100);
    }

    #[test]
    fn ticks_without_a_complete_answer_are_counted_as_excluded() {
        let mut rows: Vec<LogRow> = (0..10)
            .map(|k| row(k, 10_000, 20_000, 500, 5_000, false))
            .collect();
        // The last tick of a run: no answer stamps, not a miss.
        rows[9] = row(9, 10_000, 0, 0, u64::MAX, false);
        rows[4] = row(4, 10_000, 0, 0, u64::MAX, true);
        let f = loop_figures(&rows);
        assert_eq!(
            f.latency_excluded,
            Excluded {
                missed_ticks: 1,
                unanswered_ticks: 1
            }
        );
        assert_eq!(f.latency_excluded.total(), 2);
        assert_eq!(f.histograms.loop_latency.len(), 8);
    }

    #[test]
    fn ratios_and_excursions() {
        let c = Comparison::new("x", 150, "y", 100, 1.2);
        assert!((c.ratio - 1.5).abs() < 1e-12 && !c.met());
        let mut h = histogram();
        for ns in [10, 100, 1_000, 10_000] {
            record(&mut h, ns);
        }
        assert_eq!(excursions(&h, 500), 2);
    }
}
