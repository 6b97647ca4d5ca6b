//! Values between Python, TOML and JSON.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A Python value as a TOML value: `bool`, `int`, `float` (and NumPy scalars), `str`,
/// `os.PathLike`, lists and tuples, dicts with `str` keys. `key` names the value in errors.
pub fn py_to_toml(value: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        let v: i64 = value.extract().map_err(|_| {
            PyTypeError::new_err(format!("`{key}`: {value} does not fit a 64-bit integer"))
        })?;
        return Ok(toml::Value::Integer(v));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(d) = value.downcast::<PyDict>() {
        return Ok(toml::Value::Table(dict_to_toml(d, key)?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in value.try_iter()?.enumerate() {
            items.push(py_to_toml(&item?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(items));
    }
    // NumPy: arrays as lists, scalars as Python numbers (`tolist` does both); paths as text.
    if value.hasattr("tolist")? {
        return py_to_toml(&value.call_method0("tolist")?, key);
    }
    if value.hasattr("__fspath__")? {
        let text: String = value.call_method0("__fspath__")?.extract()?;
        return Ok(toml::Value::String(text));
    }
    Err(PyTypeError::new_err(format!(
        "`{key}`: a value of type {} cannot be a scenario value (bool, int, float, str, list, \
         dict)",
        value.get_type().name()?
    )))
}

/// A dict with `str` keys as a TOML table; `prefix` is the dotted key of the dict itself.
pub fn dict_to_toml(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in d.iter() {
        let name: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "scenario keys are strings; {} is not (in `{prefix}`)",
                k.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        if v.is_none() {
            // No value: the key is left out (its default applies).
            continue;
        }
        table.insert(name, py_to_toml(&v, &key)?);
    }
    Ok(table)
}

/// A TOML value as a Python value (tables as dicts, arrays as lists).
pub fn toml_to_py<'py>(py: Python<'py>, value: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(toml_to_py(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, v) in t {
                d.set_item(k, toml_to_py(py, v)?)?;
            }
            d.into_any()
        }
    })
}

/// JSON text as Python values (`json.loads`).
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A serialisable value as Python values (through JSON).
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyTypeError::new_err(format!("cannot convert: {e}")))?;
    json_to_py(py, &text)
}

/// A NumPy array of `values` (`numpy.array(values, dtype)`): a list, or a list of rows.
pub fn array<'py, T: IntoPyObject<'py> + Clone>(
    py: Python<'py>,
    values: &[T],
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1("array", (values.to_vec(), dtype))
}

/// A float64 NumPy array of `values`, shape (n,).
pub fn f64_array<'py>(py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    array(py, values, "float64")
}

/// A bool NumPy array of `values`, shape (n,).
pub fn bool_array<'py>(py: Python<'py>, values: &[bool]) -> PyResult<Bound<'py, PyAny>> {
    array(py, values, "bool")
}
