//! Python values ↔ the scene's JSON record, and numpy arrays ↔ the rod's
//! vectors and triads.

use glam::{DMat3, DVec3};
use numpy::ndarray::{Array, ArrayView2, ArrayView3, Dimension};
use numpy::{IntoPyArray, PyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

/// A Python value as a scene record's value: bool, int, float, str, and
/// lists/tuples/dicts of them.
pub fn to_json(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    // bool before int: Python's True is an int too.
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(match v.extract::<i64>() {
            Ok(i) => Value::from(i),
            Err(_) => Value::from(v.extract::<f64>()?),
        });
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| PyValueError::new_err(format!("{x} is not a finite number")));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, x) in d.iter() {
            m.insert(k.extract::<String>()?, to_json(&x)?);
        }
        return Ok(Value::Object(m));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        return v
            .try_iter()?
            .map(|x| to_json(&x?))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    // numpy scalars and arrays: through their Python equivalents.
    if v.hasattr("tolist")? {
        return to_json(&v.call_method0("tolist")?);
    }
    Err(PyTypeError::new_err(format!(
        "a scene value is a bool, number, string, or a list or dict of them; got {}",
        v.get_type().name()?
    )))
}

/// A scene record's value as a Python value.
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (_, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Vectors as an (n, 3) float64 array: one copy into a buffer numpy then
/// owns (no second copy).
pub fn vectors<'py>(py: Python<'py>, v: &[DVec3]) -> Bound<'py, PyArray<f64, numpy::Ix2>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| p.to_array()).collect();
    owned(py, flat, [v.len(), 3])
}

/// Triads as an (n, 3, 3) float64 array, `t[k, a]` the column D^(a+1) of
/// point k.
pub fn triads<'py>(py: Python<'py>, t: &[DMat3]) -> Bound<'py, PyArray<f64, numpy::Ix3>> {
    let flat: Vec<f64> = t.iter().flat_map(|d| d.to_cols_array()).collect();
    owned(py, flat, [t.len(), 3, 3])
}

/// A flat buffer as an array of `shape`, handed to numpy without a copy.
pub fn owned<'py, D: Dimension, S: numpy::ndarray::ShapeBuilder<Dim = D>>(
    py: Python<'py>,
    flat: Vec<f64>,
    shape: S,
) -> Bound<'py, PyArray<f64, D>> {
    Array::from_shape_vec(shape, flat)
        .expect("the buffer holds the shape's elements")
        .into_pyarray(py)
}

/// An (n, 3) array of finite numbers as vectors; `what` names it in errors.
pub fn read_vectors(
    a: &PyReadonlyArray2<'_, f64>,
    n: Option<usize>,
    what: &str,
) -> PyResult<Vec<DVec3>> {
    let v: ArrayView2<'_, f64> = a.as_array();
    let shape = v.shape();
    let rows_ok = n.is_none_or(|n| shape[0] == n);
    if shape[1] != 3 || !rows_ok {
        let want = n.map_or("(n, 3)".to_string(), |n| format!("({n}, 3)"));
        return Err(PyValueError::new_err(format!(
            "{what}: an array of shape {want} is needed, got {shape:?}"
        )));
    }
    let out: Vec<DVec3> = v
        .rows()
        .into_iter()
        .map(|r| DVec3::new(r[0], r[1], r[2]))
        .collect();
    if let Some(k) = out.iter().position(|p| !p.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: row {k} is {:?}; every value must be finite",
            out[k].to_array()
        )));
    }
    Ok(out)
}

/// An (n, 3, 3) array as triads, `t[k, a]` the column D^(a+1).
pub fn read_triads(a: &PyReadonlyArray3<'_, f64>, what: &str) -> PyResult<Vec<DMat3>> {
    let v: ArrayView3<'_, f64> = a.as_array();
    let shape = v.shape();
    if shape[1] != 3 || shape[2] != 3 {
        return Err(PyValueError::new_err(format!(
            "{what}: an array of shape (n, 3, 3) is needed (t[k, a] is D^(a+1) of point k), got {shape:?}"
        )));
    }
    Ok((0..shape[0])
        .map(|k| {
            let col = |a: usize| DVec3::new(v[[k, a, 0]], v[[k, a, 1]], v[[k, a, 2]]);
            DMat3::from_cols(col(0), col(1), col(2))
        })
        .collect())
}
