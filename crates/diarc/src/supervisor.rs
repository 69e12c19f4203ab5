//! The synchronization supervisor: the common reference waits for an axis
//! that falls behind (a blocked piston, a stuck slide) instead of letting the
//! others run away from it.
//!
//! The supervisor keeps a **supervised time** tau and feeds the law
//! `x_d(tau)` instead of `x_d(t)`:
//!
//! * **Running**: `tau = t - offset` (offset 0 until the first hold, so an
//!   untriggered supervisor passes the trajectory through bit for bit).
//! * **Held**: entered in the *first* period in which `max_i |sigma_i|`
//!   exceeds [`SupervisorConfig::hold_above`] (default 2 mm) while the
//!   trajectory moves, or whose synchronization error is unknown (a fault
//!   period). tau stops at its value in that period, and the reference is at
//!   rest there: `x_d(tau)` with velocity, acceleration and jerk 0. While
//!   the trajectory itself rests (a dwell: velocity and acceleration exactly
//!   0) a hold would change nothing but the schedule, so a large |sigma|
//!   does not hold it there (an axis that has not arrived is caught as soon
//!   as the next move starts), and a hold from a fault period ends as soon
//!   as sigma is known again.
//! * **Releasing**: entered when `max_i |sigma_i|` falls below
//!   [`SupervisorConfig::release_below`] (default 0.5 mm; hysteresis). The
//!   time rate `rho = dtau/dt` rises from 0 to 1 as
//!   `rho = (1 - cos(pi e / T_r)) / 2` over `T_r` =
//!   [`SupervisorConfig::release_ramp`] (default 0.2 s, the paper's smooth
//!   step's own ramp time), so the reference continues from the held point
//!   with continuous position, velocity and acceleration:
//!
//!   ```text
//!   x_r = x_d(tau),  v_r = rho v_d,  a_r = rho' v_d + rho^2 a_d,
//!   j_r = rho'' v_d + 3 rho rho' a_d + rho^3 j_d
//!   ```
//!
//!   After the ramp the supervisor is Running again with the offset it
//!   accumulated (tau = t - offset). A hold condition during the ramp holds
//!   again at once. `T_r = 0` resumes at full rate (a velocity step).
//!
//! **Reaction time.** With [`crate::Controller::update_tracking`] the
//! synchronization error is computed from the same period's measurement, so
//! the command of the first period in which |sigma| exceeds the bound
//! already uses the held reference (no period of delay; the valve and the
//! chambers then take their physical time to brake). With
//! [`SyncSupervisor::reference`] fed the previous period's sigma (from the
//! diagnostics) it is one period later.
//!
//! Times are absolute: the supervisor never accumulates `dt`, so it does not
//! drift over long runs (in f32 the caller's `t` itself limits the
//! resolution: about 0.24 ms at t = 1 h). Time may jump or run backwards
//! (the ramp then simply waits). A non-finite `t` changes nothing and gives
//! a non-finite reference (the controller's `NonFiniteReference` fault);
//! should a transition ever produce a non-finite offset (times near the
//! largest float), the supervisor falls back to Running with offset 0.

use crate::error::{check, Error};
use crate::trajectory::{Reference, Trajectory};
use nalgebra::{RealField, SVector};
use pneu_model::convert as c;

/// Configuration of the [`SyncSupervisor`].
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SupervisorConfig<T> {
    /// Whether the supervisor holds at all (false: tau = t always).
    pub enabled: bool,
    /// Hold when `max_i |sigma_i|` exceeds this, m (default 2 mm; `> 0`).
    pub hold_above: T,
    /// Release when `max_i |sigma_i|` falls below this, m (default 0.5 mm;
    /// `0 < release_below <= hold_above`).
    pub release_below: T,
    /// Duration of the smooth time-rate ramp on release, s (default 0.2 s;
    /// `>= 0`).
    pub release_ramp: T,
}

impl<T: RealField + Copy> SupervisorConfig<T> {
    /// The defaults: hold above 2 mm, release below 0.5 mm, 0.2 s ramp.
    pub fn paper() -> Self {
        Self {
            enabled: true,
            hold_above: c(2e-3),
            release_below: c(0.5e-3),
            release_ramp: c(0.2),
        }
    }

    /// A supervisor that never holds.
    pub fn disabled() -> Self {
        Self {
            enabled: false,
            ..Self::paper()
        }
    }

    /// Check the fields.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive(self.hold_above, "hold_above")?;
        check::positive(self.release_below, "release_below")?;
        if self.release_below > self.hold_above {
            return Err(Error::OutOfRange("release_below"));
        }
        check::non_negative(self.release_ramp, "release_ramp")
    }
}

impl<T: RealField + Copy> Default for SupervisorConfig<T> {
    fn default() -> Self {
        Self::paper()
    }
}

/// What the supervisor is doing.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum SupervisorMode {
    /// The reference follows the trajectory (tau = t - offset).
    Running,
    /// The reference rests at the held point.
    Held,
    /// The time rate ramps up after a hold.
    Releasing,
}

/// The supervisor's state after a period.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SupervisorStatus<T> {
    /// The mode.
    pub mode: SupervisorMode,
    /// The supervised time tau fed to the trajectory, s.
    pub time: T,
    /// The time rate dtau/dt (0 held, 1 running).
    pub rate: T,
    /// How many holds since the start (or reset).
    pub holds: u32,
}

#[derive(Copy, Clone, Debug, PartialEq)]
enum Phase<T> {
    Running { offset: T },
    Held { tau: T },
    Releasing { t0: T, tau0: T },
}

/// The supervisor: configuration and state (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SyncSupervisor<T> {
    cfg: SupervisorConfig<T>,
    phase: Phase<T>,
    holds: u32,
    last: SupervisorStatus<T>,
}

/// The time map of one period: tau and the derivatives of the time rate.
struct TimeMap<T> {
    tau: T,
    rho: T,
    rho_dot: T,
    rho_ddot: T,
}

impl<T: RealField + Copy> SyncSupervisor<T> {
    /// A supervisor in the Running state with offset 0.
    pub fn new(cfg: SupervisorConfig<T>) -> Result<Self, Error> {
        cfg.validate()?;
        Ok(Self::from_valid(cfg))
    }

    pub(crate) fn from_valid(cfg: SupervisorConfig<T>) -> Self {
        Self {
            cfg,
            phase: Phase::Running { offset: T::zero() },
            holds: 0,
            last: SupervisorStatus {
                mode: SupervisorMode::Running,
                time: T::zero(),
                rate: T::one(),
                holds: 0,
            },
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SupervisorConfig<T> {
        &self.cfg
    }

    /// Back to Running with offset 0.
    pub fn reset(&mut self) {
        *self = Self::from_valid(self.cfg);
    }

    /// The status after the last call.
    pub fn status(&self) -> SupervisorStatus<T> {
        self.last
    }

    /// The current mode.
    pub fn mode(&self) -> SupervisorMode {
        match self.phase {
            Phase::Running { .. } => SupervisorMode::Running,
            Phase::Held { .. } => SupervisorMode::Held,
            Phase::Releasing { .. } => SupervisorMode::Releasing,
        }
    }

    /// The supervised time at `t` if the state does not change (the time at
    /// which to evaluate the trajectory for the synchronization error).
    pub fn time_at(&self, t: T) -> T {
        self.map(t).tau
    }

    /// The reference for time `t`, given this period's synchronization
    /// errors (see the module docs). A non-finite sigma counts as unknown:
    /// the reference holds.
    pub fn reference<Tr: Trajectory<T> + ?Sized, const N: usize>(
        &mut self,
        traj: &Tr,
        t: T,
        sigma: &SVector<T, N>,
    ) -> Reference<T> {
        let mut s = T::zero();
        let mut known = true;
        for v in sigma.iter() {
            if v.is_finite() {
                s = s.max(v.abs());
            } else {
                known = false;
            }
        }
        self.reference_for(traj, t, known.then_some(s))
    }

    /// The reference for time `t` when the synchronization error is unknown
    /// (a fault period): an enabled supervisor holds.
    pub fn hold_reference<Tr: Trajectory<T> + ?Sized>(&mut self, traj: &Tr, t: T) -> Reference<T> {
        self.reference_for(traj, t, None)
    }

    /// The reference for time `t` with the largest |sigma_i| (`None`:
    /// unknown).
    pub fn reference_for<Tr: Trajectory<T> + ?Sized>(
        &mut self,
        traj: &Tr,
        t: T,
        max_abs_sigma: Option<T>,
    ) -> Reference<T> {
        if !t.is_finite() {
            return Reference {
                x: t,
                xdot: t,
                xddot: t,
                xdddot: t,
            };
        }
        let before = self.map(t);
        let current = traj.at(before.tau);
        let moving = current.xdot != T::zero() || current.xddot != T::zero();
        let m = self.advance(t, max_abs_sigma, moving);
        let mode = self.mode();
        self.last = SupervisorStatus {
            mode,
            time: m.tau,
            rate: m.rho,
            holds: self.holds,
        };
        let base = if m.tau == before.tau {
            current
        } else {
            traj.at(m.tau)
        };
        match mode {
            SupervisorMode::Running => base,
            SupervisorMode::Held => Reference::hold(base.x),
            SupervisorMode::Releasing => {
                let (r, r1, r2) = (m.rho, m.rho_dot, m.rho_ddot);
                let three: T = c(3.0);
                Reference {
                    x: base.x,
                    xdot: r * base.xdot,
                    xddot: r1 * base.xdot + r * r * base.xddot,
                    xdddot: r2 * base.xdot + three * r * r1 * base.xddot + r * r * r * base.xdddot,
                }
            }
        }
    }

    fn wants_hold(&self, s: Option<T>) -> bool {
        self.cfg.enabled
            && match s {
                None => true,
                Some(v) => !(v <= self.cfg.hold_above),
            }
    }

    fn releases(&self, s: Option<T>) -> bool {
        !self.cfg.enabled || matches!(s, Some(v) if v < self.cfg.release_below)
    }

    /// The time map at `t` in the current phase (no transition).
    fn map(&self, t: T) -> TimeMap<T> {
        let (zero, one) = (T::zero(), T::one());
        match self.phase {
            Phase::Running { offset } => TimeMap {
                tau: t - offset,
                rho: one,
                rho_dot: zero,
                rho_ddot: zero,
            },
            Phase::Held { tau } => TimeMap {
                tau,
                rho: zero,
                rho_dot: zero,
                rho_ddot: zero,
            },
            Phase::Releasing { t0, tau0 } => {
                let tr = self.cfg.release_ramp;
                let e = (t - t0).max(zero);
                if !(e < tr) {
                    let half: T = c(0.5);
                    return TimeMap {
                        tau: t - (t0 - tau0 + tr * half),
                        rho: one,
                        rho_dot: zero,
                        rho_ddot: zero,
                    };
                }
                let w = T::pi() / tr;
                let (s, co) = (w * e).sin_cos();
                let half: T = c(0.5);
                TimeMap {
                    tau: tau0 + e * half - s / (w + w),
                    rho: (one - co) * half,
                    rho_dot: w * s * half,
                    rho_ddot: w * w * co * half,
                }
            }
        }
    }

    /// The transitions at `t`; `moving`: the trajectory at the current
    /// supervised time is not at rest.
    fn advance(&mut self, t: T, s: Option<T>, moving: bool) -> TimeMap<T> {
        let half: T = c(0.5);
        match self.phase {
            Phase::Running { .. } | Phase::Releasing { .. }
                if self.wants_hold(s) && (moving || s.is_none()) =>
            {
                let tau = self.map(t).tau;
                self.phase = Phase::Held { tau };
                self.holds = self.holds.saturating_add(1);
            }
            Phase::Held { tau } if self.releases(s) || (s.is_some() && !moving) => {
                self.phase = if self.cfg.release_ramp > T::zero() {
                    Phase::Releasing { t0: t, tau0: tau }
                } else {
                    Phase::Running { offset: t - tau }
                };
            }
            Phase::Releasing { t0, tau0 } if !(t - t0 < self.cfg.release_ramp) => {
                self.phase = Phase::Running {
                    offset: t0 - tau0 + self.cfg.release_ramp * half,
                };
            }
            _ => {}
        }
        let finite = match self.phase {
            Phase::Running { offset } => offset.is_finite(),
            Phase::Held { tau } => tau.is_finite(),
            Phase::Releasing { t0, tau0 } => t0.is_finite() && tau0.is_finite(),
        };
        if !finite {
            self.phase = Phase::Running { offset: T::zero() };
        }
        self.map(t)
    }
}

impl<T: RealField + Copy> Default for SyncSupervisor<T> {
    fn default() -> Self {
        Self::from_valid(SupervisorConfig::paper())
    }
}
