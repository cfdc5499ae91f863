//! The library's errors as Python exceptions: one class per kind of
//! [`tunnelscan::Error`], defined in `tunnelscan/errors.py` (where
//! `IoError` is also an `OSError`) under `TunnelscanError`, a `ValueError`.
//! [`err`] is the one mapping; the message is the library's.

use pyo3::PyErr;
use tunnelscan::Error;

pyo3::import_exception!(tunnelscan.errors, TunnelscanError);
pyo3::import_exception!(tunnelscan.errors, IoError);
pyo3::import_exception!(tunnelscan.errors, ParseError);
pyo3::import_exception!(tunnelscan.errors, InvalidParameterError);
pyo3::import_exception!(tunnelscan.errors, StationOutOfRangeError);
pyo3::import_exception!(tunnelscan.errors, OutsideAlignmentError);
pyo3::import_exception!(tunnelscan.errors, DegenerateError);
pyo3::import_exception!(tunnelscan.errors, NoConvergenceError);
pyo3::import_exception!(tunnelscan.errors, LasError);

/// The exception of `e`'s kind with the library's message.
pub(crate) fn err(e: Error) -> PyErr {
    let message = e.to_string();
    raise(&e, message)
}

/// The exception of `e`'s kind with the library's message after `context`
/// (the input the library did not know it was reading).
pub(crate) fn err_in(e: Error, context: impl std::fmt::Display) -> PyErr {
    let message = format!("{context}: {e}");
    raise(&e, message)
}

/// A workflow's error (what [`tunnelscan::pipeline::run`] returns: the
/// chain of what it was doing down to the library's error) as the exception
/// of the library error's kind (the first in the chain; a project file's own
/// value without one is an `InvalidParameterError`), with the whole chain as
/// its message.
pub(crate) fn err_chain(e: &anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    match tunnelscan::pipeline::cause(e) {
        Some(kind) => raise(kind, message),
        None => InvalidParameterError::new_err(message),
    }
}

/// [`Error::InvalidParameter`] as its exception: a check of the bindings'
/// own (an array's shape, matching lengths).
pub(crate) fn invalid(name: &str, value: impl std::fmt::Display, why: &str) -> PyErr {
    err(Error::invalid(name, value, why))
}

fn raise(e: &Error, message: String) -> PyErr {
    match e {
        Error::Io { .. } => IoError::new_err(message),
        Error::Parse { .. } => ParseError::new_err(message),
        Error::InvalidParameter { .. } => InvalidParameterError::new_err(message),
        Error::StationOutOfRange { .. } => StationOutOfRangeError::new_err(message),
        Error::OutsideAlignment { .. } => OutsideAlignmentError::new_err(message),
        Error::Degenerate(_) => DegenerateError::new_err(message),
        Error::NoConvergence { .. } => NoConvergenceError::new_err(message),
        Error::Las { .. } => LasError::new_err(message),
        // `Error` is `#[non_exhaustive]`: a kind added to the library is a
        // `TunnelscanError` until it has its class here.
        _ => TunnelscanError::new_err(message),
    }
}
