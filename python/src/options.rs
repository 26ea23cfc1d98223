//! The arguments the bindings share with the command line, parsed as `bench` parses them: the
//! L1 options (`l1_k=` ... for `--l1-k` ...), the controller, the swaps, the scenario presets.

use crate::value_error;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use quad_cli::l1::L1Args;
use quad_engine::Vehicle;
use quad_engine::control::design::{L1Params, Weights};
use quad_engine::control::swap::{Swap, SwapSchedule};
use quad_engine::control::{Algorithm, Design};
use quad_engine::scenario::Scenario;
use quad_engine::scenario::preset::{PRESETS, Params, Preset};
use std::str::FromStr;

/// The keyword arguments of the L1 options, in the order of `controller design --help`.
pub const L1_KEYWORDS: [&str; 7] = [
    "l1_k",
    "l1_gamma",
    "l1_eta2m",
    "l1_adaptation",
    "l1_discretisation",
    "l1_delta_min",
    "l1_sigma2_max",
];

/// The L1 options' defaults (those of `--l1-*`), as `L1Args`.
pub fn default_l1() -> L1Args {
    let p = L1Params::default();
    L1Args {
        k: p.k,
        gamma: p.gamma,
        eta2m: p.eta2m,
        adaptation: p.adaptation,
        discretisation: p.discretisation,
        delta_min: p.delta_min,
        sigma2_max: p.sigma2_max,
    }
}

/// Parses a string option as its `FromStr` does, naming the keyword in the error.
fn parsed<T: FromStr<Err: std::fmt::Display>>(key: &str, v: &Bound<'_, PyAny>) -> PyResult<T> {
    let s: String = v.extract()?;
    s.parse().map_err(|e| value_error(format!("{key}: {e}")))
}

/// The L1 options from `**l1` keyword arguments; an unknown keyword is a `TypeError`, as Python
/// reports one.
pub fn l1_args(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<L1Args> {
    let mut a = default_l1();
    let Some(kwargs) = kwargs else {
        return Ok(a);
    };
    for (key, v) in kwargs.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "l1_k" => a.k = v.extract()?,
            "l1_gamma" => a.gamma = v.extract()?,
            "l1_eta2m" => a.eta2m = parsed(&key, &v)?,
            "l1_adaptation" => a.adaptation = parsed(&key, &v)?,
            "l1_discretisation" => a.discretisation = parsed(&key, &v)?,
            "l1_delta_min" => a.delta_min = v.extract()?,
            "l1_sigma2_max" => a.sigma2_max = v.extract()?,
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "unexpected keyword argument '{key}' (the L1 options are: {})",
                    L1_KEYWORDS.join(", ")
                )));
            }
        }
    }
    Ok(a)
}

/// The design `bench` builds from these L1 options (the Draganfly X-pro, the default weights).
pub fn design(l1: &L1Args) -> PyResult<Design> {
    Design::with_params(&Vehicle::DRAGANFLY_X_PRO, Weights::default(), l1.params())
        .map_err(value_error)
}

/// A controller by its command-line name (`lqr`, `lqri`, `l1`).
pub fn algorithm(name: &str) -> PyResult<Algorithm> {
    name.parse().map_err(value_error)
}

/// One swap: `"SECONDS:ALGORITHM"` (as `--swap`) or a `(seconds, algorithm)` pair.
fn swap(item: &Bound<'_, PyAny>) -> PyResult<Swap> {
    if let Ok(s) = item.cast::<PyString>() {
        return s.to_str()?.parse().map_err(value_error);
    }
    if let Ok(t) = item.cast::<PyTuple>()
        && t.len() == 2
    {
        let seconds: f64 = t.get_item(0)?.extract()?;
        let name: String = t.get_item(1)?.extract()?;
        // The same parse as the command line's, so the tick rounds the same way.
        return format!("{seconds}:{name}").parse().map_err(value_error);
    }
    Err(PyTypeError::new_err(format!(
        "a swap is \"SECONDS:ALGORITHM\" or (seconds, algorithm), got {}",
        item.repr()?
    )))
}

/// The swap schedule of a list of swaps (any order, at most one per tick).
pub fn swaps(items: Option<&Bound<'_, PyAny>>) -> PyResult<SwapSchedule> {
    let Some(items) = items else {
        return Ok(SwapSchedule::none());
    };
    if items.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "swaps must be a list of \"SECONDS:ALGORITHM\" strings, not one string",
        ));
    }
    let list = items
        .try_iter()?
        .map(|i| swap(&i?))
        .collect::<PyResult<Vec<_>>>()?;
    SwapSchedule::new(list).map_err(value_error)
}

/// The scenario of preset `name` with parameters `p`, as `bench run --scenario NAME` builds it.
pub fn preset(name: &str, p: &Params) -> PyResult<Scenario> {
    let preset = Preset::from_name(name).ok_or_else(|| {
        value_error(format!(
            "unknown scenario preset '{name}' (expected one of: {})",
            PRESETS.join(", ")
        ))
    })?;
    preset.scenario(p).map_err(value_error)
}

/// A count (rotor number, ticks) that must not be negative.
pub fn count(name: &str, v: i64) -> PyResult<usize> {
    usize::try_from(v).map_err(|_| value_error(format!("{name} must be >= 0, got {v}")))
}
