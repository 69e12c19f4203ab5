//! An extension of the paper's law for stick-slip friction and load steps
//! (beyond the paper; the paper-faithful law stays [`crate::Controller`]).
//!
//! [`Extended`] wraps a [`Controller`] (the DIARC law of SPEC 4 with its
//! estimators, unchanged) and adds three things around it. None changes the
//! rig, the scenarios or the inner law's equations.
//!
//! ## 1. Stick-consistent velocity (Karnopp), `v_stick`, `s_max`
//!
//! **Cause found**: on `Rig::paper_like()` the paper's law hunts whenever a
//! piston sticks (dwells, velocity reversals): +-100 N force swings at
//! ~12 Hz, +-0.5..1 mm position jumps. The calculable derivative (SPEC 4.3)
//! contains `-(-theta1_1 - theta1_2 S_f'(xd)) xdd_hat / A`, and with
//! `S_f'(0) = 637 s/m`, `A_f ~ 80 N` and a stuck piston (true acceleration
//! 0, model acceleration `xdd_hat = (A pL + phi1^T theta1_hat)/M != 0`) it is
//! a pressure feedback of about `+A_f S_f'(0)/M ~ +2e4 1/s`, more than the
//! stabilizing `K_q + h2^2/(4 eta2) = 4400 1/s`: the pressure loop is unstable
//! while the piston sticks and runs into the valve limits. (Check: bounding
//! A_f at 5 N removes the hunting; it also removes the friction compensation.)
//!
//! The fix is Karnopp's stick model applied to the law's input: while
//! `|xd_measured| < v_stick` the piston is taken as stuck and the inner law
//! is given the velocity `v'` at which its smooth Coulomb model explains the
//! net force that friction is holding, `A_f S_f(v') = A pL + theta1_3`
//! (clamped to `|S_f| <= s_max`). Then `xdd_hat = -b v'/M ~ 0`, which is
//! what a stuck piston does, and the positive feedback disappears; the
//! estimator too sees a regression that the stuck phase explains (it is not
//! driven by velocity noise through `S_f` any more). Above `v_stick` the
//! measured velocity is used unchanged.
//!
//! ## 2. Rest-aware friction compensation, `rest_friction`
//!
//! While the reference rests (`xd_d = xdd_d = xddd_d = 0`) the Coulomb
//! compensation `A_f S_f(xd)` is removed from Step 1 and, consistently, from
//! its calculable derivative: the command is recomputed with the inner
//! law's own pure functions (Steps 1-3, [`crate::Diarc::load_pressure_demand`]
//! ...) from the same states, with `theta1_hat' = [b, 0, theta1_3]`. An
//! over-compensated Coulomb term (A_f ~ 80 N against F_c = 60/75 N) makes the
//! piston overshoot after each breakaway and hunt; without it the law is a
//! stiff PD (+ integral) that creeps to the target in micro-slips of 10-40 um.
//! The inner controller's state update (Z, dc1, dc2, estimators) is exactly
//! that of [`Controller::update`]; only its Step-2 offset estimate theta2 and
//! dc2 (both bounded to +-100 and +-10 Pa/s, negligible against the pressure
//! feedback) see the q_L of the inner command instead of the applied one.
//!
//! ## 3. Integral action with anti-windup, `k_i`, `k_i_rest`, `shift_max`
//!
//! An outer loop shifts the per-axis reference fed to the inner law:
//! `x_d,i' = x_d - z_i`, `z_i' = k_i e_i` (`k_i_rest` while the reference
//! rests), with `|z_i| <= shift_max` (clamping anti-windup), frozen in fault
//! periods. The inner law takes one common reference, so the per-axis shift
//! is realized on the position fed to it (`x_i' = x_i + z_i`, so
//! `e_i' = e_i + z_i`); the velocity is **not** shifted (shifting it would
//! put `z_i'` into the friction regressor `S_f(xd)`), and the shift's higher
//! derivatives are left at zero. So the inner law sees `d/dt e' = ed + z'`
//! but computes with `ed`: a known, bounded mismatch of at most
//! `M Lambda k_i |e|` in Step 1 (2.6 * 100 * 10 * 1 mm = 2.6 N for 1 mm of
//! error), well inside the Step-1 uncertainty bound h1 = 100 N that the
//! robust term `h1^2/(4 eta1) r` is designed to dominate (SPEC 4). The same
//! holds for the estimator, which sees the shift's acceleration
//! (`M z''`, of the order of `M k_i ed`, below 1 N).
//!
//! ## DIARC stability argument (SPEC 4)
//!
//! The Lyapunov step keeps its structure: every modification is either an
//! input of the law (velocity, position) that is bounded and measured, or a
//! choice of the estimate used in the model compensation at rest (A_f' = 0
//! is inside the projection box [0, 250]). The robust terms still dominate
//! what adaptation leaves: with A_f' = 0 at rest the unmodelled friction is
//! at most F_s = 110 N, the paper's h1 = 100 N bound is of that size, and at
//! rest the only motion is the creep that the integral produces. The
//! estimator's theta1_3 rate limit (10 N/s) and the fast compensation
//! (dc1M = 10 N) are kept at the paper's values: raising them alone did not
//! help (`examples/extended_sweep.rs`); the integral takes the load.
//!
//! ## What it achieves on `Rig::paper_like()` (see the crate's tests and
//! `examples/extended_study.rs`)
//!
//! Better than the paper-faithful law everywhere measured; the SPEC's
//! smooth-step end-of-dwell figure (< 0.05 mm) is reached in most dwells
//! but not all, and the load phase is limited by the pressure slew at the
//! load steps (the 100 N step arrives at a velocity reversal; the first
//! 0.1 s alone gives L2 ~ 0.33 mm over the 5 s phase).
//!
//! `no_std`, no allocation, generic over T and N, no panics; the command is
//! the inner controller's (clamped to the valve range) or, at rest, the same
//! Step 3 with a finite demand; fault periods give the inner safe command.

use crate::config::{CompensationVelocity, DiarcConfig};
use crate::controller::{Controller, Output, SyncController};
use crate::error::Error;
use crate::trajectory::Reference;
use nalgebra::{RealField, SVector, Vector3};
use pneu_model::{clamp, convert as c, Measurement, PathCoefficients};

/// Configuration of [`Extended`] (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ExtendedConfig<T: RealField + Copy, const N: usize> {
    /// The inner DIARC law (gains, model, estimators, safeguards).
    pub inner: DiarcConfig<T, N>,
    /// Integral gain of the reference shift while the reference moves, 1/s
    /// (`>= 0`; 0 disables).
    pub k_i: SVector<T, N>,
    /// Integral gain while the reference rests, 1/s (`>= 0`).
    pub k_i_rest: SVector<T, N>,
    /// Bound of |z_i|, m (`> 0`): the clamping anti-windup.
    pub shift_max: SVector<T, N>,
    /// Speed below which an axis counts as stuck, m/s (`>= 0`; 0 disables
    /// the stick-consistent velocity).
    pub v_stick: T,
    /// Largest |S_f(v')| of the stick-consistent velocity (`0 < s_max < 1`).
    pub s_max: T,
    /// Remove the Coulomb compensation while the reference rests.
    pub rest_friction: bool,
    /// In-position band while the reference rests, m (`>= 0`; 0 disables):
    /// an axis within it stops integrating and its shift relaxes.
    pub hold_band: T,
    /// Rate at which the shift of an in-position axis relaxes to 0, 1/s
    /// (`>= 0`).
    pub hold_release: T,
    /// Clear the reference shift when the reference starts to move.
    pub release_on_start: bool,
}

impl<T: RealField + Copy, const N: usize> ExtendedConfig<T, N> {
    /// Every extension off: [`Extended`] then runs exactly
    /// [`Controller`] with `inner` (bit for bit).
    pub fn paper() -> Self {
        Self {
            inner: DiarcConfig::paper(),
            k_i: SVector::zeros(),
            k_i_rest: SVector::zeros(),
            shift_max: SVector::repeat(c(5e-3)),
            v_stick: T::zero(),
            s_max: c(0.97),
            rest_friction: false,
            hold_band: T::zero(),
            hold_release: T::zero(),
            release_on_start: false,
        }
    }

    /// The extension tuned on `Rig::paper_like()` (module docs): the
    /// paper's inner gains with desired compensation
    /// ([`CompensationVelocity::Desired`]) and the theta1 estimator held
    /// below 10 mm/s (the Stribeck region, where `A_f S_f(xd)` does not
    /// describe the friction); `k_i` 10 /s, `k_i_rest` 40 /s, `shift_max`
    /// 5 mm, in-position band 20 um with the shift relaxing at 20 /s, the
    /// shift cleared when the reference starts to move, rest-aware friction
    /// compensation on, stick-consistent velocity off.
    pub fn paper_like() -> Self {
        let mut inner = DiarcConfig::paper();
        inner.compensation_velocity = CompensationVelocity::Desired;
        inner.estimation_min_speed = c(0.01);
        Self {
            inner,
            k_i: SVector::repeat(c(10.0)),
            k_i_rest: SVector::repeat(c(40.0)),
            rest_friction: true,
            hold_band: c(2e-5),
            hold_release: c(20.0),
            release_on_start: true,
            ..Self::paper()
        }
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        self.inner.validate()?;
        non_negative_all(&self.k_i, "k_i")?;
        non_negative_all(&self.k_i_rest, "k_i_rest")?;
        for v in self.shift_max.iter() {
            if !v.is_finite() {
                return Err(Error::NonFinite("shift_max"));
            }
            if !(*v > T::zero()) {
                return Err(Error::NonPositive("shift_max"));
            }
        }
        if !self.v_stick.is_finite() {
            return Err(Error::NonFinite("v_stick"));
        }
        if self.v_stick < T::zero() {
            return Err(Error::Negative("v_stick"));
        }
        if !self.s_max.is_finite() {
            return Err(Error::NonFinite("s_max"));
        }
        if !(self.s_max > T::zero() && self.s_max < T::one()) {
            return Err(Error::OutOfRange("s_max"));
        }
        for (v, name) in [
            (self.hold_band, "hold_band"),
            (self.hold_release, "hold_release"),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite(name));
            }
            if v < T::zero() {
                return Err(Error::Negative(name));
            }
        }
        Ok(())
    }
}

impl<T: RealField + Copy, const N: usize> Default for ExtendedConfig<T, N> {
    fn default() -> Self {
        Self::paper_like()
    }
}

fn non_negative_all<T: RealField + Copy, const N: usize>(
    v: &SVector<T, N>,
    name: &'static str,
) -> Result<(), Error> {
    for x in v.iter() {
        if !x.is_finite() {
            return Err(Error::NonFinite(name));
        }
        if *x < T::zero() {
            return Err(Error::Negative(name));
        }
    }
    Ok(())
}

/// One period of [`Extended`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ExtendedOutput<T: RealField + Copy, const N: usize> {
    /// The applied valve commands, V, inside the valve's range.
    pub u: SVector<T, N>,
    /// The inner law's output for the shifted inputs (its `u` differs from
    /// [`ExtendedOutput::u`] only in rest periods with `rest_friction`).
    pub inner: Output<T, N>,
    /// Reference shift z used in this period, m (`e' = e + z`).
    pub shift: SVector<T, N>,
    /// Its rate `k_i e` (0 in fault periods), m/s.
    pub shift_rate: SVector<T, N>,
    /// Velocity fed to the inner law, m/s.
    pub velocity: SVector<T, N>,
    /// Axes taken as stuck (stick-consistent velocity used).
    pub stuck: [bool; N],
    /// The reference rested (rest-aware friction compensation active if
    /// configured).
    pub rest: bool,
}

/// The extended controller: the DIARC law plus the module's extensions.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Extended<T: RealField + Copy, const N: usize> {
    cfg: ExtendedConfig<T, N>,
    inner: Controller<T, N>,
    z: SVector<T, N>,
    was_rest: bool,
}

impl<T: RealField + Copy, const N: usize> Extended<T, N> {
    /// Validate `cfg` and start from rest (z = 0, the inner initial state).
    pub fn new(cfg: ExtendedConfig<T, N>) -> Result<Self, Error> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            inner: Controller::new(cfg.inner)?,
            z: SVector::zeros(),
            was_rest: false,
        })
    }

    /// [`ExtendedConfig::paper_like`].
    pub fn paper_like() -> Result<Self, Error> {
        Self::new(ExtendedConfig::paper_like())
    }

    /// The configuration.
    pub fn config(&self) -> &ExtendedConfig<T, N> {
        &self.cfg
    }

    /// The inner controller.
    pub fn inner(&self) -> &Controller<T, N> {
        &self.inner
    }

    /// The reference shift z, m.
    pub fn shift(&self) -> &SVector<T, N> {
        &self.z
    }

    /// One sample period.
    pub fn update(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> ExtendedOutput<T, N> {
        let cfg = &self.cfg;
        let zero = T::zero();
        let rest = r.xdot == zero && r.xddot == zero && r.xdddot == zero;
        let e = m.x.add_scalar(-r.x);
        if cfg.release_on_start && self.was_rest && !rest {
            self.z = SVector::zeros();
        }
        self.was_rest = rest;
        let theta1 = self.inner.state().theta1();
        let area = cfg.inner.model.cylinder.area;
        let mut shifted = *m;
        let mut stuck = [false; N];
        for (i, stuck_i) in stuck.iter_mut().enumerate() {
            shifted.x[i] = m.x[i] + self.z[i];
            if m.xdot[i].abs() < cfg.v_stick {
                let th = theta1.get(i).copied().unwrap_or_else(Vector3::zeros);
                let force = area * (m.pa[i] - m.pb[i]) + th.z;
                let s = if th.y > c(1e-6) {
                    clamp(force / th.y, -cfg.s_max, cfg.s_max)
                } else {
                    zero
                };
                // S_f^-1(s) = tan(pi s / 2) / 1000.
                let v = (T::frac_pi_2() * s).tan() / c(1000.0);
                if v.is_finite() {
                    shifted.xdot[i] = v;
                    *stuck_i = true;
                }
            }
        }
        let out = self.inner.update(&shifted, r);
        let mut u = out.u;
        let normal = out.diagnostics.fault.is_none();
        if normal && rest && cfg.rest_friction {
            self.rest_command(m, &shifted, r, &out, &mut u);
        }
        let mut rate = SVector::<T, N>::zeros();
        if normal {
            for i in 0..N {
                let k = if rest { cfg.k_i_rest[i] } else { cfg.k_i[i] };
                let mut ri = k * e[i];
                if rest && e[i].abs() < cfg.hold_band {
                    ri = -cfg.hold_release * self.z[i];
                }
                let next = self.z[i] + cfg.inner.ts * ri;
                if next.is_finite() {
                    rate[i] = ri;
                    self.z[i] = clamp(next, -cfg.shift_max[i], cfg.shift_max[i]);
                }
            }
        }
        ExtendedOutput {
            u,
            inner: out,
            shift: shifted.x - m.x,
            shift_rate: rate,
            velocity: shifted.xdot,
            stuck,
            rest,
        }
    }

    /// Steps 1-3 of the inner law with the Coulomb compensation removed
    /// (theta1_hat' = [b, 0, theta1_3]), from the states the inner law used.
    fn rest_command(
        &self,
        m: &Measurement<T, N>,
        shifted: &Measurement<T, N>,
        r: &Reference<T>,
        out: &Output<T, N>,
        u: &mut SVector<T, N>,
    ) {
        let d = &out.diagnostics;
        let diarc = self.inner.diarc();
        let no_coulomb = |t: &[Vector3<T>; N]| -> [Vector3<T>; N] {
            core::array::from_fn(|i| {
                let mut v = t.get(i).copied().unwrap_or_else(Vector3::zeros);
                v.y = T::zero();
                v
            })
        };
        let th1 = no_coulomb(&d.theta1);
        let th1_rate = no_coulomb(&d.theta1_rate);
        // Position shifted, velocity as measured (S_f no longer enters).
        let x = shifted.x;
        let xdot = m.xdot;
        let p_load = m.pa - m.pb;
        let demand = diarc.load_pressure_demand(&x, &xdot, &th1, &d.dc1, &d.z, r);
        let rate = diarc.load_pressure_rate(&x, &xdot, &p_load, &th1, &th1_rate, &d.dc1_rate, r);
        let flow = diarc.load_flow_demand(
            &p_load,
            &demand.p_ld,
            &demand.errors.r,
            &d.f_p,
            &d.theta2,
            &rate.pdot_ldc,
            &d.dc2,
        );
        let model = &self.cfg.inner.model;
        let cond = diarc.conditions(shifted);
        let paths: [PathCoefficients<T>; N] =
            core::array::from_fn(|i| PathCoefficients::new(model, &cond[i]));
        let valve = diarc.valve_command(&flow.q_ld, &paths);
        let (lo, hi) = (model.valve.command_min, model.valve.command_max);
        for i in 0..N {
            let v = valve.u[i];
            if !valve.invalid[i] && v.is_finite() && v >= lo && v <= hi {
                u[i] = v;
            }
        }
    }
}

impl<T: RealField + Copy, const N: usize> SyncController<T, N> for Extended<T, N> {
    fn step(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N> {
        self.update(m, r).u
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.z = SVector::zeros();
    }
}
