//! An extension of the paper's law for stick-slip friction and load steps
//! (beyond the paper; the paper-faithful law stays [`DiarcConfig::paper`]
//! and [`crate::Controller`]).
//!
//! [`Extended`] wraps a [`Controller`] built with two options of the inner
//! law ([`ExtendedConfig::law`], a [`LawOptions`]; sections 1, 2), adds
//! integral action around it (3), breakaway preloads (4), a second instance
//! of the law for moves from rest (5), a valve governor (6), a reversal
//! of the fast compensation where the reference turns (7) and its release
//! at every breakaway (8). Nothing changes the rig, the scenarios or the
//! gains of docs/model.md §7.
//!
//! ## Cause found
//!
//! On `Rig::paper_like()` the paper's law hunts whenever a piston sticks
//! (dwells, velocity reversals): +-100 N force swings at ~12 Hz,
//! +-0.5..1 mm position jumps. The calculable derivative (docs/model.md §4.3) contains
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
//! *Stability (docs/model.md §4).* The difference to the paper's law is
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
//! below 10 mm/s (the Stribeck speed of docs/model.md §2.7). There the regression
//! `M xdd - A pL = -b xd - A_f S_f(xd) + theta1_3` is wrong: a sticking
//! piston's friction is anything within the static band, and `S_f` of the
//! velocity noise is +-0.5. Holding an estimate is always inside the DIARC
//! argument (the projection and the bounds are untouched). diarc-robust
//! holds below 2 mm/s: without the gate A_f_hat drifts at its rate limit
//! through every dwell of the smooth step, differently on each axis, and
//! the axes then break away 10 ms apart (max|sigma| 1.41 mm against 0.53
//! with it; docs/family.md).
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
//! ## 4. Breakaway preloads (`breakaway`)
//!
//! Static friction holds a resting piston with whatever net force
//! `F = A pL + theta1_3` it stopped with (pressures measured, no model): at
//! the end of a dwell one piston of the paper-like rig rests with +30 N, the
//! other with -40 N. When the reference starts, they then break away 20-40 ms
//! apart while the reference accelerates: 1-1.5 mm of sigma, the largest
//! sigma of the smooth step.
//!
//! *At a move start* every axis is preloaded to the same net force
//! `start_preload` (60 N, below the breakaway forces 90 / 110 N) in the
//! direction of the move, from the net force it rested with (averaged over
//! `force_time`): `Delta_i = d F_start - F_rest,i`, fed as a shift of the
//! position, `-Delta_i / (K_r Lambda)`, removed the period the axis moves
//! (`moving_speed` in the direction of the move). The two then break away
//! a median 6 ms apart instead of 13 ms (seeds 1-3, 21 moves), and the
//! largest sigma of a move is mostly no longer at its start.
//!
//! *At rest* an axis outside the in-position band that has not moved for
//! `stuck_periods` is preloaded the same way to `rest_preload` (45 N)
//! towards its target, once per stick, if that pushes harder towards the
//! target than it already does; the integral then creeps the last newtons.
//! Without it the integral must first unwind the holding force (up to 200 N
//! at ~150 N/s, more than a second) and the piston often stays 50-100 um off
//! at the end of a 2 s dwell.
//!
//! ## 5. A state per regime (`move_state`)
//!
//! A move from rest to rest runs on a second instance of the same law with
//! its own state (compensation dc1/dc2, estimates, integral Z, filters); the
//! first instance positions at rest and tracks continuous references (one
//! that never rests, such as the sine, never leaves it). The inactive
//! instance is held (not stepped) and continues where it stopped. Each
//! instance adapts only on the data of its regime: at the start of a move
//! the rest instance's dc1 sits at its +-10 N bound and its pressure-offset
//! estimate theta2 at -12..-25 (the pressure dynamics of a valve chattering
//! around a stuck piston), the move instance's at +-1..2 N and +-1..3, what
//! moving pistons need.
//!
//! *Stability (4, 5).* A preload is a bounded shift of the fed position
//! (`|z| <= shift_max`), the same kind of known, bounded mismatch as the
//! integral action of section 3, applied as a step at most once per stick
//! and removed when the axis moves; between those events the law is the
//! DIARC law of section 1 with its robust terms. Both instances are that
//! same law (same gains, same Lyapunov function); the switch between them
//! happens only when the reference starts or stops, at least a move or a
//! dwell apart: a switched system with a dwell time, each mode bounded by
//! its own DIARC argument, the held state of the other bounded by its
//! projections.
//!
//! ## 6. A valve governor (`governor`)
//!
//! A slow valve (80-100 Hz) with a measurement dead time leaves the
//! pressure loop too little phase margin for the gains that suit the rest
//! of the family: the valve then chatters between its limits (13-34 Hz,
//! 15-70 % of the periods at a limit). Per axis, the governor averages two
//! indicators over `window` (first order): "the command is at a limit of
//! the valve's range" and "the command has reached the limit opposite to
//! the last one it was at" (a reversal). While the first average is
//! above `engage` and the second shows at least `min_reversal_rate`
//! reversals per second, it lowers the axis's pressure-loop robust gain
//! `h2^2 / (4 eta2)` (the largest term of the pressure feedback) at
//! `down_rate`, down to `min_scale` times its configured value; below
//! `release` it restores it at `up_rate`; otherwise it holds. The
//! reversals tell a valve chattering between its limits from one that a
//! fast move holds open at one limit: lowering the gain helps the first
//! and only makes the second track worse. But a valve can also chatter
//! between one limit and the middle of its range, with about one reversal
//! a second; `min_reversal_rate` 0 (diarc-robust's) engages on the time
//! at a limit alone and catches it too. Fault periods are not counted. A scale of 1 is the
//! configured gain bit for bit, so a loop whose valve stays off its limits
//! runs exactly as without the governor.
//!
//! With `fast_rate` the same scale also lowers the axis's fast
//! compensation rate gamma_c1 (Eq. 24). The pressure-loop gain alone does
//! not stop the chatter of the family's slow corner: with both valves near
//! 80 Hz and a period of delay, dc1_hat, adapting at gamma_c1 ~ 4e4, is
//! part of the loop that oscillates at ~20 Hz (halving gamma_c1 or K_sigma
//! stops it, halving K_p, K_q, Lambda or eta2^-1 does not; docs/family.md,
//! "The governor on the fast compensation's rate").
//!
//! With `sync` the governor also lowers the axis's synchronization gain
//! K_sigma, on its own, lower threshold ([`SyncGovernor::engage`]; 5 % in
//! diarc-robust) and to its own floor, at the same rates and with the same
//! release. A K_sigma large enough for a load step on one axis (1.3e4 N/m)
//! brings the slow corner's ~20 Hz cycle back with the valve at a limit in
//! only ~6 % of the periods, below the 10 % at which lowering the other
//! gains is worth its cost on the rest of the family (docs/family.md, "The
//! estimator held at rest and K_sigma under the governor").
//!
//! *Stability.* The scaled gains stay positive (`min_scale > 0`), so each
//! frozen scale is the DIARC law with a smaller robust gain: the Step-2
//! term still dominates `h2 |e_p|` with `eta2 / scale` in place of `eta2`,
//! a larger ultimate bound. A smaller gamma_c1 is still the projection
//! law of Eq. 24 (any positive rate keeps dc1_hat in its bound and the
//! Lyapunov argument; only the speed of the compensation changes), and a
//! smaller positive K_sigma is the law with that coupling gain. The
//! scale moves slowly (at most `down_rate` per second) against the
//! pressure loop's time constant of a few milliseconds.
//!
//! ## 7. The fast compensation at the reference's turns (`reversal`)
//!
//! On a sine the piston stops some 55 ms *before* the reference turns and
//! static friction holds it. While it is stuck the fast compensation dc1_hat
//! integrates the growing error in the old direction (on the paper-like rig
//! from +10 to +85 N); after the turn it must first unwind through zero to
//! the breakaway force the other way, and the piston breaks away 120 ms
//! after the turn with 2 mm of error. Friction changes sign with the
//! motion, so at the period where the reference velocity changes sign (a
//! direct sign change; a rest in between is no turn) the layer sets
//! `dc1_hat := -k dc1_hat` on every axis whose measured speed is at most
//! `max_speed`, and leaves alone an axis whose gain the valve governor has
//! lowered (`skip_while_governed`): on a slow valve with delay the step in
//! the demanded pressure would feed the chatter the governor is damping.
//! The law of that period already runs with the reversed value.
//!
//! Once the piston slides again (the first period it moves faster than
//! `release_speed` in the new direction) `dc1_hat := release_gain dc1_hat`,
//! once per turn: the static friction the reversed value pushed through is
//! gone, and a piston whose static friction is well above its Coulomb
//! friction would otherwise be thrown past the reference and ring (14 Hz,
//! +-1.2 mm after every turn on one development draw).
//!
//! *Stability.* `0 <= k <= 1` and `0 <= release_gain <= 1` keep
//! `|dc1_hat| <= dc1M`: each reset is a jump inside the projection's set,
//! at most twice per turn of the reference (half a period of the slowest
//! sine apart), of the same kind as the bounded resets of sections 4 and 5;
//! between them the law is unchanged.
//!
//! What it buys: docs/family.md, "The fast compensation reversed at the
//! turns" and "The reversal layer with a release at breakaway"
//! ([`Reversal::released`], judged with the previous `diarc-robust`'s
//! gains and not shipped). `diarc-robust` has [`Reversal::full`] with
//! section 8's slip release in place of this release.
//!
//! ## 8. The fast compensation released at every breakaway (`slip_release`)
//!
//! While a piston sticks, dc1_hat integrates the error until the demanded
//! force passes the static friction; once the piston slides, only the
//! Coulomb friction is left, which the feed-forward `A_f S_f` already
//! carries. The excess throws the piston past the reference, it sticks
//! again and the cycle repeats: a stick-slip limit cycle of 15-30 Hz
//! after a turn on a slow valve with a dead time (one held-out draw of
//! docs/family.md, dc1_hat swinging between 0 and its 105 N bound). Per
//! axis the layer counts the periods the measured speed is below
//! `stuck_speed`; the first period an axis that was stuck for at least
//! `stuck_periods` moves at `release_speed` or faster, the part of dc1_hat
//! that pushes the way it slides (`dc1_hat xdot < 0`: dc1_hat enters the
//! force as `-dc1_hat`) becomes `release_gain dc1_hat`. Between the two
//! speeds the count is kept (the axis is breaking away); a non-finite
//! speed changes nothing. Unlike section 7's release it needs no turn of
//! the reference: it acts at starts from rest and within a stick-slip
//! cycle too.
//!
//! *Stability.* `0 <= release_gain <= 1` keeps `|dc1_hat| <= dc1M`; each
//! release is a jump of dc1_hat towards 0 inside the projection's set,
//! at most once per stick (a stick lasts at least a period), of the same
//! kind as section 7's; between them the law is unchanged.
//!
//! ## Measured on `Rig::paper_like()` (tests; `examples/extended_study.rs`)
//!
//! On the current rig (W-method at 1/3 ms sub-steps; tests/extended.rs):
//! smooth step, seeds 1-40, 35 / 35 / 32 seeds meet max|sigma| <= 0.92 mm /
//! every dwell < 0.05 mm / both (the rig at 1/12 ms sub-steps, closest to
//! the exact solution: 37 / 38 / 35, and 38 / 39 / 37 on seeds 41-80);
//! disturbance load-phase `L2[sigma]` 0.22-0.32 mm over seeds 1-8, median
//! 0.29. The numbers below were measured on the rig before (RK4 at 0.2 ms
//! sub-steps), on which the design values were chosen; part of their
//! margin was that integrator's (docs/cost.md).
//!
//! Smooth step, default noise seed 1: every dwell ends below 0.05 mm (worst
//! 0.027 mm; paper law 1.31 mm) and max|sigma| is 0.77 mm (paper law
//! 3.42 mm; the paper's experiment 0.92 mm). The closed loop with
//! stick-slip is chaotic, the noise seed decides where a slip lands, so the
//! figures are counted over seeds: seeds 1-20, max|sigma| 0.67-0.88 mm
//! (<= 0.92 on all), every dwell below 0.05 mm on 19 (139 of 140 dwells;
//! seed 2 ends one dwell at 0.060 mm); seeds 1-120, 117 / 116 / 113 seeds
//! meet max|sigma| / every dwell / both, 836 of 840 dwells below 0.05 mm.
//! Each part is needed (seeds 1-60; max|sigma| <= 0.92 mm / every dwell
//! < 0.05 mm / both): sections 1-3 alone 12 / 19 / 3 seeds, with the
//! preloads 10 / 57 / 9, with the state per regime 48 / 14 / 11, with both
//! 59 / 58 / 57.
//! Disturbance: load-phase `L2[sigma]` 0.229 / 0.232 / 0.228 mm on seeds
//! 1-3 (paper law 1.72 / 1.11 / 1.00), |sigma| back below 0.3 mm within
//! 0.2 s of each load change. Sine and multisine: within a few percent of
//! the paper law or better (sine-0.5 max|e| 0.5 vs 1.3/3.2 mm); these
//! references never rest, so sections 4-5 never act there.
//!
//! `no_std`, no allocation, generic over T and N, no panics; fault periods
//! give the inner safe command, and a fault latched in either instance
//! (`Resume::Rearm`) holds both until [`Extended::rearm`].

use crate::config::DiarcConfig;
use crate::controller::{Controller, Output, SyncController};
use crate::error::{check, Error};
use crate::options::{CompensationVelocity, LawOptions};
use crate::trajectory::Reference;
use nalgebra::{RealField, SVector};
use pneu_model::{clamp, convert as c, Measurement};

/// Breakaway preloads of [`Extended`] (module docs, section 4).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Breakaway<T> {
    /// Net force every axis is preloaded to, in the direction of the move,
    /// when the reference starts, N (`>= 0`; below the smallest breakaway
    /// force).
    pub start_preload: T,
    /// Net force an axis stuck at rest outside the in-position band is
    /// preloaded to, towards its target, N (`>= 0`).
    pub rest_preload: T,
    /// Velocity in the direction of the move at which an axis counts as
    /// broken away and its start preload is removed, m/s (`> 0`; five times
    /// the velocity sensor's noise).
    pub moving_speed: T,
    /// |velocity| below which an axis at rest counts as stuck, m/s (`> 0`).
    pub stuck_speed: T,
    /// Periods an axis must be stuck before a preload at rest (`>= 1`).
    pub stuck_periods: u32,
    /// Time constant of the resting net force average, s (`> 0`).
    pub force_time: T,
}

impl<T: RealField + Copy> Breakaway<T> {
    /// The values measured on `Rig::paper_like()` (module docs): 60 N at a
    /// start and 45 N at rest (the breakaway forces are 90 / 110 N, the
    /// Coulomb forces 60 / 75 N), broken away at 5 mm/s, stuck below
    /// 2 mm/s for 20 periods, resting force averaged over 20 ms.
    pub fn paper_like() -> Self {
        Self {
            start_preload: c(60.0),
            rest_preload: c(45.0),
            moving_speed: c(5e-3),
            stuck_speed: c(2e-3),
            stuck_periods: 20,
            force_time: c(0.02),
        }
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        for (v, name) in [
            (self.start_preload, "start_preload"),
            (self.rest_preload, "rest_preload"),
        ] {
            check::finite(v, name)?;
            check::non_negative(v, name)?;
        }
        for (v, name) in [
            (self.moving_speed, "moving_speed"),
            (self.stuck_speed, "stuck_speed"),
            (self.force_time, "force_time"),
        ] {
            check::finite(v, name)?;
            check::positive(v, name)?;
        }
        if self.stuck_periods == 0 {
            return Err(Error::NonPositive("stuck_periods"));
        }
        Ok(())
    }
}

/// The valve governor of [`Extended`] (module docs, section 6): per axis,
/// the fraction of periods the command sits at a limit of the valve's
/// range and the rate of reversals (the command at the limit opposite to
/// the last one), both averaged over `window`; while the first is above
/// `engage` and the second at least `min_reversal_rate` the axis's
/// pressure-loop robust gain `h2^2 / (4 eta2)` is lowered at `down_rate`
/// (down to `min_scale` times its configured value), below `release` it
/// recovers at `up_rate`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ValveGovernor<T> {
    /// Time constant of the two averages (at a limit, reversals), s
    /// (`> 0`; a window shorter than the sample period averages over one
    /// period).
    pub window: T,
    /// Average above which the gain is lowered (in (0, 1]).
    pub engage: T,
    /// Average below which the gain recovers (in [0, `engage`]).
    pub release: T,
    /// Smallest scale of the gain (in (0, 1]).
    pub min_scale: T,
    /// Rate at which the scale falls while engaged, 1/s (`>= 0`).
    pub down_rate: T,
    /// Rate at which the scale recovers, 1/s (`>= 0`).
    pub up_rate: T,
    /// Reversals per second (the command at the limit opposite to the
    /// last one) the average must also show to engage, 1/s (`>= 0`; 0: the
    /// time at a limit alone engages).
    pub min_reversal_rate: T,
    /// Scale the axis's fast compensation rate gamma_c1 (Eq. 24) by the
    /// same scale as well (false in files written before it existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub fast_rate: bool,
    /// The synchronization gain K_sigma governed as well, on its own
    /// threshold ([`SyncGovernor`]; `None`: not governed, the default of
    /// files written before it existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub sync: Option<SyncGovernor<T>>,
}

/// The valve governor's hold on the synchronization gain K_sigma (module
/// docs, section 6): while the axis's at-limit average is above `engage`,
/// K_sigma falls at the governor's `down_rate` to `min_scale` times its
/// configured value; below the governor's `release` it recovers at
/// `up_rate`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SyncGovernor<T> {
    /// At-limit average above which K_sigma is lowered (in (0, 1]).
    pub engage: T,
    /// Smallest scale of K_sigma (in (0, 1]).
    pub min_scale: T,
}

impl<T: RealField + Copy> SyncGovernor<T> {
    /// The values of `ExtendedConfig::robust()` (docs/family.md, "The
    /// synchronization gain under the governor"): K_sigma lowered above 5 %
    /// of the periods at a limit, to half its value at most.
    pub fn robust() -> Self {
        Self {
            engage: c(0.05),
            min_scale: c(0.5),
        }
    }
}

impl<T: RealField + Copy> ValveGovernor<T> {
    /// The values of `ExtendedConfig::robust()` (docs/family.md): a 0.5 s
    /// average, engaged while above 10 % of the periods at a limit (with or
    /// without reversals: a valve that chatters between one limit and the
    /// middle of its range reverses about once a second), released below
    /// 4 %, the gains (the pressure loop's robust gain and the fast
    /// compensation's rate) lowered at 0.5 /s to at most 0.1 of their
    /// values and recovering at 0.2 /s.
    pub fn robust() -> Self {
        Self {
            window: c(0.5),
            engage: c(0.1),
            release: c(0.04),
            min_scale: c(0.1),
            down_rate: c(0.5),
            up_rate: c(0.2),
            min_reversal_rate: T::zero(),
            fast_rate: true,
            sync: Some(SyncGovernor::robust()),
        }
    }

    /// One period of a governed scale: down at `down_rate` while
    /// `engaged`, up at `up_rate` while `released`, else held; within
    /// [`floor`, 1].
    fn step_scale(&self, old: T, engaged: bool, released: bool, floor: T, ts: T) -> T {
        let next = if engaged {
            old - self.down_rate * ts
        } else if released {
            old + self.up_rate * ts
        } else {
            old
        };
        clamp(next, floor, T::one())
    }

    /// Only the hold on K_sigma ([`ValveGovernor::sync`]): the same
    /// governor with `engage` 1, so that the pressure loop's robust gain
    /// and the fast compensation's rate are never lowered (an average of
    /// an indicator in [0, 1] never exceeds 1).
    pub fn sync_only(self) -> Self {
        Self {
            engage: T::one(),
            ..self
        }
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        check::finite(self.window, "window")?;
        check::positive(self.window, "window")?;
        check::finite(self.engage, "engage")?;
        if !(self.engage > T::zero() && self.engage <= T::one()) {
            return Err(Error::OutOfRange("engage"));
        }
        check::finite(self.release, "release")?;
        if !(self.release >= T::zero() && self.release <= self.engage) {
            return Err(Error::OutOfRange("release"));
        }
        check::finite(self.min_scale, "min_scale")?;
        if !(self.min_scale > T::zero() && self.min_scale <= T::one()) {
            return Err(Error::OutOfRange("min_scale"));
        }
        if let Some(s) = &self.sync {
            check::finite(s.engage, "sync.engage")?;
            if !(s.engage > T::zero() && s.engage <= T::one()) {
                return Err(Error::OutOfRange("sync.engage"));
            }
            check::finite(s.min_scale, "sync.min_scale")?;
            if !(s.min_scale > T::zero() && s.min_scale <= T::one()) {
                return Err(Error::OutOfRange("sync.min_scale"));
            }
        }
        for (v, name) in [
            (self.down_rate, "down_rate"),
            (self.up_rate, "up_rate"),
            (self.min_reversal_rate, "min_reversal_rate"),
        ] {
            check::finite(v, name)?;
            check::non_negative(v, name)?;
        }
        Ok(())
    }
}

/// The reversal layer of [`Extended`] (module docs, section 7): when the
/// reference velocity changes sign, each axis's fast compensation becomes
/// `dc1_hat := -gain dc1_hat`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Reversal<T> {
    /// k, the share of dc1_hat carried over reversed (in [0, 1]; 0 clears
    /// it, 1 reverses it whole).
    pub gain: T,
    /// Largest |measured velocity| of an axis that is reversed, m/s
    /// (`> 0`; the largest finite value: any speed): a piston still moving
    /// at the reference's turn keeps its dc1_hat.
    pub max_speed: T,
    /// Leave an axis alone while the valve governor (section 6) has
    /// lowered its gain (scale below 1).
    pub skip_while_governed: bool,
    /// Speed in the new direction at which a reversed axis counts as
    /// broken away, m/s (`> 0`, may be the largest finite value: never).
    pub release_speed: T,
    /// At that breakaway, `dc1_hat := release_gain dc1_hat` once (in
    /// [0, 1]; 1 keeps it): the static friction the reversed dc1_hat
    /// pushed through is gone once the piston slides.
    pub release_gain: T,
}

impl<T: RealField + Copy> Reversal<T> {
    /// The whole of dc1_hat reversed on every axis (gain 1, any speed),
    /// skipped on a governed axis, kept at breakaway: the layer of
    /// `ExtendedConfig::robust()`, whose slip release (section 8) does the
    /// release.
    pub fn full() -> Self {
        let never = T::max_value().unwrap_or_else(T::one);
        Self {
            gain: T::one(),
            max_speed: never,
            skip_while_governed: true,
            release_speed: never,
            release_gain: T::one(),
        }
    }

    /// [`full`] with 70 % of dc1_hat released at breakaway, once the piston
    /// moves at 20 mm/s in the new direction (twice the Stribeck speed of
    /// the paper-like rig): the layer of the candidate judged with the
    /// previous `diarc-robust`'s gains in docs/family.md ("The reversal
    /// layer with a release at breakaway").
    ///
    /// [`full`]: Reversal::full
    pub fn released() -> Self {
        Self {
            release_speed: c(0.02),
            release_gain: c(0.3),
            ..Self::full()
        }
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        check::finite(self.gain, "reversal.gain")?;
        if !(self.gain >= T::zero() && self.gain <= T::one()) {
            return Err(Error::OutOfRange("reversal.gain"));
        }
        if !(self.max_speed > T::zero()) {
            return Err(Error::NonPositive("reversal.max_speed"));
        }
        if !(self.release_speed > T::zero()) {
            return Err(Error::NonPositive("reversal.release_speed"));
        }
        check::finite(self.release_gain, "reversal.release_gain")?;
        if !(self.release_gain >= T::zero() && self.release_gain <= T::one()) {
            return Err(Error::OutOfRange("reversal.release_gain"));
        }
        Ok(())
    }
}

/// The slip release of [`Extended`] (module docs, section 8): once an axis
/// that was stuck for `stuck_periods` breaks away, the part of its fast
/// compensation that pushes in the direction it now slides is scaled,
/// `dc1_hat := release_gain dc1_hat`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SlipRelease<T> {
    /// |measured velocity| below which an axis counts as stuck, m/s (`> 0`).
    pub stuck_speed: T,
    /// Periods an axis must have been stuck for its breakaway to count
    /// (`>= 1`).
    pub stuck_periods: u32,
    /// |measured velocity| at which a stuck axis counts as broken away,
    /// m/s (`>= stuck_speed`).
    pub release_speed: T,
    /// `dc1_hat := release_gain dc1_hat` at that breakaway when dc1_hat
    /// pushes the way the axis slides (in [0, 1]; 1 keeps it).
    pub release_gain: T,
}

impl<T: RealField + Copy> SlipRelease<T> {
    /// The values of `ExtendedConfig::robust()`: stuck below 2 mm/s (one
    /// period is enough), broken away at 50 mm/s, the whole of the pushing
    /// dc1_hat cleared (chosen on development draws; docs/family.md, "The
    /// fast compensation released at every breakaway").
    pub fn robust() -> Self {
        Self {
            stuck_speed: c(0.002),
            stuck_periods: 1,
            release_speed: c(0.05),
            release_gain: T::zero(),
        }
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        check::finite(self.stuck_speed, "slip_release.stuck_speed")?;
        check::positive(self.stuck_speed, "slip_release.stuck_speed")?;
        if self.stuck_periods == 0 {
            return Err(Error::NonPositive("slip_release.stuck_periods"));
        }
        check::finite(self.release_speed, "slip_release.release_speed")?;
        if !(self.release_speed >= self.stuck_speed) {
            return Err(Error::OutOfRange("slip_release.release_speed"));
        }
        check::finite(self.release_gain, "slip_release.release_gain")?;
        if !(self.release_gain >= T::zero() && self.release_gain <= T::one()) {
            return Err(Error::OutOfRange("slip_release.release_gain"));
        }
        Ok(())
    }
}

/// Configuration of [`Extended`] (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ExtendedConfig<T: RealField + Copy, const N: usize> {
    /// The inner DIARC law (gains, model, estimators, safeguards).
    pub inner: DiarcConfig<T, N>,
    /// The inner law's options beyond the paper (sections 1 and 2):
    /// desired compensation and the speed gate of the theta1 estimator.
    pub law: LawOptions<T>,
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
    /// Breakaway learning and preloads (section 4; `None`: off).
    pub breakaway: Option<Breakaway<T>>,
    /// Moves from rest to rest run on a second instance of the inner law
    /// with its own state (section 5). The integral shift belongs to the
    /// first instance: it is held (not integrated, not fed) during such a
    /// move; the start preload is fed to whichever instance runs.
    pub move_state: bool,
    /// The valve governor (section 6; `None`: off, the default of files
    /// written before it existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub governor: Option<ValveGovernor<T>>,
    /// The fast compensation reversed at the reference's reversals
    /// (section 7; `None`: off, the default of files written before it
    /// existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub reversal: Option<Reversal<T>>,
    /// The fast compensation released at every breakaway (section 8;
    /// `None`: off, the default of files written before it existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub slip_release: Option<SlipRelease<T>>,
}

impl<T: RealField + Copy, const N: usize> ExtendedConfig<T, N> {
    /// Every extension off: [`Extended`] then runs exactly
    /// [`Controller`] with `inner` (bit for bit).
    pub fn paper() -> Self {
        Self {
            inner: DiarcConfig::paper(),
            law: LawOptions::paper(),
            k_i: SVector::zeros(),
            k_i_rest: SVector::zeros(),
            shift_max: SVector::repeat(c(5e-3)),
            hold_band: T::zero(),
            hold_release: T::zero(),
            release_on_start: false,
            breakaway: None,
            move_state: false,
            governor: None,
            reversal: None,
            slip_release: None,
        }
    }

    /// The extension measured on `Rig::paper_like()` (module docs): the
    /// paper's inner gains with desired compensation
    /// ([`CompensationVelocity::Desired`]) and the theta1 estimator held
    /// below 10 mm/s (the Stribeck region, where `A_f S_f(xd)` does not
    /// describe the friction); `k_i` 10 /s, `k_i_rest` 40 /s, `shift_max`
    /// 5 mm, in-position band 20 um with the shift relaxing at 20 /s, the
    /// shift cleared when the reference starts to move;
    /// [`Breakaway::paper_like`]; a state per regime.
    pub fn paper_like() -> Self {
        Self {
            law: LawOptions {
                compensation_velocity: CompensationVelocity::Desired,
                estimation_min_speed: c(0.01),
                ..LawOptions::paper()
            },
            k_i: SVector::repeat(c(10.0)),
            k_i_rest: SVector::repeat(c(40.0)),
            hold_band: c(2e-5),
            hold_release: c(20.0),
            release_on_start: true,
            breakaway: Some(Breakaway::paper_like()),
            move_state: true,
            ..Self::paper()
        }
    }

    /// Check every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Error> {
        self.inner.validate()?;
        self.law.validate()?;
        check::all_non_negative(&self.k_i, "k_i")?;
        check::all_non_negative(&self.k_i_rest, "k_i_rest")?;
        check::all_positive(&self.shift_max, "shift_max")?;
        for (v, name) in [
            (self.hold_band, "hold_band"),
            (self.hold_release, "hold_release"),
        ] {
            check::finite(v, name)?;
            check::non_negative(v, name)?;
        }
        if let Some(b) = &self.breakaway {
            b.validate()?;
        }
        if let Some(g) = &self.governor {
            g.validate()?;
        }
        if let Some(v) = &self.reversal {
            v.validate()?;
        }
        if let Some(v) = &self.slip_release {
            v.validate()?;
        }
        Ok(())
    }
}

impl<T: RealField + Copy, const N: usize> Default for ExtendedConfig<T, N> {
    fn default() -> Self {
        Self::paper_like()
    }
}

/// One period of [`Extended`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ExtendedOutput<T: RealField + Copy, const N: usize> {
    /// The applied valve commands, V, inside the valve's range.
    pub u: SVector<T, N>,
    /// The output of the law instance that ran this period, for the shifted
    /// position (its `u` is [`ExtendedOutput::u`]).
    pub inner: Output<T, N>,
    /// The total position shift fed to the law this period, m
    /// (`e' = e + shift`: integral shift plus breakaway preload).
    pub shift: SVector<T, N>,
    /// Rate of the integral shift, `k_i e` (0 in fault periods and moves on
    /// the move instance), m/s.
    pub shift_rate: SVector<T, N>,
    /// The reference rested (`k_i_rest`, the in-position band and the rest
    /// preloads apply).
    pub rest: bool,
    /// The move instance ran this period (section 5).
    pub moving: bool,
    /// The valve governor's scale of each axis's pressure-loop robust gain
    /// after this period (section 6; 1 without a governor).
    pub gain_scale: SVector<T, N>,
    /// Per axis: its dc1_hat was reversed before the law ran this period
    /// (section 7).
    pub reversed: [bool; N],
}

/// Where the reference is in a move-dwell cycle this period.
#[derive(Copy, Clone)]
struct Phase {
    /// It rests.
    rest: bool,
    /// It left rest this period.
    start: bool,
    /// It came to rest this period.
    entering_rest: bool,
}

/// Which way a resting reference starts: the sign of the first non-zero of
/// velocity, acceleration and jerk.
fn start_direction<T: RealField + Copy>(r: &Reference<T>) -> T {
    [r.xdot, r.xddot, r.xdddot]
        .into_iter()
        .find(|v| *v != T::zero())
        .map_or(T::zero(), |v| v.signum())
}

/// The extended controller: the DIARC law plus the module's extensions.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Extended<T: RealField + Copy, const N: usize> {
    cfg: ExtendedConfig<T, N>,
    /// Positions at rest and tracks continuous references.
    inner: Controller<T, N>,
    /// Runs moves from rest to rest when `move_state` is on.
    mover: Controller<T, N>,
    /// Integral shift z, m.
    z: SVector<T, N>,
    /// Breakaway preload shift, m.
    preload: SVector<T, N>,
    was_rest: bool,
    /// A move from rest is running on `mover`.
    in_move: bool,
    /// `mover` ran the last period.
    mover_ran: bool,
    /// Direction of the current move (+1 / -1).
    direction: T,
    /// Net force averaged while the reference rests, N.
    resting_force: SVector<T, N>,
    /// An axis still carries its start preload (not yet broken away).
    breaking: [bool; N],
    /// Periods an axis has been stuck at rest.
    stuck: [u32; N],
    /// A rest preload may be applied (re-armed when the axis moves).
    armed: [bool; N],
    /// The governor's average of the at-limit indicator per axis.
    activity: SVector<T, N>,
    /// The governor's average of the reversal indicator per axis (the
    /// command at the limit opposite to the last one it was at).
    reversals: SVector<T, N>,
    /// The last limit each axis's command was at (-1 low, +1 high, 0 none
    /// yet).
    last_limit: [i8; N],
    /// The governor's scale of the pressure-loop robust gain per axis.
    gain_scale: SVector<T, N>,
    /// The governor's scale of K_sigma per axis.
    sync_scale: SVector<T, N>,
    /// Sign of the last non-zero reference velocity since the reference
    /// last rested (0: none).
    heading: T,
    /// An axis was reversed at the last turn and has not broken away yet
    /// (section 7).
    reversed_pending: [bool; N],
    /// Periods each axis has been stuck (section 8).
    slip_stuck: [u32; N],
}

impl<T: RealField + Copy, const N: usize> Extended<T, N> {
    /// Validate `cfg` and start from rest (no shift, the inner initial
    /// state in both instances).
    pub fn new(cfg: ExtendedConfig<T, N>) -> Result<Self, Error> {
        cfg.validate()?;
        let inner = Controller::with_options(cfg.inner, cfg.law)?;
        Ok(Self {
            cfg,
            inner,
            mover: inner,
            z: SVector::zeros(),
            preload: SVector::zeros(),
            was_rest: false,
            in_move: false,
            mover_ran: false,
            direction: T::zero(),
            resting_force: SVector::zeros(),
            breaking: [false; N],
            stuck: [0; N],
            armed: [true; N],
            activity: SVector::zeros(),
            reversals: SVector::zeros(),
            last_limit: [0; N],
            gain_scale: SVector::repeat(T::one()),
            sync_scale: SVector::repeat(T::one()),
            heading: T::zero(),
            reversed_pending: [false; N],
            slip_stuck: [0; N],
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

    /// The inner controller (the instance that positions at rest and
    /// tracks continuous references).
    pub fn inner(&self) -> &Controller<T, N> {
        &self.inner
    }

    /// The instance that runs moves from rest to rest (section 5; the inner
    /// configuration, its own state).
    pub fn mover(&self) -> &Controller<T, N> {
        &self.mover
    }

    /// The instance that ran the last period ([`Extended::inner`] before
    /// the first).
    pub fn active(&self) -> &Controller<T, N> {
        if self.mover_ran {
            &self.mover
        } else {
            &self.inner
        }
    }

    /// The integral shift z, m.
    pub fn shift(&self) -> &SVector<T, N> {
        &self.z
    }

    /// The breakaway preload shift, m (0 outside a breakaway).
    pub fn preload(&self) -> &SVector<T, N> {
        &self.preload
    }

    /// The governor's scale of each axis's pressure-loop robust gain
    /// (section 6; 1 without a governor).
    pub fn gain_scale(&self) -> &SVector<T, N> {
        &self.gain_scale
    }

    /// The governor's scale of each axis's synchronization gain K_sigma
    /// (section 6; 1 without [`ValveGovernor::sync`]).
    pub fn sync_scale(&self) -> &SVector<T, N> {
        &self.sync_scale
    }

    /// The governor's average of the at-limit indicator per axis (section
    /// 6; 0 without a governor).
    pub fn activity(&self) -> &SVector<T, N> {
        &self.activity
    }

    /// Section 6: average the at-limit and reversal indicators of the
    /// applied command and move the gain scale; a changed scale is given to
    /// both instances.
    fn govern(&mut self, g: &ValveGovernor<T>, u: &SVector<T, N>) {
        let valve = &self.cfg.inner.model.valve;
        let ts = self.cfg.inner.ts;
        let a = clamp(ts / g.window, T::zero(), T::one());
        for i in 0..N {
            let side: i8 = if u[i] <= valve.command_min {
                -1
            } else if u[i] >= valve.command_max {
                1
            } else {
                0
            };
            let at = if side != 0 { T::one() } else { T::zero() };
            // A reversal: the command reaches the limit opposite to the
            // last one it was at.
            let rev = if side != 0 && side == -self.last_limit[i] {
                T::one()
            } else {
                T::zero()
            };
            if side != 0 {
                self.last_limit[i] = side;
            }
            let avg = self.activity[i];
            self.activity[i] = avg + (at - avg) * a;
            let ravg = self.reversals[i];
            self.reversals[i] = ravg + (rev - ravg) * a;
            let chatter = self.reversals[i] >= g.min_reversal_rate * ts;
            let released = self.activity[i] < g.release;
            let old = self.gain_scale[i];
            let engaged = self.activity[i] > g.engage && chatter;
            let next = g.step_scale(old, engaged, released, g.min_scale, ts);
            if let Some(sg) = &g.sync {
                let old = self.sync_scale[i];
                let engaged = self.activity[i] > sg.engage;
                let next = g.step_scale(old, engaged, released, sg.min_scale, ts);
                if next != old {
                    self.sync_scale[i] = next;
                    self.inner.scale_sync_gain(i, next);
                    self.mover.scale_sync_gain(i, next);
                }
            }
            if next != old {
                self.gain_scale[i] = next;
                self.inner.scale_pressure_robust_gain(i, next);
                self.mover.scale_pressure_robust_gain(i, next);
                if g.fast_rate {
                    self.inner.scale_fast_rate(i, next);
                    self.mover.scale_fast_rate(i, next);
                }
            }
        }
    }

    /// Clear a latched measurement fault of both instances
    /// ([`Controller::rearm`]).
    pub fn rearm(&mut self) {
        self.inner.rearm();
        self.mover.rearm();
    }

    /// The position stiffness of the law, N/m: `K_r Lambda`, what one metre
    /// of shift adds to the demanded force.
    fn stiffness(&self, i: usize) -> T {
        self.inner.diarc().k_r[i] * self.cfg.inner.lambda[i]
    }

    /// The shift that takes axis `i` from its resting net force to
    /// `force` in direction `d` (bounded by `shift_max`).
    fn preload_shift(&self, i: usize, d: T, force: T) -> T {
        let delta = d * force - self.resting_force[i];
        let dz = -delta / self.stiffness(i);
        if dz.is_finite() {
            clamp(dz, -self.cfg.shift_max[i], self.cfg.shift_max[i])
        } else {
            T::zero()
        }
    }

    /// Breakaway bookkeeping before the law runs (section 4): the resting
    /// force, the start preload and its removal when the axis moves.
    fn breakaway_before(
        &mut self,
        b: &Breakaway<T>,
        m: &Measurement<T, N>,
        r: &Reference<T>,
        phase: Phase,
        net: &SVector<T, N>,
    ) {
        let ts = self.cfg.inner.ts;
        let Phase {
            rest,
            start,
            entering_rest,
        } = phase;
        if rest {
            if entering_rest {
                // A new rest: the average starts from the force the axis
                // stopped with, not from the previous dwell's.
                self.resting_force = *net;
            } else {
                let a = clamp(ts / b.force_time, T::zero(), T::one());
                self.resting_force += (net - self.resting_force) * a;
            }
            self.preload = SVector::zeros();
            self.breaking = [false; N];
        }
        if start {
            let d = start_direction(r);
            self.direction = d;
            for i in 0..N {
                self.preload[i] = self.preload_shift(i, d, b.start_preload);
                self.breaking[i] = true;
            }
        }
        if !rest {
            for i in 0..N {
                if self.breaking[i] && self.direction * m.xdot[i] > b.moving_speed {
                    self.breaking[i] = false;
                    self.preload[i] = T::zero();
                }
            }
        }
    }

    /// The rest preload after the law ran (section 4): an axis stuck outside
    /// the in-position band is preloaded towards its target, once per stick.
    fn breakaway_at_rest(&mut self, b: &Breakaway<T>, m: &Measurement<T, N>, e: &SVector<T, N>) {
        for i in 0..N {
            if m.xdot[i].abs() < b.stuck_speed {
                self.stuck[i] = self.stuck[i].saturating_add(1);
            } else {
                self.stuck[i] = 0;
                self.armed[i] = true;
            }
            if self.armed[i] && self.stuck[i] >= b.stuck_periods && e[i].abs() > self.cfg.hold_band
            {
                let d = -e[i].signum();
                let delta = d * b.rest_preload - self.resting_force[i];
                // Only ever towards breakaway: an axis already pushed harder
                // towards its target is left to the integral.
                if d * delta > T::zero() {
                    let next = self.z[i] - delta / self.stiffness(i);
                    if next.is_finite() {
                        self.z[i] = clamp(next, -self.cfg.shift_max[i], self.cfg.shift_max[i]);
                    }
                }
                self.armed[i] = false;
            }
        }
    }

    /// One sample period.
    pub fn update(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> ExtendedOutput<T, N> {
        let rest = r.is_rest();
        let start = self.was_rest && !rest;
        let entering_rest = rest && !self.was_rest;
        self.was_rest = rest;
        let e = m.x.add_scalar(-r.x);
        if start {
            if self.cfg.release_on_start {
                self.z = SVector::zeros();
            }
            self.in_move = self.cfg.move_state;
        }
        if rest {
            self.in_move = false;
        }
        // Net pneumatic force on each piston (pressures measured) plus the
        // estimated constant force theta1_3: what static friction holds.
        let area = self.cfg.inner.model.cylinder.area;
        let theta1 = self.inner.state().theta1();
        let net = SVector::<T, N>::from_fn(|i, _| area * (m.pa[i] - m.pb[i]) + theta1[i].z);
        let breakaway = self
            .cfg
            .breakaway
            .filter(|_| net.iter().all(|f| f.is_finite()));
        if let Some(b) = &breakaway {
            let phase = Phase {
                rest,
                start,
                entering_rest,
            };
            self.breakaway_before(b, m, r, phase, &net);
        }

        // A fault latched in one instance holds both (until `rearm`).
        let latched_mover = self.mover.state().awaiting_rearm();
        let use_mover = (self.in_move || latched_mover) && !self.inner.state().awaiting_rearm();
        let reversed = self.reverse_at_turn(m, r, use_mover);
        self.release_at_slip(m, use_mover);
        let mut fed = *m;
        let out = if use_mover {
            for i in 0..N {
                fed.x[i] = m.x[i] + self.preload[i];
            }
            self.mover.update(&fed, r)
        } else {
            for i in 0..N {
                fed.x[i] = m.x[i] + self.z[i] + self.preload[i];
            }
            self.inner.update(&fed, r)
        };
        let normal = out.diagnostics.fault.is_none();
        self.mover_ran = use_mover;
        if let (Some(g), true) = (self.cfg.governor, normal) {
            self.govern(&g, &out.u);
        }

        if let (Some(b), true, true) = (&breakaway, rest, normal) {
            self.breakaway_at_rest(b, m, &e);
        } else {
            self.stuck = [0; N];
            self.armed = [true; N];
        }

        let cfg = &self.cfg;
        let mut rate = SVector::<T, N>::zeros();
        if normal && !use_mover {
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
            shift: fed.x - m.x,
            shift_rate: rate,
            rest,
            moving: use_mover,
            gain_scale: self.gain_scale,
            reversed,
        }
    }

    /// Section 7, before the law runs: at a reversal of the reference
    /// velocity, reverse dc1_hat of the instance about to run on every axis
    /// the layer's conditions allow; release part of it on a reversed axis
    /// when it breaks away in the new direction. Not in a latched fault
    /// (the law does not run then).
    fn reverse_at_turn(
        &mut self,
        m: &Measurement<T, N>,
        r: &Reference<T>,
        use_mover: bool,
    ) -> [bool; N] {
        let mut reversed = [false; N];
        let Some(v) = self.cfg.reversal else {
            return reversed;
        };
        if r.is_rest() {
            self.heading = T::zero();
            self.reversed_pending = [false; N];
            return reversed;
        }
        // A resting velocity is no turn; a non-finite one (bad input) leaves
        // the layer's state as it was.
        if r.xdot == T::zero() || !r.xdot.is_finite() {
            return reversed;
        }
        let sign = r.xdot.signum();
        let turn = self.heading != T::zero() && sign != self.heading;
        self.heading = sign;
        let law = if use_mover {
            &mut self.mover
        } else {
            &mut self.inner
        };
        if law.state().awaiting_rearm() {
            return reversed;
        }
        for i in 0..N {
            // Broken away in the direction of the reference (a NaN speed
            // is not).
            if self.reversed_pending[i] && sign * m.xdot[i] > v.release_speed {
                self.reversed_pending[i] = false;
                law.scale_dc1(i, v.release_gain);
            }
        }
        if !turn {
            return reversed;
        }
        for (i, done) in reversed.iter_mut().enumerate() {
            let governed = v.skip_while_governed && self.gain_scale[i] < T::one();
            // a NaN speed is not slow: not reversed
            let slow = m.xdot[i].abs() <= v.max_speed;
            *done = slow && !governed;
            if *done {
                law.scale_dc1(i, -v.gain);
            }
            self.reversed_pending[i] = *done;
        }
        reversed
    }

    /// Section 8, before the law runs: count the periods each axis is
    /// stuck; at the breakaway of an axis stuck long enough, release the
    /// part of dc1_hat that pushes the way it slides. Not in a latched
    /// fault (the law does not run then).
    fn release_at_slip(&mut self, m: &Measurement<T, N>, use_mover: bool) {
        let Some(v) = self.cfg.slip_release else {
            return;
        };
        let law = if use_mover {
            &mut self.mover
        } else {
            &mut self.inner
        };
        if law.state().awaiting_rearm() {
            return;
        }
        for i in 0..N {
            let speed = m.xdot[i].abs();
            if speed < v.stuck_speed {
                self.slip_stuck[i] = self.slip_stuck[i].saturating_add(1);
            } else if speed >= v.release_speed {
                // dc1_hat enters the force as -dc1_hat: it pushes the way
                // the axis slides when dc1_hat xdot < 0.
                if self.slip_stuck[i] >= v.stuck_periods
                    && law.state().dc1()[i] * m.xdot[i] < T::zero()
                {
                    law.scale_dc1(i, v.release_gain);
                }
                self.slip_stuck[i] = 0;
            }
            // between the two speeds (or a NaN speed): breaking away, the
            // count is kept
        }
    }
}

impl<T: RealField + Copy, const N: usize> SyncController<T, N> for Extended<T, N> {
    fn step(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N> {
        self.update(m, r).u
    }

    fn reset(&mut self) {
        if let Ok(fresh) = Self::new(self.cfg) {
            *self = fresh;
        } else {
            // The configuration was validated at construction; keep the
            // documented behaviour anyway: both instances from rest.
            self.inner.reset();
            self.mover.reset();
            self.z = SVector::zeros();
            self.preload = SVector::zeros();
            self.was_rest = false;
            self.in_move = false;
            self.mover_ran = false;
            self.heading = T::zero();
            self.reversed_pending = [false; N];
            self.slip_stuck = [0; N];
        }
    }
}
