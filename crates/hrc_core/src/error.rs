//! The one error type of the core. Every public function that touches user input returns
//! `Result<T, HrcError>`; the bindings map each variant to a Python exception class.

use thiserror::Error;

/// An error caused by the caller's input or by a numerical failure the caller must know of.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HrcError {
    /// An array or sequence has the wrong size or shape.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        what: String,
        expected: String,
        got: String,
    },
    /// A series or argument that must hold at least `min` elements holds none (or too few).
    #[error("{what} is empty or too short: expected at least {min} element(s), got {got}")]
    Empty {
        what: String,
        min: usize,
        got: usize,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what} must be finite, found {value} at index {index}")]
    NonFinite {
        what: String,
        index: usize,
        value: f64,
    },
    /// An argument outside its documented domain.
    #[error("invalid {what}: {reason}")]
    InvalidArgument { what: String, reason: String },
    /// A name (step pattern, label, plan, link, ...) that is not known.
    #[error("unknown {what} '{name}'; expected one of: {expected}")]
    Unknown {
        what: String,
        name: String,
        expected: String,
    },
    /// The problem, as posed, has no solution (e.g. no warping path reaches the end cell).
    #[error("infeasible: {0}")]
    Infeasible(String),
    /// A numerical procedure failed (divergence, singular system) despite valid input.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A robot description (URDF) that cannot be used.
    #[error("URDF error in {file}: {message}")]
    Urdf { file: String, message: String },
    /// A file that cannot be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
}

/// Shorthand for results of the core.
pub type Result<T> = std::result::Result<T, HrcError>;

impl HrcError {
    /// An [`HrcError::InvalidArgument`].
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        HrcError::InvalidArgument {
            what: what.into(),
            reason: reason.into(),
        }
    }

    /// An [`HrcError::Shape`].
    pub fn shape(what: impl Into<String>, expected: impl ToString, got: impl ToString) -> Self {
        HrcError::Shape {
            what: what.into(),
            expected: expected.to_string(),
            got: got.to_string(),
        }
    }

    /// An [`HrcError::Unknown`] listing the accepted names.
    pub fn unknown(what: impl Into<String>, name: impl Into<String>, expected: &[&str]) -> Self {
        HrcError::Unknown {
            what: what.into(),
            name: name.into(),
            expected: expected.join(", "),
        }
    }
}

/// Most values one array of the core or the bindings may hold (2²⁸ floats, 2 GiB): a larger
/// request is an error rather than an allocation that aborts the process.
pub const MAX_ELEMENTS: usize = 1 << 28;

/// `a · b` if it is at most [`MAX_ELEMENTS`], else an error naming `what`.
pub fn checked_size(what: &str, a: usize, b: usize) -> Result<usize> {
    match a.checked_mul(b) {
        Some(n) if n <= MAX_ELEMENTS => Ok(n),
        _ => Err(HrcError::invalid(
            what,
            format!(
                "{a} × {b} elements is more than the limit of {MAX_ELEMENTS} (2 GiB of floats)"
            ),
        )),
    }
}

/// Fails with [`HrcError::NonFinite`] on the first NaN or infinity in `values`.
pub fn ensure_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(HrcError::NonFinite {
            what: what.to_string(),
            index,
            value: values[index],
        }),
    }
}

/// Fails with [`HrcError::Empty`] when `len < min`.
pub fn ensure_len(what: &str, len: usize, min: usize) -> Result<()> {
    if len < min {
        Err(HrcError::Empty {
            what: what.to_string(),
            min,
            got: len,
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_check_names_the_first_bad_index() {
        let err = ensure_finite("query", &[1.0, f64::NAN, f64::INFINITY]).unwrap_err();
        assert!(matches!(err, HrcError::NonFinite { index: 1, .. }));
        assert!(err.to_string().contains("index 1"));
        assert!(ensure_finite("q", &[0.0, -1.0]).is_ok());
    }

    #[test]
    fn length_check() {
        assert!(ensure_len("series", 0, 1).is_err());
        assert!(ensure_len("series", 1, 1).is_ok());
    }
}
