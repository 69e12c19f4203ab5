//! The simulated rig: the "truth" plant of docs/model.md §2.7.
//!
//! N independent axes (the paper's N = 2), each a rodless cylinder with a
//! proportional valve. Per axis the state is position, velocity, both chamber
//! pressures and air masses, the valve spool position and rate, and the air
//! taken from the supply and given to the exhaust:
//!
//! * **Thermodynamics**: each chamber carries mass and pressure as states and
//!   takes its temperature from the ideal gas law, `T = p V / (m R)`; in-flow
//!   enters at the temperature of its source, out-flow leaves at chamber
//!   temperature, walls exchange heat at `h S (T_s - T)` (docs/model.md §2.3).
//! * **Valve**: second-order spool dynamics (natural frequency, damping) from
//!   the command to the spool position; the four path areas come from the
//!   nominal table scaled by the axis' valve gain; closed paths leak.
//! * **Friction**: viscous plus Stribeck, `F_c + (F_s - F_c) exp(-(v/v_s)^2)`,
//!   simulated as exact stick-slip (see below).
//! * **End stops**: inelastic; the piston is held at `+-L/2` and any velocity
//!   pushing outward is zeroed, so volumes never fall below the dead volumes.
//! * **Sensors**: position quantization and noise, velocity noise, pressure
//!   noise, all seeded and deterministic ([`crate::noise`]).
//! * **Supply**: one supply pressure for all axes (the configuration's
//!   `model.supply_pressure`), changeable on the running rig with
//!   [`Rig::set_supply_pressure`].
//!
//! # Axes of the presets
//! [`RigConfig::paper_like`] gives every axis its own mass, friction and
//! valve gain from the table [`PAPER_AXES`]: axes 1 and 2 are docs/model.md §2.7's,
//! axes 3 and 4 lie inside their spread, so rigs of up to four axes have
//! distinct axes; beyond four the table repeats.
//!
//! # Integration
//! Default ([`Integrator::Ros2`]): per axis, each period is split into
//! `ceil(ts / max_substep)` equal sub-steps (default 1/3 ms, 3 per 1 ms
//! period, [`DEFAULT_SUBSTEP`]) of the two-stage linearly implicit W-method
//! ROS2 (Verwer, Spee, Blom, Hundsdorfer 1999; gamma = 1 + 1/sqrt 2):
//! `(I - gamma h J) k1 = f(y)`, `(I - gamma h J) k2 = f(y + h k1) - 2 k1`,
//! `y' = y + h (3 k1 + k2) / 2`. Two evaluations of the right-hand side per
//! sub-step (RK4: four) and no iteration.
//!
//! * **Why it is stable.** ROS2 is L-stable, and of order 2 for *any*
//!   matrix J, so J only has to hold the stiff part, and it holds it
//!   exactly: per chamber the pressure's slope on itself through the four
//!   orifice paths and the compression (`d pdot / d p`, from the flow law's
//!   analytic slopes, [`FlowLaw::path_flux_slopes`]). The laminar branch
//!   near pressure equilibrium gives ~ -9e3 1/s with the smallest chamber,
//!   h lambda ~ -3 at 1/3 ms: an explicit two-stage scheme (real-axis limit
//!   2) or RK4 (2.78, h <= 0.28 ms) would be unstable there; with it in J the
//!   step has no stability bound. The mass and air-counter rates' slopes
//!   on the pressure sit in the same column, so the masses stay consistent
//!   with the pressures and the air accounting exact. J also holds the
//!   acceleration's slope on the velocity where it damps: viscous, plus for
//!   [`FrictionModel::Smooth`] (the ideal rig) `A_f S_f'(v)` (5.1e4 N s/m at
//!   rest, -2e4 1/s: h lambda = -6.5, RK4 chattered there at 0.2 ms) and for
//!   [`FrictionModel::StribeckTanh`] `F(|v|) (1 - tanh^2) / 1e-4 m/s`
//!   (~ -3.5e5 1/s). J is lower triangular in blocks ((p; m, air) on p, x on
//!   v), so `I - gamma h J` is solved with one division. The Stribeck drop's
//!   negative slope (a physical instability, < 1200 1/s) stays explicit.
//!   The rest (piston on its gas springs ~60 rad/s, heat transfer,
//!   temperatures) is slow: h omega < 0.03.
//! * **Spool.** The linear 2nd-order spool is discretised exactly (its
//!   2x2 transition matrix over a quarter sub-step, computed once per
//!   configuration). The flow integrates `A(t) K(t)`; the path areas `A`
//!   are taken at the spool's exact positions at the five quarter points of
//!   the sub-step, and the two stages use their composite-Simpson mean
//!   minus and plus twice their first moment: with the stages' equal
//!   weights that integrates `A K` exactly for K linear in t. Under
//!   bang-bang commands the spool sweeps the valve map's kinks within a
//!   sub-step: areas at the two stage times alone were off by ~200 Pa there
//!   and drifted a breakaway by 0.2 ms (a 3-point rule: 250 um after it).
//! * **Events.** Breakaway (the applied force passing F_s), reaching an end
//!   stop, and sticking (the velocity reaching zero) are located inside the
//!   sub-step by linear interpolation and the sub-step is split there
//!   (two extra W-steps, only at events). On the sub-step grid these were
//!   first-order errors: a piston arriving at a stop at 2.5 m/s 0.1 ms late
//!   compresses 0.25 mm of stroke too much into its chamber.
//! * **Per evaluation**, one division per chamber (1/(p V m) gives 1/p, 1/V,
//!   1/m), the flow law without divisions (the values of
//!   [`FlowLaw::path_flux`] to a few ulps), the valve map with precomputed
//!   segment slopes, and the Stribeck `exp` skipped where it cannot change a
//!   bit ([`crate::friction::STRIBECK_EXP_CUTOFF`]).
//!
//! Measured accuracy (tests/integrator.rs: 2 s open loop, maxima over every
//! period of both axes; against the same scheme at 1/8 of the step, and
//! against the old RK4 at 25 us): smooth command 9.3 um / 34 Pa and
//! 9.5 um / 48 Pa; a slow command with 13 stick/breakaway cycles 9.9 um /
//! 35 Pa and 10.1 um / 35 Pa; full-open bang-bang into the stops 15 um /
//! 1220 Pa and 20 um / 1250 Pa (at impact the pressure jumps by ~1e5 Pa
//! within a millisecond); bang-bang every period 51 um / 637 Pa and 50 um /
//! 657 Pa (a breakaway ~30 us apart, then 1.7 m/s). The old RK4 at its
//! 0.2 ms default, on the same runs against RK4 at 10 us: 2.5 um / 206 Pa,
//! -, 107 um / 1230 Pa, 102 um / 1346 Pa. Against an independent SciPy
//! Radau solution of the same equations over 0.3 s of sliding
//! (crates/pneu-py/tests/test_rig_radau.py): 4.1 um / 4.3 Pa, 4x closer at
//! half the step (order 2), 0.024 um / 0.025 Pa at 25 us. With `max_substep = 0.25 ms` (4 sub-steps, ~15 % more cost):
//! 5.5 um / 20 Pa, 5.9 um / 20 Pa, 8.7 um / 800 Pa, 22 um / 425 Pa against
//! the fine step. Cost (benches/rig.rs, one period, 2 shared cores):
//! 0.78 us for two axes in f64 (0.79 us f32), against 3.0 us for RK4 at
//! 0.2 ms before issue 19 (2.2 us for that RK4 today, with the cheaper
//! friction and flow law).
//!
//! [`Integrator::Rk4`] keeps the previous scheme: classical RK4 on the whole
//! state at a fixed sub-step, events on the sub-step grid. It needs
//! `max_substep` <= ~0.28 ms for the laminar branch and <= 0.14 ms for the
//! smooth friction's slope.

//! # Friction: why stick-slip instead of a tanh-smoothed sign
//! docs/model.md §2.7 lists "tanh smoothing at 1e-4 m/s". Near rest that smoothing is a
//! viscous slope of F_s/1e-4 = 9e5 N s/m, an eigenvalue of 3.4e5 1/s on a
//! 2.6 kg slide: an explicit integrator would need sub-steps below 8 us (100x
//! the cost) and still chatters. This rig simulates the limit of that
//! smoothing exactly instead (Karnopp-style): a piston at rest stays stuck
//! while the applied force |A p_L - F_L| is at most F_s; it breaks away in
//! the direction of the force; a sliding piston whose velocity reaches zero
//! within a sub-step sticks (the default integrator at the located
//! crossing). During sliding the friction direction is fixed per sub-step,
//! so the integrator sees smooth dynamics. The [`FrictionModel::Smooth`]
//! variant (the controller's own `A_f S_f(v)` shape) is used by the ideal rig.

use crate::error::{check, Error};
use crate::friction::{
    smooth_sign, smooth_sign_derivative, stribeck_magnitude, stribeck_magnitude_inv,
};
use crate::gas::{FlowLaw, Gas};
use crate::measurement::Measurement;
use crate::model::PlantModel;
use crate::noise::Noise;
use crate::num::{c, clamp};
use crate::thermo::polytropic_temperature;
use crate::valve::{PortAreas, ValveMap, MAX_POINTS};
use nalgebra::{RealField, SVector};

/// Friction law of one axis.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FrictionModel {
    /// Viscous + Stribeck with exact stick-slip (the truth of docs/model.md §2.7).
    Stribeck,
    /// Viscous + `coulomb * S_f(v)`, the controller's model (docs/model.md §2.1).
    Smooth,
    /// Viscous + Stribeck with the sign smoothed as `tanh(v / 1e-4 m/s)`,
    /// docs/model.md §2.7's literal form. Stiff near rest (eigenvalue ~4e5 1/s):
    /// with [`Integrator::Rk4`] it needs `max_substep` <= 5 us to be stable
    /// (at larger sub-steps the friction chatters); the default W-method
    /// carries the slope in its matrix, but its accuracy near rest is not
    /// tested. For comparison studies only.
    StribeckTanh,
}

/// How the rig computes chamber temperatures.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Thermodynamics {
    /// Mass and pressure states, T = p V / (m R) (the truth).
    IdealGas,
    /// The controller's polytropic estimate (ideal rig).
    Polytropic,
}

/// The integration scheme of the rig (see the module docs, "Integration").
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Integrator {
    /// The default: the two-stage linearly implicit W-method ROS2 (order 2,
    /// L-stable) on position, velocity, pressures, masses and air counters,
    /// with the stiff diagonal (chamber pressure on itself through the
    /// orifice, the friction slope) in its matrix, and the spool's linear
    /// 2nd-order dynamics discretised exactly.
    #[default]
    Ros2,
    /// Classical RK4 on the whole state (the rig's scheme before issue 19;
    /// needs sub-steps <= ~0.28 ms for the laminar branch, <= 0.14 ms for
    /// the `Smooth` friction's slope). For comparison studies.
    Rk4,
}

/// The true parameters of one axis.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AxisTruth<T> {
    /// Moving mass M, kg.
    pub mass: T,
    /// Viscous friction b, N s/m.
    pub viscous: T,
    /// Coulomb friction F_c, N (for `Smooth`, the amplitude A_f).
    pub coulomb: T,
    /// Static (breakaway) friction F_s, N (>= F_c; unused by `Smooth`).
    pub stiction: T,
    /// Stribeck velocity v_s, m/s.
    pub stribeck_velocity: T,
    /// Friction law.
    pub friction: FrictionModel,
    /// Flow gain of the valve relative to the nominal table (1.05 = 5 % more).
    pub valve_gain: T,
    /// Whether the spool has dynamics (false: spool follows the command).
    pub spool_dynamics: bool,
    /// Spool natural frequency, Hz.
    pub valve_frequency: T,
    /// Spool damping ratio.
    pub valve_damping: T,
    /// Initial position, m from mid-stroke.
    pub initial_position: T,
}

impl<T: RealField + Copy> AxisTruth<T> {
    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive(self.mass, "mass")?;
        check::non_negative(self.viscous, "viscous")?;
        check::non_negative(self.coulomb, "coulomb")?;
        check::non_negative(self.stiction, "stiction")?;
        if self.friction == FrictionModel::Stribeck && self.stiction < self.coulomb {
            return Err(Error::Inconsistent {
                field: "coulomb",
                bound: "stiction",
            });
        }
        check::positive(self.stribeck_velocity, "stribeck_velocity")?;
        check::non_negative(self.valve_gain, "valve_gain")?;
        check::positive(self.valve_frequency, "valve_frequency")?;
        check::positive(self.valve_damping, "valve_damping")?;
        check::finite(self.initial_position, "initial_position")?;
        Ok(())
    }
}

/// Sensor non-idealities (standard deviations of white Gaussian noise).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Sensors<T> {
    /// Position quantum, m (0: none).
    pub position_resolution: T,
    /// Position noise, m rms.
    pub position_noise: T,
    /// Velocity noise, m/s rms.
    pub velocity_noise: T,
    /// Chamber pressure noise, Pa rms.
    pub pressure_noise: T,
    /// Supply pressure noise, Pa rms.
    pub supply_noise: T,
}

impl<T: RealField + Copy> Sensors<T> {
    /// docs/model.md §2.7: 1 um quantization + 2 um rms, 1 mm/s rms, 300 Pa rms.
    pub fn paper_like() -> Self {
        Self {
            position_resolution: c(1e-6),
            position_noise: c(2e-6),
            velocity_noise: c(1e-3),
            pressure_noise: c(300.0),
            supply_noise: c(300.0),
        }
    }

    /// Perfect sensors.
    pub fn perfect() -> Self {
        let z = T::zero();
        Self {
            position_resolution: z,
            position_noise: z,
            velocity_noise: z,
            pressure_noise: z,
            supply_noise: z,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::non_negative(self.position_resolution, "position_resolution")?;
        check::non_negative(self.position_noise, "position_noise")?;
        check::non_negative(self.velocity_noise, "velocity_noise")?;
        check::non_negative(self.pressure_noise, "pressure_noise")?;
        check::non_negative(self.supply_noise, "supply_noise")?;
        Ok(())
    }
}

/// Everything that defines a simulated rig.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RigConfig<T: RealField + Copy, const N: usize> {
    /// Geometry, gas, heat transfer, supply pressure and the nominal valve
    /// table (its `mass` is not used: each axis has its own).
    pub model: PlantModel<T>,
    /// The true parameters per axis.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_array"))]
    pub axes: [AxisTruth<T>; N],
    /// Sensor models.
    pub sensors: Sensors<T>,
    /// Temperature model.
    pub thermodynamics: Thermodynamics,
    /// Whether closed valve paths leak (the table's centre area).
    pub valve_leakage: bool,
    /// The period of one `step`, s (the controller's sample period).
    pub ts: T,
    /// Longest integration sub-step, s; each period is split into
    /// `ceil(ts / max_substep)` equal steps of the integrator.
    pub max_substep: T,
    /// The integration scheme (files without the field: the default,
    /// [`Integrator::Ros2`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub integrator: Integrator,
}

/// The true parameters that differ between the axes of
/// [`RigConfig::paper_like`], one row per axis: moving mass (kg), viscous
/// friction b (N s/m), Coulomb friction F_c (N), static friction F_s (N),
/// valve flow gain.
///
/// | axis | mass | b | F_c | F_s | valve gain |
/// |---|---|---|---|---|---|
/// | 1 | 2.6 * 1.03 | 80 | 60 | 90 | 1.05 |
/// | 2 | 2.6 * 0.97 | 120 | 75 | 110 | 0.95 |
/// | 3 | 2.6 * 1.01 | 100 | 68 | 100 | 1.02 |
/// | 4 | 2.6 * 0.99 | 90 | 72 | 105 | 0.98 |
///
/// Axes 1 and 2 are docs/model.md §2.7's. Axes 3 and 4 are not in the paper: chosen
/// inside the spread of the two paper axes (each value between axis 1's and
/// axis 2's), so that every axis of a 3- or 4-axis rig is a distinct
/// cylinder and valve. Axis 5 and beyond repeat the table (axis k takes row
/// `(k - 1) mod 4`): a rig of more than four axes has repeated axes.
pub const PAPER_AXES: [[f64; 5]; 4] = [
    [2.6 * 1.03, 80.0, 60.0, 90.0, 1.05],
    [2.6 * 0.97, 120.0, 75.0, 110.0, 0.95],
    [2.6 * 1.01, 100.0, 68.0, 100.0, 1.02],
    [2.6 * 0.99, 90.0, 72.0, 105.0, 0.98],
];

fn paper_axis<T: RealField + Copy>(i: usize) -> AxisTruth<T> {
    // Row i of the table; beyond four axes the table repeats.
    let [mass, viscous, coulomb, stiction, valve_gain] = PAPER_AXES[i % PAPER_AXES.len()];
    AxisTruth {
        mass: c(mass),
        viscous: c(viscous),
        coulomb: c(coulomb),
        stiction: c(stiction),
        stribeck_velocity: c(0.01),
        friction: FrictionModel::Stribeck,
        valve_gain: c(valve_gain),
        spool_dynamics: true,
        valve_frequency: c(150.0),
        valve_damping: c(0.7),
        initial_position: T::zero(),
    }
}

impl<T: RealField + Copy, const N: usize> RigConfig<T, N> {
    /// docs/model.md §2.7's default non-idealities (`Rig::paper_like()`): per axis
    /// the mass, friction and valve gain of [`PAPER_AXES`] (axes 1 and 2
    /// are docs/model.md §2.7's, axes 3 and 4 lie within their spread, further axes
    /// repeat the table), a 150 Hz spool with damping 0.7, Stribeck
    /// velocity 10 mm/s; [`Sensors::paper_like`], ideal-gas chambers,
    /// leaking valves, 1 ms period in 3 sub-steps of the W-method
    /// ([`Integrator::Ros2`]).
    pub fn paper_like() -> Self {
        Self {
            model: PlantModel::paper(),
            axes: core::array::from_fn(paper_axis),
            sensors: Sensors::paper_like(),
            thermodynamics: Thermodynamics::IdealGas,
            valve_leakage: true,
            ts: c(1e-3),
            max_substep: c(DEFAULT_SUBSTEP),
            integrator: Integrator::Ros2,
        }
    }

    /// `paper_like()` with a 100 Hz valve.
    pub fn harsh() -> Self {
        let mut cfg = Self::paper_like();
        for a in cfg.axes.iter_mut() {
            a.valve_frequency = c(100.0);
        }
        cfg
    }

    /// A rig whose physics are the controller's nominal model: nominal mass,
    /// b = 100 N s/m and A_f = 80 N with the smooth sign S_f, no spool
    /// dynamics, the nominal valve table, polytropic temperatures, perfect
    /// sensors. The valve's closed paths still leak (the table's centre
    /// area): without it a centred valve would fill one chamber and empty
    /// the other. The controller neglects that leakage; its estimator offset
    /// theta_2 absorbs it.
    pub fn ideal() -> Self {
        let mut cfg = Self::paper_like();
        for a in cfg.axes.iter_mut() {
            *a = AxisTruth {
                mass: cfg.model.mass,
                viscous: c(100.0),
                coulomb: c(80.0),
                stiction: c(80.0),
                stribeck_velocity: c(0.01),
                friction: FrictionModel::Smooth,
                valve_gain: T::one(),
                spool_dynamics: false,
                valve_frequency: c(150.0),
                valve_damping: c(0.7),
                initial_position: T::zero(),
            };
        }
        cfg.sensors = Sensors::perfect();
        cfg.thermodynamics = Thermodynamics::Polytropic;
        // The smooth friction's slope at rest, A_f (2/pi) 1000 = 5.1e4 N s/m
        // over 2.6 kg, is stiff (h*lambda = 6.5 at 1/3 ms): the W-method
        // carries it in its matrix (see "Integration"), so the default
        // sub-step serves. With `Integrator::Rk4` set `max_substep` <= 0.1 ms.
        cfg
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        self.model.validate()?;
        for a in self.axes.iter() {
            a.validate()?;
        }
        self.sensors.validate()?;
        check::positive(self.ts, "ts")?;
        check::positive(self.max_substep, "max_substep")?;
        let n = self.substeps();
        if n == 0 || n > 100_000 {
            return Err(Error::OutOfRange("max_substep"));
        }
        Ok(())
    }

    /// Number of integrator sub-steps per period.
    pub fn substeps(&self) -> usize {
        // The small shrink keeps rounding (1e-3f32 / 2e-4f32 = 5.0000005) from
        // adding a sub-step.
        let r = (self.ts / self.max_substep * c(1.0 - 1e-6)).ceil();
        let mut n = 0usize;
        // Count without float->int casts (generic T); bounded by validate().
        let mut k = T::zero();
        while k < r && n <= 100_000 {
            k += T::one();
            n += 1;
        }
        n
    }
}

/// Default `RigConfig::max_substep` of the presets, s (3 steps of the
/// W-method per 1 ms period).
pub const DEFAULT_SUBSTEP: f64 = 1e-3 / 3.0;

/// gamma of ROS2, 1 + 1/sqrt(2) (L-stable, order 2 for any matrix).
const ROS2_GAMMA: f64 = 1.0 + core::f64::consts::FRAC_1_SQRT_2;

/// Exact transition over one sub-step of the spool's linear 2nd-order
/// dynamics `s'' = wn^2 (u - s) - 2 zeta wn s'` for a held command `u`:
/// `(s - u, s')` is multiplied by `[[a, b], [c, d]]`.
#[derive(Copy, Clone, Debug, PartialEq)]
struct SpoolStep<T> {
    a: T,
    b: T,
    c: T,
    d: T,
}

impl<T: RealField + Copy> SpoolStep<T> {
    fn new(frequency: T, damping: T, h: T) -> Self {
        let one = T::one();
        let wn = c::<T>(2.0) * T::pi() * frequency;
        let zw = damping * wn;
        let e = (-zw * h).exp();
        let disc = one - damping * damping;
        let wd = disc.abs().sqrt() * wn;
        let x = wd * h;
        if disc > T::zero() && x > T::zero() {
            // Underdamped.
            let (sn, cs) = (x.sin(), x.cos());
            Self {
                a: e * (cs + zw / wd * sn),
                b: e * sn / wd,
                c: -e * wn * wn / wd * sn,
                d: e * (cs - zw / wd * sn),
            }
        } else if disc < T::zero() && x > T::zero() && x <= one {
            // Overdamped, small wd h: sinh and cosh (no cancellation).
            let (sh, ch) = (x.sinh(), x.cosh());
            Self {
                a: e * (ch + zw / wd * sh),
                b: e * sh / wd,
                c: -e * wn * wn / wd * sh,
                d: e * (ch - zw / wd * sh),
            }
        } else if disc < T::zero() && x > one {
            // Overdamped: the two real eigenvalues r1 > r2 (no overflow).
            let (r1, r2) = (-zw + wd, -zw - wd);
            let (e1, e2) = ((r1 * h).exp(), (r2 * h).exp());
            let span = r1 - r2;
            Self {
                a: (r1 * e2 - r2 * e1) / span,
                b: (e1 - e2) / span,
                c: r1 * r2 * (e2 - e1) / span,
                d: (r1 * e1 - r2 * e2) / span,
            }
        } else {
            // Critically damped.
            Self {
                a: e * (one + wn * h),
                b: e * h,
                c: -e * wn * wn * h,
                d: e * (one - wn * h),
            }
        }
    }

    /// (spool, rate) after one sub-step from (spool, rate) with command u.
    #[inline]
    fn advance(&self, spool: T, rate: T, u: T) -> (T, T) {
        let dx = spool - u;
        (u + self.a * dx + self.b * rate, self.c * dx + self.d * rate)
    }
}

/// Buckets of [`FastMap`]'s segment index.
const MAP_BUCKETS: usize = 64;

/// `MAX_POINTS - 1`: a mask that keeps an index inside a valve table.
const INDEX_MASK: usize = MAX_POINTS - 1;
const _: () = assert!(MAX_POINTS.is_power_of_two());

/// The bucket of `scaled`, an offset times the bucket table's 1 / width
/// (finite and in `[0, MAP_BUCKETS]`: [`FastMap::area`] clamps the offset
/// first): `scaled` rounded to the nearest integer, clamped into the table.
/// [`FastMap::bucket_start`] is built with a bucket and a half of margin
/// below each bucket's edge, so the rounding up by up to half a bucket
/// keeps the start at or before the right segment; the lookup's result
/// does not depend on the start.
///
/// It is computed in f32 by one addition: `scaled + 2^23` lies in
/// `[2^23, 2^24)`, where f32's spacing is 1, so the sum is rounded to an
/// integer whose mantissa bits are `round(scaled)`. That replaces a
/// saturating float-to-integer conversion (15 instructions on x86-64) by
/// five (add, move, mask, compare, select); on the M4F both are a few
/// instructions (`vadd`, `vmov`).
#[inline(always)]
fn bucket_index<T: RealField + Copy>(scaled: T) -> usize {
    const SHIFT: f32 = 8_388_608.0;
    let x = nalgebra::try_convert::<T, f32>(scaled).unwrap_or(0.0) + SHIFT;
    ((x.to_bits() & 0x007F_FFFF) as usize).min(MAP_BUCKETS - 1)
}

/// The valve map of one axis (already scaled by its gain) with the
/// slope of every segment precomputed: a lookup without a division (the
/// rig looks the map up four times per sub-step). The same map as
/// [`ValveMap::area`] / [`ValveMap::port_areas`] to rounding.
///
/// The segment is found from a table over equal buckets of the offset
/// (`bucket_start`, at most as wide as the narrowest segment where the
/// 64 buckets allow it): the bucket gives a first segment that is never
/// past the right one, and comparisons with the next points move it on
/// (usually none or one).
#[derive(Copy, Clone, Debug, PartialEq)]
struct FastMap<T> {
    offsets: [T; MAX_POINTS],
    areas: [T; MAX_POINTS],
    slopes: [T; MAX_POINTS],
    len: usize,
    centre: T,
    /// 1 / bucket width.
    inv_bucket: T,
    /// Per bucket b: a segment index at most that of any offset in it, in
    /// `1..=len - 1`.
    bucket_start: [u8; MAP_BUCKETS],
}

impl<T: RealField + Copy> FastMap<T> {
    fn new(map: &ValveMap<T>) -> Self {
        let mut f = Self {
            offsets: [T::zero(); MAX_POINTS],
            areas: [T::zero(); MAX_POINTS],
            slopes: [T::zero(); MAX_POINTS],
            len: map.offsets().len(),
            centre: map.centre,
            inv_bucket: T::zero(),
            bucket_start: [1; MAP_BUCKETS],
        };
        f.offsets[..f.len].copy_from_slice(map.offsets());
        f.areas[..f.len].copy_from_slice(map.areas());
        for k in 1..f.len {
            // Offsets increase strictly (validated): no division by zero.
            f.slopes[k] = (f.areas[k] - f.areas[k - 1]) / (f.offsets[k] - f.offsets[k - 1]);
        }
        let to_f64 = |v: T| nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN);
        let offsets: [f64; MAX_POINTS] = core::array::from_fn(|k| to_f64(f.offsets[k]));
        let last = f.len - 1;
        let narrowest = (1..f.len)
            .map(|k| offsets[k] - offsets[k - 1])
            .fold(f64::INFINITY, f64::min);
        let width = narrowest.max(offsets[last] / (MAP_BUCKETS - 1) as f64);
        if width.is_finite() && width > 0.0 {
            f.inv_bucket = c(1.0 / width);
            // The segment index (as `area` counts it) a bucket and a half
            // below the bucket's lower edge b * width: never past that of
            // an offset that `bucket_index` puts into bucket b (rounded to
            // nearest, such an offset is at least (b - 1/2) * width, less
            // the rounding of the product and of f32).
            for (b, start) in f.bucket_start.iter_mut().enumerate() {
                let edge = (b as f64 - 1.5) * width;
                let below = offsets[1..last].iter().filter(|&&p| p < edge).count();
                *start = (1 + below).min(last) as u8;
            }
        }
        f
    }

    /// `ValveMap::area`: the segment k is the first with `o <= offsets[k]`
    /// (or the last), found from the bucket of `o`.
    #[inline]
    fn area(&self, offset: T) -> T {
        // `len` is in 2..=MAX_POINTS (validated), so the mask changes no
        // index; it lets the compiler drop the bounds checks below.
        let last = (self.len - 1) & INDEX_MASK;
        let o = clamp(offset.abs(), T::zero(), self.offsets[last]);
        let bucket = bucket_index(o * self.inv_bucket);
        // In 1..=last by construction.
        let mut k = usize::from(self.bucket_start[bucket]);
        while k < last && o > self.offsets[k] {
            k += 1;
        }
        let (below, k) = (k.wrapping_sub(1) & INDEX_MASK, k & INDEX_MASK);
        self.areas[below] + self.slopes[k] * (o - self.offsets[below])
    }

    /// `ValveMap::port_areas` (with leakage) or `open_port_areas`.
    #[inline]
    fn port_areas(&self, u: T, leakage: bool) -> PortAreas<T> {
        let du = u - self.centre;
        let open = self.area(du);
        let zero = T::zero();
        let leak = if leakage { self.areas[0] } else { zero };
        if du > zero || (!leakage && du >= zero) {
            PortAreas::towards_a(open, leak)
        } else if du < zero || !leakage {
            PortAreas::towards_b(open, leak)
        } else {
            PortAreas::uniform(leak)
        }
    }
}

/// The spool transition over a quarter of a step.
#[derive(Copy, Clone, Debug, PartialEq)]
struct SpoolSteps<T> {
    quarter: SpoolStep<T>,
}

impl<T: RealField + Copy> SpoolSteps<T> {
    fn new(frequency: T, damping: T, h: T) -> Self {
        Self {
            quarter: SpoolStep::new(frequency, damping, h * c(0.25)),
        }
    }
}

/// The diagonal of the Jacobian that the W-method's matrix carries, for one
/// axis: per chamber the pressure's slope on itself (`dp/dt` over `p`,
/// through the orifices and the compression), the mass rate's slope on the
/// pressure, the supply and exhaust flows' slopes on the pressure; the
/// acceleration's slope on the velocity (damping: viscous and the friction
/// slope where it damps).
#[derive(Copy, Clone, Debug)]
struct Slopes<T> {
    pa: T,
    pb: T,
    in_a: T,
    out_a: T,
    in_b: T,
    out_b: T,
    v: T,
}

/// Constants of the inner loop, derived from the configuration.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Consts<T> {
    ps: T,
    inv_ps: T,
    p0: T,
    inv_p0: T,
    /// c1 / sqrt(T_s).
    base_supply: T,
    gamma_r: T,
    gamma_m1: T,
    inv_r: T,
}

/// Motion mode of one axis for the stick-slip friction.
#[derive(Copy, Clone, Debug, PartialEq)]
enum Motion<T> {
    /// At rest, held by static friction (or an end stop, or an obstacle).
    Stuck,
    /// Sliding; the friction direction (+1 or -1) is fixed for the sub-step.
    Sliding(T),
}

const X: usize = 0;
const V: usize = 1;
const PA: usize = 2;
const PB: usize = 3;
const MA: usize = 4;
const MB: usize = 5;
const SPOOL: usize = 6;
const SPOOL_RATE: usize = 7;
const AIR_IN: usize = 8;
const AIR_OUT: usize = 9;
type State<T> = SVector<T, 10>;

/// The true state of one axis, for analysis and tests.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct AxisSnapshot<T> {
    /// Position, m.
    pub x: T,
    /// Velocity, m/s.
    pub xdot: T,
    /// Chamber pressures, Pa.
    pub pa: T,
    /// Chamber b pressure, Pa.
    pub pb: T,
    /// Air mass in chamber a, kg.
    pub ma: T,
    /// Air mass in chamber b, kg.
    pub mb: T,
    /// Chamber a temperature, K.
    pub ta: T,
    /// Chamber b temperature, K.
    pub tb: T,
    /// Spool position, V.
    pub spool: T,
    /// Air taken from the supply so far, kg.
    pub air_in: T,
    /// Air given to the exhaust so far, kg.
    pub air_out: T,
    /// Whether static friction (or a stop or obstacle) holds the piston.
    pub stuck: bool,
}

/// The simulated rig with N axes.
#[derive(Clone, Debug)]
pub struct Rig<T: RealField + Copy, const N: usize> {
    config: RigConfig<T, N>,
    maps: [ValveMap<T>; N],
    law: FlowLaw<T>,
    state: [State<T>; N],
    motion: [Motion<T>; N],
    load: SVector<T, N>,
    blocked: [bool; N],
    command: SVector<T, N>,
    noise: Noise,
    seed: u64,
    steps: u64,
    substeps: usize,
    /// Length of one sub-step, s.
    h: T,
    /// sqrt(T_s).
    sqrt_t_supply: T,
    /// The exact spool transition over a quarter sub-step, per axis.
    spool_steps: [SpoolSteps<T>; N],
    /// The valve maps with their slopes, per axis.
    fast_maps: [FastMap<T>; N],
    /// 1 / mass per axis.
    inv_mass: [T; N],
    /// 1 / Stribeck velocity per axis.
    inv_vs: [T; N],
    consts: Consts<T>,
}

impl<T: RealField + Copy, const N: usize> Rig<T, N> {
    /// A rig from a configuration and a noise seed.
    pub fn new(config: RigConfig<T, N>, seed: u64) -> Result<Self, Error> {
        config.validate()?;
        Ok(Self::new_unchecked(config, seed))
    }

    fn new_unchecked(config: RigConfig<T, N>, seed: u64) -> Self {
        let maps = core::array::from_fn(|i| config.model.valve.scaled(config.axes[i].valve_gain));
        let mut rig = Self {
            config,
            maps,
            law: config.model.gas.flow_law(),
            state: [State::zeros(); N],
            motion: [Motion::Stuck; N],
            load: SVector::zeros(),
            blocked: [false; N],
            command: SVector::repeat(config.model.valve.centre),
            noise: Noise::new(seed),
            seed,
            steps: 0,
            substeps: config.substeps(),
            h: config.ts,
            sqrt_t_supply: config.model.gas.t_supply.sqrt(),
            spool_steps: [SpoolSteps::new(T::one(), T::one(), config.ts); N],
            fast_maps: core::array::from_fn(|i| FastMap::new(&maps[i])),
            inv_mass: [T::one(); N],
            inv_vs: [T::one(); N],
            consts: Consts {
                ps: T::one(),
                inv_ps: T::one(),
                p0: T::one(),
                inv_p0: T::one(),
                base_supply: T::one(),
                gamma_r: T::one(),
                gamma_m1: T::one(),
                inv_r: T::one(),
            },
        };
        rig.precompute();
        rig.reset();
        rig
    }

    /// The constants derived from the configuration: sub-step length, the
    /// valve maps, the spool transitions.
    fn precompute(&mut self) {
        let cfg = &self.config;
        let mut inv = T::one();
        let mut k = 1usize;
        while k < self.substeps {
            inv += T::one();
            k += 1;
        }
        self.h = cfg.ts / inv;
        self.sqrt_t_supply = cfg.model.gas.t_supply.sqrt();
        let g = &cfg.model.gas;
        let one = T::one();
        self.law = g.flow_law();
        self.consts = Consts {
            ps: cfg.model.supply_pressure,
            inv_ps: one / cfg.model.supply_pressure,
            p0: g.p_exhaust,
            inv_p0: one / g.p_exhaust,
            base_supply: self.law.c1 / self.sqrt_t_supply,
            gamma_r: g.gamma * g.r,
            gamma_m1: g.gamma - one,
            inv_r: one / g.r,
        };
        self.inv_mass = core::array::from_fn(|i| one / cfg.axes[i].mass);
        self.inv_vs = core::array::from_fn(|i| one / cfg.axes[i].stribeck_velocity);
        self.maps = core::array::from_fn(|i| cfg.model.valve.scaled(cfg.axes[i].valve_gain));
        self.fast_maps = core::array::from_fn(|i| FastMap::new(&self.maps[i]));
        let h = self.h;
        self.spool_steps = core::array::from_fn(|i| {
            SpoolSteps::new(cfg.axes[i].valve_frequency, cfg.axes[i].valve_damping, h)
        });
    }

    /// docs/model.md §2.7's default rig, noise seed 0.
    pub fn paper_like() -> Self {
        Self::new_unchecked(RigConfig::paper_like(), 0)
    }

    /// `paper_like()` with a 100 Hz valve, noise seed 0.
    pub fn harsh() -> Self {
        Self::new_unchecked(RigConfig::harsh(), 0)
    }

    /// The controller's nominal model as a rig (see [`RigConfig::ideal`]).
    pub fn ideal() -> Self {
        Self::new_unchecked(RigConfig::ideal(), 0)
    }

    /// The same rig with another noise seed (and reset).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self.reset();
        self
    }

    /// The configuration.
    pub fn config(&self) -> &RigConfig<T, N> {
        &self.config
    }

    /// Back to the initial state: each piston at its initial position, at
    /// rest, both chambers at the leakage equilibrium pressure and supply
    /// temperature, spool centred, no load, noise restarted from the seed.
    pub fn reset(&mut self) {
        let p0 = self.leakage_equilibrium_pressure();
        for i in 0..N {
            let x0 = self.config.axes[i].initial_position;
            self.state[i] = self.rest_state(x0, p0, p0);
            self.motion[i] = Motion::Stuck;
        }
        self.load = SVector::zeros();
        self.blocked = [false; N];
        self.command = SVector::repeat(self.config.model.valve.centre);
        self.noise = Noise::new(self.seed);
        self.steps = 0;
    }

    /// Put axis `i` at rest at `x` with chamber pressures `pa`, `pb` (air at
    /// supply temperature). Out-of-range axes are ignored.
    pub fn set_axis_at_rest(&mut self, i: usize, x: T, pa: T, pb: T) {
        if i < N {
            self.state[i] = self.rest_state(x, pa, pb);
            self.motion[i] = Motion::Stuck;
        }
    }

    fn rest_state(&self, x: T, pa: T, pb: T) -> State<T> {
        let m = &self.config.model;
        let h = m.cylinder.half_stroke();
        let x = clamp(x, -h, h);
        let (va, vb) = m.cylinder.volumes(x);
        let (ta, tb) = match self.config.thermodynamics {
            Thermodynamics::IdealGas => (m.gas.t_supply, m.gas.t_supply),
            Thermodynamics::Polytropic => (self.polytropic(pa), self.polytropic(pb)),
        };
        let mut s = State::zeros();
        s[X] = x;
        s[PA] = pa;
        s[PB] = pb;
        s[MA] = pa * va / (m.gas.r * ta);
        s[MB] = pb * vb / (m.gas.r * tb);
        s[SPOOL] = m.valve.centre;
        s
    }

    fn polytropic(&self, p: T) -> T {
        let m = &self.config.model;
        polytropic_temperature(p, m.supply_pressure, m.gas.t_supply, m.polytropic_exponent)
    }

    /// The chamber pressure at which a centred valve's leakage into a chamber
    /// (from the supply) equals its leakage out of it (to the exhaust), at
    /// supply temperature: where an idle chamber settles.
    pub fn leakage_equilibrium_pressure(&self) -> T {
        let g = &self.config.model.gas;
        let ps = self.config.model.supply_pressure;
        let t = g.t_supply;
        let (mut lo, mut hi) = (g.p_exhaust, ps);
        for _ in 0..80 {
            let mid = (lo + hi) * c(0.5);
            if g.mass_flux(ps, mid, t) > g.mass_flux(mid, g.p_exhaust, t) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo + hi) * c(0.5)
    }

    /// External load force F_L per axis, N (enters Eq. 1 as -F_L: a positive
    /// load pushes towards -x).
    pub fn set_load_force(&mut self, load: SVector<T, N>) {
        self.load = load;
    }

    /// Change the true parameters of the axes on the running rig (wear,
    /// a heavier payload, a valve change): the state (positions,
    /// velocities, chamber masses and pressures, spool, time, noise) is
    /// kept; `initial_position` only matters at the next [`Rig::reset`].
    /// An invalid set is refused with the field's name and changes nothing.
    pub fn set_axis_truth(&mut self, axes: [AxisTruth<T>; N]) -> Result<(), Error> {
        let mut cfg = self.config;
        cfg.axes = axes;
        cfg.validate()?;
        self.config = cfg;
        self.precompute();
        Ok(())
    }

    /// Change the true supply pressure p_s (Pa absolute) on the running
    /// rig (a regulator set-point change, a failing compressor): the state
    /// (positions, velocities, chamber masses and pressures, spool, time,
    /// noise) is kept; the next sub-step flows from the new supply. The
    /// value must be finite and above the exhaust pressure; otherwise it
    /// is refused (an error naming `supply_pressure`) and nothing changes.
    pub fn set_supply_pressure(&mut self, p: T) -> Result<(), Error> {
        let mut cfg = self.config;
        cfg.model.supply_pressure = p;
        cfg.validate()?;
        self.config = cfg;
        self.precompute();
        Ok(())
    }

    /// Hold axis `i` where it is (an obstacle) until released.
    pub fn set_blocked(&mut self, i: usize, blocked: bool) {
        if i < N {
            self.blocked[i] = blocked;
            if blocked {
                self.state[i][V] = T::zero();
                self.motion[i] = Motion::Stuck;
            }
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> T {
        let mut t = T::zero();
        // steps * ts without an integer->float cast on generic T.
        let mut k = self.steps;
        let mut w = self.config.ts;
        while k > 0 {
            if k & 1 == 1 {
                t += w;
            }
            w += w;
            k >>= 1;
        }
        t
    }

    /// Number of periods stepped since reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Air taken from the supply since reset by all axes, kg.
    pub fn air_consumed(&self) -> T {
        self.state.iter().fold(T::zero(), |s, a| s + a[AIR_IN])
    }

    /// The true state of axis `i` (None if out of range).
    pub fn axis(&self, i: usize) -> Option<AxisSnapshot<T>> {
        let s = self.state.get(i)?;
        let (ta, tb) = self.temperatures(s);
        Some(AxisSnapshot {
            x: s[X],
            xdot: s[V],
            pa: s[PA],
            pb: s[PB],
            ma: s[MA],
            mb: s[MB],
            ta,
            tb,
            spool: s[SPOOL],
            air_in: s[AIR_IN],
            air_out: s[AIR_OUT],
            stuck: matches!(self.motion[i], Motion::Stuck),
        })
    }

    /// The true signals without sensor noise.
    pub fn truth(&self) -> Measurement<T, N> {
        Measurement {
            x: SVector::from_fn(|i, _| self.state[i][X]),
            xdot: SVector::from_fn(|i, _| self.state[i][V]),
            pa: SVector::from_fn(|i, _| self.state[i][PA]),
            pb: SVector::from_fn(|i, _| self.state[i][PB]),
            p_supply: self.config.model.supply_pressure,
        }
    }

    /// What the sensors read now (draws noise).
    pub fn measure(&mut self) -> Measurement<T, N> {
        let s = self.config.sensors;
        let mut m = self.truth();
        for i in 0..N {
            let xn = m.x[i] + s.position_noise * self.gauss();
            m.x[i] = if s.position_resolution > T::zero() {
                (xn / s.position_resolution).round() * s.position_resolution
            } else {
                xn
            };
            m.xdot[i] += s.velocity_noise * self.gauss();
            m.pa[i] += s.pressure_noise * self.gauss();
            m.pb[i] += s.pressure_noise * self.gauss();
        }
        m.p_supply += s.supply_noise * self.gauss();
        m
    }

    fn gauss(&mut self) -> T {
        c(self.noise.gaussian())
    }

    /// Advance one period `ts` with valve commands `u` (V); commands are
    /// clamped to the valve's range and NaN centres the valve.
    pub fn step(&mut self, u: &SVector<T, N>) {
        let n = self.substeps;
        let h = self.h;
        for i in 0..N {
            self.command[i] = self.config.model.valve.clamp_command(u[i]);
        }
        for i in 0..N {
            match self.config.integrator {
                Integrator::Rk4 => {
                    for _ in 0..n {
                        self.substep(i, h);
                    }
                }
                Integrator::Ros2 => {
                    let mut areas = self.areas_at(i, self.state[i][SPOOL]);
                    for _ in 0..n {
                        areas = self.substep_ros2(i, h, areas);
                    }
                }
            }
        }
        self.steps += 1;
    }

    /// The four path areas of axis `i` at spool position `spool` (the
    /// command itself without spool dynamics).
    #[inline]
    fn areas_at(&self, i: usize, spool: T) -> PortAreas<T> {
        let spool = if self.config.axes[i].spool_dynamics {
            spool
        } else {
            self.command[i]
        };
        self.fast_maps[i].port_areas(spool, self.config.valve_leakage)
    }

    /// Breakaway check for a stuck piston at the start of a sub-step; the
    /// motion mode for the sub-step.
    fn update_motion(&mut self, i: usize, s: &State<T>) -> Motion<T> {
        let axis = self.config.axes[i];
        let half = self.config.model.cylinder.half_stroke();
        if axis.friction == FrictionModel::Stribeck || self.blocked[i] {
            if let Motion::Stuck = self.motion[i] {
                let f = self.applied_force(i, s);
                let into_upper = s[X] >= half && f > T::zero();
                let into_lower = s[X] <= -half && f < T::zero();
                let breaks = match axis.friction {
                    FrictionModel::Stribeck => f.abs() > axis.stiction,
                    FrictionModel::Smooth | FrictionModel::StribeckTanh => true,
                };
                if breaks && !self.blocked[i] && !into_upper && !into_lower {
                    self.motion[i] =
                        Motion::Sliding(if f > T::zero() { T::one() } else { -T::one() });
                }
            }
        } else {
            self.motion[i] = Motion::Sliding(T::one());
        }
        self.motion[i]
    }

    /// After a sub-step from `s` to `n` in mode `mode`: sticking, end stops,
    /// obstacles; stores the state.
    fn finish_substep(&mut self, i: usize, s: &State<T>, mut n: State<T>, mode: Motion<T>) {
        let axis = self.config.axes[i];
        let half = self.config.model.cylinder.half_stroke();
        // Sliding -> stuck when the velocity reaches zero within the sub-step.
        if axis.friction == FrictionModel::Stribeck {
            if let Motion::Sliding(dir) = mode {
                if n[V] * dir <= T::zero() {
                    n[V] = T::zero();
                    self.motion[i] = Motion::Stuck;
                }
            }
        }
        // Inelastic end stops.
        if n[X] >= half {
            n[X] = half;
            if n[V] > T::zero() {
                n[V] = T::zero();
                if axis.friction == FrictionModel::Stribeck {
                    self.motion[i] = Motion::Stuck;
                }
            }
        } else if n[X] <= -half {
            n[X] = -half;
            if n[V] < T::zero() {
                n[V] = T::zero();
                if axis.friction == FrictionModel::Stribeck {
                    self.motion[i] = Motion::Stuck;
                }
            }
        }
        if self.blocked[i] {
            n[X] = s[X];
            n[V] = T::zero();
            self.motion[i] = Motion::Stuck;
        }
        self.state[i] = n;
    }

    /// One sub-step of axis `i` with the W-method (areas: the path areas at
    /// its start); returns the path areas at its end.
    ///
    /// Events inside the sub-step are located and the sub-step is split
    /// there (the split costs two extra W-steps, only at events): a stuck
    /// piston whose applied force passes the breakaway force within the
    /// sub-step starts sliding at the crossing; a sliding piston that
    /// reaches an end stop stops there; a sliding (stick-slip) piston whose
    /// velocity reaches zero sticks there. The crossing is linear
    /// interpolation between the sub-step's ends. Without the split these
    /// events would fall on the sub-step grid (a first-order timing error:
    /// at 2.5 m/s into a stop, 0.1 ms late is 0.25 mm of extra stroke
    /// compressed into the chamber's pressure).
    fn substep_ros2(&mut self, i: usize, h: T, areas0: PortAreas<T>) -> PortAreas<T> {
        let s = self.state[i];
        let mode = self.update_motion(i, &s);
        let step = self.spool_steps[i];
        let (n, areas1) = self.ros2(i, &s, h, mode, &areas0, &step);
        let axis = self.config.axes[i];
        let half = self.config.model.cylinder.half_stroke();
        let zero = T::zero();
        let one = T::one();
        // The event and where in the sub-step it falls.
        let mut theta = one;
        let mut next = mode;
        // Which stop the event is (+1 upper, -1 lower, 0: not a stop).
        let mut stop = 0i8;
        match mode {
            Motion::Stuck => {
                if axis.friction == FrictionModel::Stribeck && !self.blocked[i] {
                    let (f0, f1) = (self.applied_force(i, &s), self.applied_force(i, &n));
                    let into_upper = s[X] >= half && f1 > zero;
                    let into_lower = s[X] <= -half && f1 < zero;
                    if f1.abs() > axis.stiction && !into_upper && !into_lower {
                        let limit = if f1 > zero {
                            axis.stiction
                        } else {
                            -axis.stiction
                        };
                        theta = (limit - f0) / (f1 - f0);
                        next = Motion::Sliding(if f1 > zero { one } else { -one });
                    }
                }
            }
            Motion::Sliding(dir) => {
                if n[X] > half && s[X] < half {
                    theta = (half - s[X]) / (n[X] - s[X]);
                    stop = 1;
                } else if n[X] < -half && s[X] > -half {
                    theta = (-half - s[X]) / (n[X] - s[X]);
                    stop = -1;
                }
                if axis.friction == FrictionModel::Stribeck
                    && n[V] * dir <= zero
                    && s[V] * dir > zero
                {
                    let at_rest = s[V] / (s[V] - n[V]);
                    if at_rest < theta {
                        theta = at_rest;
                        stop = 0;
                    }
                }
                // Stribeck: stuck after either event; the other laws slide on
                // (they have no static friction; at a stop the next sub-step
                // clamps again).
                next = if axis.friction == FrictionModel::Stribeck {
                    Motion::Stuck
                } else {
                    mode
                };
            }
        }
        if !(theta > zero && theta < one) {
            self.finish_substep(i, &s, n, mode);
            return areas1;
        }
        // Split: up to the event, the event, the rest in the new mode.
        let h1 = h * theta;
        let h2 = h - h1;
        let (f, z) = (axis.valve_frequency, axis.valve_damping);
        let (mut m, areas_m) = self.ros2(i, &s, h1, mode, &areas0, &SpoolSteps::new(f, z, h1));
        if let Motion::Sliding(_) = mode {
            if stop != 0 {
                // At the stop (the interpolation puts the piston next to
                // it): inelastic, the outward velocity is zeroed.
                let at_upper = stop > 0;
                m[X] = if at_upper { half } else { -half };
                if (at_upper && m[V] > zero) || (!at_upper && m[V] < zero) {
                    m[V] = zero;
                }
            } else {
                // At rest; stay inside the stroke.
                m[X] = clamp(m[X], -half, half);
            }
            if axis.friction == FrictionModel::Stribeck {
                // Stopped by the stop or at rest: stuck.
                m[V] = zero;
            }
        }
        self.motion[i] = next;
        let (n2, areas2) = self.ros2(i, &m, h2, next, &areas_m, &SpoolSteps::new(f, z, h2));
        self.finish_substep(i, &s, n2, next);
        areas2
    }

    /// One W-step (ROS2) of length `h` of axis `i` from `s` in mode `mode`
    /// (`areas0`: the path areas at the start, `step`: the spool transition
    /// over `h`): the state at its end and the path areas there.
    fn ros2(
        &self,
        i: usize,
        s: &State<T>,
        h: T,
        mode: Motion<T>,
        areas0: &PortAreas<T>,
        step: &SpoolSteps<T>,
    ) -> (State<T>, PortAreas<T>) {
        // The spool, exactly, at the quarters of the step, and the path
        // areas there. Under bang-bang commands the spool sweeps the valve
        // map's kinks within a sub-step; the flow integrates A(t) K(t), so
        // the two stages take the areas' composite-Simpson mean over the
        // step minus and plus 2 M1 (M1 its first moment about the middle,
        // over h^2): with the stages' equal weights that integrates A K
        // exactly for K linear in t. Areas at the stage times alone were
        // off by ~200 Pa there, a 3-point rule by ~100 Pa. Both sets stay
        // >= 0 for areas >= 0.
        let (spool1, rate1, areas1, stage_areas) = if self.config.axes[i].spool_dynamics {
            let u = self.command[i];
            let (mut sp, mut rt) = (s[SPOOL], s[SPOOL_RATE]);
            let mut a = [*areas0; 5];
            for ak in a.iter_mut().skip(1) {
                (sp, rt) = step.quarter.advance(sp, rt, u);
                *ak = self.areas_at(i, sp);
            }
            let w = c::<T>(1.0 / 12.0);
            let (two, four) = (c::<T>(2.0), c::<T>(4.0));
            let pair = |v: [T; 5]| {
                let mean = (v[0] + four * (v[1] + v[3]) + two * v[2] + v[4]) * w;
                let moment = (v[4] - v[0] + two * (v[3] - v[1])) * w;
                (mean - moment, mean + moment)
            };
            let (sa0, sa1) = pair(a.map(|x| x.supply_a));
            let (ae0, ae1) = pair(a.map(|x| x.a_exhaust));
            let (sb0, sb1) = pair(a.map(|x| x.supply_b));
            let (be0, be1) = pair(a.map(|x| x.b_exhaust));
            let first = PortAreas {
                supply_a: sa0,
                a_exhaust: ae0,
                supply_b: sb0,
                b_exhaust: be0,
            };
            let second = PortAreas {
                supply_a: sa1,
                a_exhaust: ae1,
                supply_b: sb1,
                b_exhaust: be1,
            };
            (sp, rt, a[4], (first, second))
        } else {
            (s[SPOOL], s[SPOOL_RATE], *areas0, (*areas0, *areas0))
        };
        let gh = h * c::<T>(ROS2_GAMMA);
        let (f0, j) = self.rhs::<true>(i, s, &stage_areas.0, mode);
        let one = T::one();
        // W = I - gamma h J with J's lower-triangular pattern per block:
        // (p, m, air_in, air_out) on p, and (x, v) on v.
        // Three reciprocals from one division (each factor is near or above
        // 1: the slopes in J are <= 0 but for the compression's, |gamma A
        // v / V| h < 0.1).
        let (da, db, dv) = (one - gh * j.pa, one - gh * j.pb, one - gh * j.v);
        let r = one / (da * db * dv);
        let (wpa, wpb, wv) = (db * dv * r, da * dv * r, da * db * r);
        let solve = |r: &State<T>| -> State<T> {
            let mut k = *r;
            k[PA] = r[PA] * wpa;
            k[PB] = r[PB] * wpb;
            let (ga, gb) = (gh * k[PA], gh * k[PB]);
            k[MA] = r[MA] + (j.in_a - j.out_a) * ga;
            k[MB] = r[MB] + (j.in_b - j.out_b) * gb;
            k[AIR_IN] = r[AIR_IN] + j.in_a * ga + j.in_b * gb;
            k[AIR_OUT] = r[AIR_OUT] + j.out_a * ga + j.out_b * gb;
            k[V] = r[V] * wv;
            k[X] = r[X] + gh * k[V];
            k
        };
        let k1 = solve(&f0);
        let mut s1 = *s + k1 * h;
        s1[SPOOL] = spool1;
        s1[SPOOL_RATE] = rate1;
        let (f1, _) = self.rhs::<false>(i, &s1, &stage_areas.1, mode);
        let k2 = solve(&(f1 - k1 * c::<T>(2.0)));
        let mut n = *s + (k1 * c::<T>(1.5) + k2 * c::<T>(0.5)) * h;
        n[SPOOL] = spool1;
        n[SPOOL_RATE] = rate1;
        (n, areas1)
    }

    /// The right-hand side of axis `i` (spool entries zero: the spool is
    /// advanced exactly) and, with `JAC`, the slopes the W-method uses.
    #[inline]
    fn rhs<const JAC: bool>(
        &self,
        i: usize,
        s: &State<T>,
        areas: &PortAreas<T>,
        mode: Motion<T>,
    ) -> (State<T>, Slopes<T>) {
        let m = &self.config.model;
        let axis = &self.config.axes[i];
        let g: &Gas<T> = &m.gas;
        let cyl = &m.cylinder;
        let zero = T::zero();
        let one = T::one();
        let ts = g.t_supply;
        let k = &self.consts;
        let (va, vb) = cyl.volumes(s[X]);
        let law = &self.law;
        // Per chamber one division gives 1/V, 1/p and 1/m (from 1/(V p m));
        // T = p V / (m R), base = c1 / sqrt(T).
        let chamber = |p: T, v: T, mass: T| -> (T, T, T, T) {
            let pv = p * v;
            let r = one / (pv * mass);
            let (inv_v, inv_p) = (p * mass * r, v * mass * r);
            match self.config.thermodynamics {
                Thermodynamics::IdealGas => {
                    let t = pv * pv * r * k.inv_r;
                    if t > zero && t.is_finite() {
                        // 1/T = m R / (p V) = m^2 R r.
                        (
                            inv_v,
                            inv_p,
                            t,
                            law.c1 * crate::num::sqrt(mass * mass * r * g.r),
                        )
                    } else {
                        (one / v, one / p, ts, k.base_supply)
                    }
                }
                Thermodynamics::Polytropic => {
                    let t = self.polytropic(p);
                    (one / v, one / p, t, law.c1 / crate::num::sqrt(t))
                }
            }
        };
        let (iva, ipa, ta, ba) = chamber(s[PA], va, s[MA]);
        let (ivb, ipb, tb, bb) = chamber(s[PB], vb, s[MB]);
        let (ps, ips, bs) = (k.ps, k.inv_ps, k.base_supply);
        let (p0, ip0) = (k.p0, k.inv_p0);
        // Per path: (flux, d/d node 1, d/d node 2).
        let (k_sa, _, d_sa) = law.path_flux_fast::<JAC>(ps, ips, bs, s[PA], ipa, ba);
        let (k_ae, d_ae, _) = law.path_flux_fast::<JAC>(s[PA], ipa, ba, p0, ip0, bs);
        let (k_sb, _, d_sb) = law.path_flux_fast::<JAC>(ps, ips, bs, s[PB], ipb, bb);
        let (k_be, d_be, _) = law.path_flux_fast::<JAC>(s[PB], ipb, bb, p0, ip0, bs);
        let m_sa = areas.supply_a * k_sa;
        let m_ae = areas.a_exhaust * k_ae;
        let m_sb = areas.supply_b * k_sb;
        let m_be = areas.b_exhaust * k_be;
        // Enthalpy carried at the upstream temperature.
        let up = |mdot: T, t_pos: T, t_neg: T| if mdot >= zero { t_pos } else { t_neg };
        let (t_sa, t_ae) = (up(m_sa, ts, ta), up(m_ae, ta, ts));
        let (t_sb, t_be) = (up(m_sb, ts, tb), up(m_be, tb, ts));
        let ha = m_sa * t_sa - m_ae * t_ae;
        let hb = m_sb * t_sb - m_be * t_be;
        let (sa, sb) = cyl.heat_areas(s[X]);
        let qa = m.heat_transfer * sa * (ts - ta);
        let qb = m.heat_transfer * sb * (ts - tb);
        let v = s[V];
        let av = cyl.area * v;
        let mut d = State::zeros();
        // docs/model.md §2.3 (thermo::chamber_pressure_rate), times 1/V.
        d[PA] = (k.gamma_r * ha - g.gamma * av * s[PA] + k.gamma_m1 * qa) * iva;
        d[PB] = (k.gamma_r * hb + g.gamma * av * s[PB] + k.gamma_m1 * qb) * ivb;
        d[MA] = m_sa - m_ae;
        d[MB] = m_sb - m_be;
        d[AIR_IN] = m_sa + m_sb;
        d[AIR_OUT] = m_ae + m_be;
        let f = cyl.area * (s[PA] - s[PB]) - self.load[i];
        let mut damping = zero;
        match (axis.friction, mode) {
            (_, Motion::Stuck) => {}
            (FrictionModel::Stribeck, Motion::Sliding(dir)) => {
                let fr = axis.viscous * v
                    + dir
                        * stribeck_magnitude_inv(
                            v.abs(),
                            axis.coulomb,
                            axis.stiction,
                            self.inv_vs[i],
                        );
                d[X] = v;
                d[V] = (f - fr) * self.inv_mass[i];
                // The Stribeck slope is negative (it does not damp): only
                // the viscous part goes into the matrix.
                damping = axis.viscous;
            }
            (FrictionModel::StribeckTanh, Motion::Sliding(_)) => {
                let shape = (v / c::<T>(1e-4)).tanh();
                let mag = stribeck_magnitude(
                    v.abs(),
                    axis.coulomb,
                    axis.stiction,
                    axis.stribeck_velocity,
                );
                let fr = axis.viscous * v + shape * mag;
                d[X] = v;
                d[V] = (f - fr) / axis.mass;
                if JAC {
                    damping = axis.viscous + mag * (T::one() - shape * shape) * c::<T>(1e4);
                }
            }
            (FrictionModel::Smooth, Motion::Sliding(_)) => {
                let fr = axis.viscous * v + axis.coulomb * smooth_sign(v);
                d[X] = v;
                d[V] = (f - fr) / axis.mass;
                if JAC {
                    damping = axis.viscous + axis.coulomb * smooth_sign_derivative(v);
                }
            }
        }
        let slopes = if JAC {
            let grv = k.gamma_r;
            let (g_sa, g_ae) = (areas.supply_a * d_sa, areas.a_exhaust * d_ae);
            let (g_sb, g_be) = (areas.supply_b * d_sb, areas.b_exhaust * d_be);
            Slopes {
                pa: (grv * (t_sa * g_sa - t_ae * g_ae) - g.gamma * av) * iva,
                pb: (grv * (t_sb * g_sb - t_be * g_be) + g.gamma * av) * ivb,
                in_a: g_sa,
                out_a: g_ae,
                in_b: g_sb,
                out_b: g_be,
                v: -damping * self.inv_mass[i],
            }
        } else {
            Slopes {
                pa: zero,
                pb: zero,
                in_a: zero,
                out_a: zero,
                in_b: zero,
                out_b: zero,
                v: zero,
            }
        };
        (d, slopes)
    }

    fn applied_force(&self, i: usize, s: &State<T>) -> T {
        self.config.model.cylinder.area * (s[PA] - s[PB]) - self.load[i]
    }

    fn substep(&mut self, i: usize, h: T) {
        let s = self.state[i];
        let mode = self.update_motion(i, &s);
        let k1 = self.derivative(i, &s, mode);
        let half_h = h * c(0.5);
        let k2 = self.derivative(i, &(s + k1 * half_h), mode);
        let k3 = self.derivative(i, &(s + k2 * half_h), mode);
        let k4 = self.derivative(i, &(s + k3 * h), mode);
        let two: T = c(2.0);
        let sixth: T = h / c::<T>(6.0);
        let n: State<T> = s + (k1 + (k2 + k3) * two + k4) * sixth;
        self.finish_substep(i, &s, n, mode);
    }

    /// The chamber temperatures of a state (the ideal gas law, or the
    /// polytropic law); the supply temperature where they are undefined.
    fn temperatures(&self, s: &State<T>) -> (T, T) {
        let m = &self.config.model;
        match self.config.thermodynamics {
            Thermodynamics::Polytropic => (self.polytropic(s[PA]), self.polytropic(s[PB])),
            Thermodynamics::IdealGas => {
                let (va, vb) = m.cylinder.volumes(s[X]);
                let t = |p: T, v: T, mass: T| {
                    let t = p * v / (mass * m.gas.r);
                    if t > T::zero() && t.is_finite() {
                        t
                    } else {
                        m.gas.t_supply
                    }
                };
                (t(s[PA], va, s[MA]), t(s[PB], vb, s[MB]))
            }
        }
    }

    /// The whole right-hand side for RK4: [`Rig::rhs`] (the one model of
    /// the chambers, flows and friction) at the path areas of the current
    /// spool position, plus the spool's own 2nd-order dynamics.
    fn derivative(&self, i: usize, s: &State<T>, mode: Motion<T>) -> State<T> {
        let axis = &self.config.axes[i];
        let areas = self.areas_at(i, s[SPOOL]);
        let (mut d, _) = self.rhs::<false>(i, s, &areas, mode);
        if axis.spool_dynamics {
            let u = self.command[i];
            let wn = c::<T>(2.0) * T::pi() * axis.valve_frequency;
            d[SPOOL] = s[SPOOL_RATE];
            d[SPOOL_RATE] =
                wn * wn * (u - s[SPOOL]) - c::<T>(2.0) * axis.valve_damping * wn * s[SPOOL_RATE];
        }
        d
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::{vec, vec::Vec};

    /// The segment index by counting the points below the offset (the
    /// lookup before the bucket table).
    fn counted<T: RealField + Copy>(f: &FastMap<T>, offset: T) -> T {
        let last = f.len - 1;
        let o = clamp(offset.abs(), T::zero(), f.offsets[last]);
        let mut k = 1usize;
        for &p in f.offsets[1..last].iter() {
            k += usize::from(o > p);
        }
        f.areas[k - 1] + f.slopes[k] * (o - f.offsets[k - 1])
    }

    fn tables<T: RealField + Copy>() -> Vec<ValveMap<T>> {
        let v = |x: &[f64]| x.iter().map(|&x| c::<T>(x)).collect::<Vec<T>>();
        let (lo, hi) = (T::zero(), c(10.0));
        let mut out = vec![ValveMap::paper()];
        // Narrow segments (more than the 64 buckets can separate), a
        // two-point table, and the full 16 points.
        let narrow = v(&[0.0, 1e-3, 2e-3, 0.5, 0.5001, 3.0, 5.0]);
        let narrow_a = v(&[0.0, 1e-9, 2e-9, 1e-7, 2e-7, 3e-6, 5e-6]);
        let two = v(&[0.0, 5.0]);
        let two_a = v(&[1e-9, 5e-6]);
        let full: Vec<f64> = (0..MAX_POINTS).map(|k| 0.3 * k as f64).collect();
        let full_a: Vec<f64> = (0..MAX_POINTS).map(|k| 1e-7 * (k * k) as f64).collect();
        for (o, a) in [(narrow, narrow_a), (two, two_a), (v(&full), v(&full_a))] {
            if let Ok(m) = ValveMap::new(&o, &a, c(5.0), lo, hi) {
                out.push(m);
            }
        }
        assert_eq!(out.len(), 4, "every table is valid");
        out
    }

    fn bucket_lookup_is_the_counted_lookup<T: RealField + Copy>() {
        for map in tables::<T>() {
            let f = FastMap::new(&map);
            let full = f.offsets[f.len - 1];
            // A fine sweep past both ends, every point and its neighbours.
            let mut probes: Vec<T> = (0..=20_000)
                .map(|k| full * c::<T>(-1.2 + 2.4 * k as f64 / 20_000.0))
                .collect();
            for &p in &f.offsets[..f.len] {
                let d = p * c::<T>(1e-6) + c::<T>(1e-12);
                probes.extend([p, p - d, p + d, -p]);
            }
            probes.push(T::zero() / T::zero());
            for o in probes {
                let (a, b) = (f.area(o), counted(&f, o));
                assert!(
                    a == b || (a.partial_cmp(&a).is_none() && b.partial_cmp(&b).is_none()),
                    "offset {o:?}: {a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn bucket_lookup_is_the_counted_lookup_f64() {
        bucket_lookup_is_the_counted_lookup::<f64>();
    }

    #[test]
    fn bucket_lookup_is_the_counted_lookup_f32() {
        bucket_lookup_is_the_counted_lookup::<f32>();
    }
}
