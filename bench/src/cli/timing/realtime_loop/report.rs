//! What `bench loop` prints: [`LoopReport`] (`--json`) and its human table, the loop's figures
//! beside their limits, the misses and what the canaries saw.

use super::{LoopArgs, LoopMeasured, TIMER_CONDITIONS};
use crate::timing::canary::Stalls;
use crate::timing::latency::Latency;
use crate::timing::loop_timing::{Comparison, Excluded, MissesByStage, compare, excursions};
use crate::timing::settings::LoopSettings;
use quad_wire::TICK_PERIOD_NS;

/// What `bench loop --json` prints.
#[derive(serde::Serialize)]
pub(super) struct LoopReport {
    ticks: u64,
    deadline_misses: u64,
    /// Of `deadline_misses`, those within 1 ms of a stall the host caused on any CPU
    /// (`timing::canary`): the machine's, not the loop's.
    machine_misses: u64,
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
    /// Of `stalls`, those this kernel held the canary back for 200 us or more in its run
    /// queue (RT throttling, non-preemptible kernel code, interrupts: `timing::canary`), not
    /// the host.
    queued_stalls: u64,
    longest_ns: u64,
    /// The same while the timer baseline ran (as long as the loop): the conditions compared.
    timer_stalls: u64,
    /// Misses within 1 ms of a stall of this CPU that the host caused: the CPU was taken away,
    /// not held by the loop.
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

/// The stalls of one canary while the loop ran and while the timer did, and which misses fell
/// within 1 ms of a stall of its CPU.
fn machine_stalls(m: &LoopMeasured, stalls: &Stalls) -> MachineStalls {
    let f = &m.figures;
    let deadline = |tick: u64| f.deadlines.get(tick as usize).copied().unwrap_or_default();
    let during = f
        .misses
        .iter()
        .filter(|(k, _)| stalls.covers_the_hosts(deadline(*k), TICK_PERIOD_NS))
        .count() as u64;
    let first = f.deadlines.iter().copied().find(|&d| d > 0).unwrap_or(0);
    let last = f.deadlines.last().copied().unwrap_or(0) + TICK_PERIOD_NS;
    let in_span = |(from, to): (u64, u64)| {
        stalls
            .windows
            .iter()
            .filter(move |w| w.deadline_ns >= from && w.deadline_ns < to)
    };
    MachineStalls {
        canary: stalls.placement.clone(),
        canary_ticks: stalls.ticks,
        stalls: in_span((first, last)).count() as u64,
        queued_stalls: in_span((first, last))
            .filter(|w| !w.is_the_hosts(stalls.stall_ns))
            .count() as u64,
        longest_ns: in_span((first, last))
            .map(|w| w.late_ns())
            .max()
            .unwrap_or(0),
        timer_stalls: m
            .timer_spans
            .iter()
            .map(|&s| in_span(s).count() as u64)
            .sum(),
        misses_during_stalls: during,
    }
}

pub(super) fn loop_report(
    a: &LoopArgs,
    scenario: &str,
    settings: &LoopSettings,
    m: &LoopMeasured,
) -> LoopReport {
    let (f, ipc) = (&m.figures, &m.ipc);
    let h = &f.histograms;
    let (timer_l, ipc_l) = (Latency::of(&m.timer), Latency::of(&ipc.round_trip));
    let loop_latency = Latency::of(&h.loop_latency);
    let budget = TICK_PERIOD_NS.saturating_sub(loop_latency.p99_ns);
    let deadline = |tick: u64| f.deadlines.get(tick as usize).copied().unwrap_or_default();
    let machine_misses = f
        .misses
        .iter()
        .filter(|(k, _)| {
            m.stalls
                .iter()
                .any(|s| s.covers_the_hosts(deadline(*k), TICK_PERIOD_NS))
        })
        .count() as u64;
    LoopReport {
        ticks: f.ticks,
        deadline_misses: f.deadline_misses,
        machine_misses,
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

/// `bench loop`'s report: the loop's figures beside their limits, then the misses.
pub(super) fn loop_markdown(r: &LoopReport) -> String {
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
        "{} deadline misses in {} ticks (tick start {}, state delivery {}, compute {}, command delivery {}, no answer {}), {} of them within 1 ms of a stall the host caused; the timer baseline woke later than 1 ms - loop latency p99 {} times over an equal run (target: misses no more than that, {}).",
        r.deadline_misses,
        r.ticks,
        m.tick_start,
        m.state_delivery,
        m.compute,
        m.command_delivery,
        m.no_answer,
        r.machine_misses,
        r.timer_excursions,
        if r.deadline_misses <= r.timer_excursions {
            "met"
        } else {
            "missed"
        }
    );
    for s in &r.machine_stalls {
        out += &format!(
            " Canary {}: {} stalls over 200 us during the loop ({} held in this kernel's run queue, the rest the host's; longest {:.2} ms), {} during the timer baseline; {} misses within 1 ms of one of the host's.",
            s.canary,
            s.stalls,
            s.queued_stalls,
            s.longest_ns as f64 / 1e6,
            s.timer_stalls,
            s.misses_during_stalls
        );
    }
    out
}
