//! The closed loop: one implementation for every caller.
//!
//! Per period k (t = k Ts, computed in f64):
//! 1. the rig-truth changes due in this period are applied
//!    ([`TruthChange::due`]);
//! 2. the load force of the active [`LoadEvent`]s is set;
//! 3. the reference r(k, t) is taken;
//! 4. the rig's sensors are read ([`Rig::measure`]: noise, quantisation)
//!    and passed through the [`SensorChain`] (delay, faults);
//! 5. the controller computes the command from that measurement;
//! 6. the observer is shown the period ([`Period`]: reference, measured and
//!    true signals, command, load, air so far);
//! 7. a non-finite true state or command, or a piston within
//!    [`STOP_MARGIN`] of an end stop, ends the run as diverged;
//! 8. the rig advances by Ts with the command.
//!
//! A [`Probe`] is told when each section starts and ends (the firmware
//! counts instructions with it); `core::hint::black_box` fences each
//! section's inputs and outputs so the compiler cannot move work across the
//! probe's timer reads.

use crate::schedule::{load_at, LoadEvent, TruthChange};
use crate::sensors::{Delay, SensorChain, SensorFault};
use core::hint::black_box;
use diarc::{Reference, SyncController};
use nalgebra::{RealField, SVector};
use pneu_model::{convert as c, Measurement, Rig};

/// A piston within this distance of an end stop counts as having hit it, m.
pub const STOP_MARGIN: f64 = 1e-4;

/// The part of a period a [`Probe`] is told about.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Section {
    /// The reference: `Trajectory::at(t)` or the caller's function.
    Reference,
    /// The controller's step: the whole law, estimators included.
    Controller,
    /// `Rig::measure` and the sensor chain.
    Sensors,
    /// `Rig::step`: one period of the simulated plant.
    Rig,
}

/// Timing hooks around the sections of one period (all default to nothing).
pub trait Probe {
    /// Called immediately before `section` starts.
    #[inline(always)]
    fn enter(&mut self, _section: Section) {}
    /// Called immediately after `section` ended.
    #[inline(always)]
    fn leave(&mut self, _section: Section) {}
}

/// A probe that does nothing.
#[derive(Copy, Clone, Debug, Default)]
pub struct NoProbe;

impl Probe for NoProbe {}

/// Everything the loop knows about one period, shown to the observer.
#[derive(Copy, Clone, Debug)]
pub struct Period<'a, T: RealField + Copy, const N: usize> {
    /// Period index.
    pub k: usize,
    /// Time, s.
    pub t: f64,
    /// The reference.
    pub reference: &'a Reference<T>,
    /// What the controller was given (after delay and faults).
    pub measured: &'a Measurement<T, N>,
    /// The rig's true state at t.
    pub truth: &'a Measurement<T, N>,
    /// The command, V.
    pub u: &'a SVector<T, N>,
    /// The external load per axis, N.
    pub load: &'a SVector<T, N>,
    /// Air taken from the supply so far (before this period's step), kg.
    pub air: T,
}

impl<T: RealField + Copy, const N: usize> Period<'_, T, N> {
    /// The true tracking errors e_i = x_i - x_d, m.
    pub fn error(&self) -> SVector<T, N> {
        self.truth.x.add_scalar(-self.reference.x)
    }
}

/// Shown every period (recording, metrics, probes of the controller's
/// state). `C` is the controller, so an observer can read its diagnostics.
pub trait Observer<T: RealField + Copy, const N: usize, C: ?Sized> {
    /// One period, after the controller's step and before the rig's.
    fn observe(&mut self, period: &Period<'_, T, N>, controller: &C);
    /// The run ended; `air` is the air used after the last plant step, kg.
    fn finish(&mut self, _air: T) {}
}

impl<T: RealField + Copy, const N: usize, C: ?Sized> Observer<T, N, C> for () {
    fn observe(&mut self, _: &Period<'_, T, N>, _: &C) {}
}

impl<T, const N: usize, C, A, B> Observer<T, N, C> for (A, B)
where
    T: RealField + Copy,
    C: ?Sized,
    A: Observer<T, N, C>,
    B: Observer<T, N, C>,
{
    fn observe(&mut self, p: &Period<'_, T, N>, ctrl: &C) {
        self.0.observe(p, ctrl);
        self.1.observe(p, ctrl);
    }
    fn finish(&mut self, air: T) {
        self.0.finish(air);
        self.1.finish(air);
    }
}

impl<T, const N: usize, C, O> Observer<T, N, C> for &mut O
where
    T: RealField + Copy,
    C: ?Sized,
    O: Observer<T, N, C> + ?Sized,
{
    fn observe(&mut self, p: &Period<'_, T, N>, ctrl: &C) {
        (**self).observe(p, ctrl);
    }
    fn finish(&mut self, air: T) {
        (**self).finish(air);
    }
}

/// An observer that may be absent (None observes nothing): a run that
/// keeps its time series only when asked.
impl<T, const N: usize, C, O> Observer<T, N, C> for Option<O>
where
    T: RealField + Copy,
    C: ?Sized,
    O: Observer<T, N, C>,
{
    fn observe(&mut self, p: &Period<'_, T, N>, ctrl: &C) {
        if let Some(o) = self {
            o.observe(p, ctrl);
        }
    }
    fn finish(&mut self, air: T) {
        if let Some(o) = self {
            o.finish(air);
        }
    }
}

/// The metrics core as an observer.
impl<T: RealField + Copy, const N: usize, C: ?Sized> Observer<T, N, C>
    for crate::metrics::MetricsCore<'_, T, N>
{
    fn observe(&mut self, p: &Period<'_, T, N>, _: &C) {
        self.push(p.k, p.reference.xdot, &p.error(), p.u, p.air);
    }
    fn finish(&mut self, air: T) {
        self.set_air_end(air);
    }
}

/// What happens to the rig and its sensors during a run.
#[derive(Copy, Clone, Debug)]
pub struct Plan<'a, T> {
    /// Periods to run.
    pub periods: usize,
    /// Sample period, s (the rig's `ts`).
    pub ts: f64,
    /// External loads.
    pub loads: &'a [LoadEvent<T>],
    /// Changes of the rig's truth.
    pub truth: &'a [TruthChange<T>],
    /// Measurement delay per signal kind.
    pub delay: Delay,
    /// Sensor faults.
    pub faults: &'a [SensorFault<T>],
}

impl<T> Plan<'_, T> {
    /// `periods` periods of `ts` with nothing scheduled.
    pub const fn plain(periods: usize, ts: f64) -> Self {
        Self {
            periods,
            ts,
            loads: &[],
            truth: &[],
            delay: Delay::all(0),
            faults: &[],
        }
    }
}

/// Why a run stopped early.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Divergence {
    /// A non-finite true state or command.
    NonFinite,
    /// A piston reached an end stop (axis index, 0-based).
    EndStop(usize),
    /// A scheduled truth change did not validate.
    InvalidTruthChange(pneu_model::Error),
}

/// How a run ended.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Every period ran.
    Completed {
        /// Periods run.
        periods: usize,
    },
    /// Stopped in period `k` (at `t`, s).
    Diverged {
        /// Period index.
        k: usize,
        /// Time, s.
        t: f64,
        /// Why.
        cause: Divergence,
    },
}

impl Outcome {
    /// Whether every period ran.
    pub fn completed(&self) -> bool {
        matches!(self, Outcome::Completed { .. })
    }
}

/// The loop's stop rule: a non-finite true state or command, or a piston
/// at `reach` m or more from mid-stroke (the half stroke less
/// [`STOP_MARGIN`]). None: the period is fine.
pub fn divergence<T: RealField + Copy, const N: usize>(
    truth: &Measurement<T, N>,
    u: &SVector<T, N>,
    reach: T,
) -> Option<Divergence> {
    let finite = truth
        .x
        .iter()
        .chain(truth.pa.iter())
        .chain(truth.pb.iter())
        .chain(u.iter())
        .all(|v| v.is_finite());
    if !finite {
        return Some(Divergence::NonFinite);
    }
    (0..N)
        .find(|&i| truth.x[i].abs() >= reach)
        .map(Divergence::EndStop)
}

/// Run the closed loop: `plan.periods` periods of `controller` on `rig`
/// following `reference(k, t)` (which may fail with `E`: the run stops and
/// the error is returned), showing every period to `observer`.
pub fn run<T, const N: usize, C, R, E, O, P>(
    plan: &Plan<'_, T>,
    mut reference: R,
    controller: &mut C,
    rig: &mut Rig<T, N>,
    observer: &mut O,
    probe: &mut P,
) -> Result<Outcome, E>
where
    T: RealField + Copy,
    C: SyncController<T, N> + ?Sized,
    R: FnMut(usize, f64) -> Result<Reference<T>, E>,
    O: Observer<T, N, C> + ?Sized,
    P: Probe,
{
    let half = rig.config().model.cylinder.half_stroke();
    let margin: T = c(STOP_MARGIN);
    let mut sensors = SensorChain::<T, N>::new(plan.delay, plan.faults);
    let mut outcome = Outcome::Completed {
        periods: plan.periods,
    };
    for k in 0..plan.periods {
        let t = k as f64 * plan.ts;
        for change in plan.truth.iter().filter(|ch| ch.due(k, plan.ts)) {
            if let Err(e) = change.apply(rig) {
                outcome = Outcome::Diverged {
                    k,
                    t,
                    cause: Divergence::InvalidTruthChange(e),
                };
                break;
            }
        }
        if !outcome.completed() {
            break;
        }
        let load = load_at::<T, N>(plan.loads, t);
        rig.set_load_force(load);

        probe.enter(Section::Reference);
        let r = black_box(reference(k, black_box(t))?);
        probe.leave(Section::Reference);

        probe.enter(Section::Sensors);
        let raw = rig.measure();
        let m = black_box(sensors.process(raw, t, plan.ts));
        probe.leave(Section::Sensors);

        probe.enter(Section::Controller);
        let u = black_box(controller.step(black_box(&m), &r));
        probe.leave(Section::Controller);

        let truth = rig.truth();
        observer.observe(
            &Period {
                k,
                t,
                reference: &r,
                measured: &m,
                truth: &truth,
                u: &u,
                load: &load,
                air: rig.air_consumed(),
            },
            controller,
        );
        if let Some(cause) = divergence(&truth, &u, half - margin) {
            outcome = Outcome::Diverged { k, t, cause };
            break;
        }

        probe.enter(Section::Rig);
        rig.step(&black_box(u));
        black_box(&*rig);
        probe.leave(Section::Rig);
    }
    observer.finish(rig.air_consumed());
    Ok(outcome)
}
