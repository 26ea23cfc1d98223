//! `quadl1.run`: one in-process run (`bench run`), its per-tick log as columns.

use crate::options;
use crate::{Failure, value_error};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quad_engine::TickRecord;
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::scenario::Scenario;
use quad_engine::scenario::preset::Params;
use quad_engine::sim::runner::{RunConfig, run_with};
use std::path::PathBuf;

/// The plant log's columns ([`TickRecord::csv_header`]), in order.
pub fn column_names() -> Vec<String> {
    TickRecord::csv_header()
        .split(',')
        .map(str::to_string)
        .collect()
}

/// Number of float columns before `controller` in the log: `t`, 12 states, 4 inputs, 4 deltas.
const BEFORE_CONTROLLER: usize = 21;
/// Number of float columns in the log (the reference's 4 after `controller`).
const FLOATS: usize = BEFORE_CONTROLLER + 4;

/// The log of a run, column by column.
pub struct Columns {
    /// The float columns in header order, `controller` left out.
    floats: Vec<Vec<f64>>,
    controller: Vec<Algorithm>,
}

impl Columns {
    /// Room for `ticks` rows, allocated now (an impossible run fails here, not mid-run).
    fn with_capacity(ticks: u64) -> Result<Self, String> {
        let n = usize::try_from(ticks).map_err(|e| e.to_string())?;
        let too_long = |e| format!("a run of {ticks} ticks does not fit in memory ({e})");
        let mut floats = Vec::with_capacity(FLOATS);
        for _ in 0..FLOATS {
            let mut c = Vec::new();
            c.try_reserve_exact(n).map_err(too_long)?;
            floats.push(c);
        }
        let mut controller = Vec::new();
        controller.try_reserve_exact(n).map_err(too_long)?;
        Ok(Self { floats, controller })
    }

    /// Appends one tick, exactly as its CSV line holds it.
    fn push(&mut self, r: &TickRecord) {
        let values = std::iter::once(r.t())
            .chain(r.x.iter().copied())
            .chain(r.u.iter().copied())
            .chain(r.delta.iter().copied())
            .chain(r.reference.iter().copied());
        for (c, v) in self.floats.iter_mut().zip(values) {
            c.push(v);
        }
        self.controller.push(r.controller);
    }

    /// The columns as a dict of numpy arrays (`controller` as a numpy array of str).
    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let names = column_names();
        let dict = PyDict::new(py);
        let mut floats = self.floats.into_iter();
        for (i, name) in names.iter().enumerate() {
            if i == BEFORE_CONTROLLER {
                let list = PyList::new(py, self.controller.iter().map(|a| a.name()))?;
                let array = py.import("numpy")?.getattr("array")?.call1((list, "U"))?;
                dict.set_item(name, array)?;
            } else if let Some(c) = floats.next() {
                dict.set_item(name, PyArray1::from_vec(py, c))?;
            }
        }
        Ok(dict)
    }
}

/// Everything one run needs, checked, before the GIL is released.
pub struct RunJob {
    pub design: quad_engine::control::Design,
    pub scenario: Scenario,
    pub cfg: RunConfig,
}

impl RunJob {
    /// Runs it (no Python objects touched: callable with the GIL released).
    pub fn columns(&self) -> Result<Columns, Failure> {
        let mut cols =
            Columns::with_capacity(self.scenario.duration_ticks).map_err(Failure::Memory)?;
        run_with(&self.design, &self.scenario, &self.cfg, |r| cols.push(r))
            .map_err(|e| Failure::Value(e.to_string()))?;
        Ok(cols)
    }
}

/// The scenario: a preset with its parameters, or a scenario file (not both).
pub fn scenario(preset: Option<&str>, args: &Params, file: Option<&PathBuf>) -> PyResult<Scenario> {
    match (preset, file) {
        (Some(p), Some(f)) => Err(value_error(format!(
            "give a scenario preset or a scenario file, not both (got '{p}' and {})",
            f.display()
        ))),
        (None, Some(f)) => quad_engine::scenario::file::load(f).map_err(value_error),
        (p, None) => options::preset(p.unwrap_or("hover-fault"), args),
    }
}

/// The run configuration: the algorithm at tick 0, the swaps, the command delay (the runner
/// cuts a delay longer than the run to its length).
pub fn config(algorithm: Algorithm, swaps: SwapSchedule, delay: usize) -> RunConfig {
    RunConfig {
        swaps,
        delay_ticks: delay,
        ..RunConfig::new(algorithm)
    }
}

/// Runs `job` with the GIL released; the log as a dict of columns, or a pyarrow table.
pub fn run_to_python(py: Python<'_>, job: RunJob, as_arrow: bool) -> PyResult<Bound<'_, PyAny>> {
    let cols = py.detach(|| job.columns())?;
    let dict = cols.into_dict(py)?;
    if as_arrow {
        return py.import("pyarrow")?.call_method1("table", (dict,));
    }
    Ok(dict.into_any())
}
