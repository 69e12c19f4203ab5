//! Air as an ideal gas and the valve's orifice flow (docs/model.md §2.4, paper Eq. 10).

use crate::error::{check, Error};
use crate::num::c;
use nalgebra::RealField;

/// Gas constants and the orifice flow law.
///
/// The flow law is the ISO 6358 orifice with a laminar branch: choked below the
/// critical pressure ratio `p_r`, an ellipse between `p_r` and `lambda`, and a
/// straight line to zero at equal pressures, so the flow is continuous and its
/// slope finite at zero pressure difference.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Gas<T> {
    /// Ratio of specific heats, gamma (1.4 for air).
    pub gamma: T,
    /// Specific gas constant R, J/(kg K) (287 for air).
    pub r: T,
    /// Supply (and ambient) temperature T_s, K.
    pub t_supply: T,
    /// Exhaust (ambient) pressure p_0, Pa absolute.
    pub p_exhaust: T,
    /// Critical pressure ratio p_r of the flow law.
    pub critical_ratio: T,
    /// Pressure ratio lambda where the laminar branch starts.
    pub laminar_ratio: T,
}

impl<T: RealField + Copy> Gas<T> {
    /// Air at the docs/model.md §7 defaults: gamma 1.4, R 287, T_s 300 K, p_0 1e5 Pa,
    /// p_r 0.528, lambda 0.999.
    pub fn paper() -> Self {
        Self {
            gamma: c(1.4),
            r: c(287.0),
            t_supply: c(300.0),
            p_exhaust: c(1e5),
            critical_ratio: c(0.528),
            laminar_ratio: c(0.999),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::inside(self.gamma, T::one(), c(3.0), "gamma")?;
        check::positive(self.r, "r")?;
        check::positive(self.t_supply, "t_supply")?;
        check::positive(self.p_exhaust, "p_exhaust")?;
        check::inside(self.critical_ratio, T::zero(), T::one(), "critical_ratio")?;
        check::inside(
            self.laminar_ratio,
            self.critical_ratio,
            T::one(),
            "laminar_ratio",
        )?;
        Ok(())
    }

    /// The choked-flow constant C1 = sqrt(gamma/R (2/(gamma+1))^((gamma+1)/(gamma-1)))
    /// (0.0404 for air), in sqrt(K)/(m/s).
    pub fn flow_constant(&self) -> T {
        let g = self.gamma;
        let two = c::<T>(2.0);
        (g / self.r * (two / (g + T::one())).powf((g + T::one()) / (g - T::one()))).sqrt()
    }

    /// The flow law with its constants evaluated once (for hot loops).
    pub fn flow_law(&self) -> FlowLaw<T> {
        let one = T::one();
        let pr = self.critical_ratio;
        let lam = self.laminar_ratio;
        let q = (lam - pr) / (one - pr);
        FlowLaw {
            c1: self.flow_constant(),
            critical_ratio: pr,
            laminar_ratio: lam,
            inv_subsonic_span: one / (one - pr),
            laminar_slope: (one - q * q).max(T::zero()).sqrt() / (one - lam),
        }
    }

    /// Mass flux through an orifice per unit effective area, kg/(s m^2); see
    /// [`FlowLaw::mass_flux`].
    pub fn mass_flux(&self, p_up: T, p_down: T, t_up: T) -> T {
        self.flow_law().mass_flux(p_up, p_down, t_up)
    }

    /// Mass flux per unit area from node 1 to node 2; see [`FlowLaw::path_flux`].
    pub fn path_flux(&self, p1: T, t1: T, p2: T, t2: T) -> T {
        self.flow_law().path_flux(p1, t1, p2, t2)
    }
}

/// The orifice flow law of [`Gas`] with its constants precomputed.
///
/// `K(p_u, p_d, T_u) = C1 p_u / sqrt(T_u) * f(p_d / p_u)` with `f = 1` when
/// choked (ratio <= p_r), `f = sqrt(1 - ((ratio - p_r)/(1 - p_r))^2)` up to
/// lambda, and a straight line from `f(lambda)` to zero at ratio 1.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FlowLaw<T> {
    /// C1, the choked-flow constant.
    pub c1: T,
    /// p_r.
    pub critical_ratio: T,
    /// lambda.
    pub laminar_ratio: T,
    inv_subsonic_span: T,
    laminar_slope: T,
}

impl<T: RealField + Copy> FlowLaw<T> {
    /// Mass flux through an orifice per unit effective area, kg/(s m^2)
    /// (multiply by the effective area `A_v` for the mass flow).
    ///
    /// `p_up` and `p_down` are the pressures on the nominal upstream and
    /// downstream side, `t_up` the temperature used for the flow. When
    /// `p_down > p_up` the flow reverses: the roles swap and the result is
    /// negative (the same `t_up` is used; callers that know the temperature
    /// of the true upstream side use [`FlowLaw::path_flux`]). Zero at equal
    /// pressures. Defined response for bad input: non-positive or non-finite
    /// pressures or temperature give 0 (no flow can be computed, none is
    /// assumed).
    #[inline]
    pub fn mass_flux(&self, p_up: T, p_down: T, t_up: T) -> T {
        if p_down > p_up {
            -self.forward_flux(p_down, p_up, t_up)
        } else {
            self.forward_flux(p_up, p_down, t_up)
        }
    }

    /// Mass flux per unit area from node 1 to node 2 (negative if it flows
    /// from 2 to 1), taking the temperature of whichever side is upstream.
    #[inline]
    pub fn path_flux(&self, p1: T, t1: T, p2: T, t2: T) -> T {
        if p2 > p1 {
            -self.forward_flux(p2, p1, t2)
        } else {
            self.forward_flux(p1, p2, t1)
        }
    }

    /// [`FlowLaw::mass_flux`] with `sqrt(T_u)` given instead of `T_u` (the
    /// controller has it from [`crate::PolytropicLaw`]; saves a square root
    /// per path).
    #[inline(always)]
    pub fn mass_flux_root(&self, p_up: T, p_down: T, root_t_up: T) -> T {
        if p_down > p_up {
            -self.forward_flux_sqrt::<false>(p_down, p_up, root_t_up).0
        } else {
            self.forward_flux_sqrt::<false>(p_up, p_down, root_t_up).0
        }
    }

    /// [`FlowLaw::path_flux`] and its partial derivatives with respect to
    /// `p1` and `p2` (temperatures held): `(flux, d flux/d p1, d flux/d p2)`.
    /// The flux is the same value, to the bit, as `path_flux`'s. The
    /// derivatives are those of the branch the pressures lie on (the law's
    /// slope jumps at `lambda`: there the branch below is taken); zero where
    /// the flux is zero for bad input. The rig's linearly implicit
    /// integrator uses them (the stiff laminar branch).
    #[inline]
    pub fn path_flux_slopes(&self, p1: T, t1: T, p2: T, t2: T) -> (T, T, T) {
        self.path_flux_sqrt::<true>(p1, t1.sqrt(), p2, t2.sqrt())
    }

    /// `path_flux` (and with `SLOPES` its pressure derivatives, else zeros)
    /// with the square roots of both temperatures given (the rig computes
    /// each once per evaluation); the same values as `path_flux`.
    #[inline]
    pub(crate) fn path_flux_sqrt<const SLOPES: bool>(
        &self,
        p1: T,
        sqrt_t1: T,
        p2: T,
        sqrt_t2: T,
    ) -> (T, T, T) {
        if p2 > p1 {
            let (k, d_up, d_down) = self.forward_flux_sqrt::<SLOPES>(p2, p1, sqrt_t2);
            (-k, -d_down, -d_up)
        } else {
            self.forward_flux_sqrt::<SLOPES>(p1, p2, sqrt_t1)
        }
    }

    /// `path_flux` (with `SLOPES` also its pressure derivatives) for the
    /// rig's inner loop, from precomputed per-node quantities: each node's
    /// pressure `p`, its reciprocal `1/p` and `base = c1 / sqrt(t)` of its
    /// temperature (`base > 0`). No division; agrees with `path_flux` to a
    /// few ulps (the same law, reassociated).
    #[inline(always)]
    pub(crate) fn path_flux_fast<const SLOPES: bool>(
        &self,
        p1: T,
        inv_p1: T,
        base1: T,
        p2: T,
        inv_p2: T,
        base2: T,
    ) -> (T, T, T) {
        if p2 > p1 {
            let (k, d_up, d_down) = self.forward_flux_fast::<SLOPES>(p2, inv_p2, base2, p1);
            (-k, -d_down, -d_up)
        } else {
            self.forward_flux_fast::<SLOPES>(p1, inv_p1, base1, p2)
        }
    }

    #[inline(always)]
    fn forward_flux_fast<const SLOPES: bool>(
        &self,
        p_up: T,
        inv_p_up: T,
        base: T,
        p_down: T,
    ) -> (T, T, T) {
        let zero = T::zero();
        let valid = p_up > zero && p_down >= zero && base > zero && p_up.is_finite();
        if !valid {
            return (zero, zero, zero);
        }
        let one = T::one();
        let choked = base * p_up;
        let ratio = p_down * inv_p_up;
        if ratio <= self.critical_ratio {
            (choked, base, zero)
        } else if ratio <= self.laminar_ratio {
            let q = (ratio - self.critical_ratio) * self.inv_subsonic_span;
            let e = crate::num::sqrt(crate::num::positive_part(one - q * q));
            if SLOPES && e > zero {
                let fp = -q / e * self.inv_subsonic_span;
                (choked * e, base * (e - ratio * fp), base * fp)
            } else {
                (choked * e, zero, zero)
            }
        } else {
            let k = choked * self.laminar_slope * crate::num::positive_part(one - ratio);
            let d = base * self.laminar_slope;
            (k, d, -d)
        }
    }

    /// The flow law for `p_up >= p_down` from `sqrt(T_u)`, and with `SLOPES`
    /// its derivatives with respect to `p_up` and `p_down` (else zeros).
    /// Guard clauses written so that NaN also lands on "no flow" (a
    /// non-positive or non-finite temperature has no positive finite root).
    #[inline(always)]
    fn forward_flux_sqrt<const SLOPES: bool>(&self, p_up: T, p_down: T, sqrt_t_up: T) -> (T, T, T) {
        let zero = T::zero();
        let valid = p_up > zero
            && p_down >= zero
            && sqrt_t_up > zero
            && p_up.is_finite()
            && sqrt_t_up.is_finite();
        if !valid {
            return (zero, zero, zero);
        }
        let one = T::one();
        let choked = self.c1 * p_up / sqrt_t_up;
        let base = if SLOPES { self.c1 / sqrt_t_up } else { zero };
        let ratio = p_down / p_up;
        if ratio <= self.critical_ratio {
            (choked, base, zero)
        } else if ratio <= self.laminar_ratio {
            let q = (ratio - self.critical_ratio) * self.inv_subsonic_span;
            let e = crate::num::sqrt(crate::num::positive_part(one - q * q));
            if SLOPES && e > zero {
                // f = e, f' = -q / e * span; d/dp_down = base f',
                // d/dp_up = base (f - ratio f').
                let fp = -q / e * self.inv_subsonic_span;
                (choked * e, base * (e - ratio * fp), base * fp)
            } else {
                (choked * e, zero, zero)
            }
        } else {
            let k = choked * self.laminar_slope * crate::num::positive_part(one - ratio);
            // f = slope (1 - ratio): d/dp_down = -base slope, d/dp_up = base slope.
            let d = base * self.laminar_slope;
            (k, d, -d)
        }
    }

    /// The flow law for `p_up >= p_down`.
    fn forward_flux(&self, p_up: T, p_down: T, t_up: T) -> T {
        self.forward_flux_sqrt::<false>(p_up, p_down, t_up.sqrt()).0
    }
}
