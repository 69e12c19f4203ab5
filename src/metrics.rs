//! The metrics of a run in the units of the tables (mm, V, g/s).
//!
//! They are computed by the engine's metrics core
//! ([`pneu_sim::metrics::MetricsCore`], the one implementation, also used by
//! the firmware) while the run goes; this module converts its SI summary.
//! Every metric, the valve activity included, covers the metrics window
//! t >= `settle_s`.

pub use pneu_sim::metrics::{BACK_IN_BAND_HOLD, RECOVERY_BAND, TRANSIENT_WINDOW};
use serde::{Deserialize, Serialize};

/// Default settling window, s: metrics ignore the first two seconds.
pub const SETTLE: f64 = 2.0;

/// The end of every dwell of a point-to-point scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EndOfDwell {
    /// Mean |sigma| over the last 0.1 s of each complete dwell, mm.
    pub per_dwell_mm: Vec<f64>,
    /// The largest of them, mm.
    pub max_mm: f64,
}

/// The load phase of the disturbance scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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

/// How hard the valve works and how much air it costs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValveActivity {
    /// Fraction of the window's axis-periods with the command at a limit
    /// of the valve's range (0 or 10 V).
    pub at_limit_fraction: f64,
    /// Mean |u(k) - u(k-1)| over the window, V (axes pooled).
    pub mean_abs_du: f64,
    /// Air taken from the supply per second of the window, g/s.
    pub air_g_per_s: f64,
}

/// The metrics of one run, in mm unless named otherwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Settling window: the metrics use t >= settle_s.
    pub settle_s: f64,
    /// `L2[e_i]` = rms of e_i per axis, mm.
    pub l2_e: Vec<f64>,
    /// max|e_i| per axis, mm.
    pub max_e: Vec<f64>,
    /// `L2[sigma_1]` (sigma_1 = e_1 - e_2), mm.
    pub l2_sigma: f64,
    /// max|sigma_1|, mm.
    pub max_sigma: f64,
    /// `L2` of every ring pair sigma_i = e_i - e_(i+1 mod N), mm (one pair
    /// for N = 2, N pairs for N >= 3).
    pub l2_sigma_pairs: Vec<f64>,
    /// max|sigma_i| of every ring pair, mm.
    pub max_sigma_pairs: Vec<f64>,
    /// End-of-dwell synchronization error (point-to-point scenarios).
    pub end_of_dwell: Option<EndOfDwell>,
    /// Load-phase synchronization error (scenarios with a load step).
    pub load_phase: Option<LoadPhase>,
    /// Valve activity and air use.
    pub valve: ValveActivity,
    /// Time in a sustained oscillation (10 Hz or faster, swings of 0.5 mm
    /// or more, five cycles or more) of some axis's tracking error, s;
    /// 0: no limit cycle (`pneu_sim::metrics::Summary::limit_cycle_s`).
    #[serde(default)]
    pub limit_cycle_s: f64,
    /// Frequency of the longest such oscillation, Hz (0 without one).
    #[serde(default)]
    pub limit_cycle_hz: f64,
    /// What the sensor-fault guard did (runs with a guard only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guard: Option<GuardSummary>,
}

/// What the sensor-fault guard (`diarc::guard`) did during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuardSummary {
    /// Channel detections (healthy -> faulty).
    pub detections: u32,
    /// Mode changes.
    pub transitions: u32,
    /// The mode at the end: normal, degraded, stopping, holding.
    pub final_mode: String,
    /// When the first detection happened, s.
    pub first_detection_s: Option<f64>,
    /// Why a controlled stop was latched, if one was.
    pub stop: Option<String>,
}

impl GuardSummary {
    /// From the guard's diagnostics after the run (`ts`: the period, s).
    pub fn of<const N: usize>(g: &diarc::guard::GuardDiagnostics<N>, ts: f64) -> Self {
        use diarc::guard::{GuardMode, StopReason};
        Self {
            detections: g.detections,
            transitions: g.transitions,
            final_mode: match g.mode {
                GuardMode::Normal => "normal",
                GuardMode::Degraded => "degraded",
                GuardMode::Stopping => "stopping",
                GuardMode::Holding => "holding",
            }
            .into(),
            first_detection_s: g.first_detection.map(|p| p as f64 * ts),
            stop: g.stop.map(|s| match s {
                StopReason::PositionLost(i) => format!("position of cylinder {} lost", i + 1),
                StopReason::SupplyLow => "supply pressure low".into(),
            }),
        }
    }
}

/// The metrics in mm from the engine's summary (SI units). `load` says
/// whether the run had a load window, `dwells` whether the end-of-dwell
/// metric was computed.
pub fn from_summary<const N: usize>(
    s: &pneu_sim::metrics::Summary<f64, N>,
    settle: f64,
) -> Metrics {
    let mm = |v: f64| v * 1e3;
    let pairs = s.pairs;
    Metrics {
        settle_s: settle,
        l2_e: s.l2_e.iter().map(|v| mm(*v)).collect(),
        max_e: s.max_e.iter().map(|v| mm(*v)).collect(),
        l2_sigma: if pairs > 0 { mm(s.l2_sigma[0]) } else { 0.0 },
        max_sigma: if pairs > 0 { mm(s.max_sigma[0]) } else { 0.0 },
        l2_sigma_pairs: s.l2_sigma[..pairs].iter().map(|v| mm(*v)).collect(),
        max_sigma_pairs: s.max_sigma[..pairs].iter().map(|v| mm(*v)).collect(),
        end_of_dwell: s.end_of_dwell.map(|d| EndOfDwell {
            per_dwell_mm: d.per_dwell[..d.kept].iter().map(|v| mm(*v)).collect(),
            max_mm: mm(d.max),
        }),
        load_phase: s.load_phase.map(|l| LoadPhase {
            l2_sigma_mm: mm(l.l2_sigma),
            max_sigma_mm: mm(l.max_sigma),
            recovery_s: l.recovery_s,
            back_in_band_s: l.back_in_band_s,
        }),
        valve: ValveActivity {
            at_limit_fraction: s.at_limit_fraction,
            mean_abs_du: s.mean_abs_du,
            air_g_per_s: s.air_rate * 1e3,
        },
        limit_cycle_s: s.limit_cycle_s,
        limit_cycle_hz: s.limit_cycle_hz,
        guard: None,
    }
}

/// The median of `values` (the mean of the two middle ones for an even
/// count; NaN for none), for statistics over runs and seeds: the peak
/// metrics of a stick-slip loop are judged over seeds, not on one
/// (docs/model.md, E8).
pub fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;
    use pneu_sim::metrics::{MetricsCore, MetricsSetup};

    /// Metrics of a synthetic disturbance run (1 ms, 20 s, the reference
    /// moving) with sigma(t) given: e1 = sigma, e2 = 0.
    fn metrics(sigma: impl Fn(usize, f64) -> f64) -> Metrics {
        let setup = MetricsSetup {
            ts: 1e-3,
            settle: SETTLE,
            load_window: Some((7.5, 12.5)),
            u_min: 0.0,
            u_max: 10.0,
        };
        let mut core = MetricsCore::<f64, 2>::new(setup, &mut []);
        for k in 0..20_000 {
            let e = Vector2::new(sigma(k, k as f64 * 1e-3), 0.0);
            core.push(k, 0.1, &e, &Vector2::new(5.0, 5.0), 0.0);
        }
        from_summary(&core.summary(), SETTLE)
    }

    /// sigma = 0 except a 2 mm spike at the load step (7.5 s) decaying
    /// linearly to 0 in 0.1 s and a later, unrelated 0.5 mm blip
    /// (8.20-8.21 s); nothing at the release (12.5 s).
    fn spike(_: usize, t: f64) -> f64 {
        let tau = t - 7.5;
        if (0.0..0.1).contains(&tau) {
            2e-3 * (1.0 - tau / 0.1)
        } else if (8.2..8.21).contains(&t) {
            0.5e-3
        } else {
            0.0
        }
    }

    #[test]
    fn back_in_band_is_measured_after_the_transient_and_ignores_later_blips() {
        let l = metrics(spike).load_phase.unwrap();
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
        let l = metrics(|k, t| {
            if (7500..12_500).contains(&k) && k % 20 < 10 {
                1e-3
            } else {
                spike(k, t) * 0.0
            }
        })
        .load_phase
        .unwrap();
        assert_eq!(l.back_in_band_s[0], None);
        assert_eq!(l.recovery_s[0], None);
    }

    #[test]
    fn median_of_odd_even_and_no_values() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }
}
