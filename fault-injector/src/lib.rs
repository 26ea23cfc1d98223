//! `fault-injector` is the fault-injector process: it sends the engine's scenarios
//! ([`quad_engine::scenario`]: the paper's presets, scenario files, their event schedule) to
//! the plant over iceoryx2, and live faults and reference changes while a run goes on.
//! [`process`] is the process itself; the command line is in the binary.

pub mod process;
