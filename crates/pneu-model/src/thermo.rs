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
/// `m` in `[1, 2)` (read from the bits, so the split is exact),
/// `ratio^a = 2^(e a) m^a`; `2^(e a)` comes from a table over the octaves
/// `e` in `[-8, 1]` and `m^a` from the Taylor polynomial of `(c_j + u)^a`
/// about the centre `c_j` of one of 8 pieces of `[1, 2)` (`|u| <= 1/16`,
/// so the terms fall by a factor 17 or more: degree 11 in f64, 4 in f32
/// leave a truncation error below a tenth of an ulp). The coefficients are
/// computed once, by [`PolytropicLaw::new`], with `exp` and `ln`. `sqrt(T)`
/// agrees with `sqrt(T_s) exp(a ln ratio)` within 4 ulp and `T` with
/// [`polytropic_temperature`] within 8 ulp (`tests/polytropic.rs`); ratios outside
/// the table's octaves (`ratio < 2^-8` or `>= 4`) and scalar types other
/// than `f32` and `f64` take `exp(a ln ratio)`. Same defined response for
/// bad input as [`polytropic_temperature`] (`T_s`, `sqrt(T_s)`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PolytropicLaw<T> {
    t_supply: T,
    sqrt_t_supply: T,
    half_exponent: T,
    /// `2^(e a)` for `e = OCTAVE_MIN + i`.
    octave_root: [T; OCTAVES],
    /// `2^-e` for `e = OCTAVE_MIN + i` (exact).
    octave_scale: [T; OCTAVES],
    /// Centres `c_j = 1 + (2j + 1)/16` of the pieces.
    centre: [T; PIECES],
    /// Taylor coefficients of `(c_j + u)^a` in `u`, piece `j`, lowest first.
    taylor: [[T; TAYLOR_TERMS]; PIECES],
}

/// Lowest octave of the table (`ratio >= 2^OCTAVE_MIN`).
const OCTAVE_MIN: i32 = -8;
/// Octaves in the table: `e` in `[-8, 1]`, i.e. `ratio` in `[2^-8, 4)`.
const OCTAVES: usize = 10;
/// Pieces of `[1, 2)`: the mantissa's top 3 bits.
const PIECES: usize = 8;
/// Taylor terms kept in f64 (degree 11); f32 uses the first 5.
const TAYLOR_TERMS: usize = 12;
/// Taylor terms used in f32 (degree 4).
const TAYLOR_TERMS_F32: usize = 5;

/// `(e, j)` of a positive normal `f32` or `f64`: `x = 2^e m`, `m` in
/// `[1, 2)`, `j` = the top 3 bits of the mantissa; `None` for other types.
#[inline(always)]
fn octave_and_piece<T: 'static>(x: &T) -> Option<(i32, usize)> {
    let any = x as &dyn core::any::Any;
    if let Some(v) = any.downcast_ref::<f64>() {
        let b = v.to_bits();
        return Some((((b >> 52) & 0x7ff) as i32 - 1023, ((b >> 49) & 7) as usize));
    }
    if let Some(v) = any.downcast_ref::<f32>() {
        let b = v.to_bits();
        return Some((((b >> 23) & 0xff) as i32 - 127, ((b >> 20) & 7) as usize));
    }
    None
}

impl<T: RealField + Copy> PolytropicLaw<T> {
    /// The law for supply temperature `t_supply` (K) and polytropic
    /// exponent `n`.
    pub fn new(t_supply: T, n: T) -> Self {
        let one = T::one();
        let a = (n - one) / (n * c(2.0));
        let octave_root = core::array::from_fn(|i| {
            let e: T = c((OCTAVE_MIN + i as i32) as f64);
            (a * e * T::ln_2()).exp()
        });
        // 2^-e by halving / doubling: exact.
        let mut octave_scale = [one; OCTAVES];
        let mut scale: T = one;
        for _ in OCTAVE_MIN..0 {
            scale *= c(2.0);
        }
        for s in octave_scale.iter_mut() {
            *s = scale;
            scale *= c(0.5);
        }
        let centre = core::array::from_fn(|j| c(1.0 + (2 * j + 1) as f64 / 16.0));
        let taylor = core::array::from_fn(|j| {
            // c_j = 1 + (2j + 1)/16; b_k = c_j^a binom(a, k) c_j^-k.
            let cj: T = centre[j];
            let mut b = [T::zero(); TAYLOR_TERMS];
            let mut term = (a * cj.ln()).exp();
            for (k, bk) in b.iter_mut().enumerate() {
                *bk = term;
                let k1: T = c((k + 1) as f64);
                term = term * (a - c(k as f64)) / (k1 * cj);
            }
            b
        });
        Self {
            t_supply,
            sqrt_t_supply: crate::num::sqrt(t_supply),
            half_exponent: a,
            octave_root,
            octave_scale,
            centre,
            taylor,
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
        if let Some((e, j)) = octave_and_piece(&ratio) {
            let i = e - OCTAVE_MIN;
            if (0..OCTAVES as i32).contains(&i) {
                let i = i as usize;
                let j = j & (PIECES - 1);
                let b = &self.taylor[j];
                // m in [1, 2) and c_j share the exponent: u is exact.
                let u = ratio * self.octave_scale[i] - self.centre[j];
                let terms = if core::mem::size_of::<T>() <= 4 {
                    TAYLOR_TERMS_F32
                } else {
                    TAYLOR_TERMS
                };
                let mut acc = b[terms - 1];
                for k in (0..terms - 1).rev() {
                    acc = acc * u + b[k];
                }
                return self.octave_root[i] * acc;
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
