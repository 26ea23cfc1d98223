//! `bench lockstep`: how fast the deterministic loop runs. The same scenario through the three
//! processes in lockstep, once with both ends blocking on iceoryx2 events and once with both
//! ends busy-polling (plant `--wait spin`, controller `--spin`), and through the in-process
//! runner; the real-time factor of each (simulated time over the wall time of the tick loop,
//! from the plant log's own stamps, so process start-up is not counted) and whether each
//! three-process run was bit-identical to the in-process one (it must be: lockstep is
//! deterministic whatever the wait).

use crate::timing::latency::{Latency, histogram, record};
use crate::timing::settings::LoopSettings;
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use hdrhistogram::Histogram;
use plant::core::LogRow;
use plant::realtime::WaitStrategy;
use quad_cosim::{Binaries, CosimConfig, CosimError, Outcome, Session, first_difference};
use quad_sim::runner::{DirectError, RunConfig, run, run_with};
use quad_wire::TickRecord;
use quad_wire::stats::Summary;
use serde::Serialize;
use std::time::{Duration, Instant};

/// What to run.
#[derive(Clone, Debug)]
pub struct LockstepConfig {
    pub bins: Binaries,
    pub algorithm: Algorithm,
    pub scenario: Scenario,
    /// The scenario as `fault-injector` arguments.
    pub injector_args: Vec<String>,
    /// Runs of each mode (the median is reported).
    pub runs: usize,
    /// CPU placement for plant and controller (the waits are set per mode).
    pub plant_cpu: Option<usize>,
    pub controller_cpu: Option<usize>,
    /// Extra controller arguments (L1 tunables).
    pub controller_args: Vec<String>,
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
    /// Every run bit-identical to the in-process runner.
    pub identical: bool,
    /// First tick that differed, in the first run that did.
    pub first_difference_tick: Option<u64>,
    #[serde(skip)]
    pub tick_histogram: Histogram<u64>,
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
        in_process_rt_factor: ticks as f64 / median_ms,
        spin_identical: spin.identical,
        blocking_identical: blocking.identical,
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
    let settings = mode_settings(spin, cfg.plant_cpu, cfg.controller_cpu);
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
        identical: true,
        first_difference_tick: None,
        tick_histogram: histogram(),
    };
    for i in 0..cfg.runs.max(1) {
        let outcome = one_run(cfg, &settings, &format!("lockstep-{name}-{i}"))?;
        let loop_ns = loop_wall_ns(&outcome.rows).ok_or_else(|| LockstepError::Run {
            mode: name.into(),
            what: "the plant logged fewer than two ticks".into(),
        })?;
        r.loop_ms.push(loop_ns as f64 / 1e6);
        r.rt_factors
            .push(outcome.rows.len() as f64 * 1e6 / loop_ns as f64);
        for w in outcome.rows.windows(2) {
            record(
                &mut r.tick_histogram,
                w[1].tick_start_ns - w[0].tick_start_ns,
            );
        }
        let diff = first_difference(&outcome.records(), reference);
        if diff.is_some() && r.identical {
            r.identical = false;
            r.first_difference_tick = diff;
        }
    }
    r.median_rt_factor = median_of(&r.rt_factors);
    r.tick = Latency::of(&r.tick_histogram);
    Ok(r)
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
        cfg.injector_args.clone(),
    );
    c.plant_args = settings.plant_args(false);
    c.controller_args = cfg.controller_args.clone();
    c.controller_args.extend(settings.controller_args());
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

/// The median of `v` (NaN if empty).
pub fn median_of(v: &[f64]) -> f64 {
    Summary::of(v).map_or(f64::NAN, |s| s.median)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_modes_block_or_spin_at_both_ends() {
        let b = mode_settings(false, None, Some(1));
        assert_eq!(b.plant_args(false).join(" "), "--wait sleep");
        assert!(b.controller_args().join(" ").contains("--cpu 1"));
        let s = mode_settings(true, Some(0), Some(1));
        assert_eq!(s.plant_args(false).join(" "), "--wait spin --cpu 0");
        assert_eq!(s.controller_args().join(" "), "--spin --cpu 1");
    }
}
