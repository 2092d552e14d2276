//! One call's arguments and answer: an argument is one row (`(nq,)`) or
//! stacked rows (`(N, nq)`). Contiguous float64 arrays are borrowed as they
//! are (the fast path of a single call); anything else goes through the
//! Python half's `_rows`, which converts dtypes or raises naming the sizes.

use kinetree::Model;
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};

use crate::arrays::check_finite;
use crate::errors::{error, Kind};

/// An argument's rows.
pub struct Rows<'py> {
    array: PyReadonlyArrayDyn<'py, f64>,
    /// How many rows.
    pub n: usize,
    /// Whether it was a single row (`(size,)`), not a stack.
    pub single: bool,
}

impl Rows<'_> {
    /// The numbers, row after row.
    pub fn values(&self) -> &[f64] {
        // Contiguous by construction.
        self.array.as_slice().unwrap_or(&[])
    }
}

/// `obj` as rows of `size` numbers, finite.
pub fn rows<'py>(
    obj: &Bound<'py, PyAny>,
    size: usize,
    what: &str,
    size_name: &str,
) -> PyResult<Rows<'py>> {
    let direct = obj.downcast::<PyArrayDyn<f64>>().ok().filter(|a| {
        a.is_c_contiguous() && matches!(a.ndim(), 1 | 2) && a.shape().last() == Some(&size)
    });
    let array = match direct {
        Some(a) => a.clone(),
        None => {
            let converted = obj
                .py()
                .import("kinetree")?
                .getattr("_rows")?
                .call1((obj, size, what, size_name))?;
            converted
                .downcast_into::<PyArrayDyn<f64>>()
                .map_err(PyErr::from)?
        }
    };
    let single = array.ndim() == 1;
    let n = if single { 1 } else { array.shape()[0] };
    let array = array.readonly();
    let rows = Rows { array, n, single };
    check_finite(rows.values(), what, size)?;
    Ok(rows)
}

/// Other arguments stacked as `first` is (one row each, or as many rows).
pub fn same_batch(first: &Rows<'_>, others: &[(&str, &Rows<'_>)]) -> PyResult<()> {
    for (name, o) in others {
        if o.single != first.single || o.n != first.n {
            let count = |r: &Rows<'_>| {
                if r.single {
                    "one".to_string()
                } else {
                    r.n.to_string()
                }
            };
            return Err(error(
                Kind::Input,
                format!(
                    "{name} has {} row(s) where q has {}: stack them alike",
                    count(o),
                    count(first)
                ),
            ));
        }
    }
    Ok(())
}

/// `threads=`: None is every core; otherwise a positive number.
pub fn threads(threads: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let Some(t) = threads.filter(|t| !t.is_none()) else {
        return Ok(0);
    };
    let bad = || {
        error(
            Kind::Input,
            format!("threads={t}: expected a positive whole number (or None for every core)"),
        )
    };
    if t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    match t.extract::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(bad()),
    }
}

/// A frame given by name or index.
pub fn frame(model: &Model, frame: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let count = model.frames().len();
    if frame.is_instance_of::<PyString>() {
        let name: String = frame.extract()?;
        let name = name.as_str();
        if let Some(f) = model.frame_id(name) {
            return Ok(f);
        }
        let near = kinetree_formats::input::did_you_mean(
            name,
            model.frames().iter().map(|f| f.name.as_str()),
        );
        let hint = near.map_or(String::new(), |n| format!("; did you mean '{n}'?"));
        return Err(error(
            Kind::Name,
            format!("{what} '{name}' is not in the model{hint}"),
        ));
    }
    if !frame.is_instance_of::<pyo3::types::PyBool>() {
        if let Ok(k) = frame.extract::<i64>() {
            if (0..count as i64).contains(&k) {
                return Ok(k as usize);
            }
            return Err(error(
                Kind::Name,
                format!(
                    "{what} {k}: the model has frames 0..{}",
                    count.saturating_sub(1)
                ),
            ));
        }
    }
    let kind = frame.get_type().name()?;
    Err(error(
        Kind::Input,
        format!("{what}: expected a frame name or index, got {kind}"),
    ))
}

/// An optional frame argument (`None` or missing: no frame), by name or index.
pub fn optional_frame(
    model: &Model,
    frame: Option<Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<Option<usize>> {
    frame
        .filter(|f| !f.is_none())
        .map(|f| self::frame(model, &f, what))
        .transpose()
}

/// One frame or a list of them, and whether a list was given.
pub fn frames(model: &Model, given: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, bool)> {
    if given.is_instance_of::<PyList>() || given.is_instance_of::<PyTuple>() {
        let list = given
            .try_iter()?
            .map(|f| frame(model, &f?, "frame"))
            .collect::<PyResult<Vec<usize>>>()?;
        return Ok((list, true));
    }
    Ok((vec![frame(model, given, "frame")?], false))
}

/// The answer: `values` shaped `tail` (one row) or `(N, *tail)`, handed to
/// numpy without a copy or a reshape call.
pub fn shaped<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    rows: &Rows<'_>,
    tail: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape = Vec::with_capacity(tail.len() + 1);
    if !rows.single {
        shape.push(rows.n);
    }
    shape.extend_from_slice(tail);
    let array = ArrayD::from_shape_vec(IxDyn(&shape), values)
        .map_err(|e| error(Kind::Computation, format!("answer of the wrong size: {e}")))?;
    Ok(array.into_pyarray(py).into_any())
}
