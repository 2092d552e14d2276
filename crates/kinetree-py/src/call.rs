//! One call's arguments and answer: an argument is one row (`(nq,)`) or
//! stacked rows (`(N, nq)`). Contiguous float64 arrays are borrowed as they
//! are (the fast path of a single call); anything else goes through the
//! Python half's `_rows`, which converts dtypes or raises naming the sizes.

use crate::model::PyModel;
use std::cell::Cell;

use numpy::ndarray::{ArrayD, ArrayView1, ArrayView2, ArrayView3, ArrayViewD, IxDyn, ShapeError};
use numpy::{
    IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods, ToPyArray,
};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};

use crate::arrays::check_finite;
use crate::errors::{error, Kind};

/// An argument's rows.
pub struct Rows<'py> {
    numbers: Numbers<'py>,
    /// How many rows.
    pub n: usize,
    /// Whether it was a single row (`(size,)`), not a stack.
    pub single: bool,
}

/// Where a call's numbers live.
enum Numbers<'py> {
    /// A stack of rows, borrowed (numpy's borrow flags keep it unchanged).
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
    /// One row, copied: a few numbers copy in nanoseconds, where taking and
    /// giving back numpy's borrow flag costs a tenth of a single call.
    Copied(Vec<f64>),
}

impl Rows<'_> {
    /// The numbers, row after row.
    pub fn values(&self) -> &[f64] {
        match &self.numbers {
            // Contiguous by construction.
            Numbers::Borrowed(a) => a.as_slice().unwrap_or(&[]),
            Numbers::Copied(v) => v,
        }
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
    let numbers = match single.then(|| array.to_vec()) {
        Some(Ok(row)) => Numbers::Copied(row),
        _ => Numbers::Borrowed(array.readonly()),
    };
    let rows = Rows { numbers, n, single };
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
pub fn frame(model: &PyModel, frame: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let ids = model.frame_ids(frame.py());
    let model = &*model.inner;
    let count = model.frames().len();
    if frame.is_instance_of::<PyString>() {
        // By the string's cached hash: no conversion to Rust's UTF-8.
        if let Some(id) = ids.get_item(frame)? {
            return id.extract();
        }
        let name: String = frame.extract()?;
        let name = name.as_str();
        // A str subclass may hash as it likes: its text decides.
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
    model: &PyModel,
    frame: Option<Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<Option<usize>> {
    frame
        .filter(|f| !f.is_none())
        .map(|f| self::frame(model, &f, what))
        .transpose()
}

/// One frame or a list of them, and whether a list was given.
pub fn frames(model: &PyModel, given: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, bool)> {
    if given.is_instance_of::<PyList>() || given.is_instance_of::<PyTuple>() {
        let list = given
            .try_iter()?
            .map(|f| frame(model, &f?, "frame"))
            .collect::<PyResult<Vec<usize>>>()?;
        return Ok((list, true));
    }
    Ok((vec![frame(model, given, "frame")?], false))
}

thread_local! {
    /// A buffer for one row's answer, kept between calls: the heap's
    /// allocation and release cost a tenth of a single call. (Taken out while
    /// in use, so that a call made meanwhile on this thread gets its own.)
    static ROW: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
}

/// Runs `compute` into the answer's numbers, `tail` per row, and hands them
/// to numpy shaped `tail` (one row; a float where `tail` is empty) or
/// `(N, *tail)`. One row runs with the GIL (releasing it costs more than the
/// work) and is copied into an array that numpy owns (one Python object); a
/// stack runs without the GIL and its Vec is handed over as it is (no copy).
pub fn computed<'py, E>(
    py: Python<'py>,
    rows: &Rows<'_>,
    tail: &[usize],
    compute: impl FnOnce(&mut [f64]) -> Result<(), E> + Send,
    failed: impl FnOnce(E) -> PyErr,
) -> PyResult<Bound<'py, PyAny>>
where
    E: Send,
{
    let per_row: usize = tail.iter().product();
    let wrong = |e: ShapeError| error(Kind::Computation, format!("answer of the wrong size: {e}"));
    if rows.single {
        let mut row = ROW.take();
        row.clear();
        row.resize(per_row, 0.0);
        let answer = compute(&mut row).map_err(failed).and_then(|()| {
            let v = &row[..];
            // Fixed dimensions: a dynamic shape's checks cost a tenth of a call.
            Ok(match *tail {
                [] => pyo3::types::PyFloat::new(py, v[0]).into_any(),
                [a] => ArrayView1::from_shape(a, v)
                    .map_err(wrong)?
                    .to_pyarray(py)
                    .into_any(),
                [a, b] => ArrayView2::from_shape((a, b), v)
                    .map_err(wrong)?
                    .to_pyarray(py)
                    .into_any(),
                [a, b, c] => ArrayView3::from_shape((a, b, c), v)
                    .map_err(wrong)?
                    .to_pyarray(py)
                    .into_any(),
                _ => ArrayViewD::from_shape(IxDyn(tail), v)
                    .map_err(wrong)?
                    .to_pyarray(py)
                    .into_any(),
            })
        });
        ROW.set(row);
        return answer;
    }
    let mut values = vec![0.0; rows.n * per_row];
    py.detach(|| compute(&mut values)).map_err(failed)?;
    let mut shape = Vec::with_capacity(tail.len() + 1);
    shape.push(rows.n);
    shape.extend_from_slice(tail);
    let array = ArrayD::from_shape_vec(IxDyn(&shape), values).map_err(wrong)?;
    Ok(array.into_pyarray(py).into_any())
}
