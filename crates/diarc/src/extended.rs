//! An extension of the paper's law for stick-slip friction and load steps
//! (beyond the paper; the paper-faithful law stays [`DiarcConfig::paper`]
//! and [`crate::Controller`]).
//!
//! [`Extended`] wraps a [`Controller`] whose configuration switches on two
//! options of the inner law, and adds integral action around it. Nothing
//! changes the rig, the scenarios or the gains of SPEC 7.
//!
//! ## Cause found
//!
//! On `Rig::paper_like()` the paper's law hunts whenever a piston sticks
//! (dwells, velocity reversals): +-100 N force swings at ~12 Hz,
//! +-0.5..1 mm position jumps. The calculable derivative (SPEC 4.3) contains
//! `-(-theta1_1 - theta1_2 S_f'(xd)) xdd_hat / A`, and with
//! `S_f'(0) = 637 s/m`, `A_f ~ 80 N` and a stuck piston (true acceleration
//! 0, model acceleration `xdd_hat = (A pL + phi1^T theta1_hat)/M != 0`) it is
//! a pressure feedback of about `+A_f S_f'(0)/M ~ +2e4 1/s`, more than the
//! stabilizing `K_q + h2^2/(4 eta2) = 4400 1/s`: below ~2 mm/s of measured
//! velocity (twice the sensor noise) the pressure loop is unstable and runs
//! into the valve limits.
//!
//! ## 1. Desired compensation ([`CompensationVelocity::Desired`])
//!
//! Step 1's model compensation `phi1^T theta1_hat` is evaluated at the
//! reference velocity `xd_d` instead of the measured one (Yao's desired
//! compensation ARC). Its derivative through the velocity is then
//! `(-theta1_1 - theta1_2 S_f'(xd_d)) xdd_d`, known exactly: the positive
//! feedback above is gone. The friction feed-forward follows the reference:
//! zero while it rests, pointing the way it moves at a start, free of the
//! velocity noise. While the reference rests the model acceleration
//! `xdd_hat` leaves out the Coulomb term too (a piston held by static
//! friction is not pushed by `S_f` of the noise); otherwise it keeps the
//! measured velocity (it estimates the physical acceleration).
//!
//! *Stability (SPEC 4).* The difference to the paper's law is
//! `Delta = phi1(xd)^T theta1 - phi1(xd_d)^T theta1`, bounded by
//! `b |ed| + 2 A_f`: a Lipschitz term in the velocity error, dominated by the
//! linear feedback `K_r r` as in Yao's proof, plus a bounded term of the
//! size of the Coulomb friction that the robust term `h1^2/(4 eta1) r` and
//! the fast compensation are there to dominate (h1 = 100 N against
//! F_c = 60/75 N). The Lyapunov step keeps its structure and the tracking
//! error its ultimate bound.
//!
//! ## 2. Estimation gated by speed (`estimation_min_speed` = 10 mm/s)
//!
//! The theta1 estimator holds while the measured or the filtered velocity is
//! below 10 mm/s (the Stribeck speed of SPEC 2.7). There the regression
//! `M xdd - A pL = -b xd - A_f S_f(xd) + theta1_3` is wrong: a sticking
//! piston's friction is anything within the static band, and `S_f` of the
//! velocity noise is +-0.5. Holding an estimate is always inside the DIARC
//! argument (the projection and the bounds are untouched).
//!
//! ## 3. Integral action with anti-windup (`k_i`, `k_i_rest`, `shift_max`,
//! `hold_band`, `hold_release`, `release_on_start`)
//!
//! An outer loop shifts the position fed to the inner law per axis:
//! `x_i' = x_i + z_i` (so `e_i' = e_i + z_i`), `z_i' = k_i e_i` (`k_i_rest`
//! while the reference rests), `|z_i| <= shift_max` (clamping anti-windup),
//! frozen in fault periods. While the reference rests an axis inside the
//! in-position band (`|e_i| < hold_band`) stops integrating and its shift
//! relaxes at `hold_release`, so a piston that static friction holds in
//! position is not left pushing against it; when the reference starts to
//! move the shift is cleared, so no axis starts a move with a force built up
//! at rest (the two axes would then break away at different times). The
//! velocity is not shifted and the shift's derivatives are left at zero: the
//! inner law sees `d/dt e' = ed + z'` but computes with `ed`, a known,
//! bounded mismatch of at most `M Lambda k_i |e|` in Step 1
//! (2.6 * 100 * 10 * 1 mm = 2.6 N for 1 mm of error; 10 N at rest with
//! k_i_rest = 40), inside the Step-1 bound h1 = 100 N that the robust term
//! dominates.
//!
//! ## Measured on `Rig::paper_like()` (seeds 1-3; tests and
//! `examples/extended_study.rs`)
//!
//! Disturbance: load-phase `L2[sigma]` 0.229 / 0.232 / 0.228 mm (paper law
//! 1.72 / 1.11 / 1.00), |sigma| back below 0.3 mm within 0.2 s of each load
//! change. Smooth step: end-of-dwell worst 0.125 / 0.142 / 0.050 mm with 4-6
//! of 7 dwells below 0.05 mm (paper law 1.31 / 1.04 / 1.56), max|sigma|
//! 1.16 / 1.52 / 1.20 mm (paper law 3.42 / 3.80 / 3.01): the SPEC's
//! smooth-step figures (every dwell < 0.05 mm, max|sigma| <= 0.92 mm) are
//! not reached; the remaining peaks are stick-slip of both pistons while the
//! reference accelerates through the Stribeck region (negative damping of
//! ~(F_s - F_c)/v_s = 3000 N s/m against the law's ~900 N s/m; raising the
//! gains makes the bang-bang pressure loop limit-cycle). Sine and multisine:
//! within a few percent of the paper law or better (sine-0.5 max|e| 0.5 vs
//! 1.3/3.2 mm).
//!
//! `no_std`, no allocation, generic over T and N, no panics; fault periods
//! give the inner safe command.

use crate::config::{CompensationVelocity, DiarcConfig};
use crate::controller::{Controller, Output, SyncController};
use crate::error::Error;
use crate::trajectory::Reference;
use nalgebra::{RealField, SVector};
use pneu_model::{clamp, convert as c, Measurement};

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
    /// shift cleared when the reference starts to move.
    pub fn paper_like() -> Self {
        let mut inner = DiarcConfig::paper();
        inner.compensation_velocity = CompensationVelocity::Desired;
        inner.estimation_min_speed = c(0.01);
        Self {
            inner,
            k_i: SVector::repeat(c(10.0)),
            k_i_rest: SVector::repeat(c(40.0)),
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
    /// The inner law's output for the shifted position (its `u` is
    /// [`ExtendedOutput::u`]).
    pub inner: Output<T, N>,
    /// Reference shift z used in this period, m (`e' = e + z`).
    pub shift: SVector<T, N>,
    /// Its rate `k_i e` (0 in fault periods), m/s.
    pub shift_rate: SVector<T, N>,
    /// The reference rested (`k_i_rest` and the in-position band apply).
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

    /// Clear a latched measurement fault of the inner controller
    /// ([`Controller::rearm`]).
    pub fn rearm(&mut self) {
        self.inner.rearm();
    }

    /// One sample period.
    pub fn update(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> ExtendedOutput<T, N> {
        let cfg = &self.cfg;
        let rest = r.is_rest();
        let e = m.x.add_scalar(-r.x);
        if cfg.release_on_start && self.was_rest && !rest {
            self.z = SVector::zeros();
        }
        self.was_rest = rest;
        let mut shifted = *m;
        for i in 0..N {
            shifted.x[i] = m.x[i] + self.z[i];
        }
        let out = self.inner.update(&shifted, r);
        let normal = out.diagnostics.fault.is_none();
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
            u: out.u,
            inner: out,
            shift: shifted.x - m.x,
            shift_rate: rate,
            rest,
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
        self.was_rest = false;
    }
}
