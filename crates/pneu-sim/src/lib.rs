//! # pneu-sim: the closed loop as one allocation-free, `no_std` function
//!
//! [`run_paper_sine`] runs the DIARC synchronization controller with the
//! paper's gains ([`diarc::DiarcConfig::paper`], N = 2) against the simulated
//! rig [`pneu_model::Rig::paper_like`] (with a given noise seed) tracking the
//! SPEC 6 "sine-0.25" reference `0.125 sin(2 pi 0.25 t)`, and returns
//! [`LoopMetrics`]: rms and max of e1, e2 and sigma = e1 - e2 after a settling
//! window, plus valve activity and air use. Generic over the scalar (f32 and
//! f64), no heap, no `std`.
//!
//! The same function runs on the host (tests, `examples/host_f32.rs`) and on
//! a Cortex-M4 under QEMU (`firmware/`); both print the metrics through
//! [`write_metrics`], so the two lines can be compared as text. With
//! nalgebra's `libm-force` both sides use the same libm code, Rust never
//! contracts `a * b + c` into an FMA, and every basic f32/f64 operation is
//! IEEE correctly rounded on both (the M4's FPU for f32, compiler-builtins'
//! soft float for f64), so the f32 runs agree bit for bit.
//!
//! ## The loop (the same convention as the root runner)
//! For k = 0, 1, ..., periods - 1 with t_k = k Ts (Ts = 1 ms, computed in
//! f64 and rounded once to T):
//! 1. `r = Sine::spec_025().at(t_k)`;
//! 2. `m = rig.measure()` (noisy sensors), `u = controller.step(&m, &r)`;
//! 3. the metrics sample the rig's *true* positions at t_k:
//!    `e_i = x_i - x_d`, `sigma = e1 - e2`, for `k >= settle_periods`;
//! 4. `rig.step(&u)` advances the plant by Ts.
//!
//! rms = `sqrt(sum(e^2) / n)` with the sums accumulated in T (f32 sums of
//! 8000 squares lose at most ~1e-4 relative: irrelevant for a metric).
//!
//! ## Timing hooks
//! A [`Probe`] is called around the reference evaluation, the sensor
//! read-out, the controller step and the plant's period, so the firmware can
//! count SysTick ticks for each. `core::hint::black_box` fences the inputs
//! and outputs of each section so the compiler cannot move work across the
//! probe's timer reads.
#![no_std]
#![deny(missing_docs)]

use core::fmt::{self, Write};
use core::hint::black_box;
use diarc::extended::Extended;
use diarc::trajectory::Sine;
use diarc::{Controller, DiarcConfig, SyncController, Trajectory};
use nalgebra::{RealField, SVector};
use pneu_model::{convert as c, Rig};

/// Number of axes (the paper's two cylinders).
pub const N: usize = 2;

/// The part of a period a [`Probe`] is told about.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Section {
    /// `Trajectory::at(t)`: the reference and its three derivatives.
    Reference,
    /// `SyncController::step`: the whole DIARC law, estimators included.
    Controller,
    /// `Rig::measure`: the simulated sensors (seeded noise, f64 Box-Muller).
    Sensors,
    /// `Rig::step`: one period of the simulated plant (RK4 sub-steps).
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

/// What to run.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct LoopSetup {
    /// Noise seed of the rig.
    pub seed: u64,
    /// Controller periods to run (Ts = 1 ms each).
    pub periods: u32,
    /// Periods at the start left out of the metrics.
    pub settle_periods: u32,
}

impl LoopSetup {
    /// The run the firmware and the host example use: seed 1, 10 s
    /// (10 000 periods), settling window 2 s, so the metrics cover
    /// t in [2 s, 10 s): exactly two periods of the 0.25 Hz sine.
    pub const FIRMWARE: Self = Self {
        seed: 1,
        periods: 10_000,
        settle_periods: 2_000,
    };

    /// The same run with another number of periods (the settling window
    /// stays).
    pub const fn with_periods(mut self, periods: u32) -> Self {
        self.periods = periods;
        self
    }

    /// The settling window, s.
    pub fn settle_s(&self) -> f64 {
        self.settle_periods as f64 * TS
    }

    /// The run's duration, s.
    pub fn duration_s(&self) -> f64 {
        self.periods as f64 * TS
    }
}

/// The sample period, s (the controller's and the rig's `paper()` value).
pub const TS: f64 = 1e-3;

/// The metrics of one run, in SI units (m, V, kg).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoopMetrics<T> {
    /// rms of e1 = x1 - x_d after the settling window, m (the paper's `L2[e1]`).
    pub rms_e1: T,
    /// rms of e2, m.
    pub rms_e2: T,
    /// rms of sigma = e1 - e2, m.
    pub rms_sigma: T,
    /// max |e1| after the settling window, m.
    pub max_e1: T,
    /// max |e2|, m.
    pub max_e2: T,
    /// max |sigma|, m.
    pub max_sigma: T,
    /// Axis-periods (both axes pooled, whole run) with the command at 0 or
    /// 10 V.
    pub at_limit: u32,
    /// Mean |u(k) - u(k-1)| over both axes and the whole run, V.
    pub mean_abs_du: T,
    /// Air taken from the supply over the whole run, kg.
    pub air: T,
    /// Samples in the metrics (periods after the settling window).
    pub samples: u32,
    /// Periods actually run (less than asked if the loop went non-finite).
    pub periods: u32,
    /// `true` if every period ran with finite signals.
    pub completed: bool,
}

impl<T: RealField + Copy> LoopMetrics<T> {
    /// `true` if the run completed and every metric is finite.
    pub fn is_finite(&self) -> bool {
        self.completed
            && [
                self.rms_e1,
                self.rms_e2,
                self.rms_sigma,
                self.max_e1,
                self.max_e2,
                self.max_sigma,
                self.mean_abs_du,
                self.air,
            ]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// Run the DIARC controller (paper gains, N = 2) against
/// `Rig::<T, 2>::paper_like().with_seed(setup.seed)` on the 0.25 Hz sine.
///
/// Errors only if the paper configuration does not validate.
pub fn run_paper_sine<T: RealField + Copy, P: Probe>(
    setup: &LoopSetup,
    probe: &mut P,
) -> Result<LoopMetrics<T>, diarc::Error> {
    let controller = Controller::<T, N>::new(DiarcConfig::paper())?;
    let rig = Rig::<T, N>::paper_like().with_seed(setup.seed);
    Ok(run_loop(controller, rig, &Sine::spec_025(), setup, probe))
}

/// Run the extended controller (`diarc::extended`,
/// `ExtendedConfig::paper_like()`: the paper's gains with desired
/// compensation, speed-gated estimation and integral action) in the same
/// loop as [`run_paper_sine`].
///
/// Errors only if the configuration does not validate.
pub fn run_extended_sine<T: RealField + Copy, P: Probe>(
    setup: &LoopSetup,
    probe: &mut P,
) -> Result<LoopMetrics<T>, diarc::Error> {
    let controller = Extended::<T, N>::paper_like()?;
    let rig = Rig::<T, N>::paper_like().with_seed(setup.seed);
    Ok(run_loop(controller, rig, &Sine::spec_025(), setup, probe))
}

/// The loop itself, for any synchronization controller and trajectory.
pub fn run_loop<T, C, Tr, P>(
    mut controller: C,
    mut rig: Rig<T, N>,
    reference: &Tr,
    setup: &LoopSetup,
    probe: &mut P,
) -> LoopMetrics<T>
where
    T: RealField + Copy,
    C: SyncController<T, N>,
    Tr: Trajectory<T>,
    P: Probe,
{
    let lo = rig.config().model.valve.clamp_command(c(-1e30));
    let hi = rig.config().model.valve.clamp_command(c(1e30));
    let mut sum_sq = [T::zero(); 3];
    let mut max_abs = [T::zero(); 3];
    let mut samples = 0u32;
    let mut at_limit = 0u32;
    let mut sum_du = T::zero();
    let mut u_prev: SVector<T, N> = SVector::repeat(rig.config().model.valve.centre);
    let mut completed = true;
    let mut k = 0u32;
    while k < setup.periods {
        let t: T = c(k as f64 * TS);

        probe.enter(Section::Reference);
        let r = reference.at(black_box(t));
        let r = black_box(r);
        probe.leave(Section::Reference);

        probe.enter(Section::Sensors);
        let m = rig.measure();
        let m = black_box(m);
        probe.leave(Section::Sensors);

        probe.enter(Section::Controller);
        let m = black_box(m);
        let u = controller.step(&m, &r);
        let u = black_box(u);
        probe.leave(Section::Controller);

        let truth = rig.truth();
        let e1 = truth.x[0] - r.x;
        let e2 = truth.x[1] - r.x;
        let e = [e1, e2, e1 - e2];
        if !(e.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite())) {
            completed = false;
            break;
        }
        if k >= setup.settle_periods {
            for j in 0..3 {
                sum_sq[j] += e[j] * e[j];
                let a = e[j].abs();
                if a > max_abs[j] {
                    max_abs[j] = a;
                }
            }
            samples += 1;
        }
        for i in 0..N {
            if u[i] <= lo || u[i] >= hi {
                at_limit += 1;
            }
            sum_du += (u[i] - u_prev[i]).abs();
        }
        u_prev = u;

        probe.enter(Section::Rig);
        rig.step(&black_box(u));
        black_box(&rig);
        probe.leave(Section::Rig);

        k += 1;
    }
    let n: T = c(samples as f64);
    let rms = |s: T| (s / n).sqrt();
    let axis_periods: T = c(k as f64 * N as f64);
    LoopMetrics {
        rms_e1: rms(sum_sq[0]),
        rms_e2: rms(sum_sq[1]),
        rms_sigma: rms(sum_sq[2]),
        max_e1: max_abs[0],
        max_e2: max_abs[1],
        max_sigma: max_abs[2],
        at_limit,
        mean_abs_du: sum_du / axis_periods,
        air: rig.air_consumed(),
        samples,
        periods: k,
        completed,
    }
}

/// A float whose bit pattern [`write_metrics`] prints in hex.
pub trait Bits: Copy + fmt::LowerExp {
    /// The type's name as printed ("f32", "f64").
    const NAME: &'static str;
    /// Write the IEEE bit pattern as fixed-width lower-case hex.
    fn write_bits<W: Write>(self, w: &mut W) -> fmt::Result;
}

impl Bits for f32 {
    const NAME: &'static str = "f32";
    fn write_bits<W: Write>(self, w: &mut W) -> fmt::Result {
        write!(w, "{:08x}", self.to_bits())
    }
}

impl Bits for f64 {
    const NAME: &'static str = "f64";
    fn write_bits<W: Write>(self, w: &mut W) -> fmt::Result {
        write!(w, "{:016x}", self.to_bits())
    }
}

/// Write the metrics as one line (no newline), identical on host and
/// firmware:
///
/// ```text
/// metrics f32: seed=1 periods=10000 settle=2000 samples=8000 completed=1 rms_e1=1.2e-4/38fba882 ... air=3.4e-3/3b5e...
/// ```
///
/// Each value is `shortest round-trip decimal / IEEE bits in hex`, SI units.
pub fn write_metrics<W: Write, T: Bits>(
    w: &mut W,
    setup: &LoopSetup,
    m: &LoopMetrics<T>,
) -> fmt::Result {
    write_metrics_tagged(w, "", setup, m)
}

/// [`write_metrics`] with a tag after the scalar's name (`"metrics f32
/// extended: ..."` for `tag = " extended"`), for the other controllers.
pub fn write_metrics_tagged<W: Write, T: Bits>(
    w: &mut W,
    tag: &str,
    setup: &LoopSetup,
    m: &LoopMetrics<T>,
) -> fmt::Result {
    write!(
        w,
        "metrics {}{tag}: seed={} periods={} settle={} samples={} completed={} at_limit={}",
        T::NAME,
        setup.seed,
        m.periods,
        setup.settle_periods,
        m.samples,
        m.completed as u8,
        m.at_limit
    )?;
    let fields = [
        ("rms_e1", m.rms_e1),
        ("rms_e2", m.rms_e2),
        ("rms_sigma", m.rms_sigma),
        ("max_e1", m.max_e1),
        ("max_e2", m.max_e2),
        ("max_sigma", m.max_sigma),
        ("mean_abs_du", m.mean_abs_du),
        ("air", m.air),
    ];
    for (name, v) in fields {
        write!(w, " {name}={v:e}/")?;
        v.write_bits(w)?;
    }
    Ok(())
}

/// Write `core::mem::size_of` of the controller and the rig in f32 and f64
/// (N = 2) as one line (no newline). Sizes depend on the target (`usize`,
/// alignment), so this line differs between host and firmware.
pub fn write_footprint<W: Write>(w: &mut W) -> fmt::Result {
    use core::mem::size_of;
    write!(
        w,
        "footprint: Controller<f32,2>={} Controller<f64,2>={} Rig<f32,2>={} Rig<f64,2>={} bytes",
        size_of::<Controller<f32, N>>(),
        size_of::<Controller<f64, N>>(),
        size_of::<Rig<f32, N>>(),
        size_of::<Rig<f64, N>>(),
    )
}
