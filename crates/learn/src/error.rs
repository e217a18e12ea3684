//! The one error type of this crate.
//!
//! Every constructor validates its parameters and every run-time call validates its
//! arguments before it changes any state, so a bad value is reported here instead of
//! panicking or silently corrupting a weight table. Each variant names the offending
//! parameter or argument (for example `inputs[2].resolution` or `target[0]`).

use thiserror::Error;

/// What went wrong, naming the parameter or argument at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LearnError {
    /// A configuration parameter is out of its allowed range.
    #[error("invalid parameter `{parameter}`: {reason}")]
    InvalidParameter {
        /// Path of the parameter, e.g. `inputs[1].min` or `lambda`.
        parameter: String,
        /// What the parameter must satisfy.
        reason: String,
    },
    /// A slice argument has the wrong number of elements.
    #[error("argument `{argument}` has length {actual}, expected {expected}")]
    WrongLength {
        /// Name of the argument, e.g. `x` or `out`.
        argument: &'static str,
        /// Length this object needs.
        expected: usize,
        /// Length that was passed.
        actual: usize,
    },
    /// A run-time value is NaN or infinite.
    #[error("argument `{argument}[{index}]` is {value}, not a finite number")]
    NotFinite {
        /// Name of the argument, e.g. `x`, `target`, `r`.
        argument: &'static str,
        /// Index within the argument (0 for scalars).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A learning step would turn a weight into NaN or infinity (for example an
    /// enormous learning rate); nothing was written.
    #[error("update would make weight {weight} non-finite; the table was left unchanged")]
    WeightOverflow {
        /// Index of the weight in `Cmac::weights()`.
        weight: usize,
    },
}

impl LearnError {
    pub(crate) fn invalid(parameter: impl Into<String>, reason: impl Into<String>) -> Self {
        LearnError::InvalidParameter {
            parameter: parameter.into(),
            reason: reason.into(),
        }
    }
}

/// Check that a slice has the expected length.
pub(crate) fn check_len(
    argument: &'static str,
    actual: usize,
    expected: usize,
) -> Result<(), LearnError> {
    if actual == expected {
        Ok(())
    } else {
        Err(LearnError::WrongLength {
            argument,
            expected,
            actual,
        })
    }
}

/// Check that every element of a slice is finite.
pub(crate) fn check_finite(argument: &'static str, values: &[f64]) -> Result<(), LearnError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(LearnError::NotFinite {
            argument,
            index,
            value: values[index],
        }),
    }
}

/// Check that a scalar is finite.
pub(crate) fn check_finite_scalar(argument: &'static str, value: f64) -> Result<(), LearnError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(LearnError::NotFinite {
            argument,
            index: 0,
            value,
        })
    }
}
