//! Input checks shared by every module: lengths, finiteness, conversion of flat slices to points.

use nalgebra::Point3;

use crate::error::{Error, Result};

/// Checks that every value of `values` is finite.
pub fn finite(argument: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            argument: argument.to_owned(),
            index,
        }),
        None => Ok(()),
    }
}

/// Checks that `shape` is exactly `expected`; `None` in `expected` matches any extent.
/// `label` spells the expected shape for the message, e.g. `"(K, 3)"`.
pub fn shape(
    argument: &str,
    shape: &[usize],
    expected: &[Option<usize>],
    label: &str,
) -> Result<()> {
    let ok = shape.len() == expected.len()
        && shape
            .iter()
            .zip(expected)
            .all(|(s, e)| e.is_none_or(|e| e == *s));
    if ok {
        Ok(())
    } else {
        Err(Error::shape(argument, label, format_shape(shape)))
    }
}

/// Formats a shape the way numpy prints it: `(3,)`, `(28, 3)`.
pub fn format_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// The most values (elements of one output array) any call may ask the core to allocate:
/// 2^27 float64s, 1 GiB. Larger requests are refused before allocation.
pub const MAX_ELEMENTS: usize = 1 << 27;

/// The most ICP starts one registration may ask for.
pub const MAX_RESTARTS: usize = 10_000;

/// The most transform updates one ICP start may make.
pub const MAX_ITERATIONS: usize = 1_000_000;

/// The most markers of a ring whose relabelings are listed (the listing is quadratic in it).
pub const MAX_RING: usize = 10_000;

/// Checks `value <= limit` for a count named `argument`.
pub fn at_most(argument: &str, value: usize, limit: usize) -> Result<usize> {
    if value > limit {
        return Err(Error::invalid(
            argument,
            format!("must be <= {limit}, got {value}"),
        ));
    }
    Ok(value)
}

/// Checks that `rows × cols` values fit in [`MAX_ELEMENTS`]; `argument` names the count that
/// sets `rows`.
pub fn elements(argument: &str, rows: usize, cols: usize) -> Result<usize> {
    match rows.checked_mul(cols.max(1)) {
        Some(n) if n <= MAX_ELEMENTS => Ok(n),
        _ => Err(Error::invalid(
            argument,
            format!("asks for {rows} x {cols} values, more than the limit of {MAX_ELEMENTS}"),
        )),
    }
}

/// Converts a flat C-order `(n, 3)` slice into points, checking length and finiteness.
pub fn points(argument: &str, flat: &[f64]) -> Result<Vec<Point3<f64>>> {
    if !flat.len().is_multiple_of(3) {
        return Err(Error::shape(
            argument,
            "(N, 3)",
            format!("{} values", flat.len()),
        ));
    }
    finite(argument, flat)?;
    Ok(flat
        .chunks_exact(3)
        .map(|c| Point3::new(c[0], c[1], c[2]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_reports_first_bad_index() {
        let err = finite("x", &[0.0, 1.0, f64::NAN, f64::INFINITY]).unwrap_err();
        assert_eq!(
            err,
            Error::NonFinite {
                argument: "x".into(),
                index: 2
            }
        );
    }

    #[test]
    fn shape_wildcards_and_message() {
        assert!(shape("a", &[28, 3], &[None, Some(3)], "(K, 3)").is_ok());
        let err = shape("a", &[28, 2], &[None, Some(3)], "(K, 3)").unwrap_err();
        assert_eq!(err.to_string(), "a: expected shape (K, 3), got (28, 2)");
        assert_eq!(format_shape(&[5]), "(5,)");
    }

    #[test]
    fn limits_refuse_before_allocation() {
        assert!(at_most("n", 5, 5).is_ok());
        assert_eq!(at_most("n", 6, 5).unwrap_err().argument(), "n");
        assert!(elements("n", 1 << 20, 85).is_ok());
        assert!(elements("n", usize::MAX, 2).is_err());
        assert!(elements("n", MAX_ELEMENTS + 1, 1).is_err());
    }

    #[test]
    fn points_checks_length() {
        assert!(points("p", &[1.0, 2.0]).is_err());
        assert_eq!(points("p", &[1.0, 2.0, 3.0]).unwrap().len(), 1);
    }
}

/// A borrowed n-dimensional float64 array in C order, as the bindings hand it over: the data and
/// its shape. The checks below turn it into typed views with messages naming the argument.
#[derive(Debug, Clone, Copy)]
pub struct ArrayView<'a> {
    /// The values, C order.
    pub data: &'a [f64],
    /// The extents; their product is `data.len()`.
    pub shape: &'a [usize],
}

impl<'a> ArrayView<'a> {
    /// Wraps a flat slice and its shape.
    pub fn new(data: &'a [f64], shape: &'a [usize]) -> Self {
        ArrayView { data, shape }
    }

    /// An `(N, 3)` cloud of finite points with `N ≥ min_points`.
    pub fn cloud(&self, argument: &str, min_points: usize) -> Result<Vec<Point3<f64>>> {
        shape(argument, self.shape, &[None, Some(3)], "(N, 3)")?;
        if self.shape[0] < min_points {
            return Err(Error::invalid(
                argument,
                format!("needs at least {min_points} points, got {}", self.shape[0]),
            ));
        }
        points(argument, self.data)
    }

    /// An `(S, K, 3)` stack of finite clouds; returns the points (S·K of them) and `(S, K)`.
    pub fn clouds(&self, argument: &str) -> Result<(Vec<Point3<f64>>, usize, usize)> {
        shape(argument, self.shape, &[None, None, Some(3)], "(S, K, 3)")?;
        Ok((points(argument, self.data)?, self.shape[0], self.shape[1]))
    }
}
