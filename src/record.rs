//! The time series of one closed-loop run: an observer of the engine.

use diarc::guard::{GuardDiagnostics, GuardMode};
use diarc::Diagnostics;
use pneu_sim::{Observer, Period};

/// A controller whose per-period diagnostics a [`Record`] can keep.
pub trait Diagnosed<const N: usize> {
    /// The diagnostics of the last period (None: the controller has none,
    /// e.g. the PID baseline, or it has not run yet).
    fn last_diagnostics(&self) -> Option<&Diagnostics<f64, N>>;
    /// The sensor-fault guard's diagnostics, for a guarded controller.
    fn guard(&self) -> Option<GuardDiagnostics<N>> {
        None
    }
}

/// The guard's mode as a number: 0 normal (or no guard), 1 degraded,
/// 2 stopping, 3 holding.
pub fn mode_code(m: GuardMode) -> u8 {
    match m {
        GuardMode::Normal => 0,
        GuardMode::Degraded => 1,
        GuardMode::Stopping => 2,
        GuardMode::Holding => 3,
    }
}

/// Every signal of an N-axis run, one entry per controller period; per-axis
/// signals are indexed `[axis][period]`.
///
/// Capacity for the whole run is reserved up front, so recording does not
/// allocate per period. Positions, velocities, pressures and errors are the
/// rig's true values; `*_measured` are what the controller was given (after
/// sensor noise, quantisation, delay and faults).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// Time, s.
    pub t: Vec<f64>,
    /// Reference position x_d, m.
    pub x_d: Vec<f64>,
    /// Reference velocity, m/s.
    pub xdot_d: Vec<f64>,
    /// True positions per axis, m.
    pub x: Vec<Vec<f64>>,
    /// True velocities per axis, m/s.
    pub xdot: Vec<Vec<f64>>,
    /// True chamber a pressures per axis, Pa.
    pub pa: Vec<Vec<f64>>,
    /// True chamber b pressures per axis, Pa.
    pub pb: Vec<Vec<f64>>,
    /// Measured positions per axis, m.
    pub x_measured: Vec<Vec<f64>>,
    /// Measured velocities per axis, m/s.
    pub xdot_measured: Vec<Vec<f64>>,
    /// Measured chamber a pressures per axis, Pa.
    pub pa_measured: Vec<Vec<f64>>,
    /// Measured chamber b pressures per axis, Pa.
    pub pb_measured: Vec<Vec<f64>>,
    /// Valve commands per axis, V.
    pub u: Vec<Vec<f64>>,
    /// Tracking errors e = x - x_d per axis, m.
    pub e: Vec<Vec<f64>>,
    /// Synchronization error sigma_1 = e_1 - e_2, m.
    pub sigma: Vec<f64>,
    /// theta1_hat = [b, A_f, -F_L + f_n] per axis (NaN without DIARC).
    pub theta1: Vec<[Vec<f64>; 3]>,
    /// theta2_hat = d_n per axis (NaN without DIARC).
    pub theta2: Vec<Vec<f64>>,
    /// Fast compensation dc1_hat per axis, N (NaN without DIARC).
    pub dc1: Vec<Vec<f64>>,
    /// Fast compensation dc2_hat per axis, Pa/s (NaN without DIARC).
    pub dc2: Vec<Vec<f64>>,
    /// Load force per axis, N.
    pub load: Vec<Vec<f64>>,
    /// Air taken from the supply so far, kg.
    pub air: Vec<f64>,
    /// Controller fault code per period (0 = none).
    pub fault: Vec<u32>,
    /// Sensor-fault guard mode per period ([`mode_code`]; 0 without a
    /// guard).
    pub guard_mode: Vec<u8>,
}

impl Record {
    /// An empty record of `axes` axes with room for `n` periods.
    pub fn with_capacity(axes: usize, n: usize) -> Self {
        let col = || Vec::with_capacity(n);
        let cols = || (0..axes).map(|_| Vec::with_capacity(n)).collect::<Vec<_>>();
        Record {
            t: col(),
            x_d: col(),
            xdot_d: col(),
            x: cols(),
            xdot: cols(),
            pa: cols(),
            pb: cols(),
            x_measured: cols(),
            xdot_measured: cols(),
            pa_measured: cols(),
            pb_measured: cols(),
            u: cols(),
            e: cols(),
            sigma: col(),
            theta1: (0..axes).map(|_| [col(), col(), col()]).collect(),
            theta2: cols(),
            dc1: cols(),
            dc2: cols(),
            load: cols(),
            air: col(),
            fault: Vec::with_capacity(n),
            guard_mode: Vec::with_capacity(n),
        }
    }

    /// Number of periods recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of axes.
    pub fn axes(&self) -> usize {
        self.x.len()
    }

    /// Column names of [`Record::write_csv`], with units.
    pub fn csv_header(&self) -> String {
        let n = self.axes();
        let mut h = vec!["t_s".to_string(), "x_d_m".into(), "xdot_d_m_s".into()];
        let per_axis = [
            ("x", "m"),
            ("xdot", "m_s"),
            ("pa", "Pa"),
            ("pb", "Pa"),
            ("x_measured", "m"),
            ("xdot_measured", "m_s"),
            ("pa_measured", "Pa"),
            ("pb_measured", "Pa"),
            ("u", "V"),
            ("e", "m"),
        ];
        for (name, unit) in per_axis {
            for i in 1..=n {
                h.push(format!("{name}{i}_{unit}"));
            }
        }
        h.push("sigma_m".into());
        for i in 1..=n {
            for p in ["b_N_s_m", "af_N", "fl_N"] {
                h.push(format!("theta1_{p}_{i}"));
            }
        }
        for (name, unit) in [
            ("theta2", "Pa_s"),
            ("dc1", "N"),
            ("dc2", "Pa_s"),
            ("load", "N"),
        ] {
            for i in 1..=n {
                h.push(format!("{name}{i}_{unit}"));
            }
        }
        h.push("air_kg".into());
        h.push("fault".into());
        h.push("guard_mode".into());
        h.join(",")
    }

    /// Write the record as CSV (the `csv` crate): a header with units,
    /// then one row per period; values with 7 significant digits (the exact
    /// values are in Python's `RunResult` and the JSON metrics).
    pub fn write_csv<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        let mut out = csv::Writer::from_writer(w);
        let header = self.csv_header();
        out.write_record(header.split(','))?;
        let get = |v: &Vec<f64>, k: usize| v.get(k).copied().unwrap_or(f64::NAN);
        let mut row: Vec<String> = Vec::new();
        for k in 0..self.len() {
            row.clear();
            let mut push = |v: f64| row.push(format!("{v:.6e}"));
            push(self.t[k]);
            push(self.x_d[k]);
            push(self.xdot_d[k]);
            for cols in [
                &self.x,
                &self.xdot,
                &self.pa,
                &self.pb,
                &self.x_measured,
                &self.xdot_measured,
                &self.pa_measured,
                &self.pb_measured,
                &self.u,
                &self.e,
            ] {
                cols.iter().for_each(|c| push(get(c, k)));
            }
            push(self.sigma[k]);
            for th in &self.theta1 {
                th.iter().for_each(|c| push(get(c, k)));
            }
            for cols in [&self.theta2, &self.dc1, &self.dc2, &self.load] {
                cols.iter().for_each(|c| push(get(c, k)));
            }
            push(self.air[k]);
            row.push(self.fault.get(k).copied().unwrap_or(0).to_string());
            row.push(self.guard_mode.get(k).copied().unwrap_or(0).to_string());
            out.write_record(&row)?;
        }
        out.flush()
    }
}

impl<const N: usize, C: Diagnosed<N> + ?Sized> Observer<f64, N, C> for Record {
    fn observe(&mut self, p: &Period<'_, f64, N>, ctrl: &C) {
        let r = p.reference;
        self.t.push(p.t);
        self.x_d.push(r.x);
        self.xdot_d.push(r.xdot);
        for i in 0..N {
            self.x[i].push(p.truth.x[i]);
            self.xdot[i].push(p.truth.xdot[i]);
            self.pa[i].push(p.truth.pa[i]);
            self.pb[i].push(p.truth.pb[i]);
            self.x_measured[i].push(p.measured.x[i]);
            self.xdot_measured[i].push(p.measured.xdot[i]);
            self.pa_measured[i].push(p.measured.pa[i]);
            self.pb_measured[i].push(p.measured.pb[i]);
            self.u[i].push(p.u[i]);
            self.e[i].push(p.truth.x[i] - r.x);
            self.load[i].push(p.load[i]);
        }
        let s = if N >= 2 {
            (p.truth.x[0] - r.x) - (p.truth.x[1] - r.x)
        } else {
            0.0
        };
        self.sigma.push(s);
        match ctrl.last_diagnostics() {
            Some(d) => {
                for i in 0..N {
                    for j in 0..3 {
                        self.theta1[i][j].push(d.theta1[i][j]);
                    }
                    self.theta2[i].push(d.theta2[i]);
                    self.dc1[i].push(d.dc1[i]);
                    self.dc2[i].push(d.dc2[i]);
                }
                self.fault.push(d.fault_code());
            }
            None => {
                for i in 0..N {
                    for j in 0..3 {
                        self.theta1[i][j].push(f64::NAN);
                    }
                    self.theta2[i].push(f64::NAN);
                    self.dc1[i].push(f64::NAN);
                    self.dc2[i].push(f64::NAN);
                }
                self.fault.push(0);
            }
        }
        self.air.push(p.air);
        self.guard_mode
            .push(ctrl.guard().map(|g| mode_code(g.mode)).unwrap_or(0));
    }
}
