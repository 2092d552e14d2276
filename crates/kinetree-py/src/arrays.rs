//! Helpers at the boundary: borrowed slices checked finite, batch options
//! and batch errors as exceptions.

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::errors::{error, Kind};

/// The array's numbers, which must be contiguous and finite.
pub fn slice<'a>(
    a: &'a PyReadonlyArray1<'_, f64>,
    what: &str,
    width: usize,
) -> PyResult<&'a [f64]> {
    let values = a
        .as_slice()
        .map_err(|_| error(Kind::Input, format!("{what}: the array is not contiguous")))?;
    check_finite(values, what, width)?;
    Ok(values)
}

/// Every number finite (checked here: nanoseconds, where a numpy check
/// costs a microsecond a call); `width` is a row's length, so that an error
/// names the row and column.
pub fn check_finite(values: &[f64], what: &str, width: usize) -> PyResult<()> {
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        let width = width.max(1);
        let at = if values.len() <= width {
            format!("{k}")
        } else {
            format!("{}, {}", k / width, k % width)
        };
        return Err(error(
            Kind::Input,
            format!(
                "{what}[{at}] is {}; expected finite numbers",
                python_repr(values[k])
            ),
        ));
    }
    Ok(())
}

/// A non-finite number as Python prints it (`nan`, `inf`, `-inf`).
fn python_repr(x: f64) -> &'static str {
    if x.is_nan() {
        "nan"
    } else if x > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// The batch options of a call: `threads` 0 means every core.
pub fn batch_options(threads: usize) -> kinetree::batch::BatchOptions {
    kinetree::batch::BatchOptions {
        threads,
        ..kinetree::batch::BatchOptions::default()
    }
}

/// A batch error as the exception a Python user expects.
pub fn batch_error(e: kinetree::batch::BatchError) -> PyErr {
    match e {
        kinetree::batch::BatchError::Singular { .. } => error(Kind::Computation, e.to_string()),
        _ => error(Kind::Input, e.to_string()),
    }
}
