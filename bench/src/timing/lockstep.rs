//! `bench lockstep`: how fast the deterministic loop runs. The same scenario through the three
//! processes in lockstep, once with both ends blocking on iceoryx2 events and once with both
//! ends busy-polling (plant `--wait spin`, controller `--spin`), and through the in-process
//! runner; the real-time factor of each (simulated time over the wall time of the tick loop,
//! from the plant log's own stamps, so process start-up is not counted) and whether each
//! three-process run was bit-identical to the in-process one (it must be: lockstep is
//! deterministic whatever the wait).
//!
//! Beside each three-process mode, in the same invocation: its limit, the raw iceoryx2 round
//! trip measured after each of its runs with [`crate::timing::baseline::ping_pong`] (the loop's
//! messages against the `ipc-echo` binary, back to back as the lockstep loop runs, the pinger
//! on the plant's CPU waiting as the plant does, the echo on the controller's CPU waiting as
//! the controller does), and where a tick's time went, from the log's stamps ([`TickStages`]).

use crate::timing::baseline::{
    BaselineError, ECHO_EXE, Pacing, PingPongConfig, PingPongResult, Placement, ping_pong,
};
use crate::timing::latency::{Latency, histogram, record};
use crate::timing::settings::LoopSettings;
use hdrhistogram::Histogram;
use plant::realtime::WaitStrategy;
use quad_cosim::{Binaries, CosimConfig, CosimError, Outcome, Session, first_difference};
use quad_engine::TickRecord;
use quad_engine::control::{Algorithm, Design};
use quad_engine::plant::core::LogRow;
use quad_engine::scenario::Scenario;
use quad_engine::sim::runner::{DirectError, RunConfig, run, run_with};
use quad_engine::stats::Summary;
use quad_wire::Tick;
use serde::Serialize;
use std::path::Path;
use std::time::{Duration, Instant};

/// What to run.
#[derive(Clone, Debug)]
pub struct LockstepConfig {
    pub bins: Binaries,
    pub algorithm: Algorithm,
    /// What the fault injector sends, and the in-process runs run.
    pub scenario: Scenario,
    /// Runs of each mode (the median is reported).
    pub runs: usize,
    /// CPU placement for plant and controller (the waits are set per mode).
    pub plant_cpu: Option<usize>,
    pub controller_cpu: Option<usize>,
    /// The blocking mode with both processes on this CPU (instead of `plant_cpu` and
    /// `controller_cpu`): blocking, they take turns, so one CPU serves both and no message
    /// needs a wake-up of another CPU (on this VM ~25 us each, see the README).
    pub blocking_cpu: Option<usize>,
    /// The controller's L1 tunables.
    pub l1: quad_cli::l1::L1Args,
}

/// One three-process mode, over its runs.
#[derive(Clone, Debug, Serialize)]
pub struct ModeResult {
    pub mode: String,
    /// The settings, in words.
    pub config: String,
    /// Real-time factor of each run.
    pub rt_factors: Vec<f64>,
    pub median_rt_factor: f64,
    /// Wall time of the tick loop of each run, ms.
    pub loop_ms: Vec<f64>,
    /// Tick period (tick start to tick start) over all runs, ns.
    pub tick: Latency,
    /// The mode's limit: the raw iceoryx2 round trip in the same settings, measured after
    /// each run (as many round trips as the run has ticks), ns.
    pub round_trip: Latency,
    /// Tick p50 over round trip p50 (target for blocking: at most [`BLOCKING_TARGET`]).
    pub tick_over_round_trip: f64,
    /// How the round trips were measured: the pinger's placement and the echo's own line.
    pub baseline: String,
    /// Where a tick's time went, from the plant log's stamps, over all runs.
    pub stages: TickStages,
    /// Every run bit-identical to the in-process runner.
    pub identical: bool,
    /// First tick that differed, in the first run that did.
    pub first_difference_tick: Option<u64>,
    #[serde(skip)]
    pub tick_histogram: Histogram<u64>,
    #[serde(skip)]
    pub round_trip_histogram: Histogram<u64>,
}

/// The target of the blocking mode: tick p50 at most this many times its round trip p50.
pub const BLOCKING_TARGET: f64 = 1.5;

/// A lockstep tick, stage by stage, ns (each from the log's CLOCK_MONOTONIC stamps, summed
/// they make the tick period): the plant from its tick start to the state published, the
/// state's delivery to the controller, the controller from the state taken to its command
/// published (its compute included), the command's delivery to the plant, and the plant from
/// the command taken to the next tick start (the model step, the log row).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TickStages {
    pub plant_before_publish: Latency,
    pub state_delivery: Latency,
    pub controller: Latency,
    pub command_delivery: Latency,
    pub plant_after_command: Latency,
}

/// The stage histograms of [`TickStages`], in its field order.
#[derive(Clone, Debug)]
struct StageHistograms([Histogram<u64>; 5]);

impl StageHistograms {
    fn new() -> Self {
        Self(std::array::from_fn(|_| histogram()))
    }

    /// Records the stages of every tick of `rows` that has a successor and an answer.
    fn add(&mut self, rows: &[LogRow]) {
        for w in rows.windows(2) {
            let (r, next) = (&w[0], &w[1]);
            if r.command_receive_ns == 0 || r.state_receive_ns == 0 {
                continue;
            }
            let stages = [
                r.state_publish_ns.saturating_sub(r.tick_start_ns),
                r.state_receive_ns.saturating_sub(r.state_publish_ns),
                r.command_publish_ns.saturating_sub(r.state_receive_ns),
                r.command_receive_ns.saturating_sub(r.command_publish_ns),
                next.tick_start_ns.saturating_sub(r.command_receive_ns),
            ];
            for (h, ns) in self.0.iter_mut().zip(stages) {
                record(h, ns);
            }
        }
    }

    fn summary(&self) -> TickStages {
        let [a, b, c, d, e] = self.0.each_ref().map(Latency::of);
        TickStages {
            plant_before_publish: a,
            state_delivery: b,
            controller: c,
            command_delivery: d,
            plant_after_command: e,
        }
    }
}

/// The `bench lockstep` result.
#[derive(Clone, Debug, Serialize)]
pub struct LockstepReport {
    pub controller: String,
    pub scenario: String,
    pub ticks: u64,
    pub spin_rt_factor: f64,
    pub blocking_rt_factor: f64,
    pub in_process_rt_factor: f64,
    pub spin_identical: bool,
    pub blocking_identical: bool,
    /// Each mode's raw iceoryx2 round trip (its [`ModeResult::round_trip`]), with the keys of
    /// every timing summary, beside the tick figures (`blocking.tick`, `spin.tick`).
    pub blocking_baseline: Latency,
    pub spin_baseline: Latency,
    /// Wall time of each in-process run, ms.
    pub in_process_ms: Vec<f64>,
    pub spin: ModeResult,
    pub blocking: ModeResult,
}

/// Why `bench lockstep` could not finish.
#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    #[error(transparent)]
    Cosim(#[from] CosimError),
    #[error(transparent)]
    InProcess(#[from] DirectError),
    #[error("the {mode} run failed: {what}")]
    Run { mode: String, what: String },
    #[error("the {mode} ping-pong baseline failed: {source}")]
    Baseline {
        mode: String,
        source: Box<BaselineError>,
    },
}

/// Runs the in-process runner and both three-process modes.
pub fn lockstep(design: &Design, cfg: &LockstepConfig) -> Result<LockstepReport, LockstepError> {
    let runs = cfg.runs.max(1);
    let (reference, in_process_ms) = time_in_process(design, cfg, runs.max(5))?;
    let blocking = mode(cfg, "blocking", false, &reference)?;
    let spin = mode(cfg, "spinning", true, &reference)?;
    let ticks = cfg.scenario.duration_ticks;
    let median_ms = median_of(&in_process_ms);
    Ok(LockstepReport {
        controller: cfg.algorithm.name().into(),
        scenario: cfg.scenario.name.clone(),
        ticks,
        spin_rt_factor: spin.median_rt_factor,
        blocking_rt_factor: blocking.median_rt_factor,
        in_process_rt_factor: real_time_factor(ticks, median_ms / 1e3),
        spin_identical: spin.identical,
        blocking_identical: blocking.identical,
        blocking_baseline: blocking.round_trip,
        spin_baseline: spin.round_trip,
        in_process_ms,
        spin,
        blocking,
    })
}

/// The in-process records, and the wall time of each of `runs` runs, ms.
fn time_in_process(
    design: &Design,
    cfg: &LockstepConfig,
    runs: usize,
) -> Result<(Vec<TickRecord>, Vec<f64>), DirectError> {
    let run_cfg = RunConfig::new(cfg.algorithm);
    let records = run(design, &cfg.scenario, &run_cfg)?;
    let mut times = Vec::with_capacity(runs);
    let mut sink = 0.0;
    for _ in 0..runs {
        let t0 = Instant::now();
        run_with(design, &cfg.scenario, &run_cfg, |r| sink += r.x[8])?;
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    std::hint::black_box(sink);
    Ok((records, times))
}

/// The CPUs of plant and controller in one mode: [`LockstepConfig::blocking_cpu`] for both in
/// the blocking mode where given, else `plant_cpu` and `controller_cpu`.
pub fn mode_cpus(cfg: &LockstepConfig, spin: bool) -> (Option<usize>, Option<usize>) {
    match cfg.blocking_cpu {
        Some(cpu) if !spin => (Some(cpu), Some(cpu)),
        _ => (cfg.plant_cpu, cfg.controller_cpu),
    }
}

/// The settings of one mode: both ends block, or both busy-poll.
pub fn mode_settings(
    spin: bool,
    plant_cpu: Option<usize>,
    controller_cpu: Option<usize>,
) -> LoopSettings {
    LoopSettings {
        plant_wait: if spin {
            WaitStrategy::Spin
        } else {
            WaitStrategy::Sleep
        },
        controller_spin: spin,
        plant_cpu,
        controller_cpu,
        ..LoopSettings::default()
    }
}

fn mode(
    cfg: &LockstepConfig,
    name: &str,
    spin: bool,
    reference: &[TickRecord],
) -> Result<ModeResult, LockstepError> {
    let (plant_cpu, controller_cpu) = mode_cpus(cfg, spin);
    let settings = mode_settings(spin, plant_cpu, controller_cpu);
    settings.check(false).map_err(|e| LockstepError::Run {
        mode: name.into(),
        what: e.to_string(),
    })?;
    let mut r = ModeResult {
        mode: name.into(),
        config: settings.describe(false),
        rt_factors: Vec::new(),
        median_rt_factor: 0.0,
        loop_ms: Vec::new(),
        tick: Latency::of(&histogram()),
        round_trip: Latency::of(&histogram()),
        tick_over_round_trip: f64::NAN,
        baseline: String::new(),
        stages: StageHistograms::new().summary(),
        identical: true,
        first_difference_tick: None,
        tick_histogram: histogram(),
        round_trip_histogram: histogram(),
    };
    let mut stages = StageHistograms::new();
    let echo = cfg.bins.dir.join(ECHO_EXE);
    for i in 0..cfg.runs.max(1) {
        let outcome = one_run(cfg, &settings, &format!("lockstep-{name}-{i}"))?;
        r.add_run(&outcome, reference)?;
        stages.add(&outcome.rows);
        let ticks = (outcome.rows.len() as u64).max(1);
        let pp = ping_pong(&baseline_config(&settings, ticks, &echo)).map_err(|source| {
            LockstepError::Baseline {
                mode: name.into(),
                source: Box::new(source),
            }
        })?;
        r.add_baseline(&pp);
    }
    r.median_rt_factor = median_of(&r.rt_factors);
    r.tick = Latency::of(&r.tick_histogram);
    r.round_trip = Latency::of(&r.round_trip_histogram);
    r.tick_over_round_trip = r.tick.p50_ns as f64 / r.round_trip.p50_ns.max(1) as f64;
    r.stages = stages.summary();
    Ok(r)
}

impl ModeResult {
    /// Adds one three-process run: its real-time factor, tick periods and bit-identity.
    fn add_run(
        &mut self,
        outcome: &Outcome,
        reference: &[TickRecord],
    ) -> Result<(), LockstepError> {
        let rows = &outcome.rows;
        let loop_ns = loop_wall_ns(rows).ok_or_else(|| LockstepError::Run {
            mode: self.mode.clone(),
            what: "the plant logged fewer than two ticks".into(),
        })?;
        self.loop_ms.push(loop_ns as f64 / 1e6);
        self.rt_factors
            .push(real_time_factor(rows.len() as u64, loop_ns as f64 / 1e9));
        for w in rows.windows(2) {
            record(
                &mut self.tick_histogram,
                w[1].tick_start_ns.saturating_sub(w[0].tick_start_ns),
            );
        }
        let diff = first_difference(&outcome.records(), reference);
        if diff.is_some() && self.identical {
            self.identical = false;
            self.first_difference_tick = diff;
        }
        Ok(())
    }

    /// Adds one ping-pong baseline's round trips (and says how it ran).
    fn add_baseline(&mut self, pp: &PingPongResult) {
        // Both histograms have the same bounds, so adding cannot fail.
        let _ = self.round_trip_histogram.add(&pp.round_trip);
        self.baseline = format!(
            "ping-pong back to back: pinger {}; {}",
            pp.pinger_placement, pp.echo_report
        );
    }
}

/// The ping-pong baseline of a mode with `settings`: back to back as the lockstep loop, the
/// pinger (the plant's stand-in) on the plant's CPU, blocking on the command event or
/// busy-polling as the plant does, the `ipc-echo` at `echo` (the controller's stand-in) on the
/// controller's CPU, blocking or busy-polling as the controller does; `round_trips` of them.
pub fn baseline_config(settings: &LoopSettings, round_trips: u64, echo: &Path) -> PingPongConfig {
    let wait = if settings.plant_spins() {
        WaitStrategy::Spin
    } else {
        WaitStrategy::Sleep
    };
    let mut p = PingPongConfig::new(wait, round_trips);
    p.pacing = Pacing::BackToBack;
    p.pinger.cpu = settings.plant_cpu;
    p.echo = Placement {
        fifo: settings.controller_fifo,
        cpu: settings.controller_cpu,
        mlockall: false,
    };
    p.echo_spin = settings.controller_spin;
    p.echo_exe = Some(echo.to_path_buf());
    p
}

/// One three-process lockstep run with `settings`.
fn one_run(
    cfg: &LockstepConfig,
    settings: &LoopSettings,
    label: &str,
) -> Result<Outcome, LockstepError> {
    let mut c = CosimConfig::new(
        cfg.bins.clone(),
        &quad_cosim::unique_domain(label),
        cfg.algorithm,
        cfg.scenario.clone(),
    );
    c.controller.l1 = cfg.l1;
    settings.apply_to(&mut c);
    let outcome = Session::start(c)?.finish(Duration::from_secs(300))?;
    match outcome.failure() {
        Some(what) => Err(LockstepError::Run {
            mode: label.into(),
            what,
        }),
        None => Ok(outcome),
    }
}

/// Wall time of the tick loop: first tick start to the last command taken, ns.
pub fn loop_wall_ns(rows: &[LogRow]) -> Option<u64> {
    let (first, last) = (rows.first()?, rows.last()?);
    let end = last.command_receive_ns.max(last.tick_start_ns);
    (rows.len() >= 2 && end > first.tick_start_ns).then(|| end - first.tick_start_ns)
}

/// The real-time factor of a run of `ticks` ticks that took `wall_s` seconds of wall time: its
/// simulated time over its wall time.
pub fn real_time_factor(ticks: u64, wall_s: f64) -> f64 {
    Tick(ticks).seconds() / wall_s
}

/// The median of `v` (NaN if empty).
pub fn median_of(v: &[f64]) -> f64 {
    Summary::of(v).map_or(f64::NAN, |s| s.median)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lockstep row: tick `k` starting at `start`, then the five stages (ns) in order.
    fn row(k: u64, start: u64, [pre, out, ctl, back]: [u64; 4]) -> LogRow {
        LogRow {
            tick: k,
            controller_id: Some(1),
            command_tick: Some(k),
            tick_start_ns: start,
            state_publish_ns: start + pre,
            state_receive_ns: start + pre + out,
            command_publish_ns: start + pre + out + ctl,
            command_receive_ns: start + pre + out + ctl + back,
            compute_ns: ctl / 2,
            ..Default::default()
        }
    }

    #[test]
    fn a_tick_is_split_into_its_five_stages() {
        // Ticks 10 us apart: 100 ns to the state, 4 us out, 300 ns controller, 5 us back,
        // and the remaining 600 ns after the command.
        let rows: Vec<LogRow> = (0..50)
            .map(|k| {
                row(
                    k,
                    quad_wire::TICK_PERIOD_NS + k * 10_000,
                    [100, 4_000, 300, 5_000],
                )
            })
            .collect();
        let mut h = StageHistograms::new();
        h.add(&rows);
        let s = h.summary();
        let p50 = [
            s.plant_before_publish,
            s.state_delivery,
            s.controller,
            s.command_delivery,
            s.plant_after_command,
        ]
        .map(|l| (l.samples, l.p50_ns));
        // The last row has no successor, so 49 ticks; HdrHistogram's p50 is within 0.1 %.
        assert_eq!(p50.map(|(n, _)| n), [49; 5], "{s:?}");
        for (got, want) in p50
            .map(|(_, v)| v)
            .into_iter()
            .zip([100, 4_000, 300, 5_000, 600])
        {
            assert!(got.abs_diff(want) <= want / 500, "{got} vs {want}: {s:?}");
        }
        // A tick with no answer stamps is left out.
        let mut gap = rows.clone();
        gap[10].command_receive_ns = 0;
        let mut h = StageHistograms::new();
        h.add(&gap);
        assert_eq!(h.summary().state_delivery.samples, 48);
    }

    #[test]
    fn the_blocking_cpu_puts_both_processes_of_the_blocking_mode_there() {
        let mut cfg = LockstepConfig {
            bins: Binaries {
                dir: "/opt/bench".into(),
            },
            algorithm: Algorithm::L1,
            scenario: Scenario::hover_fault(1, 0.4, 1.0, 1.0).unwrap(),
            runs: 1,
            plant_cpu: Some(0),
            controller_cpu: Some(1),
            blocking_cpu: None,
            l1: quad_cli::l1::L1Args::default(),
        };
        assert_eq!(mode_cpus(&cfg, false), (Some(0), Some(1)));
        cfg.blocking_cpu = Some(1);
        assert_eq!(mode_cpus(&cfg, false), (Some(1), Some(1)));
        // The spinning mode keeps its own CPUs: two spinners on one CPU cannot work.
        assert_eq!(mode_cpus(&cfg, true), (Some(0), Some(1)));
    }

    #[test]
    fn each_mode_is_measured_against_a_round_trip_in_its_own_settings() {
        let echo = Path::new("/opt/bench/ipc-echo");
        let b = baseline_config(&mode_settings(false, Some(1), Some(1)), 500, echo);
        assert_eq!(
            (b.wait, b.pacing, b.echo_spin, b.round_trips),
            (WaitStrategy::Sleep, Pacing::BackToBack, false, 500)
        );
        assert_eq!(
            (b.pinger.cpu, b.echo.cpu, b.pinger.fifo),
            (Some(1), Some(1), None)
        );
        assert_eq!(b.echo_exe.as_deref(), Some(echo));
        let s = baseline_config(&mode_settings(true, Some(0), Some(1)), 7, echo);
        assert_eq!(
            (s.wait, s.pacing, s.echo_spin, s.pinger.cpu, s.echo.cpu),
            (
                WaitStrategy::Spin,
                Pacing::BackToBack,
                true,
                Some(0),
                Some(1)
            )
        );
    }

    #[test]
    fn the_two_modes_block_or_spin_at_both_ends() {
        use plant::args::{ClockKind, PlantArgs};
        let applied = |s: &LoopSettings| {
            let mut plant = PlantArgs::new("d", ClockKind::Lockstep);
            let mut controller = controller::args::RunArgs::new("d", Algorithm::L1);
            s.apply(&mut plant, &mut controller);
            (plant.wait, plant.cpu, controller.spin, controller.cpu)
        };
        let b = mode_settings(false, None, Some(1));
        assert_eq!(applied(&b), (WaitStrategy::Sleep, None, false, Some(1)));
        let s = mode_settings(true, Some(0), Some(1));
        assert_eq!(applied(&s), (WaitStrategy::Spin, Some(0), true, Some(1)));
    }
}
