//! Compute-time micro-benchmark of the hot path: the L1 adaptation step on its own, each
//! algorithm's full command, and the plant step, timed per call with the monotonic clock into
//! HdrHistograms, beside the cost of reading the clock itself (the baseline, same run).

use controller::l1::L1;
use controller::{Algorithm, ControlLaw, ControllerBank, Design};
use fault_injector::{Scenario, ScheduleCursor};
use hdrhistogram::Histogram;
use plant::integrator::{StepConfig, step};
use quad_wire::State;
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

/// Times `ticks` ticks of the section-5.1 hover fault (rotor 1, delta 0.4), repeated over the
/// scenario as needed.
pub fn time_hot_path(design: &Design, ticks: u64) -> Result<Vec<Timing>, String> {
    let scenario = Scenario::hover_fault(1, 0.4, 1.0, 20.0)?;
    let cfg = StepConfig::default();
    let mut clock = histogram();
    let mut adapt = histogram();
    let mut plant_step = histogram();
    let mut laws: Vec<(Algorithm, Histogram<u64>)> =
        Algorithm::ALL.iter().map(|&a| (a, histogram())).collect();
    let mut l1 = L1::new(design);
    let mut banks: Vec<ControllerBank> = Algorithm::ALL
        .iter()
        .map(|&a| ControllerBank::new(design, a))
        .collect();
    let mut schedule = ScheduleCursor::new(&scenario);
    let mut x = State::zeros();
    let mut tick_in_run = 0u64;
    for _ in 0..ticks {
        if tick_in_run == scenario.duration_ticks {
            tick_in_run = 0;
            schedule = ScheduleCursor::new(&scenario);
            x = State::zeros();
            l1.reset();
            banks.iter_mut().for_each(ControllerBank::reset);
        }
        schedule.advance(tick_in_run);
        let (delta, r) = (schedule.delta(), schedule.reference());

        let t0 = Instant::now();
        let t1 = Instant::now();
        record(&mut clock, t1 - t0);

        let t0 = Instant::now();
        std::hint::black_box(l1.adaptation_step(std::hint::black_box(&x), &r));
        record(&mut adapt, t0.elapsed());

        let mut u_l1 = None;
        for (bank, (a, h)) in banks.iter_mut().zip(laws.iter_mut()) {
            let t0 = Instant::now();
            let u = std::hint::black_box(bank.command(std::hint::black_box(&x), &r));
            record(h, t0.elapsed());
            if *a == Algorithm::L1 {
                u_l1 = Some(u);
            }
        }
        let u = u_l1.expect("L1 is in Algorithm::ALL");
        // Keep the stand-alone L1 law consistent with the applied command.
        l1.track(&x, &r, &u);

        let t0 = Instant::now();
        x = std::hint::black_box(step(&design.vehicle, &x, &u, &delta, &cfg));
        record(&mut plant_step, t0.elapsed());
        tick_in_run += 1;
    }
    let mut out = vec![Timing::from("clock read (baseline)", &clock)];
    out.push(Timing::from(
        "L1 adaptation step (predictor + laws + filter)",
        &adapt,
    ));
    for (a, h) in &laws {
        out.push(Timing::from(
            &format!("{a} command (active + standby tracking)"),
            h,
        ));
    }
    out.push(Timing::from("plant RK4 step", &plant_step));
    Ok(out)
}

fn record(h: &mut Histogram<u64>, d: std::time::Duration) {
    let _ = h.record((d.as_nanos() as u64).max(1));
}
