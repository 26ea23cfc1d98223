//! `integration-tests` owns the checks that cross crate boundaries: the plant model against the
//! controller's linearisation, and (with the co-simulation) the real binaries started as
//! separate processes. The library part holds the shared test support.
