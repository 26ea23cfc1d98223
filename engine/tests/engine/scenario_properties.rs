//! Property tests of the scenario parser and the schedule's event messages.
//!
//! * Any text, and any mangling of a valid scenario file (lines dropped, good and bad lines
//!   inserted), is parsed without a panic; every refusal is one line, one that points into the
//!   text names its line (within the text) and, for a bad value, the field; every refusal of a
//!   mangled file points at a line.
//! * A generated valid scenario, written as TOML (times as `at` seconds or `tick`), parses to
//!   exactly the scenario built event by event; an event moved to or past the end is refused
//!   at its own line and field.
//! * Every message of a valid scenario's schedule is accepted by the plant's reader
//!   (`quad_engine::plant::core::Event::from_message`) with the same change at the same tick; a message with
//!   a delta outside (0, 1], a non-finite reference or a rotor beyond 3 is refused.

use proptest::prelude::*;
use quad_engine::Reference;
use quad_engine::messages::EventKind;
use quad_engine::plant::core::{Change, Due, Event, Message};
use quad_engine::scenario::file::{ScenarioFileError, parse};
use quad_engine::scenario::schedule::{event, schedule_events};
use quad_engine::scenario::{Scenario, ScenarioError};

/// A fault: tick, rotor 1-4, delta in (0, 1]; a reference change: tick, `[X Y Z psi]`.
#[derive(Clone, Debug)]
struct Spec {
    duration_ticks: u64,
    faults: Vec<(u64, usize, f64, bool)>,
    references: Vec<(u64, [f64; 4], bool)>,
}

fn delta() -> impl Strategy<Value = f64> {
    prop_oneof![Just(1.0), Just(f64::MIN_POSITIVE), 1e-9f64..=1.0]
}

fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e4), Just(-1e4), -1e4f64..=1e4]
}

/// Valid scenarios: every event strictly before the end; the bool says `at` (else `tick`).
fn spec() -> impl Strategy<Value = Spec> {
    (1u64..200_000).prop_flat_map(|duration_ticks| {
        let tick = 0..duration_ticks;
        let fault = (tick.clone(), 1usize..=4, delta(), any::<bool>());
        let reference = (tick, prop::array::uniform4(coordinate()), any::<bool>());
        (
            prop::collection::vec(fault, 0..8),
            prop::collection::vec(reference, 0..8),
        )
            .prop_map(move |(faults, references)| Spec {
                duration_ticks,
                faults,
                references,
            })
    })
}

fn time(tick: u64, as_seconds: bool) -> String {
    if as_seconds {
        format!("at = {:?}\n", quad_wire::Tick(tick).seconds())
    } else {
        format!("tick = {tick}\n")
    }
}

/// The scenario file of a spec, and the 1-based line of each event's time (faults first).
fn render(s: &Spec) -> (String, Vec<usize>) {
    let mut text = format!(
        "name = \"generated\"\nduration = {:?}\n",
        quad_wire::Tick(s.duration_ticks).seconds()
    );
    let mut lines = Vec::new();
    for &(tick, rotor, delta, secs) in &s.faults {
        text.push_str("\n[[fault]]\n");
        text.push_str(&format!("rotor = {rotor}\ndelta = {delta:?}\n"));
        lines.push(text.lines().count() + 1);
        text.push_str(&time(tick, secs));
    }
    for (tick, r, secs) in &s.references {
        text.push_str("\n[[reference]]\n");
        lines.push(text.lines().count() + 1);
        text.push_str(&time(*tick, *secs));
        for (name, v) in ["x", "y", "z", "psi"].iter().zip(r) {
            text.push_str(&format!("{name} = {v:?}\n"));
        }
    }
    (text, lines)
}

/// The scenario a spec describes, built event by event.
fn build(s: &Spec) -> Scenario {
    let mut sc = Scenario::hover(quad_wire::Tick(s.duration_ticks).seconds()).unwrap();
    sc.name = "generated".into();
    for &(tick, rotor, delta, _) in &s.faults {
        sc.add_fault(tick, rotor, delta).unwrap();
    }
    for (tick, r, _) in &s.references {
        sc.add_reference(*tick, Reference::from(*r));
    }
    sc
}

/// The checks every refusal must pass, whatever the text was.
fn check_refusal(e: &ScenarioFileError, text: &str) {
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "not one line: {msg}");
    assert!(msg.starts_with("gen.toml: "), "{msg}");
    if let Some(line) = e.line() {
        assert!(msg.contains(&format!("line {line}")), "{msg}");
        assert!(
            line >= 1 && line <= text.lines().count().max(1) + 1,
            "{line}: {msg}"
        );
    }
    match e {
        ScenarioFileError::Field { field, .. } => {
            assert!(msg.contains(&format!("field `{field}`")), "{msg}")
        }
        ScenarioFileError::AtAndTick { .. } | ScenarioFileError::MissingTime { .. } => {
            assert!(msg.contains("`at`"), "{msg}")
        }
        _ => {}
    }
}

/// Pieces of scenario files, good and bad, to mangle valid files with.
fn fragment() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("[[fault]]".to_string()),
        Just("[[reference]]".to_string()),
        Just("[fault]".to_string()),
        Just("duration = 5.0".to_string()),
        Just("duration = -1".to_string()),
        Just("at = 1e300".to_string()),
        Just("tick = -3".to_string()),
        Just("rotor = 0".to_string()),
        Just("rotor = 99999999999999999999".to_string()),
        Just("delta = nan".to_string()),
        Just("delta = inf".to_string()),
        Just("x = \"one\"".to_string()),
        Just("psi = -inf".to_string()),
        Just("bogus = 1".to_string()),
        Just("name = 3".to_string()),
        Just("\"unterminated".to_string()),
        Just("= =".to_string()),
        Just("tick = 5\nat = 0.005".to_string()),
        "[a-z =\\[\\]\\.0-9\"-]{0,24}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn any_text_is_parsed_without_panic_and_refusals_name_their_line(text in "\\PC{0,200}") {
        if let Err(e) = parse(&text, "gen.toml") {
            check_refusal(&e, &text);
        }
    }

    #[test]
    fn mangled_scenarios_are_refused_with_line_and_field(
        s in spec(),
        cuts in prop::collection::vec((any::<prop::sample::Index>(), fragment()), 1..4),
        drops in prop::collection::vec(any::<prop::sample::Index>(), 0..3),
    ) {
        let (text, _) = render(&s);
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        for at in drops {
            lines.remove(at.index(lines.len()));
        }
        for (at, piece) in cuts {
            let i = at.index(lines.len() + 1);
            lines.insert(i, piece);
        }
        let text = lines.join("\n");
        if let Err(e) = parse(&text, "gen.toml") {
            assert!(e.line().is_some(), "refusal without a line: {e}");
            check_refusal(&e, &text);
        }
    }

    #[test]
    fn valid_scenarios_parse_to_the_events_they_describe(s in spec()) {
        let (text, _) = render(&s);
        let parsed = parse(&text, "gen.toml").map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&parsed, &build(&s));
        prop_assert_eq!(parsed.check_within_run(), Ok(()));
    }

    #[test]
    fn an_event_at_or_after_the_end_is_refused_at_its_line(
        s in spec(),
        pick in any::<prop::sample::Index>(),
        past in 0u64..5000,
    ) {
        let n = s.faults.len() + s.references.len();
        prop_assume!(n > 0);
        let i = pick.index(n);
        let mut late = s.clone();
        let tick = s.duration_ticks + past;
        let secs = if i < s.faults.len() {
            late.faults[i].0 = tick;
            late.faults[i].3
        } else {
            late.references[i - s.faults.len()].0 = tick;
            late.references[i - s.faults.len()].2
        };
        let (text, lines) = render(&late);
        let e = parse(&text, "gen.toml").expect_err("a late event was accepted");
        check_refusal(&e, &text);
        let field = if secs { "at" } else { "tick" };
        let first_late = lines[i];
        match e {
            ScenarioFileError::Field { line, field: f, problem, .. } => {
                // Events are checked in file order: the refused one is the late one.
                prop_assert_eq!(line, first_late, "{}", text);
                prop_assert_eq!(f, field);
                prop_assert!(matches!(
                    problem,
                    quad_engine::scenario::file::FieldError::Scenario(ScenarioError::AfterEnd { .. })
                ), "{:?}", problem);
            }
            other => prop_assert!(false, "{other:?}"),
        }
        // The same scenario built in code is refused as a whole, too.
        prop_assert!(build(&late).check_within_run().is_err());
    }

    #[test]
    fn every_message_of_a_valid_schedule_is_accepted_by_the_plant(
        s in spec(),
        source in 1u64..u64::MAX,
    ) {
        let sc = build(&s);
        let messages = schedule_events(&sc, source);
        prop_assert_eq!(messages.len(), sc.faults.len() + sc.references.len() + 1);
        let mut changes = Vec::new();
        for m in &messages {
            match Event::from_message(m) {
                Ok(Message::Event(e)) => {
                    prop_assert_eq!(e.source, source);
                    let Due::At(tick) = e.due else {
                        return Err(TestCaseError::fail("a timed event read as next-tick"));
                    };
                    changes.push((tick, e.change));
                }
                Ok(Message::EndOfSchedule(end)) => {
                    prop_assert_eq!(end.len, (messages.len() - 1) as u64);
                    prop_assert_eq!(end.duration_ticks, sc.duration_ticks);
                }
                Err(r) => return Err(TestCaseError::fail(format!("refused {m:?}: {r}"))),
            }
        }
        let expected: Vec<(u64, Change)> = sc
            .faults
            .iter()
            .map(|f| (f.tick, Change::Fault { rotor: f.rotor, delta: f.delta }))
            .chain(sc.references.iter().map(|r| (r.tick, Change::Reference(r.r))))
            .collect();
        prop_assert_eq!(changes, expected);
    }

    #[test]
    fn bad_deltas_rotors_and_references_are_refused_by_the_plant(
        bad_delta in prop_oneof![
            Just(0.0), Just(-0.0), Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY),
            -1e9f64..=0.0, (1.0f64..1e9).prop_filter("above 1", |d| *d > 1.0),
        ],
        rotor in 4u32..,
        bad_entry in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        slot in 0usize..4,
        tick in any::<u64>(),
    ) {
        let mut e = event(EventKind::Fault, tick, 1, 1);
        e.delta = bad_delta;
        prop_assert!(Event::from_message(&e).is_err(), "delta {} accepted", bad_delta);
        let mut e = event(EventKind::Fault, tick, 1, 1);
        e.rotor = rotor;
        prop_assert!(Event::from_message(&e).is_err(), "rotor {} accepted", rotor);
        let mut e = event(EventKind::Reference, tick, 1, 1);
        e.r[slot] = bad_entry;
        prop_assert!(Event::from_message(&e).is_err(), "reference {:?} accepted", e.r);
    }
}
