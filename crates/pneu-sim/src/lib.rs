//! # pneu-sim: the closed-loop engine, `no_std` and allocation-free
//!
//! One closed loop for every caller: the `pneu` command and its Python
//! package (through the root crate's runner), the tests, the benches and the
//! Cortex-M4F firmware all run [`engine::run`]:
//!
//! * [`engine`]: per period, rig-truth changes -> load -> reference ->
//!   sensors ([`sensors`]: noise and quantisation in the rig, then delay
//!   and faults) -> controller -> observers -> end-stop / finiteness checks
//!   -> rig step;
//! * [`schedule`]: loads and changes of the rig's true parameters (any
//!   field of `AxisTruth`, and the supply pressure) at given times;
//! * [`sensors`]: measurement delay per signal kind and sensor faults (NaN,
//!   stuck, offset, spike, dropout) per axis and channel;
//! * [`metrics`]: the metrics (L2 and max of e and sigma after a settling
//!   window, valve activity, air, end of dwell, load phase), accumulated as
//!   the run goes: the one implementation behind every table.
//!
//! Generic over the scalar (f32 and f64) and the number of axes.
//!
//! [`run_paper_sine`] and [`run_extended_sine`] are the firmware's runs: the
//! DIARC controller with the paper's gains (or the extended controller)
//! against [`pneu_model::Rig::paper_like`] on the 0.25 Hz sine, returning
//! [`LoopMetrics`]. Host and firmware print them with [`write_metrics`] and
//! compare the lines as text. With nalgebra's `libm-force` both sides use
//! the same libm code, Rust never contracts `a * b + c` into an FMA, and
//! every basic f32/f64 operation is IEEE correctly rounded on both (the M4's
//! FPU for f32, compiler-builtins' soft float for f64), so the f32 runs
//! agree bit for bit.
#![no_std]
#![deny(missing_docs)]

pub mod engine;
pub mod metrics;
pub mod schedule;
pub mod sensors;

pub use engine::{run, NoProbe, Observer, Outcome, Period, Plan, Probe, Section};

use core::fmt::{self, Write};
use diarc::extended::Extended;
use diarc::trajectory::Sine;
use diarc::{Controller, DiarcConfig, LawOptions, SyncController, Trajectory};
use metrics::{MetricsCore, MetricsSetup};
use nalgebra::RealField;
use pneu_model::{convert as c, Rig, RigConfig};

/// Number of axes (the paper's two cylinders).
pub const N: usize = 2;

/// What to run.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct LoopSetup {
    /// Noise seed of the rig.
    pub seed: u64,
    /// Controller periods to run (Ts = 1 ms each).
    pub periods: u32,
    /// Periods at the start left out of the metrics.
    pub settle_periods: u32,
    /// The sample period of the controller and the rig, microseconds
    /// (1000: the paper's 1 ms; 100: a 10 kHz loop).
    pub period_us: u32,
}

impl LoopSetup {
    /// The run the firmware and the host example use: seed 1, 10 s
    /// (10 000 periods), settling window 2 s, so the metrics cover
    /// t in [2 s, 10 s): exactly two periods of the 0.25 Hz sine.
    pub const FIRMWARE: Self = Self {
        seed: 1,
        periods: 10_000,
        settle_periods: 2_000,
        period_us: 1_000,
    };

    /// The 10 kHz loop (Ts = 0.1 ms): seed 1, 3 s (30 000 periods),
    /// settling window 1 s, so the metrics cover t in [1 s, 3 s): half a
    /// period of the 0.25 Hz sine, through its fastest part.
    pub const FIRMWARE_10KHZ: Self = Self {
        seed: 1,
        periods: 30_000,
        settle_periods: 10_000,
        period_us: 100,
    };

    /// The sample period, s.
    pub fn ts(&self) -> f64 {
        self.period_us as f64 / 1e6
    }

    /// The same run with another number of periods (the settling window
    /// stays).
    pub const fn with_periods(mut self, periods: u32) -> Self {
        self.periods = periods;
        self
    }

    /// The settling window, s.
    pub fn settle_s(&self) -> f64 {
        self.settle_periods as f64 * self.ts()
    }

    /// The run's duration, s.
    pub fn duration_s(&self) -> f64 {
        self.periods as f64 * self.ts()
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
    /// Axis-periods of the metrics window (both axes pooled) with the
    /// command at 0 or 10 V.
    pub at_limit: u32,
    /// Mean |u(k) - u(k-1)| over both axes and the metrics window, V.
    pub mean_abs_du: T,
    /// Air taken from the supply during the metrics window, kg.
    pub air: T,
    /// Samples in the metrics (periods after the settling window).
    pub samples: u32,
    /// Periods actually run (less than asked if the loop went non-finite).
    pub periods: u32,
    /// `true` if every period ran with finite signals.
    pub completed: bool,
}

impl<T: RealField + Copy> LoopMetrics<T> {
    /// The firmware's metrics from the metrics core's summary.
    pub fn from_summary(s: &metrics::Summary<T, N>, completed: bool) -> Self {
        LoopMetrics {
            rms_e1: s.l2_e[0],
            rms_e2: s.l2_e[1],
            rms_sigma: s.l2_sigma[0],
            max_e1: s.max_e[0],
            max_e2: s.max_e[1],
            max_sigma: s.max_sigma[0],
            at_limit: s.at_limit as u32,
            mean_abs_du: s.mean_abs_du,
            air: s.air,
            samples: s.samples as u32,
            periods: s.periods as u32,
            completed,
        }
    }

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
/// `Rig::<T, 2>::paper_like().with_seed(setup.seed)` on the 0.25 Hz sine,
/// both at the setup's period (`DiarcConfig::paper().with_ts(..)`: the
/// law is continuous-time, its integrators are forward Euler and the
/// regressor filter is discretized for that period, so the gains carry
/// over; the rig takes its period too).
///
/// Errors if the configuration does not validate (a zero `period_us`
/// names `ts`).
pub fn run_paper_sine<T: RealField + Copy, P: Probe>(
    setup: &LoopSetup,
    probe: &mut P,
) -> Result<LoopMetrics<T>, diarc::Error> {
    paper_sine(setup, LawOptions::paper(), probe)
}

/// [`run_paper_sine`] with the paper's gains and `options` beyond the
/// paper's law (e.g. [`LawOptions::estimation_stride`]).
///
/// Errors if the configuration or the options do not validate (the error
/// names the field).
pub fn run_paper_sine_with<T: RealField + Copy, P: Probe>(
    setup: &LoopSetup,
    options: LawOptions<T>,
    probe: &mut P,
) -> Result<LoopMetrics<T>, diarc::Error> {
    paper_sine(setup, options, probe)
}

/// The loop of [`run_paper_sine`] and [`run_paper_sine_with`]. Always
/// inlined: measured on the Cortex-M4F, the paper's period of the
/// firmware takes about 35 instructions fewer than with
/// [`run_paper_sine`] calling [`run_paper_sine_with`].
#[inline(always)]
fn paper_sine<T: RealField + Copy, P: Probe>(
    setup: &LoopSetup,
    options: LawOptions<T>,
    probe: &mut P,
) -> Result<LoopMetrics<T>, diarc::Error> {
    let ts: T = c(setup.ts());
    let controller = Controller::<T, N>::with_options(DiarcConfig::paper().with_ts(ts), options)?;
    let mut rig_config = RigConfig::paper_like();
    rig_config.ts = ts;
    let rig = Rig::<T, N>::new(rig_config, setup.seed).map_err(diarc::Error::Model)?;
    Ok(run_loop(controller, rig, &Sine::spec_025(), setup, probe))
}

/// Run the extended controller (`diarc::extended`,
/// `ExtendedConfig::paper_like()`: the paper's gains with desired
/// compensation, speed-gated estimation and integral action) in the same
/// loop as [`run_paper_sine`], at 1 ms only (its stick and dwell timers
/// count 1 ms periods).
///
/// Errors if the configuration does not validate and, naming
/// `period_us`, for any other period.
pub fn run_extended_sine<T: RealField + Copy, P: Probe>(
    setup: &LoopSetup,
    probe: &mut P,
) -> Result<LoopMetrics<T>, diarc::Error> {
    if setup.period_us != 1_000 {
        // Its stick / dwell timers count 1 ms periods.
        return Err(diarc::Error::OutOfRange("period_us"));
    }
    let controller = Extended::<T, N>::paper_like()?;
    let rig = Rig::<T, N>::paper_like().with_seed(setup.seed);
    Ok(run_loop(controller, rig, &Sine::spec_025(), setup, probe))
}

/// The firmware's loop for any synchronization controller and trajectory:
/// [`engine::run`] with nothing scheduled and the metrics core (no
/// end-of-dwell buffer) as observer.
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
    let valve = rig.config().model.valve;
    let msetup = MetricsSetup {
        ts: setup.ts(),
        settle: setup.settle_s(),
        load_window: None,
        u_min: valve.command_min,
        u_max: valve.command_max,
    };
    let mut core = MetricsCore::<T, N>::new(msetup, &mut []);
    let plan = Plan::plain(setup.periods as usize, setup.ts());
    let outcome = engine::run(
        &plan,
        |_, t| Ok::<_, core::convert::Infallible>(reference.at(c(t))),
        &mut controller,
        &mut rig,
        &mut core,
        probe,
    );
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => match e {},
    };
    LoopMetrics::from_summary(&core.summary(), outcome.completed())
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
