//! The control algorithms of the paper and their design: the LQR inner loop (section 4.1), the
//! LQR+I baseline (section 4.3) and, built on them, the L1 adaptive controller (sections 3 and
//! 4.2).
//!
//! Design happens once, at start-up, in [`design`] (faer: Riccati, Lyapunov, transfer
//! matrices). The resulting laws ([`lqr::Lqr`], [`lqri::LqrI`], [`l1::L1`]) run at 1 kHz on
//! fixed-size nalgebra matrices and never allocate. [`bank::ControllerBank`] holds every
//! algorithm, runs the active one and keeps the others tracking the applied command, so a swap
//! is bumpless. [`core`] is the controller's per-tick logic on the wire's messages (shared by
//! the in-process runner and the controller process), [`swap`] the scheduled swaps.
//!
//! ```
//! use quad_engine::control::{Algorithm, ControllerBank, Design};
//! use quad_engine::{Reference, State, Vehicle};
//! let design = Design::new(&Vehicle::DRAGANFLY_X_PRO).unwrap();
//! let mut bank = ControllerBank::new(&design, Algorithm::Lqri);
//! let u = bank.command(&State::zeros(), &Reference::zeros());
//! assert!((u[0] - design.u_hover).abs() < 1e-9); // hover needs the hover voltage
//! ```

pub mod bank;
pub mod core;
pub mod design;
pub mod l1;
pub mod law;
pub mod lqr;
pub mod lqri;
pub mod swap;

pub use bank::ControllerBank;
pub use design::Design;
pub use law::{Algorithm, ControlLaw};
