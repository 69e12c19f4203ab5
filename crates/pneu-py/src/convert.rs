//! Conversions between Python values and the fixed-size Rust types, with
//! error messages that name the argument or field.

use core::fmt::Display;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A `ValueError` with `msg`.
pub fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A `TypeError` with `msg`.
pub fn type_error(msg: impl Into<String>) -> PyErr {
    PyTypeError::new_err(msg.into())
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn is_scalar(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>()
}

/// A single number: a float or int, a NumPy scalar or a 0-d array (not a
/// bool, not a str, not a sequence).
pub fn is_number(obj: &Bound<'_, PyAny>) -> bool {
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() {
        return false;
    }
    if is_scalar(obj) {
        return true;
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        return a.ndim() == 0;
    }
    obj.try_iter().is_err() && obj.hasattr("__float__").unwrap_or(false)
}

/// A float (ints and NumPy scalars too; not bool or str). `name` (a `&str`
/// or `format_args!`) is formatted only into an error.
pub fn float(obj: &Bound<'_, PyAny>, name: impl Display) -> PyResult<f64> {
    // Fast path: a Python float (or a subclass such as numpy.float64), the
    // common case in a control loop; one type check.
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(f.value());
    }
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() {
        return Err(type_error(format!(
            "{name}: expected a float, got {}",
            type_name(obj)
        )));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if a.ndim() != 0 {
            return Err(value_error(format!(
                "{name}: expected a single float, got an array of shape {:?}",
                a.shape()
            )));
        }
    }
    obj.extract::<f64>()
        .map_err(|_| type_error(format!("{name}: expected a float, got {}", type_name(obj))))
}

/// Any 1-D sequence of floats (list, tuple, NumPy array).
pub fn float_vec(obj: &Bound<'_, PyAny>, name: impl Display + Copy) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if a.ndim() != 1 {
            return Err(value_error(format!(
                "{name}: expected a 1-D array, got shape {:?}",
                a.shape()
            )));
        }
        if let Ok(a) = obj.cast::<PyArray1<f64>>() {
            let r = a.readonly();
            return Ok(r.as_array().iter().copied().collect());
        }
    }
    if obj.is_instance_of::<PyString>() || is_number(obj) || obj.is_instance_of::<PyBool>() {
        return Err(type_error(format!(
            "{name}: expected a sequence of floats, got {}",
            type_name(obj)
        )));
    }
    let seq = obj.try_iter().map_err(|_| {
        type_error(format!(
            "{name}: expected a sequence of floats, got {}",
            type_name(obj)
        ))
    })?;
    let mut out = Vec::new();
    for (i, item) in seq.enumerate() {
        let item = item?;
        out.push(float(&item, format_args!("{name}[{i}]"))?);
    }
    Ok(out)
}

/// Exactly `N` floats; a single float is repeated `N` times if `broadcast`.
pub fn floats<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: impl Display + Copy,
    broadcast: bool,
    what: &str,
) -> PyResult<[f64; N]> {
    if is_number(obj) {
        if broadcast {
            return Ok([float(obj, name)?; N]);
        }
        return Err(type_error(format!(
            "{name}: expected {N} values ({what}), got a single number"
        )));
    }
    // Fast path for a tuple of exactly N floats.
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() == N {
            let mut out = [0.0; N];
            for (i, o) in out.iter_mut().enumerate() {
                *o = float(&*t.get_borrowed_item(i)?, format_args!("{name}[{i}]"))?;
            }
            return Ok(out);
        }
    }
    let v = float_vec(obj, name)?;
    if v.len() != N {
        return Err(value_error(format!(
            "{name}: expected {N} values ({what}), got {}",
            v.len()
        )));
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

/// Two values, one per axis (a single float is used for both).
pub fn axes(obj: &Bound<'_, PyAny>, name: impl Display + Copy) -> PyResult<[f64; 2]> {
    floats::<2>(obj, name, true, "one per axis")
}

/// A read-only NumPy array of `v` (in-place edits of a copy would be
/// silently lost, so they raise instead).
pub fn ro_array<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_slice(py, v).into_any();
    let kw = PyDict::new(py);
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(a)
}

/// A writeable NumPy array of `v`.
pub fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A serde_json value as a Python object (dict, list, float, int, str,
/// bool, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items: PyResult<Vec<Bound<'py, PyAny>>> =
                a.iter().map(|x| json_to_py(py, x)).collect();
            PyList::new(py, items?)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A serializable Rust value as a Python object, through its JSON form
/// (the same structure the `pneu` command prints).
pub fn to_py<'py, S: serde::Serialize>(py: Python<'py>, v: &S) -> PyResult<Bound<'py, PyAny>> {
    let j = serde_json::to_value(v).map_err(|e| value_error(e.to_string()))?;
    json_to_py(py, &j)
}

/// A Python object (dicts, lists, tuples, numbers, strings, None, NumPy
/// arrays and scalars) as JSON, to deserialize a Rust value from it.
pub fn from_py(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(Value::from(v));
        }
        return Ok(Value::from(obj.extract::<u64>()?));
    }
    if obj.is_instance_of::<PyFloat>() {
        let v: f64 = obj.extract()?;
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| value_error(format!("{v} is not a finite number")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                type_error(format!("dict keys must be strings, got {}", type_name(&k)))
            })?;
            m.insert(key, from_py(py, &v)?);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let v: PyResult<Vec<Value>> = obj.try_iter()?.map(|x| from_py(py, &x?)).collect();
        return Ok(Value::Array(v?));
    }
    if obj.hasattr("tolist")? {
        return from_py(py, &obj.call_method0("tolist")?);
    }
    if let Ok(v) = obj.extract::<f64>() {
        return from_py(py, &pyo3::types::PyFloat::new(py, v).into_any());
    }
    Err(type_error(format!(
        "expected dicts, lists, numbers or strings, got {}",
        type_name(obj)
    )))
}
