//! Sensor noise on the state the controllers are given (never on the plant's own state): white
//! noise per channel, with a standard deviation per kind of quantity, sampled at its sensor's
//! rate and held between samples, and a random walk on the rate gyros' bias.
//!
//! - The IMU ([`SensorNoise::imu_rate`]) samples the Euler angles and the body rates; the GNSS
//!   receiver ([`SensorNoise::gnss_rate`]) the position and the body velocity. Each sample draws
//!   a new white noise for its channels, which the controllers are given until the next sample;
//!   the true state under it is the current one (the error of an estimator that moves with each
//!   fix, not a stale state). At 1000 Hz a sensor's noise is white at the loop's rate.
//! - The bias walks on the effects' slow clock ([`super::SLOW_TICKS`]): a step of standard
//!   deviation `rate_bias_walk * sqrt(10 dt)` every 10 ticks, the walk's variance at each step
//!   exactly that of a walk stepped every tick.
//!
//! Every draw is a [`super::random::batch`] keyed by the effects' seed and the sample's tick, so
//! the measurement of tick k is a pure function of the seed, k and the true state `x_k`:
//! [`super::replay`] regenerates it from a log.

use super::random::{BATCH, Batch, batch};
use super::{SLOW_TICKS, slow_batch};
use crate::state::ix;
use crate::{DT, State, TICKS_PER_SECOND};

/// The noise's settings. Zero standard deviations and bias walk are no noise (the paper's exact
/// state feedback), whatever the rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// Standard deviation of each position sample (X, Y, Z), m.
    pub position: f64,
    /// Of each body velocity sample (U, V, W), m/s.
    pub velocity: f64,
    /// Of each Euler angle sample (phi, theta, psi), rad.
    pub attitude: f64,
    /// Of each body rate sample (P, Q, R), rad/s.
    pub rate: f64,
    /// The rate gyros' bias random walk, rad/s per sqrt(s).
    pub rate_bias_walk: f64,
    /// The IMU's sample rate (attitude and body rates), Hz; its period is rounded to whole ticks.
    pub imu_rate: f64,
    /// The GNSS receiver's fix rate (position and body velocity), Hz; rounded as `imu_rate`.
    pub gnss_rate: f64,
}

impl SensorNoise {
    /// No noise (each sensor sampling every tick, should a noise be set).
    pub const OFF: SensorNoise = SensorNoise {
        position: 0.0,
        velocity: 0.0,
        attitude: 0.0,
        rate: 0.0,
        rate_bias_walk: 0.0,
        imu_rate: TICKS_PER_SECOND as f64,
        gnss_rate: TICKS_PER_SECOND as f64,
    };

    /// True when the controllers see the exact state.
    pub fn is_off(&self) -> bool {
        [
            self.position,
            self.velocity,
            self.attitude,
            self.rate,
            self.rate_bias_walk,
        ] == [0.0; 5]
    }
}

/// The ticks between a sensor's samples at `rate` Hz: `1000 / rate` to the nearest whole tick,
/// at least one.
pub fn sample_period(rate: f64) -> u64 {
    ((TICKS_PER_SECOND as f64 / rate).round() as u64).max(1)
}

/// One sensor between its samples: its standard deviations (the batch's first three draws
/// and its last three) and its period.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sensor {
    batch: Batch,
    sigma: [f64; 2],
    period: u64,
    /// Whether any of its channels has noise (else it never draws).
    on: bool,
    sampled: Option<u64>,
    /// The draws of the sample at `ahead.0`, made a tick early ([`Sensor::draw_ahead`]).
    ahead: (u64, [f64; BATCH]),
}

impl Sensor {
    fn new(batch: Batch, sigma: [f64; 2], rate: f64) -> Self {
        Self {
            batch,
            sigma,
            period: sample_period(rate),
            on: sigma != [0.0; 2],
            sampled: None,
            ahead: (u64::MAX, [0.0; BATCH]),
        }
    }

    /// Draws the sample at `tick` now, if `tick` is the sample after the last one: the draws
    /// depend on nothing but the seed and the tick, so the plant's core makes them before it
    /// integrates the tick before, where their latency overlaps the integration's.
    #[inline(always)]
    fn draw_ahead(&mut self, seed: u64, tick: u64) {
        let next = self.sampled.map_or(0, |s| s + self.period);
        if self.on && tick == next {
            self.ahead = (tick, batch(seed, tick, self.batch));
        }
    }

    /// Moves the sensor to `tick`: at a new sample, the new noise of its six channels; a kind
    /// without noise has -0, which leaves every `x` its own bits (`x + -0 = x`, -0 included).
    #[inline(always)]
    fn begin(&mut self, seed: u64, tick: u64) -> Option<[f64; BATCH]> {
        if !self.on {
            return None;
        }
        // The tick of the sample `tick` is in (a division only off the held ticks).
        let at = match self.sampled {
            Some(s) if s <= tick && tick - s < self.period => return None,
            _ if self.period == 1 => tick,
            _ => tick - tick % self.period,
        };
        self.sampled = Some(at);
        let d = if self.ahead.0 == at {
            self.ahead.1
        } else {
            batch(seed, at, self.batch)
        };
        let scale = |sigma: f64, d: f64| if sigma != 0.0 { sigma * d } else { -0.0 };
        let [a, b] = self.sigma;
        Some([
            scale(a, d[0]),
            scale(a, d[1]),
            scale(a, d[2]),
            scale(b, d[3]),
            scale(b, d[4]),
            scale(b, d[5]),
        ])
    }
}

/// The noise between ticks: the noise held from each sensor's last sample and the gyro bias
/// reached so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseState {
    seed: u64,
    /// Attitude (phi, theta, psi) and body rates (P, Q, R): the batch's order.
    imu: Sensor,
    /// Position (X, Y, Z) and body velocity (U, V, W).
    gnss: Sensor,
    /// Each element's white noise since its sensor's last sample, in the state's order (-0
    /// where there is none).
    offset: State,
    bias_step: f64,
    /// The rate biases at the tick last begun (P, Q, R), rad/s.
    pub bias: [f64; 3],
    /// The slow tick the bias has reached.
    bias_tick: u64,
}

impl NoiseState {
    /// The noise before tick 0 (zero bias).
    pub fn new(noise: &SensorNoise, seed: u64) -> Self {
        Self {
            seed,
            imu: Sensor::new(Batch::Imu, [noise.attitude, noise.rate], noise.imu_rate),
            gnss: Sensor::new(
                Batch::Gnss,
                [noise.position, noise.velocity],
                noise.gnss_rate,
            ),
            offset: State::repeat(-0.0),
            bias_step: noise.rate_bias_walk * (SLOW_TICKS as f64 * DT).sqrt(),
            bias: [0.0; 3],
            bias_tick: 0,
        }
    }

    /// Moves the noise on to `tick`: a sensor whose sample falls due draws again, and the bias
    /// takes every step of the slow clock up to `tick` (the bias at tick 0 is zero). `slow`: as
    /// for [`super::WindState::begin`].
    #[inline]
    pub fn begin(&mut self, tick: u64, slow: Option<(u64, &[f64; BATCH])>) {
        let o = &mut self.offset;
        if let Some(n) = self.imu.begin(self.seed, tick) {
            o.fixed_rows_mut::<3>(ix::PHI).copy_from_slice(&n[..3]);
            o.fixed_rows_mut::<3>(ix::P).copy_from_slice(&n[3..]);
        }
        if let Some(n) = self.gnss.begin(self.seed, tick) {
            o.fixed_rows_mut::<3>(ix::X).copy_from_slice(&n[..3]);
            o.fixed_rows_mut::<3>(ix::U).copy_from_slice(&n[3..]);
        }
        if self.bias_step != 0.0 {
            while self.bias_tick + SLOW_TICKS <= tick {
                self.bias_tick += SLOW_TICKS;
                let d = slow_batch(self.seed, self.bias_tick, slow);
                // The bias walk takes the batch's first three draws (P, Q, R).
                for (b, n) in self.bias.iter_mut().zip(d) {
                    *b += self.bias_step * n;
                }
            }
        }
    }

    /// Makes the sensors' draws for `tick` ahead of its [`NoiseState::begin`] (the same draws).
    #[inline]
    pub fn draw_ahead(&mut self, tick: u64) {
        self.imu.draw_ahead(self.seed, tick);
        self.gnss.draw_ahead(self.seed, tick);
    }

    /// What the controllers are given at the tick last begun: `x` plus each channel's white
    /// noise, and the bias on the rates. A channel without noise is `x`'s own bits.
    #[inline]
    pub fn measure(&self, x: &State) -> State {
        let mut y = x + self.offset;
        if self.bias_step != 0.0 {
            for (j, b) in self.bias.iter().enumerate() {
                y[ix::P + j] += b;
            }
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_its_standard_deviation_per_channel_and_leaves_quiet_channels_exact() {
        let noise = SensorNoise {
            position: 0.01,
            attitude: 0.002,
            ..SensorNoise::OFF
        };
        let x = State::from_fn(|i, _| -(i as f64));
        let mut state = NoiseState::new(&noise, 11);
        let n = 20_000;
        let mut sq = [0.0; 12];
        for k in 0..n {
            state.begin(k, None);
            let y = state.measure(&x);
            for i in 0..12 {
                sq[i] += (y[i] - x[i]).powi(2);
            }
            assert_eq!(y[ix::U].to_bits(), x[ix::U].to_bits());
            assert_eq!(y[ix::P].to_bits(), x[ix::P].to_bits());
        }
        let std = |i: usize| (sq[i] / n as f64).sqrt();
        for i in [ix::X, ix::Y, ix::Z] {
            assert!(
                (std(i) / 0.01 - 1.0).abs() < 0.03,
                "position {i}: {}",
                std(i)
            );
        }
        assert!((std(ix::THETA) / 0.002 - 1.0).abs() < 0.03);
    }

    #[test]
    fn each_sensor_s_noise_is_drawn_at_its_samples_and_held_between() {
        let noise = SensorNoise {
            position: 0.01,
            velocity: 0.05,
            attitude: 0.002,
            rate: 0.001,
            imu_rate: 250.0,
            gnss_rate: 10.0,
            ..SensorNoise::OFF
        };
        assert_eq!(
            [1000.0, 300.0, 250.0, 10.0, 0.5].map(sample_period),
            [1, 3, 4, 100, 2000]
        );
        let x = State::zeros();
        let mut s = NoiseState::new(&noise, 4);
        let given: Vec<State> = (0..300)
            .map(|k| {
                s.begin(k, None);
                s.measure(&x)
            })
            .collect();
        for k in 1..300 {
            let (now, before) = (&given[k], &given[k - 1]);
            assert_eq!(
                now[ix::THETA] != before[ix::THETA],
                k % 4 == 0,
                "IMU at {k}"
            );
            assert_eq!(now[ix::Q] != before[ix::Q], k % 4 == 0, "IMU at {k}");
            assert_eq!(now[ix::Y] != before[ix::Y], k % 100 == 0, "GNSS at {k}");
            assert_eq!(now[ix::W] != before[ix::W], k % 100 == 0, "GNSS at {k}");
        }
        // A sample regenerates alone: a state that starts mid-hold holds the same noise.
        let mut late = NoiseState::new(&noise, 4);
        late.begin(250, None);
        assert_eq!(late.measure(&x), given[250]);
    }

    #[test]
    fn the_bias_walks_as_sqrt_of_time() {
        let noise = SensorNoise {
            rate_bias_walk: 0.01,
            ..SensorNoise::OFF
        };
        // Over many independent seeds the bias after 1 s has the standard deviation 0.01 rad/s.
        let mut sq = 0.0;
        let seeds = 400;
        for seed in 0..seeds {
            let mut s = NoiseState::new(&noise, seed);
            s.begin(1000, None);
            sq += s.bias.iter().map(|b| b * b).sum::<f64>();
        }
        let std = (sq / (3 * seeds) as f64).sqrt();
        assert!((std / 0.01 - 1.0).abs() < 0.1, "bias after 1 s: {std}");
        // Stepping one tick at a time reaches the same bias as one jump.
        let (mut a, mut b) = (NoiseState::new(&noise, 3), NoiseState::new(&noise, 3));
        for k in 0..=250 {
            a.begin(k, None);
        }
        b.begin(250, None);
        assert_eq!(a, b);
    }
}
