//! Rotor dynamics: each motor delivers its commanded squared voltage through a first-order lag
//! (time constant per rotor) and, optionally, a rate limit. The fault model stays the paper's:
//! `Gamma = Lambda Delta U` (eq. 21), with `U` the delivered squared voltages.
//!
//! Discretisation: the lag's exact step response over a tick, `d_k = d_{k-1} + (1 - e^(-dt/tau))
//! (u_k - d_{k-1})`, where `u_k` is the command applied over tick k (saturated, eq. 18); `d_k`
//! is held over the tick as the command was. A rotor without a time constant delivers its
//! command as it is (the paper's instantaneous rotor), to the bit.

use crate::{DT, Input};

/// The motors' settings. Zero everywhere is the paper's instantaneous rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorDynamics {
    /// The time constant of each rotor's lag from commanded to delivered squared voltage, s
    /// (0: none).
    pub tau: [f64; 4],
    /// The fastest the delivered squared voltage can change, V^2/s (0: no limit).
    pub rate_limit: f64,
}

impl RotorDynamics {
    /// Instantaneous rotors.
    pub const OFF: RotorDynamics = RotorDynamics {
        tau: [0.0; 4],
        rate_limit: 0.0,
    };

    /// True when every rotor delivers its command at once.
    pub fn is_off(&self) -> bool {
        *self == Self::OFF
    }
}

/// The motors between ticks: each lag's gain per tick and the squared voltage delivered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorState {
    /// `1 - e^(-dt/tau)` per rotor (1 without a lag).
    gain: [f64; 4],
    /// The largest change of the delivered squared voltage in one tick, V^2 (infinite: none).
    max_step: f64,
    /// The squared voltages delivered over the last tick, V^2.
    pub delivered: Input,
    off: bool,
    /// Whether a rate limit is set (`max_step` finite).
    limited: bool,
}

impl RotorState {
    /// The motors at `initial` (what the plant holds before the first command).
    pub fn new(rotor: &RotorDynamics, initial: Input) -> Self {
        Self {
            gain: rotor.tau.map(|tau| {
                if tau > 0.0 {
                    -(-DT / tau).exp_m1()
                } else {
                    1.0
                }
            }),
            max_step: if rotor.rate_limit > 0.0 {
                rotor.rate_limit * DT
            } else {
                f64::INFINITY
            },
            delivered: initial,
            off: rotor.is_off(),
            limited: rotor.rate_limit > 0.0,
        }
    }

    /// The squared voltages delivered over this tick for the (saturated) command `u`.
    #[inline]
    pub fn deliver(&mut self, u: &Input) -> Input {
        if self.off {
            self.delivered = *u;
            return *u;
        }
        let d = self.delivered;
        let next = |i: usize| {
            // A rotor without lag has the gain 1: `1 * (u - d)` is `u - d` to the bit.
            let step = self.gain[i] * (u[i] - d[i]);
            // Without a rate limit the bound is infinite and the clamp the identity (NaN
            // included): skipped, the same bits.
            d[i] + if self.limited {
                step.clamp(-self.max_step, self.max_step)
            } else {
                step
            }
        };
        // Built whole and returned from registers: the caller's read of the four does not wait
        // on four separate stores (a store-forwarding stall, about 3 % of an L1 tick with the
        // published effects in `perf`).
        let delivered = Input::new(next(0), next(1), next(2), next(3));
        self.delivered = delivered;
        delivered
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lag_reaches_63_percent_after_one_time_constant() {
        let dynamics = RotorDynamics {
            tau: [0.02, 0.05, 0.0, 0.02],
            rate_limit: 0.0,
        };
        let mut m = RotorState::new(&dynamics, Input::zeros());
        let u = Input::repeat(100.0);
        let mut d = Input::zeros();
        for _ in 0..20 {
            d = m.deliver(&u);
        }
        assert!((d[0] - 100.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{d}");
        assert!((d[1] - 100.0 * (1.0 - (-0.4f64).exp())).abs() < 1e-9, "{d}");
        assert_eq!(d[2], 100.0, "no lag on rotor 3");
    }

    #[test]
    fn the_rate_limit_bounds_each_tick_s_change() {
        let dynamics = RotorDynamics {
            tau: [0.0; 4],
            rate_limit: 5000.0,
        };
        let mut m = RotorState::new(&dynamics, Input::zeros());
        let d = m.deliver(&Input::repeat(100.0));
        assert_eq!(d, Input::repeat(5.0));
        let off = RotorState::new(&RotorDynamics::OFF, Input::zeros()).deliver(&Input::repeat(7.0));
        assert_eq!(off, Input::repeat(7.0));
    }
}
