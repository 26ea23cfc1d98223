//! Case `i` is a pure function of (seed, i): the same from two campaign values, on other
//! threads, in any order; the draws cover their ranges; the cases of one draw differ only in
//! the controller; fixing one variable leaves the others' draws alone.

use quad_campaign::{Campaign, Case};
use std::collections::HashSet;

const FILE: &str = r#"
name = "t"
duration = 4.0
delay = { min = 0, max = 3 }
[fault]
rotors = [1, 2, 3, 4]
second = 0.5
depth = { min = 0.2, max = 0.9 }
onset = { min = 0.5, max = 3.0 }
length = { min = 0.25, max = 1.0 }
[uncertainty]
mass = 0.1
inertia = 0.2
kf = 0.05
km = 0.05
[[controller]]
algorithm = "lqri"
[[controller]]
algorithm = "l1"
"#;

fn campaign(text: &str) -> Campaign {
    Campaign::parse(text, "test.toml").unwrap()
}

/// Everything a case holds but its design, as text (the design is the campaign's, shared).
fn key(c: &Case) -> String {
    format!(
        "{} {} {} {} {:?} {:?} {:?} {:?} {:?} {} {}",
        c.index,
        c.draw,
        c.controller,
        c.algorithm,
        c.faults,
        c.onset.to_bits(),
        c.length.map(f64::to_bits),
        c.scales,
        c.plant,
        c.delay_ticks,
        c.duration
    )
}

#[test]
fn a_case_is_a_pure_function_of_seed_and_index() {
    let (a, b) = (campaign(FILE), campaign(FILE));
    let forward: Vec<String> = (0..400).map(|i| key(&a.case(99, i))).collect();
    let backward: Vec<String> = (0..400).rev().map(|i| key(&b.case(99, i))).collect();
    let reversed: Vec<String> = backward.into_iter().rev().collect();
    assert_eq!(forward, reversed);
    // On other threads, interleaved.
    let threaded: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|t| {
                let b = &b;
                s.spawn(move || {
                    (0..400u64)
                        .filter(|i| i % 4 == t)
                        .map(|i| (i, key(&b.case(99, i))))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<(u64, String)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        all.sort();
        all.into_iter().map(|(_, k)| k).collect()
    });
    assert_eq!(forward, threaded);
    // Another seed gives other cases.
    let other: Vec<String> = (0..400).map(|i| key(&a.case(100, i))).collect();
    assert_ne!(forward, other);
}

#[test]
fn draws_cover_their_ranges_and_pairs_share_them() {
    let c = campaign(FILE);
    let (mut rotors, mut delays) = (HashSet::new(), HashSet::new());
    let mut two = 0;
    for i in (0..4000).step_by(2) {
        let (lqri, l1) = (c.case(5, i), c.case(5, i + 1));
        assert_eq!(
            (lqri.controller.as_str(), l1.controller.as_str()),
            ("lqri", "l1")
        );
        assert_eq!(lqri.draw, l1.draw);
        assert_eq!(format!("{:?}", lqri.faults), format!("{:?}", l1.faults));
        assert_eq!(lqri.plant, l1.plant);
        for f in &lqri.faults {
            assert!((0.2..=0.9).contains(&f.depth), "{f:?}");
            rotors.insert(f.rotor);
        }
        if lqri.faults.len() == 2 {
            two += 1;
            assert_ne!(lqri.faults[0].rotor, lqri.faults[1].rotor);
        }
        assert!((0.5..=3.0).contains(&lqri.onset));
        assert!((0.25..=1.0).contains(&lqri.length.unwrap()));
        let s = lqri.scales;
        assert!((0.9..=1.1).contains(&s.mass) && (0.8..=1.2).contains(&s.iz));
        assert!((0.95..=1.05).contains(&s.kf) && (0.95..=1.05).contains(&s.km));
        delays.insert(lqri.delay_ticks);
    }
    assert_eq!(rotors.len(), 4);
    assert_eq!(delays, HashSet::from([0, 1, 2, 3]));
    assert!(
        (850..1150).contains(&two),
        "{two} of 2000 draws with two rotors"
    );
}

#[test]
fn fixing_one_variable_leaves_the_other_draws_as_they_were() {
    let ranged = campaign(FILE);
    let fixed = campaign(&FILE.replace("mass = 0.1", "mass = 0.0"));
    for i in 0..50 {
        let (a, b) = (ranged.case(3, i), fixed.case(3, i));
        assert_eq!(b.scales.mass, 1.0);
        assert_eq!(b.plant.mass, quad_engine::Vehicle::DRAGANFLY_X_PRO.mass);
        assert_ne!(a.scales.mass, 1.0);
        assert_eq!((a.scales.ix, a.scales.km), (b.scales.ix, b.scales.km));
        assert_eq!(format!("{:?}", a.faults), format!("{:?}", b.faults));
        assert_eq!((a.onset, a.delay_ticks), (b.onset, b.delay_ticks));
    }
}

#[test]
fn without_uncertainty_the_plant_is_the_design_s_vehicle() {
    let text = FILE.replace(
        "[uncertainty]\nmass = 0.1\ninertia = 0.2\nkf = 0.05\nkm = 0.05\n",
        "",
    );
    let c = campaign(&text);
    for i in 0..20 {
        let case = c.case(1, i);
        assert_eq!(case.plant, case.design.vehicle);
    }
}

#[test]
fn an_intermittent_fault_clears_within_the_run_or_lasts_to_its_end() {
    let c = campaign(FILE);
    for i in 0..200 {
        let case = c.case(8, i);
        let s = case.scenario();
        let n = case.faults.len();
        match case.end_tick() {
            Some(end) => {
                assert_eq!(s.faults.len(), 2 * n);
                assert!(
                    s.faults[n..]
                        .iter()
                        .all(|e| e.tick == end && e.delta == 1.0)
                );
            }
            None => assert_eq!(s.faults.len(), n),
        }
        assert!(s.faults.iter().all(|e| e.tick < s.duration_ticks));
        assert_eq!(s.faults[0].tick, case.onset_tick());
    }
}
