//! Borrowing numpy arrays as slices and handing results back as arrays.

use clothfold_core::Error;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::to_py;

/// A float64 array borrowed from Python: its shape and its C-contiguous data.
pub struct Borrowed<'py> {
    array: PyReadonlyArrayDyn<'py, f64>,
    shape: Vec<usize>,
}

impl<'py> Borrowed<'py> {
    /// Borrows `obj`, which the Python wrappers have already made a C-contiguous float64 array.
    pub fn new(argument: &str, obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        let array = obj
            .cast::<PyArrayDyn<f64>>()
            .map_err(|_| to_py(Error::invalid(argument, "must be a float64 numpy array")))?
            .readonly();
        if !array.is_c_contiguous() {
            return Err(to_py(Error::invalid(argument, "must be C-contiguous")));
        }
        let shape = array.shape().to_vec();
        Ok(Borrowed { array, shape })
    }

    /// The values in C order.
    pub fn data(&self) -> &[f64] {
        self.array
            .as_slice()
            .expect("checked contiguous in Borrowed::new")
    }

    /// The extents.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }
}

/// A count passed from Python as a plain int: negative values are an argument error.
pub fn count(argument: &str, value: i64) -> PyResult<usize> {
    usize::try_from(value).map_err(|_| {
        to_py(Error::invalid(
            argument,
            format!("must be >= 0, got {value}"),
        ))
    })
}
