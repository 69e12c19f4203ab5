//! The host side of the firmware comparison: runs
//! [`pneu_sim::run_paper_sine`], [`pneu_sim::run_extended_sine`] and DIARC
//! with its estimator updates spread over the two axes
//! ([`pneu_sim::run_paper_sine_with`], `estimation_stride` 2) in f32 with
//! [`LoopSetup::FIRMWARE`], then DIARC at 10 kHz, and prints the metrics lines exactly as
//! `firmware/` prints them (plus the footprint line, which is
//! target-dependent and not compared).
//!
//! ```text
//! cargo run --release --manifest-path crates/pneu-sim/Cargo.toml --example host_f32
//! ```
//!
//! `PNEU_PERIODS` (environment) overrides the number of periods, as it does
//! for the firmware build.

use pneu_sim::{
    run_extended_sine, run_paper_sine, run_paper_sine_with, write_footprint, write_metrics,
    write_metrics_tagged, LoopSetup, NoProbe,
};

/// The metrics of a run, or the configuration error printed and exit 2.
fn loaded<M>(run: Result<M, diarc::Error>) -> M {
    run.unwrap_or_else(|e| {
        eprintln!("configuration error: {e}");
        std::process::exit(2);
    })
}

/// `setup` with the number of periods from the environment variable
/// `var`, if set (exit 2 if it is not a decimal number).
fn periods_from(var: &str, setup: LoopSetup) -> LoopSetup {
    match std::env::var(var) {
        Ok(p) => match p.parse() {
            Ok(p) => setup.with_periods(p),
            Err(_) => {
                eprintln!("{var} must be a decimal number, got {p:?}");
                std::process::exit(2);
            }
        },
        Err(_) => setup,
    }
}

fn main() {
    let setup = periods_from("PNEU_PERIODS", LoopSetup::FIRMWARE);
    let m = loaded(run_paper_sine::<f32, _>(&setup, &mut NoProbe));
    let mut line = String::new();
    write_metrics(&mut line, &setup, &m).expect("format");
    println!("{line}");
    let x = loaded(run_extended_sine::<f32, _>(&setup, &mut NoProbe));
    line.clear();
    write_metrics_tagged(&mut line, " extended", &setup, &x).expect("format");
    println!("{line}");
    let opts = diarc::LawOptions {
        estimation_stride: 2,
        ..diarc::LawOptions::paper()
    };
    let s2 = loaded(run_paper_sine_with::<f32, _>(&setup, opts, &mut NoProbe));
    line.clear();
    write_metrics_tagged(&mut line, " stride2", &setup, &s2).expect("format");
    println!("{line}");
    let setup10 = periods_from("PNEU_PERIODS_10KHZ", LoopSetup::FIRMWARE_10KHZ);
    let k = loaded(run_paper_sine::<f32, _>(&setup10, &mut NoProbe));
    line.clear();
    write_metrics_tagged(&mut line, " 10khz", &setup10, &k).expect("format");
    println!("{line}");
    line.clear();
    write_footprint(&mut line).expect("format");
    println!("{line}");
    if !m.is_finite() || !x.is_finite() || !s2.is_finite() || !k.is_finite() {
        eprintln!("run did not complete with finite metrics");
        std::process::exit(1);
    }
}
