//! One period of the simulated rig, `Rig::paper_like()` (ideal-gas
//! chambers, stick-slip Stribeck friction, 150 Hz spool, leakage; 4
//! sub-steps of 0.25 ms of the W-method per axis), f64 and f32, N = 2 (and
//! N = 4 in f64); the same rig with the previous integrator (classical
//! RK4, 5 sub-steps of 0.2 ms; f64, N = 2) for comparison; and one sensor
//! read (`Rig::measure`, the noise draws).
//!
//! The valve commands are those of a recorded closed loop (DIARC, paper
//! gains, sine-0.25, 2000 periods) on a rig of the same type, replayed from
//! the rig's initial state: the rig retraces the recorded trajectory
//! exactly (stick and slip, both valve directions; the RK4 rig follows it
//! closely, not to the bit). When the recording wraps, the rig restarts
//! from its initial state.
//!
//! `cargo bench --bench rig`

mod common;

use std::hint::black_box;

use common::{Cursor, Recording};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::RealField;
use pneu_model::rig::Integrator;
use pneu_model::{Rig, RigConfig};

fn bench_step<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
) {
    bench_rig(c, id, rec, Rig::<T, N>::paper_like());
}

fn bench_rig<T: RealField + Copy, const N: usize>(
    c: &mut Criterion,
    id: &str,
    rec: &Recording<T, N>,
    fresh: Rig<T, N>,
) {
    let mut rig = fresh.clone();
    let mut cursor = Cursor::new(rec.len());
    c.bench_function(id, |b| {
        b.iter(|| {
            let (k, restart) = cursor.advance();
            if restart {
                rig.clone_from(&fresh);
            }
            rig.step(black_box(&rec.commands[k]));
        })
    });
    black_box(rig.truth());
}

fn rig_period(c: &mut Criterion) {
    let rec2 = common::record_diarc::<f64, 2>();
    let rec2_32 = common::record_diarc::<f32, 2>();
    let rec4 = common::record_diarc::<f64, 4>();

    bench_step(c, "rig_period/paper_like/f64/N2", &rec2);
    bench_step(c, "rig_period/paper_like/f32/N2", &rec2_32);
    bench_step(c, "rig_period/paper_like/f64/N4", &rec4);

    let mut old = RigConfig::<f64, 2>::paper_like();
    old.integrator = Integrator::Rk4;
    old.max_substep = 2e-4;
    let old = Rig::new(old, 0).expect("valid configuration");
    bench_rig(c, "rig_period/paper_like_rk4_0.2ms/f64/N2", &rec2, old);

    let mut rig = Rig::<f64, 2>::paper_like();
    c.bench_function("rig_measure/paper_like/f64/N2", |b| {
        b.iter(|| black_box(&mut rig).measure())
    });
}

criterion_group! {
    name = benches;
    config = common::quick();
    targets = rig_period
}
criterion_main!(benches);
