//! `bench step`, `bench lockstep` and `bench loop`: arguments, the human tables, `--json` and
//! `--hgrm`.

use super::{ScenarioArgs, design};
use crate::timing::baseline::{
    ECHO_EXE, Pacing, PingPongConfig, PingPongResult, Placement, ping_pong,
};
use crate::timing::canary::{Canary, CanaryConfig, Stalls};
use crate::timing::latency::{Latency, save_hgrm};
use crate::timing::lockstep::{LockstepConfig, LockstepReport, lockstep};
use crate::timing::loop_timing::{
    Comparison, Excluded, LoopConfig, LoopFigures, MissesByStage, compare, excursions, run_loop,
};
use crate::timing::settings::LoopSettings;
use anyhow::{Context, Result};
use hdrhistogram::Histogram;
use quad_cli::l1::L1Args;
use quad_cosim::Binaries;
use quad_engine::control::Algorithm;
use quad_wire::ipc::monotonic_ns;
use std::path::{Path, PathBuf};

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
    print!("{}", crate::timing::step::markdown(&report));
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
    /// The blocking mode with plant and controller both on this CPU (they take turns; overrides
    /// --plant-cpu/--controller-cpu for that mode, the spinning mode keeps them).
    #[arg(long)]
    blocking_cpu: Option<usize>,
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
        runs: a.runs,
        plant_cpu: a.plant_cpu,
        controller_cpu: a.controller_cpu,
        blocking_cpu: a.blocking_cpu,
        controller_args: a.l1.to_args(),
    };
    let report = lockstep(&d, &cfg)?;
    if let Some(dir) = &a.hgrm {
        for m in [&report.spin, &report.blocking] {
            let p = save_hgrm(dir, &format!("lockstep_{}_tick", m.mode), &m.tick_histogram)?;
            eprintln!("bench: wrote {}", p.display());
            let name = format!("lockstep_{}_round_trip", m.mode);
            let p = save_hgrm(dir, &name, &m.round_trip_histogram)?;
            eprintln!("bench: wrote {}", p.display());
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", lockstep_markdown(&report));
    }
    Ok(())
}

/// `bench lockstep`'s report: each mode beside its round trip, then how each ran.
fn lockstep_markdown(r: &LockstepReport) -> String {
    use crate::timing::lockstep::BLOCKING_TARGET;
    use crate::timing::markdown::{header, table, us};
    let heads = [
        "run",
        "real-time factor (median)",
        "range over runs",
        "loop ms (median)",
        "tick p50 / p99 us",
        "round trip p50 / p99 us",
        "tick / round trip p50",
        "bit-identical",
    ];
    let mut out = format!("{}\n\n{}\n", header(), table(&heads, &lockstep_rows(r)));
    out += &format!(
        "{} on {}, {} ticks ({} simulated), {} runs of each mode; real-time factor: simulated time / wall time of the tick loop. Round trip: the raw iceoryx2 ping-pong with the loop's messages in the mode's settings, back to back, as many as the run's ticks, after each run. Blocking target tick / round trip <= {BLOCKING_TARGET:.1}x: {}.\n",
        r.controller,
        r.scenario,
        r.ticks,
        quad_wire::Tick(r.ticks),
        r.blocking.rt_factors.len(),
        if r.blocking.tick_over_round_trip <= BLOCKING_TARGET {
            "met"
        } else {
            "missed"
        }
    );
    for m in [&r.blocking, &r.spin] {
        let s = &m.stages;
        out += &format!(
            "\n- {}: {}; round trip: {}; tick p50 by stage (us): plant to state out {}, state delivery {}, controller {}, command delivery {}, plant after the command {}.",
            m.mode,
            m.config,
            m.baseline,
            us(s.plant_before_publish.p50_ns),
            us(s.state_delivery.p50_ns),
            us(s.controller.p50_ns),
            us(s.command_delivery.p50_ns),
            us(s.plant_after_command.p50_ns)
        );
    }
    out + "\n"
}

/// The rows of [`lockstep_markdown`]'s table: the in-process reference, then each mode.
fn lockstep_rows(r: &LockstepReport) -> Vec<Vec<String>> {
    use crate::timing::lockstep::median_of;
    use crate::timing::markdown::us;
    let pair = |l: &Latency| format!("{} / {}", us(l.p50_ns), us(l.p99_ns));
    let range = |v: &[f64]| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        format!("{lo:.0}-{hi:.0}x")
    };
    let mut rows = vec![vec![
        "in-process runner".to_string(),
        format!("{:.0}x", r.in_process_rt_factor),
        range(
            &r.in_process_ms
                .iter()
                .map(|ms| r.ticks as f64 / ms)
                .collect::<Vec<_>>(),
        ),
        format!("{:.2}", median_of(&r.in_process_ms)),
        "-".into(),
        "-".into(),
        "-".into(),
        "(the reference)".into(),
    ]];
    for m in [&r.blocking, &r.spin] {
        rows.push(vec![
            format!("three processes, {}", m.mode),
            format!("{:.0}x", m.median_rt_factor),
            range(&m.rt_factors),
            format!("{:.2}", median_of(&m.loop_ms)),
            pair(&m.tick),
            pair(&m.round_trip),
            format!("{:.2}x", m.tick_over_round_trip),
            match (m.identical, m.first_difference_tick) {
                (true, _) => "yes".to_string(),
                (false, Some(k)) => format!("NO: differs from tick {k}"),
                (false, None) => "NO: different length".to_string(),
            },
        ]);
    }
    rows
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
    /// Timer-baseline wake-ups later than 1 ms - loop latency p99, over an equal run.
    timer_excursions: u64,
    tick_lateness: Latency,
    /// Over the ticks answered in time (as compute and the deliveries): see
    /// `loop_latency_excluded`.
    loop_latency: Latency,
    /// The ticks left out of loop latency, compute and the deliveries.
    loop_latency_excluded: Excluded,
    compute: Latency,
    state_delivery: Latency,
    command_delivery: Latency,
    period: Latency,
    /// The plant's wait at 1 ms deadlines under the loop's conditions (see
    /// `config.timer_conditions`).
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
    /// The canary's wake-ups over the whole invocation (loop and baselines).
    canary_ticks: u64,
    /// Canary wake-ups later than 200 us while the loop ran.
    stalls: u64,
    longest_ns: u64,
    /// The same while the timer baseline ran (as long as the loop): the conditions compared.
    timer_stalls: u64,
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
    /// How the timer baseline was measured (interleaved with the loop, what ran with it).
    timer_conditions: String,
    timer_placement: String,
    /// The controller's stand-in during the timer baseline.
    timer_echo: String,
    pinger_placement: String,
    echo: String,
}

pub fn cmd_loop(a: LoopArgs) -> Result<()> {
    if !(a.seconds.is_finite() && a.seconds >= 0.1 && a.seconds <= 3600.0) {
        anyhow::bail!("--seconds must be between 0.1 and 3600, got {}", a.seconds);
    }
    let settings = a.rt.settings()?;
    super::checked(&settings, true)?;
    let scenario = quad_engine::scenario::Scenario::hover_fault(a.rotor, a.delta, a.at, a.seconds)?;
    let cfg = LoopConfig {
        bins: Binaries::next_to_current_exe()?,
        algorithm: a.controller,
        scenario: scenario.clone(),
        settings: settings.clone(),
        controller_args: a.l1.to_args(),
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
    let report = loop_report(&a, &scenario.name, &settings, &m);
    if let Some(dir) = &a.hgrm {
        save_loop_hgrm(dir, &m.figures, &m.timer, &m.ipc.round_trip)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", loop_markdown(&report));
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

/// The stalls of one canary while the loop ran and while the timer did, and which misses fell
/// within 1 ms of a stall of its CPU.
fn machine_stalls(m: &LoopMeasured, stalls: &Stalls) -> MachineStalls {
    let f = &m.figures;
    let deadline = |tick: u64| f.deadlines.get(tick as usize).copied().unwrap_or_default();
    let during = f
        .misses
        .iter()
        .filter(|(k, _)| stalls.covers(deadline(*k), 1_000_000))
        .count() as u64;
    let first = f.deadlines.iter().copied().find(|&d| d > 0).unwrap_or(0);
    let last = f.deadlines.last().copied().unwrap_or(0) + 1_000_000;
    let in_span = |(from, to): (u64, u64)| {
        stalls
            .windows
            .iter()
            .filter(move |w| w.0 >= from && w.0 < to)
    };
    MachineStalls {
        canary: stalls.placement.clone(),
        canary_ticks: stalls.ticks,
        stalls: in_span((first, last)).count() as u64,
        longest_ns: in_span((first, last)).map(|w| w.1 - w.0).max().unwrap_or(0),
        timer_stalls: m
            .timer_spans
            .iter()
            .map(|&s| in_span(s).count() as u64)
            .sum(),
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

fn loop_report(
    a: &LoopArgs,
    scenario: &str,
    settings: &LoopSettings,
    m: &LoopMeasured,
) -> LoopReport {
    let (f, ipc) = (&m.figures, &m.ipc);
    let h = &f.histograms;
    let (timer_l, ipc_l) = (Latency::of(&m.timer), Latency::of(&ipc.round_trip));
    let loop_latency = Latency::of(&h.loop_latency);
    let budget = 1_000_000u64.saturating_sub(loop_latency.p99_ns);
    LoopReport {
        ticks: f.ticks,
        deadline_misses: f.deadline_misses,
        misses_by_stage: f.misses_by_stage,
        timer_excursions: excursions(&m.timer, budget),
        tick_lateness: Latency::of(&h.tick_lateness),
        loop_latency,
        loop_latency_excluded: f.latency_excluded,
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
        machine_stalls: m.stalls.iter().map(|s| machine_stalls(m, s)).collect(),
        config: LoopConfigReport {
            settings: settings.clone(),
            described: settings.describe(true),
            scenario: scenario.to_string(),
            controller: a.controller.name().into(),
            seconds: a.seconds,
            cpus: quad_wire::ipc::rt::allowed_cpus().len(),
            rt_throttling: quad_wire::ipc::rt::RtThrottling::current()
                .map(|t| format!("{} of {} us", t.runtime_us, t.period_us)),
            timer_conditions: TIMER_CONDITIONS.into(),
            timer_placement: m.timer_placement.clone(),
            timer_echo: m.timer_echo.clone(),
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

/// `bench loop`'s report: the loop's figures beside their limits, then the misses.
fn loop_markdown(r: &LoopReport) -> String {
    use crate::timing::markdown::{header, table};
    let heads = [
        "figure (us)",
        "p50",
        "p99",
        "p99.9",
        "max",
        "limit (same run)",
        "ratio",
        "target",
    ];
    let c = &r.config;
    format!(
        "{}\n\n{}\n{} on {}, {} s realtime ({} ticks); {}; {} CPUs, RT throttling {}. (a) {TIMER_CONDITIONS}: {}.\n\n{}\n",
        header(),
        table(&heads, &loop_markdown_rows(r)),
        c.controller,
        c.scenario,
        c.seconds,
        r.ticks,
        c.described,
        c.cpus,
        c.rt_throttling.as_deref().unwrap_or("off"),
        c.timer_echo,
        loop_markdown_misses(r)
    )
}

/// The rows of [`loop_markdown`]'s table: each figure, its limit, ratio and target.
fn loop_markdown_rows(r: &LoopReport) -> Vec<Vec<String>> {
    use crate::timing::markdown::us;
    let verdict = |name: &str| match r.comparisons.iter().find(|c| c.figure == name) {
        Some(c) => [
            format!("{} {:.2}x", &name[name.len() - 3..], c.ratio),
            format!(
                "<= {:.1}x, {}",
                c.target,
                if c.met() { "met" } else { "missed" }
            ),
        ],
        None => [String::new(), String::new()],
    };
    let row = |name: String, l: &Latency, limit: String, [ratio, target]: [String; 2]| {
        let mut v = vec![
            name,
            us(l.p50_ns),
            us(l.p99_ns),
            us(l.p999_ns),
            us(l.max_ns),
        ];
        v.extend([limit, ratio, target]);
        v
    };
    let plain = |name: &str, l: &Latency| row(name.into(), l, String::new(), Default::default());
    let x = &r.loop_latency_excluded;
    vec![
        row(
            "tick lateness".into(),
            &r.tick_lateness,
            format!("timer p99 {} (a)", us(r.timer_baseline.p99_ns)),
            verdict("tick lateness p99"),
        ),
        row(
            format!(
                "loop latency ({} missed, {} unanswered ticks excluded)",
                x.missed_ticks, x.unanswered_ticks
            ),
            &r.loop_latency,
            format!(
                "ping-pong p50 {} + compute p50 {}",
                us(r.ipc_baseline.p50_ns),
                us(r.compute.p50_ns)
            ),
            verdict("loop latency p50"),
        ),
        plain("  state delivery (loop)", &r.state_delivery),
        plain("  state delivery (ping-pong)", &r.ipc_state_delivery),
        plain(
            "  command delivery (loop, after compute)",
            &r.command_delivery,
        ),
        plain("  command delivery (ping-pong)", &r.ipc_command_delivery),
        plain("controller compute in the loop", &r.compute),
        plain("tick period", &r.period),
        plain("timer baseline (a)", &r.timer_baseline),
        plain("ping-pong round trip", &r.ipc_baseline),
    ]
}

/// The misses, the timer's excursions and the canaries' stalls, in sentences.
fn loop_markdown_misses(r: &LoopReport) -> String {
    let m = &r.misses_by_stage;
    let mut out = format!(
        "{} deadline misses in {} ticks (tick start {}, state delivery {}, compute {}, command delivery {}, no answer {}); the timer baseline woke later than 1 ms - loop latency p99 {} times over an equal run (target: misses no more than that, {}).",
        r.deadline_misses,
        r.ticks,
        m.tick_start,
        m.state_delivery,
        m.compute,
        m.command_delivery,
        m.no_answer,
        r.timer_excursions,
        if r.deadline_misses <= r.timer_excursions {
            "met"
        } else {
            "missed"
        }
    );
    for s in &r.machine_stalls {
        out += &format!(
            " Canary {}: {} stalls over 200 us during the loop (longest {:.2} ms), {} during the timer baseline; {} misses within 1 ms of one.",
            s.canary,
            s.stalls,
            s.longest_ns as f64 / 1e6,
            s.timer_stalls,
            s.misses_during_stalls
        );
    }
    out
}
