//! Memory footprint of the controller and the rig: prints
//! `core::mem::size_of` of each and asserts sane bounds (everything is
//! fixed-size and lives on the stack or in a static on a microcontroller).
//!
//! `cargo test --test footprint -- --nocapture` shows the table.

use core::mem::size_of;

use diarc::pid::Pid;
use diarc::{Controller, Diagnostics, Diarc, DiarcState, Output};
use pneu_model::Rig;

/// Upper bound for any one of these values.
const LIMIT: usize = 16 * 1024;

struct Row {
    name: &'static str,
    size: usize,
}

fn rows() -> Vec<Row> {
    macro_rules! row {
        ($t:ty) => {
            Row {
                name: stringify!($t),
                size: size_of::<$t>(),
            }
        };
    }
    vec![
        row!(Controller<f32, 2>),
        row!(Controller<f64, 2>),
        row!(Controller<f32, 4>),
        row!(Controller<f64, 4>),
        row!(Diarc<f32, 2>),
        row!(Diarc<f64, 2>),
        row!(DiarcState<f32, 2>),
        row!(DiarcState<f64, 2>),
        row!(DiarcState<f64, 4>),
        row!(Output<f32, 2>),
        row!(Output<f64, 2>),
        row!(Diagnostics<f64, 2>),
        row!(Pid<f32, 2>),
        row!(Pid<f64, 2>),
        row!(Rig<f32, 2>),
        row!(Rig<f64, 2>),
        row!(Rig<f64, 4>),
    ]
}

#[test]
fn footprint_is_small_and_reported() {
    let rows = rows();
    println!("{:<24} {:>8}", "type", "bytes");
    for r in &rows {
        println!("{:<24} {:>8}", r.name, r.size);
    }
    for r in &rows {
        assert!(
            r.size < LIMIT,
            "{} is {} bytes, over {} bytes",
            r.name,
            r.size,
            LIMIT
        );
    }
    // f32 halves the scalars: an f32 type is at most ~60 % of its f64 twin
    // (a field kept in f64 by mistake would show here).
    for (a, b) in [
        (
            size_of::<Controller<f32, 2>>(),
            size_of::<Controller<f64, 2>>(),
        ),
        (size_of::<Rig<f32, 2>>(), size_of::<Rig<f64, 2>>()),
        (size_of::<Pid<f32, 2>>(), size_of::<Pid<f64, 2>>()),
    ] {
        assert!(10 * a <= 6 * b, "f32 {a} bytes vs f64 {b} bytes");
    }
}

#[test]
fn footprint_is_consistent() {
    // The controller is exactly its configuration plus its state (nothing
    // hidden on the side), and f32 is no larger than f64.
    assert!(
        size_of::<Controller<f64, 2>>()
            >= size_of::<Diarc<f64, 2>>() + size_of::<DiarcState<f64, 2>>()
    );
    assert!(
        size_of::<Controller<f64, 2>>()
            <= size_of::<Diarc<f64, 2>>() + size_of::<DiarcState<f64, 2>>() + 16
    );
    assert!(size_of::<Controller<f32, 2>>() <= size_of::<Controller<f64, 2>>());
    assert!(size_of::<DiarcState<f32, 2>>() <= size_of::<DiarcState<f64, 2>>());
    assert!(size_of::<Rig<f32, 2>>() <= size_of::<Rig<f64, 2>>());
    // The state per axis does not grow with N beyond linear.
    assert!(size_of::<DiarcState<f64, 4>>() <= 2 * size_of::<DiarcState<f64, 2>>() + 64);
}
