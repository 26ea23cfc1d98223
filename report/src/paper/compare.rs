//! `bench compare`: the paper's section-5 comparisons, computed in-process on every rotor and
//! judged by [`crate::paper::claims`]: the fault-free step (Fig. 6), the hover fault (section 5.1,
//! Figs. 8-11) on every rotor, the intermittent fault during the step (section 5.2,
//! Figs. 12-13) on every rotor, the fault thresholds, the two L1 adaptation laws side by side,
//! and optionally the L1 threshold's sensitivity to its unpublished tunables.

use crate::paper::claims::{
    self, Claim, Evidence, HOVER_DELTAS, HoverRun, INTERMITTENT_DELTA, IntermittentRun, PAIR,
    Threshold, deviation, settled_ripple, sign_changes,
};
use nalgebra::Vector4;
use quad_engine::TickRecord;
use quad_engine::control::design::adaptation_loop;
use quad_engine::control::design::{Adaptation, Discretisation, Eta2m, L1Params, Weights};
use quad_engine::control::{Algorithm, Design};
use quad_engine::scenario::Scenario;
use quad_engine::sim::error::ExperimentError;
use quad_engine::sim::metrics::{StabilityCriteria, errors, step_response, summarise, verdict};
use quad_engine::sim::runner::{RunConfig, run};
use quad_engine::sim::threshold::{ThresholdSearch, search};
use quad_engine::state::ix;
use serde::Serialize;
use std::fmt::Write as _;

/// Length of the section-5.1 runs and of the 5.2 runs, s.
const HOVER_FAULT_SECONDS: f64 = 20.0;
const INTERMITTENT_SECONDS: f64 = 15.0;
const STEP_SECONDS: f64 = 10.0;

/// Fig. 6: failure-free 1 m step in X and Y.
#[derive(Clone, Debug, Serialize)]
pub struct StepRow {
    pub controller: String,
    pub rise_time_x: f64,
    pub rise_time_y: f64,
    pub overshoot_x_percent: f64,
    pub overshoot_y_percent: f64,
    pub peak_abs_z: f64,
    pub peak_abs_psi: f64,
    /// Largest command ripple from 1 s after the step (V, [`claims::settled_ripple`]).
    pub settled_ripple: f64,
}

/// Section 5.1: one controller, one rotor, one depth.
#[derive(Clone, Debug, Serialize)]
pub struct HoverFaultRow {
    pub rotor: usize,
    pub delta: f64,
    pub controller: String,
    pub stable: bool,
    /// Peak |X|, |Y|, |Z|, |psi| after the fault (m, m, m, rad).
    pub peak: [f64; 4],
    pub peak_voltage_faulty_rotor: f64,
    /// Largest command ripple from 1 s after the fault (V).
    pub settled_ripple: f64,
}

/// Section 5.2: one controller, one rotor.
#[derive(Clone, Debug, Serialize)]
pub struct IntermittentRow {
    pub rotor: usize,
    pub controller: String,
    pub stable: bool,
    /// Peak deviation from the same controller's fault-free step response, `[X Y Z psi]`.
    pub peak_deviation: [f64; 4],
    /// Integrated absolute deviation from the fault-free response (m s, rad s).
    pub iae_deviation: [f64; 4],
    /// Integrated absolute tracking error `|y - r|` over the whole run.
    pub iae_error: [f64; 4],
    /// Sign changes of the X and Y deviation after the fault clears (oscillation count).
    pub oscillations_after_fault: usize,
    /// Largest command ripple from 1 s after the fault clears (V).
    pub settled_ripple: f64,
}

/// Stability boundary of one controller on one rotor.
#[derive(Clone, Debug, Serialize)]
pub struct ThresholdRow {
    pub rotor: usize,
    pub controller: String,
    pub stable: f64,
    pub unstable: Option<f64>,
}

/// One point of the L1 sensitivity sweep (rotor 1).
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    pub k: f64,
    pub gamma: f64,
    pub eta2m: String,
    pub discretisation: String,
    pub stable: f64,
    pub unstable: Option<f64>,
}

/// One L1 adaptation law beside the other: what the issue of the 22 Hz ripple measures.
#[derive(Clone, Debug, Serialize)]
pub struct LawRow {
    pub adaptation: String,
    /// The linearised sampled adaptation loop at `||x||_L_inf = 1` (the settled 1 m step):
    /// its slowest mode's modulus per tick and frequency (`adaptation_loop::mode`).
    pub loop_modulus: f64,
    pub loop_frequency_hz: f64,
    /// Settled ripple (V): the failure-free step, the worst rotor-1 5.1 run, the 5.2 run.
    pub step_ripple: f64,
    pub hover_fault_ripple: f64,
    pub intermittent_ripple: f64,
    /// The 120 s step: ripple in the 10-20 s windows and in the last 10 s (V).
    pub long_step_ripple: (f64, f64),
    /// Rotor-1 threshold (stable at), with every command on time and one tick late.
    pub threshold: f64,
    pub threshold_one_tick_late: f64,
}

/// Everything `bench compare` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub l1_params: String,
    pub physical_limit: f64,
    pub claims: Vec<Claim>,
    pub laws: Vec<LawRow>,
    pub step: Vec<StepRow>,
    pub hover_fault: Vec<HoverFaultRow>,
    pub intermittent: Vec<IntermittentRow>,
    pub thresholds: Vec<ThresholdRow>,
    pub sweep: Vec<SweepRow>,
}

/// Every in-process run `bench compare` judges, records kept: the step, the long step, the
/// 5.1 runs and the 5.2 runs (with their fault-free steps) of every rotor, both controllers.
struct Runs {
    step: [Vec<TickRecord>; 2],
    long_step: [Vec<TickRecord>; 2],
    /// (rotor, delta, algorithm, records).
    hover: Vec<(usize, f64, Algorithm, Vec<TickRecord>)>,
    /// (rotor, algorithm, faulty, clean).
    intermittent: Vec<(usize, Algorithm, Vec<TickRecord>, Vec<TickRecord>)>,
}

impl Runs {
    fn new(d: &Design) -> Result<Self, ExperimentError> {
        let both = |s: &Scenario| -> Result<[Vec<TickRecord>; 2], ExperimentError> {
            Ok([
                run(d, s, &RunConfig::new(PAIR[0]))?,
                run(d, s, &RunConfig::new(PAIR[1]))?,
            ])
        };
        let mut hover = Vec::new();
        let mut intermittent = Vec::new();
        let clean = both(&Scenario::step(INTERMITTENT_SECONDS)?)?;
        for rotor in 1..=4 {
            for &delta in &HOVER_DELTAS {
                let s =
                    Scenario::hover_fault(rotor, delta, claims::FAULT_TIME, HOVER_FAULT_SECONDS)?;
                for (a, recs) in PAIR.into_iter().zip(both(&s)?) {
                    hover.push((rotor, delta, a, recs));
                }
            }
            let s = Scenario::intermittent(
                rotor,
                INTERMITTENT_DELTA,
                claims::FAULT_TIME,
                claims::INTERMITTENT_TO,
                INTERMITTENT_SECONDS,
            )?;
            for (k, (a, recs)) in PAIR.into_iter().zip(both(&s)?).enumerate() {
                intermittent.push((rotor, a, recs, clean[k].clone()));
            }
        }
        Ok(Self {
            step: both(&Scenario::step(STEP_SECONDS)?)?,
            long_step: claims::long_steps(d)?,
            hover,
            intermittent,
        })
    }

    fn evidence<'a>(&'a self, d: &'a Design, thresholds: &[ThresholdRow]) -> Evidence<'a> {
        Evidence {
            design: d,
            step: [&self.step[0], &self.step[1]],
            long_step: [&self.long_step[0], &self.long_step[1]],
            hover: self
                .hover
                .iter()
                .map(|(rotor, delta, algorithm, records)| HoverRun {
                    rotor: *rotor,
                    delta: *delta,
                    algorithm: *algorithm,
                    records,
                })
                .collect(),
            intermittent: self
                .intermittent
                .iter()
                .map(|(rotor, algorithm, faulty, clean)| IntermittentRun {
                    rotor: *rotor,
                    algorithm: *algorithm,
                    faulty,
                    clean,
                })
                .collect(),
            thresholds: thresholds
                .iter()
                .map(|t| Threshold {
                    rotor: t.rotor,
                    algorithm: t.controller.parse().expect("a controller name"),
                    stable: t.stable,
                    unstable: t.unstable,
                })
                .collect(),
        }
    }
}

fn step_rows(d: &Design, runs: &Runs) -> Vec<StepRow> {
    PAIR.iter()
        .zip(&runs.step)
        .map(|(&a, recs)| {
            let (sx, sy) = (
                step_response(recs, ix::X, 1.0),
                step_response(recs, ix::Y, 1.0),
            );
            let sum = summarise(recs, 0, d.vehicle.u_max());
            StepRow {
                controller: a.to_string(),
                rise_time_x: sx.rise_time,
                rise_time_y: sy.rise_time,
                overshoot_x_percent: sx.overshoot_percent,
                overshoot_y_percent: sy.overshoot_percent,
                peak_abs_z: sum.peak_error[2],
                peak_abs_psi: sum.peak_error[3],
                settled_ripple: settled_ripple(recs),
            }
        })
        .collect()
}

fn hover_fault_rows(d: &Design, runs: &Runs) -> Vec<HoverFaultRow> {
    let crit = StabilityCriteria::default();
    runs.hover
        .iter()
        .map(|(rotor, delta, a, recs)| {
            let sum = summarise(recs, 1000, d.vehicle.u_max());
            HoverFaultRow {
                rotor: *rotor,
                delta: *delta,
                controller: a.to_string(),
                stable: verdict(recs, &crit).is_stable(),
                peak: sum.peak_error,
                peak_voltage_faulty_rotor: sum.peak_voltage[rotor - 1],
                settled_ripple: settled_ripple(recs),
            }
        })
        .collect()
}

fn intermittent_rows(runs: &Runs) -> Vec<IntermittentRow> {
    let crit = StabilityCriteria::default();
    runs.intermittent
        .iter()
        .map(|(rotor, a, rf, rc)| {
            let mut peak = [0.0f64; 4];
            let mut iae = [0.0f64; 4];
            let mut iae_error = [0.0f64; 4];
            for (f, c) in rf.iter().zip(rc) {
                let dev = deviation(f, c);
                let e = errors(f);
                for i in 0..4 {
                    peak[i] = peak[i].max(dev[i].abs());
                    iae[i] += dev[i].abs() * quad_engine::DT;
                    iae_error[i] += e[i].abs() * quad_engine::DT;
                }
            }
            let after = rf.iter().zip(rc).filter(|(f, _)| f.tick >= 3000);
            let osc = sign_changes(after.clone().map(|(f, c)| deviation(f, c)[0]))
                + sign_changes(after.map(|(f, c)| deviation(f, c)[1]));
            IntermittentRow {
                rotor: *rotor,
                controller: a.to_string(),
                stable: verdict(rf, &crit).is_stable(),
                peak_deviation: peak,
                iae_deviation: iae,
                iae_error,
                oscillations_after_fault: osc,
                settled_ripple: settled_ripple(rf),
            }
        })
        .collect()
}

fn threshold_rows(d: &Design, rotors: &[usize]) -> Result<Vec<ThresholdRow>, ExperimentError> {
    let mut rows = Vec::new();
    for &rotor in rotors {
        for &a in &PAIR {
            let s = ThresholdSearch {
                rotor,
                ..Default::default()
            };
            let t = search(d, &RunConfig::new(a), &s)?;
            rows.push(ThresholdRow {
                rotor,
                controller: a.to_string(),
                stable: t.stable,
                unstable: t.unstable,
            });
        }
    }
    Ok(rows)
}

/// The rotor-1 threshold of `a` under `d`, every command `delay_ticks` late.
fn rotor1_threshold(d: &Design, a: Algorithm, delay_ticks: usize) -> Result<f64, ExperimentError> {
    let cfg = RunConfig {
        delay_ticks,
        ..RunConfig::new(a)
    };
    Ok(search(d, &cfg, &ThresholdSearch::default())?.stable)
}

/// Both adaptation laws, side by side, on the cases of the ripple: the loop's mode, the settled
/// ripple of the step, the rotor-1 5.1 runs, the 5.2 run and the 120 s step, and the threshold.
fn law_rows(d: &Design) -> Result<Vec<LawRow>, ExperimentError> {
    let mut rows = Vec::new();
    for adaptation in [Adaptation::PiecewiseConstant, Adaptation::Gradient] {
        let params = L1Params {
            adaptation,
            ..d.l1.params
        };
        let dl = Design::with_params(&d.vehicle, Weights::default(), params)?;
        let l1 = RunConfig::new(Algorithm::L1);
        let ripple = |s: Scenario| -> Result<f64, ExperimentError> {
            Ok(settled_ripple(&run(&dl, &s, &l1)?))
        };
        let mut hover = 0.0f64;
        for &delta in &HOVER_DELTAS {
            hover = hover.max(ripple(Scenario::hover_fault(
                claims::HOVER_ROTOR,
                delta,
                claims::FAULT_TIME,
                HOVER_FAULT_SECONDS,
            )?)?);
        }
        let mode = adaptation_loop::mode(&dl.l1, adaptation, 1.0, &Vector4::zeros())?;
        rows.push(LawRow {
            adaptation: adaptation.to_string(),
            loop_modulus: mode.spectral_radius,
            loop_frequency_hz: mode.frequency_hz,
            step_ripple: ripple(Scenario::step(STEP_SECONDS)?)?,
            hover_fault_ripple: hover,
            intermittent_ripple: ripple(Scenario::intermittent(
                claims::INTERMITTENT_ROTOR,
                INTERMITTENT_DELTA,
                claims::FAULT_TIME,
                claims::INTERMITTENT_TO,
                INTERMITTENT_SECONDS,
            )?)?,
            long_step_ripple: claims::ripple_growth(&claims::long_steps(&dl)?[1]),
            threshold: rotor1_threshold(&dl, Algorithm::L1, 0)?,
            threshold_one_tick_late: rotor1_threshold(&dl, Algorithm::L1, 1)?,
        });
    }
    Ok(rows)
}

fn l1_threshold(d: &Design, params: L1Params) -> Result<SweepRow, ExperimentError> {
    let d = Design::with_params(&d.vehicle, Weights::default(), params)?;
    let t = search(
        &d,
        &RunConfig::new(Algorithm::L1),
        &ThresholdSearch::default(),
    )?;
    Ok(SweepRow {
        k: params.k,
        gamma: params.gamma,
        eta2m: params.eta2m.to_string(),
        discretisation: format!("{:?}", params.discretisation).to_lowercase(),
        stable: t.stable,
        unstable: t.unstable,
    })
}

fn sweep_rows(d: &Design) -> Result<Vec<SweepRow>, ExperimentError> {
    let base = d.l1.params;
    let mut rows = Vec::new();
    for &k in &[2.0, 5.0, 10.0, 20.0, 50.0] {
        for &gamma in &[100.0, 1000.0, 10000.0] {
            rows.push(l1_threshold(d, L1Params { k, gamma, ..base })?);
        }
    }
    for eta2m in [Eta2m::Off, Eta2m::LowPass(5.0), Eta2m::LowPass(20.0)] {
        rows.push(l1_threshold(d, L1Params { eta2m, ..base })?);
    }
    rows.push(l1_threshold(
        d,
        L1Params {
            discretisation: Discretisation::Euler,
            ..base
        },
    )?);
    Ok(rows)
}

/// Runs every comparison (and the sweep if asked) and judges the claims.
pub fn compare(d: &Design, sweep: bool) -> Result<Report, ExperimentError> {
    let runs = Runs::new(d)?;
    let thresholds = threshold_rows(d, &[1, 2, 3, 4])?;
    let claims = claims::claims(&runs.evidence(d, &thresholds));
    Ok(Report {
        l1_params: format!("{:?}", d.l1.params),
        physical_limit: d.vehicle.physical_delta_limit(),
        claims,
        laws: law_rows(d)?,
        step: step_rows(d, &runs),
        hover_fault: hover_fault_rows(d, &runs),
        intermittent: intermittent_rows(&runs),
        thresholds,
        sweep: if sweep { sweep_rows(d)? } else { Vec::new() },
    })
}

fn verdict_word(stable: bool) -> &'static str {
    if stable { "stable" } else { "unstable" }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4}"))
}

impl Report {
    /// The report as Markdown tables.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Section 5, in-process\n\nL1 parameters: {}\n",
            self.l1_params
        );
        s.push_str(&claims::markdown_table(&self.claims));
        self.law_table(&mut s);
        self.step_table(&mut s);
        self.hover_fault_table(&mut s);
        self.intermittent_table(&mut s);
        self.threshold_table(&mut s);
        if !self.sweep.is_empty() {
            self.sweep_table(&mut s);
        }
        s
    }

    /// Both adaptation laws side by side (the cause of the 22 Hz ripple and its remedy).
    fn law_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## The L1 adaptation laws side by side\n\nSettled ripple: peak to peak of each rotor's delivered voltage about its 51-tick moving average, worst rotor, worst 1 s window from 1 s after the last event. Loop mode: the linearised sampled adaptation loop at ||x|| = 1 (`quad_engine::control::design::adaptation_loop`).\n\n| adaptation | loop mode modulus per tick | its frequency (Hz) | step ripple (V) | 5.1 rotor 1 ripple, worst depth (V) | 5.2 ripple (V) | 120 s step ripple 10-20 s / last 10 s (V) | rotor-1 threshold | one tick late |\n|---|---|---|---|---|---|---|---|---|"
        );
        for r in &self.laws {
            let _ = writeln!(
                s,
                "| {} | {:.6} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} / {:.4} | {:.4} | {:.4} |",
                r.adaptation,
                r.loop_modulus,
                r.loop_frequency_hz,
                r.step_ripple,
                r.hover_fault_ripple,
                r.intermittent_ripple,
                r.long_step_ripple.0,
                r.long_step_ripple.1,
                r.threshold,
                r.threshold_one_tick_late
            );
        }
    }

    /// Fig. 6: the fault-free 1 m XY step.
    fn step_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## Fig. 6: fault-free 1 m XY step\n\n| controller | rise X (s) | rise Y (s) | overshoot X (%) | overshoot Y (%) | peak abs Z (m) | peak abs psi (rad) | settled ripple (V) |\n|---|---|---|---|---|---|---|---|"
        );
        for r in &self.step {
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.4} | {:.4} | {:.4} |",
                r.controller,
                r.rise_time_x,
                r.rise_time_y,
                r.overshoot_x_percent,
                r.overshoot_y_percent,
                r.peak_abs_z,
                r.peak_abs_psi,
                r.settled_ripple
            );
        }
    }

    /// Section 5.1: peak deviations after the hover fault, per rotor, depth and controller.
    fn hover_fault_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## 5.1: hover fault at t = 1 s, peak deviation after the fault\n\n| rotor | delta | controller | verdict | X (m) | Y (m) | Z (m) | psi (rad) | faulty rotor peak V | settled ripple (V) |\n|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &self.hover_fault {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:.4} |",
                r.rotor,
                r.delta,
                r.controller,
                verdict_word(r.stable),
                r.peak[0],
                r.peak[1],
                r.peak[2],
                r.peak[3],
                r.peak_voltage_faulty_rotor,
                r.settled_ripple
            );
        }
    }

    /// Section 5.2: deviation from the fault-free run under the intermittent fault.
    fn intermittent_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## 5.2: rotor at 0.5 for 1 <= t < 3 s during the XY step (deviation from the fault-free run)\n\n| rotor | controller | verdict | peak X | peak Y | peak Z | peak psi | IAE X | IAE Y | IAE Z | IAE psi | sign changes after 3 s | settled ripple (V) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &self.intermittent {
            let (p, i) = (r.peak_deviation, r.iae_deviation);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {:.4} |",
                r.rotor,
                r.controller,
                verdict_word(r.stable),
                p[0],
                p[1],
                p[2],
                p[3],
                i[0],
                i[1],
                i[2],
                i[3],
                r.oscillations_after_fault,
                r.settled_ripple
            );
        }
    }

    /// Section 5.1: the bisected fault thresholds against the physical limit.
    fn threshold_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## Fault thresholds (5.1, bisection to 0.001; physical limit {:.4})\n\n| rotor | controller | unstable at | stable at |\n|---|---|---|---|",
            self.physical_limit
        );
        for r in &self.thresholds {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.4} |",
                r.rotor,
                r.controller,
                fmt_opt(r.unstable),
                r.stable
            );
        }
    }

    /// The L1 threshold's sensitivity to its unpublished tunables (rotor 1).
    fn sweep_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## L1 threshold sensitivity (rotor 1)\n\n| k | Gamma | eta_2m | discretisation | unstable at | stable at |\n|---|---|---|---|---|---|"
        );
        for r in &self.sweep {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.4} |",
                r.k,
                r.gamma,
                r.eta2m,
                r.discretisation,
                fmt_opt(r.unstable),
                r.stable
            );
        }
    }
}
