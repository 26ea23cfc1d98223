//! What the plant prints besides its log's rows: one line per [`Notice`] ([`notice_line`]),
//! and the rate limit on the notices a misbehaving client can cause ([`NoticeBudget`]).

use quad_engine::plant::core::{CommandRefusal, FailsafeAction, Notice};

/// The human-readable line for a notice.
pub fn notice_line(n: &Notice) -> String {
    match *n {
        Notice::Fault {
            tick,
            rotor,
            delta,
            source,
            seq,
        } => format!(
            "plant: fault took effect at {}: rotor {} delta {delta} (injector {source} event {seq})",
            at(tick),
            rotor + 1
        ),
        Notice::Reference {
            tick,
            r,
            source,
            seq,
        } => format!(
            "plant: reference took effect at {}: X {} Y {} Z {} psi {} (injector {source} event {seq})",
            at(tick),
            r[0],
            r[1],
            r[2],
            r[3]
        ),
        Notice::Refused { source, seq, why } => {
            format!("plant: refused event {seq} from injector {source}: {why}")
        }
        Notice::RejectedCommand {
            tick,
            controller,
            why,
        } => refused_line(tick, controller, why),
        Notice::Failsafe {
            tick,
            command_tick,
            action,
        } => failsafe_line(tick, command_tick, action),
        Notice::ControllerJoined {
            tick,
            controller,
            priority,
        } => format!(
            "plant: controller {controller} (priority {priority}) answering from {}",
            at(tick)
        ),
        Notice::ControllerLeft {
            tick,
            controller,
            dead,
        } => left_line(tick, controller, dead),
        Notice::ControllerBehind { tick, controller } => behind_line(tick, controller),
        Notice::PriorityTaken {
            tick,
            controller,
            priority,
            holder,
        } => format!(
            "plant: ignoring controller {controller} from tick {tick}: priority {priority} is held by controller {holder}"
        ),
        Notice::SourceChanged { tick, from, to } => {
            let from = instance(from);
            format!(
                "plant: applied command from controller {to} from {}, was {from}",
                at(tick)
            )
        }
        Notice::Resumed {
            tick,
            since,
            controller,
        } => format!(
            "plant: commands resumed at {} from controller {controller}, after {} ticks of failsafe",
            at(tick),
            tick - since
        ),
    }
}

/// `tick K (t = S s)`.
fn at(tick: u64) -> String {
    format!("tick {tick} (t = {})", quad_wire::Tick(tick))
}

/// A controller instance id, `none` for no controller.
fn instance(id: Option<u64>) -> String {
    id.map_or_else(|| "none".into(), |id| id.to_string())
}

/// [`notice_line`] of [`Notice::Failsafe`].
fn failsafe_line(tick: u64, command_tick: Option<u64>, action: FailsafeAction) -> String {
    let last = command_tick.map_or_else(
        || "no command has come".to_string(),
        |t| format!("the last command answered tick {t}"),
    );
    format!(
        "plant: command watchdog fired at {}: {last}; failsafe {} applied until a controller answers",
        at(tick),
        action.name()
    )
}

/// [`notice_line`] of [`Notice::RejectedCommand`].
fn refused_line(tick: u64, controller: u64, why: CommandRefusal) -> String {
    format!(
        "plant: refused the command of controller {controller} for tick {tick}: {why}; not applied, and not waited for again"
    )
}

/// [`notice_line`] of [`Notice::ControllerBehind`].
fn behind_line(tick: u64, controller: u64) -> String {
    format!(
        "plant: controller {controller} answers only the tick just left, not {}; not waited for until it answers the current tick",
        at(tick)
    )
}

/// [`notice_line`] of [`Notice::ControllerLeft`].
fn left_line(tick: u64, controller: u64, dead: bool) -> String {
    let how = if dead {
        "is dead (iceoryx2 dead-node detection)"
    } else {
        "stopped answering"
    };
    format!(
        "plant: controller {controller} {how} at {}; not waited for until it answers again",
        at(tick)
    )
}

/// Most notices about controllers, their commands and the events (joins, departures, changes
/// of the applied source, refused commands, priority conflicts, faults and references taking
/// effect, refused events) printed per second of simulated time; the others of that second are
/// counted and summarised in one line when the next second's first one comes, or at the end.
/// A client that misbehaves every tick cannot flood the plant's output; every tick is in the
/// log anyway. The watchdog's notices are always printed.
pub const CONTROLLER_NOTICES_PER_SECOND: u32 = 20;

/// The kinds of notice [`CONTROLLER_NOTICES_PER_SECOND`] limits, as the summary names them.
const LIMITED: [&str; 8] = [
    "refused commands",
    "changes of the applied controller",
    "controllers answering",
    "controllers gone",
    "priority conflicts",
    "faults taking effect",
    "references taking effect",
    "refused events",
];

/// Whether [`CONTROLLER_NOTICES_PER_SECOND`] limits `n`: the kinds a client can cause as
/// fast as it sends (all but the watchdog's).
pub fn is_rate_limited(n: &Notice) -> bool {
    limited_kind(n, 0).is_some()
}

/// Which limited kind a notice is, and its tick (a refused event carries none: it counts in
/// the current second).
fn limited_kind(n: &Notice, second: u64) -> Option<(usize, u64)> {
    match *n {
        Notice::RejectedCommand { tick, .. } => Some((0, tick)),
        Notice::SourceChanged { tick, .. } => Some((1, tick)),
        Notice::ControllerJoined { tick, .. } => Some((2, tick)),
        Notice::ControllerLeft { tick, .. } | Notice::ControllerBehind { tick, .. } => {
            Some((3, tick))
        }
        Notice::PriorityTaken { tick, .. } => Some((4, tick)),
        Notice::Fault { tick, .. } => Some((5, tick)),
        Notice::Reference { tick, .. } => Some((6, tick)),
        Notice::Refused { .. } => Some((7, second * quad_wire::TICKS_PER_SECOND)),
        Notice::Failsafe { .. } | Notice::Resumed { .. } => None,
    }
}

/// The rate limit of [`CONTROLLER_NOTICES_PER_SECOND`], by simulated second (1000 ticks).
#[derive(Debug, Default)]
pub struct NoticeBudget {
    second: u64,
    printed: u32,
    held: [u64; LIMITED.len()],
}

impl NoticeBudget {
    /// Whether to print `n`, and before it the summary of a second that is over, if notices
    /// were held in it.
    pub fn admit(&mut self, n: &Notice) -> (Option<String>, bool) {
        let Some((kind, tick)) = limited_kind(n, self.second) else {
            return (None, true);
        };
        let second = tick / quad_wire::TICKS_PER_SECOND;
        let summary = if second != self.second {
            let s = self.summary();
            (self.second, self.printed) = (second, 0);
            s
        } else {
            None
        };
        if self.printed < CONTROLLER_NOTICES_PER_SECOND {
            self.printed += 1;
            (summary, true)
        } else {
            self.held[kind] += 1;
            (summary, false)
        }
    }

    /// The summary of the notices held in the current second (none if none), and a reset.
    pub fn summary(&mut self) -> Option<String> {
        let total: u64 = self.held.iter().sum();
        if total == 0 {
            return None;
        }
        let kinds: Vec<String> = LIMITED
            .iter()
            .zip(self.held)
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{n} {k}"))
            .collect();
        self.held = [0; LIMITED.len()];
        Some(format!(
            "plant: {total} more notices from t = {} s to {} s not printed (at most {CONTROLLER_NOTICES_PER_SECOND} a second): {}; the log has every tick",
            self.second,
            self.second + 1,
            kinds.join(", ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quad_engine::plant::core::Refusal;

    #[test]
    fn controller_notices_are_limited_per_simulated_second_and_summarised() {
        let mut b = NoticeBudget::default();
        let change = |tick| Notice::SourceChanged {
            tick,
            from: Some(1),
            to: 2,
        };
        let mut printed = 0;
        for tick in 0..1000 {
            let (summary, print) = b.admit(&change(tick));
            assert!(summary.is_none());
            printed += usize::from(print);
        }
        assert_eq!(printed, CONTROLLER_NOTICES_PER_SECOND as usize);
        // The watchdog is always printed, and does not end the second.
        let fired = Notice::Failsafe {
            tick: 1500,
            command_tick: Some(3),
            action: FailsafeAction::Hover,
        };
        assert_eq!(b.admit(&fired), (None, true));
        let (summary, print) = b.admit(&Notice::RejectedCommand {
            tick: 1001,
            controller: 3,
            why: CommandRefusal::NonFinite,
        });
        let summary = summary.unwrap();
        assert!(print);
        assert!(
            summary.contains("980 more notices")
                && summary.contains("980 changes of the applied controller")
                && summary.contains("from t = 0 s to 1 s"),
            "{summary}"
        );
        assert_eq!(b.summary(), None, "nothing held in the second second");
    }

    #[test]
    fn every_notice_has_its_line() {
        let lines = [
            Notice::Fault {
                tick: 1500,
                rotor: 1,
                delta: 0.5,
                source: 9,
                seq: 2,
            },
            Notice::Reference {
                tick: 1,
                r: [1.0, 0.0, 0.0, 0.0],
                source: 9,
                seq: 3,
            },
            Notice::Refused {
                source: 9,
                seq: 4,
                why: Refusal::TooManyPending,
            },
            Notice::RejectedCommand {
                tick: 2,
                controller: 5,
                why: CommandRefusal::NonFinite,
            },
            Notice::Failsafe {
                tick: 3,
                command_tick: None,
                action: FailsafeAction::Hover,
            },
            Notice::ControllerJoined {
                tick: 4,
                controller: 5,
                priority: 100,
            },
            Notice::ControllerLeft {
                tick: 5,
                controller: 5,
                dead: true,
            },
            Notice::PriorityTaken {
                tick: 6,
                controller: 7,
                priority: 100,
                holder: 5,
            },
            Notice::SourceChanged {
                tick: 7,
                from: None,
                to: 5,
            },
            Notice::Resumed {
                tick: 9,
                since: 3,
                controller: 5,
            },
            Notice::ControllerBehind {
                tick: 10,
                controller: 8,
            },
        ]
        .map(|n| notice_line(&n));
        assert_eq!(
            lines[0],
            "plant: fault took effect at tick 1500 (t = 1.500 s): rotor 2 delta 0.5 (injector 9 event 2)"
        );
        assert!(
            lines[4].contains("no command has come; failsafe hover applied"),
            "{}",
            lines[4]
        );
        assert!(
            lines[6].contains("controller 5 is dead (iceoryx2"),
            "{}",
            lines[6]
        );
        assert!(
            lines[8].ends_with("from tick 7 (t = 0.007 s), was none"),
            "{}",
            lines[8]
        );
        assert!(
            lines[9].ends_with("after 6 ticks of failsafe"),
            "{}",
            lines[9]
        );
        assert!(
            lines[10].contains("controller 8 answers only the tick just left, not tick 10"),
            "{}",
            lines[10]
        );
        assert!(
            lines
                .iter()
                .all(|l| l.starts_with("plant: ") && !l.contains('\n'))
        );
    }
}
