//! `quad-engine` is the whole co-simulation without I/O: the vehicle and its state, the plant's
//! tick, the control laws and their design, the scenarios, and the in-process runner with the
//! metrics and the threshold search built on it. The `plant`, `controller` and
//! `fault-injector` processes are thin shells around it (arguments, transport, logging), the
//! campaign crate and the Python package call it directly, so every result of any of them is
//! the engine's. Nothing in its dependency tree parses a command line, opens a service, draws a
//! figure or writes a columnar file.
//!
//! The modules follow the loop, `plant -> state -> controller -> command -> plant`, with the
//! faults beside it:
//! - [`vehicle`], [`state`], [`rotor`]: the Draganfly X-pro of the paper (eqs. 14-17, 19), the
//!   12-element state (eq. 11) and the rotors' checks (eq. 20);
//! - [`plant`]: the actuator and fault model `Gamma = Lambda Delta U` (eqs. 18-21), the
//!   Newton-Euler model (section 2), the RK4 step, the plant's per-tick core and the arbiter
//!   among warm-standby controllers;
//! - [`control`]: the design (faer, once at start-up), the LQR, LQR+I and L1 laws at 1 kHz
//!   (nalgebra, no allocation), the bank that keeps the standby laws tracking, the controller's
//!   per-tick core and the schedule of swaps;
//! - [`scenario`]: scenarios, the paper's presets, scenario files and the event schedule;
//! - [`sim`]: the in-process runner (plant core and controller core joined in one thread), the
//!   verdict and peak deviations, the fault-threshold bisection;
//! - [`record`] and [`stats`]: one logged tick and its columns, percentiles.
//!
//! The messages between the two cores are the wire's ([`messages`], from `quad-wire`), passed
//! by value here and through iceoryx2 by the processes.
//!
//! ```
//! use quad_engine::control::{Algorithm, Design};
//! use quad_engine::scenario::Scenario;
//! use quad_engine::sim::runner::{RunConfig, run};
//! let design = Design::new(&quad_engine::Vehicle::DRAGANFLY_X_PRO).unwrap();
//! let scenario = Scenario::hover_fault(1, 0.6, 1.0, 5.0).unwrap();
//! let records = run(&design, &scenario, &RunConfig::new(Algorithm::Lqri)).unwrap();
//! assert_eq!(records.len(), 5000);
//! ```

pub mod control;
pub mod plant;
pub mod record;
pub mod rotor;
pub mod scenario;
pub mod sim;
pub mod state;
pub mod stats;
pub mod vehicle;

pub use quad_wire::{Algorithm, DT, TICK_PERIOD_NS, TICKS_PER_SECOND, Tick, TickError, messages};
pub use record::TickRecord;
pub use rotor::{InputError, ROTORS, check_delta, check_rotor};
pub use state::{INPUT_NAMES, Input, OUTPUT_NAMES, Output, Reference, STATE_NAMES, State};
pub use vehicle::Vehicle;
