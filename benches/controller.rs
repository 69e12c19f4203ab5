//! One controller period: DIARC (Steps 1-3, the fast compensation and both
//! RLS estimators with their regressor filters, i.e. `Controller::update`)
//! for f64 and f32, N = 2 and N = 4, the extended controller
//! (`diarc::extended`), DIARC with its 3-parameter estimator held, DIARC
//! with its estimator updates spread over the axes
//! (`LawOptions::estimation_stride` = N), and the PID baseline.
//!
//! Inputs are recorded closed-loop trajectories (2000 periods of sine-0.25
//! on `Rig::paper_like()`), replayed in order from the controller's initial
//! state, so every period takes the branches of a real run (valve
//! direction, clamps, projections, estimator rate limits). When the
//! recording wraps, the controller restarts from its initial state.
//!
//! `cargo bench --bench controller`

mod common;

use std::hint::black_box;

use common::{Cursor, Recording};
use criterion::{criterion_group, criterion_main, Criterion};
use diarc::extended::Extended;
use diarc::pid::{Pid, PidConfig};
use diarc::{Controller, DiarcConfig, LawOptions, Reference, SyncController, ValveDirection};
use nalgebra::RealField;
use pneu_model::Measurement;

/// Replay `rec` through `period`, one recorded period per iteration, from a
/// copy of `fresh`; when the recording wraps the controller restarts from
/// `fresh`, so every timed period is a period of the recorded run. The
/// result goes back to criterion, which black-boxes it.
fn bench_replay<C: Copy, T: RealField + Copy, const N: usize, O>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
    fresh: C,
    mut period: impl FnMut(&mut C, &Measurement<T, N>, &Reference<T>) -> O,
) {
    let mut ctrl = fresh;
    let mut cursor = Cursor::new(rec.len());
    c.bench_function(id, |b| {
        b.iter(|| {
            let (k, restart) = cursor.advance();
            if restart {
                ctrl = fresh;
            }
            period(
                &mut ctrl,
                black_box(&rec.measurements[k]),
                black_box(&rec.references[k]),
            )
        })
    });
}

/// `Controller::update`: the full `Output`, diagnostics included.
fn bench_diarc<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
) {
    let fresh = Controller::<T, N>::paper().expect("paper configuration is valid");
    bench_replay(c, id, rec, fresh, |ctrl, m, r| ctrl.update(m, r));
}

/// The same through `SyncController::step` (commands only: the compiler may
/// drop diagnostics nobody reads).
fn bench_diarc_step<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
) {
    let fresh = Controller::<T, N>::paper().expect("paper configuration is valid");
    bench_replay(c, id, rec, fresh, |ctrl, m, r| ctrl.step(m, r));
}

/// `Controller::update` with `opts` beyond the paper's law.
fn bench_diarc_with<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
    opts: LawOptions<T>,
) {
    let fresh = Controller::<T, N>::with_options(DiarcConfig::paper(), opts)
        .expect("paper configuration with these options is valid");
    bench_replay(c, id, rec, fresh, |ctrl, m, r| ctrl.update(m, r));
}

/// The theta1 estimator (the 3-parameter RLS of each axis) held:
/// `LawOptions::estimation_min_speed` at a speed no axis reaches. The
/// regressor filters and the theta2 estimator run as in `diarc`, so the
/// difference to `diarc` is what the two 3-parameter updates cost
/// (docs/cost.md, "The law without its estimators").
fn theta1_held<T: RealField + Copy>() -> LawOptions<T> {
    LawOptions {
        estimation_min_speed: nalgebra::convert(1e30),
        ..LawOptions::paper()
    }
}

/// The axes' estimator updates spread over `stride` periods
/// (`LawOptions::estimation_stride`): with `stride` = N one axis's RLS
/// updates per period (every period the same work), with a larger stride
/// some periods update none; the regressor filters of every axis run
/// every period.
fn strided<T: RealField + Copy>(stride: u32) -> LawOptions<T> {
    LawOptions {
        estimation_stride: stride,
        ..LawOptions::paper()
    }
}

/// `Extended::update` (`diarc::extended` with `ExtendedConfig::paper_like()`:
/// desired compensation, gated estimation, integral action), on the DIARC
/// recording (the inputs are a real closed loop's; the commands differ).
fn bench_extended<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
) {
    let fresh = Extended::<T, N>::paper_like().expect("paper-like extension is valid");
    bench_replay(c, id, rec, fresh, |ctrl, m, r| ctrl.update(m, r));
}

fn bench_pid<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
) {
    let fresh = Pid::<T, N>::new(PidConfig::tuned()).expect("tuned PID configuration is valid");
    bench_replay(c, id, rec, fresh, |pid, m, r| pid.update(m, r));
}

/// Replay `rec` once outside the timing and summarize which branches the
/// controller took; with `exact`, also check that it reproduces the
/// recorded commands bit for bit (so the benched periods are the recorded
/// closed loop's periods).
fn check_replay<T: RealField + Copy, const N: usize>(
    label: &str,
    rec: &Recording<T, N>,
    exact: bool,
) {
    let mut ctrl = Controller::<T, N>::paper().expect("paper configuration is valid");
    let (mut towards_a, mut towards_b, mut clamped, mut faults) = (0usize, 0usize, 0usize, 0usize);
    let (mut dc1_projected, mut est_nonzero_rate) = (0usize, 0usize);
    for k in 0..rec.len() {
        let out = ctrl.update(&rec.measurements[k], &rec.references[k]);
        let d = &out.diagnostics;
        if exact {
            assert_eq!(
                out.u, rec.commands[k],
                "{label}: replay differs from the recording at period {k}"
            );
        }
        faults += usize::from(d.fault.is_some());
        for i in 0..N {
            match d.valve_direction[i] {
                ValveDirection::TowardsA => towards_a += 1,
                ValveDirection::TowardsB => towards_b += 1,
            }
            clamped += usize::from(d.u_unclamped[i] != out.u[i]);
            dc1_projected += usize::from(d.dc1_rate[i] == T::zero());
            est_nonzero_rate += usize::from(d.theta1_rate[i].iter().any(|v| *v != T::zero()));
        }
    }
    eprintln!(
        "{label}: {} periods x {N} axes replayed{}: towards A {towards_a}, towards B {towards_b}, \
         clamped {clamped}, dc1 rate projected to 0 {dc1_projected}, theta1 moving {est_nonzero_rate}, \
         faults {faults}",
        rec.len(),
        if exact { " (commands bit-identical)" } else { "" },
    );
    assert_eq!(faults, 0, "{label}: the replay raised faults");
}

fn controller_period(c: &mut Criterion) {
    let rec2 = common::record_diarc::<f64, 2>();
    let rec2_32 = common::to_f32(&rec2);
    let rec4 = common::record_diarc::<f64, 4>();
    let rec4_32 = common::to_f32(&rec4);
    check_replay("diarc f64 N=2", &rec2, true);
    check_replay("diarc f32 N=2", &rec2_32, false);
    check_replay("diarc f64 N=4", &rec4, true);
    check_replay("diarc f32 N=4", &rec4_32, false);

    bench_diarc(c, "controller_period/diarc/f64/N2", &rec2);
    bench_diarc(c, "controller_period/diarc/f32/N2", &rec2_32);
    bench_diarc(c, "controller_period/diarc/f64/N4", &rec4);
    bench_diarc(c, "controller_period/diarc/f32/N4", &rec4_32);
    bench_diarc_step(c, "controller_period/diarc_step/f64/N2", &rec2);
    bench_diarc_step(c, "controller_period/diarc_step/f32/N2", &rec2_32);
    bench_extended(c, "controller_period/extended/f64/N2", &rec2);
    bench_extended(c, "controller_period/extended/f32/N2", &rec2_32);
    bench_diarc_with(
        c,
        "controller_period/diarc_theta1_held/f64/N2",
        &rec2,
        theta1_held(),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_theta1_held/f32/N2",
        &rec2_32,
        theta1_held(),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_stride2/f64/N2",
        &rec2,
        strided(2),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_stride2/f32/N2",
        &rec2_32,
        strided(2),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_stride8/f64/N2",
        &rec2,
        strided(8),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_stride8/f32/N2",
        &rec2_32,
        strided(8),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_stride4/f64/N4",
        &rec4,
        strided(4),
    );
    bench_diarc_with(
        c,
        "controller_period/diarc_stride4/f32/N4",
        &rec4_32,
        strided(4),
    );

    let pid2 = common::record_pid::<f64, 2>();
    let pid2_32 = common::to_f32(&pid2);
    bench_pid(c, "controller_period/pid/f64/N2", &pid2);
    bench_pid(c, "controller_period/pid/f32/N2", &pid2_32);
}

criterion_group! {
    name = benches;
    config = common::quick();
    targets = controller_period
}
criterion_main!(benches);
