//! Recursive least squares with projection, rate limit and covariance bound
//! (docs/model.md §5.2).

use nalgebra::{convert, RealField, SMatrix, SVector};

use crate::error::{BadData, Error};

/// Fraction of the admissible covariance decrease that one step may use
/// (kappa in the crate docs): `Gamma(k+1) - floor >= (1 - kappa) (1 + alpha Ts) (Gamma(k) - floor)`.
const KAPPA: f64 = 0.5;

/// Relative covariance floor in units of the machine epsilon of `T`:
/// `Gamma >= delta * trace(Gamma) * I` with `delta = FLOOR_EPS * eps`.
const FLOOR_EPS: f64 = 128.0;

/// Configuration of an [`Rls`] estimator for `P` parameters.
///
/// All vectors are per parameter. The configuration is validated by
/// [`RlsConfig::validate`] (called by [`Rls::new`]) and is immutable afterwards.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            serialize = "T: nalgebra::Scalar + serde::Serialize",
            deserialize = "T: nalgebra::Scalar + serde::Deserialize<'de>"
        )
    )
)]
pub struct RlsConfig<T, const P: usize> {
    /// Diagonal of the initial covariance (adaptation gain) Gamma(0); each `> 0`.
    pub gamma0: SVector<T, P>,
    /// Forgetting factor alpha in `Gammadot = alpha Gamma - ...` (1/s, `>= 0`).
    pub forgetting: T,
    /// Normalization nu in `1 + nu phi_f^T Gamma phi_f` (`>= 0`).
    pub normalization: T,
    /// Rate limit thetadot_M; only its Euclidean norm `||thetadot_M||` is used
    /// (each entry `> 0`).
    pub rate_limit: SVector<T, P>,
    /// Covariance bound rho_M: Gamma is frozen while (an upper bound of)
    /// lambda_max(Gamma) exceeds it (`> 0`).
    pub covariance_bound: T,
    /// Lower corner theta_min of the parameter box.
    pub theta_min: SVector<T, P>,
    /// Upper corner theta_max of the parameter box (`theta_min < theta_max`).
    pub theta_max: SVector<T, P>,
    /// Initial estimate theta_hat(0), inside the box.
    pub theta0: SVector<T, P>,
    /// Sample period Ts in s (`> 0`).
    pub ts: T,
}

fn finite_vec<T: RealField + Copy, const P: usize>(
    v: &SVector<T, P>,
    field: &'static str,
) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite(field))
    }
}

fn finite<T: RealField + Copy>(v: T, field: &'static str) -> Result<(), Error> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite(field))
    }
}

impl<T: RealField + Copy, const P: usize> RlsConfig<T, P> {
    /// Checks the configuration.
    ///
    /// Errors name the field: `NonFinite(f)` for NaN/inf anywhere;
    /// `NonPositive("gamma0" | "rate_limit" | "covariance_bound" | "ts")`;
    /// `Negative("forgetting" | "normalization")`;
    /// `EmptyBox("theta_max")` if any `theta_min[i] >= theta_max[i]`;
    /// `InitialOutsideBox("theta0")`. Fields are checked in declaration order.
    pub fn validate(&self) -> Result<(), Error> {
        let zero = T::zero();
        finite_vec(&self.gamma0, "gamma0")?;
        if self.gamma0.iter().any(|g| *g <= zero) {
            return Err(Error::NonPositive("gamma0"));
        }
        finite(self.forgetting, "forgetting")?;
        if self.forgetting < zero {
            return Err(Error::Negative("forgetting"));
        }
        finite(self.normalization, "normalization")?;
        if self.normalization < zero {
            return Err(Error::Negative("normalization"));
        }
        finite_vec(&self.rate_limit, "rate_limit")?;
        if self.rate_limit.iter().any(|r| *r <= zero) {
            return Err(Error::NonPositive("rate_limit"));
        }
        match safe_norm(&self.rate_limit) {
            Some(n) if n > zero => {}
            _ => return Err(Error::NonFinite("rate_limit")),
        }
        finite(self.covariance_bound, "covariance_bound")?;
        if self.covariance_bound <= zero {
            return Err(Error::NonPositive("covariance_bound"));
        }
        finite_vec(&self.theta_min, "theta_min")?;
        finite_vec(&self.theta_max, "theta_max")?;
        if self
            .theta_min
            .iter()
            .zip(self.theta_max.iter())
            .any(|(lo, hi)| lo >= hi)
        {
            return Err(Error::EmptyBox("theta_max"));
        }
        finite_vec(&self.theta0, "theta0")?;
        if !in_box(&self.theta0, &self.theta_min, &self.theta_max) {
            return Err(Error::InitialOutsideBox("theta0"));
        }
        finite(self.ts, "ts")?;
        if self.ts <= zero {
            return Err(Error::NonPositive("ts"));
        }
        Ok(())
    }
}

/// Outcome of one accepted [`Rls::update`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Step<T> {
    /// Prediction error eps = phi_f^T theta_hat - y_f, with theta_hat before the update.
    pub prediction_error: T,
    /// `true` if Gammadot was set to zero this step because the lambda_max
    /// bound exceeded rho_M or the rate limit was active.
    pub covariance_frozen: bool,
    /// `true` if `||Proj(Gamma tau)|| > ||thetadot_M||`, i.e. sat(.) scaled the rate down.
    pub rate_saturated: bool,
}

/// Recursive least-squares estimator with box projection, rate limit and
/// covariance bound (docs/model.md §5.2) for `P` parameters.
///
/// Holds the validated [`RlsConfig`] and the state: estimate theta_hat,
/// covariance Gamma and the last applied rate thetadot_hat. See the crate docs
/// for the equations and the discretization.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Rls<T, const P: usize> {
    cfg: RlsConfig<T, P>,
    /// ||thetadot_M||
    rate_limit_norm: T,
    /// ||thetadot_M|| / (2 sqrt(P)): a rate whose largest component is at
    /// most this cannot exceed the limit (exact shortcut of sat(.)).
    unsaturated_below: T,
    /// delta (relative covariance floor)
    floor: T,
    /// `1 + alpha Ts`, the covariance's growth over one sample.
    growth: T,
    theta: SVector<T, P>,
    gamma: SMatrix<T, P, P>,
    rate: SVector<T, P>,
}

impl<T: RealField + Copy, const P: usize> Rls<T, P> {
    /// Validates `cfg` and initializes theta_hat = `theta0`,
    /// Gamma = diag(`gamma0`), thetadot_hat = 0.
    pub fn new(cfg: RlsConfig<T, P>) -> Result<Self, Error> {
        cfg.validate()?;
        let rate_limit_norm = match safe_norm(&cfg.rate_limit) {
            Some(n) if n > T::zero() => n,
            _ => return Err(Error::NonFinite("rate_limit")),
        };
        let floor = convert::<f64, T>(FLOOR_EPS) * machine_epsilon::<T>();
        let unsaturated_below =
            rate_limit_norm / (convert::<f64, T>(2.0) * convert::<f64, T>(P as f64).sqrt());
        Ok(Self {
            cfg,
            rate_limit_norm,
            unsaturated_below,
            growth: T::one() + cfg.forgetting * cfg.ts,
            floor,
            theta: cfg.theta0,
            gamma: SMatrix::from_diagonal(&cfg.gamma0),
            rate: SVector::zeros(),
        })
    }

    /// Processes one sample `y_f = phi_f^T theta + noise`.
    ///
    /// `phi` is the filtered regressor phi_f and `y` the filtered output y_f.
    /// On `Err` nothing but the rate changes: theta_hat and Gamma are untouched
    /// and [`Rls::rate`] is zero.
    pub fn update(&mut self, phi: &SVector<T, P>, y: T) -> Result<Step<T>, BadData> {
        self.rate = SVector::zeros();
        if !phi.iter().all(|v| v.is_finite()) {
            return Err(BadData::NonFiniteRegressor);
        }
        if !y.is_finite() {
            return Err(BadData::NonFiniteOutput);
        }
        let (theta, gamma, rate, step) = self.compute(phi, y).ok_or(BadData::NonFiniteUpdate)?;
        self.theta = theta;
        self.gamma = gamma;
        self.rate = rate;
        Ok(step)
    }

    /// One candidate update; `None` if anything is not finite or a
    /// denominator is not positive.
    #[allow(clippy::type_complexity)]
    fn compute(
        &self,
        phi: &SVector<T, P>,
        y: T,
    ) -> Option<(SVector<T, P>, SMatrix<T, P, P>, SVector<T, P>, Step<T>)> {
        let zero = T::zero();
        let one = T::one();
        let cfg = &self.cfg;
        let ts = cfg.ts;

        // Scale phi = s psi with s = max(1, max|phi_i|) so that nothing below
        // overflows for huge-but-finite regressors. Every formula is the
        // unscaled one with the powers of s cancelled:
        //   eps/s = psi^T theta - y/s,   1 + nu phi^T G phi = s^2 (1/s^2 + nu psi^T G psi),
        //   tau = -phi eps / (1 + nu phi^T G phi) = -psi (eps/s) / den,
        //   G phi phi^T G / (1 + nu phi^T G phi) = (G psi)(G psi)^T / den.
        // With s = 1 (every |phi_i| <= 1, the usual case: the regressors are
        // normalised) the divisions by s are exact and skipped.
        let amax = max_abs(phi);
        let (s, psi, r2, e_s) = if amax > one {
            let s = amax;
            let psi = phi / s;
            let r = one / s;
            (s, psi, r * r, psi.dot(&self.theta) - y / s)
        } else {
            (one, *phi, one, phi.dot(&self.theta) - y)
        };
        let eps = e_s * s;
        if !eps.is_finite() {
            return None;
        }
        let g = self.gamma * psi;
        let q = psi.dot(&g);
        // den = (1 + nu phi^T Gamma phi) / s^2; it underflows to 0 only for
        // nu * psi^T Gamma psi == 0 and a huge s.
        let den = r2 + cfg.normalization * q;
        if !(den.is_finite() && den >= zero) {
            return None;
        }
        // Gamma tau = -(Gamma psi) e_s / den = dir * (m_e / den) with the
        // multiplier -e_s / m_e in [-1, 1], so dir cannot overflow. If
        // m_e / den (or the product) overflows, or den underflowed to 0, the
        // update is "infinitely" large along dir: sat(.) then only needs the
        // direction (Proj depends only on the signs) and saturates.
        let (m_e, dir) = if e_s.abs() > one {
            (e_s.abs(), g * (-(e_s / e_s.abs())))
        } else {
            (one, g * (-e_s))
        };
        let mut unbounded = true;
        let mut proj = dir;
        if den > zero {
            let scaled = dir * (m_e / den);
            if scaled.iter().all(|v| v.is_finite()) {
                unbounded = false;
                proj = scaled;
            }
        }

        // Proj: zero components on a bound that point outward.
        for (((v, th), lo), hi) in proj
            .iter_mut()
            .zip(self.theta.iter())
            .zip(cfg.theta_min.iter())
            .zip(cfg.theta_max.iter())
        {
            if (*th >= *hi && *v > zero) || (*th <= *lo && *v < zero) {
                *v = zero;
            }
        }

        // sat, evaluated on proj / max|proj_i| so that neither the norm nor the
        // scale factor can overflow (proj may be tiny or huge).
        let m = max_abs(&proj);
        if !m.is_finite() {
            return None;
        }
        // ||proj|| = m * unit_norm with unit_norm in [1, sqrt(P)]: below
        // `unsaturated_below` (half of ||thetadot_M|| / sqrt(P)) the rate
        // cannot saturate and the norm is not needed.
        let (rate_saturated, rate) = if !unbounded && m <= self.unsaturated_below {
            (false, proj)
        } else {
            let (unit, unit_norm) = if m > zero {
                let u = proj / m;
                // in [1, sqrt(P)]; for one parameter u = +-1 exactly, so
                // the norm is 1 without the square root
                let n = if P == 1 {
                    one
                } else {
                    pneu_fpu::sqrt(u.norm_squared())
                };
                (u, n)
            } else {
                (SVector::zeros(), one)
            };
            let saturated = m > zero && (unbounded || m > self.rate_limit_norm / unit_norm);
            let rate = if saturated {
                unit * (self.rate_limit_norm / unit_norm)
            } else if unbounded {
                SVector::zeros()
            } else {
                proj
            };
            (saturated, rate)
        };

        // theta_hat += Ts thetadot_hat, then clamp into the box.
        let mut theta = self.theta + rate * ts;
        for ((t, lo), hi) in theta
            .iter_mut()
            .zip(cfg.theta_min.iter())
            .zip(cfg.theta_max.iter())
        {
            if *t < *lo {
                *t = *lo;
            } else if *t > *hi {
                *t = *hi;
            }
        }

        // Gamma
        // min(trace, Gershgorin) <= rho_M holds whenever the trace alone
        // does (Gamma is finite: a rejected update never reaches it), so the
        // row sums are only needed when the trace exceeds the bound.
        let trace = self.gamma.trace();
        let covariance_frozen = rate_saturated
            || (!(trace <= cfg.covariance_bound)
                && !(lambda_max_bound(&self.gamma) <= cfg.covariance_bound));
        let gamma = if covariance_frozen {
            self.gamma
        } else {
            let a = self.growth;
            let c = if g.iter().all(|v| v.is_zero()) {
                zero
            } else {
                let c_max = self.max_decrease(&g, a, trace);
                if den > zero {
                    // ts / den may overflow to +inf; then c_max (a
                    // comparison, not `min`: that is a libm call on the M4F)
                    let c_den = ts / den;
                    if c_den < c_max {
                        c_den
                    } else {
                        c_max
                    }
                } else {
                    c_max
                }
            };
            // a Gamma - c g g^T on and above the diagonal, mirrored: Gamma
            // is exactly symmetric, so the lower entries would round to
            // the same bits (g_i g_j = g_j g_i).
            let mut next = self.gamma;
            for j in 0..P {
                for i in 0..=j {
                    let v = self.gamma[(i, j)] * a - (g[i] * g[j]) * c;
                    next[(i, j)] = v;
                    next[(j, i)] = v;
                }
            }
            next
        };

        // theta is finite when rate is: the old estimate is, and the
        // clamp maps an overflow to the box. Gamma is symmetric: its
        // entries on and above the diagonal are all of them.
        let gamma_finite = (0..P).all(|j| (0..=j).all(|i| gamma[(i, j)].is_finite()));
        let ok = rate.iter().all(|v| v.is_finite()) && gamma_finite;
        if !ok {
            return None;
        }
        Some((
            theta,
            gamma,
            rate,
            Step {
                prediction_error: eps,
                covariance_frozen,
                rate_saturated,
            },
        ))
    }

    /// Largest admissible `c` in `a Gamma - c g g^T` (PD guard):
    /// `kappa * a / (g^T (Gamma - delta tr(Gamma) I)^-1 g)`, or 0 if
    /// `Gamma - delta tr(Gamma) I` is not (numerically) positive definite.
    /// `trace` is trace(Gamma).
    fn max_decrease(&self, g: &SVector<T, P>, a: T, trace: T) -> T {
        let zero = T::zero();
        // Gamma - delta tr(Gamma) I on the diagonal only: off it the
        // subtraction is of +0 (the shift is finite and >= 0), the identity.
        let mut shifted = self.gamma;
        let shift = self.floor * trace;
        for j in 0..P {
            shifted[(j, j)] = self.gamma[(j, j)] - shift;
        }
        // g^T S^-1 g from the LDL^T factorisation of S = shifted (no square
        // roots; S is positive definite iff every pivot d_j is positive):
        // L y = g, g^T S^-1 g = sum_j y_j^2 / d_j.
        let mut l = SMatrix::<T, P, P>::identity();
        let mut inv_d = SVector::<T, P>::zeros();
        let mut d = SVector::<T, P>::zeros();
        for j in 0..P {
            let mut dj = shifted[(j, j)];
            for k in 0..j {
                dj -= l[(j, k)] * l[(j, k)] * d[k];
            }
            if !(dj > zero && dj.is_finite()) {
                return zero;
            }
            d[j] = dj;
            inv_d[j] = T::one() / dj;
            for i in (j + 1)..P {
                let mut v = shifted[(i, j)];
                for k in 0..j {
                    v -= l[(i, k)] * l[(j, k)] * d[k];
                }
                l[(i, j)] = v * inv_d[j];
            }
        }
        let mut y = *g;
        let mut sden = zero;
        for i in 0..P {
            for k in 0..i {
                y[i] = y[i] - l[(i, k)] * y[k];
            }
            sden += y[i] * y[i] * inv_d[i];
        }
        if sden.is_finite() && sden > zero {
            let c = convert::<f64, T>(KAPPA) * a / sden;
            if c.is_finite() {
                c
            } else {
                zero
            }
        } else {
            zero
        }
    }

    /// Current estimate theta_hat.
    pub fn estimate(&self) -> &SVector<T, P> {
        &self.theta
    }

    /// Last applied rate thetadot_hat = sat(Proj(Gamma tau)) (before the final
    /// clamp into the box); zero after a rejected sample or [`Rls::hold`].
    pub fn rate(&self) -> &SVector<T, P> {
        &self.rate
    }

    /// Current covariance (adaptation gain) Gamma, symmetric positive definite.
    pub fn covariance(&self) -> &SMatrix<T, P, P> {
        &self.gamma
    }

    /// The validated configuration.
    pub fn config(&self) -> &RlsConfig<T, P> {
        &self.cfg
    }

    /// The Euclidean norm ||thetadot_M|| of the rate limit used by sat(.).
    pub fn rate_limit_norm(&self) -> T {
        self.rate_limit_norm
    }

    /// The cheap upper bound of lambda_max(Gamma) compared with rho_M:
    /// `min(trace(Gamma), max_i sum_j |Gamma_ij|)` (trace and Gershgorin).
    pub fn covariance_norm_bound(&self) -> T {
        lambda_max_bound(&self.gamma)
    }

    /// Skips a sample: theta_hat and Gamma are kept, thetadot_hat is set to zero
    /// (e.g. while the controller decides the data are not trustworthy).
    pub fn hold(&mut self) {
        self.rate = SVector::zeros();
    }

    /// Restores theta_hat(0) = `theta0`, Gamma(0) = diag(`gamma0`) and a zero rate.
    pub fn reset(&mut self) {
        self.theta = self.cfg.theta0;
        self.gamma = SMatrix::from_diagonal(&self.cfg.gamma0);
        self.rate = SVector::zeros();
    }
}

fn in_box<T: RealField + Copy, const P: usize>(
    v: &SVector<T, P>,
    lo: &SVector<T, P>,
    hi: &SVector<T, P>,
) -> bool {
    v.iter()
        .zip(lo.iter())
        .zip(hi.iter())
        .all(|((x, l), h)| l <= x && x <= h)
}

/// `max_i |v_i|` (0 for an empty vector).
fn max_abs<T: RealField + Copy, const P: usize>(v: &SVector<T, P>) -> T {
    v.iter()
        .fold(T::zero(), |m, x| if x.abs() > m { x.abs() } else { m })
}

/// Overflow-safe Euclidean norm; `None` if not finite.
pub(crate) fn safe_norm<T: RealField + Copy, const P: usize>(v: &SVector<T, P>) -> Option<T> {
    let m = max_abs(v);
    if !m.is_finite() {
        return None;
    }
    if m.is_zero() {
        return Some(m);
    }
    let n = m * (v / m).norm();
    if n.is_finite() {
        Some(n)
    } else {
        None
    }
}

/// `min(trace, Gershgorin)` upper bound of lambda_max for a symmetric PSD matrix.
fn lambda_max_bound<T: RealField + Copy, const P: usize>(m: &SMatrix<T, P, P>) -> T {
    let gersh = m
        .row_iter()
        .map(|r| r.iter().fold(T::zero(), |acc, v| acc + v.abs()))
        .fold(T::zero(), |acc, v| if v > acc { v } else { acc });
    let tr = m.trace();
    if tr < gersh {
        tr
    } else {
        gersh
    }
}

/// Unit roundoff-ish epsilon of `T` (the gap between 1 and the next
/// representable number), found by halving; bounded loop for exotic types.
fn machine_epsilon<T: RealField + Copy>() -> T {
    let one = T::one();
    let half: T = convert(0.5);
    let mut e = one;
    for _ in 0..256 {
        let h = e * half;
        if one + h == one {
            break;
        }
        e = h;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon() {
        assert_eq!(machine_epsilon::<f64>(), f64::EPSILON);
        assert_eq!(machine_epsilon::<f32>(), f32::EPSILON);
    }

    #[test]
    fn norm_is_overflow_safe() {
        let v = nalgebra::Vector3::new(3e300_f64, 4e300, 0.0);
        let n = safe_norm(&v).unwrap();
        assert!((n / 5e300 - 1.0).abs() < 1e-15);
        assert_eq!(safe_norm(&nalgebra::Vector3::<f64>::zeros()), Some(0.0));
    }

    #[test]
    fn bound_is_min_of_trace_and_gershgorin() {
        let m = nalgebra::Matrix2::new(2.0_f64, 1.0, 1.0, 2.0);
        assert_eq!(lambda_max_bound(&m), 3.0);
        let d = nalgebra::Matrix2::new(5.0_f64, 0.0, 0.0, 1.0);
        assert_eq!(lambda_max_bound(&d), 5.0);
    }
}
