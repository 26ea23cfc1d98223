//! The messages on the wire: `#[repr(C)]` plain data, sent zero-copy through iceoryx2 shared
//! memory by the processes (the `ipc` feature derives iceoryx2's `ZeroCopySend`), passed by
//! value by the in-process engine. Each type name carries a version (`quad::StateV1`), which iceoryx2 compares when a
//! service is opened: a binary built with a different layout fails at open with
//! `IncompatibleTypes` instead of misreading memory. Change a layout, bump the version.
//!
//! All timestamps are `CLOCK_MONOTONIC` nanoseconds (`quad_wire::ipc::monotonic_ns`), which is one
//! clock system-wide on Linux, so stamps taken in different processes can be subtracted.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// `StateV1::clock`: the plant waits for every command (deterministic).
pub const CLOCK_LOCKSTEP: u8 = 1;
/// `StateV1::clock`: the plant ticks on absolute 1 ms deadlines of the monotonic clock.
pub const CLOCK_REALTIME: u8 = 2;

/// `StateV1::flags`: this is the last state of the run (the plant stops after it).
pub const STATE_FINAL: u8 = 1;
/// `StateV1::flags`: the command applied over the previous tick was held (deadline miss).
pub const STATE_PREVIOUS_MISSED: u8 = 2;
/// `StateV1::flags`: the input applied over the previous tick was the plant's failsafe (its
/// command watchdog fired), not a controller's command.
pub const STATE_FAILSAFE: u8 = 4;

/// Schedules longer than this are refused (the fault service keeps them all as history).
pub const MAX_SCHEDULE_EVENTS: usize = 1000;

/// Most controllers on one domain: the command service's publishers, and the plant's arbiter
/// slots. One more is refused when it opens its command publisher.
pub const MAX_CONTROLLERS: usize = 8;

/// "No tick / no instance" in tick and id fields.
pub const NONE: u64 = u64::MAX;

/// Plant -> controller, once per tick: `x_k` at the start of tick k, and what the plant did
/// over tick k-1.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("quad::StateV1"))]
#[repr(C)]
pub struct StateV1 {
    /// Tick number k.
    pub tick: u64,
    /// Simulated time of the tick, ns (`k * 1 ms`).
    pub sim_time_ns: u64,
    /// Monotonic time at which the plant published this state, ns.
    pub publish_ns: u64,
    /// The plant instance (its process id) that publishes.
    pub plant_id: u64,
    /// State `x_k` (eq. 11): `U V W P Q R X Y Z phi theta psi`.
    pub x: [f64; 12],
    /// Squared voltages applied over tick k-1 (after saturation), V^2.
    pub u_applied: [f64; 4],
    /// Rotor faults in force over tick k (every event due at k already applied), eq. 20.
    pub delta: [f64; 4],
    /// The tick whose command was applied over tick k-1 (`k-1` unless it was held), or [`NONE`].
    pub applied_command_tick: u64,
    /// The controller instance whose command was applied over tick k-1, or [`NONE`].
    pub applied_controller_id: u64,
    /// Deadline misses so far (realtime clock).
    pub misses: u64,
    /// Fault and reference events applied so far.
    pub events_applied: u64,
    /// `(source, seq)` of the last event applied (see [`EventV1`]), [`NONE`] if none.
    pub last_event_source: u64,
    pub last_event_seq: u64,
    /// Sequence number of the reference in force (see [`ReferenceV1::seq`]).
    pub reference_seq: u64,
    /// Total ticks of the run (the plant stops after tick `duration_ticks - 1`).
    pub duration_ticks: u64,
    /// Algorithm code (`quad_wire::Algorithm::code`) of the command applied over tick k-1, 0 if none.
    pub applied_algorithm: u8,
    /// [`CLOCK_LOCKSTEP`] or [`CLOCK_REALTIME`].
    pub clock: u8,
    /// [`STATE_FINAL`], [`STATE_PREVIOUS_MISSED`], [`STATE_FAILSAFE`].
    pub flags: u8,
    pub _pad: [u8; 5],
}

/// Plant -> controller, whenever the reference `r` for `y = [X Y Z psi]` changes (history 1:
/// a late joiner gets the one in force). The plant applies reference events by tick number, as
/// it does faults, and names the reference in force in every [`StateV1::reference_seq`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("quad::ReferenceV1"))]
#[repr(C)]
pub struct ReferenceV1 {
    /// Increases by one at every change; 0 is the initial zero reference (hover at the origin).
    pub seq: u64,
    /// First tick at which it is in force.
    pub tick: u64,
    /// `r = [X Y Z psi]` (m, m, m, rad).
    pub r: [f64; 4],
    /// The plant instance that publishes.
    pub plant_id: u64,
}

/// `CommandV1::flags`: the algorithm changed at this tick.
pub const COMMAND_SWITCHED: u8 = 1;

/// Controller -> plant: the command that answers state `tick`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("quad::CommandV1"))]
#[repr(C)]
pub struct CommandV1 {
    /// The tick this command answers (the tick of the state it was computed from).
    pub tick: u64,
    /// Commanded squared voltages, already saturated to `[0, v_max^2]`, V^2.
    pub u: [f64; 4],
    /// Controller instance (its process id).
    pub controller_id: u64,
    /// Echo of `StateV1::publish_ns` of the state it answers.
    pub state_publish_ns: u64,
    /// Monotonic time at which the controller took the state, ns.
    pub receive_ns: u64,
    /// Monotonic time just before the command was sent, ns.
    pub publish_ns: u64,
    /// Time spent computing the command (all laws of the bank), ns.
    pub compute_ns: u64,
    /// Algorithm code of the active law.
    pub algorithm: u8,
    /// Priority of this controller instance (the plant applies the highest-priority live one).
    pub priority: u8,
    /// [`COMMAND_SWITCHED`].
    pub flags: u8,
    pub _pad: [u8; 5],
}

impl CommandV1 {
    /// The answer `u` to state `tick` from controller `controller_id` running `algorithm`
    /// (its code) at `priority`, with no time stamps and no flags: what a test or a tool
    /// builds before it stamps the fields it needs.
    pub fn unstamped(
        tick: u64,
        u: [f64; 4],
        controller_id: u64,
        algorithm: u8,
        priority: u8,
    ) -> Self {
        Self {
            tick,
            u,
            controller_id,
            state_publish_ns: 0,
            receive_ns: 0,
            publish_ns: 0,
            compute_ns: 0,
            algorithm,
            priority,
            flags: 0,
            _pad: [0; 5],
        }
    }
}

/// `EventV1::kind`: a rotor fault.
pub const EVENT_FAULT: u32 = 1;
/// `EventV1::kind`: a reference change.
pub const EVENT_REFERENCE: u32 = 2;
/// `EventV1::kind`: the end of the up-front schedule (every timed event was sent before it).
pub const EVENT_END_OF_SCHEDULE: u32 = 3;

/// `EventV1::tick` for "at the next tick boundary the plant reaches".
pub const ASAP: u64 = u64::MAX;

/// Fault injector -> plant: one timed fault or reference event, or the end of a schedule.
///
/// A scenario is sent up front, event by event, then an [`EVENT_END_OF_SCHEDULE`]; the service
/// keeps it as history so a plant that starts later still gets all of it, and a plant in
/// lockstep does not start before it has the end marker, so it knows every event due at every
/// tick before it computes that tick.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("quad::EventV1"))]
#[repr(C)]
pub struct EventV1 {
    /// [`EVENT_FAULT`], [`EVENT_REFERENCE`] or [`EVENT_END_OF_SCHEDULE`].
    pub kind: u32,
    /// Faulty rotor, 0-based (fault events).
    pub rotor: u32,
    /// Tick at which it takes effect, or [`ASAP`].
    pub tick: u64,
    /// Fraction of thrust and torque left on the rotor, in (0, 1] (fault events, eq. 20).
    pub delta: f64,
    /// New reference `[X Y Z psi]` (reference events).
    pub r: [f64; 4],
    /// The fault-injector instance that sent it (its process id).
    pub source: u64,
    /// 1, 2, ... per source.
    pub seq: u64,
    /// End of schedule: number of events before it.
    pub schedule_len: u64,
    /// End of schedule: run length in ticks.
    pub duration_ticks: u64,
}

/// `controller select` -> controller: switch the active algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("quad::SelectRequestV1")
)]
#[repr(C)]
pub struct SelectRequestV1 {
    /// Tick at whose boundary to switch, or [`ASAP`] (the next state the controller answers).
    pub at_tick: u64,
    /// Algorithm code.
    pub algorithm: u8,
    pub _pad: [u8; 7],
}

/// `SelectResponseV1::status`: switched (or was already active).
pub const SELECT_OK: u8 = 0;
/// `SelectResponseV1::status`: the controller does not host that algorithm.
pub const SELECT_UNKNOWN: u8 = 1;
/// `SelectResponseV1::status`: the requested tick had passed; switched at the next one.
pub const SELECT_LATE: u8 = 2;
/// `SelectResponseV1::status`: the run ended before the switch.
pub const SELECT_RUN_ENDED: u8 = 3;

/// Controller -> `controller select`, sent when the switch has happened.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("quad::SelectResponseV1")
)]
#[repr(C)]
pub struct SelectResponseV1 {
    /// Tick whose command came from the new algorithm first.
    pub effective_tick: u64,
    /// The last tick the controller had answered when the request arrived ([`NONE`] if none),
    /// so `effective_tick - requested_after_tick` is the switch latency in ticks.
    pub requested_after_tick: u64,
    /// Largest `|U_new - U_old|` over the rotors at the switch tick, where `U_old` is what the
    /// previous algorithm would have commanded at the same tick, V^2.
    pub jump: f64,
    /// Largest `|U_k - U_{k-1}|` over the rotors at the switch tick, V^2.
    pub step: f64,
    /// [`SELECT_OK`], [`SELECT_UNKNOWN`], [`SELECT_LATE`], [`SELECT_RUN_ENDED`].
    pub status: u8,
    /// Algorithm code active after the request.
    pub active: u8,
    /// Algorithm code active before it.
    pub previous: u8,
    pub _pad: [u8; 5],
}

/// A code in a message field that this binary does not know (`field` names it, e.g.
/// `StateV1::clock`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {field} code {code}")]
pub struct UnknownCode {
    pub field: &'static str,
    pub code: u64,
}

/// Defines an enum over existing wire code constants, with `TryFrom<repr>` (an [`UnknownCode`]
/// naming the field for any other value) and `From<enum> for repr`.
macro_rules! wire_code {
    (
        $(#[$doc:meta])*
        $name:ident: $repr:ident, $field:literal {
            $($(#[$vdoc:meta])* $variant:ident = $code:ident,)+
        }
    ) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr($repr)]
        pub enum $name {
            $($(#[$vdoc])* $variant = $code,)+
        }

        impl TryFrom<$repr> for $name {
            type Error = UnknownCode;
            fn try_from(code: $repr) -> Result<Self, UnknownCode> {
                match code {
                    $($code => Ok(Self::$variant),)+
                    _ => Err(UnknownCode {
                        field: $field,
                        code: code.into(),
                    }),
                }
            }
        }

        impl From<$name> for $repr {
            fn from(v: $name) -> $repr {
                v as $repr
            }
        }
    };
}

wire_code! {
    /// `StateV1::clock` as an enum: [`CLOCK_LOCKSTEP`] or [`CLOCK_REALTIME`].
    ClockMode: u8, "StateV1::clock" {
        /// The plant waits for every command (deterministic).
        Lockstep = CLOCK_LOCKSTEP,
        /// The plant ticks on absolute 1 ms deadlines of the monotonic clock.
        Realtime = CLOCK_REALTIME,
    }
}

wire_code! {
    /// `EventV1::kind` as an enum: [`EVENT_FAULT`], [`EVENT_REFERENCE`] or
    /// [`EVENT_END_OF_SCHEDULE`].
    EventKind: u32, "EventV1::kind" {
        /// A rotor fault.
        Fault = EVENT_FAULT,
        /// A reference change.
        Reference = EVENT_REFERENCE,
        /// The end of the up-front schedule.
        EndOfSchedule = EVENT_END_OF_SCHEDULE,
    }
}

wire_code! {
    /// `SelectResponseV1::status` as an enum: [`SELECT_OK`], [`SELECT_UNKNOWN`], [`SELECT_LATE`]
    /// or [`SELECT_RUN_ENDED`].
    SelectStatus: u8, "SelectResponseV1::status" {
        /// Switched (or was already active).
        Ok = SELECT_OK,
        /// The controller does not host that algorithm.
        Unknown = SELECT_UNKNOWN,
        /// The requested tick had passed; switched at the next one.
        Late = SELECT_LATE,
        /// The run ended before the switch.
        RunEnded = SELECT_RUN_ENDED,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_have_no_implicit_padding() {
        // Explicit padding only: sizes are the sums of the fields.
        assert_eq!(std::mem::size_of::<StateV1>(), 8 * 4 + 8 * 20 + 8 * 8 + 8);
        assert_eq!(std::mem::size_of::<ReferenceV1>(), 8 * 7);
        assert_eq!(std::mem::size_of::<CommandV1>(), 8 + 32 + 8 * 5 + 8);
        assert_eq!(std::mem::size_of::<EventV1>(), 8 + 8 + 8 + 32 + 8 * 4);
        assert_eq!(std::mem::size_of::<SelectRequestV1>(), 16);
        assert_eq!(std::mem::size_of::<SelectResponseV1>(), 40);
    }

    #[test]
    fn codes_round_trip_through_their_enums() {
        for m in [ClockMode::Lockstep, ClockMode::Realtime] {
            assert_eq!(ClockMode::try_from(u8::from(m)), Ok(m));
        }
        assert_eq!(u8::from(ClockMode::Lockstep), CLOCK_LOCKSTEP);
        assert_eq!(u8::from(ClockMode::Realtime), CLOCK_REALTIME);
        for k in [
            EventKind::Fault,
            EventKind::Reference,
            EventKind::EndOfSchedule,
        ] {
            assert_eq!(EventKind::try_from(u32::from(k)), Ok(k));
        }
        assert_eq!(
            [
                EventKind::Fault,
                EventKind::Reference,
                EventKind::EndOfSchedule
            ]
            .map(u32::from),
            [EVENT_FAULT, EVENT_REFERENCE, EVENT_END_OF_SCHEDULE]
        );
        let statuses = [
            SelectStatus::Ok,
            SelectStatus::Unknown,
            SelectStatus::Late,
            SelectStatus::RunEnded,
        ];
        for s in statuses {
            assert_eq!(SelectStatus::try_from(u8::from(s)), Ok(s));
        }
        assert_eq!(
            statuses.map(u8::from),
            [SELECT_OK, SELECT_UNKNOWN, SELECT_LATE, SELECT_RUN_ENDED]
        );
    }

    #[test]
    fn unknown_codes_name_their_field() {
        // Every code but the known ones is refused.
        let known_clocks = (0..=u8::MAX)
            .filter(|&c| ClockMode::try_from(c).is_ok())
            .count();
        assert_eq!(known_clocks, 2);
        let known_statuses = (0..=u8::MAX)
            .filter(|&c| SelectStatus::try_from(c).is_ok())
            .count();
        assert_eq!(known_statuses, 4);
        let e = ClockMode::try_from(7).unwrap_err();
        assert_eq!(
            e,
            UnknownCode {
                field: "StateV1::clock",
                code: 7
            }
        );
        assert_eq!(e.to_string(), "unknown StateV1::clock code 7");
        assert_eq!(ClockMode::try_from(0).unwrap_err().code, 0);
        assert_eq!(
            EventKind::try_from(0).unwrap_err().to_string(),
            "unknown EventV1::kind code 0"
        );
        assert_eq!(
            EventKind::try_from(u32::MAX).unwrap_err().code,
            u64::from(u32::MAX)
        );
        assert_eq!(
            SelectStatus::try_from(4).unwrap_err().to_string(),
            "unknown SelectResponseV1::status code 4"
        );
        #[cfg(feature = "ipc")]
        {
            let as_ipc: crate::ipc::IpcError = e.into();
            assert_eq!(as_ipc.to_string(), "unknown StateV1::clock code 7");
        }
    }

    #[cfg(feature = "ipc")]
    #[test]
    fn type_names_carry_a_version() {
        // SAFETY: the contract of `type_name` is that every type sharing a name has the same
        // layout, which the versioned names of this module keep; the names are only compared
        // here, never used to reinterpret memory.
        let names = unsafe {
            [
                <StateV1 as ZeroCopySend>::type_name(),
                <ReferenceV1 as ZeroCopySend>::type_name(),
                <CommandV1 as ZeroCopySend>::type_name(),
                <EventV1 as ZeroCopySend>::type_name(),
                <SelectRequestV1 as ZeroCopySend>::type_name(),
                <SelectResponseV1 as ZeroCopySend>::type_name(),
            ]
        };
        for n in names {
            assert!(n.starts_with("quad::") && n.ends_with("V1"), "{n}");
        }
    }
}
