//! Wind: a steady wind, Dryden turbulence and a 1-cosine gust, acting on the vehicle through a
//! linear drag on its velocity relative to the air (the paper's model has no aerodynamic drag).
//!
//! - The steady wind blows horizontally at `speed` from `from_deg` (degrees clockwise from
//!   north, the meteorological convention).
//! - Turbulence: the low-altitude Dryden model of MIL-F-8785C (MIL-HDBK-1797): with `h` the
//!   altitude in feet and `W20` the wind speed at 20 ft, length scales `L_w = h`,
//!   `L_u = L_v = h / (0.177 + 0.000823 h)^1.2` and intensities `sigma_w = 0.1 W20`,
//!   `sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`, along the mean wind, across it
//!   and vertically. It is frozen turbulence carried past the hovering vehicle by the mean wind
//!   (Taylor's hypothesis), so its time scales are `L / speed`. Each component is the exact
//!   discretisation of a first-order shaping filter on the slow clock ([`SLOW_TICKS`], 10 ms),
//!   `g_j = a g_{j-1} + sigma sqrt(1 - a^2) n_j` with `a = e^(-speed 10 dt / L)`, held between
//!   its steps: Dryden's longitudinal spectrum exactly, and a first-order approximation of its
//!   lateral and vertical ones (whose filters are of second order). The filters start from
//!   their stationary distribution, `g_0 = sigma n_0`.
//! - Gust: along the mean wind (with none, as a wind from the north would blow), `v = (A / 2) (1 - cos(2 pi (t - t0) /
//!   T))` for `t0 <= t < t0 + T`, the discrete 1-cosine gust of the same standards.
//! - Drag: the body-frame acceleration `-D (v_b - S_b w)` with `D = diag(d_xy, d_xy, d_z)`
//!   (mass-normalised, 1/s), `v_b` the body velocity and `w` the wind in NED, turned into the
//!   body frame by the transpose of eq. 8's rotation. Drag acts only while a wind is set: with
//!   none the plant is the paper's, to the bit.
//!
//! The wind is held over each tick, as the command is.

use super::random::BATCH;
use super::{SLOW_TICKS, slow_batch};
use crate::{DT, Tick};

/// The wind's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wind {
    /// Mean horizontal wind speed, m/s.
    pub speed: f64,
    /// Where the mean wind blows from, degrees clockwise from north.
    pub from_deg: f64,
    /// Dryden's `W20`, the wind speed at 20 ft that sets the turbulence's intensity, m/s (0: no
    /// turbulence).
    pub turbulence: f64,
    /// The altitude that sets Dryden's length scales, m (at most 1000 ft, the low-altitude
    /// model's range).
    pub altitude: f64,
    /// Mass-normalised linear drag in the body x-y plane, 1/s.
    pub drag_xy: f64,
    /// Mass-normalised linear drag along body z, 1/s.
    pub drag_z: f64,
    /// Peak speed of the 1-cosine gust, m/s (0: no gust).
    pub gust_speed: f64,
    /// When the gust starts, s.
    pub gust_start: f64,
    /// How long the gust lasts, s.
    pub gust_length: f64,
}

/// Where the turbulence's draws (along, across, vertical) start in the slow clock's batch (the
/// bias walk takes the first three).
const TURBULENCE_CHANNEL: usize = 3;
/// A foot, in metres (Dryden's formulas take the altitude in feet).
const FOOT: f64 = 0.3048;

impl Wind {
    /// Still air: no wind, turbulence, gust or drag; Dryden's altitude at its published value
    /// (`docs/plant-effects.md`).
    pub const OFF: Wind = Wind {
        speed: 0.0,
        from_deg: 0.0,
        turbulence: 0.0,
        altitude: 6.1,
        drag_xy: 0.0,
        drag_z: 0.0,
        gust_speed: 0.0,
        gust_start: 0.0,
        gust_length: 0.0,
    };

    /// True when the air is still (no wind, turbulence or gust): no drag either.
    pub fn is_off(&self) -> bool {
        self.speed == 0.0 && self.turbulence == 0.0 && self.gust_speed == 0.0
    }

    /// Dryden's length scales (along, across, vertical), m, at [`Wind::altitude`].
    pub fn length_scales(&self) -> [f64; 3] {
        let h = self.altitude / FOOT;
        let l_u = h / (0.177 + 0.000823 * h).powf(1.2) * FOOT;
        [l_u, l_u, self.altitude]
    }

    /// Dryden's intensities (along, across, vertical), m/s.
    pub fn intensities(&self) -> [f64; 3] {
        let h = self.altitude / FOOT;
        let sigma_w = 0.1 * self.turbulence;
        let sigma_u = sigma_w / (0.177 + 0.000823 * h).powf(0.4);
        [sigma_u, sigma_u, sigma_w]
    }
}

/// The air at one tick: the wind in NED and the drag it acts through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    /// Wind velocity, NED, m/s.
    pub wind: [f64; 3],
    /// Mass-normalised drag along body x, y, z, 1/s.
    pub drag: [f64; 3],
}

/// The wind between ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindState {
    seed: u64,
    /// Unit vector (north, east) along which the mean wind blows.
    along: [f64; 2],
    speed: f64,
    /// Per turbulence component: `a` and `sigma sqrt(1 - a^2)`, and `sigma` for tick 0.
    a: [f64; 3],
    innovation: [f64; 3],
    sigma: [f64; 3],
    /// Turbulence (along, across, vertical), m/s, at the tick last begun.
    pub turbulence: [f64; 3],
    gust: (f64, f64, f64),
    /// The slow clock's tick the turbulence has reached.
    tick: Option<u64>,
    /// The air over the tick last begun.
    pub air: Air,
}

impl WindState {
    /// The wind before tick 0.
    pub fn new(wind: &Wind, seed: u64) -> Self {
        let from = wind.from_deg.to_radians();
        let along = [-from.cos(), -from.sin()];
        let sigma = if wind.turbulence > 0.0 {
            wind.intensities()
        } else {
            [0.0; 3]
        };
        let scales = wind.length_scales();
        let step = SLOW_TICKS as f64 * DT;
        let a = std::array::from_fn(|i| (-wind.speed * step / scales[i]).exp());
        Self {
            seed,
            along,
            speed: wind.speed,
            a,
            innovation: std::array::from_fn(|i| sigma[i] * (-(a[i] * a[i]) + 1.0).sqrt()),
            sigma,
            turbulence: [0.0; 3],
            gust: (wind.gust_speed, wind.gust_start, wind.gust_length),
            tick: None,
            air: Air {
                wind: [0.0; 3],
                drag: [wind.drag_xy, wind.drag_xy, wind.drag_z],
            },
        }
    }

    /// Moves the wind on to `tick`: each turbulence filter takes every step of the slow clock up
    /// to `tick`, and the gust is the gust's at `tick`. `slow`: the slow clock's batch and the
    /// tick it was drawn for, when the caller has drawn it (the plant's core shares it with the
    /// bias walk); a step it does not cover is drawn here.
    #[inline]
    pub fn begin(&mut self, tick: u64, slow: Option<(u64, &[f64; BATCH])>) {
        if self.sigma != [0.0; 3] {
            let due = tick - tick % SLOW_TICKS;
            while self.tick.is_none_or(|t| t < due) {
                let k = self.tick.map_or(0, |t| t + SLOW_TICKS);
                self.turbulence_step(k, &slow_batch(self.seed, k, slow));
            }
        }
        let (peak, start, length) = self.gust;
        // Without a gust, a time before any (`gust_start >= 0`): no division per tick.
        let t = if peak > 0.0 {
            Tick(tick).seconds()
        } else {
            -1.0
        };
        let gust = if t >= start && t < start + length {
            0.5 * peak * (1.0 - (std::f64::consts::TAU * (t - start) / length).cos())
        } else {
            0.0
        };
        let along = self.speed + self.turbulence[0] + gust;
        let [n, e] = self.along;
        let across = self.turbulence[1];
        // Across is 90 degrees clockwise from along (to the right, looking downwind).
        self.air.wind = [
            n * along - e * across,
            e * along + n * across,
            self.turbulence[2],
        ];
    }

    /// One step of each turbulence filter, to the slow clock's tick `k`.
    #[inline]
    fn turbulence_step(&mut self, k: u64, d: &[f64; BATCH]) {
        self.tick = Some(k);
        for i in 0..3 {
            let n = d[TURBULENCE_CHANNEL + i];
            self.turbulence[i] = if k == 0 {
                self.sigma[i] * n
            } else {
                self.a[i] * self.turbulence[i] + self.innovation[i] * n
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn breeze() -> Wind {
        Wind {
            speed: 5.0,
            from_deg: 90.0,
            turbulence: 7.7,
            drag_xy: 0.3,
            drag_z: 0.1,
            altitude: 10.0,
            ..Wind::OFF
        }
    }

    #[test]
    fn dryden_scales_follow_the_low_altitude_formulas() {
        // h = 10 m = 32.81 ft: 0.177 + 0.000823 h = 0.20400.
        let w = breeze();
        let [l_u, _, l_w] = w.length_scales();
        assert!(
            (l_u - 32.808 / 0.20400f64.powf(1.2) * FOOT).abs() < 1e-3,
            "{l_u}"
        );
        assert_eq!(l_w, 10.0);
        let [s_u, _, s_w] = w.intensities();
        assert!((s_w - 0.77).abs() < 1e-12);
        assert!((s_u - 0.77 / 0.20400f64.powf(0.4)).abs() < 1e-4, "{s_u}");
    }

    #[test]
    fn the_wind_blows_from_where_it_is_said_to() {
        let w = Wind {
            turbulence: 0.0,
            ..breeze()
        };
        let mut s = WindState::new(&w, 5);
        s.begin(123, None);
        // From the east: the air moves west.
        let [n, e, d] = s.air.wind;
        assert!(
            n.abs() < 1e-12 && (e + 5.0).abs() < 1e-12 && d == 0.0,
            "{:?}",
            s.air
        );
    }

    #[test]
    fn the_turbulence_has_dryden_s_intensities_at_every_tick() {
        // Across independent seeds, each component's spread at tick 0 (the stationary start)
        // and after more than one of its time scales (L_u / V = 13 s) is its intensity.
        let w = breeze();
        let sigma = w.intensities();
        let seeds = 1000u64;
        for tick in [0, 20_000] {
            let mut sq = [0.0; 3];
            for seed in 0..seeds {
                let mut s = WindState::new(&w, seed);
                s.begin(tick, None);
                for (sq, g) in sq.iter_mut().zip(s.turbulence) {
                    *sq += g * g / seeds as f64;
                }
            }
            // The standard error of a spread from 1000 draws is 2.2 %.
            for i in 0..3 {
                let ratio = sq[i].sqrt() / sigma[i];
                assert!(
                    (ratio - 1.0).abs() < 0.07,
                    "tick {tick}, component {i}: {ratio}"
                );
            }
        }
    }

    #[test]
    fn a_gust_rises_and_falls_along_the_wind() {
        let w = Wind {
            gust_speed: 4.0,
            gust_start: 1.0,
            gust_length: 2.0,
            ..Wind::OFF
        };
        let mut s = WindState::new(&w, 0);
        s.begin(999, None);
        assert_eq!(s.air.wind, [0.0; 3]);
        s.begin(2000, None);
        assert!(
            (s.air.wind[0] + 4.0).abs() < 1e-12,
            "peak at mid-gust, from north: {:?}",
            s.air
        );
        s.begin(3000, None);
        assert_eq!(s.air.wind[0], 0.0);
    }
}
