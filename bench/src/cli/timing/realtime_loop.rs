//! `bench loop`: the realtime loop of the three processes between the two halves of the timer
//! baseline, then the ping-pong, with a canary on each CPU throughout; [`report`] turns what
//! was measured into `--json` and the human table.

mod report;

use crate::timing::baseline::{
    ECHO_EXE, Pacing, PingPongConfig, PingPongResult, Placement, ping_pong,
};
use crate::timing::canary::{Canary, CanaryConfig, Stalls};
use crate::timing::latency::save_hgrm;
use crate::timing::loop_timing::{LoopConfig, LoopFigures, run_loop};
use crate::timing::settings::LoopSettings;
use anyhow::Result;
use hdrhistogram::Histogram;
use quad_cli::l1::L1Args;
use quad_cosim::Binaries;
use quad_engine::control::Algorithm;
use quad_wire::ipc::monotonic_ns;
use std::path::{Path, PathBuf};

/// `bench loop`: the realtime loop and the machine's limits, in one invocation.
#[derive(clap::Args)]
pub struct LoopArgs {
    /// Seconds of realtime loop (and of each baseline).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Control algorithm.
    #[arg(long, default_value = "l1")]
    controller: Algorithm,
    /// Faulty rotor (1-4) of the scenario (a hover fault, so that L1 adapts).
    #[arg(long, default_value_t = 1)]
    rotor: usize,
    /// Fraction of thrust left on the faulty rotor, in (0, 1].
    #[arg(long, default_value_t = 0.5)]
    delta: f64,
    /// Fault time, s.
    #[arg(long, default_value_t = 1.0)]
    at: f64,
    #[command(flatten)]
    rt: crate::cli::RtArgs,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
    /// Write every distribution as an HdrHistogram .hgrm file here (us).
    #[arg(long)]
    hgrm: Option<PathBuf>,
    #[command(flatten)]
    l1: L1Args,
}

pub fn cmd_loop(a: LoopArgs) -> Result<()> {
    if !(a.seconds.is_finite() && a.seconds >= 0.1 && a.seconds <= 3600.0) {
        anyhow::bail!("--seconds must be between 0.1 and 3600, got {}", a.seconds);
    }
    let settings = a.rt.settings()?;
    crate::cli::checked(&settings, true)?;
    // Held for the whole invocation, so the timer and ping-pong baselines idle as the loop does.
    let _idle_polling = if settings.poll_idle {
        let (held, said) = quad_wire::ipc::rt::poll_idle()?;
        eprintln!("bench loop: {said}, baselines included");
        Some(held)
    } else {
        None
    };
    let scenario = quad_engine::scenario::Scenario::hover_fault(a.rotor, a.delta, a.at, a.seconds)?;
    let cfg = LoopConfig {
        bins: Binaries::next_to_current_exe()?,
        algorithm: a.controller,
        scenario: scenario.clone(),
        settings: settings.clone(),
        l1: a.l1,
        timeout: std::time::Duration::from_secs_f64(a.seconds * 3.0 + 60.0),
    };
    if !a.json {
        eprintln!(
            "bench loop: the timer baseline for {} s, then the {} s realtime loop, then the timer again for {} s, then the ping-pong for {} s, canaries running throughout ({})",
            a.seconds / 2.0,
            a.seconds,
            a.seconds / 2.0,
            a.seconds,
            settings.describe(true)
        );
    }
    let m = measure_loop(&cfg, &settings, scenario.duration_ticks)?;
    let report = report::loop_report(&a, &scenario.name, &settings, &m);
    if let Some(dir) = &a.hgrm {
        save_loop_hgrm(dir, &m.figures, &m.timer, &m.ipc.round_trip)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report::loop_markdown(&report));
    }
    Ok(())
}

/// What one `bench loop` measured: the loop, and its limits under its conditions.
struct LoopMeasured {
    figures: LoopFigures,
    /// The timer baseline, both halves (before and after the loop) together.
    timer: Histogram<u64>,
    timer_placement: String,
    timer_echo: String,
    /// Monotonic spans of the timer's two halves.
    timer_spans: [(u64, u64); 2],
    ipc: PingPongResult,
    /// What each CPU's canary saw over the whole invocation.
    stalls: Vec<Stalls>,
}

/// How the timer baseline is measured, in words (in the output beside its figures).
const TIMER_CONDITIONS: &str = "interleaved with the loop (half before it, half after), the canaries running, an ipc-echo answering a state each tick at the controller's wait, priority and CPU";

/// The canaries start first and stop last; in between: the timer's first half, the loop, the
/// timer's second half and the ping-pong.
fn measure_loop(cfg: &LoopConfig, s: &LoopSettings, ticks: u64) -> Result<LoopMeasured> {
    let canaries = canary_configs()
        .into_iter()
        .map(Canary::start)
        .collect::<Result<Vec<_>, _>>()?;
    let measured = measure_under_canaries(cfg, s, ticks);
    let stalls: Vec<Stalls> = canaries.into_iter().map(Canary::stop).collect();
    let mut m = measured?;
    m.stalls = stalls;
    Ok(m)
}

fn measure_under_canaries(cfg: &LoopConfig, s: &LoopSettings, ticks: u64) -> Result<LoopMeasured> {
    let echo = cfg.bins.dir.join(ECHO_EXE);
    let t0 = monotonic_ns();
    let first = ping_pong(&pinger_config(s, ticks / 2, Pacing::TimerOnly, &echo))?;
    let t1 = monotonic_ns();
    let (figures, _) = run_loop(cfg)?;
    let t2 = monotonic_ns();
    let second = ping_pong(&pinger_config(
        s,
        ticks - ticks / 2,
        Pacing::TimerOnly,
        &echo,
    ))?;
    let t3 = monotonic_ns();
    let ipc = ping_pong(&pinger_config(s, ticks, Pacing::Deadlines, &echo))?;
    let mut timer = first.publish_lateness;
    timer.add(&second.publish_lateness)?;
    Ok(LoopMeasured {
        figures,
        timer,
        timer_placement: first.pinger_placement.to_string(),
        timer_echo: first.echo_report,
        timer_spans: [(t0, t1), (t2, t3)],
        ipc,
        stalls: Vec::new(),
    })
}

/// One canary per CPU, at SCHED_FIFO 99: it sleeps almost all the time, and nothing of the loop
/// (at most FIFO 80) can preempt it, so a late wake-up is the CPU taken away by the VM's host,
/// or held by this kernel (RT throttling, non-preemptible kernel code: each stall says which,
/// `timing::canary`).
fn canary_configs() -> Vec<CanaryConfig> {
    quad_wire::ipc::rt::allowed_cpus()
        .into_iter()
        .take(8)
        .map(|cpu| CanaryConfig {
            placement: placement(Some(99), Some(cpu), false),
            ..CanaryConfig::default()
        })
        .collect()
}

fn placement(fifo: Option<i32>, cpu: Option<usize>, mlockall: bool) -> Placement {
    Placement {
        fifo,
        cpu,
        mlockall,
    }
}

/// The pinger placed and waiting as the plant (wait strategy, priority, CPU, mlockall), the
/// echo at `echo` as the controller: `Deadlines`, the raw ping-pong; `TimerOnly`, the timer
/// baseline with the echo woken each tick.
fn pinger_config(s: &LoopSettings, ticks: u64, pacing: Pacing, echo: &Path) -> PingPongConfig {
    let mut p = PingPongConfig::new(s.plant_wait, ticks);
    p.pacing = pacing;
    p.spin_margin_ns = s.spin_margin_us * 1000;
    p.pinger = placement(s.plant_fifo, s.plant_cpu, s.mlockall);
    p.echo = placement(s.controller_fifo, s.controller_cpu, false);
    p.echo_spin = s.controller_spin;
    p.echo_exe = Some(echo.to_path_buf());
    p
}

fn save_loop_hgrm(
    dir: &std::path::Path,
    f: &LoopFigures,
    timer: &hdrhistogram::Histogram<u64>,
    ipc: &hdrhistogram::Histogram<u64>,
) -> Result<()> {
    let h = &f.histograms;
    let all = [
        ("tick_lateness", &h.tick_lateness),
        ("loop_latency", &h.loop_latency),
        ("compute", &h.compute),
        ("state_delivery", &h.state_delivery),
        ("command_delivery", &h.command_delivery),
        ("period", &h.period),
        ("timer_baseline", timer),
        ("ipc_baseline", ipc),
    ];
    for (name, hist) in all {
        let p = save_hgrm(dir, name, hist)?;
        eprintln!("bench: wrote {}", p.display());
    }
    Ok(())
}
