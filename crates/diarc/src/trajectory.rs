//! Reference trajectories with analytic derivatives up to the jerk (docs/model.md §6).
//!
//! Every axis tracks the same reference `x_d(t)`; the controller needs
//! `x_d`, `xd_d`, `xdd_d` and (for the calculable derivative of Step 1,
//! docs/model.md §4.3) the jerk `xddd_d`. All derivatives here are analytic, never
//! numerical.
//!
//! * [`Sine`], [`MultiSine`] (up to [`MAX_SINES`] components, no allocation);
//! * [`SmoothMove`]: a point-to-point move whose acceleration rises and falls
//!   as half sine waves (peak `a_max`) to a cruise at `v_max`;
//! * [`SmoothSteps`]: the docs/model.md §6 smooth-step scenario (a first move, then
//!   moves alternating between two positions, each followed by a dwell);
//! * combinators: [`Offset`] (adds a position offset), [`Delayed`] (holds the
//!   start before a delay), [`Hold`] (holds the end after a duration),
//!   [`Constant`]; chain them with the provided methods of [`Trajectory`].
//!
//! Piecewise trajectories ([`SmoothMove`]) have a continuous position,
//! velocity and acceleration; their jerk jumps at the ends of the
//! acceleration pulses (it is exact inside each piece).

use crate::error::{check, Error};
use nalgebra::RealField;
use pneu_model::convert as c;

/// The reference at one instant: position and its first three derivatives.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Reference<T> {
    /// Position x_d, m.
    pub x: T,
    /// Velocity xd_d, m/s.
    pub xdot: T,
    /// Acceleration xdd_d, m/s^2.
    pub xddot: T,
    /// Jerk xddd_d, m/s^3.
    pub xdddot: T,
}

impl<T: RealField + Copy> Reference<T> {
    /// Standing still at `x`.
    pub fn hold(x: T) -> Self {
        Self {
            x,
            xdot: T::zero(),
            xddot: T::zero(),
            xdddot: T::zero(),
        }
    }

    /// `true` if the reference rests: velocity, acceleration and jerk are 0.
    pub fn is_rest(&self) -> bool {
        let zero = T::zero();
        self.xdot == zero && self.xddot == zero && self.xdddot == zero
    }

    /// `true` if all four values are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite()
            && self.xdot.is_finite()
            && self.xddot.is_finite()
            && self.xdddot.is_finite()
    }

    fn shifted(mut self, dx: T) -> Self {
        self.x += dx;
        self
    }

    fn plus(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            xdot: self.xdot + o.xdot,
            xddot: self.xddot + o.xddot,
            xdddot: self.xdddot + o.xdddot,
        }
    }

    fn negated_motion(self, base: T) -> Self {
        Self {
            x: base - (self.x - base),
            xdot: -self.xdot,
            xddot: -self.xddot,
            xdddot: -self.xdddot,
        }
    }
}

/// A reference trajectory: `x_d(t)` and its analytic derivatives.
pub trait Trajectory<T: RealField + Copy> {
    /// The reference at time `t` (s).
    fn at(&self, t: T) -> Reference<T>;

    /// This trajectory shifted by `offset` in position.
    fn offset(self, offset: T) -> Offset<Self, T>
    where
        Self: Sized,
    {
        Offset {
            inner: self,
            offset,
        }
    }

    /// This trajectory started `delay` seconds later, holding its start
    /// position (at rest) before.
    fn delayed(self, delay: T) -> Delayed<Self, T>
    where
        Self: Sized,
    {
        Delayed { inner: self, delay }
    }

    /// This trajectory until `duration`, then holding the position it had
    /// there (at rest).
    fn hold_after(self, duration: T) -> Hold<Self, T>
    where
        Self: Sized,
    {
        Hold {
            inner: self,
            duration,
        }
    }
}

impl<T: RealField + Copy, Tr: Trajectory<T> + ?Sized> Trajectory<T> for &Tr {
    fn at(&self, t: T) -> Reference<T> {
        (**self).at(t)
    }
}

/// A constant position.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Constant<T>(pub T);

impl<T: RealField + Copy> Trajectory<T> for Constant<T> {
    fn at(&self, _t: T) -> Reference<T> {
        Reference::hold(self.0)
    }
}

/// `offset + amplitude * sin(2 pi frequency_hz t + phase)`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Sine<T> {
    /// Amplitude, m.
    pub amplitude: T,
    /// Frequency, Hz.
    pub frequency_hz: T,
    /// Phase, rad.
    pub phase: T,
    /// Constant offset, m.
    pub offset: T,
}

impl<T: RealField + Copy> Sine<T> {
    /// `amplitude * sin(2 pi frequency_hz t)`.
    pub fn new(amplitude: T, frequency_hz: T) -> Self {
        Self {
            amplitude,
            frequency_hz,
            phase: T::zero(),
            offset: T::zero(),
        }
    }

    /// docs/model.md §6 "sine-0.25": 0.125 sin(2 pi 0.25 t).
    pub fn spec_025() -> Self {
        Self::new(c(0.125), c(0.25))
    }

    /// docs/model.md §6 "sine-0.5": 0.125 sin(2 pi 0.5 t).
    pub fn spec_05() -> Self {
        Self::new(c(0.125), c(0.5))
    }

    /// Check that every field is finite and the frequency not negative (a
    /// negative frequency is a unit or sign error: write the phase instead).
    pub fn validate(&self) -> Result<(), Error> {
        check::finite(self.amplitude, "amplitude")?;
        check::non_negative(self.frequency_hz, "frequency_hz")?;
        check::finite(self.phase, "phase")?;
        check::finite(self.offset, "offset")
    }
}

impl<T: RealField + Copy> Trajectory<T> for Sine<T> {
    fn at(&self, t: T) -> Reference<T> {
        let w = T::two_pi() * self.frequency_hz;
        let (s, co) = (w * t + self.phase).sin_cos();
        let a = self.amplitude;
        Reference {
            x: self.offset + a * s,
            xdot: a * w * co,
            xddot: -a * w * w * s,
            xdddot: -a * w * w * w * co,
        }
    }
}

/// Most components a [`MultiSine`] holds.
pub const MAX_SINES: usize = 8;

/// A sum of up to [`MAX_SINES`] sines (their offsets add up too).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MultiSine<T> {
    components: [Sine<T>; MAX_SINES],
    len: usize,
}

impl<T: RealField + Copy> MultiSine<T> {
    /// A sum of the given sines; more than [`MAX_SINES`] is
    /// `Error::OutOfRange("components")`, a non-finite field `NonFinite`.
    pub fn new(components: &[Sine<T>]) -> Result<Self, Error> {
        if components.len() > MAX_SINES {
            return Err(Error::OutOfRange("components"));
        }
        let mut m = Self {
            components: [Sine::new(T::zero(), T::zero()); MAX_SINES],
            len: 0,
        };
        for s in components {
            m.push(*s)?;
        }
        Ok(m)
    }

    /// Add one component (`Error::OutOfRange("components")` when full).
    pub fn push(&mut self, s: Sine<T>) -> Result<(), Error> {
        s.validate()?;
        let slot = self
            .components
            .get_mut(self.len)
            .ok_or(Error::OutOfRange("components"))?;
        *slot = s;
        self.len += 1;
        Ok(())
    }

    /// The components.
    pub fn components(&self) -> &[Sine<T>] {
        self.components.get(..self.len).unwrap_or(&[])
    }

    /// docs/model.md §6 "multisine": 0.05 sin(1.25 pi t) + 0.05 sin(pi t) +
    /// 0.05 sin(0.5 pi t) (period 8 s).
    pub fn spec() -> Self {
        let a: T = c(0.05);
        let mut m = Self {
            components: [Sine::new(T::zero(), T::zero()); MAX_SINES],
            len: 3,
        };
        m.components[0] = Sine::new(a, c(0.625));
        m.components[1] = Sine::new(a, c(0.5));
        m.components[2] = Sine::new(a, c(0.25));
        m
    }
}

impl<T: RealField + Copy> Trajectory<T> for MultiSine<T> {
    fn at(&self, t: T) -> Reference<T> {
        self.components()
            .iter()
            .fold(Reference::hold(T::zero()), |acc, s| acc.plus(s.at(t)))
    }
}

/// A smooth point-to-point move from `from` to `to`, starting at t = 0.
///
/// The acceleration is a half sine wave of peak `a_max` up to the cruise
/// speed `v_max` (the ramp lasts `pi v_max / (2 a_max)`), then the move
/// cruises and decelerates symmetrically. A move too short to reach `v_max`
/// peaks at `v_p = sqrt(2 a_max d / pi)` with no cruise. Before t = 0 it
/// rests at `from`, after its [`duration`](SmoothMove::duration) at `to`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SmoothMove<T> {
    from: T,
    to: T,
    /// Peak velocity reached (v_max, or less for a short move), m/s (>= 0).
    v_peak: T,
    /// Peak acceleration, m/s^2.
    a_max: T,
    /// Duration of one acceleration pulse, s.
    ramp: T,
    /// Cruise duration, s.
    cruise: T,
}

impl<T: RealField + Copy> SmoothMove<T> {
    /// A move from `from` to `to` with speed limit `v_max` and peak
    /// acceleration `a_max` (both > 0).
    pub fn new(from: T, to: T, v_max: T, a_max: T) -> Result<Self, Error> {
        check::finite(from, "from")?;
        check::finite(to, "to")?;
        check::positive(v_max, "v_max")?;
        check::positive(a_max, "a_max")?;
        let d = (to - from).abs();
        let half_pi = T::frac_pi_2();
        // Distance covered by the two ramps at full speed: pi v^2 / (2 a).
        let d_ramps = T::pi() * v_max * v_max / (a_max + a_max);
        let v_peak = if d >= d_ramps {
            v_max
        } else {
            (d * a_max / half_pi).sqrt()
        };
        let ramp = half_pi * v_peak / a_max;
        let cruise = if v_peak > T::zero() {
            ((d - v_peak * ramp) / v_peak).max(T::zero())
        } else {
            T::zero()
        };
        let m = Self {
            from,
            to,
            v_peak,
            a_max,
            ramp,
            cruise,
        };
        if m.ramp.is_finite() && m.cruise.is_finite() {
            Ok(m)
        } else {
            Err(Error::NonFinite("v_max"))
        }
    }

    /// Total duration of the move, s.
    pub fn duration(&self) -> T {
        self.ramp + self.ramp + self.cruise
    }

    /// Start position.
    pub fn from(&self) -> T {
        self.from
    }

    /// End position.
    pub fn to(&self) -> T {
        self.to
    }

    /// The peak velocity the move reaches (m/s, magnitude).
    pub fn peak_velocity(&self) -> T {
        self.v_peak
    }

    /// Duration of each acceleration pulse, s.
    pub fn ramp_duration(&self) -> T {
        self.ramp
    }

    /// The move in the positive direction from 0, as a distance profile.
    fn profile(&self, t: T) -> Reference<T> {
        let z = T::zero();
        let d = (self.to - self.from).abs();
        if !(self.ramp > z) || !(t > z) {
            return Reference::hold(z);
        }
        if t >= self.duration() {
            return Reference::hold(d);
        }
        let w = T::pi() / self.ramp;
        let a = self.a_max;
        // Ramp-up pulse covered from its start by tau: (pos, vel, acc, jerk).
        let pulse = |tau: T| {
            let (s, co) = (w * tau).sin_cos();
            let k = a / w;
            (k * (tau - s / w), k * (T::one() - co), a * s, a * w * co)
        };
        let d_ramp = self.v_peak * self.ramp * c(0.5);
        if t < self.ramp {
            let (x, v, acc, j) = pulse(t);
            Reference {
                x,
                xdot: v,
                xddot: acc,
                xdddot: j,
            }
        } else if t < self.ramp + self.cruise {
            Reference {
                x: d_ramp + self.v_peak * (t - self.ramp),
                xdot: self.v_peak,
                xddot: z,
                xdddot: z,
            }
        } else {
            let tau = t - self.ramp - self.cruise;
            let (x, v, acc, j) = pulse(tau);
            Reference {
                x: d_ramp + self.v_peak * self.cruise + self.v_peak * tau - x,
                xdot: self.v_peak - v,
                xddot: -acc,
                xdddot: -j,
            }
        }
    }
}

impl<T: RealField + Copy> Trajectory<T> for SmoothMove<T> {
    fn at(&self, t: T) -> Reference<T> {
        let p = self.profile(t).shifted(self.from);
        if self.to >= self.from {
            p
        } else {
            p.negated_motion(self.from)
        }
    }
}

/// The docs/model.md §6 smooth-step scenario, generalized: from `start` a
/// [`SmoothMove`] to `high`, then moves alternating `high -> low -> high ...`,
/// each move followed by a `dwell` at rest. Starts moving at t = 0 (wrap it
/// in [`Delayed`] for an initial rest).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SmoothSteps<T> {
    first: SmoothMove<T>,
    down: SmoothMove<T>,
    up: SmoothMove<T>,
    dwell: T,
}

impl<T: RealField + Copy> SmoothSteps<T> {
    /// Moves `start -> high`, then `high <-> low`, each with speed limit
    /// `v_max`, peak acceleration `a_max` and followed by `dwell` seconds
    /// at rest (`dwell >= 0`).
    pub fn new(start: T, high: T, low: T, v_max: T, a_max: T, dwell: T) -> Result<Self, Error> {
        check::non_negative(dwell, "dwell")?;
        let s = Self {
            first: SmoothMove::new(start, high, v_max, a_max)?,
            down: SmoothMove::new(high, low, v_max, a_max)?,
            up: SmoothMove::new(low, high, v_max, a_max)?,
            dwell,
        };
        if s.period() > T::zero() && s.period().is_finite() {
            Ok(s)
        } else {
            Err(Error::OutOfRange("low"))
        }
    }

    /// docs/model.md §6: from 0 to +0.1 m, then between +0.1 and -0.1 m, v_max =
    /// 0.3 m/s, a_max = 0.75 pi m/s^2 (0.2 s ramps), 2 s dwells.
    pub fn spec() -> Self {
        let h: T = c(0.1);
        let a_max = T::pi() * c(0.75);
        Self {
            first: SmoothMove::spec_like(T::zero(), h, a_max),
            down: SmoothMove::spec_like(h, -h, a_max),
            up: SmoothMove::spec_like(-h, h, a_max),
            dwell: c(2.0),
        }
    }

    /// Duration of one `high -> low -> high` cycle with its dwells, s.
    pub fn period(&self) -> T {
        self.down.duration() + self.up.duration() + self.dwell + self.dwell
    }

    /// The times at which each dwell ends, for the end-of-dwell metrics:
    /// the `k`-th dwell (k = 0 after the first move) ends at the returned
    /// time.
    pub fn dwell_end(&self, k: usize) -> T {
        let mut t = self.first.duration() + self.dwell;
        for i in 0..k {
            t += if i % 2 == 0 {
                self.down.duration()
            } else {
                self.up.duration()
            } + self.dwell;
        }
        t
    }
}

impl<T: RealField + Copy> SmoothMove<T> {
    /// The paper's preset construction (v_max = 0.3) without a fallible path.
    fn spec_like(from: T, to: T, a_max: T) -> Self {
        let v: T = c(0.3);
        let ramp = T::frac_pi_2() * v / a_max;
        let d = (to - from).abs();
        Self {
            from,
            to,
            v_peak: v,
            a_max,
            ramp,
            cruise: ((d - v * ramp) / v).max(T::zero()),
        }
    }
}

impl<T: RealField + Copy> Trajectory<T> for SmoothSteps<T> {
    fn at(&self, t: T) -> Reference<T> {
        let first_end = self.first.duration() + self.dwell;
        if !(t >= first_end) {
            return self.first.at(t);
        }
        let p = self.period();
        let tau = t - first_end;
        let tau = tau - (tau / p).floor() * p;
        let half = self.down.duration() + self.dwell;
        if tau < half {
            self.down.at(tau)
        } else {
            self.up.at(tau - half)
        }
    }
}

/// A trajectory shifted in position by `offset`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Offset<Tr, T> {
    /// The shifted trajectory.
    pub inner: Tr,
    /// Position offset, m.
    pub offset: T,
}

impl<T: RealField + Copy, Tr: Trajectory<T>> Trajectory<T> for Offset<Tr, T> {
    fn at(&self, t: T) -> Reference<T> {
        self.inner.at(t).shifted(self.offset)
    }
}

/// A trajectory started `delay` seconds late; before that it rests at its
/// start position `inner.at(0).x`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Delayed<Tr, T> {
    /// The delayed trajectory.
    pub inner: Tr,
    /// Delay, s.
    pub delay: T,
}

impl<T: RealField + Copy, Tr: Trajectory<T>> Trajectory<T> for Delayed<Tr, T> {
    fn at(&self, t: T) -> Reference<T> {
        if t < self.delay {
            Reference::hold(self.inner.at(T::zero()).x)
        } else {
            self.inner.at(t - self.delay)
        }
    }
}

/// A trajectory followed until `duration`; after that it rests at the
/// position it had there.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Hold<Tr, T> {
    /// The held trajectory.
    pub inner: Tr,
    /// Time after which the position is held, s.
    pub duration: T,
}

impl<T: RealField + Copy, Tr: Trajectory<T>> Trajectory<T> for Hold<Tr, T> {
    fn at(&self, t: T) -> Reference<T> {
        if t > self.duration {
            Reference::hold(self.inner.at(self.duration).x)
        } else {
            self.inner.at(t)
        }
    }
}

/// A [`MultiSine`] is written as the list of its components (at most
/// [`MAX_SINES`]) and read through [`MultiSine::new`] (validated).
#[cfg(feature = "serde")]
mod serde_impl {
    use super::{MultiSine, Sine, MAX_SINES};
    use core::fmt;
    use core::marker::PhantomData;
    use nalgebra::RealField;
    use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
    use serde::ser::{Serialize, Serializer};

    impl<T: RealField + Copy + Serialize> Serialize for MultiSine<T> {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            serializer.collect_seq(self.components())
        }
    }

    struct SinesVisitor<T>(PhantomData<T>);

    impl<'de, T: RealField + Copy + Deserialize<'de>> Visitor<'de> for SinesVisitor<T> {
        type Value = MultiSine<T>;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "a list of at most {MAX_SINES} sines")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut m = MultiSine::new(&[]).map_err(de::Error::custom)?;
            let mut n = 0usize;
            while let Some(s) = seq.next_element::<Sine<T>>()? {
                n += 1;
                if n > MAX_SINES {
                    while seq.next_element::<IgnoredAny>()?.is_some() {
                        n += 1;
                    }
                    return Err(de::Error::invalid_length(n, &self));
                }
                m.push(s).map_err(de::Error::custom)?;
            }
            Ok(m)
        }
    }

    impl<'de, T: RealField + Copy + Deserialize<'de>> Deserialize<'de> for MultiSine<T> {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            deserializer.deserialize_seq(SinesVisitor(PhantomData))
        }
    }
}
