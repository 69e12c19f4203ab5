//! The configuration objects: `DiarcConfig`, `PidConfig`, `RigConfig`.
//!
//! Each wraps the Rust configuration struct. Its fields (and the fields of
//! its sections `theta1`, `theta2`, `filter`, `model`) are described once,
//! in a table per class; attribute access, keyword construction,
//! `to_dict`, pickling and `repr` all go through that table. Every change is
//! validated at once with the Rust `validate()`, whose message names the
//! field; a rejected change leaves the object as it was. Several fields can
//! be changed together (`update(**kw)`, constructor keywords) when only
//! their combination is valid.

use crate::convert::{axes, float, floats, ro_array, type_error, type_name, value_error};
use diarc::pid::PidConfig;
use diarc::{CompensationVelocity, DiarcConfig, Resume};
use nalgebra::SVector;
use pneu_model::{FrictionModel, RigConfig, Thermodynamics, ValveMap};
use pyo3::exceptions::{PyAttributeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

/// Writes a valve table into a configuration.
pub type TableSetter<C> = fn(&mut C, &[f64], &[f64]) -> Result<(), String>;

/// How a field is read and written.
pub enum Kind<C> {
    /// One float.
    Scalar(fn(&C) -> f64, fn(&mut C, f64)),
    /// One float per axis.
    Axes(fn(&C) -> [f64; 2], fn(&mut C, [f64; 2])),
    /// Three floats (theta1's per-parameter settings).
    Three(fn(&C) -> [f64; 3], fn(&mut C, [f64; 3])),
    /// One bool.
    Flag(fn(&C) -> bool, fn(&mut C, bool)),
    /// One bool per axis.
    Flags(fn(&C) -> [bool; 2], fn(&mut C, [bool; 2])),
    /// One of a set of names.
    Choice(&'static [&'static str], fn(&C) -> usize, fn(&mut C, usize)),
    /// One of a set of names per axis.
    Choices(
        &'static [&'static str],
        fn(&C) -> [usize; 2],
        fn(&mut C, [usize; 2]),
    ),
    /// A table of (offsets, areas).
    Table(fn(&C) -> (Vec<f64>, Vec<f64>), TableSetter<C>),
}

/// One field of a configuration.
pub struct Field<C> {
    /// Python name (`section.name` inside a section).
    pub name: &'static str,
    /// One line: meaning, unit, constraint.
    pub doc: &'static str,
    /// Accessors.
    pub kind: Kind<C>,
}

/// A configuration type exposed to Python.
pub trait Config: Copy + PartialEq + 'static {
    /// Python class name.
    const NAME: &'static str;
    /// Every field.
    fn fields() -> Vec<Field<Self>>;
    /// The Rust validation (message names the field).
    fn check(&self) -> Result<(), String>;
}

fn v2(v: &SVector<f64, 2>) -> [f64; 2] {
    [v[0], v[1]]
}

fn v3(v: &SVector<f64, 3>) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

macro_rules! scalar {
    ($name:literal, $doc:literal, $($p:ident).+) => {
        Field { name: $name, doc: $doc, kind: Kind::Scalar(|c| c.$($p).+, |c, v| c.$($p).+ = v) }
    };
}
macro_rules! per_axis {
    ($name:literal, $doc:literal, $($p:ident).+) => {
        Field { name: $name, doc: $doc, kind: Kind::Axes(|c| v2(&c.$($p).+), |c, v| c.$($p).+ = SVector::from(v)) }
    };
}
macro_rules! three {
    ($name:literal, $doc:literal, $($p:ident).+) => {
        Field { name: $name, doc: $doc, kind: Kind::Three(|c| v3(&c.$($p).+), |c, v| c.$($p).+ = SVector::from(v)) }
    };
}
macro_rules! one {
    ($name:literal, $doc:literal, $($p:ident).+) => {
        Field { name: $name, doc: $doc, kind: Kind::Scalar(|c| c.$($p).+[0], |c, v| c.$($p).+[0] = v) }
    };
}
macro_rules! axis_truth {
    ($name:literal, $doc:literal, $f:ident) => {
        Field {
            name: $name,
            doc: $doc,
            kind: Kind::Axes(
                |c| [c.axes[0].$f, c.axes[1].$f],
                |c, v| {
                    c.axes[0].$f = v[0];
                    c.axes[1].$f = v[1];
                },
            ),
        }
    };
}

/// The fields of a `PlantModel` at `c.model` (all but the mass).
macro_rules! plant_fields {
    () => {
        vec![
            scalar!("model.area", "piston area A, m^2 (> 0)", model.cylinder.area),
            scalar!("model.bore", "bore D, m (> 0; wall area of the heat transfer)", model.cylinder.bore),
            scalar!("model.stroke", "stroke L, m (> 0); the piston moves in [-L/2, L/2]", model.cylinder.stroke),
            scalar!("model.dead_volume_a", "dead volume of chamber a V_a0, m^3 (> 0)", model.cylinder.dead_volume_a),
            scalar!("model.dead_volume_b", "dead volume of chamber b V_b0, m^3 (> 0)", model.cylinder.dead_volume_b),
            scalar!("model.heat_transfer", "convective heat-transfer coefficient h, W/(m^2 K) (>= 0)", model.heat_transfer),
            scalar!("model.supply_pressure", "supply pressure p_s, Pa absolute (> p_exhaust)", model.supply_pressure),
            scalar!("model.polytropic_exponent", "polytropic exponent n_p, in (1, 2)", model.polytropic_exponent),
            scalar!("model.gamma", "ratio of specific heats of the gas, in (1, 3)", model.gas.gamma),
            scalar!("model.r", "specific gas constant R, J/(kg K) (> 0)", model.gas.r),
            scalar!("model.t_supply", "supply (and ambient) temperature T_s, K (> 0)", model.gas.t_supply),
            scalar!("model.p_exhaust", "exhaust (ambient) pressure p_0, Pa absolute (> 0)", model.gas.p_exhaust),
            scalar!("model.critical_ratio", "critical pressure ratio p_r of the flow law, in (0, 1)", model.gas.critical_ratio),
            scalar!("model.laminar_ratio", "pressure ratio where the laminar branch starts, in (critical_ratio, 1)", model.gas.laminar_ratio),
            scalar!("model.valve_centre", "valve centre command u0, V", model.valve.centre),
            scalar!("model.valve_command_min", "lowest valve command, V (< valve_centre)", model.valve.command_min),
            scalar!("model.valve_command_max", "highest valve command, V (> valve_centre)", model.valve.command_max),
            Field {
                name: "model.valve_table",
                doc: "valve opening map (offsets V from the centre, starting at 0 and increasing; areas m^2, non-decreasing; first area = leakage), 2..16 points",
                kind: Kind::Table(
                    |c| (c.model.valve.offsets().to_vec(), c.model.valve.areas().to_vec()),
                    |c, o, a| {
                        let v = c.model.valve;
                        c.model.valve = ValveMap::new(o, a, v.centre, v.command_min, v.command_max)
                            .map_err(|e| e.to_string())?;
                        Ok(())
                    },
                ),
            },
        ]
    };
}

/// The Rust type behind `DiarcConfig`.
pub type DiarcCfg = DiarcConfig<f64, 2>;
/// The Rust type behind `PidConfig`.
pub type PidCfg = PidConfig<f64, 2>;
/// The Rust type behind `RigConfig`.
pub type RigCfg = RigConfig<f64, 2>;
/// The Rust type behind `ExtendedConfig`.
pub type ExtCfg = diarc::extended::ExtendedConfig<f64, 2>;

/// The breakaway preloads of an `ExtendedConfig` (its defaults when off).
fn breakaway(c: &ExtCfg) -> diarc::extended::Breakaway<f64> {
    c.breakaway
        .unwrap_or_else(diarc::extended::Breakaway::paper_like)
}

/// The breakaway preloads to write (switched on by the write).
fn breakaway_mut(c: &mut ExtCfg) -> &mut diarc::extended::Breakaway<f64> {
    c.breakaway
        .get_or_insert_with(diarc::extended::Breakaway::paper_like)
}

/// The valve governor of an `ExtendedConfig` (its defaults when off).
fn governor(c: &ExtCfg) -> diarc::extended::ValveGovernor<f64> {
    c.governor
        .unwrap_or_else(diarc::extended::ValveGovernor::robust)
}

/// The valve governor to write (switched on by the write).
fn governor_mut(c: &mut ExtCfg) -> &mut diarc::extended::ValveGovernor<f64> {
    c.governor
        .get_or_insert_with(diarc::extended::ValveGovernor::robust)
}

/// The reversal layer of an `ExtendedConfig` (its defaults when off).
fn reversal(c: &ExtCfg) -> diarc::extended::Reversal<f64> {
    c.reversal
        .unwrap_or_else(diarc::extended::Reversal::released)
}

/// The reversal layer to write (switched on by the write).
fn reversal_mut(c: &mut ExtCfg) -> &mut diarc::extended::Reversal<f64> {
    c.reversal
        .get_or_insert_with(diarc::extended::Reversal::released)
}

/// The slip release of an `ExtendedConfig` (its defaults when off).
fn slip_release(c: &ExtCfg) -> diarc::extended::SlipRelease<f64> {
    c.slip_release
        .unwrap_or_else(diarc::extended::SlipRelease::robust)
}

/// The slip release to write (switched on by the write).
fn slip_release_mut(c: &mut ExtCfg) -> &mut diarc::extended::SlipRelease<f64> {
    c.slip_release
        .get_or_insert_with(diarc::extended::SlipRelease::robust)
}

macro_rules! governor_scalar {
    ($name:literal, $doc:literal, $f:ident) => {
        Field {
            name: $name,
            doc: $doc,
            kind: Kind::Scalar(|c| governor(c).$f, |c, v| governor_mut(c).$f = v),
        }
    };
}

macro_rules! slip_release_scalar {
    ($name:literal, $doc:literal, $f:ident) => {
        Field {
            name: $name,
            doc: $doc,
            kind: Kind::Scalar(|c| slip_release(c).$f, |c, v| slip_release_mut(c).$f = v),
        }
    };
}

macro_rules! breakaway_scalar {
    ($name:literal, $doc:literal, $f:ident) => {
        Field {
            name: $name,
            doc: $doc,
            kind: Kind::Scalar(|c| breakaway(c).$f, |c, v| breakaway_mut(c).$f = v),
        }
    };
}

impl Config for ExtCfg {
    const NAME: &'static str = "ExtendedConfig";

    fn fields() -> Vec<Field<Self>> {
        vec![
            Field {
                name: "compensation_velocity",
                doc: "velocity of Step 1's model compensation phi1^T theta1_hat: 'measured' (the paper) or 'desired' (the reference velocity; desired compensation, diarc::extended)",
                kind: Kind::Choice(
                    COMPENSATION,
                    |c| match c.law.compensation_velocity {
                        CompensationVelocity::Measured => 0,
                        CompensationVelocity::Desired => 1,
                    },
                    |c, i| {
                        c.law.compensation_velocity = if i == 1 {
                            CompensationVelocity::Desired
                        } else {
                            CompensationVelocity::Measured
                        }
                    },
                ),
            },
            scalar!("estimation_min_speed", "speed below which the theta1 estimator holds, m/s (>= 0; the paper: 0)", law.estimation_min_speed),
            Field {
                name: "estimation_stride",
                doc: "periods over which the axes' estimator updates are spread: axis i's estimators update on the periods n with n mod stride = i mod stride, each at stride * ts (integer 1-64; the paper: 1, every axis every period)",
                kind: Kind::Scalar(
                    |c| f64::from(c.law.estimation_stride),
                    |c, v| {
                        // Anything that is not a whole number in range is 0,
                        // which the validation rejects with the field's name.
                        let whole = v.is_finite() && v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v);
                        c.law.estimation_stride = if whole { v as u32 } else { 0 };
                    },
                ),
            },
            per_axis!("k_i", "integral gain of the position shift while the reference moves, 1/s (>= 0)", k_i),
            per_axis!("k_i_rest", "integral gain while the reference rests, 1/s (>= 0)", k_i_rest),
            per_axis!("shift_max", "bound of the integral shift |z|, m (> 0)", shift_max),
            scalar!("hold_band", "in-position band at rest, m (>= 0; 0 disables): inside it the shift relaxes", hold_band),
            scalar!("hold_release", "rate at which the shift of an in-position axis relaxes, 1/s (>= 0)", hold_release),
            Field {
                name: "release_on_start",
                doc: "clear the integral shift when the reference starts to move",
                kind: Kind::Flag(|c| c.release_on_start, |c, v| c.release_on_start = v),
            },
            Field {
                name: "move_state",
                doc: "run moves from rest to rest on a second instance of the law with its own state",
                kind: Kind::Flag(|c| c.move_state, |c, v| c.move_state = v),
            },
            Field {
                name: "breakaway.enabled",
                doc: "breakaway preloads on (setting any other breakaway field switches them on)",
                kind: Kind::Flag(
                    |c| c.breakaway.is_some(),
                    |c, v| {
                        if v {
                            breakaway_mut(c);
                        } else {
                            c.breakaway = None;
                        }
                    },
                ),
            },
            breakaway_scalar!("breakaway.start_preload", "net force every axis is preloaded to at a move start, N (>= 0; below the smallest breakaway force)", start_preload),
            breakaway_scalar!("breakaway.rest_preload", "net force a stuck axis at rest is preloaded to towards its target, N (>= 0)", rest_preload),
            breakaway_scalar!("breakaway.moving_speed", "velocity in the move direction at which the start preload is removed, m/s (> 0)", moving_speed),
            breakaway_scalar!("breakaway.stuck_speed", "|velocity| below which an axis at rest counts as stuck, m/s (> 0)", stuck_speed),
            Field {
                name: "breakaway.stuck_periods",
                doc: "periods an axis must be stuck before a preload at rest (integer >= 1)",
                kind: Kind::Scalar(
                    |c| f64::from(breakaway(c).stuck_periods),
                    |c, v| {
                        // Anything that is not a whole number in range is 0,
                        // which the validation rejects with the field's name.
                        let whole = v.is_finite() && v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v);
                        breakaway_mut(c).stuck_periods = if whole { v as u32 } else { 0 };
                    },
                ),
            },
            breakaway_scalar!("breakaway.force_time", "time constant of the resting net force average, s (> 0)", force_time),
            Field {
                name: "governor.enabled",
                doc: "valve governor on: lowers an axis's pressure-loop robust gain while its valve chatters between its limits (setting any other governor field switches it on)",
                kind: Kind::Flag(
                    |c| c.governor.is_some(),
                    |c, v| {
                        if v {
                            governor_mut(c);
                        } else {
                            c.governor = None;
                        }
                    },
                ),
            },
            governor_scalar!("governor.window", "time constant of the at-limit average, s (> 0)", window),
            governor_scalar!("governor.engage", "at-limit average above which the gain is lowered (in (0, 1])", engage),
            governor_scalar!("governor.release", "at-limit average below which the gain recovers (in [0, engage])", release),
            governor_scalar!("governor.min_scale", "smallest scale of the governed gains (in (0, 1])", min_scale),
            governor_scalar!("governor.down_rate", "rate at which the scale falls while engaged, 1/s (>= 0)", down_rate),
            governor_scalar!("governor.up_rate", "rate at which the scale recovers, 1/s (>= 0)", up_rate),
            governor_scalar!("governor.min_reversal_rate", "reversals per second (the command at the limit opposite to the last one) needed as well to engage, 1/s (>= 0; 0: the time at a limit alone)", min_reversal_rate),
            Field {
                name: "governor.fast_rate",
                doc: "the same scale also lowers the fast compensation's rate gamma_c1",
                kind: Kind::Flag(|c| governor(c).fast_rate, |c, v| governor_mut(c).fast_rate = v),
            },
            Field {
                name: "governor.sync_engage",
                doc: "at-limit average above which the synchronization gain K_sigma is lowered as well, at the same rates (in (0, 1]; 0: K_sigma not governed)",
                kind: Kind::Scalar(
                    |c| governor(c).sync.map_or(0.0, |s| s.engage),
                    |c, v| {
                        let g = governor_mut(c);
                        if v == 0.0 {
                            g.sync = None;
                        } else {
                            g.sync.get_or_insert_with(diarc::extended::SyncGovernor::robust).engage = v;
                        }
                    },
                ),
            },
            Field {
                name: "governor.sync_min_scale",
                doc: "smallest scale of K_sigma under the governor (in (0, 1]; setting it governs K_sigma)",
                kind: Kind::Scalar(
                    |c| governor(c).sync.map_or(1.0, |s| s.min_scale),
                    |c, v| {
                        governor_mut(c)
                            .sync
                            .get_or_insert_with(diarc::extended::SyncGovernor::robust)
                            .min_scale = v;
                    },
                ),
            },
            Field {
                name: "reversal.enabled",
                doc: "reversal layer on: dc1_hat := -gain dc1_hat where the reference velocity changes sign (setting any other reversal field switches it on)",
                kind: Kind::Flag(
                    |c| c.reversal.is_some(),
                    |c, v| {
                        if v {
                            reversal_mut(c);
                        } else {
                            c.reversal = None;
                        }
                    },
                ),
            },
            Field {
                name: "reversal.gain",
                doc: "share of dc1_hat carried over reversed at a turn of the reference (in [0, 1])",
                kind: Kind::Scalar(|c| reversal(c).gain, |c, v| reversal_mut(c).gain = v),
            },
            Field {
                name: "reversal.max_speed",
                doc: "largest |measured velocity| of an axis that is reversed, m/s (> 0)",
                kind: Kind::Scalar(|c| reversal(c).max_speed, |c, v| reversal_mut(c).max_speed = v),
            },
            Field {
                name: "reversal.release_speed",
                doc: "speed in the new direction at which a reversed axis counts as broken away, m/s (> 0)",
                kind: Kind::Scalar(|c| reversal(c).release_speed, |c, v| reversal_mut(c).release_speed = v),
            },
            Field {
                name: "reversal.release_gain",
                doc: "dc1_hat := release_gain dc1_hat once at that breakaway (in [0, 1]; 1 keeps it)",
                kind: Kind::Scalar(|c| reversal(c).release_gain, |c, v| reversal_mut(c).release_gain = v),
            },
            Field {
                name: "reversal.skip_while_governed",
                doc: "leave an axis alone while the valve governor has lowered its gain",
                kind: Kind::Flag(
                    |c| reversal(c).skip_while_governed,
                    |c, v| reversal_mut(c).skip_while_governed = v,
                ),
            },
            Field {
                name: "slip_release.enabled",
                doc: "slip release on: at the breakaway of a stuck axis, the dc1_hat that pushes the way it slides := release_gain dc1_hat (setting any other slip_release field switches it on)",
                kind: Kind::Flag(
                    |c| c.slip_release.is_some(),
                    |c, v| {
                        if v {
                            slip_release_mut(c);
                        } else {
                            c.slip_release = None;
                        }
                    },
                ),
            },
            slip_release_scalar!("slip_release.stuck_speed", "|measured velocity| below which an axis counts as stuck, m/s (> 0)", stuck_speed),
            Field {
                name: "slip_release.stuck_periods",
                doc: "periods an axis must have been stuck for its breakaway to count (a whole number >= 1)",
                kind: Kind::Scalar(
                    |c| f64::from(slip_release(c).stuck_periods),
                    |c, v| {
                        // not a whole number in range: 0, which validation refuses by name
                        let whole = v.is_finite() && v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v);
                        slip_release_mut(c).stuck_periods = if whole { v as u32 } else { 0 };
                    },
                ),
            },
            slip_release_scalar!("slip_release.release_speed", "|measured velocity| at which a stuck axis counts as broken away, m/s (>= stuck_speed)", release_speed),
            slip_release_scalar!("slip_release.release_gain", "dc1_hat := release_gain dc1_hat at that breakaway when it pushes the way the axis slides (in [0, 1]; 1 keeps it)", release_gain),
        ]
    }

    fn check(&self) -> Result<(), String> {
        diarc::extended::Extended::new(*self)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

impl Config for DiarcCfg {
    const NAME: &'static str = "DiarcConfig";

    fn fields() -> Vec<Field<Self>> {
        let mut f: Vec<Field<Self>> = vec![
            per_axis!("beta", "coupling gain beta (Eq. 14), >= 0; 0 removes the integral coupling of E and Ed", beta),
            per_axis!("lambda_", "Lambda (Eq. 15), 1/s, > 0: r = Ed + Lambda E", lambda),
            per_axis!("k_sigma", "K_sigma (Eq. 19), N/m, >= 0: synchronization feedback -K_sigma T^T sigma (paper: K_c)", k_sigma),
            per_axis!("k_p", "K_p (Eq. 19, E7), N s/m, > 0: p_Lds1 = -K_p r / A", k_p),
            per_axis!("k_q", "K_q (Eq. 33), 1/s, > 0: pressure-loop feedback -K_q e_p", k_q),
            per_axis!("h1", "h1 (Eq. 28), >= 0: bound of the Step-1 uncertainty", h1),
            per_axis!("eta1", "eta1 (Eq. 28), > 0: p_Lds2 = -(h1^2 / (4 eta1)) r / A", eta1),
            per_axis!("h2", "h2 (Eq. 37), >= 0: bound of the Step-2 uncertainty", h2),
            per_axis!("eta2", "eta2 (Eq. 37), > 0: robust term -(h2^2 / (4 eta2)) e_p", eta2),
            per_axis!("gamma_c1", "gamma_c1 (Eq. 24), > 0: adaptation rate of dc1_hat", gamma_c1),
            per_axis!("dc1_max", "dc1M (Eq. 24), N, > 0: bound of |dc1_hat|", dc1_max),
            per_axis!("gamma_c2", "gamma_c2 (Eq. 40), > 0: adaptation rate of dc2_hat", gamma_c2),
            per_axis!("dc2_max", "dc2M (Eq. 40), Pa/s, > 0: bound of |dc2_hat|", dc2_max),
            Field {
                name: "ts",
                doc: "sample period Ts, s (> 0); also the period of the estimators and the filter",
                kind: Kind::Scalar(|c| c.ts, |c, v| *c = c.with_ts(v)),
            },
            three!("theta1.gamma0", "initial covariance Gamma1(0) = diag(gamma0), > 0", theta1.gamma0),
            scalar!("theta1.forgetting", "forgetting factor alpha, >= 0", theta1.forgetting),
            scalar!("theta1.normalization", "normalization nu, >= 0", theta1.normalization),
            three!("theta1.rate_limit", "rate limit thetadot1_M, > 0", theta1.rate_limit),
            scalar!("theta1.covariance_bound", "covariance bound rho1_M, > 0", theta1.covariance_bound),
            three!("theta1.theta_min", "lower bounds of theta1 = [b, A_f, -F_L + f_n]", theta1.theta_min),
            three!("theta1.theta_max", "upper bounds of theta1 (> theta_min)", theta1.theta_max),
            three!("theta1.theta0", "initial estimate of theta1 (inside the bounds)", theta1.theta0),
            one!("theta2.gamma0", "initial covariance Gamma2(0), > 0", theta2.gamma0),
            scalar!("theta2.forgetting", "forgetting factor alpha, >= 0", theta2.forgetting),
            scalar!("theta2.normalization", "normalization nu, >= 0", theta2.normalization),
            one!("theta2.rate_limit", "rate limit thetadot2_M, > 0", theta2.rate_limit),
            scalar!("theta2.covariance_bound", "covariance bound rho2_M, > 0", theta2.covariance_bound),
            one!("theta2.theta_min", "lower bound of theta2 = d_n", theta2.theta_min),
            one!("theta2.theta_max", "upper bound of theta2 (> theta_min)", theta2.theta_max),
            one!("theta2.theta0", "initial estimate of theta2 (inside the bounds)", theta2.theta0),
            scalar!("filter.pole", "regressor filter H_f (Eq. 46): real pole p_f, rad/s (> 0)", filter.pole),
            scalar!("filter.natural_frequency", "regressor filter: natural frequency w_f, rad/s (> 0)", filter.natural_frequency),
            scalar!("filter.damping", "regressor filter: damping zeta (> 0)", filter.damping),
            scalar!("model.mass", "nominal moving mass M, kg (> 0)", model.mass),
            Field {
                name: "fault_policy.resume",
                doc: "after a measurement fault: 'automatic' (the first valid period resumes, bumpless) or 'rearm' (the safe command latches until Controller.rearm())",
                kind: Kind::Choice(
                    RESUME,
                    |c| match c.fault_policy.resume {
                        Resume::Automatic => 0,
                        Resume::Rearm => 1,
                    },
                    |c, i| {
                        c.fault_policy.resume = if i == 1 { Resume::Rearm } else { Resume::Automatic }
                    },
                ),
            },
            per_axis!("fault_policy.safe_command", "valve command of a fault period, V (inside the valve range; default the centre)", fault_policy.safe_command),
            Field {
                name: "anti_windup.enabled",
                doc: "conditional integration of Z, dc1, dc2 while an axis is saturated or stalled",
                kind: Kind::Flag(|c| c.anti_windup.enabled, |c, v| c.anti_windup.enabled = v),
            },
            scalar!("anti_windup.stall_velocity", "largest |velocity| of a not-moving axis, m/s (>= 0; default 5 mm/s)", anti_windup.stall_velocity),
            scalar!("anti_windup.stall_error", "smallest |E| at which a not-moving axis counts as stalled, m (> 0; default 1 mm)", anti_windup.stall_error),
            scalar!("anti_windup.stall_force", "smallest net force beyond the estimated load at which a not-moving axis counts as stalled, N (>= 0; default 150 N)", anti_windup.stall_force),
            per_axis!("anti_windup.z_max", "bound of |Z|, m s (> 0)", anti_windup.z_max),
            Field {
                name: "supervisor.enabled",
                doc: "whether the synchronization supervisor of update_tracking holds at all",
                kind: Kind::Flag(|c| c.supervisor.enabled, |c, v| c.supervisor.enabled = v),
            },
            scalar!("supervisor.hold_above", "hold the common reference when max |sigma| exceeds this, m (> 0)", supervisor.hold_above),
            scalar!("supervisor.release_below", "release when max |sigma| falls below this, m (0 < release_below <= hold_above)", supervisor.release_below),
            scalar!("supervisor.release_ramp", "duration of the time-rate ramp on release, s (>= 0)", supervisor.release_ramp),
            scalar!("limits.position_margin", "a position more than this beyond the stroke is a fault, m (>= 0)", limits.position_margin),
            scalar!("limits.velocity_max", "a speed above this is a fault, m/s (> 0)", limits.velocity_max),
            scalar!("limits.pressure_min", "absolute pressures (chambers, supply) must exceed this, Pa (default 0; -inf disables)", limits.pressure_min),
            scalar!("limits.pressure_max_ratio", "pressures must be at most this times the nominal supply pressure (> 0; default 1.5)", limits.pressure_max_ratio),
            scalar!("limits.supply_min", "lowest supply pressure that can still move the pistons, Pa (>= 0; 0 disables)", limits.supply_min),
        ];
        let plant: Vec<Field<Self>> = plant_fields!();
        f.extend(plant);
        f
    }

    fn check(&self) -> Result<(), String> {
        diarc::Controller::new(*self)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

impl Config for PidCfg {
    const NAME: &'static str = "PidConfig";

    fn fields() -> Vec<Field<Self>> {
        vec![
            per_axis!("kp", "K_P, V/m (>= 0)", kp),
            per_axis!("ki", "K_I, V/(m s) (>= 0)", ki),
            per_axis!(
                "kd",
                "K_D, V s/m (>= 0), on the measured velocity error",
                kd
            ),
            per_axis!("kv", "velocity feed-forward K_V, V s/m", kv),
            per_axis!("ka", "acceleration feed-forward K_A, V s^2/m", ka),
            per_axis!(
                "kc",
                "cross-coupled proportional gain K_C on T^T sigma, V/m (>= 0)",
                kc
            ),
            per_axis!(
                "kci",
                "cross-coupled integral gain K_CI on T^T int(sigma), V/(m s) (>= 0)",
                kci
            ),
            per_axis!(
                "kpl",
                "load-pressure damping K_PL, V/Pa (>= 0; 0 disables it)",
                kpl
            ),
            per_axis!(
                "integral_limit",
                "bound of each integral contribution, V (> 0)",
                integral_limit
            ),
            scalar!("overlap", "overlap compensation u_ov, V (>= 0)", overlap),
            scalar!(
                "overlap_width",
                "width w_ov of the smooth sign of the overlap compensation, V (> 0)",
                overlap_width
            ),
            scalar!("ts", "sample period Ts, s (> 0)", ts),
            scalar!("valve_centre", "valve centre command, V", valve.centre),
            scalar!(
                "valve_command_min",
                "lowest valve command, V",
                valve.command_min
            ),
            scalar!(
                "valve_command_max",
                "highest valve command, V",
                valve.command_max
            ),
        ]
    }

    fn check(&self) -> Result<(), String> {
        self.validate().map_err(|e| e.to_string())
    }
}

const FRICTION: &[&str] = &["stribeck", "smooth", "stribeck-tanh"];
const THERMO: &[&str] = &["ideal-gas", "polytropic"];
const COMPENSATION: &[&str] = &["measured", "desired"];
const RESUME: &[&str] = &["automatic", "rearm"];

fn friction_index(f: FrictionModel) -> usize {
    match f {
        FrictionModel::Stribeck => 0,
        FrictionModel::Smooth => 1,
        FrictionModel::StribeckTanh => 2,
    }
}

fn friction_model(i: usize) -> FrictionModel {
    match i {
        1 => FrictionModel::Smooth,
        2 => FrictionModel::StribeckTanh,
        _ => FrictionModel::Stribeck,
    }
}

impl Config for RigCfg {
    const NAME: &'static str = "RigConfig";

    fn fields() -> Vec<Field<Self>> {
        let mut f: Vec<Field<Self>> = vec![
            axis_truth!("mass", "true moving mass per axis, kg (> 0)", mass),
            axis_truth!("viscous", "viscous friction b per axis, N s/m (>= 0)", viscous),
            axis_truth!("coulomb", "Coulomb friction F_c per axis, N (>= 0; for `smooth` friction the amplitude A_f)", coulomb),
            axis_truth!("stiction", "static (breakaway) friction F_s per axis, N (>= coulomb for `stribeck`)", stiction),
            axis_truth!("stribeck_velocity", "Stribeck velocity v_s per axis, m/s (> 0)", stribeck_velocity),
            axis_truth!("valve_gain", "valve flow gain relative to the nominal table per axis (1.05 = 5 % more), >= 0", valve_gain),
            axis_truth!("valve_frequency", "spool natural frequency per axis, Hz (> 0)", valve_frequency),
            axis_truth!("valve_damping", "spool damping ratio per axis (> 0)", valve_damping),
            axis_truth!("initial_position", "initial piston position per axis, m from mid-stroke", initial_position),
            Field {
                name: "friction",
                doc: "friction law per axis: 'stribeck' (exact stick-slip, the truth), 'smooth' (the controller's A_f S_f(v)), 'stribeck-tanh' (stiff near rest; the W-method carries its slope)",
                kind: Kind::Choices(
                    FRICTION,
                    |c| [friction_index(c.axes[0].friction), friction_index(c.axes[1].friction)],
                    |c, v| {
                        c.axes[0].friction = friction_model(v[0]);
                        c.axes[1].friction = friction_model(v[1]);
                    },
                ),
            },
            Field {
                name: "spool_dynamics",
                doc: "whether the spool has second-order dynamics, per axis (False: it follows the command)",
                kind: Kind::Flags(
                    |c| [c.axes[0].spool_dynamics, c.axes[1].spool_dynamics],
                    |c, v| {
                        c.axes[0].spool_dynamics = v[0];
                        c.axes[1].spool_dynamics = v[1];
                    },
                ),
            },
            scalar!("position_resolution", "position sensor quantum, m (>= 0; 0: none)", sensors.position_resolution),
            scalar!("position_noise", "position sensor noise, m rms (>= 0)", sensors.position_noise),
            scalar!("velocity_noise", "velocity sensor noise, m/s rms (>= 0)", sensors.velocity_noise),
            scalar!("pressure_noise", "chamber pressure sensor noise, Pa rms (>= 0)", sensors.pressure_noise),
            scalar!("supply_noise", "supply pressure sensor noise, Pa rms (>= 0)", sensors.supply_noise),
            Field {
                name: "thermodynamics",
                doc: "chamber temperatures: 'ideal-gas' (mass and pressure states, the truth) or 'polytropic' (the controller's estimate)",
                kind: Kind::Choice(
                    THERMO,
                    |c| match c.thermodynamics {
                        Thermodynamics::IdealGas => 0,
                        Thermodynamics::Polytropic => 1,
                    },
                    |c, i| {
                        c.thermodynamics = if i == 1 {
                            Thermodynamics::Polytropic
                        } else {
                            Thermodynamics::IdealGas
                        }
                    },
                ),
            },
            Field {
                name: "valve_leakage",
                doc: "whether closed valve paths leak (the table's centre area)",
                kind: Kind::Flag(|c| c.valve_leakage, |c, v| c.valve_leakage = v),
            },
            scalar!("supply_pressure", "true supply pressure p_s, Pa absolute (> p_exhaust; the same value as model.supply_pressure; Rig.set_truth changes it on a running rig)", model.supply_pressure),
            scalar!("ts", "period of one step, s (> 0; simulate() replaces it by the run's ts)", ts),
            scalar!("max_substep", "longest integrator sub-step, s (> 0; each period is split into ceil(ts / max_substep) steps; default 1/3 ms of the W-method ROS2)", max_substep),
        ];
        let plant: Vec<Field<Self>> = plant_fields!();
        f.extend(plant);
        f
    }

    fn check(&self) -> Result<(), String> {
        self.validate().map_err(|e| e.to_string())
    }
}

// ---------------------------------------------------------------------------
// The generic machinery.

/// The section names (`theta1`, `model`, ...) of a configuration.
pub fn sections<C: Config>() -> Vec<&'static str> {
    let mut s: Vec<&'static str> = Vec::new();
    for f in C::fields() {
        if let Some((sec, _)) = f.name.split_once('.') {
            if !s.contains(&sec) {
                s.push(sec);
            }
        }
    }
    s
}

fn choice(obj: &Bound<'_, PyAny>, names: &[&str], label: &str) -> PyResult<usize> {
    let s: String = obj
        .extract()
        .map_err(|_| type_error(format!("{label}: expected a str, got {}", type_name(obj))))?;
    let norm = s.replace('_', "-").to_lowercase();
    names.iter().position(|n| *n == norm).ok_or_else(|| {
        value_error(format!(
            "{label}: unknown value `{s}` (one of: {})",
            names.join(", ")
        ))
    })
}

fn flag(obj: &Bound<'_, PyAny>, label: &str) -> PyResult<bool> {
    obj.extract::<bool>()
        .map_err(|_| type_error(format!("{label}: expected a bool, got {}", type_name(obj))))
}

fn pair_of<'py>(obj: &Bound<'py, PyAny>, label: &str) -> PyResult<Option<[Bound<'py, PyAny>; 2]>> {
    if obj.is_instance_of::<PyString>() {
        return Ok(None);
    }
    let Ok(it) = obj.try_iter() else {
        return Ok(None);
    };
    let items: Vec<Bound<'py, PyAny>> = it.collect::<PyResult<_>>()?;
    match <[Bound<'py, PyAny>; 2]>::try_from(items) {
        Ok(p) => Ok(Some(p)),
        Err(v) => Err(value_error(format!(
            "{label}: expected 2 values (one per axis), got {}",
            v.len()
        ))),
    }
}

fn get_value<'py, C: Config>(py: Python<'py>, c: &C, f: &Field<C>) -> PyResult<Bound<'py, PyAny>> {
    Ok(match &f.kind {
        Kind::Scalar(g, _) => g(c).into_pyobject(py)?.into_any(),
        Kind::Axes(g, _) => ro_array(py, &g(c))?,
        Kind::Three(g, _) => ro_array(py, &g(c))?,
        Kind::Flag(g, _) => g(c).into_pyobject(py)?.to_owned().into_any(),
        Kind::Flags(g, _) => PyTuple::new(py, g(c))?.into_any(),
        Kind::Choice(names, g, _) => PyString::new(py, names[g(c)]).into_any(),
        Kind::Choices(names, g, _) => {
            let [a, b] = g(c);
            PyTuple::new(py, [names[a], names[b]])?.into_any()
        }
        Kind::Table(g, _) => {
            let (o, a) = g(c);
            PyTuple::new(py, [ro_array(py, &o)?, ro_array(py, &a)?])?.into_any()
        }
    })
}

fn set_value<C: Config>(c: &mut C, f: &Field<C>, v: &Bound<'_, PyAny>) -> PyResult<()> {
    let label = format!("{}.{}", C::NAME, f.name);
    match &f.kind {
        Kind::Scalar(_, s) => s(c, float(v, &label)?),
        Kind::Axes(_, s) => s(c, axes(v, &label)?),
        Kind::Three(_, s) => s(c, floats::<3>(v, &label, true, "one per parameter")?),
        Kind::Flag(_, s) => s(c, flag(v, &label)?),
        Kind::Flags(_, s) => match pair_of(v, &label)? {
            Some([a, b]) => s(c, [flag(&a, &label)?, flag(&b, &label)?]),
            None => {
                let b = flag(v, &label)?;
                s(c, [b, b])
            }
        },
        Kind::Choice(names, _, s) => s(c, choice(v, names, &label)?),
        Kind::Choices(names, _, s) => match pair_of(v, &label)? {
            Some([a, b]) => s(c, [choice(&a, names, &label)?, choice(&b, names, &label)?]),
            None => {
                let i = choice(v, names, &label)?;
                s(c, [i, i])
            }
        },
        Kind::Table(_, s) => {
            let (o, a) = if let Ok(d) = v.cast::<PyDict>() {
                let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
                    d.get_item(k)?.ok_or_else(|| {
                        value_error(format!(
                            "{label}: the dict needs keys `offsets` and `areas`"
                        ))
                    })
                };
                (get("offsets")?, get("areas")?)
            } else {
                match pair_of(v, &label)? {
                    Some([o, a]) => (o, a),
                    None => {
                        return Err(type_error(format!(
                            "{label}: expected (offsets, areas), got {}",
                            type_name(v)
                        )))
                    }
                }
            };
            let o = crate::convert::float_vec(&o, &format!("{label}.offsets"))?;
            let a = crate::convert::float_vec(&a, &format!("{label}.areas"))?;
            s(c, &o, &a).map_err(|e| value_error(format!("{}: {e}", C::NAME)))?;
        }
    }
    Ok(())
}

fn repr_value<C: Config>(c: &C, f: &Field<C>) -> String {
    let fl = |v: &[f64]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        format!("[{}]", s.join(", "))
    };
    match &f.kind {
        Kind::Scalar(g, _) => format!("{:?}", g(c)),
        Kind::Axes(g, _) => fl(&g(c)),
        Kind::Three(g, _) => fl(&g(c)),
        Kind::Flag(g, _) => if g(c) { "True" } else { "False" }.into(),
        Kind::Flags(g, _) => {
            let [a, b] = g(c);
            let p = |x: bool| if x { "True" } else { "False" };
            format!("({}, {})", p(a), p(b))
        }
        Kind::Choice(n, g, _) => format!("'{}'", n[g(c)]),
        Kind::Choices(n, g, _) => {
            let [a, b] = g(c);
            format!("('{}', '{}')", n[a], n[b])
        }
        Kind::Table(g, _) => {
            let (o, a) = g(c);
            format!("({}, {})", fl(&o), fl(&a))
        }
    }
}

/// The value of field `name`, None if there is no such field.
pub fn get_field<'py, C: Config>(
    py: Python<'py>,
    c: &C,
    name: &str,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    match C::fields().iter().find(|f| f.name == name) {
        Some(f) => get_value(py, c, f).map(Some),
        None => Ok(None),
    }
}

/// `(full name, value)` pairs from keyword arguments: `theta1={...}` (a
/// dict or a section object) becomes `theta1.gamma0=...`, ...
pub fn flatten<'py, C: Config>(
    kwargs: &Bound<'py, PyDict>,
) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let secs = sections::<C>();
    let mut out = Vec::new();
    for (k, v) in kwargs.iter() {
        let k: String = k.extract()?;
        push_pair::<C>(&secs, k, v, &mut out)?;
    }
    Ok(out)
}

fn push_pair<'py, C: Config>(
    secs: &[&str],
    k: String,
    v: Bound<'py, PyAny>,
    out: &mut Vec<(String, Bound<'py, PyAny>)>,
) -> PyResult<()> {
    if secs.contains(&k.as_str()) {
        let d = if let Ok(d) = v.cast::<PyDict>() {
            d.clone()
        } else if v.hasattr("to_dict")? {
            v.call_method0("to_dict")?.cast_into::<PyDict>()?
        } else {
            return Err(type_error(format!(
                "{}.{k}: expected a dict of its fields, got {}",
                C::NAME,
                type_name(&v)
            )));
        };
        for (kk, vv) in d.iter() {
            let kk: String = kk.extract()?;
            out.push((format!("{k}.{kk}"), vv));
        }
    } else {
        out.push((k, v));
    }
    Ok(())
}

/// `c` with every pair applied, validated once at the end. `unknown` makes
/// the error for a name that is no field. A section's `enabled` is applied
/// after its other fields (writing one of those switches an optional
/// section on), so `to_dict()` of a configuration with a section off
/// builds the same configuration again.
pub fn apply<C: Config>(
    c: &C,
    pairs: &[(String, Bound<'_, PyAny>)],
    unknown: fn(String) -> PyErr,
) -> PyResult<C> {
    let fields = C::fields();
    let mut n = *c;
    let mut ordered: Vec<&(String, Bound<'_, PyAny>)> = pairs.iter().collect();
    ordered.sort_by_key(|(name, _)| name.ends_with(".enabled"));
    for (name, v) in ordered {
        let f = fields.iter().find(|f| f.name == name).ok_or_else(|| {
            let names: Vec<&str> = fields
                .iter()
                .map(|f| f.name)
                .filter(|n| !n.contains('.'))
                .chain(sections::<C>())
                .collect();
            unknown(format!(
                "{} has no field `{name}` (fields: {})",
                C::NAME,
                names.join(", ")
            ))
        })?;
        set_value(&mut n, f, v)?;
    }
    n.check()
        .map_err(|e| value_error(format!("{}: {e}", C::NAME)))?;
    Ok(n)
}

/// The fields as a (nested, for sections) dict; only `section` if given.
pub fn to_dict<'py, C: Config>(
    py: Python<'py>,
    c: &C,
    section: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in C::fields() {
        let v = get_value(py, c, &f)?;
        // Plain lists and floats in dicts: easy to serialize.
        let v = if v.hasattr("tolist")? {
            v.call_method0("tolist")?
        } else if let Ok(t) = v.cast::<PyTuple>() {
            let items: PyResult<Vec<Bound<'py, PyAny>>> = t
                .iter()
                .map(|x| {
                    if x.hasattr("tolist")? {
                        x.call_method0("tolist")
                    } else {
                        Ok(x)
                    }
                })
                .collect();
            PyList::new(py, items?)?.into_any()
        } else {
            v
        };
        match (f.name.split_once('.'), section) {
            (Some((sec, name)), None) => {
                let sub = match d.get_item(sec)? {
                    Some(s) => s.cast_into::<PyDict>()?,
                    None => {
                        let s = PyDict::new(py);
                        d.set_item(sec, &s)?;
                        s
                    }
                };
                sub.set_item(name, v)?;
            }
            (None, None) => d.set_item(f.name, v)?,
            (Some((sec, name)), Some(want)) if sec == want => d.set_item(name, v)?,
            _ => {}
        }
    }
    Ok(d)
}

/// `Name(field=value, ..., section=<...>)`.
pub fn repr<C: Config>(c: &C) -> String {
    let mut parts = Vec::new();
    for f in C::fields() {
        if !f.name.contains('.') {
            parts.push(format!("{}={}", f.name, repr_value(c, &f)));
        }
    }
    for s in sections::<C>() {
        parts.push(format!("{s}=..."));
    }
    format!("{}({})", C::NAME, parts.join(", "))
}

/// The fields of `section` in `Name.section(field=value, ...)` form.
pub fn repr_section<C: Config>(c: &C, section: &str) -> String {
    let mut parts = Vec::new();
    for f in C::fields() {
        if let Some((s, n)) = f.name.split_once('.') {
            if s == section {
                parts.push(format!("{n}={}", repr_value(c, &f)));
            }
        }
    }
    format!("{}.{section}({})", C::NAME, parts.join(", "))
}

fn attribute_error(msg: String) -> PyErr {
    PyAttributeError::new_err(msg)
}

fn keyword_error(msg: String) -> PyErr {
    PyTypeError::new_err(msg)
}

/// A section of a configuration (`cfg.theta1`, `cfg.model`, ...): reads and
/// writes go to the configuration it came from.
#[pyclass(module = "pneu._pneu", name = "ConfigSection")]
pub struct ConfigSection {
    parent: Py<PyAny>,
    prefix: String,
}

#[pymethods]
impl ConfigSection {
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.parent
            .bind(py)
            .call_method1("_get", (format!("{}.{name}", self.prefix),))
    }

    fn __setattr__(&self, py: Python<'_>, name: &str, value: Bound<'_, PyAny>) -> PyResult<()> {
        self.parent
            .bind(py)
            .call_method1("_set", (format!("{}.{name}", self.prefix), value))?;
        Ok(())
    }

    /// The fields of this section as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.parent
            .bind(py)
            .call_method1("_section_dict", (self.prefix.as_str(),))
    }

    fn __dir__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = self.to_dict(py)?.cast_into::<PyDict>()?;
        let mut names: Vec<String> = d.keys().extract()?;
        names.push("to_dict".into());
        Ok(PyList::new(py, names)?.into_any())
    }

    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(o) = other.cast::<ConfigSection>() else {
            return Ok(false);
        };
        let a = self.to_dict(py)?;
        let b = o.borrow().to_dict(py)?;
        a.eq(b)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        self.parent
            .bind(py)
            .call_method1("_section_repr", (self.prefix.as_str(),))?
            .extract()
    }
}

/// Define a configuration class: the generic methods plus `$extra`.
macro_rules! config_class {
    ($ty:ident, $pyname:literal, $inner:ty, { $($extra:tt)* }) => {
        #[pyclass(module = "pneu._pneu", name = $pyname)]
        #[derive(Clone)]
        #[doc = concat!("Python class `pneu.", $pyname, "`.")]
        pub struct $ty {
            /// The Rust configuration (always valid).
            pub inner: $inner,
            /// Why this object may not be changed (a copy of the
            /// configuration of a Rig or Controller), None if it may.
            pub locked: Option<&'static str>,
        }

        impl $ty {
            /// An editable configuration.
            pub fn new(inner: $inner) -> Self {
                Self { inner, locked: None }
            }

            /// A read-only copy: changing it raises `AttributeError(why)`.
            pub fn read_only(inner: $inner, why: &'static str) -> Self {
                Self { inner, locked: Some(why) }
            }

            fn build(base: $inner, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let inner = match kwargs {
                    Some(kw) => apply(&base, &flatten::<$inner>(kw)?, keyword_error)?,
                    None => base,
                };
                Ok(Self::new(inner))
            }

            fn check_unlocked(&self) -> PyResult<()> {
                match self.locked {
                    Some(why) => Err(PyAttributeError::new_err(why)),
                    None => Ok(()),
                }
            }
        }

        #[pymethods]
        impl $ty {
            fn __getattr__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
                let py = slf.py();
                let c = slf.borrow().inner;
                if let Some(v) = get_field(py, &c, name)? {
                    return Ok(v);
                }
                if sections::<$inner>().contains(&name) {
                    let s = ConfigSection {
                        parent: slf.clone().into_any().unbind(),
                        prefix: name.to_string(),
                    };
                    return Ok(Bound::new(py, s)?.into_any());
                }
                let names: Vec<&str> = <$inner as Config>::fields()
                    .iter()
                    .map(|f| f.name)
                    .filter(|n| !n.contains('.'))
                    .chain(sections::<$inner>())
                    .collect();
                Err(PyAttributeError::new_err(format!(
                    "{} has no field `{name}` (fields: {})",
                    $pyname,
                    names.join(", ")
                )))
            }

            fn __setattr__(&mut self, name: &str, value: Bound<'_, PyAny>) -> PyResult<()> {
                self.check_unlocked()?;
                let mut pairs = Vec::new();
                push_pair::<$inner>(&sections::<$inner>(), name.to_string(), value, &mut pairs)?;
                self.inner = apply(&self.inner, &pairs, attribute_error)?;
                Ok(())
            }

            /// Read a field by its full name (`"theta1.forgetting"`).
            fn _get<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
                get_field(py, &self.inner, name)?.ok_or_else(|| {
                    PyAttributeError::new_err(format!("{} has no field `{name}`", $pyname))
                })
            }

            /// Write a field by its full name, validated.
            fn _set(&mut self, name: &str, value: Bound<'_, PyAny>) -> PyResult<()> {
                self.check_unlocked()?;
                self.inner = apply(&self.inner, &[(name.to_string(), value)], attribute_error)?;
                Ok(())
            }

            fn _section_dict<'py>(&self, py: Python<'py>, section: &str) -> PyResult<Bound<'py, PyDict>> {
                to_dict(py, &self.inner, Some(section))
            }

            fn _section_repr(&self, section: &str) -> String {
                repr_section(&self.inner, section)
            }

            /// Every field as a dict (sections as nested dicts), lists for
            /// per-axis values: `type(cfg)(**cfg.to_dict())` rebuilds it.
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                to_dict(py, &self.inner, None)
            }

            /// Change several fields at once (validated together):
            /// `cfg.update(k_p=[30, 40], theta1={"forgetting": 0.2})`.
            #[pyo3(signature = (**kwargs))]
            fn update(&mut self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
                self.check_unlocked()?;
                if let Some(kw) = kwargs {
                    self.inner = apply(&self.inner, &flatten::<$inner>(kw)?, keyword_error)?;
                }
                Ok(())
            }

            /// A copy with some fields changed (validated together).
            #[pyo3(signature = (**kwargs))]
            fn replace(&self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                Self::build(self.inner, kwargs)
            }

            /// An independent, editable copy.
            fn copy(&self) -> Self {
                Self::new(self.inner)
            }

            fn __copy__(&self) -> Self {
                Self::new(self.inner)
            }

            fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
                Self::new(self.inner)
            }

            /// Whether this object may be changed (False for the copy of the
            /// configuration a Rig or Controller returns; `.copy()` gives an
            /// editable one).
            #[getter]
            fn editable(&self) -> bool {
                self.locked.is_none()
            }

            fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
                other
                    .cast::<Self>()
                    .map(|o| o.borrow().inner == self.inner)
                    .unwrap_or(false)
            }

            fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                to_dict(py, &self.inner, None)
            }

            fn __setstate__(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {
                self.check_unlocked()?;
                self.inner = apply(&self.inner, &flatten::<$inner>(state)?, keyword_error)?;
                Ok(())
            }

            /// Check the configuration (it is checked on every change, so
            /// this only raises if that check was bypassed).
            fn validate(&self) -> PyResult<()> {
                self.inner
                    .check()
                    .map_err(|e| value_error(format!("{}: {e}", $pyname)))
            }

            /// Field name -> description (unit, constraint).
            #[staticmethod]
            fn fields<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                for f in <$inner as Config>::fields() {
                    d.set_item(f.name, f.doc)?;
                }
                Ok(d)
            }

            fn __dir__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
                let py = slf.py();
                let mut names: Vec<String> = slf.get_type().dir()?.extract()?;
                for f in <$inner as Config>::fields() {
                    if !f.name.contains('.') {
                        names.push(f.name.to_string());
                    }
                }
                for s in sections::<$inner>() {
                    names.push(s.to_string());
                }
                Ok(PyList::new(py, names)?.into_any())
            }

            fn __repr__(&self) -> String {
                repr(&self.inner)
            }

            $($extra)*
        }
    };
}

pub(crate) fn diarc_preset(name: &str) -> PyResult<DiarcCfg> {
    match name {
        // The extended controller's inner law: the paper's gains (its options
        // beyond the paper, compensation_velocity and estimation_min_speed,
        // are fields of ExtendedConfig).
        "extended" | "diarc-extended" => Ok(diarc::extended::ExtendedConfig::paper_like().inner),
        "paper" | "diarc" => Ok(DiarcCfg::paper()),
        "uncoupled" | "diarc-uncoupled" => Ok(DiarcCfg::paper().uncoupled()),
        "faithful" => Ok(DiarcCfg::paper()),
        "tuned" => Ok(DiarcCfg::tuned()),
        "tuned-harsh" | "tuned_harsh" => Ok(DiarcCfg::tuned_harsh()),
        "robust" | "diarc-robust" => Ok(DiarcCfg::robust()),
        _ => Err(value_error(format!(
            "unknown DiarcConfig preset `{name}` (one of: paper, uncoupled, tuned, tuned-harsh, robust, extended)"
        ))),
    }
}

config_class!(PyDiarcConfig, "DiarcConfig", DiarcCfg, {
    /// `DiarcConfig(preset="paper", **fields)`: the paper's gains
    /// (`"paper"`, alias `"faithful"`), the no-cross-coupling baseline
    /// (`"uncoupled"`: beta = 0 and K_sigma = 0), or the gains tuned by
    /// `pneu tune` on the 150 Hz paper-like rig (`"tuned"`) or the 100 Hz
    /// harsh rig (`"tuned-harsh"`), with any fields changed.
    #[new]
    #[pyo3(signature = (preset = "paper", **kwargs))]
    fn py_new(preset: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::build(diarc_preset(preset)?, kwargs)
    }

    /// The paper's values (docs/model.md §7).
    #[staticmethod]
    fn paper() -> Self {
        Self::new(DiarcCfg::paper())
    }

    /// A copy without cross-coupling (beta = 0 and K_sigma = 0).
    fn uncoupled(&self) -> Self {
        Self::new(self.inner.uncoupled())
    }

    /// A copy with sample period `ts` (s).
    fn with_ts(&self, ts: Bound<'_, PyAny>) -> PyResult<Self> {
        let kw = PyDict::new(ts.py());
        kw.set_item("ts", ts)?;
        Self::build(self.inner, Some(&kw))
    }
});

fn pid_preset(name: &str) -> PyResult<PidCfg> {
    match name {
        "tuned" | "pid" => Ok(PidCfg::tuned()),
        "uncoupled" => Ok(PidCfg::tuned().uncoupled()),
        _ => Err(value_error(format!(
            "unknown PidConfig preset `{name}` (one of: tuned, uncoupled)"
        ))),
    }
}

config_class!(PyPidConfig, "PidConfig", PidCfg, {
    /// `PidConfig(preset="tuned", **fields)`: the baseline PID + feed-forward
    /// + cross-coupled PI, tuned on the paper-like rig (`"tuned"`), or the
    /// same without the cross-coupled PI (`"uncoupled"`).
    #[new]
    #[pyo3(signature = (preset = "tuned", **kwargs))]
    fn py_new(preset: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::build(pid_preset(preset)?, kwargs)
    }

    /// The tuned gains.
    #[staticmethod]
    fn tuned() -> Self {
        Self::new(PidCfg::tuned())
    }

    /// A copy without the cross-coupled PI (K_C = K_CI = 0).
    fn uncoupled(&self) -> Self {
        Self::new(self.inner.uncoupled())
    }
});

config_class!(PyExtendedConfig, "ExtendedConfig", ExtCfg, {
    /// `ExtendedConfig(inner=None, **fields)`: the extended controller
    /// (`diarc::extended`) as measured on the paper-like rig, with any
    /// fields changed; `inner` is the law's `DiarcConfig` (default
    /// `DiarcConfig("extended")`).
    #[new]
    #[pyo3(signature = (inner = None, **kwargs))]
    fn py_new(
        inner: Option<PyRef<'_, PyDiarcConfig>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut base = ExtCfg::paper_like();
        if let Some(d) = inner {
            base.inner = d.inner;
        }
        let made = Self::build(base, kwargs)?;
        made.inner
            .check()
            .map_err(|e| value_error(format!("ExtendedConfig: {e}")))?;
        Ok(made)
    }

    /// Every extension off: the paper-faithful law (`DiarcConfig.paper()`).
    #[staticmethod]
    fn paper() -> Self {
        Self::new(ExtCfg::paper())
    }

    /// `diarc-robust`: the law with desired compensation and the gains
    /// tuned for issue 16's family of rigs around the paper-like rig (no
    /// integral action, no preloads, one law instance).
    #[staticmethod]
    fn robust() -> Self {
        Self::new(ExtCfg::robust())
    }

    /// The inner law's configuration (a read-only copy; change it with
    /// `with_inner`).
    #[getter]
    fn inner(&self) -> PyDiarcConfig {
        PyDiarcConfig::read_only(
            self.inner.inner,
            "this is a copy of the ExtendedConfig's inner law: use cfg.with_inner(d) with an edited d = cfg.inner.copy()",
        )
    }

    /// A copy with the inner law's configuration replaced (validated).
    fn with_inner(&self, inner: PyRef<'_, PyDiarcConfig>) -> PyResult<Self> {
        let mut c = self.inner;
        c.inner = inner.inner;
        c.check()
            .map_err(|e| value_error(format!("ExtendedConfig: {e}")))?;
        Ok(Self::new(c))
    }
});

/// The rig preset names.
pub const RIG_PRESETS: [&str; 3] = ["paper-like", "ideal", "harsh"];

/// A rig preset by name.
pub fn rig_preset(name: &str) -> PyResult<pneu::runner::RigPreset> {
    use pneu::runner::RigPreset;
    match name.replace('_', "-").to_lowercase().as_str() {
        "paper-like" => Ok(RigPreset::PaperLike),
        "ideal" => Ok(RigPreset::Ideal),
        "harsh" => Ok(RigPreset::Harsh),
        _ => Err(value_error(format!(
            "unknown rig preset `{name}` (one of: {})",
            RIG_PRESETS.join(", ")
        ))),
    }
}

config_class!(PyRigConfig, "RigConfig", RigCfg, {
    /// `RigConfig(preset="paper-like", **fields)`: one of the presets
    /// `"paper-like"` (docs/model.md §2.7's non-idealities), `"ideal"` (the
    /// controller's own model as plant), `"harsh"` (paper-like with a
    /// 100 Hz valve), with any fields changed.
    #[new]
    #[pyo3(signature = (preset = "paper-like", **kwargs))]
    fn py_new(preset: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::build(rig_preset(preset)?.config(1e-3), kwargs)
    }

    /// docs/model.md §2.7's default non-idealities.
    #[staticmethod]
    fn paper_like() -> Self {
        Self::new(RigCfg::paper_like())
    }

    /// The controller's nominal model as a rig.
    #[staticmethod]
    fn ideal() -> Self {
        Self::new(RigCfg::ideal())
    }

    /// `paper_like()` with a 100 Hz valve.
    #[staticmethod]
    fn harsh() -> Self {
        Self::new(RigCfg::harsh())
    }

    /// Half the stroke, m: the end stops are at +-half_stroke.
    #[getter]
    fn half_stroke(&self) -> f64 {
        self.inner.model.cylinder.half_stroke()
    }
});
