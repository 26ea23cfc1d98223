//! A scenario as the plant receives it: the event messages of its timed faults and reference
//! changes, then the end-of-schedule marker. The fault-injector process publishes exactly
//! these; the in-process runner (`crate::sim::runner`) hands the same messages to the plant's core,
//! so both paths apply the same events at the same ticks.

use crate::messages::{EventKind, EventV1};
use crate::scenario::Scenario;

/// A message with no payload yet.
pub fn event(kind: EventKind, tick: u64, source: u64, seq: u64) -> EventV1 {
    EventV1 {
        kind: kind.into(),
        rotor: 0,
        tick,
        delta: 1.0,
        r: [0.0; 4],
        source,
        seq,
        schedule_len: 0,
        duration_ticks: 0,
    }
}

/// The events of a scenario, in the order they are sent, ending with the end-of-schedule marker.
pub fn schedule_events(s: &Scenario, source: u64) -> Vec<EventV1> {
    let mut out = Vec::with_capacity(s.faults.len() + s.references.len() + 1);
    let mut seq = 0;
    for f in &s.faults {
        seq += 1;
        let mut e = event(EventKind::Fault, f.tick, source, seq);
        e.rotor = f.rotor as u32;
        e.delta = f.delta;
        out.push(e);
    }
    for r in &s.references {
        seq += 1;
        let mut e = event(EventKind::Reference, r.tick, source, seq);
        e.r = r.r.into();
        out.push(e);
    }
    let mut end = event(EventKind::EndOfSchedule, 0, source, seq + 1);
    end.schedule_len = seq;
    end.duration_ticks = s.duration_ticks;
    out.push(end);
    out
}
