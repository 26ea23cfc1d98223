//! `integration-tests` owns the checks that cross crate boundaries: the plant model against the
//! controller's linearisation, and (with the co-simulation) the real binaries started as
//! separate processes. The library itself is empty: the process harness lives in
//! `bench::cosim`, the counting allocator in `quad_wire::alloc_counter`.
//!
//! `tests/cosim.rs` runs the `plant`, `controller` and `fault-injector` executables found next to
//! the test executable. `cargo test --workspace` builds them first; `cargo test -p
//! integration-tests` alone does not rebuild them, so run `cargo build` before it.
