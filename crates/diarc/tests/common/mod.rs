//! The closed loop of the tests: the engine's (`pneu_sim::run`) with its
//! metrics, in the units of the assertions (m, V, kg).
#![allow(dead_code)]

use diarc::{SyncController, Trajectory};
use nalgebra::RealField;
use pneu_model::Rig;
use pneu_sim::metrics::{MetricsCore, MetricsSetup};
use pneu_sim::{NoProbe, Plan};

/// Metrics of one run (docs/model.md §6), over t >= settle.
#[derive(Clone, Debug)]
pub struct Metrics<const N: usize> {
    pub l2_e: [f64; N],
    pub max_e: [f64; N],
    pub l2_sigma: f64,
    pub max_sigma: f64,
    /// Fraction of axis-periods with the command at a limit (0 or 10 V).
    pub at_limit: f64,
    /// Mean |u(k) - u(k-1)| over axes and periods, V.
    pub mean_du: f64,
    /// Air taken from the supply in the metrics window, kg.
    pub air: f64,
    pub finite: bool,
}

impl<const N: usize> core::fmt::Display for Metrics<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mm = |v: f64| v * 1e3;
        write!(f, "L2[e]=")?;
        for i in 0..N {
            write!(f, "{}{:.3}", if i > 0 { "/" } else { "" }, mm(self.l2_e[i]))?;
        }
        write!(f, " mm, max|e|=")?;
        for i in 0..N {
            write!(
                f,
                "{}{:.3}",
                if i > 0 { "/" } else { "" },
                mm(self.max_e[i])
            )?;
        }
        write!(
            f,
            " mm, L2[sigma]={:.3} mm, max|sigma|={:.3} mm, at limit {:.1} %, mean|du| {:.3} V, air {:.2} g",
            mm(self.l2_sigma),
            mm(self.max_sigma),
            100.0 * self.at_limit,
            self.mean_du,
            self.air * 1e3
        )
    }
}

pub fn to_f64<T: RealField + Copy>(v: T) -> f64 {
    // Every RealField used here (f32, f64) converts through its Display.
    nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN)
}

/// Run `ctrl` on `rig` following `traj` for `duration` s, metrics after
/// `settle` s: the engine's closed loop (`pneu_sim::run`) with its metrics
/// core as the observer.
pub fn run<T, C, Tr, const N: usize>(
    rig: &mut Rig<T, N>,
    ctrl: &mut C,
    traj: &Tr,
    duration: f64,
    settle: f64,
) -> Metrics<N>
where
    T: RealField + Copy,
    C: SyncController<T, N> + ?Sized,
    Tr: Trajectory<T>,
{
    let ts = to_f64(rig.config().ts);
    let steps = (duration / ts).round() as usize;
    let valve = rig.config().model.valve;
    let setup = MetricsSetup {
        ts,
        settle,
        load_window: None,
        u_min: valve.command_min,
        u_max: valve.command_max,
    };
    let mut core = MetricsCore::<T, N>::new(setup, &mut []);
    let outcome = pneu_sim::run(
        &Plan::plain(steps, ts),
        |_, t| Ok::<_, core::convert::Infallible>(traj.at(nalgebra::convert(t))),
        ctrl,
        rig,
        &mut core,
        &mut NoProbe,
    );
    let finite = matches!(outcome, Ok(o) if o.completed());
    let s = core.summary();
    Metrics {
        l2_e: s.l2_e.map(to_f64),
        max_e: s.max_e.map(to_f64),
        l2_sigma: to_f64(s.l2_sigma[0]),
        max_sigma: to_f64(s.max_sigma[0]),
        at_limit: to_f64(s.at_limit_fraction),
        mean_du: to_f64(s.mean_abs_du),
        air: to_f64(s.air),
        finite,
    }
}
