//! Error types: configuration errors ([`Error`]) and rejected samples ([`BadData`]).

use core::fmt;

/// A configuration value is invalid.
///
/// The payload names the offending field exactly as it is spelled in the
/// configuration struct ([`crate::RlsConfig`] or [`crate::FilterConfig`], plus
/// `"ts"` for the sample period), e.g. `Error::NonPositive("gamma0")`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// A value that must be strictly positive (e.g. `gamma0` = Gamma(0),
    /// `rate_limit` = thetadot_M, `covariance_bound` = rho_M, `ts`) is `<= 0`.
    NonPositive(&'static str),
    /// A value that must be non-negative (`forgetting` = alpha,
    /// `normalization` = nu) is `< 0`.
    Negative(&'static str),
    /// A value is NaN or infinite (or a derived quantity, such as the discretized
    /// filter or the norm of thetadot_M, is not finite).
    NonFinite(&'static str),
    /// The parameter box is empty or degenerate: some `theta_min[i] >= theta_max[i]`.
    /// Always reported as `EmptyBox("theta_max")`.
    EmptyBox(&'static str),
    /// The initial estimate theta_hat(0) (`theta0`) lies outside
    /// `[theta_min, theta_max]`.
    InitialOutsideBox(&'static str),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonPositive(field) => write!(f, "`{field}` must be strictly positive"),
            Error::Negative(field) => write!(f, "`{field}` must not be negative"),
            Error::NonFinite(field) => write!(f, "`{field}` must be finite"),
            Error::EmptyBox(field) => {
                write!(
                    f,
                    "`{field}` must be strictly greater than `theta_min` in every component"
                )
            }
            Error::InitialOutsideBox(field) => {
                write!(f, "`{field}` must lie inside [theta_min, theta_max]")
            }
        }
    }
}

impl core::error::Error for Error {}

/// A sample was rejected by [`crate::Rls::update`].
///
/// On rejection the estimate theta_hat and the covariance Gamma are left
/// untouched and the reported rate thetadot_hat ([`crate::Rls::rate`]) is zero.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum BadData {
    /// The filtered regressor phi_f contains NaN or an infinity.
    NonFiniteRegressor,
    /// The filtered output y_f is NaN or infinite.
    NonFiniteOutput,
    /// The inputs were finite but the computed update (prediction error eps,
    /// thetadot_hat or Gamma) was not, e.g. because of overflow.
    NonFiniteUpdate,
}

impl fmt::Display for BadData {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BadData::NonFiniteRegressor => "regressor is not finite",
            BadData::NonFiniteOutput => "output is not finite",
            BadData::NonFiniteUpdate => "computed update is not finite",
        })
    }
}

impl core::error::Error for BadData {}
