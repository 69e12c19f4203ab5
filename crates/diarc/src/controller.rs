//! The DIARC synchronization controller: validated configuration
//! ([`Diarc`]), state ([`DiarcState`]), one update per sample period, and
//! the convenience [`Controller`] that owns both.

use crate::antiwindup::{against, StallMonitor, WindupReport};
use crate::compensation::{euler_steps, projected_rates};
use crate::config::DiarcConfig;
use crate::error::Error;
use crate::estimation::{AxisEstimator, EstimationReport, EstimatorInput};
use crate::fault::{Bounds, FaultKind, MeasurementFault, Resume};
use crate::options::LawOptions;
use crate::supervisor::{SupervisorStatus, SyncSupervisor};
use crate::terms::{LoadFlowTerms, LoadPressureTerms, ValveDirection};
use crate::trajectory::{Reference, Trajectory};
use nalgebra::{RealField, SVector, Vector3};
use pneu_model::{
    convert as c, known_pressure_term, ChamberConditions, FlowLaw, Measurement, PathCoefficients,
    PolytropicLaw,
};
use rlse::{RegressorFilter, Rls};

/// A synchronization controller for N axes: one call per sample period.
pub trait SyncController<T: RealField + Copy, const N: usize> {
    /// One period: the measurement and the (common) reference in, the valve
    /// commands out (V, inside the valve's range, [0, 10] V by default).
    fn step(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N>;
    /// Back to the initial state.
    fn reset(&mut self);
}

/// Why a period did not run the control law normally.
///
/// A field-less enum (its discriminant is a stable code, see
/// [`Fault::code`]); the measurement faults carry their detail (axis,
/// signal, kind) in [`Diagnostics::measurement_fault`]. In every variant
/// but `NonFiniteDemand` the period is a fault period: the safe command
/// ([`crate::FaultPolicy::safe_command`]) on every axis and no state update.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Fault {
    /// A measured value was NaN or infinite (detail in
    /// [`Diagnostics::measurement_fault`]).
    NonFiniteMeasurement,
    /// The reference was NaN or infinite.
    NonFiniteReference,
    /// The law produced a non-finite q_Ld on some axis (overflow with
    /// absurd but finite data): that valve gets its safe command, the
    /// states are kept finite. Not a fault period otherwise.
    NonFiniteDemand,
    /// A measured value was finite but implausible: a position beyond the
    /// stops by more than the margin, a pressure outside (0, 1.5 p_s], a
    /// speed above the limit (detail in [`Diagnostics::measurement_fault`]).
    MeasurementOutOfRange,
    /// The supply pressure is too low to move the pistons.
    SupplyLow,
    /// The measurement is valid again but a measurement fault latched under
    /// [`crate::Resume::Rearm`]: waiting for [`Controller::rearm`].
    AwaitingRearm,
}

impl Fault {
    /// A stable numeric code: 1 + the variant's position in declaration
    /// order (0 is left for "no fault"), the same as `fault as u32 + 1`.
    pub fn code(self) -> u32 {
        self as u32 + 1
    }

    /// The fault of a rejected measurement.
    pub fn of_measurement(f: &MeasurementFault) -> Self {
        match f.kind {
            FaultKind::NonFinite => Fault::NonFiniteMeasurement,
            FaultKind::OutOfRange => Fault::MeasurementOutOfRange,
            FaultKind::Low => Fault::SupplyLow,
        }
    }

    /// Whether this is a fault period (safe command, nothing updated).
    pub fn is_fault_period(self) -> bool {
        !matches!(self, Fault::NonFiniteDemand)
    }
}

/// Everything the controller computed in one period, for tuning and
/// logging. Estimates (theta1, theta2, dc1, dc2) are the values the law
/// used in this period, before this period's updates.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Diagnostics<T: RealField + Copy, const N: usize> {
    /// Tracking error e, m.
    pub e: SVector<T, N>,
    /// Synchronization error sigma = T e, m.
    pub sigma: SVector<T, N>,
    /// Coupled position error E, m.
    pub e_c: SVector<T, N>,
    /// Its derivative Ed, m/s.
    pub e_c_dot: SVector<T, N>,
    /// Sliding variable r, m/s.
    pub r: SVector<T, N>,
    /// Integral of sigma, Z, m s (before this period's update).
    pub z: SVector<T, N>,
    /// Desired load pressure p_Ld, Pa.
    pub p_ld: SVector<T, N>,
    /// The parts of p_Ld.
    pub p_ld_terms: LoadPressureTerms<T, N>,
    /// Pressure error e_p = pL - p_Ld, Pa.
    pub e_p: SVector<T, N>,
    /// Desired load flow q_Ld, Pa/s.
    pub q_ld: SVector<T, N>,
    /// The parts of q_Ld.
    pub q_ld_terms: LoadFlowTerms<T, N>,
    /// Calculable derivative pdot_Ldc, Pa/s.
    pub pdot_ldc: SVector<T, N>,
    /// Model acceleration xdd_hat, m/s^2.
    pub xddot_hat: SVector<T, N>,
    /// Effective area demanded by Step 3, m^2 (see [`crate::ValveDemand`]).
    pub valve_area: SVector<T, N>,
    /// Direction chosen by Step 3.
    pub valve_direction: [ValveDirection; N],
    /// Command before the clamp, V (equal to the output unless clamped).
    pub u_unclamped: SVector<T, N>,
    /// theta1_hat per axis: [b, A_f, -F_L + f_n].
    pub theta1: [Vector3<T>; N],
    /// theta2_hat per axis.
    pub theta2: SVector<T, N>,
    /// thetadot1_hat used in pdot_Ldc (the estimator's last rate).
    pub theta1_rate: [Vector3<T>; N],
    /// dc1_hat, N.
    pub dc1: SVector<T, N>,
    /// Its projected rate, N/s.
    pub dc1_rate: SVector<T, N>,
    /// dc2_hat, Pa/s.
    pub dc2: SVector<T, N>,
    /// Its projected rate.
    pub dc2_rate: SVector<T, N>,
    /// Polytropic chamber temperatures T_a, K.
    pub temperature_a: SVector<T, N>,
    /// Polytropic chamber temperatures T_b, K.
    pub temperature_b: SVector<T, N>,
    /// Known pressure term F_p, Pa/s.
    pub f_p: SVector<T, N>,
    /// The estimators' filtered regression of this period.
    pub estimation: [EstimationReport<T>; N],
    /// `None` in normal operation.
    pub fault: Option<Fault>,
    /// The rejected signal of a measurement fault (axis, signal, kind).
    pub measurement_fault: Option<MeasurementFault>,
    /// What the anti-windup held in this period.
    pub anti_windup: WindupReport<N>,
}

impl<T: RealField + Copy, const N: usize> Diagnostics<T, N> {
    /// The fault code of this period: 0 in normal operation, else
    /// [`Fault::code`].
    pub fn fault_code(&self) -> u32 {
        self.fault.map_or(0, Fault::code)
    }

    fn idle(
        state: &DiarcState<T, N>,
        fault: Fault,
        measurement_fault: Option<MeasurementFault>,
    ) -> Self {
        let z = SVector::zeros();
        let zt = LoadPressureTerms {
            model: z,
            compensation: z,
            feedback: z,
            robust: z,
        };
        Self {
            e: z,
            sigma: z,
            e_c: z,
            e_c_dot: z,
            r: z,
            z: state.z,
            p_ld: z,
            p_ld_terms: zt,
            e_p: z,
            q_ld: z,
            q_ld_terms: LoadFlowTerms {
                coupling: z,
                known: z,
                offset: z,
                feedforward: z,
                feedback: z,
                compensation: z,
                robust: z,
            },
            pdot_ldc: z,
            xddot_hat: z,
            valve_area: z,
            valve_direction: [ValveDirection::TowardsA; N],
            u_unclamped: z,
            theta1: state.theta1(),
            theta2: state.theta2(),
            theta1_rate: [Vector3::zeros(); N],
            dc1: state.dc1,
            dc1_rate: z,
            dc2: state.dc2,
            dc2_rate: z,
            temperature_a: z,
            temperature_b: z,
            f_p: z,
            estimation: [EstimationReport::held(); N],
            fault: Some(fault),
            measurement_fault,
            anti_windup: WindupReport::none(),
        }
    }
}

/// One period's result: the valve commands and the diagnostics.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Output<T: RealField + Copy, const N: usize> {
    /// Valve commands, V, clamped to the valve's range.
    pub u: SVector<T, N>,
    /// What the controller computed.
    pub diagnostics: Diagnostics<T, N>,
}

/// The validated DIARC configuration plus everything precomputed from it
/// (the discretized filter, the combined gains, `T^T` and `T^T T`). Holds
/// no state: [`Diarc::update`] takes a [`DiarcState`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Diarc<T: RealField + Copy, const N: usize> {
    pub(crate) cfg: DiarcConfig<T, N>,
    /// The options beyond the paper ([`LawOptions::paper`] for [`Diarc::new`]).
    pub(crate) opts: LawOptions<T>,
    pub(crate) filter: RegressorFilter<T>,
    rls1: Rls<T, 3>,
    rls2: Rls<T, 1>,
    /// K_r = K_p + h1^2 / (4 eta1).
    pub(crate) k_r: SVector<T, N>,
    /// h1^2 / (4 eta1).
    pub(crate) robust1: SVector<T, N>,
    /// h2^2 / (4 eta2).
    pub(crate) robust2: SVector<T, N>,
    /// The fast compensation's rate in use: gamma_c1, or a valve
    /// governor's scale of it ([`crate::extended`], section 6).
    pub(crate) fast_rate: SVector<T, N>,
    /// The synchronization gain in use: K_sigma, or a valve governor's
    /// scale of it ([`crate::extended`], section 6).
    pub(crate) sync_gain: SVector<T, N>,
    pub(crate) inv_area: T,
    pub(crate) inv_mass: T,
    /// The orifice law with its constants evaluated once (C1 costs a pow).
    pub(crate) flow_law: FlowLaw<T>,
    /// Eq. 6 with its constants evaluated once.
    polytropic: PolytropicLaw<T>,
    bounds: Bounds<T>,
}

/// The controller's state: the integral Z of sigma, dc1_hat, dc2_hat, the
/// per-axis estimators with their filters, and the command applied in the
/// previous period.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct DiarcState<T: RealField + Copy, const N: usize> {
    z: SVector<T, N>,
    dc1: SVector<T, N>,
    dc2: SVector<T, N>,
    estimators: [AxisEstimator<T>; N],
    u_prev: SVector<T, N>,
    started: bool,
    /// The filters restart at rest on the next valid period (after a fault
    /// period).
    restart: bool,
    /// A measurement fault latched under `Resume::Rearm`.
    latched: bool,
    stall: StallMonitor<N>,
    supervisor: SyncSupervisor<T>,
    /// Which axes' estimators update this period: the valid periods so
    /// far modulo [`LawOptions::estimation_stride`].
    estimation_phase: u32,
}

impl<T: RealField + Copy, const N: usize> DiarcState<T, N> {
    /// The integral of sigma, Z.
    pub fn integral(&self) -> &SVector<T, N> {
        &self.z
    }

    /// dc1_hat.
    pub fn dc1(&self) -> &SVector<T, N> {
        &self.dc1
    }

    /// dc2_hat.
    pub fn dc2(&self) -> &SVector<T, N> {
        &self.dc2
    }

    /// theta1_hat per axis.
    pub fn theta1(&self) -> [Vector3<T>; N] {
        core::array::from_fn(|i| {
            self.estimators
                .get(i)
                .map_or(Vector3::zeros(), |e| e.theta1())
        })
    }

    /// theta2_hat per axis.
    pub fn theta2(&self) -> SVector<T, N> {
        SVector::from_fn(|i, _| self.estimators.get(i).map_or(T::zero(), |e| e.theta2()))
    }

    /// thetadot1_hat per axis (the estimators' last rates).
    pub fn theta1_rate(&self) -> [Vector3<T>; N] {
        core::array::from_fn(|i| {
            self.estimators
                .get(i)
                .map_or(Vector3::zeros(), |e| e.theta1_rate())
        })
    }

    /// The estimator of axis `i`.
    pub fn estimator(&self, i: usize) -> Option<&AxisEstimator<T>> {
        self.estimators.get(i)
    }

    /// The command applied in the previous period (the centre before the
    /// first).
    pub fn last_command(&self) -> &SVector<T, N> {
        &self.u_prev
    }

    /// Whether the first finite measurement has been seen.
    pub fn started(&self) -> bool {
        self.started
    }

    /// Whether a measurement fault has latched (under
    /// [`crate::Resume::Rearm`]) and the controller waits for
    /// [`DiarcState::rearm`].
    pub fn awaiting_rearm(&self) -> bool {
        self.latched
    }

    /// Clear a latched measurement fault: the next period with a valid
    /// measurement runs the law again (filters restarted at rest). A no-op
    /// if nothing latched.
    pub fn rearm(&mut self) {
        self.latched = false;
    }

    /// The anti-windup's stall counters.
    pub fn stall_monitor(&self) -> &StallMonitor<N> {
        &self.stall
    }

    /// The synchronization supervisor of [`Diarc::update_tracking`].
    pub fn supervisor(&self) -> &SyncSupervisor<T> {
        &self.supervisor
    }
}

impl<T: RealField + Copy, const N: usize> Diarc<T, N> {
    /// Validate `cfg` and precompute: the paper's law
    /// ([`LawOptions::paper`]).
    pub fn new(cfg: DiarcConfig<T, N>) -> Result<Self, Error> {
        Self::with_options(cfg, LawOptions::paper())
    }

    /// Validate `cfg` and `opts` and precompute: the law with the options
    /// beyond the paper (as [`crate::extended`] runs it).
    pub fn with_options(cfg: DiarcConfig<T, N>, opts: LawOptions<T>) -> Result<Self, Error> {
        cfg.validate()?;
        opts.validate()?;
        let (c1, c2) = cfg.estimator_configs();
        let est = |config, error| Error::Estimator { config, error };
        // With a stride k each estimator updates every k-th period: its
        // Euler step is k Ts.
        let (mut c1, mut c2) = (c1, c2);
        if opts.estimation_stride > 1 {
            let k: T = c(f64::from(opts.estimation_stride));
            c1.ts *= k;
            c2.ts *= k;
        }
        let rls1 = Rls::new(c1).map_err(|e| est("theta1", e))?;
        let rls2 = Rls::new(c2).map_err(|e| est("theta2", e))?;
        let filter = RegressorFilter::new(cfg.filter, cfg.ts).map_err(|e| est("filter", e))?;
        let four: T = c(4.0);
        let robust1 = SVector::from_fn(|i, _| cfg.h1[i] * cfg.h1[i] / (four * cfg.eta1[i]));
        let robust2 = SVector::from_fn(|i, _| cfg.h2[i] * cfg.h2[i] / (four * cfg.eta2[i]));
        Ok(Self {
            cfg,
            opts,
            filter,
            rls1,
            rls2,
            k_r: cfg.k_p + robust1,
            robust1,
            robust2,
            fast_rate: cfg.gamma_c1,
            sync_gain: cfg.k_sigma,
            inv_area: T::one() / cfg.model.cylinder.area,
            inv_mass: T::one() / cfg.model.mass,
            flow_law: cfg.model.gas.flow_law(),
            polytropic: PolytropicLaw::new(cfg.model.gas.t_supply, cfg.model.polytropic_exponent),
            bounds: Bounds::new(
                &cfg.limits,
                cfg.model.cylinder.half_stroke(),
                cfg.model.supply_pressure,
            ),
        })
    }

    /// Check a measurement against [`DiarcConfig::limits`]: the first
    /// offending signal, or `None` if the measurement is valid.
    pub fn check_measurement(&self, m: &Measurement<T, N>) -> Option<MeasurementFault> {
        self.bounds.check(m)
    }

    /// The validated configuration.
    pub fn config(&self) -> &DiarcConfig<T, N> {
        &self.cfg
    }

    /// The options of the law beyond the paper ([`LawOptions::paper`]
    /// unless built with [`Diarc::with_options`]).
    pub fn options(&self) -> &LawOptions<T> {
        &self.opts
    }

    /// The discretized regressor filter.
    pub fn filter(&self) -> &RegressorFilter<T> {
        &self.filter
    }

    /// A fresh state: Z = 0, dc1 = dc2 = 0, estimates at theta0, previous
    /// command at the valve centre; the filters start on the first
    /// measurement.
    pub fn state(&self) -> DiarcState<T, N> {
        DiarcState {
            z: SVector::zeros(),
            dc1: SVector::zeros(),
            dc2: SVector::zeros(),
            estimators: [AxisEstimator::new(self.rls1, self.rls2); N],
            u_prev: SVector::repeat(self.cfg.model.valve.centre),
            started: false,
            restart: true,
            latched: false,
            stall: StallMonitor::new(),
            supervisor: SyncSupervisor::from_valid(self.cfg.supervisor),
            estimation_phase: 0,
        }
    }

    /// Put `state` back to [`Diarc::state`].
    pub fn reset(&self, state: &mut DiarcState<T, N>) {
        *state = self.state();
    }

    /// The chamber conditions (polytropic temperatures, volumes) of every
    /// axis.
    pub fn conditions(&self, m: &Measurement<T, N>) -> [ChamberConditions<T>; N] {
        core::array::from_fn(|i| {
            ChamberConditions::with_law(
                &self.cfg.model,
                &self.polytropic,
                m.x[i],
                m.xdot[i],
                m.pa[i],
                m.pb[i],
                m.p_supply,
            )
        })
    }

    /// One sample period. See the crate docs for the order of updates.
    ///
    /// Always inlined: a caller that reads only the commands
    /// ([`SyncController::step`]) lets the compiler drop the diagnostics
    /// (measured on the Cortex-M4F: fewer instructions per period, the same
    /// bits; the stack of `step` grows by ~260 bytes).
    #[inline(always)]
    pub fn update(
        &self,
        state: &mut DiarcState<T, N>,
        m: &Measurement<T, N>,
        reference: &Reference<T>,
    ) -> Output<T, N> {
        let cfg = &self.cfg;
        let model = &cfg.model;
        let measurement_fault = self.bounds.check(m);
        let fault = if let Some(f) = &measurement_fault {
            Some(Fault::of_measurement(f))
        } else if !reference.is_finite() {
            Some(Fault::NonFiniteReference)
        } else if state.latched {
            Some(Fault::AwaitingRearm)
        } else {
            None
        };
        if let Some(f) = fault {
            if measurement_fault.is_some() && cfg.fault_policy.resume == Resume::Rearm {
                state.latched = true;
            }
            return self.fault_period(state, f, measurement_fault);
        }

        // Known physics at this measurement.
        let cond = self.conditions(m);
        let paths: [PathCoefficients<T>; N] = core::array::from_fn(|i| {
            PathCoefficients::with_flow_law(model, &self.flow_law, &cond[i])
        });
        let f_p = SVector::<T, N>::from_fn(|i, _| known_pressure_term(model, &cond[i]));
        let p_load = m.pa - m.pb;
        // q_L of the command applied in the previous period at the current
        // pressures (nominal open-path model), plus F_p: the estimator's
        // known part of pLdot.
        let known_rate = SVector::<T, N>::from_fn(|i, _| {
            paths[i].load_flow(&model.valve.open_port_areas(state.u_prev[i])) + f_p[i]
        });
        let shapes = self.coulomb_shapes(&m.xdot, reference);
        let inputs: [EstimatorInput<T>; N] = core::array::from_fn(|i| EstimatorInput {
            x: m.x[i],
            xdot: m.xdot[i],
            coulomb_shape: shapes.measured[i],
            p_load: p_load[i],
            known_rate: known_rate[i],
        });
        if state.restart || !state.started {
            // First valid period, or the first after fault periods: every
            // filter channel at rest for this input (no derivative spike).
            for (e, inp) in state.estimators.iter_mut().zip(inputs.iter()) {
                e.start(inp);
            }
            state.started = true;
            state.restart = false;
        }

        let theta1 = state.theta1();
        let theta1_rate = state.theta1_rate();
        let theta2 = state.theta2();

        // Step 1.
        let demand = self.load_pressure_demand(
            &m.x, &m.xdot, &theta1, &state.dc1, &state.z, reference, &shapes,
        );
        let err = demand.errors;
        // Anti-windup: which axes are stalled, and in which direction (from
        // the previous commands, this velocity and this E).
        let aw = &cfg.anti_windup;
        let mut windup = WindupReport::<N>::none();
        if aw.enabled {
            state.stall.observe(&m.xdot, aw.stall_velocity);
            let force = SVector::<T, N>::from_fn(|i, _| {
                model.cylinder.area * p_load[i] + theta1.get(i).map_or(T::zero(), |t| t.z)
            });
            windup.stalled = state.stall.stalled(aw, &m.xdot, &err.e_c, &force);
        }
        let mut dc1_rate = projected_rates(&state.dc1, &err.r, &self.fast_rate, &cfg.dc1_max);
        for i in 0..N {
            if against(windup.stalled[i], dc1_rate[i]) {
                dc1_rate[i] = T::zero();
                windup.dc1_held[i] = true;
            }
        }
        let rate = self.load_pressure_rate(
            &m.x,
            &m.xdot,
            &p_load,
            &theta1,
            &theta1_rate,
            &dc1_rate,
            reference,
            &shapes,
        );
        // Step 2.
        let flow = self.load_flow_demand(
            &p_load,
            &demand.p_ld,
            &err.r,
            &f_p,
            &theta2,
            &rate.pdot_ldc,
            &state.dc2,
        );
        let mut dc2_rate = projected_rates(&state.dc2, &flow.e_p, &cfg.gamma_c2, &cfg.dc2_max);
        for i in 0..N {
            if against(windup.stalled[i], dc2_rate[i]) {
                dc2_rate[i] = T::zero();
                windup.dc2_held[i] = true;
            }
        }
        // Step 3.
        let mut valve = self.valve_command(&flow.q_ld, &paths);
        let u_unclamped = valve.u_unclamped;
        for i in 0..N {
            if valve.invalid[i] {
                valve.u[i] = cfg.fault_policy.safe_command[i];
            }
        }
        let u = valve.u;
        let fault = valve
            .invalid
            .iter()
            .any(|b| *b)
            .then_some(Fault::NonFiniteDemand);

        let diagnostics_base = (state.z, state.dc1, state.dc2);

        // State updates (forward Euler), then the estimators.
        let dz = err.sigma * cfg.ts;
        if windup.any() {
            let t = cfg.coupling.matrix();
            for j in 0..N {
                // dZ_j moves E_i by beta_i T_ji dZ_j.
                windup.z_held[j] =
                    (0..N).any(|i| against(windup.stalled[i], cfg.beta[i] * t[(j, i)] * dz[j]));
            }
        }
        let mut z_next = state.z + dz;
        for j in 0..N {
            if windup.z_held[j] {
                z_next[j] = state.z[j];
            }
        }
        if z_next.iter().all(|v| v.is_finite()) {
            if aw.enabled {
                for j in 0..N {
                    z_next[j] = pneu_model::clamp(z_next[j], -aw.z_max[j], aw.z_max[j]);
                }
            }
            state.z = z_next;
        }
        state.dc1 = euler_steps(&state.dc1, &dc1_rate, cfg.ts, &cfg.dc1_max);
        state.dc2 = euler_steps(&state.dc2, &dc2_rate, cfg.ts, &cfg.dc2_max);
        let a = model.cylinder.area;
        let stride = self.opts.estimation_stride;
        let phase = state.estimation_phase;
        state.estimation_phase = if phase + 1 >= stride { 0 } else { phase + 1 };
        let estimation: [EstimationReport<T>; N] =
            core::array::from_fn(|i| match (state.estimators.get_mut(i), inputs.get(i)) {
                (Some(e), Some(inp)) => e.update_scheduled(
                    &self.filter,
                    model.mass,
                    a,
                    inp,
                    self.opts.estimation_min_speed,
                    // stride >= 1 (validated): no division by zero
                    stride <= 1 || (i as u32) % stride == phase,
                ),
                _ => EstimationReport::held(),
            });
        state.u_prev = u;
        state
            .stall
            .record(&u, model.valve.command_min, model.valve.command_max);

        let (ta, tb) = (
            SVector::from_fn(|i, _| cond[i].ta),
            SVector::from_fn(|i, _| cond[i].tb),
        );
        Output {
            u,
            diagnostics: Diagnostics {
                e: err.e,
                sigma: err.sigma,
                e_c: err.e_c,
                e_c_dot: err.e_c_dot,
                r: err.r,
                z: diagnostics_base.0,
                p_ld: demand.p_ld,
                p_ld_terms: demand.terms,
                e_p: flow.e_p,
                q_ld: flow.q_ld,
                q_ld_terms: flow.terms,
                pdot_ldc: rate.pdot_ldc,
                xddot_hat: rate.xddot_hat,
                valve_area: valve.area,
                valve_direction: valve.direction,
                u_unclamped,
                theta1,
                theta2,
                theta1_rate,
                dc1: diagnostics_base.1,
                dc1_rate,
                dc2: diagnostics_base.2,
                dc2_rate,
                temperature_a: ta,
                temperature_b: tb,
                f_p,
                estimation,
                fault,
                measurement_fault: None,
                anti_windup: windup,
            },
        }
    }

    /// A fault period: the safe command on every axis, nothing updated
    /// (estimator rates 0), the filters restart on the next valid period.
    fn fault_period(
        &self,
        state: &mut DiarcState<T, N>,
        fault: Fault,
        measurement_fault: Option<MeasurementFault>,
    ) -> Output<T, N> {
        for e in state.estimators.iter_mut() {
            e.hold();
        }
        let safe = self.cfg.fault_policy.safe_command;
        state.u_prev = safe;
        state.restart = true;
        state.stall = StallMonitor::new();
        Output {
            u: safe,
            diagnostics: Diagnostics::idle(state, fault, measurement_fault),
        }
    }

    /// Clear a latched measurement fault ([`DiarcState::rearm`]).
    pub fn rearm(&self, state: &mut DiarcState<T, N>) {
        state.rearm();
    }

    /// One period that follows `traj` through the synchronization
    /// supervisor ([`crate::supervisor`]): the supervisor decides from this
    /// period's measured synchronization error (`T (x - x_d(tau))` at the
    /// current supervised time tau) whether the common reference runs,
    /// holds or ramps back up, then [`Diarc::update`] runs with that
    /// reference. A fault period (invalid measurement, latched fault) holds
    /// the supervised time too. `t` is the caller's (absolute) time, s.
    pub fn update_tracking<Tr: Trajectory<T> + ?Sized>(
        &self,
        state: &mut DiarcState<T, N>,
        m: &Measurement<T, N>,
        traj: &Tr,
        t: T,
    ) -> Tracking<T, N> {
        let valid = !state.latched && self.bounds.check(m).is_none();
        let reference = if valid {
            let x_d = traj.at(state.supervisor.time_at(t)).x;
            let sigma = self.cfg.coupling.sync_error(&m.x.add_scalar(-x_d));
            state.supervisor.reference(traj, t, &sigma)
        } else {
            state.supervisor.hold_reference(traj, t)
        };
        let out = self.update(state, m, &reference);
        Tracking {
            u: out.u,
            diagnostics: out.diagnostics,
            reference,
            supervisor: state.supervisor.status(),
        }
    }
}

/// The result of [`Diarc::update_tracking`]: the output of the period, the
/// reference the law used and the supervisor's status.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Tracking<T: RealField + Copy, const N: usize> {
    /// Valve commands, V.
    pub u: SVector<T, N>,
    /// What the controller computed.
    pub diagnostics: Diagnostics<T, N>,
    /// The (supervised) reference fed to the law.
    pub reference: Reference<T>,
    /// The supervisor after this period.
    pub supervisor: SupervisorStatus<T>,
}

/// [`Diarc`] and its [`DiarcState`] in one value.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Controller<T: RealField + Copy, const N: usize> {
    diarc: Diarc<T, N>,
    state: DiarcState<T, N>,
}

impl<T: RealField + Copy, const N: usize> Controller<T, N> {
    /// Validate `cfg` and start from the initial state (the paper's law).
    pub fn new(cfg: DiarcConfig<T, N>) -> Result<Self, Error> {
        Ok(Self::from_diarc(Diarc::new(cfg)?))
    }

    /// Validate `cfg` and `opts` and start from the initial state (see
    /// [`Diarc::with_options`]).
    pub fn with_options(cfg: DiarcConfig<T, N>, opts: LawOptions<T>) -> Result<Self, Error> {
        Ok(Self::from_diarc(Diarc::with_options(cfg, opts)?))
    }

    /// The paper's configuration ([`DiarcConfig::paper`]).
    pub fn paper() -> Result<Self, Error> {
        Self::new(DiarcConfig::paper())
    }

    /// Own an existing [`Diarc`] with a fresh state.
    pub fn from_diarc(diarc: Diarc<T, N>) -> Self {
        let state = diarc.state();
        Self { diarc, state }
    }

    /// One period with the full diagnostics.
    pub fn update(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> Output<T, N> {
        self.diarc.update(&mut self.state, m, r)
    }

    /// One period following `traj` at time `t` through the synchronization
    /// supervisor (see [`Diarc::update_tracking`]).
    pub fn update_tracking<Tr: Trajectory<T> + ?Sized>(
        &mut self,
        m: &Measurement<T, N>,
        traj: &Tr,
        t: T,
    ) -> Tracking<T, N> {
        self.diarc.update_tracking(&mut self.state, m, traj, t)
    }

    /// Clear a latched measurement fault (under [`crate::Resume::Rearm`]):
    /// the next period with a valid measurement runs the law again.
    pub fn rearm(&mut self) {
        self.state.rearm();
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.diarc.reset(&mut self.state);
    }

    /// The configuration and precomputed values.
    pub fn diarc(&self) -> &Diarc<T, N> {
        &self.diarc
    }

    /// Scale axis `i`'s pressure-loop robust gain `h2^2 / (4 eta2)` to
    /// `scale` times its configured value (the valve governor of
    /// [`crate::extended`], section 6). A scale of exactly 1 restores the
    /// configured gain bit for bit.
    pub(crate) fn scale_pressure_robust_gain(&mut self, i: usize, scale: T) {
        if let (Some(g), Some(h2), Some(eta2)) = (
            self.diarc.robust2.get_mut(i),
            self.diarc.cfg.h2.get(i),
            self.diarc.cfg.eta2.get(i),
        ) {
            *g = *h2 * *h2 / (c::<T>(4.0) * *eta2) * scale;
        }
    }

    /// Axis `i`'s fast compensation rate := `scale` gamma_c1 (the valve
    /// governor of [`crate::extended`], section 6; 1 restores gamma_c1
    /// bit for bit).
    pub(crate) fn scale_fast_rate(&mut self, i: usize, scale: T) {
        if let (Some(g), Some(gamma)) = (
            self.diarc.fast_rate.get_mut(i),
            self.diarc.cfg.gamma_c1.get(i),
        ) {
            *g = *gamma * scale;
        }
    }

    /// Axis `i`'s synchronization gain := `scale` K_sigma (the valve
    /// governor of [`crate::extended`], section 6; 1 restores K_sigma bit
    /// for bit).
    pub(crate) fn scale_sync_gain(&mut self, i: usize, scale: T) {
        if let (Some(g), Some(k)) = (
            self.diarc.sync_gain.get_mut(i),
            self.diarc.cfg.k_sigma.get(i),
        ) {
            *g = *k * scale;
        }
    }

    /// Scale axis `i`'s fast compensation: `dc1_hat_i := factor dc1_hat_i`
    /// (the reversal layer of [`crate::extended`], section 7: `-k` at a
    /// turn of the reference, the release gain at breakaway). With
    /// `|factor| <= 1` the result stays inside the projection bound
    /// `|dc1_hat| <= dc1M`; a non-finite result leaves dc1_hat unchanged.
    pub(crate) fn scale_dc1(&mut self, i: usize, factor: T) {
        if let Some(d) = self.state.dc1.get_mut(i) {
            let next = *d * factor;
            if next.is_finite() {
                *d = next;
            }
        }
    }

    /// The state.
    pub fn state(&self) -> &DiarcState<T, N> {
        &self.state
    }
}

impl<T: RealField + Copy, const N: usize> SyncController<T, N> for Controller<T, N> {
    fn step(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N> {
        self.update(m, r).u
    }

    fn reset(&mut self) {
        self.diarc.reset(&mut self.state);
    }
}
