//! The measurement / command interface of a rig: what a controller (or an
//! identification run) sees of a real or a simulated rig.
//!
//! Once per period `Ts` the caller reads the sensors ([`AxisIo::measure`]:
//! positions, velocities, both chamber pressures per axis and, where
//! sensed, the supply pressure) and then sends the valve commands
//! ([`AxisIo::apply`], V, `0..10` with the centre at 5 V). A real rig
//! implements it with its I/O cards (in Python: a pair of callbacks, see
//! `pneu.identify`); [`SimulatedRig`] implements it with the simulated rig
//! [`Rig`] behind a measurement delay of whole periods (what
//! `pneu_sim::SensorChain` does in the closed loop).
//!
//! Nothing here knows the truth of the rig: [`crate::plumbing`] and
//! [`crate::identify`] work on this interface only, so they run unchanged
//! on a real rig.

use nalgebra::SVector;
use pneu_model::{Measurement, Rig, RigConfig};
use pneu_sim::sensors::{Delay, SensorChain, MAX_DELAY};
use std::fmt;

/// A failure of the rig's I/O (a callback raised, a value was malformed).
#[derive(Clone, Debug, PartialEq)]
pub struct IoError(pub String);

impl fmt::Display for IoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "rig I/O: {}", self.0)
    }
}

impl std::error::Error for IoError {}

/// The measurement / command interface of an N-axis rig, one call of each
/// per period.
pub trait AxisIo<const N: usize> {
    /// This period's sensor read-out. `p_supply` is NaN where the supply
    /// pressure is not sensed.
    fn measure(&mut self) -> Result<Measurement<f64, N>, IoError>;
    /// Send the valve commands (V) for this period; the rig then advances
    /// by one period.
    fn apply(&mut self, u: &SVector<f64, N>) -> Result<(), IoError>;
    /// The period, s.
    fn ts(&self) -> f64;
}

impl<const N: usize, A: AxisIo<N> + ?Sized> AxisIo<N> for &mut A {
    fn measure(&mut self) -> Result<Measurement<f64, N>, IoError> {
        (**self).measure()
    }
    fn apply(&mut self, u: &SVector<f64, N>) -> Result<(), IoError> {
        (**self).apply(u)
    }
    fn ts(&self) -> f64 {
        (**self).ts()
    }
}

/// The simulated rig behind the interface: [`Rig`] (noise, quantisation)
/// followed by a measurement delay of `delay` whole periods on every
/// signal (`pneu_sim::SensorChain`, at most [`MAX_DELAY`]).
#[derive(Clone, Debug)]
pub struct SimulatedRig<const N: usize> {
    rig: Rig<f64, N>,
    chain: SensorChain<'static, f64, N>,
    delay: usize,
    supply_sensed: bool,
}

impl<const N: usize> SimulatedRig<N> {
    /// A simulated rig from its configuration, noise seed and measurement
    /// delay (periods). An invalid configuration or a delay above
    /// [`MAX_DELAY`] is refused with the field's name.
    pub fn new(config: RigConfig<f64, N>, seed: u64, delay: usize) -> Result<Self, String> {
        if delay > MAX_DELAY {
            return Err(format!("delay: at most {MAX_DELAY} periods, got {delay}"));
        }
        let rig = Rig::new(config, seed).map_err(|e| format!("invalid rig: {e}"))?;
        Ok(Self {
            rig,
            chain: SensorChain::new(Delay::all(delay), &[]),
            delay,
            supply_sensed: true,
        })
    }

    /// The same rig reporting no supply pressure (NaN), as a rig without a
    /// supply sensor does.
    pub fn without_supply_sensor(mut self) -> Self {
        self.supply_sensed = false;
        self
    }

    /// The simulated rig (its truth, for comparisons in tests and reports).
    pub fn rig(&self) -> &Rig<f64, N> {
        &self.rig
    }

    /// The simulated rig, to change it while it runs (block an axis, set a
    /// load): what a test of a faulty rig needs.
    pub fn rig_mut(&mut self) -> &mut Rig<f64, N> {
        &mut self.rig
    }

    /// The measurement delay, periods.
    pub fn delay(&self) -> usize {
        self.delay
    }
}

impl<const N: usize> AxisIo<N> for SimulatedRig<N> {
    fn measure(&mut self) -> Result<Measurement<f64, N>, IoError> {
        let ts = self.rig.config().ts;
        let t = self.rig.time();
        let raw = self.rig.measure();
        let mut m = self.chain.process(raw, t, ts);
        if !self.supply_sensed {
            m.p_supply = f64::NAN;
        }
        Ok(m)
    }

    fn apply(&mut self, u: &SVector<f64, N>) -> Result<(), IoError> {
        self.rig.step(u);
        Ok(())
    }

    fn ts(&self) -> f64 {
        self.rig.config().ts
    }
}

/// One signal of one axis, by name (in reports and errors).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// Position x, m.
    Position,
    /// Velocity xdot, m/s.
    Velocity,
    /// Chamber a pressure, Pa absolute.
    PressureA,
    /// Chamber b pressure, Pa absolute.
    PressureB,
}

impl Signal {
    /// The name in reports.
    pub fn name(&self) -> &'static str {
        match self {
            Signal::Position => "position",
            Signal::Velocity => "velocity",
            Signal::PressureA => "pressure_a",
            Signal::PressureB => "pressure_b",
        }
    }

    /// The value of this signal of axis `i` in `m`.
    pub fn of<const N: usize>(&self, m: &Measurement<f64, N>, i: usize) -> f64 {
        match self {
            Signal::Position => m.x[i],
            Signal::Velocity => m.xdot[i],
            Signal::PressureA => m.pa[i],
            Signal::PressureB => m.pb[i],
        }
    }

    /// All four.
    pub const ALL: [Signal; 4] = [
        Signal::Position,
        Signal::Velocity,
        Signal::PressureA,
        Signal::PressureB,
    ];
}

/// Why the supervisor stopped an experiment.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// The rig's I/O failed.
    Io(IoError),
    /// An axis left the stroke window (the valves were centred).
    Window {
        /// Axis, 0-based.
        axis: usize,
        /// Its measured position, m.
        x: f64,
        /// The window's half width, m.
        window: f64,
    },
    /// A signal of the axis under test was not finite.
    NonFinite {
        /// Axis, 0-based.
        axis: usize,
        /// The signal.
        signal: Signal,
    },
}

impl From<IoError> for Stop {
    fn from(e: IoError) -> Self {
        Stop::Io(e)
    }
}

impl fmt::Display for Stop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stop::Io(e) => write!(f, "{e}"),
            Stop::Window { axis, x, window } => write!(
                f,
                "axis {}: position {:.1} mm left the stroke window +-{:.1} mm (valves centred, experiment aborted)",
                axis + 1,
                x * 1e3,
                window * 1e3
            ),
            Stop::NonFinite { axis, signal } => write!(
                f,
                "axis {}: {} is not finite (experiment aborted)",
                axis + 1,
                signal.name()
            ),
        }
    }
}

/// The safety layer of every experiment: one axis is excited at a time
/// (the others get their centre command), its command is bounded to
/// `centre +- max_offset`, every axis must stay inside `+-window` of
/// mid-stroke (otherwise all valves are centred, which locks the air in the
/// chambers and brakes the pistons, and the experiment stops), and the
/// signals of the axis under test must be finite. Every period is logged.
pub struct Supervisor<'a, const N: usize, IO: AxisIo<N> + ?Sized> {
    io: &'a mut IO,
    /// Centre (null) command per axis, V.
    pub centre: SVector<f64, N>,
    /// Half width of the stroke window around mid-stroke, m.
    pub window: f64,
    /// Largest command offset from the centre, V.
    pub max_offset: f64,
    /// The valve's overlap (offset from the centre below which it does
    /// not open), V; loops that position the piston add it.
    pub overlap: f64,
    /// Measurements read, one per period.
    pub m: Vec<Measurement<f64, N>>,
    /// The command of the axis under test, one per period.
    pub u: Vec<f64>,
}

impl<'a, const N: usize, IO: AxisIo<N> + ?Sized> Supervisor<'a, N, IO> {
    /// A supervisor on `io`.
    pub fn new(io: &'a mut IO, centre: SVector<f64, N>, window: f64, max_offset: f64) -> Self {
        Self {
            io,
            centre,
            window,
            max_offset,
            overlap: 0.0,
            m: Vec::new(),
            u: Vec::new(),
        }
    }

    /// The period, s.
    pub fn ts(&self) -> f64 {
        self.io.ts()
    }

    /// Clear the log.
    pub fn clear(&mut self) {
        self.m.clear();
        self.u.clear();
    }

    /// Read this period's measurement (checked) for axis `axis`.
    pub fn read(&mut self, axis: usize) -> Result<Measurement<f64, N>, Stop> {
        let m = self.io.measure()?;
        self.m.push(m);
        for s in Signal::ALL {
            if !s.of(&m, axis).is_finite() {
                self.brake();
                return Err(Stop::NonFinite { axis, signal: s });
            }
        }
        for i in 0..N {
            if m.x[i].abs() > self.window {
                self.brake();
                return Err(Stop::Window {
                    axis: i,
                    x: m.x[i],
                    window: self.window,
                });
            }
        }
        Ok(m)
    }

    /// Send command `u` (V, clamped to `centre +- max_offset`) to `axis`,
    /// the centre to the others. Returns the command sent.
    pub fn send(&mut self, axis: usize, u: f64) -> Result<f64, Stop> {
        let c = self.centre[axis];
        let u = if u.is_finite() {
            u.clamp(c - self.max_offset, c + self.max_offset)
        } else {
            c
        };
        let mut cmd = self.centre;
        cmd[axis] = u;
        self.io.apply(&cmd)?;
        self.u.push(u);
        Ok(u)
    }

    /// Centre every valve for 100 ms (ignoring I/O errors: it is the
    /// reaction to one).
    pub fn brake(&mut self) {
        for _ in 0..100 {
            let _ = self.io.measure();
            let _ = self.io.apply(&self.centre);
        }
    }

    /// Run at most `periods` periods on `axis`: `f(k, measurement)` gives
    /// the command and whether to go on (false: this was the last period).
    /// Returns the periods run.
    pub fn run<F>(&mut self, axis: usize, periods: usize, mut f: F) -> Result<usize, Stop>
    where
        F: FnMut(usize, &Measurement<f64, N>) -> (f64, bool),
    {
        for k in 0..periods {
            let m = self.read(axis)?;
            let (u, more) = f(k, &m);
            self.send(axis, u)?;
            if !more {
                return Ok(k + 1);
            }
        }
        Ok(periods)
    }
}
