//! The bench's integration tests, one binary (one link) with a module per concern: the timing
//! tools' baselines, the command lines, the timing of real sessions, `bench step`.
//! The counting allocator is the binary's global allocator (it counts per thread).

#[global_allocator]
static ALLOCATOR: counting_alloc::CountingAllocator = counting_alloc::CountingAllocator;

mod baseline;
mod cli;
mod session_timing;
mod step;
