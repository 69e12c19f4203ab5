//! Closed-loop runner and the SPEC 6 metrics shared by the tests.
#![allow(dead_code)]

use diarc::{Reference, SyncController, Trajectory};
use nalgebra::{RealField, SVector};
use pneu_model::Rig;

/// Metrics of one run (SPEC 6), over t >= settle.
#[derive(Clone, Debug)]
pub struct Metrics<const N: usize> {
    pub l2_e: [f64; N],
    pub max_e: [f64; N],
    pub l2_sigma: f64,
    pub max_sigma: f64,
    /// Fraction of periods with some command at a limit (0 or 10 V).
    pub at_limit: f64,
    /// Mean |u(k) - u(k-1)| over axes and periods, V.
    pub mean_du: f64,
    /// Air taken from the supply, kg.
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

/// Run `ctrl` on `rig` following `traj` for `duration` s, metrics after `settle` s.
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
    run_with(rig, ctrl, traj, duration, settle, |_, _, _| {})
}

/// As [`run`], calling `hook(k, rig, u)` after each period's command.
pub fn run_with<T, C, Tr, F, const N: usize>(
    rig: &mut Rig<T, N>,
    ctrl: &mut C,
    traj: &Tr,
    duration: f64,
    settle: f64,
    mut hook: F,
) -> Metrics<N>
where
    T: RealField + Copy,
    C: SyncController<T, N> + ?Sized,
    Tr: Trajectory<T>,
    F: FnMut(usize, &mut Rig<T, N>, &SVector<T, N>),
{
    let ts = to_f64(rig.config().ts);
    let steps = (duration / ts).round() as usize;
    let mut sum_e2 = [0.0; N];
    let mut max_e = [0.0f64; N];
    let (mut sum_s2, mut max_s) = (0.0, 0.0f64);
    let (mut n, mut lim, mut du_sum) = (0usize, 0usize, 0.0);
    let mut u_prev: Option<SVector<T, N>> = None;
    let mut finite = true;
    let air0 = to_f64(rig.air_consumed());
    for k in 0..steps {
        let t = k as f64 * ts;
        let m = rig.measure();
        let r: Reference<T> = traj.at(nalgebra::convert(t));
        let u = ctrl.step(&m, &r);
        finite &= u.iter().all(|v| v.is_finite());
        hook(k, rig, &u);
        // Metrics on the true positions at the sampling instant.
        if t >= settle - 1e-12 {
            let truth = rig.truth();
            let e: [f64; N] = core::array::from_fn(|i| to_f64(truth.x[i]) - to_f64(r.x));
            for i in 0..N {
                sum_e2[i] += e[i] * e[i];
                max_e[i] = max_e[i].max(e[i].abs());
            }
            if N >= 2 {
                let s = e[0] - e[1];
                sum_s2 += s * s;
                max_s = max_s.max(s.abs());
            }
            let at = u.iter().any(|v| {
                let v = to_f64(*v);
                v <= 0.0 || v >= 10.0
            });
            lim += at as usize;
            if let Some(p) = u_prev {
                du_sum += (0..N)
                    .map(|i| (to_f64(u[i]) - to_f64(p[i])).abs())
                    .sum::<f64>()
                    / N as f64;
            }
            n += 1;
        }
        u_prev = Some(u);
        rig.step(&u);
    }
    let nf = n.max(1) as f64;
    Metrics {
        l2_e: core::array::from_fn(|i| (sum_e2[i] / nf).sqrt()),
        max_e,
        l2_sigma: (sum_s2 / nf).sqrt(),
        max_sigma: max_s,
        at_limit: lim as f64 / nf,
        mean_du: du_sum / nf,
        air: to_f64(rig.air_consumed()) - air0,
        finite,
    }
}
