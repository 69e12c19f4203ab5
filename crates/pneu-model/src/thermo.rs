//! Chamber thermodynamics: the polytropic temperature estimate (paper Eq. 6)
//! and the pressure dynamics of one chamber (docs/model.md §2.3).

use crate::num::c;
use nalgebra::RealField;

/// The controller's polytropic temperature estimate (paper Eq. 6):
/// `T = T_s (p / (k p_s))^((n - 1)/n)` with `k = 0.8077` (the chamber pressure
/// at which the air is at supply temperature) and `n` the polytropic exponent.
///
/// Evaluated as `T_s exp((n-1)/n ln(ratio))` (within 2 ulp of `powf`, at a
/// third of its cost: the exponent's logarithm is small, so `exp` adds no
/// error beyond its own half ulp). Hot loops use [`PolytropicLaw`], which
/// also returns `sqrt(T)` for the flow law.
///
/// Defined response for bad input: a non-positive or non-finite pressure ratio
/// gives `T_s` (the temperature is then unknown; the supply temperature is
/// the only defensible guess and keeps every later division finite).
pub fn polytropic_temperature<T: RealField + Copy>(p: T, p_supply: T, t_supply: T, n: T) -> T {
    let ratio = p / (p_supply * c(REST_RATIO));
    if !(ratio > T::zero()) || !ratio.is_finite() {
        return t_supply;
    }
    t_supply * ((n - T::one()) / n * ratio.ln()).exp()
}

/// The pressure ratio p / p_s at which Eq. 6 gives the supply temperature.
const REST_RATIO: f64 = 0.8077;

/// Eq. 6 with its constants evaluated once, returning the temperature and
/// its square root: `sqrt(T) = sqrt(T_s) ratio^a` with `a = (n-1)/(2n)`,
/// `T = T_s (ratio^a)^2` (the orifice law needs `T` and `sqrt(T)`).
///
/// `ratio^a` without `exp` or `ln` in the hot path: with `ratio = 2^e m`,
/// `m` in `[1, 2)` (both read from the bits, so the split is exact),
/// `ratio^a = 2^(e a) m^a`. `2^(e a)` comes from a table over the octaves
/// `e` in `[-8, 1]`, `m^a` from a polynomial in `u = m - c_j` on one of 8
/// pieces of `[1, 2)` (`c_j` its centre, `|u| <= 1/16`): the Taylor series
/// of `(c_j + u)^a` to degree 13, economised (Chebyshev) to degree 9 in
/// f64 and 4 in f32, truncation below a tenth of an ulp. The table is
/// computed once, by [`PolytropicLaw::new`], with `exp` and `ln`.
/// `sqrt(T)` agrees with `sqrt(T_s) exp(a ln ratio)` within 4 ulp and `T`
/// with [`polytropic_temperature`] within 8 ulp (`tests/polytropic.rs`);
/// ratios outside the table's octaves (`ratio < 2^-8` or `>= 4`) and
/// scalar types other than `f32` and `f64` take `exp(a ln ratio)`. Same
/// defined response for bad input as [`polytropic_temperature`] (`T_s`,
/// `sqrt(T_s)`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PolytropicLaw<T> {
    t_supply: T,
    sqrt_t_supply: T,
    half_exponent: T,
    /// `2^(e a)` for `e = OCTAVE_MIN + i`.
    octave_root: [T; OCTAVES],
    /// Coefficients of `m^a` in `u = m - c_j`, piece `j`, lowest first.
    pieces: [[T; TERMS]; PIECES],
}

/// Lowest octave of the table (`ratio >= 2^OCTAVE_MIN`).
const OCTAVE_MIN: i32 = -8;
/// Octaves in the table: `e` in `[-8, 1]`, i.e. `ratio` in `[2^-8, 4)`.
const OCTAVES: usize = 10;
/// Pieces of `[1, 2)`: the mantissa's top 3 bits.
const PIECES: usize = 8;
/// Polynomial terms kept in f64 (degree 9).
const TERMS: usize = 10;
/// Polynomial terms used in f32 (degree 4).
const TERMS_F32: usize = 5;
/// Taylor terms economised down to `TERMS` (degree 13).
const TAYLOR: usize = 14;

/// `(e, j, u)` of a positive normal `f32` or `f64` `x = 2^e m`: `m` in
/// `[1, 2)`, `j` the top 3 bits of the mantissa, `u = m - c_j` with the
/// piece's centre `c_j = 1 + (2j + 1)/16` (exact: `m` and `c_j` share the
/// exponent); `None` for other types.
#[inline(always)]
fn split<T: 'static + Copy>(x: T) -> Option<(i32, usize, T)> {
    let mut u = x;
    {
        let any = &mut u as &mut dyn core::any::Any;
        if let Some(v) = any.downcast_mut::<f64>() {
            let b = v.to_bits();
            let one = 0x3ff0_0000_0000_0000u64;
            let m = f64::from_bits((b & 0x000f_ffff_ffff_ffff) | one);
            let c = f64::from_bits((b & 0x000e_0000_0000_0000) | one | (1u64 << 48));
            *v = m - c;
            return Some((
                ((b >> 52) & 0x7ff) as i32 - 1023,
                ((b >> 49) & 7) as usize,
                u,
            ));
        }
        if let Some(v) = any.downcast_mut::<f32>() {
            let b = v.to_bits();
            let one = 0x3f80_0000u32;
            let m = f32::from_bits((b & 0x007f_ffff) | one);
            let c = f32::from_bits((b & 0x0070_0000) | one | (1u32 << 19));
            *v = m - c;
            return Some((((b >> 23) & 0xff) as i32 - 127, ((b >> 20) & 7) as usize, u));
        }
    }
    None
}

/// Coefficients (in `u`, lowest first) of the polynomial of degree
/// `terms - 1` that replaces the degree-13 Taylor polynomial of
/// `(c + u)^a` on `|u| <= h`: in `t = u / h` the highest term `b_n t^n` is
/// replaced by `b_n (t^n - T_n(t) / 2^(n-1))` (of degree `n - 2`), which
/// changes the polynomial by at most `|b_n| / 2^(n-1)`.
fn economised<T: RealField + Copy>(a: T, centre: T, h: T, terms: usize) -> [T; TERMS] {
    // Taylor coefficients in t: b_k = c^a binom(a, k) (h / c)^k.
    let mut b = [T::zero(); TAYLOR];
    let mut term = (a * centre.ln()).exp();
    for (k, bk) in b.iter_mut().enumerate() {
        *bk = term;
        let k1: T = c((k + 1) as f64);
        term = term * (a - c(k as f64)) / k1 * (h / centre);
    }
    // Chebyshev polynomials T_n(t) as coefficient rows (integers, exact).
    let mut cheb = [[T::zero(); TAYLOR]; TAYLOR];
    cheb[0][0] = T::one();
    cheb[1][1] = T::one();
    for n in 2..TAYLOR {
        for k in 0..TAYLOR {
            let up = if k > 0 {
                cheb[n - 1][k - 1] * c(2.0)
            } else {
                T::zero()
            };
            cheb[n][k] = up - cheb[n - 2][k];
        }
    }
    for n in (terms..TAYLOR).rev() {
        let lead = cheb[n][n];
        let f = b[n] / lead;
        for k in 0..n {
            b[k] -= f * cheb[n][k];
        }
        b[n] = T::zero();
    }
    // Back to u: coefficient k divided by h^k (h a power of two: exact).
    let mut out = [T::zero(); TERMS];
    let mut scale = T::one();
    for (o, bk) in out.iter_mut().zip(b.iter()) {
        *o = *bk * scale;
        scale /= h;
    }
    out
}

impl<T: RealField + Copy> PolytropicLaw<T> {
    /// The law for supply temperature `t_supply` (K) and polytropic
    /// exponent `n`.
    pub fn new(t_supply: T, n: T) -> Self {
        let a = (n - T::one()) / (n * c(2.0));
        let octave_root = core::array::from_fn(|i| {
            let e: T = c((OCTAVE_MIN + i as i32) as f64);
            (a * e * T::ln_2()).exp()
        });
        let terms = if core::mem::size_of::<T>() <= 4 {
            TERMS_F32
        } else {
            TERMS
        };
        let pieces = core::array::from_fn(|j| {
            let centre: T = c(1.0 + (2 * j + 1) as f64 / 16.0);
            economised(a, centre, c(1.0 / 16.0), terms)
        });
        Self {
            t_supply,
            sqrt_t_supply: crate::num::sqrt(t_supply),
            half_exponent: a,
            octave_root,
            pieces,
        }
    }

    /// `(T, sqrt(T))` of a chamber at pressure `p` with supply `p_supply`.
    #[inline]
    pub fn temperature_and_root(&self, p: T, p_supply: T) -> (T, T) {
        let ratio = p / (p_supply * c(REST_RATIO));
        if !(ratio > T::zero()) || !ratio.is_finite() {
            return (self.t_supply, self.sqrt_t_supply);
        }
        let root = self.root(ratio);
        (self.t_supply * root * root, self.sqrt_t_supply * root)
    }

    /// `ratio^a` for a positive finite `ratio`.
    #[inline(always)]
    fn root(&self, ratio: T) -> T {
        if let Some((e, j, u)) = split(ratio) {
            let i = e - OCTAVE_MIN;
            if (0..OCTAVES as i32).contains(&i) {
                let b = &self.pieces[j & (PIECES - 1)];
                let terms = if core::mem::size_of::<T>() <= 4 {
                    TERMS_F32
                } else {
                    TERMS
                };
                let mut acc = b[terms - 1];
                for k in (0..terms - 1).rev() {
                    acc = acc * u + b[k];
                }
                return self.octave_root[i as usize] * acc;
            }
        }
        (self.half_exponent * ratio.ln()).exp()
    }

    /// `sqrt(T_s)`.
    pub fn sqrt_t_supply(&self) -> T {
        self.sqrt_t_supply
    }
}

/// Rate of change of one chamber's pressure (docs/model.md §2.3):
///
/// `dp/dt = gamma R / V * enthalpy_flow - gamma * dV/dt * p / V + (gamma - 1)/V * Qdot`
///
/// where `enthalpy_flow = sum(mdot_in T_in) - sum(mdot_out T)` (kg K/s),
/// `dv_dt` the volume rate (A xd for chamber a, -A xd for chamber b) and
/// `heat_flow` Qdot = h S (T_wall - T) in W.
pub fn chamber_pressure_rate<T: RealField + Copy>(
    gamma: T,
    r: T,
    volume: T,
    pressure: T,
    enthalpy_flow: T,
    dv_dt: T,
    heat_flow: T,
) -> T {
    (gamma * r * enthalpy_flow - gamma * dv_dt * pressure + (gamma - T::one()) * heat_flow) / volume
}
