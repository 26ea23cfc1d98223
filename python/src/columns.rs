//! `quadl1.run`: one in-process run (`bench run`), its per-tick log as columns.

use crate::options;
use crate::{Failure, value_error};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quad_engine::TickRecord;
use quad_engine::control::Algorithm;
use quad_engine::control::swap::SwapSchedule;
use quad_engine::record::columns::{Cell, Kind, RECORD_COLUMNS};
use quad_engine::scenario::Scenario;
use quad_engine::scenario::preset::Params;
use quad_engine::sim::runner::{RunConfig, run_with};
use std::collections::TryReserveError;
use std::path::PathBuf;

/// The plant log's columns that `bench run --csv` writes ([`RECORD_COLUMNS`]), in order.
pub fn column_names() -> Vec<String> {
    RECORD_COLUMNS.iter().map(|c| c.name.to_string()).collect()
}

/// One column of a run's log: numbers, or (`controller`) algorithm names.
#[derive(Debug, PartialEq)]
enum Values {
    Numbers(Vec<f64>),
    Names(Vec<&'static str>),
}

impl Values {
    /// Room for `n` values of a column of `kind`, allocated now.
    fn with_capacity(kind: Kind, n: usize) -> Result<Self, TryReserveError> {
        Ok(match kind {
            Kind::Algorithm => {
                let mut v = Vec::new();
                v.try_reserve_exact(n)?;
                Self::Names(v)
            }
            _ => {
                let mut v = Vec::new();
                v.try_reserve_exact(n)?;
                Self::Numbers(v)
            }
        })
    }

    /// Appends one cell as the CSV holds it: the tick's time in s, a float, an algorithm's
    /// name (every cell of [`RECORD_COLUMNS`] is one of these).
    fn push(&mut self, cell: Cell) {
        match (self, cell) {
            (Self::Numbers(v), Cell::Time(t)) => v.push(t.seconds()),
            (Self::Numbers(v), Cell::Float(x)) => v.push(x),
            (Self::Names(v), Cell::Algorithm(a)) => v.push(a.map_or("none", Algorithm::name)),
            (_, cell) => unreachable!("a bench run column holds {:?}", cell.kind()),
        }
    }
}

/// The log of a run, column by column, in the order of [`RECORD_COLUMNS`].
pub struct Columns {
    values: Vec<Values>,
}

impl Columns {
    /// Room for `ticks` rows, allocated now (an impossible run fails here, not mid-run).
    fn with_capacity(ticks: u64) -> Result<Self, String> {
        let n = usize::try_from(ticks).map_err(|e| e.to_string())?;
        let too_long = |e| format!("a run of {ticks} ticks does not fit in memory ({e})");
        let values = RECORD_COLUMNS
            .iter()
            .map(|c| Values::with_capacity(c.kind, n))
            .collect::<Result<_, _>>()
            .map_err(too_long)?;
        Ok(Self { values })
    }

    /// Appends one tick, exactly as its CSV line holds it.
    fn push(&mut self, r: &TickRecord) {
        for (c, values) in RECORD_COLUMNS.iter().zip(&mut self.values) {
            values.push(r.cell(c.field));
        }
    }

    /// The values of the column named `name`.
    #[cfg(test)]
    fn named(&self, name: &str) -> Option<&Values> {
        let i = RECORD_COLUMNS.iter().position(|c| c.name == name)?;
        self.values.get(i)
    }

    /// The columns as a dict of numpy arrays (`controller` as a numpy array of str).
    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let dict = PyDict::new(py);
        for (c, values) in RECORD_COLUMNS.iter().zip(self.values) {
            match values {
                Values::Numbers(v) => dict.set_item(c.name, PyArray1::from_vec(py, v))?,
                Values::Names(v) => {
                    let list = PyList::new(py, v)?;
                    let array = py.import("numpy")?.getattr("array")?.call1((list, "U"))?;
                    dict.set_item(c.name, array)?;
                }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_s_columns_are_read_back_by_name() {
        let r = TickRecord::example();
        let mut cols = Columns::with_capacity(2).unwrap();
        cols.push(&r);
        cols.push(&TickRecord { tick: 1501, ..r });
        let numbers = |name| match cols.named(name) {
            Some(Values::Numbers(v)) => v.clone(),
            other => panic!("{name}: {other:?}"),
        };
        assert_eq!(numbers("t"), [1.5, 1.501]);
        assert_eq!(numbers("theta"), [10.0, 10.0]);
        assert_eq!(numbers("U4"), [52.5, 52.5]);
        assert_eq!(numbers("delta2"), [0.4, 0.4]);
        assert_eq!(numbers("Y_ref"), [-1.0, -1.0]);
        assert_eq!(
            cols.named("controller"),
            Some(&Values::Names(vec!["lqri"; 2]))
        );
        assert_eq!(column_names().join(","), TickRecord::csv_header());
    }
}
