//! Fixed-step integration: classical fourth-order Runge-Kutta with the input held over the step
//! (zero-order hold, as a digital controller applies it).

use crate::actuator::wrench;
use crate::model::derivative;
use quad_wire::{DT, Input, State, Vehicle};

/// How one tick is integrated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepConfig {
    /// Tick length (s). The co-simulation runs at 1 ms.
    pub dt: f64,
    /// RK4 substeps per tick (>= 1). The input and fault are held across all of them.
    pub substeps: u32,
}

impl Default for StepConfig {
    fn default() -> Self {
        Self {
            dt: DT,
            substeps: 1,
        }
    }
}

/// Advances the state by one tick of `cfg.dt` with commanded squared voltages `u` and rotor
/// faults `delta`, both held over the tick.
///
/// Pure: the same arguments always give the same bits, which the determinism tests rely on.
pub fn step(v: &Vehicle, x: &State, u: &Input, delta: &[f64; 4], cfg: &StepConfig) -> State {
    let gamma = wrench(v, u, delta);
    let n = cfg.substeps.max(1);
    let h = cfg.dt / f64::from(n);
    let mut x = *x;
    for _ in 0..n {
        let k1 = derivative(v, &x, &gamma);
        let k2 = derivative(v, &(x + k1 * (h / 2.0)), &gamma);
        let k3 = derivative(v, &(x + k2 * (h / 2.0)), &gamma);
        let k4 = derivative(v, &(x + k3 * h), &gamma);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}
