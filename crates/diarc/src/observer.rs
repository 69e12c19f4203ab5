//! Model-based estimators of the fault guard ([`crate::guard`]): a
//! velocity observer driven by the measured position with the model
//! acceleration as input, and a chamber-pressure model driven by the
//! valve command.
//!
//! Both are small, `Copy`, allocation-free and generic over the scalar.
//!
//! ## Velocity: extended-state observer ([`AxisObserver`])
//!
//! States: position x^, velocity v^ and an unknown acceleration d^ (load,
//! friction beyond the nominal model, model error). Per period (forward
//! Euler, Ts):
//!
//! ```text
//! e     = x_meas - x^
//! x^   += Ts (v^ + l1 e)
//! v^   += Ts (a_model + d^ + l2 e)
//! d^   += Ts l3 e
//! a_model = (A (pa - pb) - b v^ - F_c S_f(v^)) / M
//! ```
//!
//! with `l1 = 3 w0, l2 = 3 w0^2, l3 = w0^3` (a triple pole at `-w0`,
//! [`ObserverConfig::bandwidth`]). The velocity sensor is *not* an input:
//! v^ is an analytical redundancy for it (residual `xd_meas - v^`), and
//! the velocity the controller uses when that sensor is bad or absent.
//! A constant model error is absorbed by d^ without a steady velocity
//! error; the pressure force term makes the estimate follow the fast
//! accelerations of a bang-bang command without the lag of a pure
//! kinematic filter. Without usable pressures (`pressures: None`) the
//! observer runs kinematically (a_model = 0, d^ is the whole
//! acceleration).
//!
//! ## Pressure: chamber model ([`ChamberModel`])
//!
//! Each chamber's pressure rate from docs/model.md §2.3 with the nominal model:
//! [`pneu_model::chamber_pressure_rate`] with the mass flows of the four
//! valve paths ([`pneu_model::FlowLaw::path_flux`] times
//! [`pneu_model::ValveMap::port_areas`] of the spool position, which
//! follows the command with a first-order lag
//! [`ObserverConfig::spool_time_constant`]), the volume rate `+-A v` and
//! the heat flow `h S (T_s - T)` with the polytropic temperature. While a
//! chamber's sensor is healthy the model is pulled towards it by
//! [`ObserverConfig::pressure_gain`] per period; while it is not the model
//! runs open loop from the last corrected value.

use crate::error::{check, Error};
use nalgebra::RealField;
use pneu_model::{
    chamber_pressure_rate, convert as c, polytropic_temperature, smooth_sign, FlowLaw, PlantModel,
};

/// Configuration of the guard's estimators.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ObserverConfig<T> {
    /// Observer bandwidth w0, rad/s (default 450; `w0 Ts <= 0.5`).
    pub bandwidth: T,
    /// Nominal viscous friction b in the model acceleration, N s/m
    /// (default 100, DIARC's initial theta1; `>= 0`).
    pub viscous: T,
    /// Nominal Coulomb friction F_c in the model acceleration, N
    /// (default 60; `>= 0`).
    pub coulomb: T,
    /// Fraction of the prediction residual by which a healthy pressure
    /// reading corrects the chamber model per period (default 0.2; in
    /// (0, 1]).
    pub pressure_gain: T,
    /// Time constant of the spool lag in the chamber model, s (default
    /// 1.5e-3, a 150 Hz spool with damping 0.7: `2 zeta / w_n`; `>= 0`).
    pub spool_time_constant: T,
}

impl<T: RealField + Copy> ObserverConfig<T> {
    /// The defaults (see the fields).
    pub fn paper() -> Self {
        Self {
            bandwidth: c(450.0),
            viscous: c(100.0),
            coulomb: c(60.0),
            pressure_gain: c(0.2),
            spool_time_constant: c(1.5e-3),
        }
    }

    /// Check every field (`ts` is the controller's period).
    pub fn validate(&self, ts: T) -> Result<(), Error> {
        check::positive(self.bandwidth, "observer.bandwidth")?;
        if self.bandwidth * ts > c(0.5) {
            return Err(Error::OutOfRange("observer.bandwidth"));
        }
        check::non_negative(self.viscous, "observer.viscous")?;
        check::non_negative(self.coulomb, "observer.coulomb")?;
        check::positive(self.pressure_gain, "observer.pressure_gain")?;
        if self.pressure_gain > T::one() {
            return Err(Error::OutOfRange("observer.pressure_gain"));
        }
        check::non_negative(self.spool_time_constant, "observer.spool_time_constant")
    }
}

impl<T: RealField + Copy> Default for ObserverConfig<T> {
    fn default() -> Self {
        Self::paper()
    }
}

/// The velocity observer of one axis (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct AxisObserver<T> {
    /// Position estimate x^, m.
    pub x: T,
    /// Velocity estimate v^, m/s.
    pub v: T,
    /// Unknown acceleration d^, m/s^2.
    pub d: T,
    /// The model acceleration of the last update, m/s^2.
    pub a_model: T,
    kinematic: bool,
    started: bool,
}

impl<T: RealField + Copy> AxisObserver<T> {
    /// Not started: the first update starts at rest at the measurement.
    pub fn new() -> Self {
        Self {
            x: T::zero(),
            v: T::zero(),
            d: T::zero(),
            a_model: T::zero(),
            kinematic: false,
            started: false,
        }
    }

    /// Whether an update has run.
    pub fn started(&self) -> bool {
        self.started
    }

    /// Total estimated acceleration, m/s^2.
    pub fn acceleration(&self) -> T {
        self.a_model + self.d
    }

    /// The model acceleration at velocity `v` for the load pressure
    /// `p_load` (None: kinematic, 0).
    pub fn model_acceleration(
        cfg: &ObserverConfig<T>,
        model: &PlantModel<T>,
        v: T,
        p_load: Option<T>,
    ) -> T {
        match p_load {
            Some(pl) => {
                (model.cylinder.area * pl - cfg.viscous * v - cfg.coulomb * smooth_sign(v))
                    / model.mass
            }
            None => T::zero(),
        }
    }

    /// One period with the measured position `x` (None: not usable, the
    /// observer predicts), the load pressure `p_load` (None: kinematic)
    /// and the gains `(l1, l2, l3)`. Returns the innovation.
    pub fn update(
        &mut self,
        cfg: &ObserverConfig<T>,
        model: &PlantModel<T>,
        gains: (T, T, T),
        ts: T,
        x: Option<T>,
        p_load: Option<T>,
    ) -> T {
        if !self.started {
            if let Some(x) = x {
                self.x = x;
                self.v = T::zero();
                self.d = T::zero();
                self.started = true;
            }
            return T::zero();
        }
        let a = Self::model_acceleration(cfg, model, self.v, p_load);
        // Switching between model and kinematic keeps the total
        // acceleration: d^ takes over (or gives back) the model part.
        let kinematic = p_load.is_none();
        if kinematic != self.kinematic {
            self.d = self.d + self.a_model - a;
            self.kinematic = kinematic;
        }
        self.a_model = a;
        let e = x.map_or(T::zero(), |x| x - self.x);
        let (l1, l2, l3) = gains;
        let x_next = self.x + ts * (self.v + l1 * e);
        let v_next = self.v + ts * (a + self.d + l2 * e);
        let d_next = self.d + ts * l3 * e;
        if x_next.is_finite() && v_next.is_finite() && d_next.is_finite() {
            self.x = x_next;
            self.v = v_next;
            self.d = d_next;
        }
        e
    }

    /// Dead reckoning: the position is lost, the velocity `v` of this
    /// period is trusted (`v_prev` the one of the previous period). `x^`
    /// is the estimate for the next period, `x_k + Ts (v_k + v_(k+1)) / 2`
    /// with the velocity extrapolated, `v_(k+1) = 2 v_k - v_(k-1)`
    /// (second-order Adams-Bashforth). The trapezoid of `v_(k-1)` and `v_k`
    /// would lag one period: `Ts` times the change of speed, 0.39 mm for a
    /// stop from the fastest paper sine.
    pub fn dead_reckon(&mut self, ts: T, v: T, v_prev: T) {
        let x = self.x + ts * (c::<T>(3.0) * v - v_prev) * c(0.5);
        if x.is_finite() && v.is_finite() {
            self.x = x;
            self.v = v;
        }
    }

    /// The observer gains for bandwidth `w0`: `(3 w0, 3 w0^2, w0^3)`.
    pub fn gains(w0: T) -> (T, T, T) {
        let three: T = c(3.0);
        (three * w0, three * w0 * w0, w0 * w0 * w0)
    }
}

impl<T: RealField + Copy> Default for AxisObserver<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// The chamber-pressure model of one axis (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ChamberModel<T> {
    /// Estimated p_a, Pa.
    pub pa: T,
    /// Estimated p_b, Pa.
    pub pb: T,
    /// Model spool position (the command through the spool lag), V.
    pub spool: T,
    /// The model's p_a rate of the last propagation, Pa/s.
    pub pa_rate: T,
    /// The model's p_b rate of the last propagation, Pa/s.
    pub pb_rate: T,
    started: bool,
}

impl<T: RealField + Copy> ChamberModel<T> {
    /// Not started.
    pub fn new(centre: T) -> Self {
        Self {
            pa: T::zero(),
            pb: T::zero(),
            spool: centre,
            pa_rate: T::zero(),
            pb_rate: T::zero(),
            started: false,
        }
    }

    /// Whether it holds an estimate.
    pub fn started(&self) -> bool {
        self.started
    }

    /// Start at the given pressures.
    pub fn start(&mut self, pa: T, pb: T) {
        self.pa = pa;
        self.pb = pb;
        self.started = true;
    }

    /// Correct with healthy readings (`None`: that sensor is not used).
    pub fn correct(&mut self, gain: T, pa: Option<T>, pb: Option<T>) {
        if let Some(p) = pa {
            self.pa += gain * (p - self.pa);
        }
        if let Some(p) = pb {
            self.pb += gain * (p - self.pb);
        }
    }

    /// The model's pressure rates (pa', pb') at the current estimate for
    /// position `x`, velocity `v`, supply `ps` and spool position `spool`.
    pub fn rates(&self, model: &PlantModel<T>, law: &FlowLaw<T>, x: T, v: T, ps: T) -> (T, T) {
        let g = &model.gas;
        let ts = g.t_supply;
        let p0 = g.p_exhaust;
        let n = model.polytropic_exponent;
        let (va, vb) = model.cylinder.volumes(x);
        let (sa, sb) = model.cylinder.heat_areas(x);
        let ta = polytropic_temperature(self.pa, ps, ts, n);
        let tb = polytropic_temperature(self.pb, ps, ts, n);
        let areas = model.valve.port_areas(self.spool);
        // Signed mass flows (kg/s): into a from the supply, out of a to the
        // exhaust, likewise for b.
        let m_sa = areas.supply_a * law.path_flux(ps, ts, self.pa, ta);
        let m_ae = areas.a_exhaust * law.path_flux(self.pa, ta, p0, ts);
        let m_sb = areas.supply_b * law.path_flux(ps, ts, self.pb, tb);
        let m_be = areas.b_exhaust * law.path_flux(self.pb, tb, p0, ts);
        let temp_in = |m: T, t_chamber: T| if m > T::zero() { ts } else { t_chamber };
        let temp_out = |m: T, t_chamber: T| if m > T::zero() { t_chamber } else { ts };
        let ha = m_sa * temp_in(m_sa, ta) - m_ae * temp_out(m_ae, ta);
        let hb = m_sb * temp_in(m_sb, tb) - m_be * temp_out(m_be, tb);
        let area = model.cylinder.area;
        let h = model.heat_transfer;
        let pa_dot =
            chamber_pressure_rate(g.gamma, g.r, va, self.pa, ha, area * v, h * sa * (ts - ta));
        let pb_dot =
            chamber_pressure_rate(g.gamma, g.r, vb, self.pb, hb, -area * v, h * sb * (ts - tb));
        (pa_dot, pb_dot)
    }

    /// Propagate one period with the command `u` applied for it.
    #[allow(clippy::too_many_arguments)]
    pub fn propagate(
        &mut self,
        cfg: &ObserverConfig<T>,
        model: &PlantModel<T>,
        law: &FlowLaw<T>,
        ts: T,
        u: T,
        x: T,
        v: T,
        ps: T,
    ) {
        if !self.started {
            return;
        }
        let tau = cfg.spool_time_constant;
        let spool = if tau > T::zero() {
            let a = (-ts / tau).exp();
            a * self.spool + (T::one() - a) * u
        } else {
            u
        };
        // Two half steps (the smallest chamber is stiff near equilibrium).
        let half = ts * c(0.5);
        let mut next = *self;
        next.spool = spool;
        let mut ra = T::zero();
        let mut rb = T::zero();
        for _ in 0..2 {
            let (a, b) = next.rates(model, law, x, v, ps);
            next.pa += half * a;
            next.pb += half * b;
            ra = a;
            rb = b;
        }
        let lo = model.gas.p_exhaust * c(0.5);
        let hi = ps.max(model.supply_pressure) * c(1.2);
        if next.pa.is_finite() && next.pb.is_finite() {
            self.pa = next.pa.max(lo).min(hi);
            self.pb = next.pb.max(lo).min(hi);
            self.pa_rate = ra;
            self.pb_rate = rb;
        }
        self.spool = spool;
    }
}
