//! The third-order regressor filter H_f (docs/model.md §5.1).
//!
//! ```text
//!              w_f^2 p_f                             a0
//! H_f(s) = ------------------------------- = ---------------------------
//!          (s + p_f)(s^2 + 2 zeta w_f s + w_f^2)   s^3 + a2 s^2 + a1 s + a0
//! ```
//!
//! with `a0 = p_f w_f^2`, `a1 = w_f^2 + 2 zeta w_f p_f`, `a2 = p_f + 2 zeta w_f`
//! (unity DC gain). The filter is realized in *derivative coordinates*
//! `x = [H_f[u], s H_f[u], s^2 H_f[u]]`, i.e. the controllable canonical form
//! `z''' = -a2 z'' - a1 z' - a0 z + u` with the states scaled by `a0`:
//!
//! ```text
//! x' = A x + B u,   A = [[0, 1, 0], [0, 0, 1], [-a0, -a1, -a2]],   B = [0, 0, a0]^T
//! ```
//!
//! so the filtered first and second derivatives of the input are states and come
//! out without numerical differentiation: `H_f[M xdd] = M * d2()` and
//! `H_f[pLdot] = d1()` of the filter driven by `pL`.
//!
//! Discretization is exact for an input that is linear between samples
//! (first-order / triangle hold; for a constant input this is the same as the
//! exact zero-order hold). Because `A^-1 B = -e1`, the ZOH input vector is
//! `Bd = A^-1 (Ad - I) B = -(Ad - I) e1`, so the update can be written in the
//! increment form
//!
//! ```text
//! x[k+1] = x[k] + E (x[k] - u[k] e1) + B1 (u[k+1] - u[k]),   E = e^{A Ts} - I,
//! B1 = (1/Ts) integral_0^Ts e^{A (Ts - t)} t dt B.
//! ```
//!
//! `E` and `B1` are computed once by [`crate::expm::expm_minus_identity`] of an
//! augmented, frequency-balanced `5 x 5` matrix. Consequences:
//! * the DC gain `C (I - Ad)^-1 (B0 + B1) = e1^T E^-1 E e1` is 1 by
//!   construction (exactly, up to the rounding of the check itself);
//! * the rest state for a constant input `u` is exactly `[u, 0, 0]`
//!   ([`FilterState::at_rest`]); it is a fixed point of [`RegressorFilter::step`]
//!   bit for bit, in `f32` as well as `f64`;
//! * ramps are filtered exactly and the derivative states agree closely with
//!   `H_f` applied to the analytic derivatives of a smooth input. (With a
//!   zero-order hold the staircase input makes `s^2 H_f[u]` about 1 % wrong at
//!   low frequencies; the hold's jumps feed straight into the derivative states.)
//! * After `step(u[k])` the state refers to sample `k` itself (no half-sample
//!   hold delay).

use nalgebra::{convert, Matrix5, RealField, SMatrix, SVector, Vector3};

use crate::error::Error;
use crate::expm::expm_minus_identity;

/// Continuous-time parameters of the regressor filter H_f.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FilterConfig<T> {
    /// Real pole p_f in rad/s (`> 0`).
    pub pole: T,
    /// Natural frequency w_f of the complex pole pair in rad/s (`> 0`).
    pub natural_frequency: T,
    /// Damping ratio zeta of the complex pole pair (`> 0`).
    pub damping: T,
}

impl<T: RealField + Copy> FilterConfig<T> {
    /// The project's defaults (docs/model.md §5.1): p_f = 50 rad/s, w_f = 100 rad/s, zeta = 1.
    pub fn paper() -> Self {
        Self {
            pole: convert(50.0),
            natural_frequency: convert(100.0),
            damping: convert(1.0),
        }
    }

    /// Checks that p_f, w_f and zeta are finite and strictly positive.
    ///
    /// Errors name the field: `"pole"`, `"natural_frequency"`, `"damping"`.
    pub fn validate(&self) -> Result<(), Error> {
        positive(self.pole, "pole")?;
        positive(self.natural_frequency, "natural_frequency")?;
        positive(self.damping, "damping")
    }

    /// Denominator coefficients `[a0, a1, a2]` of
    /// `H_f(s) = a0 / (s^3 + a2 s^2 + a1 s + a0)`.
    pub fn coefficients(&self) -> [T; 3] {
        let two: T = convert(2.0);
        let p = self.pole;
        let w = self.natural_frequency;
        let zw2 = two * self.damping * w;
        [p * w * w, w * w + zw2 * p, p + zw2]
    }

    /// Magnitude `|H_f(j omega)|` of the continuous filter at `omega` rad/s.
    pub fn magnitude(&self, omega: T) -> T {
        let [a0, a1, a2] = self.coefficients();
        let re = a0 - a2 * omega * omega;
        let im = a1 * omega - omega * omega * omega;
        a0 / (re * re + im * im).sqrt()
    }
}

fn positive<T: RealField + Copy>(v: T, field: &'static str) -> Result<(), Error> {
    if !v.is_finite() {
        Err(Error::NonFinite(field))
    } else if v <= T::zero() {
        Err(Error::NonPositive(field))
    } else {
        Ok(())
    }
}

/// State of one regressor filter channel: `[H_f[u], s H_f[u], s^2 H_f[u]]`.
///
/// One `FilterState` per filtered signal; the (shared, immutable) discretized
/// filter is a [`RegressorFilter`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FilterState<T> {
    x: Vector3<T>,
    /// Previous input sample (start of the first-order-hold ramp).
    input: T,
}

impl<T: RealField + Copy> FilterState<T> {
    /// All-zero state (filter at rest with zero input).
    pub fn new() -> Self {
        Self {
            x: Vector3::zeros(),
            input: T::zero(),
        }
    }

    /// DC steady state for a constant input `u`: value `u`, derivatives zero.
    ///
    /// This is an exact fixed point of [`RegressorFilter::step`] with input `u`,
    /// so a controller can start without a filter transient.
    pub fn at_rest(input: T) -> Self {
        Self {
            x: Vector3::new(input, T::zero(), T::zero()),
            input,
        }
    }

    /// Filtered signal `H_f[u]`.
    pub fn value(&self) -> T {
        self.x.x
    }

    /// Filtered first derivative `s H_f[u] = H_f[u']`.
    pub fn d1(&self) -> T {
        self.x.y
    }

    /// Filtered second derivative `s^2 H_f[u] = H_f[u'']`.
    pub fn d2(&self) -> T {
        self.x.z
    }

    /// The state as a vector `[value, d1, d2]`.
    pub fn as_vector(&self) -> Vector3<T> {
        self.x
    }

    /// The last input sample given to [`RegressorFilter::step`].
    pub fn last_input(&self) -> T {
        self.input
    }

    /// `true` if the three states and the stored input are finite (a NaN/inf input poisons the
    /// state; re-initialize with [`FilterState::at_rest`]).
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite()) && self.input.is_finite()
    }
}

impl<T: RealField + Copy> Default for FilterState<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// The regressor filter H_f discretized (exact first-order hold) at sample period `Ts`.
///
/// Immutable after construction; one instance can drive any number of
/// [`FilterState`]s.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RegressorFilter<T> {
    cfg: FilterConfig<T>,
    ts: T,
    /// `E = e^{A Ts} - I` in derivative coordinates.
    e: SMatrix<T, 3, 3>,
    /// Response to a unit input ramp over one sample (first-order hold part).
    b1: SVector<T, 3>,
}

impl<T: RealField + Copy> RegressorFilter<T> {
    /// Validates `cfg` and `ts` (`> 0`, finite; error field `"ts"`) and
    /// discretizes H_f (first-order hold, see the module docs).
    pub fn new(cfg: FilterConfig<T>, ts: T) -> Result<Self, Error> {
        cfg.validate()?;
        positive(ts, "ts")?;
        let [a0, a1, a2] = cfg.coefficients();
        if !(a0.is_finite() && a1.is_finite() && a2.is_finite()) {
            return Err(Error::NonFinite("natural_frequency"));
        }
        // Balance: q = S^-1 x with S = diag(1, W, W^2), W = a0^(1/3). Then
        // S^-1 A S = W [[0,1,0],[0,0,1],[-a0/W^3, -a1/W^2, -a2/W]], whose entries
        // are O(1) times W, which keeps the matrix exponential well conditioned.
        let w = a0.cbrt();
        let w2 = w * w;
        if !(w.is_finite() && w > T::zero() && w2.is_finite() && w2 > T::zero()) {
            return Err(Error::NonFinite("natural_frequency"));
        }
        let wt = w * ts;
        let z = T::zero();
        let o = T::one();
        // Augmented system over one sample: x' = A x + B u, u' = delta / Ts,
        // delta' = 0 (input ramp from u_k to u_k + delta). In the balanced
        // coordinates and in units of the sample period:
        #[rustfmt::skip]
        let xs = Matrix5::new(
            z, wt, z, z, z,
            z, z, wt, z, z,
            -(a0 / (w2 * w)) * wt, -(a1 / w2) * wt, -(a2 / w) * wt, (a0 / (w2 * w)) * wt, z,
            z, z, z, z, o,
            z, z, z, z, z,
        );
        let ex = expm_minus_identity(&xs).ok_or(Error::NonFinite("ts"))?;
        let eq: SMatrix<T, 3, 3> = ex.fixed_view::<3, 3>(0, 0).into_owned();
        let b1q: SVector<T, 3> = ex.fixed_view::<3, 1>(0, 4).into_owned();
        // Back to derivative coordinates x = S q, S = diag(1, W, W^2):
        // E_x[i][j] = E_q[i][j] * W^(i-j), B1_x = S B1_q.
        let (wi, wi2) = (w.recip(), w2.recip());
        #[rustfmt::skip]
        let scale = SMatrix::<T, 3, 3>::new(
            o, wi, wi2,
            w, o, wi,
            w2, w, o,
        );
        let e = eq.component_mul(&scale);
        let b1 = b1q.component_mul(&Vector3::new(o, w, w2));
        if !(e.iter().all(|v| v.is_finite()) && b1.iter().all(|v| v.is_finite())) {
            return Err(Error::NonFinite("ts"));
        }
        Ok(Self { cfg, ts, e, b1 })
    }

    /// Advances `state` by one sample with the (held) input `input`.
    ///
    /// The input is interpolated linearly between the previous sample (kept in
    /// `state`) and `input` (first-order hold), so after the call the state is
    /// `H_f`, `s H_f`, `s^2 H_f` of the input *at the current sample*:
    /// `x <- x + E (x - u_prev e1) + B1 (input - u_prev)`.
    pub fn step(&self, state: &mut FilterState<T>, input: T) {
        let mut d = state.x;
        d.x -= state.input;
        state.x += self.e * d + self.b1 * (input - state.input);
        state.input = input;
    }

    /// DC steady state for a constant input (same as [`FilterState::at_rest`]).
    pub fn steady_state(&self, input: T) -> FilterState<T> {
        FilterState::at_rest(input)
    }

    /// The continuous configuration this filter was built from.
    pub fn config(&self) -> &FilterConfig<T> {
        &self.cfg
    }

    /// The sample period Ts.
    pub fn ts(&self) -> T {
        self.ts
    }

    /// Discrete state matrix `Ad = e^{A Ts}` (derivative coordinates).
    pub fn state_matrix(&self) -> SMatrix<T, 3, 3> {
        self.e + SMatrix::<T, 3, 3>::identity()
    }

    /// `Ad - I`, the matrix actually used by [`RegressorFilter::step`].
    pub fn state_increment_matrix(&self) -> SMatrix<T, 3, 3> {
        self.e
    }

    /// Discrete input vectors `(B0, B1)` of
    /// `x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1]` (first-order hold);
    /// `B0 + B1 = Bd = -(Ad - I) e1`, the ZOH input vector.
    pub fn input_vectors(&self) -> (SVector<T, 3>, SVector<T, 3>) {
        let bd = -self.e.column(0).into_owned();
        (bd - self.b1, self.b1)
    }
}
