//! # diarc: adaptive robust synchronization control of pneumatic axes
//!
//! The controller of Meng, Tao et al., "Motion synchronization of
//! dual-cylinder pneumatic servo systems with integration of adaptive robust
//! control and cross-coupling approach", as docs/model.md (sections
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
//! | [`options`] | beyond the paper | [`LawOptions`] ([`CompensationVelocity`], the estimator's speed gate): passed next to a `DiarcConfig` by [`Diarc::with_options`]; [`LawOptions::paper`] is the paper's law |
//! | [`error`] | | [`Error`]: typed, `Copy`, names the field |
//! | [`coupling`] | Eqs. 12-15 | [`Coupling`]: `T` (ring form), `T^T`, `T^T T` |
//! | [`law`] | Eqs. 16-40, Step 1-3 | errors, p_Ld, pdot_Ldc, q_Ld, the valve command: pure functions (their result types in [`terms`]) |
//! | [`compensation`] | Eqs. 24, 40 | dc1/dc2 projection and its discretization |
//! | [`estimation`] | Eqs. 44-54 | per-axis H_f filters and the two RLS estimators |
//! | [`controller`] | | [`Diarc`] (config + precomputed), [`DiarcState`], [`Controller`] (both), [`SyncController`], [`Fault`] |
//! | [`fault`] | | measurement validation ([`MeasurementLimits`]), [`FaultPolicy`] (safe command, [`Resume`]), [`MeasurementFault`] |
//! | [`antiwindup`] | | [`AntiWindup`]: conditional integration of Z, dc1, dc2 for stalled axes, the Z bound |
//! | [`supervisor`] | | [`SyncSupervisor`]: the reference waits for an axis that falls behind |
//! | [`pid`] | Sec. 6 baseline | [`Pid`]: PID + feed-forward + cross-coupled PI |
//! | [`tuned`] | | gains tuned for the simulated rigs ([`DiarcConfig::tuned`], `tuned_harsh`) |
//! | [`extended`] | beyond the paper | [`extended::Extended`]: desired compensation ([`CompensationVelocity::Desired`]), speed-gated estimation ([`LawOptions::estimation_min_speed`]; the [`LawOptions`] of [`options`] are passed next to the `DiarcConfig` by [`Diarc::with_options`]), integral action with anti-windup, breakaway preloads ([`extended::Breakaway`]) and a second law instance for moves from rest, for stick-slip friction and load steps; `ExtendedConfig::paper()` is the paper-faithful law bit for bit |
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
//! 1. Validation ([`fault`]): a measurement with a non-finite or
//!    implausible signal, a non-finite reference, or a latched fault
//!    awaiting [`Controller::rearm`] makes this a *fault period*: every
//!    valve gets the safe command ([`FaultPolicy::safe_command`], default
//!    the centre), `fault` (and for a measurement `measurement_fault`:
//!    axis, signal, kind) is set, Z, dc1, dc2, the estimates, covariances
//!    and filters are left unchanged (estimator rates set to 0), the safe
//!    command is remembered as the applied command. Done.
//! 2. Chamber conditions (polytropic T_a, T_b, volumes), F_p and the path
//!    coefficients of every axis at `m_k`.
//! 3. On the first valid measurement, and on the first valid one after
//!    fault periods: every H_f channel starts at rest for its input (see
//!    [`estimation`]).
//! 4. Step 1: e, sigma, E, Ed, r and p_Ld with Z_k, dc1_k, theta1_k (the
//!    values reached at the end of the previous period). The anti-windup
//!    decides which axes are stalled ([`antiwindup`]); the projected
//!    rate dc1dot_k = Proj(gamma_c1 r_k), zeroed where it would wind a
//!    stalled axis up; pdot_Ldc with xdd_hat from the measured pL, the
//!    estimator's last rate thetadot1 (computed in the previous period; 0
//!    at start and after fault periods) and dc1dot_k.
//!    (With [`CompensationVelocity::Desired`] Step 1's model compensation
//!    and its derivative use the reference velocity instead; see
//!    [`extended`].)
//! 5. Step 2: e_p, q_Ld with theta2_k, dc2_k; dc2dot_k = Proj(gamma_c2 e_p)
//!    (zeroed likewise).
//! 6. Step 3: area demand, inverse valve map, clamp: the command u_k.
//! 7. Forward Euler: `Z_{k+1} = Z_k + Ts sigma_k` (components frozen by the
//!    anti-windup keep Z_k; then `|Z| <= z_max`),
//!    `dc_{k+1} = clamp(dc_k + Ts dcdot_k, +-dcM)`.
//! 8. Estimators: the filters take x_k, pL_k, S_f(xd_k), 1 and
//!    `q_L(u_{k-1}, m_k) + F_p(m_k)` - q_L from the command applied in the
//!    *previous* period (it is what drove the pressures to their values at
//!    t_k) and the current pressures, with the nominal open-path model
//!    [`pneu_model::ValveMap::open_port_areas`] that Step 3 inverts; then
//!    each RLS (forward Euler inside [`rlse::Rls`]) gives theta_{k+1} and
//!    the rate used in step 4 of the next period (theta1 holds while the
//!    axis is slower than [`LawOptions::estimation_min_speed`], 0 in the
//!    paper). With a [`LawOptions::estimation_stride`] `k > 1` (the
//!    paper's is 1), axis `i`'s two RLS update only on the periods `n`
//!    with `n mod k = i mod k`, each discretised at `k Ts`; on the other
//!    periods its filters run and its estimates hold (rates 0).
//! 9. Remember u_k as the applied command (and count the periods at a
//!    command limit for the anti-windup).
//!
//! So the first period uses exactly the initial values (theta1 =
//! [100, 80, 0], theta2 = 0, dc = 0, Z = 0, rates 0): the first-tick values of
//! the reference vectors (tests/data) are reproduced.
//!
//! ## Fault policy
//!
//! Measurement validation runs inside every period ([`fault`]): NaN or
//! infinite values; positions more than [`MeasurementLimits::position_margin`]
//! (5 mm) beyond the stops `+-L/2`; speeds above 10 m/s; chamber or supply
//! pressures outside `(0, 1.5 p_s]` (nominal p_s of the configuration's
//! model); a supply below [`MeasurementLimits::supply_min`] (2e5 Pa, too
//! low to move the pistons). The first offending signal is reported as
//! [`MeasurementFault`] `{ axis, signal, kind }` in
//! [`Diagnostics::measurement_fault`], and [`Diagnostics::fault`] is
//! [`Fault::NonFiniteMeasurement`], [`Fault::MeasurementOutOfRange`] or
//! [`Fault::SupplyLow`]. [`Fault`] stays a field-less enum with stable codes
//! ([`Fault::code`], `= fault as u32 + 1`).
//!
//! **Resume** ([`FaultPolicy::resume`]): [`Resume::Automatic`] (default)
//! runs the law again on the first valid period; [`Resume::Rearm`] latches
//! a measurement fault - the safe command stays, with
//! [`Fault::AwaitingRearm`], until [`Controller::rearm`] (a non-finite
//! *reference* never latches: it is the caller's error). The resume is
//! bumpless in this sense (with the paper's gains the command is bang-bang,
//! so a bound on its jump would say nothing): the states Z, dc1, dc2 and the
//! estimates are exactly those before the fault, the filters restart at rest
//! on the first valid sample (no derivative spike from the gap), and the
//! command of the first valid period is what the law gives with the held
//! states and a zero estimator rate (test `resume_is_bumpless_...`). Normal
//! periods are not changed at all by the validation.
//!
//! ## Anti-windup
//!
//! [`antiwindup`]: an axis is *stalled* when it does not move (|xd| <= 5 mm/s)
//! and either its command has been at one limit for 100 periods or it has
//! not moved for 100 periods while |E_i| >= 1 mm and the net pneumatic
//! force beyond the estimated load pushes with at least 150 N in the
//! demanded direction (a blocked piston whose pressure still reaches its
//! demand; below that force it may just be held by static friction, and
//! the integral keeps working). For a stalled axis, every update of
//! Z, dc1, dc2 that would grow its demand further is frozen (conditional
//! integration); the other direction integrates, so the states can unwind.
//! |Z| <= z_max (0.02 m s) always; dc1, dc2 stay in their projection bounds.
//! On the paper-like and harsh rigs the five paper scenarios run bit for bit
//! as without anti-windup ([`DiarcConfig::without_safeguards`]).
//!
//! ## Synchronization supervisor
//!
//! [`supervisor`], used through [`Controller::update_tracking`]`(m, &traj,
//! t)` (or standalone: [`SyncSupervisor::reference`]`(&traj, t, &sigma)`):
//! the controller keeps a supervised time tau and feeds `x_d(tau)`. In the
//! first period in which the measured `max |sigma_i|` exceeds 2 mm while
//! the trajectory moves (and in fault periods) tau stops and the reference
//! rests at the held point (velocity, acceleration, jerk 0): the other axes
//! wait for the one that fell behind. Below 0.5 mm (hysteresis) the time
//! rate ramps smoothly from 0 to 1 over 0.2 s and the reference continues
//! from the held point (continuous position, velocity, acceleration); the
//! lost time stays as an offset. A resting trajectory (a dwell) is not held
//! for a large sigma: that would only delay the schedule. Reaction time:
//! zero periods - the command of the first period whose measured |sigma|
//! exceeds the bound already uses the held reference (one period with
//! [`SyncSupervisor::reference`] fed the previous period's sigma). Plain
//! [`Diarc::update`] is unaffected.
//!
//! The bound trades waiting against throughput: with the paper's gains the
//! synchronization error itself reaches 2 mm now and then (stick-slip at
//! reversals and starts, load steps), and each hold costs 0.1-0.4 s of
//! trajectory time. Measured per simulated minute on `Rig::paper_like()`:
//! sine-0.25 2 holds (0.15 s), sine-0.5 7 (0.9 s), multisine 3 (0.4 s),
//! smooth steps 45 (5 s), the 0.5 Hz sine with 100 N switched on and off
//! every 5 s ~490 (39 s); on `Rig::harsh()` (|sigma| spikes of 5-7 mm)
//! 400-950 holds and 28-55 s. Raise [`SupervisorConfig::hold_above`] (or
//! disable the supervisor) where that is not wanted.
//!
//! ## Choices (where the paper is silent)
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
//!   full opening in the requested direction (docs/model.md §4.4); a *negative* one
//!   (only with a chamber above supply pressure, where opening the paths
//!   would move pL the wrong way) centres that valve; a non-finite q_Ld
//!   (overflow with absurd but finite data, only possible with the range
//!   checks disabled) gives that valve its safe command and sets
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
//!
//! Through the supervisor, with a sensor fault in the middle:
//!
//! ```
//! use diarc::trajectory::Sine;
//! use diarc::{Controller, Fault, SupervisorMode};
//! use pneu_model::Rig;
//!
//! let mut rig = Rig::<f64, 2>::ideal();
//! let mut ctrl = Controller::<f64, 2>::paper()?;
//! let traj = Sine::new(0.05, 0.5);
//! for k in 0..1000 {
//!     let t = k as f64 * 1e-3;
//!     let mut m = rig.measure();
//!     if (500..510).contains(&k) {
//!         m.pa[1] = f64::NAN; // chamber a of cylinder 2 drops out
//!     }
//!     let out = ctrl.update_tracking(&m, &traj, t);
//!     if (500..510).contains(&k) {
//!         assert_eq!(out.diagnostics.fault, Some(Fault::NonFiniteMeasurement));
//!         assert_eq!(out.diagnostics.measurement_fault.unwrap().axis, Some(1));
//!         assert_eq!(out.supervisor.mode, SupervisorMode::Held);
//!         assert_eq!(out.u, ctrl.diarc().config().fault_policy.safe_command);
//!     }
//!     rig.step(&out.u);
//! }
//! # Ok::<(), diarc::Error>(())
//! ```
//!
//! ## Feature `serde`
//! Optional (off by default; no_std and no allocator either way):
//! `Serialize` and `Deserialize` for every configuration type (the coupling as the
//! rows of `T`; it enables the feature of `pneu-model` and `rlse`).
//! Files use the Rust field names; enum values are snake_case
//! (`"stribeck"`, `"ideal_gas"`, `"desired"`); an unknown (e.g. misspelt)
//! field is an error naming it. Values are read as written: check them with
//! the type's `validate()` (the constructors do).
#![no_std]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod antiwindup;
pub mod compensation;
pub mod config;
pub mod controller;
pub mod coupling;
pub mod error;
pub mod estimation;
pub mod extended;
pub mod fault;
pub mod guard;
pub mod law;
pub mod observer;
pub mod options;
pub mod pid;
pub mod supervisor;
pub mod terms;
pub mod trajectory;
pub mod tuned;

pub use antiwindup::{AntiWindup, WindupReport};
pub use config::DiarcConfig;
pub use controller::{
    Controller, Diagnostics, Diarc, DiarcState, Fault, Output, SyncController, Tracking,
};
pub use coupling::Coupling;
pub use error::Error;
pub use fault::{FaultKind, FaultPolicy, MeasurementFault, MeasurementLimits, Resume, Signal};
pub use options::{CompensationVelocity, LawOptions, MAX_ESTIMATION_STRIDE};
pub use pid::{Pid, PidConfig, PidTerms};
pub use supervisor::{SupervisorConfig, SupervisorMode, SupervisorStatus, SyncSupervisor};
pub use terms::{
    LoadFlowDemand, LoadFlowTerms, LoadPressureDemand, LoadPressureRate, LoadPressureTerms,
    SyncErrors, ValveDemand, ValveDirection,
};
pub use trajectory::{Reference, Trajectory};
