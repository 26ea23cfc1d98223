//! Compute-time micro-benchmark of the hot path, on the code the loop runs: the in-process
//! engine ([`crate::runner`]: [`plant::core::run_tick`] over the direct transport) drives the
//! section-5.1 hover fault, and each call is timed with the monotonic clock into an
//! HdrHistogram: the controller's [`ControllerCore::answer`] (the call the controller process
//! times for `compute_ns`), the rest of the tick (the plant's events, state message, saturation,
//! RK4 step and log row), and the L1 adaptation step on its own (on a copy of the running L1
//! law, so it sees the states and applied commands of the run). Beside them, the cost of
//! reading the clock itself (the baseline, same run).

use crate::runner::{Direct, DirectError, plant_for};
use controller::core::ControllerCore;
use controller::l1::L1;
use controller::swap::SwapSchedule;
use controller::{Algorithm, ControlLaw, Design};
use fault_injector::Scenario;
use hdrhistogram::Histogram;
use plant::core::{Notice, PlantCore, PlantPort, Reply, run_tick};
use plant::integrator::StepConfig;
use quad_wire::ipc::{ReferenceV1, StateV1};
use quad_wire::{Input, Reference, State};
use serde::Serialize;
use std::time::Instant;

/// Percentiles of one timed operation, in nanoseconds.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    pub what: String,
    pub samples: u64,
    pub p50_ns: u64,
    pub p90_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
}

impl Timing {
    fn from(what: &str, h: &Histogram<u64>) -> Self {
        Self {
            what: what.into(),
            samples: h.len(),
            p50_ns: h.value_at_quantile(0.5),
            p90_ns: h.value_at_quantile(0.9),
            p99_ns: h.value_at_quantile(0.99),
            p999_ns: h.value_at_quantile(0.999),
            max_ns: h.max(),
        }
    }
}

fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid histogram bounds")
}

fn record(h: &mut Histogram<u64>, ns: u64) {
    let _ = h.record(ns.max(1));
}

/// The direct transport of [`crate::runner`], with a stopwatch around the controller's answer
/// (which the direct transport computes when the state is published).
struct TimedPort<'a> {
    direct: Direct<'a>,
    state: Option<StateV1>,
    /// A stand-alone L1 law fed the same states and applied commands, for the adaptation step.
    l1: Option<L1>,
    reference: Reference,
    answer: Histogram<u64>,
    adaptation: Histogram<u64>,
    last_answer_ns: u64,
    /// Time spent this tick on the measurement itself (the adaptation copy), ns.
    last_side_ns: u64,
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
        self.state = Some(*s);
        let t0 = Instant::now();
        self.direct.publish_state(std::hint::black_box(s))?;
        // The answer is kept in the transport: make it count as used before the clock is read.
        std::hint::black_box(&mut self.direct);
        self.last_answer_ns = t0.elapsed().as_nanos() as u64;
        record(&mut self.answer, self.last_answer_ns);
        Ok(())
    }
    fn command(&mut self, tick: u64) -> Result<Reply, DirectError> {
        let reply = self.direct.command(tick)?;
        let t0 = Instant::now();
        if let (Some(l1), Some(s), Reply::Command(c, _)) = (self.l1.as_mut(), self.state, reply) {
            let (x, u) = (State::from(s.x), Input::from(c.u));
            time_adaptation(l1, &mut self.adaptation, &x, &self.reference, &u);
        }
        self.last_side_ns = t0.elapsed().as_nanos() as u64;
        Ok(reply)
    }
    fn notice(&mut self, n: Notice) {
        self.direct.notice(n);
    }
}

/// Times the adaptation step on a copy of `l1` (what `l1` itself computes this tick), then
/// advances `l1` with the command that was applied.
fn time_adaptation(l1: &mut L1, h: &mut Histogram<u64>, x: &State, r: &Reference, u: &Input) {
    let mut copy = l1.clone();
    let t0 = Instant::now();
    std::hint::black_box(copy.adaptation_step(std::hint::black_box(x), r));
    record(h, t0.elapsed().as_nanos() as u64);
    l1.track(x, r, u);
}

/// Times `ticks` ticks of the section-5.1 hover fault (rotor 1, delta 0.4) per algorithm, the
/// scenario repeated as needed.
pub fn time_hot_path(design: &Design, ticks: u64) -> Result<Vec<Timing>, DirectError> {
    let scenario =
        Scenario::hover_fault(1, 0.4, 1.0, 20.0).expect("the section-5.1 preset is valid");
    let mut clock = histogram();
    for _ in 0..ticks.min(1_000_000) {
        let t0 = Instant::now();
        record(&mut clock, t0.elapsed().as_nanos() as u64);
    }
    let mut out = vec![Timing::from("clock read (baseline)", &clock)];
    for a in Algorithm::ALL {
        let (answer, rest, adaptation) = time_algorithm(design, &scenario, a, ticks)?;
        if a == Algorithm::L1 {
            out.push(Timing::from(
                "L1 adaptation step (predictor + laws + filter)",
                &adaptation,
            ));
        }
        out.push(Timing::from(
            &format!("{a} answer (active + standby tracking)"),
            &answer,
        ));
        out.push(Timing::from(
            &format!("plant part of the tick, under {a} (events, state, RK4, row)"),
            &rest,
        ));
    }
    Ok(out)
}

/// Per-call times of one algorithm's run: controller answer, rest of the tick, adaptation step.
type AlgorithmTimes = (Histogram<u64>, Histogram<u64>, Histogram<u64>);

/// One algorithm active for `ticks` ticks.
fn time_algorithm(
    design: &Design,
    scenario: &Scenario,
    a: Algorithm,
    ticks: u64,
) -> Result<AlgorithmTimes, DirectError> {
    let mut controller = ControllerCore::new(design, a, SwapSchedule::none());
    let mut port = TimedPort {
        direct: Direct::new(&mut controller, 0),
        state: None,
        l1: (a == Algorithm::L1).then(|| L1::new(design)),
        reference: Reference::zeros(),
        answer: histogram(),
        adaptation: histogram(),
        last_answer_ns: 0,
        last_side_ns: 0,
    };
    let mut rest = histogram();
    let mut plant = plant_for(design, scenario, StepConfig::default())?;
    for _ in 0..ticks {
        if plant.done() {
            plant = plant_for(design, scenario, StepConfig::default())?;
            port.direct.controller_mut().restart();
            if let Some(l1) = port.l1.as_mut() {
                l1.reset();
            }
        }
        let t0 = Instant::now();
        std::hint::black_box(run_tick(&mut plant, &mut port, 0)?);
        let total = t0.elapsed().as_nanos() as u64;
        let measured = port.last_answer_ns + port.last_side_ns;
        record(&mut rest, total.saturating_sub(measured));
    }
    Ok((port.answer, rest, port.adaptation))
}
