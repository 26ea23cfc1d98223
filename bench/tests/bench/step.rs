//! `bench step`'s measurement (the library function): every entry present with one sample per
//! call (and in the README's Markdown table), no allocation inside the controllers' answers or the adaptation step, an allocation
//! inside a timed section seen, and zero calls refused.

use bench::timing::step::{Config, KEYS, StepError, current_cpu, place, time_calls, time_hot_path};
use quad_engine::Vehicle;
use quad_engine::control::Design;
use std::hint::black_box;

fn design() -> Design {
    Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap()
}

#[test]
fn every_entry_has_a_sample_per_call_and_the_controllers_do_not_allocate() {
    // More than one 20 s scenario (20 000 ticks): the restart is crossed too.
    let calls = 20_500u64;
    let hot = time_hot_path(&design(), calls).unwrap();
    let report = hot.report(Config::current(calls, current_cpu(), Vec::new()));
    assert!(report.config.allocations_counted);
    let j = serde_json::to_value(&report).unwrap();
    let fields = [
        "samples",
        "min_ns",
        "p50_ns",
        "p90_ns",
        "p99_ns",
        "p999_ns",
        "p9999_ns",
        "max_ns",
        "mean_ns",
        "allocs_per_step",
        "clock_pairs",
    ];
    for key in KEYS {
        for f in fields {
            assert!(j[key].get(f).is_some(), "{key} has no {f}: {}", j[key]);
        }
        assert_eq!(j[key]["samples"], calls, "{key}");
        let (p50, max) = (j[key]["p50_ns"].as_u64(), j[key]["max_ns"].as_u64());
        assert!(p50.unwrap() >= 1 && p50 <= max, "{key}: {}", j[key]);
    }
    for key in ["l1_adaptation", "l1_step", "lqri_step", "lqr_step"] {
        assert_eq!(j[key]["allocs_per_step"], 0.0, "{key} allocates");
    }
    assert_eq!(j["plant_step"]["clock_pairs"], 2);
    assert_eq!(j["config"]["calls"], calls);
    assert_eq!(j.as_object().unwrap().len(), KEYS.len() + 1);
    let hgrm = hot.entries().map(|(key, t, _)| (key, t.histogram.len()));
    assert!(hgrm.iter().all(|&(_, n)| n == calls), "{hgrm:?}");
    // The README's table: the command, CPU model and date above it, one row per entry with
    // its p50.
    let md = bench::timing::step::markdown(&report);
    let first = md.lines().next().unwrap();
    assert!(first.starts_with("`bench"), "{first}");
    assert!(
        first.contains(&bench::timing::markdown::cpu_model()),
        "{first}"
    );
    assert!(first.contains(&bench::timing::markdown::today()), "{first}");
    for key in KEYS {
        let name = format!("`{key}`");
        let row = md
            .lines()
            .filter_map(bench::timing::markdown::cells)
            .find(|c| c[0] == name)
            .unwrap_or_else(|| panic!("no row {name} in\n{md}"));
        assert_eq!(
            row[2],
            report_p50(&j, key).to_string(),
            "{key} p50 in\n{md}"
        );
    }
}

fn report_p50(j: &serde_json::Value, key: &str) -> u64 {
    j[key]["p50_ns"].as_u64().unwrap()
}

#[test]
fn an_allocation_inside_a_timed_section_is_counted() {
    let allocating = time_calls(100, || drop(black_box(vec![1u8; 8])));
    assert_eq!(allocating.allocations, 100);
    assert_eq!(allocating.entry(1).allocs_per_step, 1.0);
    let clock = time_calls(100, || {});
    assert_eq!(clock.entry(1).allocs_per_step, 0.0);
    assert_eq!(clock.entry(1).latency.samples, 100);
}

#[test]
fn zero_calls_and_out_of_range_placements_are_refused() {
    assert!(matches!(
        time_hot_path(&design(), 0),
        Err(StepError::NoCalls)
    ));
    assert!(place(None, Some(0)).is_err());
    assert!(place(Some(libc::CPU_SETSIZE as usize), None).is_err());
    assert!(place(None, None).unwrap().is_empty());
}
