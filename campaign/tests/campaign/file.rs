//! Campaign files: the examples load; every malformed file is refused with the line and the
//! field that are wrong.

use quad_campaign::{Campaign, CampaignError, Dist};
use std::path::Path;

const GOOD: &str = r#"name = "g"
duration = 10.0
delay = 1
[fault]
rotors = [2, 3]
depth = { min = 0.3, max = 0.8 }
onset = 2.0
[uncertainty]
mass = 0.1
[[controller]]
algorithm = "l1"
k = 15.0
adaptation = "gradient"
[[controller]]
algorithm = "lqri"
name = "baseline"
"#;

fn refused(text: &str) -> CampaignError {
    Campaign::parse(text, "bad.toml").expect_err("a malformed file must be refused")
}

/// The error names `line` and `field`, in the message and in its accessors.
fn assert_names(text: &str, line: usize, field: &str) {
    let e = refused(text);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("bad.toml: line {line}, field `{field}`: ")),
        "{msg}"
    );
    assert_eq!((e.line(), e.field()), (Some(line), Some(field)), "{msg}");
}

#[test]
fn a_good_file_reads_as_written() {
    let c = Campaign::parse(GOOD, "good.toml").unwrap();
    assert_eq!((c.name.as_str(), c.duration), ("g", 10.0));
    assert_eq!(c.fault.rotors, [2, 3]);
    assert_eq!(c.fault.depth, Dist::Uniform { min: 0.3, max: 0.8 });
    assert_eq!(c.fault.onset, Dist::Fixed(2.0));
    assert_eq!(c.fault.length, None);
    assert_eq!((c.delay.min, c.delay.max), (1, 1));
    assert_eq!((c.uncertainty.mass, c.uncertainty.kf), (0.1, 0.0));
    let names: Vec<&str> = c.controllers.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["l1", "baseline"]);
    assert_eq!(c.controllers[0].l1.k, 15.0);
    assert_eq!(c.controllers[0].design.l1.params.k, 15.0);
    assert_eq!(
        c.controllers[0].design.vehicle,
        quad_engine::Vehicle::DRAGANFLY_X_PRO
    );
}

#[test]
fn the_examples_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    for name in ["rotor-faults.toml", "intermittent-pairs.toml"] {
        let c = Campaign::load(dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert!(!c.controllers.is_empty(), "{name}");
    }
}

#[test]
fn values_out_of_range_name_their_line_and_field() {
    let cases = [
        (
            "depth = { min = 0.3, max = 0.8 }",
            "depth = { min = 0.3, max = 1.5 }",
            6,
            "depth",
        ),
        (
            "depth = { min = 0.3, max = 0.8 }",
            "depth = { min = 0.8, max = 0.3 }",
            6,
            "depth",
        ),
        ("depth = { min = 0.3, max = 0.8 }", "depth = 0", 6, "depth"),
        ("onset = 2.0", "onset = 10.0", 7, "onset"),
        ("rotors = [2, 3]", "rotors = [2, 5]", 5, "rotors"),
        ("rotors = [2, 3]", "rotors = [2, 2]", 5, "rotors"),
        ("rotors = [2, 3]", "rotors = []", 5, "rotors"),
        ("duration = 10.0", "duration = -1", 2, "duration"),
        ("delay = 1", "delay = 1.5", 3, "delay"),
        ("delay = 1", "delay = { min = 0, max = 5000 }", 3, "delay"),
        ("mass = 0.1", "mass = 1.5", 9, "mass"),
        ("k = 15.0", "k = -2.0", 12, "k"),
        ("k = 15.0", "k = 900.0", 12, "k"),
        (
            "adaptation = \"gradient\"",
            "adaptation = \"fast\"",
            13,
            "adaptation",
        ),
        (
            "algorithm = \"lqri\"",
            "algorithm = \"pid\"",
            15,
            "algorithm",
        ),
        ("name = \"baseline\"", "name = \"l1\"", 16, "name"),
        (
            "algorithm = \"lqri\"",
            "algorithm = \"lqri\"\ngamma = 10.0",
            16,
            "gamma",
        ),
    ];
    for (from, to, line, field) in cases {
        assert!(GOOD.contains(from), "{from}");
        assert_names(&GOOD.replacen(from, to, 1), line, field);
    }
}

#[test]
fn a_second_rotor_needs_two_candidates() {
    let text = GOOD.replace("rotors = [2, 3]", "rotors = [2]\nsecond = 0.5");
    assert_names(&text, 6, "second");
}

#[test]
fn shape_errors_name_their_line() {
    let cases = [
        ("onset = 2.0", "onset = 2.0\nspeed = 3", 8, "speed"),
        (
            "depth = { min = 0.3, max = 0.8 }",
            "depth = { min = 0.3 }",
            6,
            "max",
        ),
        (
            "depth = { min = 0.3, max = 0.8 }",
            "depth = { low = 0.3, max = 0.8 }",
            6,
            "low",
        ),
        ("onset = 2.0", "onset = \"soon\"", 7, "number"),
        ("duration = 10.0\n", "", 0, "duration"),
    ];
    for (from, to, line, word) in cases {
        let e = refused(&GOOD.replacen(from, to, 1));
        let msg = e.to_string();
        assert!(matches!(e, CampaignError::Syntax { .. }), "{msg}");
        if line > 0 {
            assert_eq!(e.line(), Some(line), "{msg}");
        }
        assert!(msg.starts_with("bad.toml: ") && msg.contains(word), "{msg}");
    }
}

#[test]
fn a_campaign_needs_a_controller_and_a_readable_file() {
    let no_controller = GOOD.split("[[controller]]").next().unwrap();
    let msg = refused(no_controller).to_string();
    assert!(msg.contains("[[controller]]"), "{msg}");
    let e = Campaign::load("/nonexistent/campaign.toml").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("cannot read campaign file /nonexistent/campaign.toml")
    );
}
