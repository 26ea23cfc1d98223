//! No build step: the build-dependencies only unify features (Cargo.toml).
fn main() {}
