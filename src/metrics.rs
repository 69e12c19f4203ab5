//! The paper's metrics (SPEC 6) and the valve-activity metrics (SPEC 7).

use crate::record::Record;
use serde::Serialize;

/// Default settling window, s: metrics ignore the first two seconds.
pub const SETTLE: f64 = 2.0;

/// Tolerance for "the command sits at a limit", V.
const AT_LIMIT: f64 = 1e-9;

/// The end of every dwell of a point-to-point scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EndOfDwell {
    /// Mean |sigma| over the last 0.1 s of each complete dwell, mm.
    pub per_dwell_mm: Vec<f64>,
    /// The largest of them, mm.
    pub max_mm: f64,
}

/// The load phase of the disturbance scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoadPhase {
    /// `L2[sigma]` while the load acts, mm.
    pub l2_sigma_mm: f64,
    /// max|sigma| while the load acts, mm.
    pub max_sigma_mm: f64,
    /// Seconds after each load change (on, off) until |sigma| stays below
    /// 0.3 mm until the next change or the end of the run (None: never).
    pub recovery_s: [Option<f64>; 2],
    /// Seconds after each load change (on, off) until |sigma|, after the
    /// change's transient (its largest |sigma| within 1 s of the change),
    /// is back below 0.3 mm for 50 ms (0: the transient stays below 0.3 mm;
    /// None: not before the next change or the end of the run). Unlike
    /// `recovery_s` this ignores later, unrelated excursions (velocity
    /// reversals of the reference).
    pub back_in_band_s: [Option<f64>; 2],
}

/// The band of the load-phase recovery metrics, m.
pub const RECOVERY_BAND: f64 = 0.3e-3;
/// How long |sigma| must stay inside the band for `back_in_band_s`, s.
pub const BACK_IN_BAND_HOLD: f64 = 0.05;
/// The window after a load change in which its transient peaks, s.
pub const TRANSIENT_WINDOW: f64 = 1.0;

/// How hard the valve works and how much air it costs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValveActivity {
    /// Fraction of periods with a command at 0 or 10 V (both axes pooled).
    pub at_limit_fraction: f64,
    /// Mean |u(k) - u(k-1)|, V (both axes pooled).
    pub mean_abs_du: f64,
    /// Air taken from the supply per second of motion, g/s (whole run).
    pub air_g_per_s: f64,
}

/// The metrics of one run, in mm unless named otherwise.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Settling window: the metrics use t >= settle_s.
    pub settle_s: f64,
    /// `L2[e_i]` = rms of e_i, mm.
    pub l2_e: [f64; 2],
    /// max|e_i|, mm.
    pub max_e: [f64; 2],
    /// `L2[sigma_1]`, mm.
    pub l2_sigma: f64,
    /// max|sigma_1|, mm.
    pub max_sigma: f64,
    /// End-of-dwell synchronization error (point-to-point scenarios).
    pub end_of_dwell: Option<EndOfDwell>,
    /// Load-phase synchronization error (scenarios with a load step).
    pub load_phase: Option<LoadPhase>,
    /// Valve activity and air use.
    pub valve: ValveActivity,
}

fn rms_max(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let ss: f64 = v.iter().map(|x| x * x).sum();
    let mx = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    ((ss / v.len() as f64).sqrt(), mx)
}

/// Mean |sigma| over the last 0.1 s of each complete dwell (|xdot_d| == 0
/// for at least 1 s, ended by motion, or by the end of the run after a full
/// `min_dwell`), restricted to dwells that end after the settling window.
fn end_of_dwell(r: &Record, settle: f64) -> Option<EndOfDwell> {
    let n = r.len();
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for k in 0..=n {
        let resting = k < n && r.xdot_d[k] == 0.0;
        match (resting, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                let end = k - 1;
                let len = r.t[end] - r.t[s];
                if len >= 1.0 && r.t[end] >= settle {
                    let t_end = r.t[end];
                    let window: Vec<f64> = (s..=end)
                        .filter(|&j| r.t[j] > t_end - 0.1)
                        .map(|j| r.sigma[j].abs())
                        .collect();
                    if !window.is_empty() {
                        out.push(window.iter().sum::<f64>() / window.len() as f64 * 1e3);
                    }
                }
                start = None;
            }
            _ => {}
        }
    }
    if out.is_empty() {
        return None;
    }
    let max_mm = out.iter().fold(0.0f64, |m, v| m.max(*v));
    Some(EndOfDwell {
        per_dwell_mm: out,
        max_mm,
    })
}

fn load_phase(r: &Record, start: f64, end: f64) -> LoadPhase {
    let during: Vec<f64> = (0..r.len())
        .filter(|&k| r.t[k] >= start && r.t[k] < end)
        .map(|k| r.sigma[k])
        .collect();
    let (l2, mx) = rms_max(&during);
    let t_end = r.t.last().copied().unwrap_or(end);
    let dt = if r.len() > 1 { r.t[1] - r.t[0] } else { 1e-3 };
    // Time from `from` until |sigma| < 0.3 mm for good (until `until`);
    // None if it is still above in the last 50 ms before `until`.
    let recovery = |from: f64, until: f64| -> Option<f64> {
        let last_bad = (0..r.len())
            .rev()
            .find(|&k| r.t[k] >= from && r.t[k] < until && r.sigma[k].abs() >= RECOVERY_BAND)
            .map(|k| r.t[k]);
        match last_bad {
            None => Some(0.0),
            Some(t) if t < until.min(t_end) - 0.05 => Some(t - from + dt),
            Some(_) => None,
        }
    };
    // The change's transient: the largest |sigma| within 1 s after it; from
    // that peak on, the first window of `hold` with |sigma| < band.
    let back_in_band = |from: f64, until: f64| -> Option<f64> {
        let window = |k: usize| r.t[k] >= from && r.t[k] < until;
        let peak = (0..r.len())
            .filter(|&k| window(k) && r.t[k] < from + TRANSIENT_WINDOW)
            .max_by(|&a, &b| r.sigma[a].abs().total_cmp(&r.sigma[b].abs()))?;
        if r.sigma[peak].abs() < RECOVERY_BAND {
            return Some(0.0);
        }
        let mut run_start: Option<usize> = None;
        for k in peak..r.len() {
            if !window(k) {
                break;
            }
            if r.sigma[k].abs() < RECOVERY_BAND {
                let s = *run_start.get_or_insert(k);
                if r.t[k] - r.t[s] >= BACK_IN_BAND_HOLD - 0.5 * dt {
                    return Some(r.t[s] - from);
                }
            } else {
                run_start = None;
            }
        }
        None
    };
    LoadPhase {
        l2_sigma_mm: l2 * 1e3,
        max_sigma_mm: mx * 1e3,
        recovery_s: [recovery(start, end), recovery(end, t_end + dt)],
        back_in_band_s: [back_in_band(start, end), back_in_band(end, t_end + dt)],
    }
}

/// Compute the metrics of a record. `load_window` is the (start, end) of a
/// load step, if the scenario has one.
pub fn compute(r: &Record, settle: f64, load_window: Option<(f64, f64)>) -> Metrics {
    let idx: Vec<usize> = (0..r.len()).filter(|&k| r.t[k] >= settle).collect();
    let pick = |v: &Vec<f64>| -> Vec<f64> { idx.iter().map(|&k| v[k]).collect() };
    let (l2e1, mxe1) = rms_max(&pick(&r.e[0]));
    let (l2e2, mxe2) = rms_max(&pick(&r.e[1]));
    let (l2s, mxs) = rms_max(&pick(&r.sigma));
    let mut at_limit = 0usize;
    let mut du = 0.0;
    let mut du_n = 0usize;
    for u in r.u.iter() {
        for k in 0..u.len() {
            if u[k] <= AT_LIMIT || u[k] >= 10.0 - AT_LIMIT {
                at_limit += 1;
            }
            if k > 0 {
                du += (u[k] - u[k - 1]).abs();
                du_n += 1;
            }
        }
    }
    let total = r.u.iter().map(|u| u.len()).sum::<usize>().max(1);
    let duration = r.t.last().copied().unwrap_or(0.0) + r.t.get(1).copied().unwrap_or(0.0)
        - r.t.first().copied().unwrap_or(0.0);
    let air = r.air.last().copied().unwrap_or(0.0);
    Metrics {
        settle_s: settle,
        l2_e: [l2e1 * 1e3, l2e2 * 1e3],
        max_e: [mxe1 * 1e3, mxe2 * 1e3],
        l2_sigma: l2s * 1e3,
        max_sigma: mxs * 1e3,
        end_of_dwell: end_of_dwell(r, settle),
        load_phase: load_window.map(|(a, b)| load_phase(r, a, b)),
        valve: ValveActivity {
            at_limit_fraction: at_limit as f64 / total as f64,
            mean_abs_du: if du_n > 0 { du / du_n as f64 } else { 0.0 },
            air_g_per_s: if duration > 0.0 {
                air * 1e3 / duration
            } else {
                0.0
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic disturbance record (1 ms, 20 s, the reference moving):
    /// sigma = 0 except a 2 mm spike at the load step (7.5 s) decaying
    /// linearly to 0 in 0.1 s and a later, unrelated 0.5 mm blip
    /// (8.20-8.21 s); nothing at the release (12.5 s).
    fn record() -> Record {
        let n = 20_000;
        let mut r = Record::with_capacity(n);
        for k in 0..n {
            let t = k as f64 * 1e-3;
            let tau = t - 7.5;
            let s = if (0.0..0.1).contains(&tau) {
                2e-3 * (1.0 - tau / 0.1)
            } else if (8.2..8.21).contains(&t) {
                0.5e-3
            } else {
                0.0
            };
            r.t.push(t);
            r.x_d.push(0.0);
            r.xdot_d.push(0.1);
            r.sigma.push(s);
            r.e[0].push(s);
            r.e[1].push(0.0);
        }
        r
    }

    #[test]
    fn back_in_band_is_measured_after_the_transient_and_ignores_later_blips() {
        let m = compute(&record(), SETTLE, Some((7.5, 12.5)));
        let l = m.load_phase.unwrap();
        // |sigma| < 0.3 mm from tau = 0.0855 s on: the first sample 0.086 s.
        let on = l.back_in_band_s[0].unwrap();
        assert!((on - 0.086).abs() < 1.5e-3, "{on}");
        // Nothing happens at the release.
        assert_eq!(l.back_in_band_s[1], Some(0.0));
        // "For good" waits for the blip at 8.21 s.
        let good = l.recovery_s[0].unwrap();
        assert!((good - 0.71).abs() < 1.5e-3, "{good}");
        assert!((l.max_sigma_mm - 2.0).abs() < 1e-9);
    }

    #[test]
    fn back_in_band_is_none_when_sigma_never_settles() {
        let mut r = record();
        for k in 7500..12_500 {
            r.sigma[k] = if k % 20 < 10 { 1e-3 } else { 0.0 };
        }
        let l = compute(&r, SETTLE, Some((7.5, 12.5))).load_phase.unwrap();
        assert_eq!(l.back_in_band_s[0], None);
        assert_eq!(l.recovery_s[0], None);
    }
}
