//! The L1 options on the command line (`--l1-k`, ...), for every binary that builds a design
//! (`controller`, `bench`).

use quad_engine::control::design::{Adaptation, Discretisation, Eta2m, L1Params};

/// L1 tunables; every default is the paper's value where it gives one (see `L1Params`).
#[derive(clap::Args, Clone, Debug)]
pub struct L1Args {
    /// L1 filter gain k of K = k I (rad/s); not in the paper.
    #[arg(long = "l1-k", allow_negative_numbers = true, default_value_t = L1Params::default().k)]
    pub k: f64,
    /// L1 adaptation gain Gamma (paper: 1000).
    #[arg(long = "l1-gamma", allow_negative_numbers = true, default_value_t = L1Params::default().gamma)]
    pub gamma: f64,
    /// Realisation of eta_2m = H_m^-1 H_um eta_2 (eq. 40): dc-gain, off, or low-pass:W.
    #[arg(long = "l1-eta2m", default_value = "dc-gain")]
    pub eta2m: Eta2m,
    /// Adaptation law: piecewise-constant (sampled-data L1, default) or gradient (eqs. 31-35
    /// as printed, forward Euler).
    #[arg(long = "l1-adaptation", default_value = "piecewise-constant")]
    pub adaptation: Adaptation,
    /// Predictor discretisation: zoh or euler.
    #[arg(long = "l1-discretisation", default_value = "zoh")]
    pub discretisation: Discretisation,
    /// Lower bound of the rotor-effectiveness estimates delta_hat (eq. 55).
    #[arg(long = "l1-delta-min", allow_negative_numbers = true, default_value_t = L1Params::default().delta_min)]
    pub delta_min: f64,
    /// Bound of sigma_2 (eq. 54 prints 10; the text says 1).
    #[arg(long = "l1-sigma2-max", default_value_t = L1Params::default().sigma2_max)]
    pub sigma2_max: f64,
}

impl L1Args {
    /// The same options as command-line arguments, to pass on to a child process.
    pub fn to_args(&self) -> Vec<String> {
        [
            ("--l1-k", self.k.to_string()),
            ("--l1-gamma", self.gamma.to_string()),
            ("--l1-eta2m", self.eta2m.to_string()),
            ("--l1-adaptation", self.adaptation.to_string()),
            ("--l1-discretisation", self.discretisation.to_string()),
            ("--l1-delta-min", self.delta_min.to_string()),
            ("--l1-sigma2-max", self.sigma2_max.to_string()),
        ]
        .into_iter()
        .flat_map(|(k, v)| [k.to_string(), v])
        .collect()
    }

    /// The parameters these options describe (validated when the design is built).
    pub fn params(&self) -> L1Params {
        L1Params {
            k: self.k,
            gamma: self.gamma,
            eta2m: self.eta2m,
            discretisation: self.discretisation,
            adaptation: self.adaptation,
            delta_min: self.delta_min,
            sigma2_max: self.sigma2_max,
            ..L1Params::default()
        }
    }
}
