//! Anti-windup of the integral Z and the fast compensation states dc1, dc2
//! (conditional integration).
//!
//! An axis is **stalled** in a period when its measured speed is at most
//! [`AntiWindup::stall_velocity`] and either
//!
//! * its applied valve command has been at the same limit (0 or 10 V) for at
//!   least [`AntiWindup::stall_periods`] consecutive periods (the previous
//!   ones): it is pushing as hard as it can and does not move; the demanded
//!   direction `s_i` is the limit's (+1 at the upper limit, which pushes
//!   towards +x, -1 at the lower); or
//! * it has not moved for at least `stall_periods` consecutive periods
//!   (this one included) while the law demands motion and pushes hard: its
//!   coupled error is large, `|E_i| >= `[`AntiWindup::stall_error`], and the
//!   net pneumatic force beyond the estimated load,
//!   `F_i = A pL_i + theta1_3,i` (theta1_3 = -F_L + f_n), acts in the
//!   demanded direction `s_i = -sign(E_i)` with
//!   `|F_i| >= `[`AntiWindup::stall_force`]. This is a blocked piston whose
//!   chamber pressure still reaches its demand (so the command chatters
//!   instead of saturating). Below `stall_force` an axis at rest may just be
//!   held by static friction, and the integral must go on building force
//!   to break it free, so nothing is frozen there.
//!
//! For a stalled axis every update that would increase the demand further
//! in direction `s_i` (grow |E_i|) is frozen:
//!
//! * **Z**: the increment `dZ_j = Ts sigma_j` changes `E_i` by
//!   `beta_i T_ji dZ_j`; it is skipped (`Z_j` kept) if
//!   `s_i beta_i T_ji dZ_j < 0` for some stalled axis i. Increments in the
//!   other direction still integrate, so Z can unwind.
//! * **dc1** (`p_Lda2 = -dc1/A`) and **dc2** (`q_Ld` contains `-dc2`): a
//!   rate with `s_i * rate < 0` is set to 0 (it also enters pdot_Ldc as 0).
//!   Both stay inside their projection bounds `|dc| <= dcM` in any case
//!   (clamp after every step).
//!
//! In addition `|Z_j| <= z_max_j` always holds (clamp after every step).
//!
//! The decision is made before the law of the period runs, from the
//! previous commands, the current velocity and this period's E, so the law
//! (pdot_Ldc uses dcdot1) and the state updates use the same decision.
//!
//! Normal tracking is not affected: a moving axis is never stalled, with
//! bang-bang commands (the paper's gains) the command changes limit every
//! few periods, and an axis at rest in a dwell has a small E. On the
//! paper-like and harsh rigs the five paper scenarios run bit for bit as
//! without anti-windup (test `safeguards_leave_normal_periods_unchanged`).
//!
//! The estimators are not frozen: their estimates stay in their boxes and
//! their rates are limited (|thetadot1| <= ||thetadot1_M|| ~ 17 per s), so
//! an obstacle pulls theta1_3 by at most that much per second.

use crate::error::{check, Error};
use nalgebra::{RealField, SVector};
use pneu_model::convert as c;

/// Anti-windup configuration (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AntiWindup<T: RealField + Copy, const N: usize> {
    /// Whether the conditional integration and the Z clamp are active.
    pub enabled: bool,
    /// Consecutive periods at one command limit, or without motion, before
    /// an axis counts as stalled (default 100, i.e. 100 ms at 1 kHz; `>= 1`).
    pub stall_periods: u32,
    /// Largest |measured velocity| of a "not moving" axis, m/s (default
    /// 5 mm/s, five times the velocity sensor's noise; `>= 0`).
    pub stall_velocity: T,
    /// Smallest |E_i| at which an axis that has not moved for
    /// `stall_periods` counts as stalled, m (default 1 mm; `> 0`).
    pub stall_error: T,
    /// Smallest net force `|A pL + theta1_3|` in the demanded direction at
    /// which an axis that has not moved for `stall_periods` counts as
    /// stalled, N (default 150 N: well above the breakaway friction of the
    /// DGC-25, 90 / 110 N on the paper-like rig, so an axis held by static
    /// friction keeps its integral action; `>= 0`).
    pub stall_force: T,
    /// Bound of |Z_j|, m s (default 0.02 m s: with beta = 0.3 an offset of
    /// at most 12 mm in E; `> 0`).
    pub z_max: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> AntiWindup<T, N> {
    /// The defaults (enabled, 100 periods, 5 mm/s, 1 mm, 150 N,
    /// |Z| <= 0.02 m s).
    pub fn paper() -> Self {
        Self {
            enabled: true,
            stall_periods: 100,
            stall_velocity: c(5e-3),
            stall_error: c(1e-3),
            stall_force: c(150.0),
            z_max: SVector::repeat(c(0.02)),
        }
    }

    /// Anti-windup off: Z, dc1, dc2 integrate as in the paper (dc1, dc2
    /// still inside their projection bounds), Z unbounded.
    pub fn disabled() -> Self {
        Self {
            enabled: false,
            ..Self::paper()
        }
    }

    /// Check the fields.
    pub fn validate(&self) -> Result<(), Error> {
        if self.stall_periods == 0 {
            return Err(Error::NonPositive("stall_periods"));
        }
        check::non_negative(self.stall_velocity, "stall_velocity")?;
        check::positive(self.stall_error, "stall_error")?;
        check::non_negative(self.stall_force, "stall_force")?;
        check::all_positive(&self.z_max, "z_max")
    }
}

impl<T: RealField + Copy, const N: usize> Default for AntiWindup<T, N> {
    fn default() -> Self {
        Self::paper()
    }
}

/// What the anti-windup did in one period.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct WindupReport<const N: usize> {
    /// Per axis: stalled (saturated and not moving), with the saturation
    /// direction (+1 upper limit, -1 lower limit, 0 not stalled).
    pub stalled: [i8; N],
    /// Per component of Z: its update was skipped.
    pub z_held: [bool; N],
    /// Per axis: dc1's rate was set to 0.
    pub dc1_held: [bool; N],
    /// Per axis: dc2's rate was set to 0.
    pub dc2_held: [bool; N],
}

impl<const N: usize> WindupReport<N> {
    /// Nothing held.
    pub fn none() -> Self {
        Self {
            stalled: [0; N],
            z_held: [false; N],
            dc1_held: [false; N],
            dc2_held: [false; N],
        }
    }

    /// Whether anything was held.
    pub fn any(&self) -> bool {
        self.stalled.iter().any(|s| *s != 0)
    }
}

/// The stall monitor's counters, per axis (part of the controller state).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct StallMonitor<const N: usize> {
    /// +1 upper limit, -1 lower limit, 0 neither, of the last command.
    pub saturation_direction: [i8; N],
    /// Consecutive periods the command has been at that limit.
    pub saturated_periods: [u32; N],
    /// Consecutive periods (up to the current one) without motion.
    pub still_periods: [u32; N],
}

impl<const N: usize> StallMonitor<N> {
    /// Nothing seen yet.
    pub fn new() -> Self {
        Self {
            saturation_direction: [0; N],
            saturated_periods: [0; N],
            still_periods: [0; N],
        }
    }

    /// Count the measured velocity `xdot` of this period.
    pub fn observe<T: RealField + Copy>(&mut self, xdot: &SVector<T, N>, still: T) {
        for i in 0..N {
            self.still_periods[i] = if xdot[i].abs() <= still {
                self.still_periods[i].saturating_add(1)
            } else {
                0
            };
        }
    }

    /// Count the applied command `u` against the valve's limits.
    pub fn record<T: RealField + Copy>(&mut self, u: &SVector<T, N>, min: T, max: T) {
        for i in 0..N {
            let d: i8 = if u[i] >= max {
                1
            } else if u[i] <= min {
                -1
            } else {
                0
            };
            self.saturated_periods[i] = if d == 0 {
                0
            } else if d == self.saturation_direction[i] {
                self.saturated_periods[i].saturating_add(1)
            } else {
                1
            };
            self.saturation_direction[i] = d;
        }
    }

    /// The stall direction of every axis (see the module docs): +1 / -1
    /// the demanded direction of a stalled axis, 0 not stalled. `e_c` is
    /// E, `force` the net force `A pL + theta1_3` per axis, N.
    pub fn stalled<T: RealField + Copy>(
        &self,
        cfg: &AntiWindup<T, N>,
        xdot: &SVector<T, N>,
        e_c: &SVector<T, N>,
        force: &SVector<T, N>,
    ) -> [i8; N] {
        let mut out = [0i8; N];
        if !cfg.enabled {
            return out;
        }
        for (i, o) in out.iter_mut().enumerate() {
            if !(xdot[i].abs() <= cfg.stall_velocity) {
                continue;
            }
            if self.saturation_direction[i] != 0 && self.saturated_periods[i] >= cfg.stall_periods {
                *o = self.saturation_direction[i];
            } else if self.still_periods[i] >= cfg.stall_periods && e_c[i].abs() >= cfg.stall_error
            {
                let s: i8 = if e_c[i] > T::zero() { -1 } else { 1 };
                let f = force[i];
                let pushing = (s > 0 && f >= cfg.stall_force) || (s < 0 && -f >= cfg.stall_force);
                if pushing {
                    *o = s;
                }
            }
        }
        out
    }
}

impl<const N: usize> Default for StallMonitor<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// `s * v < 0` for an integer direction `s`.
pub(crate) fn against<T: RealField + Copy>(s: i8, v: T) -> bool {
    (s > 0 && v < T::zero()) || (s < 0 && v > T::zero())
}
