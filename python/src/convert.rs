//! JSON values (what `controller design --json` and `bench threshold --json` print) as Python
//! objects: objects as dicts, strings, numbers, booleans, and, where asked, numeric arrays as
//! numpy arrays (a list of numbers as a 1-D `float64` array, a list of equal-length rows of
//! numbers as a 2-D one). Floats keep their bits: a JSON value built from an `f64` holds it.

use numpy::{PyArray1, PyArray2};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// `v` as a Python object; with `arrays`, numeric lists and matrices become numpy arrays.
pub fn to_py<'py>(py: Python<'py>, v: &Value, arrays: bool) -> PyResult<Bound<'py, PyAny>> {
    match v {
        Value::Null => Ok(py.None().into_bound(py)),
        Value::Bool(b) => b.into_bound_py_any(py),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py),
            (None, Some(u)) => u.into_bound_py_any(py),
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py),
        },
        Value::String(s) => s.into_bound_py_any(py),
        Value::Array(items) => {
            if arrays && let Some(a) = numeric(py, items)? {
                return Ok(a);
            }
            let list = PyList::empty(py);
            for item in items {
                list.append(to_py(py, item, arrays)?)?;
            }
            Ok(list.into_any())
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, to_py(py, item, arrays)?)?;
            }
            Ok(dict.into_any())
        }
    }
}

/// The numbers of `items`, if every one is a float.
fn floats(items: &[Value]) -> Option<Vec<f64>> {
    items
        .iter()
        .map(|v| {
            v.as_number()
                .filter(|n| n.is_f64())
                .and_then(|n| n.as_f64())
        })
        .collect()
}

/// `items` as a 1-D or 2-D numpy array, if it is a non-empty vector or matrix of floats.
fn numeric<'py>(py: Python<'py>, items: &[Value]) -> PyResult<Option<Bound<'py, PyAny>>> {
    if items.is_empty() {
        return Ok(None);
    }
    if let Some(row) = floats(items) {
        return Ok(Some(PyArray1::from_vec(py, row).into_any()));
    }
    let rows: Option<Vec<Vec<f64>>> = items
        .iter()
        .map(|r| r.as_array().and_then(|r| floats(r)))
        .collect();
    match rows {
        Some(rows) if !rows[0].is_empty() && rows.iter().all(|r| r.len() == rows[0].len()) => {
            let m = PyArray2::from_vec2(py, &rows)
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
            Ok(Some(m.into_any()))
        }
        _ => Ok(None),
    }
}
