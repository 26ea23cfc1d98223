//! The table of the plant effects' settings: one [`EffectOption`] per number of [`Effects`],
//! each with its canonical name (snake_case, as a scenario or campaign file spells it), unit,
//! help, the published value [`Effects::published`] takes and where that value comes from.
//! Every interface is derived from it: `--effect name=value` on the command lines, a scenario
//! file's `[effects]` table, a campaign file's `[effects]` keys and Python's `effects=` mapping.
//! Every value defaults to off ([`Effects::OFF`]).

use super::Effects;
use crate::TICKS_PER_SECOND;
use std::fmt;

/// The largest seed: every whole number up to it is exact as a float, as every setting's value is.
pub const MAX_SEED: u64 = 1 << 53;

/// One setting of the plant effects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EffectOption {
    Seed,
    NoisePosition,
    NoiseVelocity,
    NoiseAttitude,
    NoiseRate,
    NoiseRateBiasWalk,
    ImuRate,
    GnssRate,
    RotorTau,
    RotorTau1,
    RotorTau2,
    RotorTau3,
    RotorTau4,
    RotorRateLimit,
    WindSpeed,
    WindFrom,
    Turbulence,
    Altitude,
    DragXy,
    DragZ,
    GustSpeed,
    GustStart,
    GustLength,
}

/// A setting given a value it does not take, or a combination that cannot run. `Display` names
/// the setting and the value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("plant effect `{name}`: {problem}")]
pub struct EffectError {
    pub name: String,
    pub problem: String,
}

impl EffectOption {
    /// Every setting, in the order of the documentation.
    pub const ALL: [EffectOption; 23] = [
        Self::Seed,
        Self::NoisePosition,
        Self::NoiseVelocity,
        Self::NoiseAttitude,
        Self::NoiseRate,
        Self::NoiseRateBiasWalk,
        Self::ImuRate,
        Self::GnssRate,
        Self::RotorTau,
        Self::RotorTau1,
        Self::RotorTau2,
        Self::RotorTau3,
        Self::RotorTau4,
        Self::RotorRateLimit,
        Self::WindSpeed,
        Self::WindFrom,
        Self::Turbulence,
        Self::Altitude,
        Self::DragXy,
        Self::DragZ,
        Self::GustSpeed,
        Self::GustStart,
        Self::GustLength,
    ];

    /// The canonical name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Seed => "seed",
            Self::NoisePosition => "noise_position",
            Self::NoiseVelocity => "noise_velocity",
            Self::NoiseAttitude => "noise_attitude",
            Self::NoiseRate => "noise_rate",
            Self::NoiseRateBiasWalk => "noise_rate_bias_walk",
            Self::ImuRate => "imu_rate",
            Self::GnssRate => "gnss_rate",
            Self::RotorTau => "rotor_tau",
            Self::RotorTau1 => "rotor_tau_1",
            Self::RotorTau2 => "rotor_tau_2",
            Self::RotorTau3 => "rotor_tau_3",
            Self::RotorTau4 => "rotor_tau_4",
            Self::RotorRateLimit => "rotor_rate_limit",
            Self::WindSpeed => "wind_speed",
            Self::WindFrom => "wind_from",
            Self::Turbulence => "turbulence",
            Self::Altitude => "altitude",
            Self::DragXy => "drag_xy",
            Self::DragZ => "drag_z",
            Self::GustSpeed => "gust_speed",
            Self::GustStart => "gust_start",
            Self::GustLength => "gust_length",
        }
    }

    /// The unit of the value.
    pub const fn unit(self) -> &'static str {
        match self {
            Self::Seed => "-",
            Self::NoisePosition => "m",
            Self::NoiseVelocity | Self::WindSpeed | Self::Turbulence | Self::GustSpeed => "m/s",
            Self::NoiseAttitude => "rad",
            Self::NoiseRate => "rad/s",
            Self::NoiseRateBiasWalk => "rad/s/sqrt(s)",
            Self::ImuRate | Self::GnssRate => "Hz",
            Self::RotorTau
            | Self::RotorTau1
            | Self::RotorTau2
            | Self::RotorTau3
            | Self::RotorTau4
            | Self::GustStart
            | Self::GustLength => "s",
            Self::RotorRateLimit => "V^2/s",
            Self::WindFrom => "deg",
            Self::Altitude => "m",
            Self::DragXy | Self::DragZ => "1/s",
        }
    }

    /// What the setting does.
    pub const fn help(self) -> &'static str {
        match self {
            Self::Seed => {
                "seed of the noise and turbulence draws (each a pure function of seed, tick and channel)"
            }
            Self::NoisePosition => "std. dev. of the white noise on each measured position X, Y, Z",
            Self::NoiseVelocity => {
                "std. dev. of the white noise on each measured body velocity U, V, W"
            }
            Self::NoiseAttitude => "std. dev. of the white noise on each measured Euler angle",
            Self::NoiseRate => "std. dev. of the white noise on each measured body rate P, Q, R",
            Self::NoiseRateBiasWalk => "random walk of the rate gyros' bias (per sqrt(s))",
            Self::ImuRate => {
                "sample rate of the attitude and body rates: their noise is drawn at each sample and held to the next"
            }
            Self::GnssRate => {
                "fix rate of the position and body velocity: their noise is drawn at each fix and held to the next"
            }
            Self::RotorTau => {
                "first-order lag from commanded to delivered squared voltage, all four rotors"
            }
            Self::RotorTau1 => "the lag of rotor 1 alone",
            Self::RotorTau2 => "the lag of rotor 2 alone",
            Self::RotorTau3 => "the lag of rotor 3 alone",
            Self::RotorTau4 => "the lag of rotor 4 alone",
            Self::RotorRateLimit => {
                "fastest change of a rotor's delivered squared voltage (0: none)"
            }
            Self::WindSpeed => "mean horizontal wind speed",
            Self::WindFrom => "where the mean wind blows from, degrees clockwise from north",
            Self::Turbulence => {
                "Dryden turbulence's W20 (wind speed at 20 ft; sigma_w = 0.1 W20; needs a mean wind)"
            }
            Self::Altitude => {
                "altitude that sets Dryden's length scales (low-altitude model, <= 304.8 m)"
            }
            Self::DragXy => "mass-normalised linear drag on the air-relative body x and y velocity",
            Self::DragZ => "mass-normalised linear drag on the air-relative body z velocity",
            Self::GustSpeed => "peak speed of a 1-cosine gust along the mean wind",
            Self::GustStart => "when the gust starts",
            Self::GustLength => "how long the gust lasts",
        }
    }

    /// The value [`Effects::published`] gives it, and where that value comes from
    /// (`docs/plant-effects.md` gives each source in full).
    pub const fn published(self) -> (f64, &'static str) {
        match self {
            Self::Seed => (0.0, "any"),
            Self::NoisePosition => (0.01, "u-blox F9 RTK: 0.01 m + 1 ppm CEP"),
            Self::NoiseVelocity => (0.05, "u-blox F9: velocity accuracy 0.05 m/s"),
            Self::NoiseAttitude => (
                0.0087,
                "Xsens MTi-30: roll/pitch 0.5 deg typical dynamic, 1 sigma RMS",
            ),
            Self::NoiseRate => (
                0.00195,
                "MPU-6000: 0.005 dps/sqrt(Hz) over the 500 Hz band of 1 kHz samples",
            ),
            Self::NoiseRateBiasWalk => (3.88e-5, "RotorS IMU plugin default (ADIS16448)"),
            Self::ImuRate => (
                1000.0,
                "MPU-6000: 1 kHz gyro output rate (noise_rate's band)",
            ),
            Self::GnssRate => (
                10.0,
                "u-blox ZED-F9P: UBX-CFG-RATE measRate 100 ms (10 Hz; at least 25 ms)",
            ),
            Self::RotorTau
            | Self::RotorTau1
            | Self::RotorTau2
            | Self::RotorTau3
            | Self::RotorTau4 => (
                0.0125,
                "RotorS and PX4 SITL motor models: timeConstantUp 0.0125 s",
            ),
            Self::RotorRateLimit => (0.0, "none: no published motor model has one"),
            Self::WindSpeed => (
                7.72,
                "MIL-F-8785C: W20, the wind at 20 ft, for light turbulence",
            ),
            Self::WindFrom => (0.0, "any"),
            Self::Turbulence => (7.72, "MIL-F-8785C light turbulence: W20 = 15 knots"),
            Self::Altitude => (6.1, "MIL-F-8785C: 20 ft, where W20 is given"),
            Self::DragXy => (
                0.15,
                "PX4 EKF2 propeller drag default, EKF2_MCOEF = 0.15 1/s",
            ),
            Self::DragZ => (0.0, "PX4 EKF2: none along z"),
            Self::GustSpeed | Self::GustStart | Self::GustLength => {
                (0.0, "off: a scenario's choice")
            }
        }
    }

    /// The setting named `name` (its canonical name, or with dashes for underscores).
    pub fn from_name(name: &str) -> Option<Self> {
        let name = name.replace('-', "_");
        Self::ALL.into_iter().find(|o| o.name() == name)
    }

    /// The setting's value in `e` (`rotor_tau`: rotor 1's).
    pub fn get(self, e: &Effects) -> f64 {
        match self {
            Self::Seed => e.seed as f64,
            Self::NoisePosition => e.noise.position,
            Self::NoiseVelocity => e.noise.velocity,
            Self::NoiseAttitude => e.noise.attitude,
            Self::NoiseRate => e.noise.rate,
            Self::NoiseRateBiasWalk => e.noise.rate_bias_walk,
            Self::ImuRate => e.noise.imu_rate,
            Self::GnssRate => e.noise.gnss_rate,
            Self::RotorTau | Self::RotorTau1 => e.rotor.tau[0],
            Self::RotorTau2 => e.rotor.tau[1],
            Self::RotorTau3 => e.rotor.tau[2],
            Self::RotorTau4 => e.rotor.tau[3],
            Self::RotorRateLimit => e.rotor.rate_limit,
            Self::WindSpeed => e.wind.speed,
            Self::WindFrom => e.wind.from_deg,
            Self::Turbulence => e.wind.turbulence,
            Self::Altitude => e.wind.altitude,
            Self::DragXy => e.wind.drag_xy,
            Self::DragZ => e.wind.drag_z,
            Self::GustSpeed => e.wind.gust_speed,
            Self::GustStart => e.wind.gust_start,
            Self::GustLength => e.wind.gust_length,
        }
    }

    fn slot(self, e: &mut Effects) -> &mut f64 {
        match self {
            Self::Seed | Self::RotorTau => unreachable!("set directly"),
            Self::NoisePosition => &mut e.noise.position,
            Self::NoiseVelocity => &mut e.noise.velocity,
            Self::NoiseAttitude => &mut e.noise.attitude,
            Self::NoiseRate => &mut e.noise.rate,
            Self::NoiseRateBiasWalk => &mut e.noise.rate_bias_walk,
            Self::ImuRate => &mut e.noise.imu_rate,
            Self::GnssRate => &mut e.noise.gnss_rate,
            Self::RotorTau1 => &mut e.rotor.tau[0],
            Self::RotorTau2 => &mut e.rotor.tau[1],
            Self::RotorTau3 => &mut e.rotor.tau[2],
            Self::RotorTau4 => &mut e.rotor.tau[3],
            Self::RotorRateLimit => &mut e.rotor.rate_limit,
            Self::WindSpeed => &mut e.wind.speed,
            Self::WindFrom => &mut e.wind.from_deg,
            Self::Turbulence => &mut e.wind.turbulence,
            Self::Altitude => &mut e.wind.altitude,
            Self::DragXy => &mut e.wind.drag_xy,
            Self::DragZ => &mut e.wind.drag_z,
            Self::GustSpeed => &mut e.wind.gust_speed,
            Self::GustStart => &mut e.wind.gust_start,
            Self::GustLength => &mut e.wind.gust_length,
        }
    }

    fn error(self, problem: impl Into<String>) -> EffectError {
        EffectError {
            name: self.name().into(),
            problem: problem.into(),
        }
    }

    /// Sets the setting to `v`, refusing a value outside its range with the setting's name.
    pub fn set(self, e: &mut Effects, v: f64) -> Result<(), EffectError> {
        match self {
            Self::Seed => {
                if !(v >= 0.0 && v.fract() == 0.0 && v <= MAX_SEED as f64) {
                    return Err(self.error(format!("must be a whole number in [0, 2^53], got {v}")));
                }
                e.seed = v as u64;
                return Ok(());
            }
            Self::WindFrom if !(v.is_finite() && (0.0..360.0).contains(&v)) => {
                return Err(self.error(format!("must be in [0, 360) degrees, got {v}")));
            }
            Self::ImuRate | Self::GnssRate if !(v > 0.0 && v <= TICKS_PER_SECOND as f64) => {
                return Err(self.error(format!(
                    "must be in (0, {TICKS_PER_SECOND}] Hz (a sample at most every tick), got {v}"
                )));
            }
            Self::Altitude if !(v > 0.0 && v <= 304.8) => {
                return Err(self.error(format!(
                    "must be in (0, 304.8] m (the low-altitude Dryden model), got {v}"
                )));
            }
            _ if !(v.is_finite() && v >= 0.0) => {
                return Err(self.error(format!("must be a finite number >= 0, got {v}")));
            }
            _ => {}
        }
        if self == Self::RotorTau {
            e.rotor.tau = [v; 4];
        } else {
            *self.slot(e) = v;
        }
        Ok(())
    }

    /// [`EffectOption::set`] from text (a number).
    pub fn set_text(self, e: &mut Effects, text: &str) -> Result<(), EffectError> {
        let v: f64 = text
            .trim()
            .parse()
            .map_err(|_| self.error(format!("must be a number, got `{text}`")))?;
        self.set(e, v)
    }
}

impl fmt::Display for EffectOption {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_every_setting_once_and_names_are_its_own() {
        let mut names: Vec<&str> = EffectOption::ALL.map(EffectOption::name).to_vec();
        for o in EffectOption::ALL {
            assert_eq!(EffectOption::from_name(o.name()), Some(o));
            assert_eq!(
                EffectOption::from_name(&o.name().replace('_', "-")),
                Some(o)
            );
        }
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), EffectOption::ALL.len());
    }

    /// docs/plant-effects.md gives each setting's source in full, in a row of its own (the four
    /// rotors' time constants share `rotor_tau`'s, the seed has none).
    #[test]
    fn the_documentation_gives_every_setting_s_source() {
        let doc = include_str!("../../../../docs/plant-effects.md");
        for o in EffectOption::ALL {
            if matches!(
                o,
                EffectOption::Seed
                    | EffectOption::RotorTau1
                    | EffectOption::RotorTau2
                    | EffectOption::RotorTau3
                    | EffectOption::RotorTau4
                    | EffectOption::GustStart
                    | EffectOption::GustLength
            ) {
                continue;
            }
            let row = format!("\n| `{}`", o.name());
            assert!(
                doc.contains(&row),
                "docs/plant-effects.md has no row for `{o}`"
            );
        }
    }
}
