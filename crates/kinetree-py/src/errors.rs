//! Library errors as Python exceptions: the classes live in
//! `kinetree/errors.py` (so that they can also derive from `ValueError` or
//! `FileNotFoundError`), and are looked up by name when raised.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyType;

/// The exception classes of `kinetree.errors`.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// A model or clip file that cannot be read (`FileNotFoundError` too).
    FileNotFound,
    /// A file that does not parse, or a model that does not build (`ValueError` too).
    Parse,
    /// A name (frame, joint, builtin) the model does not have (`ValueError`, `KeyError` too).
    Name,
    /// An argument of the wrong shape or value (`ValueError` too).
    Input,
    /// A computation that cannot be carried out (a singular inertia).
    Computation,
}

impl Kind {
    fn class(self) -> &'static str {
        match self {
            Kind::FileNotFound => "ModelFileNotFoundError",
            Kind::Parse => "ParseError",
            Kind::Name => "NameNotFoundError",
            Kind::Input => "InputError",
            Kind::Computation => "ComputationError",
        }
    }
}

/// An exception of `kind` with `message`.
pub fn error(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| {
        let class = py
            .import("kinetree.errors")
            .and_then(|m| m.getattr(kind.class()))
            .and_then(|c| c.downcast_into::<PyType>().map_err(PyErr::from));
        match class {
            Ok(class) => PyErr::from_type(class, message),
            // The package is broken: say what was meant all the same.
            Err(_) => PyRuntimeError::new_err(message),
        }
    })
}
