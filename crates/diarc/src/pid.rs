//! The conventional baseline (docs/model.md §6 (b)): per-axis PID with velocity and
//! acceleration feed-forward plus a cross-coupled PI on the
//! synchronization error (the Jang 2004 / Shibata 2006 structure), acting
//! directly on the valve command.
//!
//! ```text
//! v_i = -(K_P e_i + K_I int(e_i) + K_D ed_i)            per-axis PID
//!       + K_V xd_d + K_A xdd_d                          feed-forward
//!       - (K_C (T^T sigma)_i + K_CI (T^T int(sigma))_i)  cross-coupled PI
//!       - K_PL pL_i                                     load-pressure damping
//! u_i = clamp(u0 + v_i + u_ov * tanh(v_i / w_ov))       overlap compensation
//! ```
//!
//! The integrators are forward Euler at Ts with conditional integration
//! (anti-windup): an axis integrator does not grow further in the
//! direction of its saturated command, the coupling integrator holds while
//! any command is saturated, and each integral *contribution* (volts) is
//! clamped to `integral_limit`. The load-pressure term damps the air-spring
//! resonance; the steady load pressure it opposes is taken up by the
//! integrator.
//!
//! # Tuning (on `pneu_model::Rig::<f64, 2>::paper_like()`, sine-0.25)
//! 1. Velocity feed-forward from an open-loop test on the rig: a constant
//!    command 5 V + du drives the piston at about 0.8 m/s per volt beyond
//!    the 0.15 V overlap (0.30 m/s at 0.5 V, 1.5 m/s at 2 V), so
//!    K_V = 1.2 V s/m and u_ov = 0.15 V.
//! 2. A grid over K_P in 50..3200 V/m, K_D in 0..96 V s/m, K_I in
//!    0..320000 V/(m s) and K_PL in 0..1e-4 V/Pa (uncoupled, 10 s runs),
//!    ranked by the larger of the two L2\[e\]. Low gains end in a stick-slip
//!    limit cycle (the rig's Stribeck friction, F_s > F_c, stops the piston
//!    at every reversal; L2\[e\] ~ 2 mm at K_P = 100). What breaks it is a
//!    stiff PI (K_I / K_P ~ 80 1/s) with strong velocity damping and a
//!    little load-pressure damping; the best cell was K_P 2000, K_D 48,
//!    K_I 160000-320000, K_PL 2e-5 (L2\[e\] 0.17/0.18 mm), but it is at the
//!    edge of stability: with `Rig::harsh()` (100 Hz valve) it rings and
//!    sits at a limit 66 % of the time. One step back, K_P 1500, K_D 40,
//!    K_I 120000, K_PL 2e-5, is stable on both rigs (paper_like sine-0.25
//!    L2\[e\] 0.22/0.28 mm; harsh 0.37/0.29 mm).
//! 3. The acceleration feed-forward (K_A 0..1.5 V s^2/m) and K_V in 1.2..4
//!    change L2\[e\] by less than 2 %: the stiff PI dominates. K_A = 0.
//! 4. Cross-coupled PI: the differential mode sees K_P + 4 K_C (for N = 2,
//!    `T^T T` has eigenvalue 4), so K_C must stay a small fraction of K_P;
//!    K_C = 500 already puts the loop into saturated oscillation. K_C = 100,
//!    K_CI = 10000 lower L2\[sigma\] on sine-0.25 from 0.22 to 0.19 mm and
//!    on the smooth step from 0.77 to 0.33 mm; on `harsh()` they cost
//!    accuracy (the coupled loop rings there).
//!
//! Result ([`PidConfig::tuned`], 2..20 s): paper_like sine-0.25 L2\[e\]
//! 0.21/0.28 mm, max|e| 1.4/1.8 mm, L2\[sigma\] 0.19 mm, max|sigma| 1.5 mm,
//! never at a command limit, 61 g of air (DIARC with the paper's gains:
//! 0.16/0.18 mm, at a limit 99.8 % of the periods, 487 g); harsh sine-0.25
//! 0.63/0.65 mm.
//!
//! The test `tests/pid_baseline.rs` prints the resulting metrics; the grid is
//! `cargo run --release -p diarc --example pid_tuning_grid`.

use crate::coupling::Coupling;
use crate::error::{check, Error};
use crate::trajectory::Reference;
use crate::SyncController;
use nalgebra::{RealField, SVector};
use pneu_model::{clamp, convert as c, Measurement, ValveMap};

/// Gains of the PID baseline (per axis; volts per SI unit).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PidConfig<T: RealField + Copy, const N: usize> {
    /// K_P, V/m.
    pub kp: SVector<T, N>,
    /// K_I, V/(m s).
    pub ki: SVector<T, N>,
    /// K_D, V s/m (on the measured velocity error).
    pub kd: SVector<T, N>,
    /// Velocity feed-forward K_V, V s/m.
    pub kv: SVector<T, N>,
    /// Acceleration feed-forward K_A, V s^2/m.
    pub ka: SVector<T, N>,
    /// Cross-coupled proportional gain K_C on `T^T sigma`, V/m.
    pub kc: SVector<T, N>,
    /// Cross-coupled integral gain K_CI on `T^T int(sigma)`, V/(m s).
    pub kci: SVector<T, N>,
    /// Load-pressure damping K_PL, V/Pa (0 disables it).
    pub kpl: SVector<T, N>,
    /// Bound of each integral contribution, V (> 0).
    pub integral_limit: SVector<T, N>,
    /// Overlap compensation u_ov, V (>= 0): added with the sign of v.
    pub overlap: T,
    /// Width w_ov of the smooth sign of the overlap compensation, V (> 0).
    pub overlap_width: T,
    /// The synchronization transform (default: ring).
    pub coupling: Coupling<T, N>,
    /// The valve's centre and command range.
    pub valve: ValveMap<T>,
    /// Sample period Ts, s.
    pub ts: T,
}

impl<T: RealField + Copy, const N: usize> PidConfig<T, N> {
    /// The gains tuned on `paper_like()` (see the module docs).
    pub fn tuned() -> Self {
        let v = |x: f64| SVector::<T, N>::repeat(c(x));
        Self {
            kp: v(1500.0),
            ki: v(120000.0),
            kd: v(40.0),
            kv: v(1.2),
            ka: v(0.0),
            kc: v(100.0),
            kci: v(10000.0),
            kpl: v(2e-5),
            integral_limit: v(5.0),
            overlap: c(0.15),
            overlap_width: c(0.02),
            coupling: Coupling::ring(),
            valve: ValveMap::paper(),
            ts: c(1e-3),
        }
    }

    /// Without the cross-coupled PI (K_C = K_CI = 0).
    pub fn uncoupled(mut self) -> Self {
        self.kc = SVector::zeros();
        self.kci = SVector::zeros();
        self
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::all_non_negative(&self.kp, "kp")?;
        check::all_non_negative(&self.ki, "ki")?;
        check::all_non_negative(&self.kd, "kd")?;
        check::all_finite(&self.kv, "kv")?;
        check::all_finite(&self.ka, "ka")?;
        check::all_non_negative(&self.kc, "kc")?;
        check::all_non_negative(&self.kci, "kci")?;
        check::all_non_negative(&self.kpl, "kpl")?;
        check::all_positive(&self.integral_limit, "integral_limit")?;
        check::non_negative(self.overlap, "overlap")?;
        check::positive(self.overlap_width, "overlap_width")?;
        check::positive(self.ts, "ts")?;
        self.coupling.validate()?;
        self.valve.validate().map_err(Error::Model)
    }
}

impl<T: RealField + Copy, const N: usize> Default for PidConfig<T, N> {
    fn default() -> Self {
        Self::tuned()
    }
}

/// The contribution of each PID term in one period, V.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PidTerms<T: RealField + Copy, const N: usize> {
    /// -K_P e.
    pub p: SVector<T, N>,
    /// -K_I int(e).
    pub i: SVector<T, N>,
    /// -K_D ed.
    pub d: SVector<T, N>,
    /// K_V xd_d + K_A xdd_d.
    pub feedforward: SVector<T, N>,
    /// -K_C T^T sigma - K_CI T^T int(sigma).
    pub coupling: SVector<T, N>,
    /// -K_PL pL.
    pub pressure: SVector<T, N>,
}

/// The PID baseline controller (configuration and state together).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Pid<T: RealField + Copy, const N: usize> {
    cfg: PidConfig<T, N>,
    int_e: SVector<T, N>,
    int_sigma: SVector<T, N>,
    last_terms: Option<PidTerms<T, N>>,
}

impl<T: RealField + Copy, const N: usize> Pid<T, N> {
    /// Validate and start with zero integrators.
    pub fn new(cfg: PidConfig<T, N>) -> Result<Self, Error> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            int_e: SVector::zeros(),
            int_sigma: SVector::zeros(),
            last_terms: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PidConfig<T, N> {
        &self.cfg
    }

    /// The terms of the last period (None before the first or after a
    /// non-finite input).
    pub fn terms(&self) -> Option<&PidTerms<T, N>> {
        self.last_terms.as_ref()
    }

    fn ok(m: &Measurement<T, N>, r: &Reference<T>) -> bool {
        r.is_finite()
            && m.x
                .iter()
                .chain(m.xdot.iter())
                .chain(m.pa.iter())
                .chain(m.pb.iter())
                .all(|v| v.is_finite())
    }

    /// One period: valve commands, V.
    pub fn update(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N> {
        let cfg = &self.cfg;
        let centre = cfg.valve.centre;
        if !Self::ok(m, r) {
            self.last_terms = None;
            return SVector::repeat(centre);
        }
        let e = m.x.add_scalar(-r.x);
        let ed = m.xdot.add_scalar(-r.xdot);
        let sigma = cfg.coupling.sync_error(&e);
        let t_sigma = cfg.coupling.back(&sigma);
        let t_int = cfg.coupling.back(&self.int_sigma);
        let lim = &cfg.integral_limit;
        let bounded = |k: T, s: T, l: T| clamp(-k * s, -l, l);
        let terms = PidTerms {
            p: -cfg.kp.component_mul(&e),
            i: SVector::from_fn(|i, _| bounded(cfg.ki[i], self.int_e[i], lim[i])),
            d: -cfg.kd.component_mul(&ed),
            feedforward: cfg.kv * r.xdot + cfg.ka * r.xddot,
            coupling: SVector::from_fn(|i, _| {
                -cfg.kc[i] * t_sigma[i] + bounded(cfg.kci[i], t_int[i], lim[i])
            }),
            pressure: -cfg.kpl.component_mul(&(m.pa - m.pb)),
        };
        let v = terms.p + terms.i + terms.d + terms.feedforward + terms.coupling + terms.pressure;
        let u = SVector::<T, N>::from_fn(|i, _| {
            let vi = v[i];
            let ov = if cfg.overlap > T::zero() {
                cfg.overlap * (vi / cfg.overlap_width).tanh()
            } else {
                T::zero()
            };
            cfg.valve.clamp_command(centre + vi + ov)
        });
        // Conditional integration: an axis integrator holds while its
        // growth would push a saturated command further into saturation;
        // the coupling integrator holds while any command is saturated.
        let any_sat = u
            .iter()
            .any(|v| *v >= cfg.valve.command_max || *v <= cfg.valve.command_min);
        for i in 0..N {
            let sat_hi = u[i] >= cfg.valve.command_max;
            let sat_lo = u[i] <= cfg.valve.command_min;
            // Growth of int(e) pushes u down (the term is -K_I int(e)).
            let blocked = (sat_hi && e[i] < T::zero()) || (sat_lo && e[i] > T::zero());
            if !blocked {
                let n = self.int_e[i] + e[i] * cfg.ts;
                if n.is_finite() {
                    self.int_e[i] = n;
                }
            }
            if !any_sat {
                let n = self.int_sigma[i] + sigma[i] * cfg.ts;
                if n.is_finite() {
                    self.int_sigma[i] = n;
                }
            }
        }
        self.last_terms = Some(terms);
        u
    }
}

impl<T: RealField + Copy, const N: usize> SyncController<T, N> for Pid<T, N> {
    fn step(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N> {
        self.update(m, r)
    }

    fn reset(&mut self) {
        self.int_e = SVector::zeros();
        self.int_sigma = SVector::zeros();
        self.last_terms = None;
    }
}
