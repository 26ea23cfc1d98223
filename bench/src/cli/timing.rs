//! `bench step`, `bench lockstep` and `bench loop`: arguments, the human tables, `--json` and
//! `--hgrm`.

use super::{ScenarioArgs, design};
use crate::timing::baseline::{
    PingPongConfig, PingPongResult, Placement, TimerConfig, TimerRun, bare_timer_run, ping_pong,
};
use crate::timing::canary::{Canary, CanaryConfig, Stalls};
use crate::timing::latency::{Latency, save_hgrm, us_row};
use crate::timing::lockstep::{LockstepConfig, LockstepReport, ModeResult, lockstep};
use crate::timing::loop_timing::{
    Comparison, LoopConfig, LoopFigures, MissesByStage, compare, excursions, run_loop,
};
use crate::timing::settings::LoopSettings;
use anyhow::{Context, Result};
use controller::Algorithm;
use controller::cli::L1Args;
use quad_cosim::Binaries;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct StepArgs {
    /// Timed calls per entry.
    #[arg(long, alias = "ticks", default_value_t = 1_000_000)]
    calls: u64,
    /// Print one JSON object (an entry per key, and the configuration).
    #[arg(long)]
    json: bool,
    /// Write one <key>.hgrm per entry (HdrHistogram percentiles, microseconds) into DIR.
    #[arg(long, value_name = "DIR")]
    hgrm: Option<PathBuf>,
    /// Pin the measuring thread to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Run the measuring thread at this SCHED_FIFO priority (1-99), where permitted.
    #[arg(long)]
    fifo: Option<i32>,
    #[command(flatten)]
    l1: L1Args,
}

pub fn cmd_step(a: StepArgs) -> Result<()> {
    if a.calls == 0 {
        anyhow::bail!("--calls must be at least 1 (got 0)");
    }
    let d = design(&a.l1)?;
    if let Some(dir) = &a.hgrm {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create --hgrm directory {}", dir.display()))?;
    }
    let placement = crate::timing::step::place(a.cpu, a.fifo)?;
    for p in placement.iter().filter(|p| !p.applied) {
        eprintln!("bench step: {}", p.what);
    }
    let cpu_start = crate::timing::step::current_cpu();
    let hot = crate::timing::step::time_hot_path(&d, a.calls)?;
    let config = crate::timing::step::Config::current(a.calls, cpu_start, placement);
    let report = hot.report(config);
    let mut written = Vec::new();
    if let Some(dir) = &a.hgrm {
        for (key, t, _) in hot.entries() {
            let path = crate::timing::latency::save_hgrm(dir, key, &t.histogram)
                .with_context(|| format!("writing {key}.hgrm in {}", dir.display()))?;
            written.push(path.display().to_string());
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("{}", report.config.header());
    print!("{}", crate::timing::step::table(&report));
    if !written.is_empty() {
        println!("wrote {}", written.join(", "));
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct LockstepArgs {
    /// Control algorithm.
    #[arg(long, default_value = "l1")]
    controller: Algorithm,
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Three-process runs of each mode (the median is reported).
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Pin the plant to this CPU.
    #[arg(long)]
    plant_cpu: Option<usize>,
    /// Pin the controller to this CPU.
    #[arg(long)]
    controller_cpu: Option<usize>,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
    /// Write the tick-period distribution of each mode as HdrHistogram .hgrm files here (us).
    #[arg(long)]
    hgrm: Option<PathBuf>,
    #[command(flatten)]
    l1: L1Args,
}

pub fn cmd_lockstep(a: LockstepArgs) -> Result<()> {
    if a.runs == 0 {
        anyhow::bail!("--runs must be at least 1");
    }
    let d = design(&a.l1)?;
    let cfg = LockstepConfig {
        bins: Binaries::next_to_current_exe()?,
        algorithm: a.controller,
        scenario: a.scenario.build()?,
        injector_args: a.scenario.injector_args(),
        runs: a.runs,
        plant_cpu: a.plant_cpu,
        controller_cpu: a.controller_cpu,
        controller_args: a.l1.to_args(),
    };
    let report = lockstep(&d, &cfg)?;
    if let Some(dir) = &a.hgrm {
        for m in [&report.spin, &report.blocking] {
            let p = save_hgrm(dir, &format!("lockstep_{}_tick", m.mode), &m.tick_histogram)?;
            eprintln!("bench: wrote {}", p.display());
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_lockstep(&report);
    }
    Ok(())
}

fn print_lockstep(r: &LockstepReport) {
    println!(
        "bench lockstep: {} on {} ({} ticks = {:.1} s simulated); real-time factor = simulated time / wall time of the tick loop (median of runs)",
        r.controller,
        r.scenario,
        r.ticks,
        r.ticks as f64 / 1000.0
    );
    println!(
        "{:<34} {:>10} {:>12} {:>14}  identical to in-process",
        "run", "rt factor", "loop ms", "tick p50/p99 us"
    );
    let ms = crate::timing::lockstep::median_of(&r.in_process_ms);
    println!(
        "{:<34} {:>9.0}x {:>12.2} {:>14}  (the reference)",
        "in-process runner", r.in_process_rt_factor, ms, "-"
    );
    for m in [&r.blocking, &r.spin] {
        print_mode(m);
    }
}

fn print_mode(m: &ModeResult) {
    let us = |ns: u64| ns as f64 / 1e3;
    let identical = match (m.identical, m.first_difference_tick) {
        (true, _) => "yes, bit for bit".to_string(),
        (false, Some(k)) => format!("NO: differs from tick {k}"),
        (false, None) => "NO: different length".to_string(),
    };
    println!(
        "{:<34} {:>9.0}x {:>12.2} {:>6.1}/{:<7.1}  {identical}",
        format!("three processes, {}", m.mode),
        m.median_rt_factor,
        crate::timing::lockstep::median_of(&m.loop_ms),
        us(m.tick.p50_ns),
        us(m.tick.p99_ns)
    );
    println!("    {}", m.config);
}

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
    rt: super::RtArgs,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
    /// Write every distribution as an HdrHistogram .hgrm file here (us).
    #[arg(long)]
    hgrm: Option<PathBuf>,
    #[command(flatten)]
    l1: L1Args,
}

/// What `bench loop --json` prints.
#[derive(serde::Serialize)]
struct LoopReport {
    ticks: u64,
    deadline_misses: u64,
    misses_by_stage: MissesByStage,
    /// Bare-timer wake-ups later than 1 ms - loop latency p99, over an equal run.
    timer_excursions: u64,
    tick_lateness: Latency,
    loop_latency: Latency,
    compute: Latency,
    state_delivery: Latency,
    command_delivery: Latency,
    period: Latency,
    timer_baseline: Latency,
    ipc_baseline: Latency,
    ipc_state_delivery: Latency,
    ipc_command_delivery: Latency,
    comparisons: Vec<Comparison>,
    /// The first misses, `(tick, stage)`.
    first_misses: Vec<(u64, String)>,
    /// What the canary on each CPU saw while the loop ran.
    machine_stalls: Vec<MachineStalls>,
    config: LoopConfigReport,
}

/// Stalls of one CPU during the loop, seen by its canary.
#[derive(serde::Serialize, Default)]
struct MachineStalls {
    canary: String,
    canary_ticks: u64,
    /// Canary wake-ups later than 200 us.
    stalls: u64,
    longest_ns: u64,
    /// Misses within 1 ms of a stall of this CPU: the CPU was taken away, not held by the loop.
    misses_during_stalls: u64,
}

#[derive(serde::Serialize)]
struct LoopConfigReport {
    settings: LoopSettings,
    described: String,
    scenario: String,
    controller: String,
    seconds: f64,
    cpus: usize,
    rt_throttling: Option<String>,
    timer_placement: String,
    pinger_placement: String,
    echo: String,
}

pub fn cmd_loop(a: LoopArgs) -> Result<()> {
    if !(a.seconds.is_finite() && a.seconds >= 0.1 && a.seconds <= 3600.0) {
        anyhow::bail!("--seconds must be between 0.1 and 3600, got {}", a.seconds);
    }
    let settings = a.rt.settings()?;
    super::checked(&settings, true)?;
    let scenario = fault_injector::Scenario::hover_fault(a.rotor, a.delta, a.at, a.seconds)?;
    let injector_args: Vec<String> = [
        "hover-fault",
        "--rotor",
        &a.rotor.to_string(),
        "--delta",
        &a.delta.to_string(),
        "--at",
        &a.at.to_string(),
        "--duration",
        &a.seconds.to_string(),
    ]
    .map(String::from)
    .to_vec();
    let cfg = LoopConfig {
        bins: Binaries::next_to_current_exe()?,
        algorithm: a.controller,
        injector_args,
        settings: settings.clone(),
        controller_args: a.l1.to_args(),
        timeout: std::time::Duration::from_secs_f64(a.seconds * 3.0 + 60.0),
    };
    if !a.json {
        eprintln!(
            "bench loop: {} s realtime loop, then the bare timer and the ping-pong for as long ({})",
            a.seconds,
            settings.describe(true)
        );
    }
    let canaries = canary_configs()
        .into_iter()
        .map(Canary::start)
        .collect::<Result<Vec<_>, _>>()?;
    let run = run_loop(&cfg);
    let stalls: Vec<Stalls> = canaries.into_iter().map(Canary::stop).collect();
    let (figures, _) = run?;
    let ticks = scenario.duration_ticks;
    let timer = timer_baseline(&settings, ticks)?;
    let ipc = ipc_baseline(&settings, ticks)?;
    let mut report = loop_report(&a, &scenario.name, &settings, &figures, &timer, &ipc);
    report.machine_stalls = stalls.iter().map(|s| machine_stalls(&figures, s)).collect();
    if let Some(dir) = &a.hgrm {
        save_loop_hgrm(dir, &figures, &timer.lateness, &ipc.round_trip)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_loop(&report);
    }
    Ok(())
}

/// One canary per CPU, at SCHED_FIFO 99: it sleeps almost all the time, and nothing of the loop
/// (at most FIFO 80) can delay its wake-up, so a late one means the CPU itself was taken away
/// (the VM's host, or the kernel), not the loop.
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

/// Which misses fell within 1 ms of a stall of this canary's CPU.
fn machine_stalls(f: &LoopFigures, stalls: &Stalls) -> MachineStalls {
    let deadline = |tick: u64| f.deadlines.get(tick as usize).copied().unwrap_or_default();
    let during = f
        .misses
        .iter()
        .filter(|(k, _)| stalls.covers(deadline(*k), 1_000_000))
        .count() as u64;
    MachineStalls {
        canary: stalls.placement.clone(),
        canary_ticks: stalls.ticks,
        stalls: stalls.windows.len() as u64,
        longest_ns: stalls.windows.iter().map(|w| w.1 - w.0).max().unwrap_or(0),
        misses_during_stalls: during,
    }
}

fn placement(fifo: Option<i32>, cpu: Option<usize>, mlockall: bool) -> Placement {
    Placement {
        fifo,
        cpu,
        mlockall,
    }
}

/// The bare timer with the plant's wait strategy, priority and CPU.
fn timer_baseline(s: &LoopSettings, ticks: u64) -> Result<TimerRun> {
    let mut t = TimerConfig::new(s.plant_wait, ticks);
    t.spin_margin_ns = s.spin_margin_us * 1000;
    t.placement = placement(s.plant_fifo, s.plant_cpu, s.mlockall);
    Ok(bare_timer_run(&t)?)
}

/// The raw ping-pong: the pinger waits as the plant does, the echo as the controller does.
fn ipc_baseline(s: &LoopSettings, ticks: u64) -> Result<PingPongResult> {
    let mut p = PingPongConfig::new(s.plant_wait, ticks);
    p.spin_margin_ns = s.spin_margin_us * 1000;
    p.pinger = placement(s.plant_fifo, s.plant_cpu, s.mlockall);
    p.echo = placement(s.controller_fifo, s.controller_cpu, false);
    p.echo_spin = s.controller_spin;
    Ok(ping_pong(&p)?)
}

fn loop_report(
    a: &LoopArgs,
    scenario: &str,
    settings: &LoopSettings,
    f: &LoopFigures,
    timer: &TimerRun,
    ipc: &PingPongResult,
) -> LoopReport {
    let h = &f.histograms;
    let (timer_l, ipc_l) = (Latency::of(&timer.lateness), Latency::of(&ipc.round_trip));
    let loop_latency = Latency::of(&h.loop_latency);
    let budget = 1_000_000u64.saturating_sub(loop_latency.p99_ns);
    LoopReport {
        ticks: f.ticks,
        deadline_misses: f.deadline_misses,
        misses_by_stage: f.misses_by_stage,
        timer_excursions: excursions(&timer.lateness, budget),
        tick_lateness: Latency::of(&h.tick_lateness),
        loop_latency,
        compute: Latency::of(&h.compute),
        state_delivery: Latency::of(&h.state_delivery),
        command_delivery: Latency::of(&h.command_delivery),
        period: Latency::of(&h.period),
        timer_baseline: timer_l,
        ipc_baseline: ipc_l,
        ipc_state_delivery: Latency::of(&ipc.state_delivery),
        ipc_command_delivery: Latency::of(&ipc.command_delivery),
        comparisons: compare(f, &timer_l, &ipc_l),
        first_misses: f
            .misses
            .iter()
            .take(50)
            .map(|(k, s)| (*k, format!("{s:?}")))
            .collect(),
        machine_stalls: Vec::new(),
        config: LoopConfigReport {
            settings: settings.clone(),
            described: settings.describe(true),
            scenario: scenario.to_string(),
            controller: a.controller.name().into(),
            seconds: a.seconds,
            cpus: quad_wire::ipc::rt::allowed_cpus().len(),
            rt_throttling: quad_wire::ipc::rt::RtThrottling::current()
                .map(|t| format!("{} of {} us", t.runtime_us, t.period_us)),
            timer_placement: timer.placement.to_string(),
            pinger_placement: ipc.pinger_placement.to_string(),
            echo: ipc.echo_report.clone(),
        },
    }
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

fn print_loop(r: &LoopReport) {
    let c = &r.config;
    println!(
        "bench loop: {} on {}, {} s realtime ({} ticks); {}; {} CPUs, RT throttling {}",
        c.controller,
        c.scenario,
        c.seconds,
        r.ticks,
        c.described,
        c.cpus,
        c.rt_throttling.as_deref().unwrap_or("off")
    );
    println!(
        "{:<44} {:>9} {:>9} {:>9} {:>10}",
        "us", "p50", "p99", "p99.9", "max"
    );
    let rows = [
        (
            "tick lateness (CO-free: own deadline each tick)",
            &r.tick_lateness,
        ),
        (
            "  limit: bare timer, same wait/priority/CPU",
            &r.timer_baseline,
        ),
        ("loop latency (state out -> command in)", &r.loop_latency),
        (
            "  limit: raw iceoryx2 ping-pong round trip",
            &r.ipc_baseline,
        ),
        ("  state delivery (loop)", &r.state_delivery),
        ("  state delivery (ping-pong)", &r.ipc_state_delivery),
        (
            "  command delivery (loop, after compute)",
            &r.command_delivery,
        ),
        ("  command delivery (ping-pong)", &r.ipc_command_delivery),
        ("controller compute (in the loop)", &r.compute),
        ("tick period", &r.period),
    ];
    for (name, l) in rows {
        println!("{name:<44} {}", us_row(l));
    }
    print_comparisons(&r.comparisons);
    print_misses(r);
}

/// Each loop figure against its limit, with the target's verdict.
fn print_comparisons(comparisons: &[Comparison]) {
    for cmp in comparisons {
        let target = if cmp.target.is_finite() {
            format!(
                " (target <= {:.1}x: {})",
                cmp.target,
                if cmp.met() { "met" } else { "MISSED" }
            )
        } else {
            String::new()
        };
        println!(
            "{} {:.1} us vs {} {:.1} us: {:.2}x{target}",
            cmp.figure,
            cmp.value_ns as f64 / 1e3,
            cmp.limit,
            cmp.limit_ns as f64 / 1e3,
            cmp.ratio
        );
    }
}

/// The misses by stage, the timer's excursions, and the canaries' stalls.
fn print_misses(r: &LoopReport) {
    let m = &r.misses_by_stage;
    println!(
        "deadline misses: {} (tick start {}, state delivery {}, compute {}, command delivery {}, no answer {}); the bare timer woke later than 1 ms - loop latency p99 {} times over an equal run{}",
        r.deadline_misses,
        m.tick_start,
        m.state_delivery,
        m.compute,
        m.command_delivery,
        m.no_answer,
        r.timer_excursions,
        if r.deadline_misses <= r.timer_excursions {
            " (target met)"
        } else {
            " (target MISSED)"
        }
    );
    for s in &r.machine_stalls {
        println!(
            "machine stalls: a FIFO 99 canary ({}) woke more than 200 us late {} times in {} ticks, longest {:.1} ms; {} of the {} misses fell within 1 ms of a stall of that CPU",
            s.canary,
            s.stalls,
            s.canary_ticks,
            s.longest_ns as f64 / 1e6,
            s.misses_during_stalls,
            r.deadline_misses
        );
    }
}
