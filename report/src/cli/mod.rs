//! The command line of `bench-report`, one module per subcommand: [`paper`] (`bench paper`),
//! [`compare`] (`bench compare`) and [`campaign`] (`bench campaign`).

pub mod campaign;
pub mod compare;
pub mod paper;
