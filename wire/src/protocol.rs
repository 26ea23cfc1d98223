//! The protocol's facts as data, for the documents, for clients in other languages and for
//! their tests: the byte layout of every message ([`layouts`]) and every constant of the wire
//! ([`constants`]). `docs/protocol.md` is checked against them, and `wire/protocol.json` (the
//! file the Python example reads) is generated from them with the services' settings
//! (`ipc::protocol_json`).

use crate::messages::*;

/// One field of a message as the code lays it out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldLayout {
    pub name: &'static str,
    /// The type as Rust writes it (`u64`, `[f64; 12]`).
    pub ty: &'static str,
    pub offset: usize,
    pub size: usize,
}

/// One `#[repr(C)]` message as the code lays it out, its fields in declaration order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MessageLayout {
    /// The struct's name (`StateV1`); its iceoryx2 type name is `quad::` and this.
    pub name: &'static str,
    pub size: usize,
    pub align: usize,
    pub fields: Vec<FieldLayout>,
}

fn field_size<T, F>(_: fn(&T) -> &F) -> usize {
    std::mem::size_of::<F>()
}

fn field_type<T, F>(_: fn(&T) -> &F) -> &'static str {
    std::any::type_name::<F>()
}

/// The layout of message `$t` whose fields are, in this order, `$f...`. The list must name
/// every field: the destructuring below does not compile if the struct has one more.
macro_rules! layout {
    ($t:ident { $($f:ident),+ $(,)? }) => {{
        fn every_field_is_listed(m: &$t) {
            let $t { $($f: _),+ } = m;
        }
        let _ = every_field_is_listed;
        MessageLayout {
            name: stringify!($t),
            size: std::mem::size_of::<$t>(),
            align: std::mem::align_of::<$t>(),
            fields: vec![$(FieldLayout {
                name: stringify!($f),
                ty: field_type(|m: &$t| &m.$f),
                offset: std::mem::offset_of!($t, $f),
                size: field_size(|m: &$t| &m.$f),
            }),+],
        }
    }};
}

/// The six messages, each with its fields in declaration order.
pub fn layouts() -> Vec<MessageLayout> {
    vec![
        layout!(StateV1 {
            tick,
            sim_time_ns,
            publish_ns,
            plant_id,
            x,
            u_applied,
            delta,
            applied_command_tick,
            applied_controller_id,
            misses,
            events_applied,
            last_event_source,
            last_event_seq,
            reference_seq,
            duration_ticks,
            applied_algorithm,
            clock,
            flags,
            _pad,
        }),
        layout!(ReferenceV1 {
            seq,
            tick,
            r,
            plant_id,
        }),
        layout!(CommandV1 {
            tick,
            u,
            controller_id,
            state_publish_ns,
            receive_ns,
            publish_ns,
            compute_ns,
            algorithm,
            priority,
            flags,
            _pad,
        }),
        layout!(EventV1 {
            kind,
            rotor,
            tick,
            delta,
            r,
            source,
            seq,
            schedule_len,
            duration_ticks,
        }),
        layout!(SelectRequestV1 {
            at_tick,
            algorithm,
            _pad,
        }),
        layout!(SelectResponseV1 {
            effective_tick,
            requested_after_tick,
            jump,
            step,
            status,
            active,
            previous,
            _pad,
        }),
    ]
}

/// One constant of the wire: its name, value and type as Rust writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Constant {
    pub name: &'static str,
    pub value: u64,
    pub ty: &'static str,
}

/// Name, value and type of each constant.
macro_rules! constants {
    ($($c:ident),+ $(,)?) => {
        vec![$(Constant {
            name: stringify!($c),
            value: $c as u64,
            ty: std::any::type_name_of_val(&$c),
        }),+]
    };
}

/// Every `pub const` of [`crate::messages`], in the order of `docs/protocol.md`'s table
/// (a test checks that none is left out).
pub fn constants() -> Vec<Constant> {
    constants![
        CLOCK_LOCKSTEP,
        CLOCK_REALTIME,
        STATE_FINAL,
        STATE_PREVIOUS_MISSED,
        STATE_FAILSAFE,
        NONE,
        COMMAND_SWITCHED,
        EVENT_FAULT,
        EVENT_REFERENCE,
        EVENT_END_OF_SCHEDULE,
        ASAP,
        SELECT_OK,
        SELECT_UNKNOWN,
        SELECT_LATE,
        SELECT_RUN_ENDED,
        MAX_SCHEDULE_EVENTS,
        MAX_CONTROLLERS,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_public_constant_of_the_messages_is_listed() {
        let source = include_str!("messages.rs");
        let listed: Vec<&str> = constants().iter().map(|c| c.name).collect();
        let declared: Vec<&str> = source
            .lines()
            .filter_map(|l| l.strip_prefix("pub const "))
            .filter_map(|l| l.split(':').next())
            .collect();
        let mut sorted = listed.clone();
        sorted.sort_unstable();
        let mut declared_sorted = declared.clone();
        declared_sorted.sort_unstable();
        assert_eq!(
            sorted, declared_sorted,
            "protocol::constants against messages.rs"
        );
    }

    #[test]
    fn the_fields_tile_every_message() {
        for l in layouts() {
            let mut end = 0;
            for f in &l.fields {
                assert_eq!(f.offset, end, "{}.{}: implicit padding", l.name, f.name);
                end = f.offset + f.size;
            }
            assert_eq!(end, l.size, "{}: implicit trailing padding", l.name);
            assert_eq!(l.align, 8, "{}", l.name);
        }
    }
}
