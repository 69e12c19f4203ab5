//! Typed configuration errors.

use core::fmt;

/// A configuration value that cannot describe a physical rig.
///
/// Every variant names the offending field, e.g. `Error::NonPositive("mass")`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// The field must be strictly positive.
    NonPositive(&'static str),
    /// The field must not be negative.
    Negative(&'static str),
    /// The field is NaN or infinite.
    NonFinite(&'static str),
    /// A table's abscissae must increase strictly and its values must not decrease.
    NotMonotone(&'static str),
    /// A value lies outside the range it must lie in (e.g. a ratio outside (0, 1)).
    OutOfRange(&'static str),
    /// A table has too few or too many points.
    TableSize(&'static str),
    /// Two fields are inconsistent: `field` must not exceed `bound` (e.g.
    /// `Inconsistent { field: "coulomb", bound: "stiction" }`: the Coulomb
    /// friction above the static friction). Either field may be the one
    /// to change.
    Inconsistent {
        /// The field that must not exceed `bound`.
        field: &'static str,
        /// The field that bounds it.
        bound: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonPositive(n) => write!(f, "`{n}` must be positive"),
            Error::Negative(n) => write!(f, "`{n}` must not be negative"),
            Error::NonFinite(n) => write!(f, "`{n}` must be finite"),
            Error::NotMonotone(n) => write!(f, "`{n}` must be monotone"),
            Error::OutOfRange(n) => write!(f, "`{n}` is out of range"),
            Error::TableSize(n) => write!(f, "`{n}` has a bad number of points"),
            Error::Inconsistent { field, bound } => {
                write!(f, "`{field}` must not exceed `{bound}`")
            }
        }
    }
}

/// Check helpers shared by every `validate()` in this workspace.
pub mod check {
    use super::Error;
    use nalgebra::RealField;

    /// `v` must be finite and > 0.
    pub fn positive<T: RealField + Copy>(v: T, name: &'static str) -> Result<(), Error> {
        finite(v, name)?;
        if v > T::zero() {
            Ok(())
        } else {
            Err(Error::NonPositive(name))
        }
    }

    /// `v` must be finite and >= 0.
    pub fn non_negative<T: RealField + Copy>(v: T, name: &'static str) -> Result<(), Error> {
        finite(v, name)?;
        if v >= T::zero() {
            Ok(())
        } else {
            Err(Error::Negative(name))
        }
    }

    /// `v` must be finite.
    pub fn finite<T: RealField + Copy>(v: T, name: &'static str) -> Result<(), Error> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(Error::NonFinite(name))
        }
    }

    /// `v` must be finite and strictly inside `(lo, hi)`.
    pub fn inside<T: RealField + Copy>(
        v: T,
        lo: T,
        hi: T,
        name: &'static str,
    ) -> Result<(), Error> {
        finite(v, name)?;
        if v > lo && v < hi {
            Ok(())
        } else {
            Err(Error::OutOfRange(name))
        }
    }
}
