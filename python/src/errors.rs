//! The exceptions: bad input (the command line's exit 2), a failed run (its
//! exit 1), and a controller's refused sample.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

create_exception!(
    _native,
    InputError,
    PyValueError,
    "Bad input: the command line's `FILE:LINE: key` message (its exit code 2)."
);
create_exception!(
    _native,
    RunError,
    PyRuntimeError,
    "A failed run: diverged, not finite or stopped, naming when, where and why (exit code 1)."
);
create_exception!(
    _native,
    ControlFault,
    PyRuntimeError,
    "A controller refused a sample (a measurement, reference or period that is not finite, or \
     an overflow); its state is left as it was."
);
