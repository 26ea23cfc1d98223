//! Beyond the paper: the plant effects a flight engineer asks about first, each off unless set.
//! With all of them off the plant is the paper's, to the bit (the controllers see the exact
//! state, a rotor delivers its command within the tick, the air is still).
//!
//! - [`noise`]: white noise and a gyro bias walk on the state the controllers are given (the
//!   plant's own state and its log stay true);
//! - [`rotor`]: a first-order lag (per rotor) and a rate limit from commanded to delivered
//!   squared voltage, ahead of the fault model `Gamma = Lambda Delta U` (eq. 21);
//! - [`wind`]: a steady wind, Dryden turbulence and a 1-cosine gust, acting through a linear
//!   drag on the air-relative velocity.
//!
//! Every random draw is [`random::normal`] of (seed, tick, channel), so the in-process runner,
//! the three processes in lockstep and a campaign worker give the same bits. A draw is made only
//! where the model needs a new one: at a sensor's sample, and on the slow clock
//! ([`SLOW_TICKS`]) of the bias walk and the turbulence. [`options`] is the one table of the
//! settings, from which every interface takes its names and ranges.
//!
//! ```
//! use quad_engine::plant::effects::Effects;
//! let e = Effects::from_pairs(&["noise_position=0.01", "rotor-tau=0.02"]).unwrap();
//! assert_eq!(e.to_pairs(), ["noise_position=0.01", "rotor_tau=0.02"]);
//! assert_eq!(
//!     Effects::from_pairs(&["wind_from=400"]).unwrap_err().to_string(),
//!     "plant effect `wind_from`: must be in [0, 360) degrees, got 400"
//! );
//! assert!(Effects::OFF.is_off() && !e.is_off());
//! ```

pub mod noise;
pub mod options;
pub mod random;
pub mod replay;
pub mod rotor;
pub mod wind;

pub use noise::{NoiseState, SensorNoise};
pub use options::{EffectError, EffectOption};
pub use rotor::{RotorDynamics, RotorState};
pub use wind::{Air, Wind, WindState};

use crate::{Input, State};

/// The ticks between two steps of the slow clock (10 ms), on which the gyro bias walk and the
/// turbulence filters step: their time scales are far longer (Dryden's `L / V`: 0.8 s and more
/// at the published wind), so each is held over the 10 ms between its steps, and each step is
/// that of the exact discretisation over 10 ms.
pub const SLOW_TICKS: u64 = 10;

/// The slow clock's batch of its step at tick `k`: `now`, when the caller has drawn it for `k`
/// (the core draws it once for the bias walk and the turbulence), else drawn here (a step
/// caught up after a jump in the ticks).
#[inline]
fn slow_batch(
    seed: u64,
    k: u64,
    now: Option<(u64, &[f64; random::BATCH])>,
) -> [f64; random::BATCH] {
    match now {
        Some((tick, d)) if tick == k => *d,
        _ => random::batch(seed, k, random::Batch::Slow),
    }
}

/// The plant effects of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    /// Seed of every noise and turbulence draw.
    pub seed: u64,
    pub noise: SensorNoise,
    pub rotor: RotorDynamics,
    pub wind: Wind,
}

impl Default for Effects {
    fn default() -> Self {
        Self::OFF
    }
}

impl Effects {
    /// Every effect off: the paper's plant.
    pub const OFF: Effects = Effects {
        seed: 0,
        noise: SensorNoise::OFF,
        rotor: RotorDynamics::OFF,
        wind: Wind::OFF,
    };

    /// Every setting at its published value ([`EffectOption::published`]): noise, rotor lag and
    /// wind all on.
    pub fn published() -> Effects {
        let mut e = Effects::OFF;
        for o in EffectOption::ALL {
            let v = o.published().0;
            o.set(&mut e, v).expect("published values are in range");
        }
        e
    }

    /// True when the plant is the paper's.
    pub fn is_off(&self) -> bool {
        self.noise.is_off() && self.rotor.is_off() && self.wind.is_off()
    }

    /// The effects `pairs` (`name=value` each, in any order) set, the others off, checked
    /// together ([`Effects::check`]).
    pub fn from_pairs<S: AsRef<str>>(pairs: &[S]) -> Result<Effects, EffectError> {
        let mut e = Effects::OFF;
        for p in pairs {
            e.set_pair(p.as_ref())?;
        }
        e.check()?;
        Ok(e)
    }

    /// Sets one setting from `name=value` (the settings are checked together by
    /// [`Effects::check`] once all are set).
    pub fn set_pair(&mut self, pair: &str) -> Result<(), EffectError> {
        let (name, value) = pair.split_once('=').ok_or_else(|| EffectError {
            name: pair.into(),
            problem: "expected name=value".into(),
        })?;
        let option = EffectOption::from_name(name.trim()).ok_or_else(|| EffectError {
            name: name.trim().into(),
            problem: format!(
                "no such setting; the settings are {}",
                EffectOption::ALL.map(EffectOption::name).join(", ")
            ),
        })?;
        option.set_text(self, value)
    }

    /// The settings that differ from [`Effects::OFF`], in the table's order (`rotor_tau` for
    /// four equal time constants, else each rotor's).
    pub fn settings(&self) -> Vec<(EffectOption, f64)> {
        let off = Effects::OFF;
        let same_tau = self.rotor.tau.iter().all(|t| *t == self.rotor.tau[0]);
        EffectOption::ALL
            .into_iter()
            .filter(|o| match o {
                EffectOption::RotorTau => same_tau && self.rotor.tau[0] != 0.0,
                EffectOption::RotorTau1
                | EffectOption::RotorTau2
                | EffectOption::RotorTau3
                | EffectOption::RotorTau4 => !same_tau && o.get(self) != o.get(&off),
                _ => o.get(self).to_bits() != o.get(&off).to_bits(),
            })
            .map(|o| (o, o.get(self)))
            .collect()
    }

    /// [`Effects::settings`] as `name=value` (shortest round-trip numbers), which
    /// [`Effects::from_pairs`] reads back to the same bits.
    pub fn to_pairs(&self) -> Vec<String> {
        self.settings()
            .into_iter()
            .map(|(o, v)| format!("{}={v}", o.name()))
            .collect()
    }

    /// Checks the settings together: turbulence needs a mean wind to carry it past the hovering
    /// vehicle, a gust needs a length, and a wind needs a drag to act through.
    pub fn check(&self) -> Result<(), EffectError> {
        let w = &self.wind;
        let err = |o: EffectOption, problem: &str| {
            Err(EffectError {
                name: o.name().into(),
                problem: problem.into(),
            })
        };
        if w.turbulence > 0.0 && w.speed == 0.0 {
            return err(
                EffectOption::Turbulence,
                "needs a mean wind (wind_speed > 0), which carries the turbulence past the vehicle",
            );
        }
        if w.gust_speed > 0.0 && w.gust_length == 0.0 {
            return err(
                EffectOption::GustLength,
                "must be > 0 for a gust (gust_speed > 0)",
            );
        }
        if !w.is_off() && w.drag_xy == 0.0 && w.drag_z == 0.0 {
            return err(
                EffectOption::DragXy,
                "a wind acts through the drag: set drag_xy or drag_z (> 0)",
            );
        }
        Ok(())
    }
}

/// The effects between ticks, as the plant's core keeps them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffectsState {
    pub effects: Effects,
    pub noise: NoiseState,
    pub rotor: RotorState,
    pub wind: WindState,
    /// Which effects are on (read each tick).
    noise_on: bool,
    rotor_on: bool,
    wind_on: bool,
    /// Whether the bias walk or the turbulence steps on the slow clock.
    slow_on: bool,
}

impl EffectsState {
    /// The effects before tick 0, the rotors delivering `initial`.
    pub fn new(effects: &Effects, initial: Input) -> Self {
        Self {
            effects: *effects,
            noise: NoiseState::new(&effects.noise, effects.seed),
            rotor: RotorState::new(&effects.rotor, initial),
            wind: WindState::new(&effects.wind, effects.seed),
            noise_on: !effects.noise.is_off(),
            rotor_on: !effects.rotor.is_off(),
            wind_on: !effects.wind.is_off(),
            slow_on: effects.noise.rate_bias_walk > 0.0 || effects.wind.turbulence > 0.0,
        }
    }

    /// Moves the noise and the wind on to `tick` (on a step of the slow clock, one batch for the
    /// bias walk and the turbulence both).
    #[inline]
    pub fn begin(&mut self, tick: u64) {
        let slow = (self.slow_on && tick.is_multiple_of(SLOW_TICKS))
            .then(|| random::batch(self.effects.seed, tick, random::Batch::Slow));
        let now = slow.as_ref().map(|d| (tick, d));
        if self.noise_on {
            self.noise.begin(tick, now);
        }
        if self.wind_on {
            self.wind.begin(tick, now);
        }
    }

    /// Makes the noise's draws for `tick` ahead of [`EffectsState::begin`]: the core calls it
    /// before it integrates the tick before, so that the draws' latency overlaps the
    /// integration's (the same draws either way).
    #[inline]
    pub fn draw_ahead(&mut self, tick: u64) {
        if self.noise_on {
            self.noise.draw_ahead(tick);
        }
    }

    /// What the controllers are given for the true state `x` at the tick last begun.
    #[inline]
    pub fn measure(&self, x: &State) -> State {
        if self.noise_on {
            self.noise.measure(x)
        } else {
            *x
        }
    }

    /// The squared voltages the rotors deliver over this tick for the applied command `u`.
    #[inline]
    pub fn deliver(&mut self, u: &Input) -> Input {
        if self.rotor_on {
            self.rotor.deliver(u)
        } else {
            *u
        }
    }

    /// The air over the tick last begun, if a wind is set.
    #[inline]
    pub fn air(&self) -> Option<&Air> {
        self.wind_on.then_some(&self.wind.air)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_read_back_to_the_same_settings() {
        let mut e = Effects::published();
        e.rotor.tau[2] = 0.03;
        e.seed = 42;
        assert_eq!(Effects::from_pairs(&e.to_pairs()).unwrap(), e);
        assert!(Effects::OFF.to_pairs().is_empty());
        assert!(!Effects::published().is_off());
    }

    #[test]
    fn bad_settings_name_the_setting() {
        let mut e = Effects::OFF;
        let msg = |r: Result<(), EffectError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(e.set_pair("noise_rate=-1")),
            "plant effect `noise_rate`: must be a finite number >= 0, got -1"
        );
        assert!(
            msg(e.set_pair("noise_rat=1")).starts_with("plant effect `noise_rat`: no such setting")
        );
        assert_eq!(
            msg(Effects::from_pairs(&["turbulence=7"]).map(|_| ())),
            "plant effect `turbulence`: needs a mean wind (wind_speed > 0), which carries the turbulence past the vehicle"
        );
        assert_eq!(
            msg(e.set_pair("seed=1.5")),
            "plant effect `seed`: must be a whole number in [0, 2^53], got 1.5"
        );
        assert_eq!(
            msg(e.set_pair("noise_rate")),
            "plant effect `noise_rate`: expected name=value"
        );
    }

    #[test]
    fn the_shared_slow_batch_is_the_one_each_effect_would_draw() {
        let mut e = Effects::published();
        e.noise.rate_bias_walk = 0.01;
        let mut shared = EffectsState::new(&e, Input::zeros());
        let (mut noise, mut wind) = (
            NoiseState::new(&e.noise, e.seed),
            WindState::new(&e.wind, e.seed),
        );
        for k in 0..45 {
            shared.begin(k);
            noise.begin(k, None);
            wind.begin(k, None);
            assert_eq!((shared.noise, shared.wind), (noise, wind), "tick {k}");
        }
        assert_ne!(noise.bias, [0.0; 3]);
    }

    #[test]
    fn effects_are_set_before_the_first_tick_or_refused() {
        use crate::plant::core::PlantCore;
        use crate::plant::integrator::StepConfig;
        let mut core = PlantCore::new(crate::Vehicle::DRAGANFLY_X_PRO, StepConfig::default(), 10);
        core.set_effects(&Effects::published()).unwrap();
        assert_eq!(core.effects(), &Effects::published());
        core.begin_tick(|_| {});
        core.finish_tick(None, (0, 0, 0), |_| {});
        let e = core.set_effects(&Effects::OFF).unwrap_err().to_string();
        assert_eq!(
            e,
            "plant effect `effects`: must be set before the first tick, not at tick 1"
        );
        assert_eq!(core.effects(), &Effects::published(), "unchanged");
    }
}
