//! Filtered-regression recursive least squares for adaptive robust control
//! (docs/model.md sections 5 and 7).
//!
//! `#![no_std]`, no allocator, fixed-size [`nalgebra`] types, generic over the
//! scalar `T: RealField + Copy` (one code path for `f32` firmware and `f64`
//! analysis) and over the number of parameters `P`. Configuration
//! ([`FilterConfig`], [`RlsConfig`]) is kept separate from state
//! ([`FilterState`], the estimate inside [`Rls`]).
//!
//! # Pieces
//!
//! * [`RegressorFilter`]: the third-order filter
//!   `H_f(s) = w_f^2 p_f / ((s + p_f)(s^2 + 2 zeta w_f s + w_f^2))` (unity DC
//!   gain), discretized once, exactly for inputs that are linear between samples
//!   (first-order hold). Its [`FilterState`]
//!   exposes `H_f[u]`, `s H_f[u]` and `s^2 H_f[u]` ([`FilterState::value`],
//!   [`FilterState::d1`], [`FilterState::d2`]), so filtered derivatives are
//!   available without numerical differentiation: `H_f[M xdd] = M d2` of the
//!   filter driven by `x`, `H_f[pLdot] = d1` of the filter driven by `pL`.
//! * [`Rls`]: for `y_f = phi_f^T theta`,
//!   ```text
//!   eps          = phi_f^T theta_hat - y_f
//!   tau          = -phi_f eps / (1 + nu phi_f^T Gamma phi_f)
//!   thetadot_hat = sat(Proj(Gamma tau)),   sat(v) = v min(1, ||thetadot_M|| / ||v||)
//!   Gammadot     = alpha Gamma - Gamma phi_f phi_f^T Gamma / (1 + nu phi_f^T Gamma phi_f)
//!                  if lambda_max(Gamma) <= rho_M and ||Proj(Gamma tau)|| <= ||thetadot_M||, else 0
//!   ```
//!   `Proj` zeroes the components of an update that point out of the box
//!   `[theta_min, theta_max]` from a component already on its bound.
//!
//! # Choices
//!
//! * **lambda_max bound.** `lambda_max(Gamma)` is replaced by the cheap upper
//!   bound `min(trace(Gamma), max_i sum_j |Gamma_ij|)` (trace and Gershgorin;
//!   both are upper bounds for a symmetric positive semidefinite matrix, and
//!   the Gershgorin bound is exact for a diagonal Gamma). Because the bound is
//!   at least lambda_max, Gamma freezes no later than with the exact
//!   eigenvalue, and `lambda_max(Gamma) <= max(rho_M (1 + alpha Ts), max gamma0)`
//!   always holds.
//! * **Discretization of the estimator.** Forward Euler at `Ts`:
//!   `theta_hat += Ts thetadot_hat`, then each component is clamped into the box
//!   so the bound holds exactly; `Gamma += Ts Gammadot`, computed on and
//!   above the diagonal and mirrored, so it stays exactly symmetric (the
//!   lower entries, `a Gamma_ji - (g_j g_i) c`, would round to the same bits). Gammadot and
//!   thetadot_hat are evaluated at the old estimate and covariance.
//! * **PD guard.** Written out, the Euler covariance step is
//!   `Gamma+ = (1 + alpha Ts) Gamma - c g g^T` with `g = Gamma phi_f` and
//!   `c = Ts / (1 + nu phi_f^T Gamma phi_f)`. `c` is capped at
//!   `kappa (1 + alpha Ts) / (g^T (Gamma - delta tr(Gamma) I)^-1 g)` with
//!   `kappa = 1/2` and `delta = 128 eps_T` (`eps_T` the machine epsilon of `T`:
//!   2.8e-14 for `f64`, 1.5e-5 for `f32`), computed with a `P x P` Cholesky
//!   factorization (0 if it fails). This guarantees
//!   `Gamma+ - delta tr(Gamma+) I >= (1 - kappa)(1 + alpha Ts)(Gamma - delta tr(Gamma) I)`,
//!   so Gamma stays positive definite with condition number below about
//!   `1 / delta` - in floating point, not just in exact arithmetic - however
//!   large or ill-scaled phi_f is. Without the floor an exact RLS covariance
//!   driven by regressors of very different sizes would become numerically
//!   indefinite. The cap is inactive in normal operation: with `nu >= 2 Ts`
//!   (project defaults `nu = 0.1`, `Ts = 1 ms`) the plain Euler step satisfies
//!   `c phi_f^T Gamma phi_f < Ts / nu <= 1/2`, and it only binds once Gamma's
//!   condition number approaches `1/delta`. A `gamma0` whose smallest entry is
//!   below `delta * sum(gamma0)` never gets its covariance decreased.
//! * **Overflow.** The regressor is scaled by `s = max(1, max_i |phi_i|)`
//!   before any product is formed and all formulas are evaluated with the
//!   powers of `s` cancelled analytically; the rate limit is applied to
//!   `Proj(Gamma tau) / max_i |.|` so neither its norm nor the scale factor
//!   can overflow. When `Gamma tau` itself is beyond the range of `T` (e.g.
//!   `nu = 0` with a huge regressor) only its direction is used and the rate
//!   is saturated. Regressors and outputs up to the largest finite value are
//!   therefore processed. The only finite input that is rejected (as
//!   [`BadData::NonFiniteUpdate`], leaving the state untouched) is one whose
//!   prediction error `phi_f^T theta_hat - y_f` overflows. No division by zero
//!   is ever performed.
//! * **Filter discretization.** Exact first-order hold (input linear between
//!   samples; identical to the exact ZOH for constant inputs) via a `no_std`
//!   scaling-and-squaring Taylor matrix exponential ([`expm`]) of the balanced,
//!   augmented `A Ts`, computed once in [`RegressorFilter::new`]. The ZOH part
//!   of the input vector is `Bd = -(Ad - I) e1` (exact because `A^-1 B = -e1`),
//!   which makes the DC gain `C (I - Ad)^-1 Bd` exactly 1 and `[u, 0, 0]` an
//!   exact rest state. The first-order hold (rather than ZOH) keeps the
//!   second-derivative state consistent with `H_f` of the analytic second
//!   derivative; the state after `step(u[k])` refers to sample `k`. Start a
//!   controller without a filter transient with [`FilterState::at_rest`] (or
//!   [`RegressorFilter::steady_state`]), which also records `u` as the previous
//!   input sample.
//!
//! # Example: mass-spring-damper
//!
//! Estimate `theta = [m, c, k]` of `m xdd + c xd + k x = F` from the filtered
//! position (and its filtered derivatives) and the filtered force:
//! `H_f[F] = [s^2 H_f[x], s H_f[x], H_f[x]] . [m, c, k]`.
//!
//! ```
//! use nalgebra::Vector3;
//! use rlse::{FilterConfig, FilterState, RegressorFilter, Rls, RlsConfig};
//!
//! let ts = 1e-3;
//! let (m, c, k) = (2.0, 8.0, 150.0);
//! let filter = RegressorFilter::new(FilterConfig::<f64>::paper(), ts)?;
//! let mut rls = Rls::new(RlsConfig {
//!     gamma0: Vector3::new(100.0, 100.0, 100.0),
//!     forgetting: 0.1,
//!     normalization: 0.1,
//!     rate_limit: Vector3::new(10.0, 10.0, 100.0),
//!     covariance_bound: 1000.0,
//!     theta_min: Vector3::new(0.1, 0.0, 0.0),
//!     theta_max: Vector3::new(10.0, 50.0, 500.0),
//!     theta0: Vector3::new(1.0, 1.0, 100.0),
//!     ts,
//! })?;
//!
//! let force = |t: f64| {
//!     let w = 2.0 * core::f64::consts::PI;
//!     20.0 * (w * 0.7 * t).sin() + 10.0 * (w * 3.1 * t).sin()
//! };
//! // Plant integrated with RK4; filters fed with the samples of x and F.
//! let accel = |t: f64, x: f64, v: f64| (force(t) - c * v - k * x) / m;
//! let (mut x, mut v) = (0.0, 0.0);
//! let (mut fx, mut ff) = (FilterState::at_rest(x), FilterState::at_rest(force(0.0)));
//! for n in 0..20_000 {
//!     let t = n as f64 * ts;
//!     filter.step(&mut fx, x);
//!     filter.step(&mut ff, force(t));
//!     let phi = Vector3::new(fx.d2(), fx.d1(), fx.value());
//!     rls.update(&phi, ff.value()).expect("finite data");
//!
//!     let (h, th) = (ts, ts / 2.0);
//!     let (k1x, k1v) = (v, accel(t, x, v));
//!     let (k2x, k2v) = (v + th * k1v, accel(t + th, x + th * k1x, v + th * k1v));
//!     let (k3x, k3v) = (v + th * k2v, accel(t + th, x + th * k2x, v + th * k2v));
//!     let (k4x, k4v) = (v + h * k3v, accel(t + h, x + h * k3x, v + h * k3v));
//!     x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
//!     v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
//! }
//! let est = rls.estimate();
//! for (e, truth) in est.iter().zip([m, c, k]) {
//!     assert!(((e - truth) / truth).abs() < 0.01, "{est} vs [{m}, {c}, {k}]");
//! }
//! # Ok::<(), rlse::Error>(())
//! ```
//!
//! ## Feature `serde`
//! Optional (off by default; no_std and no allocator either way):
//! `Serialize` and `Deserialize` for [`RlsConfig`] and [`FilterConfig`].
//! Files use the Rust field names, vectors are lists; an unknown (e.g.
//! misspelt) field is an error naming it. Values are read as written: check them with
//! the type's `validate()` (the constructors do).
#![no_std]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod error;
pub mod estimator;
pub mod expm;
pub mod filter;

pub use error::{BadData, Error};
pub use estimator::{Rls, RlsConfig, Step};
pub use filter::{FilterConfig, FilterState, RegressorFilter};
