//! The L1 issue's claims, in-process (paper section 5): fault tolerance beyond LQR+I on every
//! rotor, the threshold, the intermittent fault and the fault-free step.

use bench::metrics::{StabilityCriteria, summarise, verdict};
use bench::report::compare;
use bench::runner::{RunConfig, run};
use bench::threshold::{ThresholdSearch, search, trial};
use controller::{Algorithm, Design};
use fault_injector::Scenario;
use quad_wire::Vehicle;

fn design() -> Design {
    Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap()
}

#[test]
fn every_claim_of_section_5_holds_on_every_rotor() {
    let report = compare(&design(), false).unwrap();
    let failed: Vec<_> = report.claims.iter().filter(|c| !c.holds).collect();
    assert!(failed.is_empty(), "claims that do not hold: {failed:#?}");
    assert_eq!(report.claims.len(), 1 + 4 * 4);
}

#[test]
fn l1_is_stable_at_0_30_where_lqri_is_not() {
    let d = design();
    let s = ThresholdSearch::default();
    let l1 = trial(&d, &RunConfig::new(Algorithm::L1), &s, 0.30).unwrap();
    let lqri = trial(&d, &RunConfig::new(Algorithm::Lqri), &s, 0.30).unwrap();
    assert!(l1.stable, "{:?}", l1.verdict);
    assert!(!lqri.stable, "{:?}", lqri.verdict);
}

#[test]
fn l1_threshold_is_at_most_0_27_and_above_the_physical_limit() {
    let d = design();
    let s = ThresholdSearch {
        resolution: 0.002,
        delta_lo: 0.2,
        ..Default::default()
    };
    let t = search(&d, &RunConfig::new(Algorithm::L1), &s).unwrap();
    let limit = Vehicle::DRAGANFLY_X_PRO.physical_delta_limit();
    assert!(t.stable <= 0.27, "stable only down to {}", t.stable);
    assert!(
        t.unstable.unwrap() >= limit - 0.002,
        "stable below the physical limit? {t:?}"
    );
}

#[test]
fn l1_with_a_one_tick_late_command_keeps_its_threshold() {
    // The default filter gain keeps the loop robust to transport delay (k = 50 is not).
    let d = design();
    let s = ThresholdSearch {
        resolution: 0.005,
        delta_lo: 0.2,
        ..Default::default()
    };
    let cfg = RunConfig {
        delay_ticks: 1,
        ..RunConfig::new(Algorithm::L1)
    };
    let t = search(&d, &cfg, &s).unwrap();
    assert!(t.stable <= 0.27, "{t:?}");
}

#[test]
fn a_bumpless_swap_at_hover_moves_the_vehicle_less_than_a_centimetre() {
    let d = design();
    let s = Scenario::hover(6.0).unwrap();
    let mut cfg = RunConfig::new(Algorithm::Lqri);
    cfg.swaps = controller::swap::SwapSchedule::from_ticks(&[
        (2000, Algorithm::L1),
        (4000, Algorithm::Lqri),
    ])
    .unwrap();
    let recs = run(&d, &s, &cfg).unwrap();
    let peak = summarise(&recs, 0, d.vehicle.u_max()).peak_error;
    assert!(peak[0].max(peak[1]).max(peak[2]) < 0.01, "{peak:?}");
    for &t in &[2000usize, 4000] {
        let jump = (recs[t].u - recs[t - 1].u).amax();
        assert!(jump < 1.0, "command jump {jump} V^2 at tick {t}");
    }
}

#[test]
fn a_swap_during_a_fault_keeps_the_vehicle_stable() {
    let d = design();
    let s = Scenario::intermittent(2, 0.5, 1.0, 3.0, 15.0).unwrap();
    let mut cfg = RunConfig::new(Algorithm::Lqri);
    cfg.swaps = controller::swap::SwapSchedule::from_ticks(&[
        (1500, Algorithm::L1),
        (6000, Algorithm::Lqri),
    ])
    .unwrap();
    let recs = run(&d, &s, &cfg).unwrap();
    assert!(verdict(&recs, &StabilityCriteria::default()).is_stable());
}
