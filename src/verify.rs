//! Verification on the axis: candidate configurations run the machine's
//! motions on the rig itself, through its measurement / command interface
//! ([`AxisIo`]), and are compared by the tuning objective (step 5 of
//! [`crate::commission`]).
//!
//! The tuner judges a configuration on simulated rigs around the identified
//! one. The rig can disagree with all of them where the identification does
//! not resolve it (the shape of the valve table away from its null, the
//! friction's velocity dependence, a second delay). A commissioning
//! engineer therefore runs the commissioned gains on the machine before
//! handing it over, and falls back to the defaults when they do worse;
//! [`verify`] is that run.
//!
//! **What runs.** Each candidate, in turn, runs each scenario with a fresh
//! controller: first an approach from where the pistons are (the mean of
//! the two positions) to the motion's start (a quintic at rest at both
//! ends, at most 0.1 m/s and at least 1 s, then 0.5 s holding), then the
//! motion from t = 0. The metrics are the motion's, after its settling
//! window. Only motions are allowed:
//! a scenario with loads, truth changes, a measurement delay or sensor
//! faults is refused by name, since a real rig cannot be told to have them.
//!
//! **What is measured.** Only what a real rig gives: the measured positions
//! (the tracking errors are `x_measured - x_d`, so they include the sensor
//! noise and delay) and the commands. The metrics are the closed loop's
//! ([`pneu_sim::metrics::MetricsCore`], [`crate::metrics::from_summary`]);
//! the air is not measured and is 0 in the objective.
//!
//! **Safety.** Every period, before the command is sent, every position
//! must be inside `+-window` of mid-stroke and every tracking error below
//! `max_error` (during the approach: `max_error` plus the axis's offset
//! from the mean when it started; during the motion's settling window:
//! `max_error` plus how far the reference has gone since t = 0, since a
//! motion starts with a jump in speed), and the measurement must be
//! finite. Otherwise every valve
//! is centred (its null, which locks the air in the chambers and brakes the
//! pistons) for 100 ms, the run stops, and it scores as diverged
//! ([`crate::tune::DIVERGED_PENALTY`]). A run that completes is followed by
//! 100 ms centred as well.

use crate::axis_io::{AxisIo, IoError};
use crate::controllers::ControllerConfig;
use crate::metrics::{from_summary, Metrics, SETTLE};
use crate::scenario::Scenario;
use crate::tune::Weights;
use diarc::trajectory::Trajectory;
use diarc::{Reference, SyncController};
use nalgebra::SVector;
use pneu_model::{Measurement, RigConfig};
use pneu_sim::metrics::{dwell_window_len, MetricsCore, MetricsSetup};

/// What the verification runs, and its safety bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyOptions {
    /// The motions (scenario presets without loads, delays or faults).
    pub scenarios: Vec<Scenario>,
    /// Half width of the stroke window around mid-stroke, m.
    pub window: f64,
    /// Largest tracking error of any axis, m.
    pub max_error: f64,
    /// Settling window of the metrics, s.
    pub settle: f64,
    /// How much larger (relative) the candidate's mean L2\[sigma\] may be
    /// than the reference's for it to be kept ([`prefer`]).
    pub sync_tolerance: f64,
    /// How much larger (absolute, a fraction of the periods) its mean
    /// at-limit fraction may be.
    pub at_limit_tolerance: f64,
}

impl Default for VerifyOptions {
    /// The tuning's motions (sine-0.25, sine-0.5, multisine: 68 s per
    /// candidate), a window of +-0.2 m (the presets' strokes are 0.5 m,
    /// their motions +-0.125 m), 20 mm of tracking error, the metrics'
    /// settling window; a candidate is kept over the reference with at most
    /// 10 % more L2\[sigma\] and 1 % more of the periods at a limit (about
    /// the spread of one run's figures over noise seeds).
    fn default() -> Self {
        Self {
            scenarios: ["sine-0.25", "sine-0.5", "multisine"]
                .iter()
                .filter_map(|n| Scenario::preset(n))
                .collect(),
            window: 0.2,
            max_error: 0.02,
            settle: SETTLE,
            sync_tolerance: 0.1,
            at_limit_tolerance: 0.01,
        }
    }
}

impl VerifyOptions {
    /// Check the options against the rig's stroke. Errors name the field.
    pub fn validate(&self, half_stroke: f64) -> Result<(), String> {
        if self.scenarios.is_empty() {
            return Err("verify.scenarios: at least one motion is needed".into());
        }
        for s in &self.scenarios {
            if !(s.loads.is_empty()
                && s.truth.is_empty()
                && s.faults.is_empty()
                && s.delay == Default::default())
            {
                return Err(format!(
                    "verify.scenarios: {} has loads, truth changes, a delay or sensor faults; a verification on the rig runs motions only",
                    s.name
                ));
            }
        }
        if !(self.window.is_finite() && self.window > 0.0 && self.window < half_stroke) {
            return Err(format!(
                "verify.window: must be in (0, {half_stroke}) m (half the stroke), got {}",
                self.window
            ));
        }
        if !(self.max_error.is_finite() && self.max_error > 0.0) {
            return Err(format!(
                "verify.max_error: must be > 0 m, got {}",
                self.max_error
            ));
        }
        if !(self.sync_tolerance.is_finite() && self.sync_tolerance >= 0.0) {
            return Err(format!(
                "verify.sync_tolerance: must be >= 0, got {}",
                self.sync_tolerance
            ));
        }
        if !(self.at_limit_tolerance.is_finite() && (0.0..=1.0).contains(&self.at_limit_tolerance))
        {
            return Err(format!(
                "verify.at_limit_tolerance: must be in [0, 1], got {}",
                self.at_limit_tolerance
            ));
        }
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            return Err(format!(
                "verify.settle: must be >= 0 s, got {}",
                self.settle
            ));
        }
        Ok(())
    }
}

/// One motion of one candidate on the rig.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VerifyRun {
    /// Scenario name.
    pub scenario: String,
    /// Why the safety layer stopped it (None: it completed).
    pub stopped: Option<String>,
    /// The metrics of a completed run (errors from the measured positions;
    /// no air).
    pub metrics: Option<Metrics>,
    /// Its score ([`Weights::score`]).
    pub score: f64,
}

/// One candidate's verification.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Verified {
    /// Its name in the report.
    pub label: String,
    /// The mean score of its runs.
    pub objective: f64,
    /// Its runs, in the order of [`VerifyOptions::scenarios`].
    pub runs: Vec<VerifyRun>,
}

/// The move to a motion's start before it runs: a quintic from `from` to
/// `to` (at rest at both ends, at most 0.1 m/s, at least 1 s), then 0.5 s
/// at `to`.
struct Approach {
    from: f64,
    to: f64,
    time: f64,
}

impl Approach {
    const HOLD: f64 = 0.5;

    fn new(from: f64, to: f64) -> Self {
        // The quintic's peak speed is 1.875 distance / time.
        let time = (1.875 * (to - from).abs() / 0.1).max(1.0);
        Self { from, to, time }
    }

    fn duration(&self) -> f64 {
        self.time + Self::HOLD
    }

    fn at(&self, t: f64) -> Reference<f64> {
        if t >= self.time {
            return Reference::hold(self.to);
        }
        let (d, big_t) = (self.to - self.from, self.time);
        let s = t / big_t;
        let (s2, s3) = (s * s, s * s * s);
        Reference {
            x: self.from + d * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2),
            xdot: d * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / big_t,
            xddot: d * (60.0 * s - 180.0 * s2 + 120.0 * s3) / (big_t * big_t),
            xdddot: d * (60.0 - 360.0 * s + 360.0 * s2) / (big_t * big_t * big_t),
        }
    }
}

/// Why the safety layer stops at measurement `m` with tracking errors
/// `e` (None: go on): a measurement not finite, a position outside
/// `+-window`, an error above its `bound`.
fn unsafe_reading(
    m: &Measurement<f64, 2>,
    e: &SVector<f64, 2>,
    bound: &SVector<f64, 2>,
    window: f64,
) -> Option<String> {
    (0..2).find_map(|i| {
        if !(m.x[i].is_finite() && m.pa[i].is_finite() && m.pb[i].is_finite()) {
            Some(format!("axis {}: a measurement is not finite", i + 1))
        } else if m.x[i].abs() > window {
            Some(format!(
                "axis {}: position {:.1} mm left the stroke window +-{:.1} mm",
                i + 1,
                m.x[i] * 1e3,
                window * 1e3
            ))
        } else if !(e[i].abs() <= bound[i]) {
            Some(format!(
                "axis {}: tracking error {:.1} mm above {:.1} mm",
                i + 1,
                e[i] * 1e3,
                bound[i] * 1e3
            ))
        } else {
            None
        }
    })
}

impl Verified {
    /// The means over its runs of L2\[sigma\] (mm) and of the at-limit
    /// fraction; None if a run was stopped.
    pub fn means(&self) -> Option<(f64, f64)> {
        let m: Vec<&Metrics> = self
            .runs
            .iter()
            .map(|r| r.metrics.as_ref())
            .collect::<Option<_>>()?;
        let n = m.len().max(1) as f64;
        Some((
            m.iter().map(|x| x.l2_sigma).sum::<f64>() / n,
            m.iter().map(|x| x.valve.at_limit_fraction).sum::<f64>() / n,
        ))
    }
}

/// Whether `candidate` should replace `reference` after both were
/// verified on the rig: every run of the candidate completed, and either
/// one of the reference's was stopped, or the candidate
///
/// * synchronises no worse and uses the valve no more on every motion,
///   within the tolerances: L2\[sigma\] at most `1 + sync_tolerance`
///   times the reference's on the same motion, at-limit fraction at most
///   `at_limit_tolerance` above it;
/// * and has the lower objective, or is strictly better in both means
///   over the motions.
///
/// A better objective alone is not enough (it also weighs accuracy and
/// single-run peaks, which are chaotic under stick-slip): what replaces
/// the reference must not synchronise worse or wear the valve more, on any
/// of the motions (a better mean can hide a motion that got worse).
pub fn prefer(candidate: &Verified, reference: &Verified, opts: &VerifyOptions) -> bool {
    match (candidate.means(), reference.means()) {
        (None, _) => false,
        (Some(_), None) => true,
        (Some((s_c, l_c)), Some((s_r, l_r))) => {
            let each_no_worse = candidate.runs.len() == reference.runs.len()
                && candidate.runs.iter().zip(&reference.runs).all(|(c, r)| {
                    match (c.metrics.as_ref(), r.metrics.as_ref()) {
                        (Some(c), Some(r)) => {
                            c.l2_sigma <= (1.0 + opts.sync_tolerance) * r.l2_sigma
                                && c.valve.at_limit_fraction
                                    <= r.valve.at_limit_fraction + opts.at_limit_tolerance
                        }
                        _ => false,
                    }
                });
            let better = candidate.objective < reference.objective || (s_c < s_r && l_c < l_r);
            each_no_worse && better
        }
    }
}

/// Centre every valve for 100 ms (I/O errors ignored: it is the reaction
/// to one).
fn brake<IO: AxisIo<2> + ?Sized>(io: &mut IO, centre: &SVector<f64, 2>) {
    let n = (0.1 / io.ts()).round().max(1.0) as usize;
    for _ in 0..n {
        let _ = io.measure();
        let _ = io.apply(centre);
    }
}

/// Run every candidate on every motion of `opts` through `io` (see the
/// module docs); `centre` is the valves' null per axis (V), `datasheet`
/// gives the period, the stroke and the command range. An I/O error ends
/// the verification (after braking); a bad option or configuration is an
/// error naming it.
pub fn verify<IO: AxisIo<2> + ?Sized>(
    io: &mut IO,
    datasheet: &RigConfig<f64, 2>,
    centre: &SVector<f64, 2>,
    candidates: &[(String, ControllerConfig<2>)],
    weights: &Weights,
    opts: &VerifyOptions,
) -> Result<Vec<Verified>, String> {
    opts.validate(datasheet.model.cylinder.half_stroke())?;
    let ts = io.ts();
    let valve = datasheet.model.valve;
    let mut out = Vec::with_capacity(candidates.len());
    for (label, cfg) in candidates {
        let mut runs = Vec::with_capacity(opts.scenarios.len());
        for sc in &opts.scenarios {
            let mut ctrl = cfg.clone().with_ts(ts).build()?;
            let setup = MetricsSetup {
                ts,
                settle: opts.settle,
                load_window: None,
                u_min: valve.command_min,
                u_max: valve.command_max,
            };
            let mut window = vec![0.0; dwell_window_len(ts)];
            let mut core = MetricsCore::<f64, 2>::new(setup, &mut window);
            let n = (sc.duration / ts).round() as usize;
            let io_error = |e: IoError| format!("verification of {label} on {}: {e}", sc.name);
            // The approach: from where the pistons are to the motion's
            // start, with the candidate itself.
            let first = io.measure().map_err(io_error)?;
            let from = 0.5 * (first.x[0] + first.x[1]);
            let start = sc.reference.at(0.0);
            let approach = Approach::new(if from.is_finite() { from } else { 0.0 }, start.x);
            let n_approach = (approach.duration() / ts).round() as usize;
            let offset = first.x.add_scalar(-approach.from).abs();
            let mut measured = Some(first);
            let mut stopped = None;
            for k in 0..n_approach + n {
                let m = match measured.take().map_or_else(|| io.measure(), Ok) {
                    Ok(m) => m,
                    Err(e) => {
                        brake(io, centre);
                        return Err(io_error(e));
                    }
                };
                // t < 0 during the approach; the motion starts at t = 0.
                let t = (k as f64 - n_approach as f64) * ts;
                let r = if k < n_approach {
                    approach.at(k as f64 * ts)
                } else {
                    sc.reference.at(t)
                };
                let e = m.x.add_scalar(-r.x);
                // During the approach each axis may start away from the
                // common reference by its initial offset.
                // During the settling window the bound grows by how far the
                // reference has gone since t = 0: a piston that starts
                // late is not stopped (the stroke window still catches one
                // that runs away).
                let bound = if k < n_approach {
                    offset.add_scalar(opts.max_error)
                } else if t < opts.settle {
                    SVector::repeat(opts.max_error + (r.x - start.x).abs())
                } else {
                    SVector::repeat(opts.max_error)
                };
                if let Some(why) = unsafe_reading(&m, &e, &bound, opts.window) {
                    stopped = Some(format!("t = {t:.3} s: {why} (valves centred)"));
                    break;
                }
                let u = ctrl.step(&m, &r);
                if k >= n_approach {
                    core.push(k - n_approach, r.xdot, &e, &u, 0.0);
                }
                if let Err(e) = io.apply(&u) {
                    brake(io, centre);
                    return Err(io_error(e));
                }
            }
            brake(io, centre);
            let metrics = stopped
                .is_none()
                .then(|| from_summary(&core.summary(), opts.settle));
            let score = weights.score(metrics.as_ref());
            runs.push(VerifyRun {
                scenario: sc.name.clone(),
                stopped,
                metrics,
                score,
            });
        }
        let objective = runs.iter().map(|r| r.score).sum::<f64>() / runs.len().max(1) as f64;
        out.push(Verified {
            label: label.clone(),
            objective,
            runs,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axis_io::SimulatedRig;
    use crate::controllers::ControllerKind;
    use diarc::pid::PidConfig;

    #[test]
    fn options_name_the_field() {
        let half = 0.25;
        assert!(VerifyOptions::default().validate(half).is_ok());
        let bad = |o: VerifyOptions| o.validate(half).unwrap_err();
        let d = VerifyOptions::default;
        assert!(bad(VerifyOptions { window: 0.3, ..d() }).starts_with("verify.window"));
        assert!(bad(VerifyOptions {
            max_error: f64::NAN,
            ..d()
        })
        .starts_with("verify.max_error"));
        let e = bad(VerifyOptions {
            scenarios: vec![Scenario::preset("disturbance").unwrap()],
            ..d()
        });
        assert!(
            e.starts_with("verify.scenarios") && e.contains("disturbance"),
            "{e}"
        );
        assert!(bad(VerifyOptions {
            scenarios: Vec::new(),
            ..d()
        })
        .starts_with("verify.scenarios"));
    }

    /// `prefer` asks every motion to be no worse, not only the means.
    #[test]
    fn prefer_asks_every_motion_to_be_no_worse() {
        let mut sc = Scenario::preset("sine-0.25").unwrap();
        sc.duration = 3.0;
        sc.settle = 1.0;
        let run = crate::runner::run(&crate::runner::RunOptions::new(
            sc,
            ControllerKind::DiarcRobust,
        ));
        let m = run.metrics.unwrap();
        let with = |objective: f64, sigma: [f64; 2], at_limit: [f64; 2]| Verified {
            label: "candidate".into(),
            objective,
            runs: (0..2)
                .map(|i| {
                    let mut x = m.clone();
                    x.l2_sigma = sigma[i];
                    x.valve.at_limit_fraction = at_limit[i];
                    VerifyRun {
                        scenario: format!("motion {i}"),
                        stopped: None,
                        metrics: Some(x),
                        score: 0.0,
                    }
                })
                .collect(),
        };
        let opts = VerifyOptions::default();
        let reference = with(2.0, [0.20, 0.30], [0.05, 0.05]);
        for (objective, sigma, at_limit, preferred, case) in [
            (
                1.0,
                [0.24, 0.10],
                [0.01, 0.01],
                false,
                "one motion 20 % worse",
            ),
            (
                1.0,
                [0.21, 0.25],
                [0.01, 0.01],
                true,
                "within 10 % on every motion",
            ),
            (
                1.0,
                [0.18, 0.25],
                [0.07, 0.01],
                false,
                "2 points more at a limit",
            ),
            (
                3.0,
                [0.19, 0.29],
                [0.01, 0.01],
                true,
                "better in both means",
            ),
        ] {
            let c = with(objective, sigma, at_limit);
            assert_eq!(prefer(&c, &reference, &opts), preferred, "{case}");
        }
        // A stopped run never replaces the reference.
        let mut stopped = with(1.0, [0.1, 0.1], [0.0, 0.0]);
        stopped.runs[1].metrics = None;
        assert!(!prefer(&stopped, &reference, &opts));
    }

    #[test]
    fn a_candidate_that_cannot_follow_is_stopped_and_scores_as_diverged() {
        let truth = RigConfig::<f64, 2>::paper_like();
        let mut io = SimulatedRig::new(truth, 4, 0).unwrap();
        let centre = SVector::<f64, 2>::repeat(truth.model.valve.centre);
        // A PID without gains leaves the valves centred: the reference
        // runs away from the pistons.
        let mut idle = PidConfig::<f64, 2>::tuned();
        for g in [
            &mut idle.kp,
            &mut idle.ki,
            &mut idle.kd,
            &mut idle.kv,
            &mut idle.ka,
            &mut idle.kc,
            &mut idle.kci,
            &mut idle.kpl,
        ] {
            *g = SVector::zeros();
        }
        let robust = ControllerKind::DiarcRobust.config::<2>(truth.ts);
        let opts = VerifyOptions {
            scenarios: vec![Scenario::preset("sine-0.25").unwrap()],
            ..VerifyOptions::default()
        };
        let v = verify(
            &mut io,
            &truth,
            &centre,
            &[
                ("idle".into(), ControllerConfig::Pid(idle)),
                ("diarc-robust".into(), robust),
            ],
            &Weights::default(),
            &opts,
        )
        .unwrap();
        let stopped = v[0].runs[0].stopped.as_deref().unwrap();
        assert!(stopped.contains("tracking error"), "{stopped}");
        assert_eq!(v[0].objective, crate::tune::DIVERGED_PENALTY);
        // diarc-robust follows it from where the idle run left the pistons:
        // the paper's L2 figures (mm) from the measured positions.
        let r = &v[1].runs[0];
        assert!(r.stopped.is_none(), "{:?}", r.stopped);
        let m = r.metrics.as_ref().unwrap();
        println!(
            "diarc-robust on the rig: L2[e] {:?} L2[sigma] {:.3} mm, at limit {:.1} %",
            m.l2_e,
            m.l2_sigma,
            100.0 * m.valve.at_limit_fraction
        );
        assert!(m.l2_e.iter().all(|e| *e < 0.72) && m.l2_sigma < 0.48);
        assert!(m.valve.at_limit_fraction < 0.1 && m.valve.air_g_per_s == 0.0);
        assert!(v[1].objective < 10.0);
    }
}
