//! Reference trajectories as data: every trajectory a scenario (a file, the
//! CLI, Python) can name, evaluated in Rust.
//!
//! In a scenario file a reference is a table with a `kind`:
//!
//! | kind | fields (SI units) |
//! |---|---|
//! | `sine` | `amplitude` m, `frequency_hz` Hz, `phase` rad (0), `offset` m (0) |
//! | `multisine` | `components`: a list of sines (up to 8) |
//! | `smooth_steps` | `start`, `high`, `low` m, `v_max` m/s, `a_max` m/s^2, `dwell` s |
//! | `smooth_move` | `from`, `to` m, `v_max` m/s, `a_max` m/s^2 |
//! | `constant` | `x` m |
//! | `samples` | `ts` s, `x` m (list); optional `xdot`, `xddot`, `xdddot` (lists of the same length; missing ones by second-order finite differences) |
//! | `offset` | `inner` (a reference), `offset` m |
//! | `delayed` | `inner`, `delay` s |
//! | `hold` | `inner`, `after` s (holds the position reached then) |

use diarc::trajectory::{
    Constant, Delayed, Hold, MultiSine, Offset, Sine, SmoothMove, SmoothSteps, Trajectory,
};
use diarc::Reference;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Sampled reference: x_d and its derivatives at t = k ts (linear
/// interpolation between samples; the last position held after them).
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// Sample spacing, s.
    pub ts: f64,
    /// x, xdot, xddot, xdddot per sample.
    pub v: [Vec<f64>; 4],
}

impl Samples {
    /// From x samples and optional derivatives (missing ones by
    /// [`gradient`]); errors name the field.
    pub fn new(ts: f64, x: Vec<f64>, derivs: [Option<Vec<f64>>; 3]) -> Result<Self, String> {
        if !(ts > 0.0 && ts.is_finite()) {
            return Err(format!("ts must be positive and finite, got {ts}"));
        }
        if x.is_empty() {
            return Err("x: the reference needs at least one sample".into());
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!("x: sample {i} is not finite"));
        }
        let names = ["xdot", "xddot", "xdddot"];
        let mut cols: [Vec<f64>; 4] = [x, vec![], vec![], vec![]];
        for (i, d) in derivs.into_iter().enumerate() {
            cols[i + 1] = match d {
                Some(v) => {
                    if v.len() != cols[0].len() {
                        return Err(format!(
                            "{}: expected {} samples (as many as x), got {}",
                            names[i],
                            cols[0].len(),
                            v.len()
                        ));
                    }
                    if let Some(k) = v.iter().position(|v| !v.is_finite()) {
                        return Err(format!("{}: sample {k} is not finite", names[i]));
                    }
                    v
                }
                None => gradient(&cols[i], ts),
            };
        }
        Ok(Samples { ts, v: cols })
    }

    fn at(&self, t: f64) -> Reference<f64> {
        let n = self.v[0].len();
        let get = |k: usize| Reference {
            x: self.v[0][k],
            xdot: self.v[1][k],
            xddot: self.v[2][k],
            xdddot: self.v[3][k],
        };
        if n == 0 || t.is_nan() {
            return Reference::hold(f64::NAN);
        }
        let pos = t / self.ts;
        if !(pos > 0.0) {
            return get(0);
        }
        let k = pos.round();
        if (pos - k).abs() <= 1e-9 * pos.max(1.0) {
            let k = k as usize;
            return if k < n {
                get(k)
            } else {
                Reference::hold(self.v[0][n - 1])
            };
        }
        let k0 = pos.floor() as usize;
        if k0 + 1 >= n {
            return Reference::hold(self.v[0][n - 1]);
        }
        let w = pos - k0 as f64;
        let lerp = |c: &Vec<f64>| c[k0] + (c[k0 + 1] - c[k0]) * w;
        Reference {
            x: lerp(&self.v[0]),
            xdot: lerp(&self.v[1]),
            xddot: lerp(&self.v[2]),
            xdddot: lerp(&self.v[3]),
        }
    }

    /// Duration covered by the samples, s.
    pub fn duration(&self) -> f64 {
        self.v[0].len() as f64 * self.ts
    }
}

/// Second-order numerical derivative (central inside, one-sided second
/// order at the ends; `numpy.gradient(v, h, edge_order=2)`).
pub fn gradient(v: &[f64], h: f64) -> Vec<f64> {
    let n = v.len();
    match n {
        0 => vec![],
        1 => vec![0.0],
        2 => {
            let d = (v[1] - v[0]) / h;
            vec![d, d]
        }
        _ => {
            let mut d = vec![0.0; n];
            for k in 1..n - 1 {
                d[k] = (v[k + 1] - v[k - 1]) / (2.0 * h);
            }
            d[0] = (-3.0 * v[0] + 4.0 * v[1] - v[2]) / (2.0 * h);
            d[n - 1] = (3.0 * v[n - 1] - 4.0 * v[n - 2] + v[n - 3]) / (2.0 * h);
            d
        }
    }
}

/// The parameters of [`SmoothSteps::new`], kept for describing and saving.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepsParams {
    /// Start position, m.
    pub start: f64,
    /// Upper position, m.
    pub high: f64,
    /// Lower position, m.
    pub low: f64,
    /// Speed limit, m/s.
    pub v_max: f64,
    /// Peak acceleration, m/s^2.
    pub a_max: f64,
    /// Rest after each move, s.
    pub dwell: f64,
}

impl StepsParams {
    /// The paper's smooth steps: 0 -> 0.1 m, then +-0.1 m at 0.3 m/s,
    /// 0.75 pi m/s^2, 2 s dwells.
    pub fn paper() -> Self {
        Self {
            start: 0.0,
            high: 0.1,
            low: -0.1,
            v_max: 0.3,
            a_max: 0.75 * std::f64::consts::PI,
            dwell: 2.0,
        }
    }
}

/// The parameters of [`SmoothMove::new`].
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveParams {
    /// Start, m.
    pub from: f64,
    /// End, m.
    pub to: f64,
    /// Speed limit, m/s.
    pub v_max: f64,
    /// Peak acceleration, m/s^2.
    pub a_max: f64,
}

/// One sine in a file: `offset + amplitude sin(2 pi frequency_hz t + phase)`.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineParams {
    /// Amplitude, m.
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Phase, rad.
    #[serde(default)]
    pub phase: f64,
    /// Offset, m.
    #[serde(default)]
    pub offset: f64,
}

impl From<Sine<f64>> for SineParams {
    fn from(s: Sine<f64>) -> Self {
        Self {
            amplitude: s.amplitude,
            frequency_hz: s.frequency_hz,
            phase: s.phase,
            offset: s.offset,
        }
    }
}

impl From<SineParams> for Sine<f64> {
    fn from(s: SineParams) -> Self {
        Sine {
            amplitude: s.amplitude,
            frequency_hz: s.frequency_hz,
            phase: s.phase,
            offset: s.offset,
        }
    }
}

/// Any reference the package evaluates in Rust (validated).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "TrajSpec", try_from = "TrajSpec")]
pub enum Traj {
    /// One sine.
    Sine(Sine<f64>),
    /// A sum of sines.
    MultiSine(MultiSine<f64>),
    /// Smooth steps with dwells.
    SmoothSteps(SmoothSteps<f64>, StepsParams),
    /// One smooth move.
    SmoothMove(SmoothMove<f64>, MoveParams),
    /// A constant position.
    Constant(f64),
    /// Samples.
    Samples(Arc<Samples>),
    /// Shifted in position.
    Offset(Box<Traj>, f64),
    /// Started late.
    Delayed(Box<Traj>, f64),
    /// Held after a time.
    Hold(Box<Traj>, f64),
}

/// The file form of [`Traj`] (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajSpec {
    /// One sine.
    Sine {
        /// Amplitude, m.
        amplitude: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
        /// Offset, m.
        #[serde(default)]
        offset: f64,
    },
    /// A sum of sines.
    Multisine {
        /// The sines.
        components: Vec<SineParams>,
    },
    /// Smooth steps.
    SmoothSteps(StepsParams),
    /// One smooth move.
    SmoothMove(MoveParams),
    /// A constant position.
    Constant {
        /// Position, m.
        x: f64,
    },
    /// Samples.
    Samples {
        /// Spacing, s.
        ts: f64,
        /// Positions, m.
        x: Vec<f64>,
        /// Velocities, m/s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        xdot: Option<Vec<f64>>,
        /// Accelerations, m/s^2.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        xddot: Option<Vec<f64>>,
        /// Jerks, m/s^3.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        xdddot: Option<Vec<f64>>,
    },
    /// Shifted.
    Offset {
        /// The shifted reference.
        inner: Box<TrajSpec>,
        /// Shift, m.
        offset: f64,
    },
    /// Started late.
    Delayed {
        /// The delayed reference.
        inner: Box<TrajSpec>,
        /// Delay, s.
        delay: f64,
    },
    /// Held after a time.
    Hold {
        /// The held reference.
        inner: Box<TrajSpec>,
        /// Hold from, s.
        after: f64,
    },
}

impl From<Traj> for TrajSpec {
    fn from(t: Traj) -> Self {
        match t {
            Traj::Sine(s) => TrajSpec::Sine {
                amplitude: s.amplitude,
                frequency_hz: s.frequency_hz,
                phase: s.phase,
                offset: s.offset,
            },
            Traj::MultiSine(m) => TrajSpec::Multisine {
                components: m.components().iter().map(|s| (*s).into()).collect(),
            },
            Traj::SmoothSteps(_, p) => TrajSpec::SmoothSteps(p),
            Traj::SmoothMove(_, p) => TrajSpec::SmoothMove(p),
            Traj::Constant(x) => TrajSpec::Constant { x },
            Traj::Samples(s) => TrajSpec::Samples {
                ts: s.ts,
                x: s.v[0].clone(),
                xdot: Some(s.v[1].clone()),
                xddot: Some(s.v[2].clone()),
                xdddot: Some(s.v[3].clone()),
            },
            Traj::Offset(i, o) => TrajSpec::Offset {
                inner: Box::new((*i).into()),
                offset: o,
            },
            Traj::Delayed(i, d) => TrajSpec::Delayed {
                inner: Box::new((*i).into()),
                delay: d,
            },
            Traj::Hold(i, d) => TrajSpec::Hold {
                inner: Box::new((*i).into()),
                after: d,
            },
        }
    }
}

fn finite(v: f64, name: &str) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} must be finite, got {v}"))
    }
}

fn non_negative(v: f64, name: &str) -> Result<f64, String> {
    if v >= 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} must be >= 0 and finite, got {v}"))
    }
}

impl TryFrom<TrajSpec> for Traj {
    type Error = String;
    fn try_from(s: TrajSpec) -> Result<Self, String> {
        Ok(match s {
            TrajSpec::Sine {
                amplitude,
                frequency_hz,
                phase,
                offset,
            } => Traj::sine(Sine {
                amplitude,
                frequency_hz,
                phase,
                offset,
            })?,
            TrajSpec::Multisine { components } => {
                let v: Vec<Sine<f64>> = components.into_iter().map(Into::into).collect();
                Traj::MultiSine(MultiSine::new(&v).map_err(|e| format!("multisine: {e}"))?)
            }
            TrajSpec::SmoothSteps(p) => Traj::smooth_steps(p)?,
            TrajSpec::SmoothMove(p) => Traj::SmoothMove(
                SmoothMove::new(p.from, p.to, p.v_max, p.a_max)
                    .map_err(|e| format!("smooth_move: {e}"))?,
                p,
            ),
            TrajSpec::Constant { x } => Traj::Constant(finite(x, "constant: x")?),
            TrajSpec::Samples {
                ts,
                x,
                xdot,
                xddot,
                xdddot,
            } => Traj::Samples(Arc::new(
                Samples::new(ts, x, [xdot, xddot, xdddot]).map_err(|e| format!("samples: {e}"))?,
            )),
            TrajSpec::Offset { inner, offset } => Traj::Offset(
                Box::new(Traj::try_from(*inner)?),
                finite(offset, "offset: offset")?,
            ),
            TrajSpec::Delayed { inner, delay } => Traj::Delayed(
                Box::new(Traj::try_from(*inner)?),
                non_negative(delay, "delayed: delay")?,
            ),
            TrajSpec::Hold { inner, after } => Traj::Hold(
                Box::new(Traj::try_from(*inner)?),
                non_negative(after, "hold: after")?,
            ),
        })
    }
}

impl Traj {
    /// One sine, validated (amplitude finite, frequency > 0 ...).
    pub fn sine(s: Sine<f64>) -> Result<Self, String> {
        s.validate().map_err(|e| format!("sine: {e}"))?;
        Ok(Traj::Sine(s))
    }

    /// Smooth steps; the paper's parameters give exactly
    /// [`SmoothSteps::spec`].
    pub fn smooth_steps(p: StepsParams) -> Result<Self, String> {
        if p == StepsParams::paper() {
            return Ok(Traj::SmoothSteps(SmoothSteps::spec(), p));
        }
        let s = SmoothSteps::new(p.start, p.high, p.low, p.v_max, p.a_max, p.dwell)
            .map_err(|e| format!("smooth_steps: {e}"))?;
        Ok(Traj::SmoothSteps(s, p))
    }

    /// A short description (`sine(amplitude=0.125, ...)`).
    pub fn describe(&self) -> String {
        match self {
            Traj::Sine(s) => format!(
                "sine(amplitude={:?}, frequency_hz={:?}, phase={:?}, offset={:?})",
                s.amplitude, s.frequency_hz, s.phase, s.offset
            ),
            Traj::MultiSine(m) => format!("multisine({} components)", m.components().len()),
            Traj::SmoothSteps(_, p) => format!(
                "smooth_steps(start={:?}, high={:?}, low={:?}, v_max={:?}, a_max={:?}, dwell={:?})",
                p.start, p.high, p.low, p.v_max, p.a_max, p.dwell
            ),
            Traj::SmoothMove(_, p) => format!(
                "smooth_move(start={:?}, end={:?}, v_max={:?}, a_max={:?})",
                p.from, p.to, p.v_max, p.a_max
            ),
            Traj::Constant(x) => format!("constant({x:?})"),
            Traj::Samples(s) => format!("samples(n={}, ts={:?})", s.v[0].len(), s.ts),
            Traj::Offset(i, o) => format!("{}.offset({o:?})", i.describe()),
            Traj::Delayed(i, d) => format!("{}.delayed({d:?})", i.describe()),
            Traj::Hold(i, d) => format!("{}.hold_after({d:?})", i.describe()),
        }
    }

    /// The natural length of a sampled reference.
    pub fn sampled_duration(&self) -> Option<f64> {
        match self {
            Traj::Samples(s) => Some(s.duration()),
            Traj::Offset(i, _) => i.sampled_duration(),
            _ => None,
        }
    }

    /// The largest |x_d| over `[0, duration]`, sampled every `ts` (for the
    /// stroke check).
    pub fn max_abs_position(&self, duration: f64, ts: f64) -> f64 {
        let n = (duration / ts).round().max(0.0) as usize;
        (0..n)
            .map(|k| self.at(k as f64 * ts).x.abs())
            .fold(0.0, f64::max)
    }
}

impl Trajectory<f64> for Traj {
    fn at(&self, t: f64) -> Reference<f64> {
        match self {
            Traj::Sine(s) => s.at(t),
            Traj::MultiSine(s) => s.at(t),
            Traj::SmoothSteps(s, _) => s.at(t),
            Traj::SmoothMove(s, _) => s.at(t),
            Traj::Constant(x) => Constant(*x).at(t),
            Traj::Samples(s) => s.at(t),
            Traj::Offset(inner, o) => Offset {
                inner: inner.as_ref(),
                offset: *o,
            }
            .at(t),
            Traj::Delayed(inner, d) => Delayed {
                inner: inner.as_ref(),
                delay: *d,
            }
            .at(t),
            Traj::Hold(inner, d) => Hold {
                inner: inner.as_ref(),
                duration: *d,
            }
            .at(t),
        }
    }
}
