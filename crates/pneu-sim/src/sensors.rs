//! What the controller is told: the rig's sensor read-out passed through a
//! measurement delay and a schedule of sensor faults.
//!
//! The rig's own sensor models (noise, quantisation) run in
//! [`pneu_model::Rig::measure`]; this module adds what sits between a real
//! sensor and a real controller: transport delay (whole periods, per signal
//! kind) and faults of single channels. With no delay and no fault the
//! measurement passes unchanged (bit for bit).
//!
//! Allocation-free: the delay line is a fixed ring of
//! [`MAX_DELAY`]` + 1` measurements, the faults a caller's slice.

use nalgebra::RealField;
use pneu_model::Measurement;

/// Longest measurement delay, periods.
pub const MAX_DELAY: usize = 8;

/// One measured signal of one axis (or the supply).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Channel {
    /// Position x_i, m.
    Position,
    /// Velocity xdot_i, m/s.
    Velocity,
    /// Chamber a pressure p_a,i, Pa absolute.
    PressureA,
    /// Chamber b pressure p_b,i, Pa absolute.
    PressureB,
    /// Supply pressure p_s, Pa absolute (one for the rig: `axis` ignored).
    Supply,
}

/// What a faulty channel reports.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FaultKind<T> {
    /// A non-finite value (NaN) in every period of the fault.
    Nan,
    /// The value delivered in the period before the fault, frozen.
    Stuck,
    /// The true reading plus a constant, in the channel's unit.
    Offset(T),
    /// The true reading plus a constant in the first period of the fault
    /// only (one bad sample).
    Spike(T),
    /// No reading: the channel reports 0 (a dead sensor's zero output:
    /// 0 m, 0 m/s, 0 Pa absolute).
    Dropout,
}

/// One fault of one channel: active for `start <= t < start + duration`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SensorFault<T> {
    /// Axis index, 0-based (ignored for [`Channel::Supply`]).
    pub axis: usize,
    /// The signal.
    pub channel: Channel,
    /// What it reports.
    pub kind: FaultKind<T>,
    /// Start, s.
    pub start: f64,
    /// Length, s.
    pub duration: f64,
}

impl<T> SensorFault<T> {
    fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }
}

/// Measurement delay per signal kind, whole periods (each at most
/// [`MAX_DELAY`]; larger values are clamped to it by [`SensorChain::new`]).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Delay {
    /// Position, periods.
    pub position: usize,
    /// Velocity, periods.
    pub velocity: usize,
    /// Chamber pressures, periods.
    pub pressure: usize,
    /// Supply pressure, periods.
    pub supply: usize,
}

impl Delay {
    /// The same delay on every signal.
    pub const fn all(periods: usize) -> Self {
        Self {
            position: periods,
            velocity: periods,
            pressure: periods,
            supply: periods,
        }
    }

    /// The largest of the four.
    pub fn max(&self) -> usize {
        self.position
            .max(self.velocity)
            .max(self.pressure)
            .max(self.supply)
    }
}

/// The delay line and fault injection between the rig's sensors and the
/// controller.
#[derive(Clone, Debug)]
pub struct SensorChain<'f, T: RealField + Copy, const N: usize> {
    delay: Delay,
    faults: &'f [SensorFault<T>],
    ring: [Option<Measurement<T, N>>; MAX_DELAY + 1],
    head: usize,
    last: Option<Measurement<T, N>>,
}

impl<'f, T: RealField + Copy, const N: usize> SensorChain<'f, T, N> {
    /// A chain with the given delays (clamped to [`MAX_DELAY`]) and faults.
    pub fn new(delay: Delay, faults: &'f [SensorFault<T>]) -> Self {
        let d = Delay {
            position: delay.position.min(MAX_DELAY),
            velocity: delay.velocity.min(MAX_DELAY),
            pressure: delay.pressure.min(MAX_DELAY),
            supply: delay.supply.min(MAX_DELAY),
        };
        Self {
            delay: d,
            faults,
            ring: [None; MAX_DELAY + 1],
            head: 0,
            last: None,
        }
    }

    /// A chain that passes every measurement through unchanged.
    pub fn transparent() -> Self {
        Self::new(Delay::default(), &[])
    }

    /// Whether any fault of the schedule is active at `t`.
    pub fn fault_active(&self, t: f64) -> bool {
        self.faults.iter().any(|f| f.active(t))
    }

    /// This period's read-out `raw` (taken at `t`, in period `k`) in, what
    /// the controller sees out. `ts` is the period, s.
    pub fn process(&mut self, raw: Measurement<T, N>, t: f64, ts: f64) -> Measurement<T, N> {
        if self.delay.max() == 0 && self.faults.is_empty() {
            return raw;
        }
        // Delay line: slot `head` holds this period; `d` periods back is
        // `head - d` (the oldest reading stands in before the line is full).
        self.head = (self.head + 1) % (MAX_DELAY + 1);
        self.ring[self.head] = Some(raw);
        let back = |d: usize| -> Measurement<T, N> {
            let mut j = d;
            loop {
                let idx = (self.head + MAX_DELAY + 1 - j) % (MAX_DELAY + 1);
                if let Some(m) = self.ring[idx] {
                    return m;
                }
                if j == 0 {
                    return raw;
                }
                j -= 1;
            }
        };
        let (mp, mv, mpr, ms) = (
            back(self.delay.position),
            back(self.delay.velocity),
            back(self.delay.pressure),
            back(self.delay.supply),
        );
        let mut m = Measurement {
            x: mp.x,
            xdot: mv.xdot,
            pa: mpr.pa,
            pb: mpr.pb,
            p_supply: ms.p_supply,
        };
        for f in self.faults.iter().filter(|f| f.active(t)) {
            let first = !(t - ts >= f.start);
            let last = self.last.unwrap_or(m);
            let slot = |m: &mut Measurement<T, N>| -> Option<(T, T)> {
                let i = f.axis;
                if f.channel != Channel::Supply && i >= N {
                    return None;
                }
                let (v, prev) = match f.channel {
                    Channel::Position => (m.x[i], last.x[i]),
                    Channel::Velocity => (m.xdot[i], last.xdot[i]),
                    Channel::PressureA => (m.pa[i], last.pa[i]),
                    Channel::PressureB => (m.pb[i], last.pb[i]),
                    Channel::Supply => (m.p_supply, last.p_supply),
                };
                Some((v, prev))
            };
            let Some((v, prev)) = slot(&mut m) else {
                continue;
            };
            let out = match f.kind {
                FaultKind::Nan => pneu_model::convert::<T>(f64::NAN),
                FaultKind::Stuck => prev,
                FaultKind::Offset(o) => v + o,
                FaultKind::Spike(o) if first => v + o,
                FaultKind::Spike(_) => v,
                FaultKind::Dropout => T::zero(),
            };
            let i = f.axis;
            match f.channel {
                Channel::Position => m.x[i] = out,
                Channel::Velocity => m.xdot[i] = out,
                Channel::PressureA => m.pa[i] = out,
                Channel::PressureB => m.pb[i] = out,
                Channel::Supply => m.p_supply = out,
            }
        }
        self.last = Some(m);
        m
    }
}
