//! The paper's section-5 comparisons, computed in-process and laid out claim by claim:
//! the fault-free step (Fig. 6), the hover fault (section 5.1, Figs. 8-11) on every rotor, the
//! intermittent fault during the step (section 5.2, Figs. 12-13) on every rotor, the fault
//! thresholds, and optionally the L1 threshold's sensitivity to its unpublished tunables.

use crate::error::ExperimentError;
use crate::metrics::{StabilityCriteria, errors, step_response, summarise, verdict};
use crate::runner::{RunConfig, run};
use crate::threshold::{ThresholdSearch, search};
use controller::design::{Discretisation, Eta2m, L1Params, Weights};
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use quad_wire::TickRecord;
use quad_wire::state::ix;
use serde::Serialize;
use std::fmt::Write as _;

/// The two controllers the paper compares.
const PAIR: [Algorithm; 2] = [Algorithm::Lqri, Algorithm::L1];
/// Fault depths of Figs. 8 and 10.
pub const HOVER_FAULT_DELTAS: [f64; 5] = [0.8, 0.6, 0.4, 0.35, 0.3];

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

/// A claim of the paper and what this implementation measures.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    pub claim: String,
    pub paper: String,
    pub measured: String,
    pub holds: bool,
}

/// Everything `bench compare` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub l1_params: String,
    pub physical_limit: f64,
    pub claims: Vec<Claim>,
    pub step: Vec<StepRow>,
    pub hover_fault: Vec<HoverFaultRow>,
    pub intermittent: Vec<IntermittentRow>,
    pub thresholds: Vec<ThresholdRow>,
    pub sweep: Vec<SweepRow>,
}

/// Output difference `y_a - y_b` of two records of the same tick, `[X Y Z psi]`.
pub(crate) fn deviation(a: &TickRecord, b: &TickRecord) -> [f64; 4] {
    let mut d = [0.0; 4];
    for (i, &s) in ix::OUTPUT.iter().enumerate() {
        d[i] = a.x[s] - b.x[s];
    }
    d
}

/// Sign changes of a series, ignoring values within 1 mm of zero (an oscillation count).
pub(crate) fn sign_changes(series: impl Iterator<Item = f64>) -> usize {
    let mut last = 0.0f64;
    let mut n = 0;
    for v in series.filter(|v| v.abs() > 1e-3) {
        if last != 0.0 && v.signum() != last.signum() {
            n += 1;
        }
        last = v;
    }
    n
}

fn step_rows(d: &Design) -> Result<Vec<StepRow>, ExperimentError> {
    let s = Scenario::step(10.0)?;
    PAIR.iter()
        .map(|&a| {
            let recs = run(d, &s, &RunConfig::new(a))?;
            let (sx, sy) = (
                step_response(&recs, ix::X, 1.0),
                step_response(&recs, ix::Y, 1.0),
            );
            let sum = summarise(&recs, 0, d.vehicle.u_max());
            Ok(StepRow {
                controller: a.to_string(),
                rise_time_x: sx.rise_time,
                rise_time_y: sy.rise_time,
                overshoot_x_percent: sx.overshoot_percent,
                overshoot_y_percent: sy.overshoot_percent,
                peak_abs_z: sum.peak_error[2],
                peak_abs_psi: sum.peak_error[3],
            })
        })
        .collect()
}

fn hover_fault_rows(d: &Design) -> Result<Vec<HoverFaultRow>, ExperimentError> {
    let crit = StabilityCriteria::default();
    let mut rows = Vec::new();
    for rotor in 1..=4 {
        for &delta in &HOVER_FAULT_DELTAS {
            let s = Scenario::hover_fault(rotor, delta, 1.0, 20.0)?;
            for &a in &PAIR {
                let recs = run(d, &s, &RunConfig::new(a))?;
                let sum = summarise(&recs, 1000, d.vehicle.u_max());
                rows.push(HoverFaultRow {
                    rotor,
                    delta,
                    controller: a.to_string(),
                    stable: verdict(&recs, &crit).is_stable(),
                    peak: sum.peak_error,
                    peak_voltage_faulty_rotor: sum.peak_voltage[rotor - 1],
                });
            }
        }
    }
    Ok(rows)
}

fn intermittent_rows(d: &Design) -> Result<Vec<IntermittentRow>, ExperimentError> {
    let crit = StabilityCriteria::default();
    let mut rows = Vec::new();
    for rotor in 1..=4 {
        let faulty = Scenario::intermittent(rotor, 0.5, 1.0, 3.0, 15.0)?;
        let clean = Scenario::step(15.0)?;
        for &a in &PAIR {
            let cfg = RunConfig::new(a);
            let rf = run(d, &faulty, &cfg)?;
            let rc = run(d, &clean, &cfg)?;
            let mut peak = [0.0f64; 4];
            let mut iae = [0.0f64; 4];
            let mut iae_error = [0.0f64; 4];
            for (f, c) in rf.iter().zip(&rc) {
                let dev = deviation(f, c);
                let e = errors(f);
                for i in 0..4 {
                    peak[i] = peak[i].max(dev[i].abs());
                    iae[i] += dev[i].abs() * quad_wire::DT;
                    iae_error[i] += e[i].abs() * quad_wire::DT;
                }
            }
            let after = rf.iter().zip(&rc).filter(|(f, _)| f.tick >= 3000);
            let osc = sign_changes(after.clone().map(|(f, c)| deviation(f, c)[0]))
                + sign_changes(after.map(|(f, c)| deviation(f, c)[1]));
            rows.push(IntermittentRow {
                rotor,
                controller: a.to_string(),
                stable: verdict(&rf, &crit).is_stable(),
                peak_deviation: peak,
                iae_deviation: iae,
                iae_error,
                oscillations_after_fault: osc,
            });
        }
    }
    Ok(rows)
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

/// Runs every comparison (and the sweep if asked).
pub fn compare(d: &Design, sweep: bool) -> Result<Report, ExperimentError> {
    let step = step_rows(d)?;
    let hover_fault = hover_fault_rows(d)?;
    let intermittent = intermittent_rows(d)?;
    let thresholds = threshold_rows(d, &[1, 2, 3, 4])?;
    let sweep = if sweep { sweep_rows(d)? } else { Vec::new() };
    let claims = claims(&step, &hover_fault, &intermittent, &thresholds);
    Ok(Report {
        l1_params: format!("{:?}", d.l1.params),
        physical_limit: d.vehicle.physical_delta_limit(),
        claims,
        step,
        hover_fault,
        intermittent,
        thresholds,
        sweep,
    })
}

fn find<T>(rows: &[T], pred: impl Fn(&T) -> bool) -> &T {
    rows.iter().find(|r| pred(r)).expect("row computed")
}

/// The paper's section-5 claims, in order: the fault-free step, then per rotor the hover-fault
/// deviations, the collapse at delta = 0.30, the thresholds and the intermittent fault.
fn claims(
    step: &[StepRow],
    hover: &[HoverFaultRow],
    inter: &[IntermittentRow],
    thr: &[ThresholdRow],
) -> Vec<Claim> {
    let mut c = vec![step_claim(step)];
    c.extend((1..=4).map(|rotor| hover_deviation_claim(hover, rotor)));
    c.extend((1..=4).map(|rotor| hover_collapse_claim(hover, rotor)));
    c.extend((1..=4).map(|rotor| threshold_claim(thr, rotor)));
    c.extend((1..=4).map(|rotor| intermittent_claim(inter, rotor)));
    c
}

/// Fig. 6: the fault-free step is comparable, LQR+I slightly faster but with more altitude and
/// yaw deviation.
fn step_claim(step: &[StepRow]) -> Claim {
    let (sq, sl) = (&step[0], &step[1]);
    Claim {
        claim: "Fig. 6: fault-free step comparable; LQR+I slightly faster with more altitude and yaw deviation".into(),
        paper: "qualitative".into(),
        measured: format!(
            "rise X: LQR+I {:.2} s, L1 {:.2} s; peak |Z|: LQR+I {:.4} m, L1 {:.4} m; peak |psi|: LQR+I {:.4}, L1 {:.4} rad",
            sq.rise_time_x, sl.rise_time_x, sq.peak_abs_z, sl.peak_abs_z, sq.peak_abs_psi, sl.peak_abs_psi
        ),
        holds: sl.peak_abs_z < sq.peak_abs_z && sl.peak_abs_psi < sq.peak_abs_psi,
    }
}

/// The LQR+I and L1 hover-fault rows of one rotor at one depth.
fn hover_pair(
    hover: &[HoverFaultRow],
    rotor: usize,
    delta: f64,
) -> (&HoverFaultRow, &HoverFaultRow) {
    let q = find(hover, |r| {
        r.rotor == rotor && r.delta == delta && r.controller == "lqri"
    });
    let l = find(hover, |r| {
        r.rotor == rotor && r.delta == delta && r.controller == "l1"
    });
    (q, l)
}

/// Section 5.1 (Figs. 8, 10): every peak deviation smaller with L1 at the four survivable depths.
fn hover_deviation_claim(hover: &[HoverFaultRow], rotor: usize) -> Claim {
    let mut smaller = 0;
    let mut total = 0;
    for &delta in &HOVER_FAULT_DELTAS[..4] {
        let (q, l) = hover_pair(hover, rotor, delta);
        for i in 0..4 {
            total += 1;
            if l.peak[i] < q.peak[i] {
                smaller += 1;
            }
        }
    }
    Claim {
        claim: format!(
            "5.1, rotor {rotor}: L1 deviations smaller than LQR+I at delta 0.8, 0.6, 0.4, 0.35"
        ),
        paper: "Figs. 8, 10 (rotor 1)".into(),
        measured: format!("{smaller} of {total} peak deviations (X, Y, Z, psi) smaller with L1"),
        holds: smaller == total,
    }
}

/// Section 5.1 (Figs. 10-11): at delta = 0.30 L1 stays stable and LQR+I does not.
fn hover_collapse_claim(hover: &[HoverFaultRow], rotor: usize) -> Claim {
    let (q, l) = hover_pair(hover, rotor, 0.3);
    Claim {
        claim: format!("5.1, rotor {rotor}: at delta = 0.30 L1 is stable and LQR+I is not"),
        paper: "Figs. 10-11 (rotor 1)".into(),
        measured: format!(
            "L1 {}, LQR+I {}",
            verdict_word(l.stable),
            verdict_word(q.stable)
        ),
        holds: l.stable && !q.stable,
    }
}

/// Section 5.1: the stability thresholds, LQR+I near 0.34 and L1 near 0.27.
fn threshold_claim(thr: &[ThresholdRow], rotor: usize) -> Claim {
    let q = find(thr, |r| r.rotor == rotor && r.controller == "lqri");
    let l = find(thr, |r| r.rotor == rotor && r.controller == "l1");
    Claim {
        claim: format!(
            "5.1, rotor {rotor}: thresholds, LQR+I unstable below ~0.34, L1 below ~0.27"
        ),
        paper: "0.34 / 0.27 (rotor 1)".into(),
        measured: format!(
            "LQR+I unstable at {}, stable at {:.4}; L1 unstable at {}, stable at {:.4}",
            fmt_opt(q.unstable),
            q.stable,
            fmt_opt(l.unstable),
            l.stable
        ),
        holds: l.stable <= 0.27 && q.stable > l.stable,
    }
}

/// Section 5.2 (Fig. 12): under the intermittent fault L1 is less oscillatory and deviates less.
fn intermittent_claim(inter: &[IntermittentRow], rotor: usize) -> Claim {
    let q = find(inter, |r| r.rotor == rotor && r.controller == "lqri");
    let l = find(inter, |r| r.rotor == rotor && r.controller == "l1");
    let sum = |a: [f64; 4]| a.iter().sum::<f64>();
    Claim {
        claim: format!(
            "5.2, rotor {rotor} at 0.5 for 1-3 s: L1 less oscillatory, smaller deviations"
        ),
        paper: "Fig. 12 (rotor 2)".into(),
        measured: format!(
            "sum of IAE deviation: LQR+I {:.3}, L1 {:.3}; peak X/Y deviation LQR+I {:.3}/{:.3} m, L1 {:.3}/{:.3} m; sign changes after 3 s: LQR+I {}, L1 {}",
            sum(q.iae_deviation),
            sum(l.iae_deviation),
            q.peak_deviation[0],
            q.peak_deviation[1],
            l.peak_deviation[0],
            l.peak_deviation[1],
            q.oscillations_after_fault,
            l.oscillations_after_fault
        ),
        holds: sum(l.iae_deviation) < sum(q.iae_deviation)
            && (0..4).all(|i| l.peak_deviation[i] < q.peak_deviation[i]),
    }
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
        self.claims_table(&mut s);
        self.step_table(&mut s);
        self.hover_fault_table(&mut s);
        self.intermittent_table(&mut s);
        self.threshold_table(&mut s);
        if !self.sweep.is_empty() {
            self.sweep_table(&mut s);
        }
        s
    }

    /// Each claim with the paper's figure, the measurement and whether it holds.
    fn claims_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "## Claims\n\n| claim | paper | measured | holds |\n|---|---|---|---|"
        );
        for c in &self.claims {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                c.claim,
                c.paper,
                c.measured,
                if c.holds { "yes" } else { "NO" }
            );
        }
    }

    /// Fig. 6: the fault-free 1 m XY step.
    fn step_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## Fig. 6: fault-free 1 m XY step\n\n| controller | rise X (s) | rise Y (s) | overshoot X (%) | overshoot Y (%) | peak abs Z (m) | peak abs psi (rad) |\n|---|---|---|---|---|---|---|"
        );
        for r in &self.step {
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.4} | {:.4} |",
                r.controller,
                r.rise_time_x,
                r.rise_time_y,
                r.overshoot_x_percent,
                r.overshoot_y_percent,
                r.peak_abs_z,
                r.peak_abs_psi
            );
        }
    }

    /// Section 5.1: peak deviations after the hover fault, per rotor, depth and controller.
    fn hover_fault_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## 5.1: hover fault at t = 1 s, peak deviation after the fault\n\n| rotor | delta | controller | verdict | X (m) | Y (m) | Z (m) | psi (rad) | faulty rotor peak V |\n|---|---|---|---|---|---|---|---|---|"
        );
        for r in &self.hover_fault {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} |",
                r.rotor,
                r.delta,
                r.controller,
                verdict_word(r.stable),
                r.peak[0],
                r.peak[1],
                r.peak[2],
                r.peak[3],
                r.peak_voltage_faulty_rotor
            );
        }
    }

    /// Section 5.2: deviation from the fault-free run under the intermittent fault.
    fn intermittent_table(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n## 5.2: rotor at 0.5 for 1 <= t < 3 s during the XY step (deviation from the fault-free run)\n\n| rotor | controller | verdict | peak X | peak Y | peak Z | peak psi | IAE X | IAE Y | IAE Z | IAE psi | sign changes after 3 s |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in &self.intermittent {
            let (p, i) = (r.peak_deviation, r.iae_deviation);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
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
                r.oscillations_after_fault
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
