//! Per-call timing of the hot path (`bench step`), on the code the loop runs: the in-process
//! engine ([`quad_engine::sim::runner`]: [`quad_engine::plant::core::run_tick`] over the [`Direct`] transport) drives the
//! section-5.1 hover fault (rotor 1, delta 0.4) closed loop, restarted as needed, so every call
//! sees the states of a real fault scenario. Each call is timed with the monotonic clock
//! ([`Instant`], `CLOCK_MONOTONIC`) into an HdrHistogram ([`crate::timing::latency`]), and the heap
//! allocations made inside it are counted (per thread, by
//! [`counting_alloc::CountingAllocator`] where it is the global allocator).
//!
//! The entries ([`KEYS`]):
//! - `l1_adaptation`: the L1 adaptation step on its own, on a copy of a stand-alone L1 law fed
//!   the run's states and applied commands (so it computes what the controller's L1 computes
//!   that tick);
//! - `l1_adaptation_gradient`: the same for the gradient laws of eqs. 31-35 as printed
//!   (`--l1-adaptation gradient`), fed the same states and commands in the same ticks: the
//!   baseline of the default law, measured in the same run;
//! - `l1_step`, `lqri_step`, `lqr_step`: the controller core's whole answer with that algorithm
//!   active ([`ControllerCore::answer`] where the direct transport calls it, with the command
//!   message it keeps), the others tracking;
//! - `plant_step`: the plant's part of the tick under the `l1` run (events, state message,
//!   saturation, RK4, log row): the tick up to the controller's answer plus the tick after it;
//! - `clock`: two clock reads with nothing between, the cost every figure includes.
//!
//! Nothing is subtracted: each figure includes one clock pair ([`Entry::clock_pairs`]; two for
//! `plant_step`, timed as two intervals), and the allocation counter is read outside the
//! intervals.

mod config;

pub use config::{Config, NOTE, Placed, allocations_counted, current_cpu, place, scheduling};

use crate::timing::latency::{self, Latency};
use counting_alloc::allocations;
use hdrhistogram::Histogram;
use quad_engine::control::core::ControllerCore;
use quad_engine::control::design::{Adaptation, L1Params};
use quad_engine::control::l1::L1;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::control::{Algorithm, ControlLaw, Design};
use quad_engine::plant::core::{Notice, PlantCore, PlantPort, Reply, run_tick};
use quad_engine::plant::integrator::StepConfig;
use quad_engine::scenario::Scenario;
use quad_engine::sim::runner::{Direct, DirectError, plant_for};
use quad_engine::{Input, Reference, State};
use quad_wire::ipc::{ReferenceV1, StateV1};
use serde::Serialize;
use std::hint::black_box;
use std::ops::Add;
use std::time::Instant;

/// The entries, in output order (the `--json` keys and the `.hgrm` file names).
pub const KEYS: [&str; 7] = [
    "l1_adaptation",
    "l1_adaptation_gradient",
    "l1_step",
    "lqri_step",
    "lqr_step",
    "plant_step",
    "clock",
];

/// The clock source, as the header and `config.clock` name it.
pub const CLOCK: &str = "CLOCK_MONOTONIC via std::time::Instant";

/// The scenario every timed call runs in.
pub const SCENARIO: &str = "section-5.1 hover fault: rotor 1 at delta 0.4 from 1 s, 20 s runs";

/// Why the hot path could not be timed.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error("the number of calls must be at least 1, got 0")]
    NoCalls,
    #[error(transparent)]
    Run(#[from] DirectError),
    #[error(transparent)]
    Design(#[from] quad_engine::control::design::DesignError),
}

/// One timed section: its clock interval and the allocations made in it.
#[derive(Clone, Copy, Debug, Default)]
struct Section {
    ns: u64,
    allocations: u64,
}

impl Add for Section {
    type Output = Section;
    fn add(self, o: Section) -> Section {
        Section {
            ns: self.ns + o.ns,
            allocations: self.allocations + o.allocations,
        }
    }
}

/// The start of a timed section.
#[derive(Clone, Copy, Debug)]
struct Mark {
    allocations: u64,
    at: Instant,
}

impl Mark {
    /// Reads the allocation count, then the clock (the count's read stays out of the interval).
    #[inline(always)]
    fn now() -> Self {
        let allocations = allocations();
        Self {
            allocations,
            at: Instant::now(),
        }
    }

    /// The section from the mark to now: the clock, then the allocation count.
    #[inline(always)]
    fn section(self) -> Section {
        let ns = self.at.elapsed().as_nanos() as u64;
        Section {
            ns,
            allocations: allocations() - self.allocations,
        }
    }
}

/// The calls of one entry: their times (ns) and the allocations made inside them.
pub struct Timed {
    pub histogram: Histogram<u64>,
    pub allocations: u64,
}

impl Timed {
    fn new() -> Self {
        Self {
            histogram: latency::histogram(),
            allocations: 0,
        }
    }

    fn add(&mut self, s: Section) {
        latency::record(&mut self.histogram, s.ns);
        self.allocations += s.allocations;
    }

    /// The summary, with `clock_pairs` clock pairs in each figure.
    pub fn entry(&self, clock_pairs: u32) -> Entry {
        Entry {
            latency: Latency::of(&self.histogram),
            allocs_per_step: self.allocations as f64 / self.histogram.len().max(1) as f64,
            clock_pairs,
        }
    }
}

/// The summary of one entry: the latency fields (ns), allocations per call, clock pairs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Entry {
    #[serde(flatten)]
    pub latency: Latency,
    /// Heap allocations per call, inside the timed section (expected 0).
    pub allocs_per_step: f64,
    /// Clock pairs included in each figure (see the `clock` entry for their cost).
    pub clock_pairs: u32,
}

/// Times `calls` calls of `f`, each as one section (one clock pair, allocations counted): the
/// measurement every entry uses, on its own (the `clock` baseline is `f` = nothing).
pub fn time_calls(calls: u64, mut f: impl FnMut()) -> Timed {
    let mut t = Timed::new();
    for _ in 0..calls {
        let m = Mark::now();
        f();
        t.add(m.section());
    }
    t
}

/// Every entry's calls, in [`KEYS`] order.
pub struct HotPath {
    pub l1_adaptation: Timed,
    pub l1_adaptation_gradient: Timed,
    pub l1_step: Timed,
    pub lqri_step: Timed,
    pub lqr_step: Timed,
    pub plant_step: Timed,
    pub clock: Timed,
}

impl HotPath {
    /// The entries with their keys and clock pairs, in [`KEYS`] order.
    pub fn entries(&self) -> [(&'static str, &Timed, u32); 7] {
        [
            ("l1_adaptation", &self.l1_adaptation, 1),
            ("l1_adaptation_gradient", &self.l1_adaptation_gradient, 1),
            ("l1_step", &self.l1_step, 1),
            ("lqri_step", &self.lqri_step, 1),
            ("lqr_step", &self.lqr_step, 1),
            ("plant_step", &self.plant_step, 2),
            ("clock", &self.clock, 1),
        ]
    }

    /// The summaries, with the configuration they were measured in.
    pub fn report(&self, config: Config) -> Report {
        let [a, ag, l1, lqri, lqr, plant, clock] = self.entries().map(|(_, t, n)| t.entry(n));
        Report {
            l1_adaptation: a,
            l1_adaptation_gradient: ag,
            l1_step: l1,
            lqri_step: lqri,
            lqr_step: lqr,
            plant_step: plant,
            clock,
            config,
        }
    }
}

/// What `bench step --json` prints: one [`Entry`] per key, and the configuration.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub l1_adaptation: Entry,
    pub l1_adaptation_gradient: Entry,
    pub l1_step: Entry,
    pub lqri_step: Entry,
    pub lqr_step: Entry,
    pub plant_step: Entry,
    pub clock: Entry,
    pub config: Config,
}

impl Report {
    /// The entries with their keys, in [`KEYS`] order.
    pub fn entries(&self) -> [(&'static str, &Entry); 7] {
        [
            ("l1_adaptation", &self.l1_adaptation),
            ("l1_adaptation_gradient", &self.l1_adaptation_gradient),
            ("l1_step", &self.l1_step),
            ("lqri_step", &self.lqri_step),
            ("lqr_step", &self.lqr_step),
            ("plant_step", &self.plant_step),
            ("clock", &self.clock),
        ]
    }
}

/// Times `calls` calls of every entry: the clock baseline, then one closed-loop run of
/// `calls` ticks per algorithm (the scenario restarted as needed).
pub fn time_hot_path(design: &Design, calls: u64) -> Result<HotPath, StepError> {
    if calls == 0 {
        return Err(StepError::NoCalls);
    }
    let scenario =
        Scenario::hover_fault(1, 0.4, 1.0, 20.0).expect("the section-5.1 preset is valid");
    let clock = time_calls(calls, || {});
    let l1 = time_algorithm(design, &scenario, Algorithm::L1, calls)?;
    let lqri = time_algorithm(design, &scenario, Algorithm::Lqri, calls)?;
    let lqr = time_algorithm(design, &scenario, Algorithm::Lqr, calls)?;
    Ok(HotPath {
        l1_adaptation: l1.adaptation,
        l1_adaptation_gradient: l1.adaptation_gradient,
        l1_step: l1.answer,
        lqri_step: lqri.answer,
        lqr_step: lqr.answer,
        plant_step: l1.plant,
        clock,
    })
}

/// The calls of one algorithm's run.
struct RunTimes {
    answer: Timed,
    plant: Timed,
    adaptation: Timed,
    adaptation_gradient: Timed,
}

/// One tick's sections, as the port saw them.
#[derive(Default)]
struct TickSections {
    /// The tick up to the state's publication.
    plant_before: Section,
    answer: Section,
    /// The default law's adaptation step and the printed gradient law's.
    adaptation: Option<[Section; 2]>,
}

/// The direct transport of [`quad_engine::sim::runner`], marking the plant's part of the tick and timing
/// the controller's answer (which the direct transport computes when the state is published).
struct TimedPort<'a> {
    direct: Direct<'a>,
    /// Stand-alone L1 laws fed the same states and applied commands, for the adaptation step:
    /// the design's, and the printed gradient law's.
    l1: Option<[L1; 2]>,
    state: Option<StateV1>,
    reference: Reference,
    /// Where the plant's current part of the tick began.
    mark: Mark,
    sections: TickSections,
}

impl PlantPort for TimedPort<'_> {
    type Error = DirectError;
    fn receive_events(&mut self, core: &mut PlantCore) -> Result<(), DirectError> {
        self.direct.receive_events(core)
    }
    fn publish_reference(&mut self, r: &ReferenceV1) -> Result<(), DirectError> {
        self.reference = Reference::from(r.r);
        self.direct.publish_reference(r)
    }
    fn now_ns(&self) -> u64 {
        self.direct.now_ns()
    }
    fn publish_state(&mut self, s: &StateV1) -> Result<(), DirectError> {
        self.sections.plant_before = self.mark.section();
        let m = Mark::now();
        self.direct.publish_state(black_box(s))?;
        // The answer is kept in the transport: make it count as used before the clock is read.
        black_box(&mut self.direct);
        self.sections.answer = m.section();
        self.state = Some(*s);
        Ok(())
    }
    fn command(&mut self, tick: u64) -> Result<Reply, DirectError> {
        let reply = self.direct.command(tick)?;
        self.sections.adaptation = None;
        if let (Some([l1, gradient]), Some(s), Reply::Command(c, _)) =
            (self.l1.as_mut(), self.state, reply)
        {
            let (x, u) = (State::from(s.x), Input::from(c.u));
            self.sections.adaptation = Some([
                time_adaptation(l1, &x, &self.reference, &u),
                time_adaptation(gradient, &x, &self.reference, &u),
            ]);
        }
        self.mark = Mark::now();
        Ok(reply)
    }
    fn notice(&mut self, n: Notice) {
        self.direct.notice(n);
    }
}

/// Times the adaptation step on a copy of `l1` (what `l1` itself computes this tick), then
/// advances `l1` with the command that was applied.
fn time_adaptation(l1: &mut L1, x: &State, r: &Reference, u: &Input) -> Section {
    let mut copy = l1.clone();
    let m = Mark::now();
    black_box(copy.adaptation_step(black_box(x), r));
    let s = m.section();
    l1.track(x, r, u);
    s
}

/// `design` with the printed gradient laws (eqs. 31-35) in place of its adaptation law.
fn gradient_design(design: &Design) -> Result<Design, StepError> {
    let params = L1Params {
        adaptation: Adaptation::Gradient,
        ..design.l1.params
    };
    Ok(Design::with_params(
        &design.vehicle,
        design.weights,
        params,
    )?)
}

/// One algorithm active for `ticks` ticks; the scenario restarted (outside the timed sections)
/// whenever it ends.
fn time_algorithm(
    design: &Design,
    scenario: &Scenario,
    a: Algorithm,
    ticks: u64,
) -> Result<RunTimes, StepError> {
    let mut controller = ControllerCore::new(design, a, SwapSchedule::none());
    let mut port = TimedPort {
        direct: Direct::new(&mut controller, 0),
        l1: match a {
            Algorithm::L1 => Some([L1::new(design), L1::new(&gradient_design(design)?)]),
            _ => None,
        },
        state: None,
        reference: Reference::zeros(),
        mark: Mark::now(),
        sections: TickSections::default(),
    };
    let mut times = RunTimes {
        answer: Timed::new(),
        plant: Timed::new(),
        adaptation: Timed::new(),
        adaptation_gradient: Timed::new(),
    };
    let mut plant = plant_for(design, scenario, StepConfig::default())?;
    for _ in 0..ticks {
        if plant.done() {
            plant = plant_for(design, scenario, StepConfig::default())?;
            port.direct.controller_mut().restart();
            for l1 in port.l1.iter_mut().flatten() {
                l1.reset();
            }
        }
        port.mark = Mark::now();
        black_box(run_tick(&mut plant, &mut port, 0)?);
        let plant_after = port.mark.section();
        times.plant.add(port.sections.plant_before + plant_after);
        times.answer.add(port.sections.answer);
        if let Some([s, g]) = port.sections.adaptation {
            times.adaptation.add(s);
            times.adaptation_gradient.add(g);
        }
    }
    Ok(times)
}

/// The report of `r`: the command, CPU model and date, one table row per entry (ns), the
/// placement, the two laws' ratio and the note on clock pairs.
pub fn markdown(r: &Report) -> String {
    let rows: Vec<Vec<String>> = r
        .entries()
        .iter()
        .map(|(key, e)| {
            let l = &e.latency;
            let mut row = vec![format!("`{key}`")];
            row.extend(
                [
                    l.min_ns, l.p50_ns, l.p90_ns, l.p99_ns, l.p999_ns, l.p9999_ns, l.max_ns,
                ]
                .map(|v| v.to_string()),
            );
            row.push(format!("{:.1}", l.mean_ns));
            row.push(format!("{}", e.allocs_per_step));
            row
        })
        .collect();
    let heads = [
        "entry (ns per call)",
        "min",
        "p50",
        "p90",
        "p99",
        "p99.9",
        "p99.99",
        "max",
        "mean",
        "allocs/call",
    ];
    let (new, old) = (
        r.l1_adaptation.latency.p50_ns,
        r.l1_adaptation_gradient.latency.p50_ns,
    );
    format!(
        "{}\n\n{}\n{}; `l1_adaptation` p50 / `l1_adaptation_gradient` p50 = {:.2} (the default law against the printed one, same run); {}.\n",
        crate::timing::markdown::header(),
        crate::timing::markdown::table(&heads, &rows),
        r.config.header(),
        new as f64 / old.max(1) as f64,
        r.config.note
    )
}
