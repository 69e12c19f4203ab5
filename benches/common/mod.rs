//! Shared by the bench targets: recorded closed-loop trajectories, so the
//! benched code sees the inputs (and takes the branches) it sees in a real
//! run, and the criterion settings that keep `cargo bench` short.
//!
//! Each bench target uses a subset of these helpers.
#![allow(dead_code)]

use std::time::Duration;

use criterion::Criterion;
use diarc::pid::{Pid, PidConfig};
use diarc::trajectory::{Sine, Trajectory};
use diarc::{Controller, Reference, SyncController};
use nalgebra::{RealField, SVector};
use pneu_model::{convert, Measurement, Rig};
use pneu_sim::{NoProbe, Observer, Period, Plan};

/// Periods recorded per trajectory (2 s at Ts = 1 ms).
pub const PERIODS: usize = 2000;

/// Criterion settings for the per-period benches: 1 s warm-up, 3 s of
/// measurement, 40 samples.
pub fn quick() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(40)
        .configure_from_args()
}

/// One recorded closed loop: what the controller saw (measurement and
/// reference) and what it commanded, period by period.
#[derive(Clone, Debug)]
pub struct Recording<T: RealField + Copy, const N: usize> {
    /// Sensor readings, one per period.
    pub measurements: Vec<Measurement<T, N>>,
    /// The common reference, one per period.
    pub references: Vec<Reference<T>>,
    /// The valve commands the controller produced.
    pub commands: Vec<SVector<T, N>>,
}

impl<T: RealField + Copy, const N: usize> Recording<T, N> {
    /// Number of periods.
    pub fn len(&self) -> usize {
        self.measurements.len()
    }
}

impl<T: RealField + Copy, const N: usize, C: ?Sized> Observer<T, N, C> for Recording<T, N> {
    fn observe(&mut self, p: &Period<'_, T, N>, _: &C) {
        self.measurements.push(*p.measured);
        self.references.push(*p.reference);
        self.commands.push(*p.u);
    }
}

/// Close the loop on `rig` with `ctrl` for `periods` periods of the paper's
/// sine-0.25 reference (0.125 sin(2 pi 0.25 t)) in the engine
/// (`pneu_sim::run`), recording every period.
pub fn record<T, C, const N: usize>(
    mut rig: Rig<T, N>,
    mut ctrl: C,
    periods: usize,
) -> Recording<T, N>
where
    T: RealField + Copy,
    C: SyncController<T, N>,
{
    let traj = Sine::<T>::spec_025();
    let ts: f64 = nalgebra::try_convert(rig.config().ts).unwrap_or(1e-3);
    let mut rec = Recording {
        measurements: Vec::with_capacity(periods),
        references: Vec::with_capacity(periods),
        commands: Vec::with_capacity(periods),
    };
    let outcome = pneu_sim::run(
        &Plan::plain(periods, ts),
        |_, t| Ok::<_, std::convert::Infallible>(traj.at(convert(t))),
        &mut ctrl,
        &mut rig,
        &mut rec,
        &mut NoProbe,
    );
    assert!(
        matches!(outcome, Ok(o) if o.completed()),
        "recorded closed loop went astray: {outcome:?}"
    );
    rec
}

/// [`PERIODS`] periods of DIARC (paper gains) on the paper-like rig.
pub fn record_diarc<T: RealField + Copy, const N: usize>() -> Recording<T, N> {
    let ctrl = Controller::<T, N>::paper().expect("paper configuration is valid");
    record(Rig::<T, N>::paper_like(), ctrl, PERIODS)
}

/// [`PERIODS`] periods of the PID baseline (tuned gains) on the paper-like
/// rig.
pub fn record_pid<T: RealField + Copy, const N: usize>() -> Recording<T, N> {
    let ctrl = Pid::<T, N>::new(PidConfig::tuned()).expect("tuned PID configuration is valid");
    record(Rig::<T, N>::paper_like(), ctrl, PERIODS)
}

fn vec32<const N: usize>(v: &SVector<f64, N>) -> SVector<f32, N> {
    v.map(|x| x as f32)
}

/// The same recording rounded to f32.
pub fn to_f32<const N: usize>(rec: &Recording<f64, N>) -> Recording<f32, N> {
    Recording {
        measurements: rec
            .measurements
            .iter()
            .map(|m| Measurement {
                x: vec32(&m.x),
                xdot: vec32(&m.xdot),
                pa: vec32(&m.pa),
                pb: vec32(&m.pb),
                p_supply: m.p_supply as f32,
            })
            .collect(),
        references: rec
            .references
            .iter()
            .map(|r| Reference {
                x: r.x as f32,
                xdot: r.xdot as f32,
                xddot: r.xddot as f32,
                xdddot: r.xdddot as f32,
            })
            .collect(),
        commands: rec.commands.iter().map(vec32).collect(),
    }
}

/// Cycles through a recording: the index of the next period, and whether
/// the recording just wrapped (the benched object must then restart from
/// its initial state, so that it sees the trajectory it was recorded on).
#[derive(Copy, Clone, Debug)]
pub struct Cursor {
    next: usize,
    len: usize,
}

impl Cursor {
    /// At the start of a recording of `len` periods.
    pub fn new(len: usize) -> Self {
        assert!(len > 0);
        Self { next: 0, len }
    }

    /// The index to use now and whether it is a restart (index 0).
    #[inline(always)]
    pub fn advance(&mut self) -> (usize, bool) {
        if self.next == self.len {
            self.next = 0;
        }
        let k = self.next;
        self.next += 1;
        (k, k == 0)
    }
}
