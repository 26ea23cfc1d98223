//! `report.md` of `bench paper`: each claim of the paper's sections 4-5 beside what this run
//! measured (the design's K1 and v_h, the reduced voltage limit, the bisected thresholds, the
//! deviations of the three-process runs), each marked reproduced or not with the reason; then
//! the measurements behind them, the fault-tolerance map, the figures, the design choices that
//! differ from the paper (linking `docs/paper-notes.md`) and the per-tick CSVs. Every number is
//! computed here from this run's design, runs and map.

use super::figures::{Figure, controller_label, delivered_voltage};
use super::{Case, FAULT_TIME, HOVER_DELTAS, HOVER_ROTOR, INTERMITTENT_ROTOR, INTERMITTENT_TO};
use super::{PAIR, RunResult, find};
use crate::map::FaultToleranceMap;
use crate::metrics::{StabilityCriteria, errors, step_response, summarise, verdict};
use crate::report::{deviation, sign_changes};
use controller::{Algorithm, Design};
use quad_wire::TickRecord;
use quad_wire::state::ix;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

/// Eq. 50 exactly as printed (rows 3-4, column 5 included).
const K1_PRINTED: [[f64; 12]; 4] = [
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
/// Numbers the paper prints in sections 4-5 (the claims, not results of this run).
const PAPER_VH: f64 = 7.28;
const PAPER_RANGE: f64 = 0.2420;
const PAPER_LIMIT_035: f64 = 8.76;
const PAPER_LQRI_THRESHOLD: f64 = 0.34;
const PAPER_L1_THRESHOLD: f64 = 0.27;
/// How far a bisected threshold may sit from the paper's "delta <~ 0.34" / "<~ 0.27" and still
/// count as reproduced (the paper gives two digits and "approximately").
pub const THRESHOLD_TOLERANCE: f64 = 0.02;
/// Position band (m) for the recovery time after a fault.
pub const RECOVERY_BAND: f64 = 0.02;

/// A claim of the paper beside this run.
#[derive(Clone, Debug)]
pub struct Claim {
    pub claim: String,
    /// Where the paper says it, and its number if it gives one.
    pub paper: String,
    pub measured: String,
    pub reproduced: bool,
    /// Why it is (not) reproduced.
    pub reason: String,
}

/// Everything the report is made from.
pub struct Inputs<'a> {
    pub design: &'a Design,
    pub runs: &'a [RunResult],
    pub map: &'a FaultToleranceMap,
    pub figures: &'a [Figure],
    /// Wall time of the three-process runs, of the map, and of the whole command.
    pub runs_time: Duration,
    pub map_time: Duration,
    pub command: String,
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

/// Decimals the paper prints for a value.
fn printed_decimals(v: f64) -> i32 {
    format!("{v}")
        .split('.')
        .nth(1)
        .map_or(0, |d| d.len() as i32)
}

/// Eq. 50: entries of K1 that differ from the printed ones beyond their printed digits.
pub fn k1_mismatches(d: &Design) -> Vec<(usize, usize, f64, f64)> {
    let mut out = Vec::new();
    for (i, row) in K1_PRINTED.iter().enumerate() {
        for (j, &p) in row.iter().enumerate() {
            let tol = 0.5 * 10f64.powi(-printed_decimals(p).max(1)) + 1e-12;
            if (d.k1[(i, j)] - p).abs() > tol {
                out.push((i + 1, j + 1, p, d.k1[(i, j)]));
            }
        }
    }
    out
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
        claim(
            "Eq. 49: hover voltage v_h = sqrt(m g / (4 k_f))",
            &format!("{PAPER_VH} V"),
            format!("{vh:.4} V from the printed m, g, k_f"),
            (vh - PAPER_VH).abs() < 0.005,
            "same to the printed digits",
            format!(
                "the printed constants give {vh:.4} V, {:.1} % below the printed value; the paper seems to have rounded an intermediate value",
                (PAPER_VH - vh) / PAPER_VH * 100.0
            ),
        ),
        claim(
            "Section 5: a faulty rotor can hold hover for delta in ((v_h/14.8)^2, 1]",
            &format!("({PAPER_RANGE}, 1]"),
            format!("({limit:.4}, 1]"),
            (limit - PAPER_RANGE).abs() < 0.00005,
            "same to the printed digits",
            "follows from v_h above: the printed constants give a lower limit".into(),
        ),
        claim(
            "Section 5.1: at delta = 0.35 the reduced maximum supply voltage is 8.76 V",
            &format!("{PAPER_LIMIT_035} V"),
            format!("sqrt(0.35) x {} V = {v035:.4} V", d.vehicle.v_max),
            (v035 - PAPER_LIMIT_035).abs() < 0.005,
            "same to the printed digits",
            format!("{v035:.4} V"),
        ),
    ]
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
        sat.len() as f64 * quad_wire::DT,
    ))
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

fn stable(r: &RunResult) -> bool {
    verdict(&r.records, &StabilityCriteria::default()).is_stable()
}

fn word(stable: bool) -> &'static str {
    if stable { "stable" } else { "unstable" }
}

/// Section 5.1 thresholds: the bisection (the map's rotor-1 hover points) and the three-process
/// runs either side; and L1's wider range.
fn threshold_claims(i: &Inputs) -> Vec<Claim> {
    let mut out = Vec::new();
    let paper = [PAPER_LQRI_THRESHOLD, PAPER_L1_THRESHOLD];
    for (k, a) in PAIR.into_iter().enumerate() {
        let p = i.map.hover(a, HOVER_ROTOR).expect("rotor 1 mapped");
        let runs: Vec<String> = HOVER_DELTAS
            .iter()
            .map(|&delta| {
                format!(
                    "{} at {delta}",
                    word(stable(find(i.runs, Case::HoverFault { delta }, a)))
                )
            })
            .collect();
        let near = (p.stable - paper[k]).abs() <= THRESHOLD_TOLERANCE;
        let measured = format!(
            "bisection: stable at {:.4}, unstable at {}; three-process runs: {}",
            p.stable,
            p.unstable.map_or("-".into(), |u| format!("{u:.4}")),
            runs.join(", "),
        );
        out.push(claim(
            &format!(
                "5.1: {} unstable for delta_1 below about {}",
                controller_label(a),
                paper[k]
            ),
            &format!("~{}", paper[k]),
            measured,
            near,
            &format!("within {THRESHOLD_TOLERANCE} of the paper's value"),
            format!(
                "{:.3} from the paper's value (more than {THRESHOLD_TOLERANCE})",
                (p.stable - paper[k]).abs()
            ),
        ));
    }
    let (q, l) = (
        i.map.hover(Algorithm::Lqri, 1).expect("mapped"),
        i.map.hover(Algorithm::L1, 1).expect("mapped"),
    );
    out.push(claim(
        "5.1: L1 remains stable over a greater range of delta_1 than LQR+I",
        "Figs. 8, 10",
        format!(
            "rotor-1 thresholds: L1 {:.4}, LQR+I {:.4}",
            l.stable, q.stable
        ),
        l.stable < q.stable,
        "L1's threshold is lower",
        "L1's threshold is not lower".into(),
    ));
    out
}

/// Section 5.1, Figs. 9 and 11: the faulty rotor reaches its reduced limit.
fn saturation_claims(i: &Inputs) -> Vec<Claim> {
    let u_max = i.design.vehicle.u_max();
    let q = find(i.runs, Case::HoverFault { delta: 0.35 }, Algorithm::Lqri);
    let l = find(i.runs, Case::HoverFault { delta: 0.3 }, Algorithm::L1);
    let describe = |r: &RunResult| match saturation(&r.records, HOVER_ROTOR, u_max) {
        Some((a, b, total)) => {
            format!("rotor 1 at its limit from t = {a:.3} s to {b:.3} s ({total:.3} s in all)")
        }
        None => "rotor 1 never reaches its limit".into(),
    };
    let qs = saturation(&q.records, HOVER_ROTOR, u_max);
    let in_4_5 = qs.is_some_and(|(a, b, _)| a >= 4.0 && b <= 5.0);
    vec![
        claim(
            "Fig. 9: LQR+I at delta_1 = 0.35 reaches the 8.76 V limit for a short time between 4 and 5 s",
            "Fig. 9",
            describe(q),
            in_4_5,
            "the saturated interval lies inside 4-5 s",
            "the saturated interval is not inside 4-5 s".into(),
        ),
        claim(
            "Fig. 11: L1 at delta_1 = 0.3 saturates the rotor-1 demand (the reason deeper faults fail)",
            "Fig. 11",
            describe(l),
            saturation(&l.records, HOVER_ROTOR, u_max).is_some(),
            "rotor 1's demand reaches its reduced limit",
            "rotor 1 never reaches its limit".into(),
        ),
    ]
}

/// Peak |y - r| of a run from the fault on, `[X Y Z psi]`.
fn peaks(r: &RunResult, u_max: f64) -> [f64; 4] {
    summarise(&r.records, (FAULT_TIME * 1000.0) as u64, u_max).peak_error
}

const OUTPUTS: [&str; 4] = ["X", "Y", "Z", "psi"];

/// Section 5.1 (Figs. 8, 10): per depth, which controller deviates less from hover; and which
/// recovers faster.
fn deviation_claims(i: &Inputs) -> Vec<Claim> {
    let u_max = i.design.vehicle.u_max();
    let mut out = Vec::new();
    let mut faster = Vec::new();
    let mut all_faster = true;
    for delta in HOVER_DELTAS.into_iter().filter(|&d| d > 0.3) {
        let case = Case::HoverFault { delta };
        let (q, l) = (
            find(i.runs, case, Algorithm::Lqri),
            find(i.runs, case, Algorithm::L1),
        );
        let (pq, pl) = (peaks(q, u_max), peaks(l, u_max));
        let less: Vec<&str> = (0..4)
            .filter(|&k| pl[k] < pq[k])
            .map(|k| OUTPUTS[k])
            .collect();
        let more: Vec<&str> = (0..4)
            .filter(|&k| pl[k] >= pq[k])
            .map(|k| OUTPUTS[k])
            .collect();
        let measured = format!(
            "peak |X|, |Y|, |Z|, |psi| after the fault: LQR+I {}, L1 {}",
            fmt4(pq),
            fmt4(pl)
        );
        out.push(claim(
            &format!("5.1, delta_1 = {delta}: L1 deviates less from hover than LQR+I"),
            "Figs. 8, 10",
            measured,
            more.is_empty(),
            "L1's peak deviation is smaller in X, Y, Z and psi",
            format!(
                "L1 deviates less in {} but not in {}",
                list(&less),
                list(&more)
            ),
        ));
        let (tq, tl) = (
            recovery_time(&q.records, FAULT_TIME),
            recovery_time(&l.records, FAULT_TIME),
        );
        all_faster &= tl < tq;
        faster.push(format!("{delta}: LQR+I {tq:.2} s, L1 {tl:.2} s"));
    }
    out.push(claim(
        "5.1: L1 has a faster response (recovery from the fault)",
        "Figs. 8, 10",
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

/// Fig. 6: the fault-free step of both controllers.
fn step_claims(i: &Inputs) -> Vec<Claim> {
    let u_max = i.design.vehicle.u_max();
    let [q, l] = PAIR.map(|a| &find(i.runs, Case::Step, a).records);
    let rise = |r: &[TickRecord]| {
        (
            step_response(r, ix::X, 1.0).rise_time,
            step_response(r, ix::Y, 1.0).rise_time,
        )
    };
    let ((qx, qy), (lx, ly)) = (rise(q), rise(l));
    let (sq, sl) = (summarise(q, 0, u_max), summarise(l, 0, u_max));
    vec![
        claim(
            "Fig. 6: failure free, LQR+I responds slightly faster than L1",
            "Fig. 6",
            format!("10-90 % rise time X/Y: LQR+I {qx:.3}/{qy:.3} s, L1 {lx:.3}/{ly:.3} s"),
            qx < lx && qy < ly,
            "LQR+I rises sooner in X and Y",
            "LQR+I does not rise sooner in both X and Y".into(),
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

/// Section 5.2 against the same controller's fault-free step: peak and integrated deviation,
/// sign changes after the fault clears, and rotor 2's mean commanded voltage during the fault.
pub struct IntermittentMeasure {
    pub peak: [f64; 4],
    pub iae: f64,
    pub sign_changes: usize,
    /// Mean commanded rotor-2 voltage while the fault lasts, and its excess over the same
    /// controller's fault-free run over the same ticks (the demand the fault added).
    pub rotor2_mean_voltage: f64,
    pub rotor2_extra_voltage: f64,
    pub stable: bool,
}

pub fn intermittent_measure(runs: &[RunResult], a: Algorithm) -> IntermittentMeasure {
    let (f, c) = (
        &find(runs, Case::Intermittent, a).records,
        &find(runs, Case::Step, a).records,
    );
    let mut m = IntermittentMeasure {
        peak: [0.0; 4],
        iae: 0.0,
        sign_changes: 0,
        rotor2_mean_voltage: 0.0,
        rotor2_extra_voltage: 0.0,
        stable: verdict(f, &StabilityCriteria::default()).is_stable(),
    };
    for (rf, rc) in f.iter().zip(c.iter()) {
        for (peak, d) in m.peak.iter_mut().zip(deviation(rf, rc)) {
            *peak = peak.max(d.abs());
            m.iae += d.abs() * quad_wire::DT;
        }
    }
    let after = || {
        f.iter()
            .zip(c.iter())
            .filter(|(r, _)| r.t() >= INTERMITTENT_TO)
    };
    m.sign_changes = sign_changes(after().map(|(r, s)| deviation(r, s)[0]))
        + sign_changes(after().map(|(r, s)| deviation(r, s)[1]));
    let v = |r: &TickRecord| r.u[INTERMITTENT_ROTOR - 1].max(0.0).sqrt();
    let during: Vec<(f64, f64)> = f
        .iter()
        .zip(c.iter())
        .filter(|(r, _)| r.t() >= FAULT_TIME && r.t() < INTERMITTENT_TO)
        .map(|(r, s)| (v(r), v(r) - v(s)))
        .collect();
    let n = during.len().max(1) as f64;
    m.rotor2_mean_voltage = during.iter().map(|d| d.0).sum::<f64>() / n;
    m.rotor2_extra_voltage = during.iter().map(|d| d.1).sum::<f64>() / n;
    m
}

/// Section 5.2, Figs. 12 and 13.
fn intermittent_claims(i: &Inputs) -> Vec<Claim> {
    let (q, l) = (
        intermittent_measure(i.runs, Algorithm::Lqri),
        intermittent_measure(i.runs, Algorithm::L1),
    );
    let more: Vec<&str> = (0..4)
        .filter(|&k| l.peak[k] >= q.peak[k])
        .map(|k| OUTPUTS[k])
        .collect();
    vec![
        claim(
            "Fig. 12: under the intermittent rotor-2 fault L1 has smaller deviations",
            "Fig. 12",
            format!(
                "peak deviation from the fault-free step X/Y/Z/psi: LQR+I {}, L1 {}; integrated: LQR+I {:.4}, L1 {:.4}",
                fmt4(q.peak),
                fmt4(l.peak),
                q.iae,
                l.iae
            ),
            more.is_empty() && l.iae < q.iae,
            "L1's peak deviation is smaller in every output and in total",
            format!("L1's peak deviation is not smaller in {}", list(&more)),
        ),
        claim(
            "Fig. 12: L1 has a less oscillatory response",
            "Fig. 12",
            format!(
                "sign changes of the X and Y deviation after the fault clears: LQR+I {}, L1 {}",
                q.sign_changes, l.sign_changes
            ),
            l.sign_changes < q.sign_changes,
            "fewer sign changes with L1",
            "L1 does not change sign fewer times".into(),
        ),
        claim(
            "Fig. 13: L1 adapts by demanding a greater voltage to rotor 2 during the fault",
            "Fig. 13",
            format!(
                "commanded rotor-2 voltage for 1 <= t < 3 s, mean: LQR+I {:.3} V, L1 {:.3} V; mean excess over the fault-free run: LQR+I {:+.3} V, L1 {:+.3} V",
                q.rotor2_mean_voltage,
                l.rotor2_mean_voltage,
                q.rotor2_extra_voltage,
                l.rotor2_extra_voltage
            ),
            l.rotor2_extra_voltage > q.rotor2_extra_voltage,
            "the fault adds more rotor-2 demand with L1",
            "the fault does not add more rotor-2 demand with L1 than with LQR+I".into(),
        ),
    ]
}

/// Every claim, in the paper's order.
pub fn claims(i: &Inputs) -> Vec<Claim> {
    let mut c = design_claims(i.design);
    c.extend(step_claims(i));
    c.extend(threshold_claims(i));
    c.extend(saturation_claims(i));
    c.extend(deviation_claims(i));
    c.extend(intermittent_claims(i));
    c
}

/// `report.md`.
pub fn markdown(i: &Inputs, claims: &[Claim], notes_link: &str) -> String {
    let mut s = String::new();
    let n_ok = claims.iter().filter(|c| c.reproduced).count();
    let identical = i.runs.iter().filter(|r| r.identical).count();
    let _ = writeln!(
        s,
        "# Reproducing the paper: section 5\n\nMade by `{}`: {} runs through the three processes (`plant`, `controller run`, `fault-injector`) in lockstep in {:.1} s, {identical} of them bit-identical to the in-process runner; {} bisection runs in-process for the thresholds and the fault-tolerance map in {:.1} s. {n_ok} of {} claims reproduced.\n",
        i.command,
        i.runs.len(),
        i.runs_time.as_secs_f64(),
        i.map.runs,
        i.map_time.as_secs_f64(),
        claims.len()
    );
    let _ = writeln!(
        s,
        "## Claims\n\n| # | the paper says | paper | this run | verdict | why |\n|---|---|---|---|---|---|"
    );
    for (k, c) in claims.iter().enumerate() {
        let v = if c.reproduced {
            "reproduced"
        } else {
            "**not reproduced**"
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {v} | {} |",
            k + 1,
            c.claim,
            c.paper,
            c.measured,
            c.reason
        );
    }
    design_section(&mut s, i.design);
    hover_table(&mut s, i);
    intermittent_table(&mut s, i);
    map_tables(&mut s, i.map);
    let _ = writeln!(s, "\n## Figures\n");
    for f in i.figures {
        let _ = writeln!(
            s,
            "### {}\n\n{}\n\n![{}]({})\n",
            f.title, f.caption, f.title, f.file
        );
    }
    findings_section(&mut s, i.runs);
    choices_section(&mut s, i.design, notes_link);
    csv_section(&mut s, i.runs);
    s
}

fn design_section(s: &mut String, d: &Design) {
    let _ = writeln!(
        s,
        "\n## Design (section 4)\n\nv_h = {:.4} V (eq. 49), physical limit (v_h / {})^2 = {:.4}, K1 (eq. 50, `controller design --json`):\n\n```",
        d.vehicle.hover_voltage(),
        d.vehicle.v_max,
        d.vehicle.physical_delta_limit()
    );
    for r in 0..4 {
        let row: Vec<String> = (0..12).map(|c| format!("{:8.3}", d.k1[(r, c)])).collect();
        let _ = writeln!(s, "{}", row.join(" "));
    }
    let _ = writeln!(
        s,
        "```\n\nL1 parameters: k = {}, Gamma = {}, eta_2m: {}, discretisation: {:?}.",
        d.l1.params.k, d.l1.params.gamma, d.l1.params.eta2m, d.l1.params.discretisation
    );
}

fn hover_table(s: &mut String, i: &Inputs) {
    let u_max = i.design.vehicle.u_max();
    let _ = writeln!(
        s,
        "\n## 5.1: rotor 1 fails at t = 1 s from hover (three-process runs)\n\n| delta_1 | controller | verdict | peak abs X (m) | Y (m) | Z (m) | psi (rad) | recovery (s) | rotor 1 peak delivered V | rotor 1 at its limit (s) | rotor 2 V peak to peak, last 1 s |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for delta in HOVER_DELTAS {
        for a in PAIR {
            let r = find(i.runs, Case::HoverFault { delta }, a);
            let p = peaks(r, u_max);
            let peak_v = r
                .records
                .iter()
                .map(|x| delivered_voltage(x, 0))
                .fold(0.0, f64::max);
            let sat = saturation(&r.records, HOVER_ROTOR, u_max).map_or(0.0, |x| x.2);
            let ripple = peak_to_peak_last_second(&r.records, 1);
            let _ = writeln!(
                s,
                "| {delta} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {peak_v:.3} | {sat:.3} | {ripple:.3} |",
                controller_label(a),
                word(stable(r)),
                p[0],
                p[1],
                p[2],
                p[3],
                recovery_time(&r.records, FAULT_TIME)
            );
        }
    }
}

/// Peak-to-peak delivered voltage of rotor `i` (0-based) over the last second of a run: how
/// much the command still moves once the response has settled.
pub fn peak_to_peak_last_second(records: &[TickRecord], i: usize) -> f64 {
    let from = records.len().saturating_sub(1000);
    ripple(&records[from..], i).0
}

/// Over `records`, rotor `i`'s (0-based) delivered voltage: peak to peak (V), and the
/// frequency (Hz) of its crossings of its own mean.
pub fn ripple(records: &[TickRecord], i: usize) -> (f64, f64) {
    let v: Vec<f64> = records.iter().map(|r| delivered_voltage(r, i)).collect();
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let crossings = v
        .windows(2)
        .filter(|w| (w[0] - mean) * (w[1] - mean) < 0.0)
        .count();
    let seconds = v.len() as f64 * quad_wire::DT;
    (hi - lo, crossings as f64 / 2.0 / seconds)
}

/// What this run shows beyond the paper's claims: the command ripple of each controller once
/// the failure-free step has settled (Fig. 7's last second).
fn findings_section(s: &mut String, runs: &[RunResult]) {
    let _ = writeln!(
        s,
        "\n## Beyond the paper's claims\n\nRotor-1 delivered voltage in the failure-free step (Fig. 7), in the fifth second and in the last second, with the largest position error of the last second:\n\n| controller | peak to peak, 4-5 s (V) | frequency (Hz) | peak to peak, last second (V) | frequency (Hz) | peak position error, last second (m) |\n|---|---|---|---|---|---|"
    );
    for a in PAIR {
        let recs = &find(runs, Case::Step, a).records;
        let n = recs.len();
        let last = &recs[n.saturating_sub(1000)..];
        let early = ripple(&recs[4000.min(n)..5000.min(n)], 0);
        let late = ripple(last, 0);
        let err = last
            .iter()
            .flat_map(|r| errors(r).into_iter().take(3))
            .fold(0.0f64, |m, e| m.max(e.abs()));
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.1} | {:.4} | {:.1} | {err:.4} |",
            controller_label(a),
            early.0,
            early.1,
            late.0,
            late.1
        );
    }
    let _ = writeln!(
        s,
        "\nA command ripple larger in the last second than in the fifth while the outputs stay put is a sustained oscillation of the command loop, not a transient; the text copy of the paper has no figure data to compare it with."
    );
}

fn intermittent_table(s: &mut String, i: &Inputs) {
    let _ = writeln!(
        s,
        "\n## 5.2: rotor 2 at 0.5 for 1 <= t < 3 s during the 1 m XY step (deviation from the same controller's fault-free run)\n\n| controller | verdict | peak X (m) | Y (m) | Z (m) | psi (rad) | integrated (sum) | sign changes after 3 s | mean rotor-2 V during the fault | its excess over the fault-free run (V) |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for a in PAIR {
        let m = intermittent_measure(i.runs, a);
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {:.3} | {:+.3} |",
            controller_label(a),
            word(m.stable),
            m.peak[0],
            m.peak[1],
            m.peak[2],
            m.peak[3],
            m.iae,
            m.sign_changes,
            m.rotor2_mean_voltage,
            m.rotor2_extra_voltage
        );
    }
}

fn map_tables(s: &mut String, m: &FaultToleranceMap) {
    let _ = writeln!(
        s,
        "\n## Fault-tolerance map (bisection to {}, in-process, `bench threshold`'s search)\n\nPhysical limit (v_h / 14.8)^2 = {:.4}.\n\n| rotor (from hover) | LQR+I stable at | LQR+I unstable at | L1 stable at | L1 unstable at |\n|---|---|---|---|---|",
        m.resolution, m.physical_limit
    );
    let u = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
    for rotor in 1..=4 {
        let (Some(q), Some(l)) = (
            m.hover(Algorithm::Lqri, rotor),
            m.hover(Algorithm::L1, rotor),
        ) else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {rotor} | {:.4} | {} | {:.4} | {} |",
            q.stable,
            u(q.unstable),
            l.stable,
            u(l.unstable)
        );
    }
    let _ = writeln!(
        s,
        "\n| permanent rotor-{INTERMITTENT_ROTOR} fault at t (s) during the step | LQR+I stable at | L1 stable at |\n|---|---|---|"
    );
    for (q, l) in m
        .during_step(Algorithm::Lqri)
        .zip(m.during_step(Algorithm::L1))
    {
        let _ = writeln!(s, "| {} | {:.4} | {:.4} |", q.at, q.stable, l.stable);
    }
}

fn choices_section(s: &mut String, d: &Design, link: &str) {
    let _ = writeln!(
        s,
        "\n## Where this implementation departs from the paper\n\nEach is argued, with its evidence, in [docs/paper-notes.md]({link}).\n"
    );
    let items = [
        "Model: eq. 13 is garbled and not used; the clean eqs. 5, 6, 8, 10 are, with `L / I_x` in eq. 6.".to_string(),
        "Eq. 46's layout is garbled; A is derived at hover and checked against the plant's numerical Jacobian.".into(),
        "Input matrix: `B = B_m Lambda` (squared voltages) wherever the paper writes `B_m` as an input matrix (eqs. 22, 25, 29-33).".into(),
        "Inner-loop sign: `u1 = -K1 x`, `A_m = A - B K1` (eq. 43's convention; the printed K1 is that gain).".into(),
        "Eq. 50, rows 3-4 column 5 are read as misprints (claim 1).".into(),
        "Eqs. 38-39: the stable form `u2_dot = -k (Delta_hat u2 + eta_1 + eta_2m - Kg r)` of Hovakimyan and Cao, not the literal sign.".into(),
        format!("Eq. 40's improper `eta_2m` is realised as `{}`.", d.l1.params.eta2m),
        format!("Unpublished tunables: filter gain k = {}, adaptation gain Gamma = {}, projection epsilon = {}.", d.l1.params.k, d.l1.params.gamma, d.l1.params.epsilon),
        "Discretisation (not given): RK4 plant at 1 ms, zero-order-hold predictor, forward-Euler adaptive laws and LQR+I integrator.".into(),
        "\"Unstable\" is this bench's verdict: non-finite, position error over 10 m or tilt over 1.2 rad, or not within 5 cm and 0.05 rad over the last second.".into(),
        "The figures plot the delivered voltage sqrt(delta U); the command is saturated at 14.8 V before the fault scales it.".into(),
    ];
    for it in items {
        let _ = writeln!(s, "- {it}");
    }
}

fn csv_section(s: &mut String, runs: &[RunResult]) {
    let _ = writeln!(
        s,
        "\n## Per-tick logs\n\nThe plant's log of every run (one row per tick, the `bench run` columns then the loop's stamps):\n\n| run | controller | rows | tick loop (ms) | identical to in-process |\n|---|---|---|---|---|"
    );
    for r in runs {
        let file = r
            .csv
            .file_name()
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "| [csv/{file}](csv/{file}) | {} | {} | {:.1} | {} |",
            controller_label(r.experiment.algorithm),
            r.records.len(),
            r.loop_ms,
            if r.identical { "yes" } else { "NO" }
        );
    }
}

/// A link from `dir` to `target`: relative when both resolve, else `target` as given.
pub fn relative_link(dir: &Path, target: &Path) -> String {
    let (Ok(from), Ok(to)) = (dir.canonicalize(), target.canonicalize()) else {
        return target.display().to_string();
    };
    let (f, t): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = vec!["..".into(); f.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().to_string()),
    );
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::{RunConfig, run};
    use fault_injector::Scenario;

    fn design() -> Design {
        Design::new(&quad_wire::Vehicle::DRAGANFLY_X_PRO).unwrap()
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
    fn links_are_relative_between_existing_paths() {
        let root = std::env::temp_dir().join(format!("rel-link-{}", std::process::id()));
        std::fs::create_dir_all(root.join("a/b")).unwrap();
        std::fs::create_dir_all(root.join("docs")).unwrap();
        std::fs::write(root.join("docs/n.md"), "").unwrap();
        let link = relative_link(&root.join("a/b"), &root.join("docs/n.md"));
        std::fs::remove_dir_all(&root).unwrap();
        assert_eq!(link, "../../docs/n.md");
        assert_eq!(
            relative_link(Path::new("/nonexistent"), Path::new("x.md")),
            "x.md"
        );
    }
}
