//! `integration-tests` owns the checks that cross crate boundaries: the plant model against the
//! controller's linearisation, and (with the co-simulation) the real binaries started as
//! separate processes. The library holds only [`Rng`], the tests' random-case generator: the process harness lives in
//! `bench::cosim`, the counting allocator in `quad_wire::alloc_counter`.
//!
//! `tests/cosim.rs` runs the `plant`, `controller` and `fault-injector` executables found next to
//! the test executable. `cargo test --workspace` builds them first; `cargo test -p
//! integration-tests` alone does not rebuild them, so run `cargo build` before it.

/// A small deterministic generator for the tests' random cases (xorshift64*): a fixed seed
/// replays a failing case.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
