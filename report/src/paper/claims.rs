//! The paper's claims, once: the numbers it prints (one place), one criterion per claim, and
//! the verdict with its reason. `bench compare` (in-process, every rotor) and `bench paper`
//! (three processes, the paper's rotors) gather an [`Evidence`] from their own runs and both
//! call [`claims`], so the two reports judge by the same rules.
//!
//! The rules, each from the paper's wording, the same for both controllers:
//! - a printed number is reproduced when it agrees to the digits printed (within half a unit of
//!   the last printed digit): K1 (eq. 50), `v_h` (eq. 49), the fault range, the 8.76 V limit,
//!   and the thresholds "delta_1 <~ 0.34" and "<~ 0.27" (0.005 either side);
//! - an ordering ("smaller deviations", "a greater range", "faster response", "less
//!   oscillatory") is reproduced when it holds on every quantity named, at every depth shown;
//! - "slightly faster" (Fig. 6) is faster by at most [`SLIGHTLY`] of the slower rise time,
//!   since the paper calls the two responses "fairly comparable";
//! - the smooth voltages of Figs. 7, 11 and 13: the L1 command ripple ([`settled_ripple`]) at
//!   most [`SMOOTH_RIPPLE`] in every 1 s window from 1 s after the last event, in every stable
//!   run, and not growing over a long step.

use quad_engine::TickRecord;
use quad_engine::control::{Algorithm, Design};
use quad_engine::scenario::Scenario;
use quad_engine::sim::error::ExperimentError;
use quad_engine::sim::metrics::{
    StabilityCriteria, errors, ripple_by_second, step_response, summarise, verdict,
};
use quad_engine::sim::runner::{RunConfig, run};
use quad_engine::state::ix;
use serde::Serialize;

// ---- What the paper prints (sections 4-5) ----

/// The two controllers the paper compares.
pub const PAIR: [Algorithm; 2] = [Algorithm::Lqri, Algorithm::L1];
/// Eq. 50 exactly as printed (rows 3-4, column 5 included).
pub const K1_PRINTED: [[f64; 12]; 4] = [
    [
        -11.46, 0.0, -8.86, 0.0, 14.9, 6.27, -7.07, 0.0, -5.0, 0.0, 56.5, 5.0,
    ],
    [
        0.0, -11.46, -8.86, -14.9, 0.0, -6.27, 0.0, -7.07, -5.0, -56.5, 0.0, -5.0,
    ],
    [
        11.46, 0.0, -8.86, 0.0, 0.0, 6.27, 7.07, 0.0, -5.0, 0.0, -56.5, 5.0,
    ],
    [
        0.0, 11.46, -8.86, 14.9, 14.9, -6.27, 0.0, 7.07, -5.0, 56.5, 0.0, -5.0,
    ],
];
/// Eq. 49's hover voltage, V.
pub const PAPER_VH: f64 = 7.28;
/// Section 5's lower end of the survivable fault range.
pub const PAPER_RANGE: f64 = 0.2420;
/// Section 5.1's reduced supply voltage at delta = 0.35, V.
pub const PAPER_LIMIT_035: f64 = 8.76;
/// Section 5.1: "values of delta_1 <~ 0.34 (LQR+I), <~ 0.27 (L1) result in an unstable
/// response", in [`PAIR`] order.
pub const PAPER_THRESHOLDS: [f64; 2] = [0.34, 0.27];
/// Section 5.1 (eq. 63): the fault strikes rotor 1 at t = 1 s.
pub const HOVER_ROTOR: usize = 1;
pub const FAULT_TIME: f64 = 1.0;
/// Section 5.1 (Figs. 8-11): the depths. The paper plots 0.35 for LQR+I (Fig. 8) and 0.3 for
/// L1 (Fig. 10) beside 0.4, 0.6 and 0.8; both controllers run at all five.
pub const HOVER_DELTAS: [f64; 5] = [0.3, 0.35, 0.4, 0.6, 0.8];
/// Section 5.2 (eq. 64): rotor 2 at 0.5 for 1 <= t < 3 s during the 1 m XY step.
pub const INTERMITTENT_ROTOR: usize = 2;
pub const INTERMITTENT_DELTA: f64 = 0.5;
pub const INTERMITTENT_TO: f64 = 3.0;

// ---- The criteria's own constants ----

/// "Slightly faster": the faster rise time is at most this fraction shorter than the slower.
pub const SLIGHTLY: f64 = 0.25;
/// Largest settled command ripple that counts as a smooth voltage, V.
pub const SMOOTH_RIPPLE: f64 = 0.02;
/// Length of the long failure-free step on which the ripple must not grow, s.
pub const LONG_STEP: f64 = 120.0;
/// Ripple below which a long step's last 10 s do not count as grown, V.
pub const GROWTH_FLOOR: f64 = 0.001;
/// Position band (m) for the recovery time after a fault.
pub const RECOVERY_BAND: f64 = 0.02;

/// A claim of the paper beside what was measured.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    pub claim: String,
    /// Where the paper says it, and its number if it gives one.
    pub paper: String,
    pub measured: String,
    pub reproduced: bool,
    /// The criterion met, or why it was not.
    pub reason: String,
}

fn claim(claim: &str, paper: &str, measured: String, ok: bool, yes: &str, no: String) -> Claim {
    Claim {
        claim: claim.into(),
        paper: paper.into(),
        measured,
        reproduced: ok,
        reason: if ok { yes.into() } else { no },
    }
}

/// A section-5.1 run: rotor `rotor` drops to `delta` at [`FAULT_TIME`] from hover.
pub struct HoverRun<'a> {
    pub rotor: usize,
    pub delta: f64,
    pub algorithm: Algorithm,
    pub records: &'a [TickRecord],
}

/// A section-5.2 run and the same controller's fault-free step of the same length.
pub struct IntermittentRun<'a> {
    pub rotor: usize,
    pub algorithm: Algorithm,
    pub faulty: &'a [TickRecord],
    pub clean: &'a [TickRecord],
}

/// A bisected fault threshold from hover.
#[derive(Clone, Copy, Debug)]
pub struct Threshold {
    pub rotor: usize,
    pub algorithm: Algorithm,
    pub stable: f64,
    pub unstable: Option<f64>,
}

/// Everything the claims are judged on. The runs of each case are given for both controllers.
pub struct Evidence<'a> {
    pub design: &'a Design,
    /// The failure-free 1 m XY step (Fig. 6), in [`PAIR`] order.
    pub step: [&'a [TickRecord]; 2],
    /// The same step over [`LONG_STEP`] seconds ([`long_steps`]), in [`PAIR`] order.
    pub long_step: [&'a [TickRecord]; 2],
    pub hover: Vec<HoverRun<'a>>,
    pub intermittent: Vec<IntermittentRun<'a>>,
    pub thresholds: Vec<Threshold>,
}

/// The long failure-free steps of both controllers, in-process.
pub fn long_steps(d: &Design) -> Result<[Vec<TickRecord>; 2], ExperimentError> {
    let s = Scenario::step(LONG_STEP)?;
    Ok([
        run(d, &s, &RunConfig::new(PAIR[0]))?,
        run(d, &s, &RunConfig::new(PAIR[1]))?,
    ])
}

impl Evidence<'_> {
    fn hover_run(&self, rotor: usize, delta: f64, a: Algorithm) -> Option<&HoverRun<'_>> {
        self.hover
            .iter()
            .find(|r| r.rotor == rotor && r.delta == delta && r.algorithm == a)
    }
    fn threshold(&self, rotor: usize, a: Algorithm) -> Option<&Threshold> {
        self.thresholds
            .iter()
            .find(|t| t.rotor == rotor && t.algorithm == a)
    }
    /// The rotors with hover runs, in order.
    fn hover_rotors(&self) -> Vec<usize> {
        let mut r: Vec<usize> = self.hover.iter().map(|h| h.rotor).collect();
        r.sort_unstable();
        r.dedup();
        r
    }
}

/// Every claim the evidence covers, in the paper's order.
pub fn claims(e: &Evidence) -> Vec<Claim> {
    let mut c = design_claims(e.design);
    c.extend(step_claims(e));
    let mut rotors: Vec<usize> = e.thresholds.iter().map(|t| t.rotor).collect();
    rotors.sort_unstable();
    rotors.dedup();
    for rotor in rotors {
        c.extend(threshold_claims(e, rotor));
    }
    c.extend(saturation_claims(e));
    for rotor in e.hover_rotors() {
        c.extend(deviation_claims(e, rotor));
    }
    for run in e.intermittent.iter().filter(|r| r.algorithm == PAIR[1]) {
        c.extend(intermittent_claims(e, run.rotor));
    }
    c.push(smoothness_claim(e));
    c
}

/// Decimals the paper prints for a value.
fn printed_decimals(v: f64) -> i32 {
    format!("{v}")
        .split('.')
        .nth(1)
        .map_or(0, |d| d.len() as i32)
}

/// Half a unit of the last digit the paper prints of `v` (at least of the first decimal), for
/// a value whose printed form has no trailing zero (K1, the thresholds).
pub fn printed_precision(v: f64) -> f64 {
    half_unit(printed_decimals(v).max(1))
}

/// Eq. 50: entries of K1 that differ from the printed ones beyond their printed digits, as
/// (row, column, printed, designed), 1-based.
pub fn k1_mismatches(d: &Design) -> Vec<(usize, usize, f64, f64)> {
    let mut out = Vec::new();
    for (i, row) in K1_PRINTED.iter().enumerate() {
        for (j, &p) in row.iter().enumerate() {
            if (d.k1[(i, j)] - p).abs() > printed_precision(p) {
                out.push((i + 1, j + 1, p, d.k1[(i, j)]));
            }
        }
    }
    out
}

/// Half a unit of the `decimals`-th decimal.
fn half_unit(decimals: i32) -> f64 {
    0.5 * 10f64.powi(-decimals) + 1e-12
}

/// A number printed with `decimals` decimals against the computed one, to the printed digits.
fn printed_claim(
    what: &str,
    (paper, decimals): (f64, i32),
    unit: &str,
    got: f64,
    how: String,
) -> Claim {
    let tol = half_unit(decimals);
    let prec = decimals as usize;
    let ok = (got - paper).abs() <= tol;
    claim(
        what,
        &format!("{paper:.prec$}{unit}"),
        how,
        ok,
        "same to the printed digits",
        format!(
            "{got:.4}{unit} differs from the printed {paper:.prec$} by {:.4}, more than half a unit of its last digit ({tol:.5})",
            (got - paper).abs()
        ),
    )
}

/// The design claims: K1 (eq. 50), v_h (eq. 49), the fault range and the 8.76 V limit.
fn design_claims(d: &Design) -> Vec<Claim> {
    let bad = k1_mismatches(d);
    let listed: Vec<String> = bad
        .iter()
        .map(|(i, j, p, g)| format!("row {i} col {j}: printed {p}, designed {g:.3}"))
        .collect();
    let only_misprints = bad.iter().all(|&(i, j, _, _)| j == 5 && (i == 3 || i == 4));
    let vh = d.vehicle.hover_voltage();
    let limit = d.vehicle.physical_delta_limit();
    let v035 = 0.35f64.sqrt() * d.vehicle.v_max;
    vec![
        claim(
            "Eq. 50: the LQR inner loop K1 (Q = 100 I, R = I)",
            "eq. 50, 48 entries",
            format!(
                "{} of 48 entries match to the printed digits; {}",
                48 - bad.len(),
                if listed.is_empty() {
                    "none differ".into()
                } else {
                    listed.join("; ")
                }
            ),
            only_misprints,
            "every entry matches except rows 3-4 column 5, which break the rotor 1/3 symmetry of eq. 19 (misprints, docs/paper-notes.md)",
            "entries other than the known misprints differ".into(),
        ),
        printed_claim(
            "Eq. 49: hover voltage v_h = sqrt(m g / (4 k_f))",
            (PAPER_VH, 2),
            " V",
            vh,
            format!(
                "{vh:.4} V from the printed m, g, k_f (the paper seems to have rounded an intermediate value)"
            ),
        ),
        printed_claim(
            "Section 5: a faulty rotor can hold hover for delta in ((v_h/14.8)^2, 1]",
            (PAPER_RANGE, 4),
            "",
            limit,
            format!("({limit:.4}, 1], from v_h above"),
        ),
        printed_claim(
            "Section 5.1: at delta = 0.35 the reduced maximum supply voltage is 8.76 V",
            (PAPER_LIMIT_035, 2),
            " V",
            v035,
            format!("sqrt(0.35) x {} V = {v035:.4} V", d.vehicle.v_max),
        ),
    ]
}

/// Fig. 6: the fault-free step of both controllers.
fn step_claims(e: &Evidence) -> Vec<Claim> {
    let u_max = e.design.vehicle.u_max();
    let [q, l] = e.step;
    let rise = |r: &[TickRecord]| {
        (
            step_response(r, ix::X, 1.0).rise_time,
            step_response(r, ix::Y, 1.0).rise_time,
        )
    };
    let ((qx, qy), (lx, ly)) = (rise(q), rise(l));
    let (sq, sl) = (summarise(q, 0, u_max), summarise(l, 0, u_max));
    let sooner = qx < lx && qy < ly;
    let margin = ((lx - qx) / lx).max((ly - qy) / ly);
    vec![
        claim(
            "Fig. 6: failure free, the responses are fairly comparable, LQR+I slightly faster",
            "Fig. 6",
            format!(
                "10-90 % rise time X/Y: LQR+I {qx:.3}/{qy:.3} s, L1 {lx:.3}/{ly:.3} s (L1 {:.0} % later)",
                100.0 * (lx / qx - 1.0)
            ),
            sooner && margin <= SLIGHTLY,
            &format!(
                "LQR+I rises sooner in X and Y, by at most {:.0} % of L1's rise time",
                SLIGHTLY * 100.0
            ),
            if sooner {
                format!(
                    "LQR+I rises sooner, but by {:.0} % of L1's rise time: more than slightly ({:.0} %)",
                    margin * 100.0,
                    SLIGHTLY * 100.0
                )
            } else {
                "LQR+I does not rise sooner in both X and Y".into()
            },
        ),
        claim(
            "Fig. 6: ... at the expense of more altitude undershoot and yaw deviation",
            "Fig. 6",
            format!(
                "peak |Z|: LQR+I {:.4} m, L1 {:.4} m; peak |psi|: LQR+I {:.5} rad, L1 {:.5} rad",
                sq.peak_error[2], sl.peak_error[2], sq.peak_error[3], sl.peak_error[3]
            ),
            sq.peak_error[2] > sl.peak_error[2] && sq.peak_error[3] > sl.peak_error[3],
            "LQR+I's peak |Z| and |psi| are larger",
            "LQR+I's peak |Z| and |psi| are not both larger".into(),
        ),
    ]
}

fn stable(records: &[TickRecord]) -> bool {
    verdict(records, &StabilityCriteria::default()).is_stable()
}

fn word(stable: bool) -> &'static str {
    if stable { "stable" } else { "unstable" }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4}"))
}

/// The paper's controller name.
pub fn label(a: Algorithm) -> &'static str {
    match a {
        Algorithm::Lqri => "LQR+I",
        Algorithm::L1 => "L1",
        Algorithm::Lqr => "LQR",
    }
}

/// Section 5.1 thresholds of one rotor (the paper's numbers are rotor 1's), each to the
/// printed digits; and L1's wider range.
fn threshold_claims(e: &Evidence, rotor: usize) -> Vec<Claim> {
    let (Some(q), Some(l)) = (e.threshold(rotor, PAIR[0]), e.threshold(rotor, PAIR[1])) else {
        return Vec::new();
    };
    let beyond = if rotor == HOVER_ROTOR {
        String::new()
    } else {
        format!(" (the paper's numbers are rotor {HOVER_ROTOR}'s)")
    };
    let mut out = Vec::new();
    for (t, paper) in [q, l].into_iter().zip(PAPER_THRESHOLDS) {
        let runs: Vec<String> = HOVER_DELTAS
            .iter()
            .filter_map(|&delta| e.hover_run(rotor, delta, t.algorithm))
            .map(|r| format!("{} at {}", word(stable(r.records)), r.delta))
            .collect();
        let tol = printed_precision(paper);
        let off = t.stable - paper;
        out.push(claim(
            &format!(
                "5.1, rotor {rotor}: {} unstable for delta below about {paper}{beyond}",
                label(t.algorithm)
            ),
            &format!("~{paper}"),
            format!(
                "bisection: stable at {:.4}, unstable at {}{}",
                t.stable,
                fmt_opt(t.unstable),
                if runs.is_empty() {
                    String::new()
                } else {
                    format!("; runs: {}", runs.join(", "))
                }
            ),
            off.abs() <= tol,
            &format!("within {tol:.3} of the paper's value (its printed digits)"),
            format!(
                "{:.4} {} the paper's value, more than its printed digits allow ({tol:.3}): this implementation tolerates {} faults",
                off.abs(),
                if off < 0.0 { "below" } else { "above" },
                if off < 0.0 { "deeper" } else { "shallower" }
            ),
        ));
    }
    out.push(claim(
        &format!("5.1, rotor {rotor}: L1 remains stable over a greater range of delta than LQR+I"),
        "Figs. 8, 10",
        format!("thresholds: L1 {:.4}, LQR+I {:.4}", l.stable, q.stable),
        l.stable < q.stable,
        "L1's threshold is lower",
        "L1's threshold is not lower".into(),
    ));
    out
}

/// When rotor `rotor`'s command sits at `v_max^2`: first and last time (s) and total time (s).
pub fn saturation(records: &[TickRecord], rotor: usize, u_max: f64) -> Option<(f64, f64, f64)> {
    let sat: Vec<f64> = records
        .iter()
        .filter(|r| r.u[rotor - 1] >= u_max * (1.0 - 1e-9))
        .map(TickRecord::t)
        .collect();
    Some((
        *sat.first()?,
        *sat.last()?,
        sat.len() as f64 * quad_engine::DT,
    ))
}

/// Section 5.1, Figs. 9 and 11 (rotor 1): the faulty rotor reaches its reduced limit.
fn saturation_claims(e: &Evidence) -> Vec<Claim> {
    let u_max = e.design.vehicle.u_max();
    let (Some(q), Some(l)) = (
        e.hover_run(HOVER_ROTOR, 0.35, Algorithm::Lqri),
        e.hover_run(HOVER_ROTOR, 0.3, Algorithm::L1),
    ) else {
        return Vec::new();
    };
    let describe = |r: &[TickRecord]| match saturation(r, HOVER_ROTOR, u_max) {
        Some((a, b, total)) => {
            format!("rotor 1 at its limit from t = {a:.3} s to {b:.3} s ({total:.3} s in all)")
        }
        None => "rotor 1 never reaches its limit".into(),
    };
    let qs = saturation(q.records, HOVER_ROTOR, u_max);
    let in_4_5 = qs.is_some_and(|(a, b, _)| a >= 4.0 && b <= 5.0);
    vec![
        claim(
            "Fig. 9: LQR+I at delta_1 = 0.35 reaches the 8.76 V limit for a short time between 4 and 5 s",
            "Fig. 9",
            describe(q.records),
            in_4_5,
            "the saturated interval lies inside 4-5 s",
            "the saturated interval is not inside 4-5 s".into(),
        ),
        claim(
            "Fig. 11: L1 at delta_1 = 0.3 saturates the rotor-1 demand (the reason deeper faults fail)",
            "Fig. 11",
            describe(l.records),
            saturation(l.records, HOVER_ROTOR, u_max).is_some(),
            "rotor 1's demand reaches its reduced limit",
            "rotor 1 never reaches its limit".into(),
        ),
    ]
}

/// Seconds from `from` until the position error stays within [`RECOVERY_BAND`] (NaN if never).
pub fn recovery_time(records: &[TickRecord], from: f64) -> f64 {
    let out_of_band = |r: &&TickRecord| {
        let e = errors(r);
        e[0].abs().max(e[1].abs()).max(e[2].abs()) > RECOVERY_BAND
    };
    match records.iter().rev().find(out_of_band) {
        Some(r) if Some(r.tick) == records.last().map(|l| l.tick) => f64::NAN,
        Some(r) => r.t() - from,
        None => 0.0,
    }
}

/// Peak |y - r| of a run from the fault on, `[X Y Z psi]`.
pub fn peaks_after_fault(records: &[TickRecord], u_max: f64) -> [f64; 4] {
    summarise(records, (FAULT_TIME * 1000.0) as u64, u_max).peak_error
}

const OUTPUTS: [&str; 4] = ["X", "Y", "Z", "psi"];

fn list(v: &[&str]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

fn fmt4(v: [f64; 4]) -> String {
    format!("{:.3}/{:.3}/{:.3}/{:.3}", v[0], v[1], v[2], v[3])
}

/// Section 5.1 (Figs. 8, 10) on one rotor: per survivable depth, L1 deviates less in every
/// output; and L1 recovers sooner at every depth.
fn deviation_claims(e: &Evidence, rotor: usize) -> Vec<Claim> {
    let u_max = e.design.vehicle.u_max();
    let mut out = Vec::new();
    let mut faster = Vec::new();
    let mut all_faster = true;
    for delta in HOVER_DELTAS.into_iter().filter(|&d| d > 0.3) {
        let (Some(q), Some(l)) = (
            e.hover_run(rotor, delta, PAIR[0]),
            e.hover_run(rotor, delta, PAIR[1]),
        ) else {
            continue;
        };
        let (pq, pl) = (
            peaks_after_fault(q.records, u_max),
            peaks_after_fault(l.records, u_max),
        );
        let less: Vec<&str> = (0..4)
            .filter(|&k| pl[k] < pq[k])
            .map(|k| OUTPUTS[k])
            .collect();
        let more: Vec<&str> = (0..4)
            .filter(|&k| pl[k] >= pq[k])
            .map(|k| OUTPUTS[k])
            .collect();
        out.push(claim(
            &format!("5.1, rotor {rotor} at delta {delta}: L1 deviates less from hover than LQR+I"),
            "Figs. 8, 10 (rotor 1)",
            format!(
                "peak |X|, |Y|, |Z|, |psi| after the fault: LQR+I {}, L1 {}",
                fmt4(pq),
                fmt4(pl)
            ),
            more.is_empty(),
            "L1's peak deviation is smaller in X, Y, Z and psi",
            format!(
                "L1 deviates less in {} but not in {}",
                list(&less),
                list(&more)
            ),
        ));
        let (tq, tl) = (
            recovery_time(q.records, FAULT_TIME),
            recovery_time(l.records, FAULT_TIME),
        );
        all_faster &= tl < tq;
        faster.push(format!("{delta}: LQR+I {tq:.2} s, L1 {tl:.2} s"));
    }
    if let (Some(q), Some(l)) = (
        e.hover_run(rotor, 0.3, PAIR[0]),
        e.hover_run(rotor, 0.3, PAIR[1]),
    ) {
        let (sq, sl) = (stable(q.records), stable(l.records));
        out.push(claim(
            &format!("5.1, rotor {rotor} at delta 0.3: L1 is stable and LQR+I is not"),
            "Figs. 8, 10 (rotor 1)",
            format!("L1 {}, LQR+I {}", word(sl), word(sq)),
            sl && !sq,
            "L1 stable, LQR+I unstable",
            "the verdicts are not L1 stable and LQR+I unstable".into(),
        ));
    }
    out.push(claim(
        &format!("5.1, rotor {rotor}: L1 has a faster response (recovery from the fault)"),
        "Figs. 8, 10 (rotor 1)",
        format!(
            "time from the fault until the position error stays within {RECOVERY_BAND} m: {}",
            faster.join("; ")
        ),
        all_faster,
        "L1 recovers sooner at every depth",
        "L1 does not recover sooner at every depth".into(),
    ));
    out
}

/// Output difference `y_a - y_b` of two records of the same tick, `[X Y Z psi]`.
pub fn deviation(a: &TickRecord, b: &TickRecord) -> [f64; 4] {
    let mut d = [0.0; 4];
    for (i, &s) in ix::OUTPUT.iter().enumerate() {
        d[i] = a.x[s] - b.x[s];
    }
    d
}

/// Sign changes of a series, ignoring values within 1 mm of zero (an oscillation count).
pub fn sign_changes(series: impl Iterator<Item = f64>) -> usize {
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

/// Section 5.2 against the same controller's fault-free step: peak and integrated deviation,
/// sign changes after the fault clears, and the faulty rotor's mean commanded voltage during
/// the fault.
#[derive(Clone, Debug, Serialize)]
pub struct IntermittentMeasure {
    /// Peak deviation from the fault-free run, `[X Y Z psi]`.
    pub peak: [f64; 4],
    /// Integrated absolute deviation, summed over the four outputs (m s + rad s).
    pub iae: f64,
    /// Sign changes of the X and Y deviation after the fault clears.
    pub sign_changes: usize,
    /// Mean commanded voltage of the faulty rotor while the fault lasts, and its excess over
    /// the same controller's fault-free run over the same ticks (the demand the fault added).
    pub rotor_mean_voltage: f64,
    pub rotor_extra_voltage: f64,
    pub stable: bool,
}

pub fn intermittent_measure(r: &IntermittentRun) -> IntermittentMeasure {
    let (f, c) = (r.faulty, r.clean);
    let mut m = IntermittentMeasure {
        peak: [0.0; 4],
        iae: 0.0,
        sign_changes: 0,
        rotor_mean_voltage: 0.0,
        rotor_extra_voltage: 0.0,
        stable: stable(f),
    };
    for (rf, rc) in f.iter().zip(c.iter()) {
        for (peak, d) in m.peak.iter_mut().zip(deviation(rf, rc)) {
            *peak = peak.max(d.abs());
            m.iae += d.abs() * quad_engine::DT;
        }
    }
    let after = || {
        f.iter()
            .zip(c.iter())
            .filter(|(r, _)| r.t() >= INTERMITTENT_TO)
    };
    m.sign_changes = sign_changes(after().map(|(r, s)| deviation(r, s)[0]))
        + sign_changes(after().map(|(r, s)| deviation(r, s)[1]));
    let v = |x: &TickRecord| x.u[r.rotor - 1].max(0.0).sqrt();
    let during: Vec<(f64, f64)> = f
        .iter()
        .zip(c.iter())
        .filter(|(x, _)| x.t() >= FAULT_TIME && x.t() < INTERMITTENT_TO)
        .map(|(x, s)| (v(x), v(x) - v(s)))
        .collect();
    let n = during.len().max(1) as f64;
    m.rotor_mean_voltage = during.iter().map(|d| d.0).sum::<f64>() / n;
    m.rotor_extra_voltage = during.iter().map(|d| d.1).sum::<f64>() / n;
    m
}

/// Section 5.2, Figs. 12 and 13, on one rotor (the paper's is rotor 2).
fn intermittent_claims(e: &Evidence, rotor: usize) -> Vec<Claim> {
    let find = |a| {
        e.intermittent
            .iter()
            .find(|r| r.rotor == rotor && r.algorithm == a)
    };
    let (Some(q), Some(l)) = (find(PAIR[0]), find(PAIR[1])) else {
        return Vec::new();
    };
    let (q, l) = (intermittent_measure(q), intermittent_measure(l));
    let more: Vec<&str> = (0..4)
        .filter(|&k| l.peak[k] >= q.peak[k])
        .map(|k| OUTPUTS[k])
        .collect();
    let paper = format!("Fig. 12 (rotor {INTERMITTENT_ROTOR})");
    vec![
        claim(
            &format!("5.2, rotor {rotor} at 0.5 for 1-3 s: L1 has smaller deviations"),
            &paper,
            format!(
                "peak deviation from the fault-free step X/Y/Z/psi: LQR+I {}, L1 {}; integrated: LQR+I {:.4}, L1 {:.4}",
                fmt4(q.peak),
                fmt4(l.peak),
                q.iae,
                l.iae
            ),
            more.is_empty() && l.iae < q.iae,
            "L1's peak deviation is smaller in every output and in total",
            format!(
                "L1's peak deviation is not smaller in {}{}",
                list(&more),
                if l.iae < q.iae { "" } else { ", nor in total" }
            ),
        ),
        claim(
            &format!("5.2, rotor {rotor}: L1 has a less oscillatory response"),
            &paper,
            format!(
                "sign changes of the X and Y deviation after the fault clears: LQR+I {}, L1 {}",
                q.sign_changes, l.sign_changes
            ),
            l.sign_changes < q.sign_changes,
            "fewer sign changes with L1",
            "L1 does not change sign fewer times".into(),
        ),
        claim(
            &format!(
                "5.2, rotor {rotor}: L1 adapts by demanding a greater voltage to the faulty rotor"
            ),
            &format!("Fig. 13 (rotor {INTERMITTENT_ROTOR})"),
            format!(
                "commanded rotor-{rotor} voltage for 1 <= t < 3 s, mean: LQR+I {:.3} V, L1 {:.3} V; mean excess over the fault-free run: LQR+I {:+.3} V, L1 {:+.3} V",
                q.rotor_mean_voltage,
                l.rotor_mean_voltage,
                q.rotor_extra_voltage,
                l.rotor_extra_voltage
            ),
            l.rotor_extra_voltage > q.rotor_extra_voltage,
            "the fault adds more demand on that rotor with L1",
            "the fault does not add more demand on that rotor with L1 than with LQR+I".into(),
        ),
    ]
}

/// The settled command ripple of one run: the largest [`ripple_by_second`] over the windows
/// that start 1 s or more after its last fault or reference change, V.
pub fn settled_ripple(records: &[TickRecord]) -> f64 {
    let last_event = records
        .windows(2)
        .filter(|w| w[0].delta != w[1].delta || w[0].reference != w[1].reference)
        .map(|w| w[1].t())
        .fold(0.0, f64::max);
    quad_engine::sim::metrics::settled_ripple(records, last_event + 1.0)
}

/// Over a long step: the largest ripple of the 10-20 s windows and of the last 10 s, V.
pub fn ripple_growth(records: &[TickRecord]) -> (f64, f64) {
    let r = ripple_by_second(records);
    let max = |it: &[f64]| it.iter().copied().fold(0.0, f64::max);
    let n = r.len();
    (
        max(&r[10.min(n)..20.min(n)]),
        max(&r[n.saturating_sub(10)..]),
    )
}

/// Figs. 7, 11 and 13: L1's voltages are smooth once the response has settled.
fn smoothness_claim(e: &Evidence) -> Claim {
    let worst = |a: Algorithm| {
        let k = usize::from(a == PAIR[1]);
        let mut runs: Vec<(String, f64)> = vec![("step".into(), settled_ripple(e.step[k]))];
        for h in e
            .hover
            .iter()
            .filter(|h| h.algorithm == a && stable(h.records))
        {
            runs.push((
                format!("5.1 r{} d{}", h.rotor, h.delta),
                settled_ripple(h.records),
            ));
        }
        for i in e.intermittent.iter().filter(|i| i.algorithm == a) {
            runs.push((format!("5.2 r{}", i.rotor), settled_ripple(i.faulty)));
        }
        runs
    };
    let (l, q) = (worst(PAIR[1]), worst(PAIR[0]));
    let (mid, last) = ripple_growth(e.long_step[1]);
    let (worst_l, at) = l.iter().fold((0.0f64, ""), |(m, n), (name, v)| {
        if *v > m { (*v, name.as_str()) } else { (m, n) }
    });
    let worst_q = q.iter().map(|x| x.1).fold(0.0, f64::max);
    // Growth: the last 10 s chatter more than the 10-20 s did, by more than a millivolt (below
    // which the ripple is the rounding of a settled command).
    let growing = last > mid.max(GROWTH_FLOOR);
    let ok = worst_l <= SMOOTH_RIPPLE && !growing;
    claim(
        "Figs. 7, 11, 13: L1's rotor voltages are smooth once the response has settled",
        "Figs. 7, 11, 13",
        format!(
            "settled ripple (peak to peak about the 51-tick mean, worst rotor, every 1 s window from 1 s after the last event): L1 at most {worst_l:.4} V ({at}) over {} stable runs, LQR+I at most {worst_q:.4} V; {LONG_STEP} s step, L1: 10-20 s {mid:.4} V, last 10 s {last:.4} V",
            l.len()
        ),
        ok,
        &format!("at most {SMOOTH_RIPPLE} V in every settled window, and not growing"),
        if growing {
            format!(
                "the ripple grows over the long step ({mid:.4} V at 10-20 s, {last:.4} V in the last 10 s)"
            )
        } else {
            format!("{worst_l:.4} V in {at}, more than {SMOOTH_RIPPLE} V: the command chatters")
        },
    )
}

/// The claims as a Markdown table: each with the paper's words and number, the measurement,
/// the verdict and its reason (both reports print this).
pub fn markdown_table(claims: &[Claim]) -> String {
    let mut s = String::from(
        "## Claims\n\n| # | the paper says | paper | measured | verdict | why |\n|---|---|---|---|---|---|\n",
    );
    for (k, c) in claims.iter().enumerate() {
        let v = if c.reproduced {
            "reproduced"
        } else {
            "**not reproduced**"
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {v} | {} |\n",
            k + 1,
            c.claim,
            c.paper,
            c.measured,
            c.reason
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design() -> Design {
        Design::new(&quad_engine::Vehicle::DRAGANFLY_X_PRO).unwrap()
    }

    #[test]
    fn k1_differs_from_eq_50_only_at_the_two_misprints() {
        let bad: Vec<(usize, usize)> = k1_mismatches(&design())
            .iter()
            .map(|&(i, j, _, _)| (i, j))
            .collect();
        assert_eq!(bad, [(3, 5), (4, 5)]);
    }

    #[test]
    fn lqri_at_0_35_saturates_rotor_1_between_4_and_5_s_and_hover_needs_no_recovery() {
        let d = design();
        let s = Scenario::hover_fault(1, 0.35, 1.0, 20.0).unwrap();
        let recs = run(&d, &s, &RunConfig::new(Algorithm::Lqri)).unwrap();
        let (a, b, total) = saturation(&recs, 1, d.vehicle.u_max()).unwrap();
        assert!(a > 4.0 && b < 5.0 && total > 0.1, "{a} {b} {total}");
        assert!(saturation(&recs, 2, d.vehicle.u_max()).is_none());
        let hover = run(
            &d,
            &Scenario::hover(2.0).unwrap(),
            &RunConfig::new(Algorithm::L1),
        )
        .unwrap();
        assert_eq!(recovery_time(&hover, 1.0), 0.0);
        let back = recovery_time(&recs, 1.0);
        assert!(back > 5.0 && back < 18.0, "{back}");
        let short = &recs[..6000];
        assert!(
            recovery_time(short, 1.0).is_nan(),
            "not back within 2 cm by 6 s"
        );
    }

    #[test]
    fn printed_precision_is_half_a_unit_of_the_last_printed_digit() {
        assert!((printed_precision(0.34) - 0.005).abs() < 1e-9);
        assert!((printed_precision(7.28) - 0.005).abs() < 1e-9);
        assert!((printed_precision(5.0) - 0.05).abs() < 1e-9);
    }
}
