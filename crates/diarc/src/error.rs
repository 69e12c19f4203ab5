//! Typed configuration errors.

use core::fmt;

/// A configuration value that cannot describe a working controller.
///
/// Every variant names the offending field as it is spelled in the
/// configuration struct, e.g. `Error::NonPositive("k_p")`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// The field must be strictly positive (a gain, a bound, `ts`).
    NonPositive(&'static str),
    /// The field must not be negative (`beta`, `k_sigma`, `h1`, `h2`).
    Negative(&'static str),
    /// The field is NaN or infinite.
    NonFinite(&'static str),
    /// The field lies outside the range it must lie in (e.g. too many
    /// components, an empty interval, a limit outside the valve's range).
    OutOfRange(&'static str),
    /// The nominal plant model ([`pneu_model::PlantModel`]) is invalid.
    Model(pneu_model::Error),
    /// An estimator or filter configuration is invalid; `config` names it
    /// (`"theta1"`, `"theta2"` or `"filter"`), `error` the field inside.
    Estimator {
        /// Which configuration: `"theta1"`, `"theta2"` or `"filter"`.
        config: &'static str,
        /// The error reported by `rlse`.
        error: rlse::Error,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonPositive(n) => write!(f, "`{n}` must be positive"),
            Error::Negative(n) => write!(f, "`{n}` must not be negative"),
            Error::NonFinite(n) => write!(f, "`{n}` must be finite"),
            Error::OutOfRange(n) => write!(f, "`{n}` is out of range"),
            Error::Model(e) => write!(f, "plant model: {e}"),
            Error::Estimator { config, error } => write!(f, "`{config}`: {error}"),
        }
    }
}

impl core::error::Error for Error {}

impl From<pneu_model::Error> for Error {
    fn from(e: pneu_model::Error) -> Self {
        Error::Model(e)
    }
}

/// Field checks shared by the `validate()` functions of this crate.
pub(crate) mod check {
    use super::Error;
    use nalgebra::{RealField, SVector};

    use pneu_model::error::check as model;

    /// The field checks are pneu-model's; only the error type differs.
    fn field(e: pneu_model::Error) -> Error {
        match e {
            pneu_model::Error::NonPositive(n) => Error::NonPositive(n),
            pneu_model::Error::Negative(n) => Error::Negative(n),
            pneu_model::Error::NonFinite(n) => Error::NonFinite(n),
            pneu_model::Error::OutOfRange(n) => Error::OutOfRange(n),
            other => Error::Model(other),
        }
    }

    pub fn finite<T: RealField + Copy>(v: T, name: &'static str) -> Result<(), Error> {
        model::finite(v, name).map_err(field)
    }

    pub fn positive<T: RealField + Copy>(v: T, name: &'static str) -> Result<(), Error> {
        model::positive(v, name).map_err(field)
    }

    pub fn non_negative<T: RealField + Copy>(v: T, name: &'static str) -> Result<(), Error> {
        model::non_negative(v, name).map_err(field)
    }

    pub fn all_finite<T: RealField + Copy, const N: usize>(
        v: &SVector<T, N>,
        name: &'static str,
    ) -> Result<(), Error> {
        v.iter().try_for_each(|x| finite(*x, name))
    }

    pub fn all_positive<T: RealField + Copy, const N: usize>(
        v: &SVector<T, N>,
        name: &'static str,
    ) -> Result<(), Error> {
        all_finite(v, name)?;
        v.iter().try_for_each(|x| positive(*x, name))
    }

    pub fn all_non_negative<T: RealField + Copy, const N: usize>(
        v: &SVector<T, N>,
        name: &'static str,
    ) -> Result<(), Error> {
        all_finite(v, name)?;
        v.iter().try_for_each(|x| non_negative(*x, name))
    }
}
