//! # diarc: adaptive robust synchronization control of pneumatic axes
//!
//! The controller of Meng, Tao et al., "Motion synchronization of
//! dual-cylinder pneumatic servo systems with integration of adaptive robust
//! control and cross-coupling approach", as the project's SPEC (sections
//! 3-7, errata E1, E2, E7) restates it: direct-integration adaptive robust
//! control (DIARC) by backstepping, with the cross-coupling of the
//! synchronization error, for N axes that all track the same reference.
//! Every piece of physics (flow law, polytropic temperature, volumes,
//! F_p, the Step-3 path coefficients, the valve map) comes from
//! [`pneu_model`], the estimators and the regressor filter from [`rlse`].
//!
//! `#![no_std]`, no allocator, fixed-size [`nalgebra`] types, generic over
//! the scalar (`T: RealField + Copy`; f32 and f64) and the number of axes N.
//!
//! ## Structure (modules follow the paper's sections)
//!
//! | module | paper | content |
//! |---|---|---|
//! | [`config`] | Sec. 5 (gains) | [`DiarcConfig`]: every gain, the nominal [`pneu_model::PlantModel`], the estimator and filter configs, Ts; `paper()` defaults, `validate()` |
//! | [`error`] | | [`Error`]: typed, `Copy`, names the field |
//! | [`coupling`] | Eqs. 12-15 | [`Coupling`]: `T` (ring form), `T^T`, `T^T T` |
//! | [`law`] | Eqs. 16-40, Step 1-3 | errors, p_Ld, pdot_Ldc, q_Ld, the valve command: pure functions |
//! | [`compensation`] | Eqs. 24, 40 | dc1/dc2 projection and its discretization |
//! | [`estimation`] | Eqs. 44-54 | per-axis H_f filters and the two RLS estimators |
//! | [`controller`] | | [`Diarc`] (config + precomputed), [`DiarcState`], [`Controller`] (both), [`SyncController`] |
//! | [`pid`] | Sec. 6 baseline | [`Pid`]: PID + feed-forward + cross-coupled PI |
//! | [`trajectory`] | Sec. 6 | [`Reference`], [`Trajectory`], sines, smooth steps, combinators |
//!
//! Configuration is separate from state (the style of quartiq/idsp):
//! [`Diarc::update`]`(&self, &mut DiarcState, &Measurement, &Reference) -> Output`
//! with [`Output`] = the valve commands (V, in [0, 10]) and [`Diagnostics`]
//! (every intermediate of the law, the contribution of each term of p_Ld and
//! q_Ld, the estimates, a `fault` field).
//!
//! ## One period, in order
//!
//! With the measurement `m_k` (x, xd, pa, pb, p_s) and the reference `r_k`
//! (x_d and three derivatives) at t_k:
//!
//! 1. Non-finite measurement or reference: command the valve centre, set
//!    `fault`, leave Z, dc1, dc2 and the estimates unchanged (estimator
//!    rates set to 0), remember the centre as the applied command. Done.
//! 2. Chamber conditions (polytropic T_a, T_b, volumes), F_p and the path
//!    coefficients of every axis at `m_k`.
//! 3. On the first finite measurement: every H_f channel starts at rest
//!    for its input (see [`estimation`]).
//! 4. Step 1: e, sigma, E, Ed, r and p_Ld with Z_k, dc1_k, theta1_k (the
//!    values reached at the end of the previous period); the projected
//!    rate dc1dot_k = Proj(gamma_c1 r_k); pdot_Ldc with xdd_hat from the
//!    measured pL, the estimator's last rate thetadot1 (computed in the
//!    previous period; 0 at start) and dc1dot_k.
//! 5. Step 2: e_p, q_Ld with theta2_k, dc2_k; dc2dot_k = Proj(gamma_c2 e_p).
//! 6. Step 3: area demand, inverse valve map, clamp: the command u_k.
//! 7. Forward Euler: `Z_{k+1} = Z_k + Ts sigma_k`,
//!    `dc_{k+1} = clamp(dc_k + Ts dcdot_k, +-dcM)`.
//! 8. Estimators: the filters take x_k, pL_k, S_f(xd_k), 1 and
//!    `q_L(u_{k-1}, m_k) + F_p(m_k)` - q_L from the command applied in the
//!    *previous* period (it is what drove the pressures to their values at
//!    t_k) and the current pressures, with the nominal open-path model
//!    [`pneu_model::ValveMap::open_port_areas`] that Step 3 inverts; then
//!    each RLS (forward Euler inside [`rlse::Rls`]) gives theta_{k+1} and
//!    the rate used in step 4 of the next period.
//! 9. Remember u_k as the applied command.
//!
//! So the first period uses exactly the initial values (theta1 =
//! [100, 80, 0], theta2 = 0, dc = 0, Z = 0, rates 0): the first-tick values of
//! the SPEC's vectors are reproduced.
//!
//! ## Choices (where SPEC is silent)
//!
//! * **Discretization**: forward Euler for Z, dc1, dc2 (the estimators
//!   likewise, inside `rlse`); the filter H_f is exact zero-order hold.
//! * **Projection of dc1/dc2** is per axis (the gains are diagonal) with
//!   `|dc| >= dcM and dc * s > 0 -> rate 0`; after the Euler step a clamp
//!   keeps `|dc| <= dcM` always.
//! * **beta = 0 is not quite uncoupled**: p_Lda1 (Eq. 19) keeps
//!   `-K_sigma T^T sigma` whatever beta is. The "no cross-coupling"
//!   baseline is [`DiarcConfig::uncoupled`] (beta = 0 and K_sigma = 0);
//!   then each axis is exactly the N = 1 controller.
//! * **Step 3 corner cases**: a zero or non-finite denominator gives the
//!   full opening in the requested direction (SPEC 4.4); a *negative* one
//!   (only with a chamber above supply pressure, where opening the paths
//!   would move pL the wrong way) centres that valve; a non-finite q_Ld
//!   (overflow with absurd but finite data) centres it and sets
//!   [`Fault::NonFiniteDemand`].
//! * **Bad data**: estimators never see non-finite data (rlse rejects it
//!   too); states are only overwritten with finite values.
//! * **Ts**: [`DiarcConfig::ts`] overrides the `ts` inside the estimator
//!   configs; every discretization (filter, estimators, Z, dc) uses it.
//!
//! ## Example
//!
//! ```
//! use diarc::trajectory::Sine;
//! use diarc::{Controller, DiarcConfig, SyncController, Trajectory};
//! use pneu_model::Rig;
//!
//! let mut rig = Rig::<f64, 2>::ideal();
//! let mut ctrl = Controller::new(DiarcConfig::paper())?;
//! let traj = Sine::new(0.05, 0.5);
//! let ts = rig.config().ts;
//! for k in 0..2000 {
//!     let m = rig.measure();
//!     let u = ctrl.step(&m, &traj.at(k as f64 * ts));
//!     assert!(u.iter().all(|v| (0.0..=10.0).contains(v)));
//!     rig.step(&u);
//! }
//! let e = rig.truth().x[0] - traj.at(2000.0 * ts).x;
//! assert!(e.abs() < 1e-3);
//! # Ok::<(), diarc::Error>(())
//! ```
#![no_std]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod compensation;
pub mod config;
pub mod controller;
pub mod coupling;
pub mod error;
pub mod estimation;
pub mod law;
pub mod pid;
pub mod trajectory;

pub use config::DiarcConfig;
pub use controller::{Controller, Diagnostics, Diarc, DiarcState, Fault, Output, SyncController};
pub use coupling::Coupling;
pub use error::Error;
pub use law::{
    LoadFlowDemand, LoadFlowTerms, LoadPressureDemand, LoadPressureRate, LoadPressureTerms,
    SyncErrors, ValveDemand, ValveDirection,
};
pub use pid::{Pid, PidConfig, PidTerms};
pub use trajectory::{Reference, Trajectory};
