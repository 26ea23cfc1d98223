//! The in-process closed loop: plant, controller and fault schedule in one thread, tick by tick,
//! with exactly the semantics of the three-process co-simulation:
//!
//! at tick k: apply the fault and reference events due at k; the controller maps `x_k` to
//! `U_k`; the plant integrates `x_{k+1} = step(x_k, U_k, delta_k)`; record `(k, x_k, U_k, delta_k)`.

use controller::{Algorithm, ControllerBank, Design};
use fault_injector::{Scenario, ScheduleCursor};
use plant::integrator::{StepConfig, step};
use quad_wire::TickRecord;

/// How to run a scenario.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Algorithm active at tick 0.
    pub algorithm: Algorithm,
    /// Controller swaps `(tick, algorithm)`, applied at the start of that tick.
    pub swaps: Vec<(u64, Algorithm)>,
    /// Plant integration.
    pub step: StepConfig,
    /// Transport delay of the command in ticks (0: tick k's command acts over tick k, as in the
    /// co-simulation). With n > 0 the plant applies the command computed n ticks earlier
    /// (hover before that): a robustness probe for late commands.
    pub delay_ticks: usize,
}

impl RunConfig {
    /// One algorithm for the whole run, the default integrator.
    pub fn new(algorithm: Algorithm) -> Self {
        Self {
            algorithm,
            swaps: Vec::new(),
            step: StepConfig::default(),
            delay_ticks: 0,
        }
    }
}

/// Runs the scenario and calls `sink` with every tick's record, in order. Allocation-free per
/// tick (the sink decides what to keep).
pub fn run_with(
    design: &Design,
    scenario: &Scenario,
    cfg: &RunConfig,
    mut sink: impl FnMut(&TickRecord),
) {
    let vehicle = design.vehicle;
    let mut bank = ControllerBank::new(design, cfg.algorithm);
    let mut schedule = ScheduleCursor::new(scenario);
    let mut swaps = cfg.swaps.iter().peekable();
    let mut x = scenario.x0;
    // Ring of the last `delay_ticks` commands (allocated once, before the loop).
    let mut delayed = vec![quad_wire::Input::repeat(design.u_hover); cfg.delay_ticks];
    for tick in 0..scenario.duration_ticks {
        schedule.advance(tick);
        while let Some(&&(_, a)) = swaps.peek().filter(|(t, _)| *t <= tick) {
            bank.select(a);
            swaps.next();
        }
        let (delta, r) = (schedule.delta(), schedule.reference());
        let mut u = bank.command(&x, &r);
        if !delayed.is_empty() {
            let slot = tick as usize % delayed.len();
            std::mem::swap(&mut u, &mut delayed[slot]);
        }
        sink(&TickRecord {
            tick,
            x,
            u,
            delta,
            reference: r,
            controller: bank.active(),
        });
        x = step(&vehicle, &x, &u, &delta, &cfg.step);
    }
}

/// Runs the scenario and returns every tick's record.
pub fn run(design: &Design, scenario: &Scenario, cfg: &RunConfig) -> Vec<TickRecord> {
    let mut out = Vec::with_capacity(scenario.duration_ticks as usize);
    run_with(design, scenario, cfg, |r| out.push(*r));
    out
}
