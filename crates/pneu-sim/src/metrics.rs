//! The metrics of a run, computed as the run goes (no record, no
//! allocation): the one implementation behind the `pneu` command, the
//! Python package, the tests and the firmware.
//!
//! Over the *metrics window* (periods with t >= the settling window):
//! * `L2[e_i]` = rms of the tracking error e_i = x_i - x_d and max|e_i|;
//! * `L2[sigma]`, max|sigma| of the synchronization errors of the ring
//!   pairs sigma_i = e_i - e_{i+1 mod N} (for N = 2 the one pair
//!   sigma = e_1 - e_2; for N >= 3 all N pairs);
//! * valve activity: the fraction of axis-periods with the command at a
//!   limit of the valve's range, the mean |u(k) - u(k-1)| (consecutive
//!   periods both in the window), and the air taken from the supply per
//!   second of the window.
//!
//! And two scenario metrics:
//! * end of dwell: for every complete dwell of the reference (xdot_d == 0
//!   for at least 1 s, ended by motion or by the end of the run, ending
//!   inside the window), the mean |sigma| over its last 0.1 s. It needs the
//!   last 0.1 s of |sigma|: a caller's buffer of at least
//!   [`dwell_window_len`] values (an empty buffer switches it off);
//! * load phase: `L2[sigma]` and max|sigma| while a load acts, and two
//!   recovery times after the load's start and end (see [`LoadPhase`]).
//!
//! Errors are evaluated on the rig's *true* positions (the metrics judge the
//! motion, not the sensors). Sums are accumulated in `T` in period order.

use nalgebra::{RealField, SVector};
use pneu_model::convert as c;

/// Band of the load-phase recovery metrics, m.
pub const RECOVERY_BAND: f64 = 0.3e-3;
/// How long |sigma| must stay inside the band for `back_in_band`, s.
pub const BACK_IN_BAND_HOLD: f64 = 0.05;
/// The window after a load change in which its transient peaks, s.
pub const TRANSIENT_WINDOW: f64 = 1.0;
/// Shortest dwell that counts for the end-of-dwell metric, s.
pub const MIN_DWELL: f64 = 1.0;
/// The end-of-dwell averaging window, s.
pub const DWELL_AVERAGE: f64 = 0.1;
/// Dwells whose end-of-dwell value is kept (later ones still count in the
/// maximum).
pub const MAX_DWELLS: usize = 32;
/// A command within this of a range limit counts as at the limit, V.
pub const AT_LIMIT_TOLERANCE: f64 = 1e-9;

/// Limit-cycle detector: an extremum of e_i is confirmed once the error has
/// moved back from it by this much, m.
pub const CYCLE_HYSTERESIS: f64 = 0.2e-3;
/// Smallest swing (peak to peak between consecutive extrema) that counts, m.
pub const CYCLE_MIN_SWING: f64 = 0.5e-3;
/// Longest time between consecutive extrema of an oscillation, s (half a
/// period: oscillations at 10 Hz and faster).
pub const CYCLE_MAX_HALF_PERIOD: f64 = 0.05;
/// Consecutive qualifying swings that make a sustained oscillation (five
/// cycles).
pub const CYCLE_MIN_SWINGS: u32 = 10;

/// Detector of sustained oscillations of one signal (see [`Summary::limit_cycle_s`]).
#[derive(Copy, Clone, Debug, PartialEq)]
struct CycleDetector<T> {
    /// The running extreme since the last confirmed extremum and its time.
    run: Option<(T, f64)>,
    /// Direction of the current run: +1 rising, -1 falling, 0 unknown.
    dir: i8,
    /// The last confirmed extremum.
    last: Option<(T, f64)>,
    /// Qualifying swings in a row, and when the chain started.
    chain: u32,
    chain_start: f64,
    /// Time already counted for the current chain, s.
    counted: f64,
    /// Total time in sustained oscillation, s.
    total: f64,
    /// Swings in the longest sustained chain and its duration.
    best: (u32, f64),
}

impl<T: RealField + Copy> CycleDetector<T> {
    fn new() -> Self {
        Self {
            run: None,
            dir: 0,
            last: None,
            chain: 0,
            chain_start: 0.0,
            counted: 0.0,
            total: 0.0,
            best: (0, 0.0),
        }
    }

    fn push(&mut self, t: f64, v: T) {
        let h: T = c(CYCLE_HYSTERESIS);
        let Some((x, tx)) = self.run else {
            self.run = Some((v, t));
            return;
        };
        match self.dir {
            // No direction yet: the first move by more than h sets it.
            0 => {
                if v - x > h {
                    self.dir = 1;
                    self.run = Some((v, t));
                } else if x - v > h {
                    self.dir = -1;
                    self.run = Some((v, t));
                }
            }
            1 => {
                if v > x {
                    self.run = Some((v, t));
                } else if x - v > h {
                    self.extremum(x, tx);
                    self.dir = -1;
                    self.run = Some((v, t));
                }
            }
            _ => {
                if v < x {
                    self.run = Some((v, t));
                } else if v - x > h {
                    self.extremum(x, tx);
                    self.dir = 1;
                    self.run = Some((v, t));
                }
            }
        }
    }

    fn extremum(&mut self, x: T, t: f64) {
        let swing: T = c(CYCLE_MIN_SWING);
        let qualifies = match self.last {
            Some((p, tp)) => (x - p).abs() >= swing && t - tp <= CYCLE_MAX_HALF_PERIOD,
            None => false,
        };
        if qualifies {
            if self.chain == 0 {
                self.chain_start = self.last.map(|(_, tp)| tp).unwrap_or(t);
                self.counted = 0.0;
            }
            self.chain += 1;
            if self.chain >= CYCLE_MIN_SWINGS {
                let d = t - self.chain_start;
                self.total += d - self.counted;
                self.counted = d;
                if d > self.best.1 {
                    self.best = (self.chain, d);
                }
            }
        } else {
            self.chain = 0;
        }
        self.last = Some((x, t));
    }
}

/// The buffer length the end-of-dwell metric needs at period `ts`.
pub fn dwell_window_len(ts: f64) -> usize {
    let n = DWELL_AVERAGE / ts;
    if (0.0..1e9).contains(&n) {
        n as usize + 2
    } else {
        0
    }
}

/// What the metrics need to know about the run.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MetricsSetup<T> {
    /// Sample period, s.
    pub ts: f64,
    /// Settling window, s: the metrics window is t >= settle.
    pub settle: f64,
    /// The load phase's (start, end), s, if the run has one.
    pub load_window: Option<(f64, f64)>,
    /// Lower limit of the valve command, V.
    pub u_min: T,
    /// Upper limit of the valve command, V.
    pub u_max: T,
}

/// rms and max of |v| over a stream.
#[derive(Copy, Clone, Debug, PartialEq)]
struct RmsMax<T> {
    sum_sq: T,
    max: T,
    n: usize,
}

impl<T: RealField + Copy> RmsMax<T> {
    fn new() -> Self {
        Self {
            sum_sq: T::zero(),
            max: T::zero(),
            n: 0,
        }
    }
    fn push(&mut self, v: T) {
        self.sum_sq += v * v;
        let a = v.abs();
        if a > self.max {
            self.max = a;
        }
        self.n += 1;
    }
    fn rms(&self) -> T {
        if self.n == 0 {
            return c::<T>(f64::NAN);
        }
        (self.sum_sq / c(self.n as f64)).sqrt()
    }
    fn max(&self) -> T {
        if self.n == 0 {
            c::<T>(f64::NAN)
        } else {
            self.max
        }
    }
}

/// The recovery times after one load change (see [`LoadPhase`]).
#[derive(Copy, Clone, Debug, PartialEq)]
struct Recovery<T> {
    from: f64,
    until: f64,
    last_bad: Option<f64>,
    peak: Option<(f64, T)>,
    run_start: Option<f64>,
    back: Option<f64>,
    searching: bool,
}

impl<T: RealField + Copy> Recovery<T> {
    fn new(from: f64, until: f64) -> Self {
        Self {
            from,
            until,
            last_bad: None,
            peak: None,
            run_start: None,
            back: None,
            searching: true,
        }
    }

    fn push(&mut self, t: f64, s: T, ts: f64) {
        if !(t >= self.from && t < self.until) {
            if t >= self.until {
                self.searching = false;
            }
            return;
        }
        let a = s.abs();
        let band: T = c(RECOVERY_BAND);
        if a >= band {
            self.last_bad = Some(t);
        }
        // The transient's peak: the largest |sigma| within TRANSIENT_WINDOW
        // (the last of equal ones); the search for the back-in-band run
        // restarts at every new peak.
        if t < self.from + TRANSIENT_WINDOW && self.peak.is_none_or(|(_, p)| a >= p) {
            self.peak = Some((t, a));
            self.run_start = None;
            self.back = None;
            self.searching = true;
        }
        if self.searching && self.back.is_none() {
            if a < band {
                let s0 = *self.run_start.get_or_insert(t);
                if t - s0 >= BACK_IN_BAND_HOLD - 0.5 * ts {
                    self.back = Some(s0 - self.from);
                    self.searching = false;
                }
            } else {
                self.run_start = None;
            }
        }
    }

    /// `for good`: from the change until |sigma| stays below the band.
    fn for_good(&self, t_end: f64, dt: f64) -> Option<f64> {
        match self.last_bad {
            None => Some(0.0),
            Some(t) if t < self.until.min(t_end) - 0.05 => Some(t - self.from + dt),
            Some(_) => None,
        }
    }

    fn back_in_band(&self) -> Option<f64> {
        let (_, p) = self.peak?;
        if p < c(RECOVERY_BAND) {
            return Some(0.0);
        }
        self.back
    }
}

/// The load-phase metrics (SI units).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoadPhase<T> {
    /// `L2[sigma]` while the load acts, m.
    pub l2_sigma: T,
    /// max|sigma| while the load acts, m.
    pub max_sigma: T,
    /// Seconds after each load change (on, off) until |sigma| stays below
    /// [`RECOVERY_BAND`] until the next change or the end of the run (None:
    /// still above in the last 50 ms).
    pub recovery_s: [Option<f64>; 2],
    /// Seconds after each load change (on, off) until |sigma|, after the
    /// change's transient (its largest |sigma| within [`TRANSIENT_WINDOW`]),
    /// is back below the band for [`BACK_IN_BAND_HOLD`] (0: the transient
    /// stays inside; None: not before the next change or the end).
    pub back_in_band_s: [Option<f64>; 2],
}

/// The end-of-dwell metric (SI units).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EndOfDwell<T> {
    /// Mean |sigma| over the last 0.1 s of each complete dwell, m (the
    /// first [`MAX_DWELLS`]).
    pub per_dwell: [T; MAX_DWELLS],
    /// How many of `per_dwell` are set.
    pub kept: usize,
    /// Dwells counted (may exceed `kept`).
    pub count: usize,
    /// The largest, m.
    pub max: T,
}

/// The metrics of one run, SI units (m, V, kg, s).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Summary<T, const N: usize> {
    /// `L2[e_i]`, m.
    pub l2_e: [T; N],
    /// max|e_i|, m.
    pub max_e: [T; N],
    /// `L2` of each ring pair's sigma, m (the first `pairs` are set).
    pub l2_sigma: [T; N],
    /// max|sigma| of each ring pair, m.
    pub max_sigma: [T; N],
    /// Ring pairs: 1 for N = 2, N for N >= 3 (0 for N = 1).
    pub pairs: usize,
    /// Axis-periods of the window with the command at a limit.
    pub at_limit: usize,
    /// Fraction of the window's axis-periods at a limit.
    pub at_limit_fraction: T,
    /// Mean |u(k) - u(k-1)| over the window, V.
    pub mean_abs_du: T,
    /// Air taken from the supply during the window, kg.
    pub air: T,
    /// Air per second of the window, kg/s.
    pub air_rate: T,
    /// Periods in the window.
    pub samples: usize,
    /// Periods run.
    pub periods: usize,
    /// End-of-dwell metric, where the reference dwelt.
    pub end_of_dwell: Option<EndOfDwell<T>>,
    /// Load-phase metric, for a run with a load window.
    pub load_phase: Option<LoadPhase<T>>,
    /// Time in a sustained oscillation of some axis's tracking error within
    /// the metrics window, s (the largest over the axes): at least
    /// [`CYCLE_MIN_SWINGS`] consecutive swings of at least
    /// [`CYCLE_MIN_SWING`] between alternating extrema at most
    /// [`CYCLE_MAX_HALF_PERIOD`] apart (10 Hz and faster), extrema confirmed
    /// with a hysteresis of [`CYCLE_HYSTERESIS`]. 0: no limit cycle. Slow
    /// tracking errors (the references' 0.25-0.6 Hz) and sensor noise
    /// (microns) never qualify; stick-slip hunting and a piston thrown into
    /// oscillation do.
    pub limit_cycle_s: f64,
    /// Frequency of the longest sustained oscillation, Hz (0 without one).
    pub limit_cycle_hz: f64,
}

/// The number of ring pairs of N axes.
pub const fn ring_pairs(n: usize) -> usize {
    match n {
        0 | 1 => 0,
        2 => 1,
        n => n,
    }
}

/// The synchronization errors of the ring pairs, sigma_i = e_i - e_{i+1 mod
/// N} (entries past [`ring_pairs`] are zero).
pub fn ring_sigma<T: RealField + Copy, const N: usize>(e: &SVector<T, N>) -> SVector<T, N> {
    let p = ring_pairs(N);
    SVector::from_fn(|i, _| {
        if i < p {
            e[i] - e[(i + 1) % N]
        } else {
            T::zero()
        }
    })
}

/// The metrics, accumulated period by period.
#[derive(Debug)]
pub struct MetricsCore<'w, T: RealField + Copy, const N: usize> {
    setup: MetricsSetup<T>,
    e: [RmsMax<T>; N],
    sigma: [RmsMax<T>; N],
    at_limit: usize,
    sum_du: T,
    du_n: usize,
    u_prev: Option<SVector<T, N>>,
    air_start: Option<T>,
    air_end: T,
    samples: usize,
    periods: usize,
    last_t: f64,
    // End of dwell: |sigma| of the last periods (a ring), the dwell start.
    window: &'w mut [T],
    dwell_start: Option<usize>,
    dwells: EndOfDwell<T>,
    // Load phase.
    load: RmsMax<T>,
    recovery: [Recovery<T>; 2],
    // Limit cycles, per axis.
    cycles: [CycleDetector<T>; N],
}

impl<'w, T: RealField + Copy, const N: usize> MetricsCore<'w, T, N> {
    /// Start; `window` is the end-of-dwell buffer (at least
    /// [`dwell_window_len`]`(ts)` long, or empty to switch the metric off).
    pub fn new(setup: MetricsSetup<T>, window: &'w mut [T]) -> Self {
        let (a, b) = setup.load_window.unwrap_or((0.0, 0.0));
        Self {
            setup,
            e: [RmsMax::new(); N],
            sigma: [RmsMax::new(); N],
            at_limit: 0,
            sum_du: T::zero(),
            du_n: 0,
            u_prev: None,
            air_start: None,
            air_end: T::zero(),
            samples: 0,
            periods: 0,
            last_t: 0.0,
            window,
            dwell_start: None,
            dwells: EndOfDwell {
                per_dwell: [T::zero(); MAX_DWELLS],
                kept: 0,
                count: 0,
                max: T::zero(),
            },
            load: RmsMax::new(),
            recovery: [Recovery::new(a, b), Recovery::new(b, f64::INFINITY)],
            cycles: [CycleDetector::new(); N],
        }
    }

    /// One period `k` (t = k ts): the reference velocity, the true tracking
    /// errors, the command and the air used so far (before this period's
    /// plant step).
    pub fn push(&mut self, k: usize, xdot_d: T, e: &SVector<T, N>, u: &SVector<T, N>, air: T) {
        let ts = self.setup.ts;
        let t = k as f64 * ts;
        let sig = ring_sigma(e);
        let pairs = ring_pairs(N);
        if t >= self.setup.settle {
            for i in 0..N {
                self.e[i].push(e[i]);
            }
            for i in 0..pairs {
                self.sigma[i].push(sig[i]);
            }
            let tol: T = c(AT_LIMIT_TOLERANCE);
            for i in 0..N {
                if u[i] <= self.setup.u_min + tol || u[i] >= self.setup.u_max - tol {
                    self.at_limit += 1;
                }
            }
            if let Some(p) = self.u_prev {
                for i in 0..N {
                    self.sum_du += (u[i] - p[i]).abs();
                }
                self.du_n += N;
            }
            self.u_prev = Some(*u);
            for i in 0..N {
                self.cycles[i].push(t, e[i]);
            }
            if self.air_start.is_none() {
                self.air_start = Some(air);
            }
            self.samples += 1;
        }
        // Scenario metrics on sigma_1.
        let s = if pairs > 0 { sig[0] } else { T::zero() };
        self.dwell(k, xdot_d == T::zero(), s);
        if let Some((a, b)) = self.setup.load_window {
            if t >= a && t < b {
                self.load.push(s);
            }
            for r in self.recovery.iter_mut() {
                r.push(t, s, ts);
            }
        }
        self.periods = k + 1;
        self.last_t = t;
    }

    fn dwell(&mut self, k: usize, resting: bool, s: T) {
        if self.window.is_empty() {
            return;
        }
        match (resting, self.dwell_start) {
            (true, None) => self.dwell_start = Some(k),
            (false, Some(start)) => {
                self.close_dwell(start, k - 1);
                self.dwell_start = None;
            }
            _ => {}
        }
        if resting {
            let w = self.window.len();
            self.window[k % w] = s.abs();
        }
    }

    fn close_dwell(&mut self, start: usize, end: usize) {
        let ts = self.setup.ts;
        let (t_start, t_end) = (start as f64 * ts, end as f64 * ts);
        if !(t_end - t_start >= MIN_DWELL && t_end >= self.setup.settle) {
            return;
        }
        let w = self.window.len();
        let first = start.max((end + 1).saturating_sub(w));
        let mut sum = T::zero();
        let mut n = 0usize;
        for j in first..=end {
            if j as f64 * ts > t_end - DWELL_AVERAGE {
                sum += self.window[j % w];
                n += 1;
            }
        }
        if n == 0 {
            return;
        }
        let mean = sum / c(n as f64);
        let d = &mut self.dwells;
        if d.kept < MAX_DWELLS {
            d.per_dwell[d.kept] = mean;
            d.kept += 1;
        }
        if d.count == 0 || mean > d.max {
            d.max = mean;
        }
        d.count += 1;
    }

    /// The air used after the last plant step, kg (the run's total).
    pub fn set_air_end(&mut self, air: T) {
        self.air_end = air;
    }

    /// The metrics of the periods pushed so far.
    pub fn summary(&mut self) -> Summary<T, N> {
        if let Some(start) = self.dwell_start.take() {
            if self.periods > 0 {
                self.close_dwell(start, self.periods - 1);
            }
        }
        let ts = self.setup.ts;
        let air = self.air_end - self.air_start.unwrap_or(self.air_end);
        let window_s: T = c(self.samples as f64 * ts);
        let axis_periods: T = c((self.samples * N) as f64);
        let load_phase = self.setup.load_window.map(|_| {
            let dt = if self.periods > 1 { ts } else { 1e-3 };
            LoadPhase {
                l2_sigma: self.load.rms(),
                max_sigma: self.load.max(),
                recovery_s: [
                    self.recovery[0].for_good(self.last_t, dt),
                    self.recovery[1].for_good(self.last_t, dt),
                ],
                back_in_band_s: [
                    self.recovery[0].back_in_band(),
                    self.recovery[1].back_in_band(),
                ],
            }
        });
        let (mut lc_s, mut lc_best) = (0.0f64, (0u32, 0.0f64));
        for d in self.cycles.iter() {
            lc_s = lc_s.max(d.total);
            if d.best.1 > lc_best.1 {
                lc_best = d.best;
            }
        }
        Summary {
            limit_cycle_s: lc_s,
            limit_cycle_hz: if lc_best.1 > 0.0 {
                // `swings` half-periods in `duration` s.
                lc_best.0 as f64 / (2.0 * lc_best.1)
            } else {
                0.0
            },
            l2_e: core::array::from_fn(|i| self.e[i].rms()),
            max_e: core::array::from_fn(|i| self.e[i].max()),
            l2_sigma: core::array::from_fn(|i| self.sigma[i].rms()),
            max_sigma: core::array::from_fn(|i| self.sigma[i].max()),
            pairs: ring_pairs(N),
            at_limit: self.at_limit,
            at_limit_fraction: if self.samples > 0 {
                c::<T>(self.at_limit as f64) / axis_periods
            } else {
                c::<T>(f64::NAN)
            },
            mean_abs_du: if self.du_n > 0 {
                self.sum_du / c(self.du_n as f64)
            } else {
                T::zero()
            },
            air,
            air_rate: if self.samples > 0 {
                air / window_s
            } else {
                c::<T>(f64::NAN)
            },
            samples: self.samples,
            periods: self.periods,
            end_of_dwell: (self.dwells.count > 0).then_some(self.dwells),
            load_phase,
        }
    }
}
