//! The library's results as Python objects: a value that the library
//! serialises (the JSON the CLI prints) becomes the same tree of `dict`,
//! `list`, `str`, `int`, `float`, `bool` and `None` ([`to_py`]; a NaN, which
//! JSON cannot hold, is `None` as in the CLI's output), and such a tree is
//! read back into the library's type ([`from_py`]).

use crate::errors::invalid;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// `value` as Python objects (module doc).
pub(crate) fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(value).map_err(|e| invalid("result", "a value", &format!("cannot be serialised: {e}")))?;
    json_to_py(py, &v)
}

/// A `T` from Python objects of the shape [`to_py`] gives; `what` names the
/// argument in the error.
pub(crate) fn from_py<T: serde::de::DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    serde_json::from_value(py_to_json(obj, what)?).map_err(|e| invalid(what, short(obj), &e.to_string()))
}

fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, None, x) => x.unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => PyList::new(py, a.iter().map(|x| json_to_py(py, x)).collect::<PyResult<Vec<_>>>()?)?.into_any(),
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn py_to_json(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Value> {
    let number = |x: f64| Number::from_f64(x).map_or(Value::Null, Value::Number);
    Ok(if obj.is_none() {
        Value::Null
    } else if let Ok(b) = obj.downcast::<PyBool>() {
        Value::Bool(b.is_true())
    } else if obj.is_instance_of::<PyInt>() {
        match (obj.extract::<u64>(), obj.extract::<i64>()) {
            (Ok(u), _) => Value::from(u),
            (_, Ok(i)) => Value::from(i),
            _ => return Err(invalid(what, short(obj), "holds an integer beyond 64 bits")),
        }
    } else if let Ok(f) = obj.downcast::<PyFloat>() {
        number(f.value())
    } else if let Ok(s) = obj.downcast::<PyString>() {
        Value::String(s.extract::<String>()?)
    } else if let Ok(d) = obj.downcast::<PyDict>() {
        let mut m = Map::new();
        for (k, x) in d.iter() {
            let key = k.downcast::<PyString>().map_err(|_| invalid(what, short(&k), "has a key that is not a str"))?;
            m.insert(key.extract::<String>()?, py_to_json(&x, what)?);
        }
        Value::Object(m)
    } else if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        Value::Array(obj.try_iter()?.map(|x| py_to_json(&x?, what)).collect::<PyResult<_>>()?)
    } else if let Ok(i) = obj.extract::<i64>() {
        // numpy's integer scalars (not `int`s, but indices).
        Value::from(i)
    } else if let Ok(x) = obj.extract::<f64>() {
        number(x)
    } else {
        return Err(invalid(what, short(obj), "must hold only dict, list, str, int, float, bool and None"));
    })
}

/// `obj`'s repr, cut to a readable length for a message.
fn short(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    match r.char_indices().nth(80) {
        Some((at, _)) => format!("{}...", &r[..at]),
        None => r,
    }
}
