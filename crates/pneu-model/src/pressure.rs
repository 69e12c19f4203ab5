//! The load-pressure dynamics as the controller writes them (docs/model.md §2.3, paper
//! Eq. 4): `d pL/dt = q_L + F_p + d`, with `q_L` the valve's contribution and
//! `F_p` the known compression and heat-transfer terms.

use crate::gas::FlowLaw;
use crate::model::PlantModel;
use crate::thermo::PolytropicLaw;
use crate::valve::PortAreas;
use nalgebra::RealField;

/// What the controller knows about one axis in one period: measured position,
/// velocity and pressures, and the chamber temperatures it estimates from
/// them with the polytropic law.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ChamberConditions<T> {
    /// Position x, m from mid-stroke.
    pub x: T,
    /// Velocity xd, m/s.
    pub xdot: T,
    /// Chamber a pressure p_a, Pa.
    pub pa: T,
    /// Chamber b pressure p_b, Pa.
    pub pb: T,
    /// Supply pressure p_s, Pa.
    pub p_supply: T,
    /// Chamber a temperature T_a, K.
    pub ta: T,
    /// Chamber b temperature T_b, K.
    pub tb: T,
    /// sqrt(T_a), sqrt(K) (for the orifice law).
    pub root_ta: T,
    /// sqrt(T_b), sqrt(K).
    pub root_tb: T,
    /// sqrt(T_s), sqrt(K).
    pub root_ts: T,
    /// Chamber a volume V_a, m^3.
    pub va: T,
    /// Chamber b volume V_b, m^3.
    pub vb: T,
}

impl<T: RealField + Copy> ChamberConditions<T> {
    /// Conditions from a measurement, with polytropic temperatures (Eq. 6) and
    /// the volumes of Eq. 7.
    pub fn from_measurement(
        model: &PlantModel<T>,
        x: T,
        xdot: T,
        pa: T,
        pb: T,
        p_supply: T,
    ) -> Self {
        let law = PolytropicLaw::new(model.gas.t_supply, model.polytropic_exponent);
        Self::with_law(model, &law, x, xdot, pa, pb, p_supply)
    }

    /// The same with Eq. 6's constants evaluated beforehand (hot loops).
    #[inline]
    pub fn with_law(
        model: &PlantModel<T>,
        law: &PolytropicLaw<T>,
        x: T,
        xdot: T,
        pa: T,
        pb: T,
        p_supply: T,
    ) -> Self {
        let (va, vb) = model.cylinder.volumes(x);
        let (ta, root_ta) = law.temperature_and_root(pa, p_supply);
        let (tb, root_tb) = law.temperature_and_root(pb, p_supply);
        Self {
            x,
            xdot,
            pa,
            pb,
            p_supply,
            ta,
            tb,
            root_ta,
            root_tb,
            root_ts: law.sqrt_t_supply(),
            va,
            vb,
        }
    }
}

/// Load-pressure rate per unit effective area of each valve path, 1/(s m^2)
/// times Pa: `q_L = sum(area_i * coefficient_i)` with the signs folded in.
///
/// In-flow enters at supply temperature, out-flow leaves at chamber
/// temperature (docs/model.md §2.3), each path's mass flux from [`crate::Gas::mass_flux`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PathCoefficients<T> {
    /// gamma R T_s K(p_s, p_a, T_s) / V_a (raises p_L).
    pub supply_a: T,
    /// gamma R T_a K(p_a, p_0, T_a) / V_a (lowers p_L).
    pub a_exhaust: T,
    /// gamma R T_s K(p_s, p_b, T_s) / V_b (lowers p_L).
    pub supply_b: T,
    /// gamma R T_b K(p_b, p_0, T_b) / V_b (raises p_L).
    pub b_exhaust: T,
}

impl<T: RealField + Copy> PathCoefficients<T> {
    /// The coefficients at the given conditions.
    pub fn new(model: &PlantModel<T>, k: &ChamberConditions<T>) -> Self {
        Self::with_flow_law(model, &model.gas.flow_law(), k)
    }

    /// The same, with the flow law's constants evaluated beforehand (hot loops).
    pub fn with_flow_law(
        model: &PlantModel<T>,
        law: &FlowLaw<T>,
        k: &ChamberConditions<T>,
    ) -> Self {
        let g = &model.gas;
        let grt = g.gamma * g.r;
        let ts = g.t_supply;
        let p0 = g.p_exhaust;
        Self {
            supply_a: grt * ts * law.mass_flux_root(k.p_supply, k.pa, k.root_ts) / k.va,
            a_exhaust: grt * k.ta * law.mass_flux_root(k.pa, p0, k.root_ta) / k.va,
            supply_b: grt * ts * law.mass_flux_root(k.p_supply, k.pb, k.root_ts) / k.vb,
            b_exhaust: grt * k.tb * law.mass_flux_root(k.pb, p0, k.root_tb) / k.vb,
        }
    }

    /// The load flow q_L (Pa/s) that the given path areas produce.
    pub fn load_flow(&self, a: &PortAreas<T>) -> T {
        a.supply_a * self.supply_a - a.a_exhaust * self.a_exhaust - a.supply_b * self.supply_b
            + a.b_exhaust * self.b_exhaust
    }

    /// d q_L / d A_v with the valve opened towards chamber a (u > u0):
    /// supply -> a and b -> exhaust open.
    pub fn gain_towards_a(&self) -> T {
        self.supply_a + self.b_exhaust
    }

    /// -d q_L / d A_v with the valve opened towards chamber b (u < u0):
    /// a -> exhaust and supply -> b open.
    pub fn gain_towards_b(&self) -> T {
        self.a_exhaust + self.supply_b
    }
}

/// The valve's contribution q_L (Pa/s) to the load-pressure rate for the
/// given path areas (docs/model.md §2.3).
pub fn load_flow<T: RealField + Copy>(
    model: &PlantModel<T>,
    k: &ChamberConditions<T>,
    areas: &PortAreas<T>,
) -> T {
    PathCoefficients::new(model, k).load_flow(areas)
}

/// The known part F_p (Pa/s) of the load-pressure rate (docs/model.md §2.3):
///
/// `F_p = -gamma A xd p_a/V_a - gamma A xd p_b/V_b + (gamma-1)/V_a Qdot_a - (gamma-1)/V_b Qdot_b`,
/// `Qdot = h S (T_s - T)`.
pub fn known_pressure_term<T: RealField + Copy>(
    model: &PlantModel<T>,
    k: &ChamberConditions<T>,
) -> T {
    let g = model.gas.gamma;
    let a = model.cylinder.area;
    let h = model.heat_transfer;
    let ts = model.gas.t_supply;
    let (sa, sb) = model.cylinder.heat_areas(k.x);
    let qa = h * sa * (ts - k.ta);
    let qb = h * sb * (ts - k.tb);
    let gm1 = g - T::one();
    -g * a * k.xdot * k.pa / k.va - g * a * k.xdot * k.pb / k.vb + gm1 * qa / k.va - gm1 * qb / k.vb
}
