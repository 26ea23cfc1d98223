//! Design of the L1 adaptive output-feedback controller (sections 3 and 4.2): the matched /
//! unmatched split (eqs. 27-28, 52), the Lyapunov matrix `P` of the adaptive laws, the
//! realisation of `eta_2m = H_m^-1 H_um eta_2` (eq. 40), and the discretisation of the predictor.
//!
//! Everything here runs once, with faer; [`L1Design`] carries fixed-size nalgebra matrices to
//! the 1 kHz law in [`crate::control::l1`].

use super::error::DesignError;
use super::expm::zoh;
use super::lyapunov;
use super::matrix::{rows_fixed, to_fixed};
use crate::DT;
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use nalgebra::{SMatrix, Vector4};
use serde_json::{Value, json};
use std::fmt;
use std::str::FromStr;

/// How `eta_2m = H_m(s)^-1 H_um(s) eta_2(s)` (eq. 40) is realised. `H_m^-1 H_um` is improper
/// for this plant (relative degree -3 in the X and Y rows, -1 in Z and psi), so it cannot be
/// built as written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Eta2m {
    /// Its DC gain `H_m(0)^-1 H_um(0) = Kg C A_m^-1 B_um` (a static 4 x 8 matrix). Default.
    DcGain,
    /// The DC gain behind a first-order low-pass `w / (s + w)` (rad/s): proper, smoother.
    LowPass(f64),
    /// Dropped: the unmatched estimate only acts through the predictor.
    Off,
}

impl fmt::Display for Eta2m {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Eta2m::DcGain => write!(f, "dc-gain"),
            Eta2m::LowPass(w) => write!(f, "low-pass:{w}"),
            Eta2m::Off => write!(f, "off"),
        }
    }
}

impl FromStr for Eta2m {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dc-gain" => Ok(Eta2m::DcGain),
            "off" => Ok(Eta2m::Off),
            _ => match s.strip_prefix("low-pass:").map(str::parse::<f64>) {
                Some(Ok(w)) if w.is_finite() && w > 0.0 => Ok(Eta2m::LowPass(w)),
                _ => Err(format!(
                    "unknown eta_2m realisation '{s}' (expected dc-gain, off, or low-pass:W with W > 0 rad/s)"
                )),
            },
        }
    }
}

/// How the predictor (eq. 29) is advanced over one 1 ms tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretisation {
    /// Exact zero-order hold of the linear part: `x_hat[k+1] = Phi x_hat[k] + Gamma_m (...) + Gamma_um eta_2`.
    Zoh,
    /// Forward Euler: `x_hat[k+1] = x_hat[k] + dt (A_m x_hat[k] + ...)`.
    Euler,
}

impl fmt::Display for Discretisation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Discretisation::Zoh => "zoh",
            Discretisation::Euler => "euler",
        })
    }
}

impl FromStr for Discretisation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "zoh" => Ok(Discretisation::Zoh),
            "euler" => Ok(Discretisation::Euler),
            _ => Err(format!(
                "unknown discretisation '{s}' (expected zoh or euler)"
            )),
        }
    }
}

/// How the adaptive estimates are computed from the prediction error each 1 ms tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Adaptation {
    /// The piecewise-constant law of L1 theory for sampled systems (Hovakimyan and Cao,
    /// section 3.3; what L1 flight code runs): once per tick the lumped uncertainty
    /// `sigma_hat = [sigma_m; sigma_um]` (matched in V^2, unmatched in state units per second)
    /// is chosen so that, held over the tick, it would bring the prediction error to zero:
    /// `sigma_hat_k = -Gamma_bar^-1 Phi x_tilde_k`, `Gamma_bar = [Gamma_m Gamma_um]` the ZOH
    /// input matrices of the predictor. It replaces `Delta_hat u2 + eta1_hat` (eqs. 31-33) by
    /// `u2 + sigma_m` and `eta2_hat` (eqs. 34-35) by `sigma_um`. Default: the gradient law's
    /// forward-Euler form is unstable at the paper's Gamma once `||x||_L_inf` is near 1
    /// (`docs/paper-notes.md`).
    PiecewiseConstant,
    /// The projection-based gradient laws of eqs. 31-35 as printed, advanced by forward Euler
    /// (`Gamma dt` per tick).
    Gradient,
}

impl fmt::Display for Adaptation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Adaptation::PiecewiseConstant => "piecewise-constant",
            Adaptation::Gradient => "gradient",
        })
    }
}

impl FromStr for Adaptation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "piecewise-constant" => Ok(Adaptation::PiecewiseConstant),
            "gradient" => Ok(Adaptation::Gradient),
            _ => Err(format!(
                "unknown adaptation law '{s}' (expected piecewise-constant or gradient)"
            )),
        }
    }
}

/// Every tunable of the L1 controller, with the paper's values where it gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct L1Params {
    /// Filter gain `K = k I4` of `H_D(s) = 1/s` (section 4.2). Not published; see
    /// `docs/paper-notes.md` for the measured effect. Default 20 rad/s.
    pub k: f64,
    /// Adaptation gain `Gamma` (section 4.2: 1000).
    pub gamma: f64,
    /// Projection tolerance `epsilon_p` (eq. 66). Not published; default 0.1.
    pub epsilon: f64,
    /// Bound of each element of `theta_1` (eq. 53: 40).
    pub theta1_max: f64,
    /// Bound of each element of `sigma_1` (eq. 53: 10).
    pub sigma1_max: f64,
    /// Bound of each element of `theta_2` (eq. 54: 2).
    pub theta2_max: f64,
    /// Bound of each element of `sigma_2` (eq. 54 prints 10; the text says `B_20 = 1`).
    pub sigma2_max: f64,
    /// Lower bound of each `delta_hat_i` (eq. 55: `(0, 1]`, so some positive floor). Default 0.1.
    pub delta_min: f64,
    /// Weight of the Lyapunov equation for `P`, `Q = q I12` (section 4.2: 1).
    pub lyapunov_q: f64,
    /// Realisation of `eta_2m` (eq. 40).
    pub eta2m: Eta2m,
    /// Predictor discretisation.
    pub discretisation: Discretisation,
    /// Adaptation law: piecewise constant (default) or the gradient laws of eqs. 31-35.
    pub adaptation: Adaptation,
}

impl Default for L1Params {
    fn default() -> Self {
        Self {
            k: 20.0,
            gamma: 1000.0,
            epsilon: 0.1,
            theta1_max: 40.0,
            sigma1_max: 10.0,
            theta2_max: 2.0,
            sigma2_max: 10.0,
            delta_min: 0.1,
            lyapunov_q: 1.0,
            eta2m: Eta2m::DcGain,
            discretisation: Discretisation::Zoh,
            adaptation: Adaptation::PiecewiseConstant,
        }
    }
}

impl L1Params {
    /// Checks every parameter and names the first bad one
    /// ([`DesignError::L1Parameter`] or [`DesignError::L1GainTooHigh`]).
    pub fn validate(&self) -> Result<(), DesignError> {
        let positive = [
            ("k", self.k),
            ("gamma", self.gamma),
            ("epsilon", self.epsilon),
            ("theta1_max", self.theta1_max),
            ("sigma1_max", self.sigma1_max),
            ("theta2_max", self.theta2_max),
            ("sigma2_max", self.sigma2_max),
            ("lyapunov_q", self.lyapunov_q),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::L1Parameter {
                    name,
                    value: v,
                    requirement: "a positive number",
                });
            }
        }
        if !(self.delta_min > 0.0 && self.delta_min < 1.0) {
            return Err(DesignError::L1Parameter {
                name: "delta_min",
                value: self.delta_min,
                requirement: "in (0, 1)",
            });
        }
        // Forward Euler over one tick: k dt <= 0.5 keeps the filter update well inside its
        // stability limit; gamma dt <= 1e3 bounds one adaptation step.
        for (name, value, per_tick) in [("k", self.k, 0.5), ("gamma", self.gamma, 1e3)] {
            if value * DT > per_tick {
                return Err(DesignError::L1GainTooHigh {
                    name,
                    value,
                    max: per_tick / DT,
                });
            }
        }
        Ok(())
    }
}

/// The L1 design: matrices for the 1 kHz law.
#[derive(Clone, Debug)]
pub struct L1Design {
    pub params: L1Params,
    /// `A_m = A - B K1` (section 3.1, sign as in docs/paper-notes.md).
    pub a_m: SMatrix<f64, 12, 12>,
    /// Matched input matrix `B = B_m Lambda` (V^2), 12 x 4.
    pub b: SMatrix<f64, 12, 4>,
    /// Unmatched input matrix `B_um` (eq. 52), 12 x 8.
    pub b_um: SMatrix<f64, 12, 8>,
    /// `P` of `A_m^T P + P A_m = -Q` (section 3.2).
    pub p: SMatrix<f64, 12, 12>,
    /// `B^T P` (4 x 12), precomputed for the matched adaptive laws (eqs. 31-33).
    pub bt_p: SMatrix<f64, 4, 12>,
    /// `B_um^T P` (8 x 12), for the unmatched laws (eqs. 34-35).
    pub bumt_p: SMatrix<f64, 8, 12>,
    /// Static part of `eta_2m = G eta_2` (4 x 8): `H_m(0)^-1 H_um(0)`, or zero when off.
    pub eta2m_gain: SMatrix<f64, 4, 8>,
    /// Predictor transition over one tick (ZOH `Phi`, or `I + A_m dt` for Euler).
    pub phi: SMatrix<f64, 12, 12>,
    /// Predictor input matrices over one tick (`Gamma_m`, `Gamma_um`).
    pub gamma_m: SMatrix<f64, 12, 4>,
    pub gamma_um: SMatrix<f64, 12, 8>,
    /// `Kg` (section 4.2).
    pub kg: SMatrix<f64, 4, 4>,
    /// The piecewise-constant law's `-Gamma_bar^-1 Phi` (12 x 12): `sigma_hat = W x_tilde`;
    /// rows 0-3 matched (V^2), rows 4-11 unmatched. Computed whatever the law.
    pub pwc_gain: SMatrix<f64, 12, 12>,
    /// Relative residual of the Lyapunov equation for `P`.
    pub lyapunov_residual: f64,
}

/// `B_um` of eq. 52: the U, V rows and the six kinematic rows, orthogonal to `B`.
pub fn unmatched_input_matrix() -> Mat<f64> {
    let mut b_um = Mat::<f64>::zeros(12, 8);
    b_um[(0, 0)] = 1.0;
    b_um[(1, 1)] = 1.0;
    for i in 0..6 {
        b_um[(6 + i, 2 + i)] = 1.0;
    }
    b_um
}

impl L1Design {
    /// Builds the L1 design around an inner loop `A_m = A - B K1`.
    pub fn new(
        a_m: &Mat<f64>,
        b: &Mat<f64>,
        c: &Mat<f64>,
        kg: &Mat<f64>,
        params: L1Params,
    ) -> Result<Self, DesignError> {
        params.validate()?;
        let b_um = unmatched_input_matrix();
        // Conditions under eq. 52: B^T B_um = 0 and [B B_um] has full rank.
        let cross = (b.transpose() * &b_um).norm_max();
        if cross > 1e-12 {
            return Err(DesignError::UnmatchedNotOrthogonal(cross));
        }
        let q = Mat::from_fn(12, 12, |i, j| if i == j { params.lyapunov_q } else { 0.0 });
        let lyap = lyapunov::solve(a_m, &q)?;
        let p = lyap.p;

        // eta_2m static gain: H_m(0)^-1 H_um(0), with H(0) = -C A_m^-1 [B B_um] = C (-A_m)^-1.
        let am_inv = a_m.partial_piv_lu().inverse();
        let h_um0 = -(c * &am_inv * &b_um);
        let eta2m_gain = match params.eta2m {
            Eta2m::Off => Mat::zeros(4, 8),
            Eta2m::DcGain | Eta2m::LowPass(_) => kg * &h_um0,
        };

        let (phi, gamma_m, gamma_um) = match params.discretisation {
            Discretisation::Zoh => {
                let (phi, gm) = zoh(a_m, b, DT);
                let (_, gum) = zoh(a_m, &b_um, DT);
                (phi, gm, gum)
            }
            Discretisation::Euler => (
                Mat::from_fn(12, 12, |i, j| f64::from(i == j) + DT * a_m[(i, j)]),
                Mat::from_fn(12, 4, |i, j| DT * b[(i, j)]),
                Mat::from_fn(12, 8, |i, j| DT * b_um[(i, j)]),
            ),
        };

        // The piecewise-constant law: Gamma_bar = [Gamma_m Gamma_um] is square and invertible
        // because [B B_um] has full rank (eq. 52).
        let gamma_bar = Mat::from_fn(12, 12, |i, j| {
            if j < 4 {
                gamma_m[(i, j)]
            } else {
                gamma_um[(i, j - 4)]
            }
        });
        let pwc_gain = -(gamma_bar.partial_piv_lu().inverse() * &phi);

        Ok(Self {
            params,
            a_m: to_fixed(a_m),
            b: to_fixed(b),
            b_um: to_fixed(&b_um),
            bt_p: to_fixed(&(b.transpose() * &p)),
            bumt_p: to_fixed(&(b_um.transpose() * &p)),
            p: to_fixed(&p),
            eta2m_gain: to_fixed(&eta2m_gain),
            phi: to_fixed(&phi),
            gamma_m: to_fixed(&gamma_m),
            gamma_um: to_fixed(&gamma_um),
            kg: to_fixed(kg),
            pwc_gain: to_fixed(&pwc_gain),
            lyapunov_residual: lyap.relative_residual,
        })
    }

    /// The initial estimates: `delta_hat = 1` (no fault), everything else zero.
    pub fn initial_delta_hat(&self) -> Vector4<f64> {
        Vector4::repeat(1.0)
    }

    /// The L1 design as JSON (part of `controller design --json`).
    pub fn to_json(&self) -> Value {
        let p = &self.params;
        json!({
            "params": {
                "k": p.k, "gamma": p.gamma, "epsilon": p.epsilon,
                "theta1_max": p.theta1_max, "sigma1_max": p.sigma1_max,
                "theta2_max": p.theta2_max, "sigma2_max": p.sigma2_max,
                "delta_hat_range": [p.delta_min, 1.0], "lyapunov_q": p.lyapunov_q,
                "eta2m": p.eta2m.to_string(),
                "discretisation": format!("{:?}", p.discretisation).to_lowercase(),
                "adaptation": p.adaptation.to_string(),
            },
            "filter": format!(
                "H_D(s) = 1/s, K = {} I4: u2_dot = -k (Delta_hat u2 + eta1_hat + eta2m_hat - Kg r), \
                 H_C(s) = Delta K (s I + Delta K)^-1 (eq. 41)", p.k
            ),
            "P": rows_fixed(&self.p),
            "P_lyapunov_relative_residual": self.lyapunov_residual,
            "B_um": rows_fixed(&self.b_um),
            "eta2m_realisation": match p.eta2m {
                Eta2m::DcGain => "eta2m = H_m(0)^-1 H_um(0) eta2 (DC gain of eq. 40)".to_string(),
                Eta2m::LowPass(w) => format!("eta2m = {w}/(s+{w}) H_m(0)^-1 H_um(0) eta2"),
                Eta2m::Off => "eta2m = 0".to_string(),
            },
            "eta2m_gain": rows_fixed(&self.eta2m_gain),
            "predictor_Phi": rows_fixed(&self.phi),
            "predictor_Gamma_m": rows_fixed(&self.gamma_m),
            "predictor_Gamma_um": rows_fixed(&self.gamma_um),
        })
    }
}
