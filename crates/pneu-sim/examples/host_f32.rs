//! The host side of the firmware comparison: runs
//! [`pneu_sim::run_paper_sine`] and [`pneu_sim::run_extended_sine`] in f32
//! with [`LoopSetup::FIRMWARE`] and prints the metrics lines exactly as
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
    run_extended_sine, run_paper_sine, write_footprint, write_metrics, write_metrics_tagged,
    LoopSetup, NoProbe,
};

fn main() {
    let mut setup = LoopSetup::FIRMWARE;
    if let Ok(p) = std::env::var("PNEU_PERIODS") {
        match p.parse() {
            Ok(p) => setup = setup.with_periods(p),
            Err(_) => {
                eprintln!("PNEU_PERIODS must be a decimal number, got {p:?}");
                std::process::exit(2);
            }
        }
    }
    let m = match run_paper_sine::<f32, _>(&setup, &mut NoProbe) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("configuration error: {e}");
            std::process::exit(2);
        }
    };
    let mut line = String::new();
    write_metrics(&mut line, &setup, &m).expect("format");
    println!("{line}");
    let x = match run_extended_sine::<f32, _>(&setup, &mut NoProbe) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("configuration error: {e}");
            std::process::exit(2);
        }
    };
    line.clear();
    write_metrics_tagged(&mut line, " extended", &setup, &x).expect("format");
    println!("{line}");
    let mut setup10 = LoopSetup::FIRMWARE_10KHZ;
    if let Ok(p) = std::env::var("PNEU_PERIODS_10KHZ") {
        match p.parse() {
            Ok(p) => setup10 = setup10.with_periods(p),
            Err(_) => {
                eprintln!("PNEU_PERIODS_10KHZ must be a decimal number, got {p:?}");
                std::process::exit(2);
            }
        }
    }
    let k = match run_paper_sine::<f32, _>(&setup10, &mut NoProbe) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("configuration error: {e}");
            std::process::exit(2);
        }
    };
    line.clear();
    write_metrics_tagged(&mut line, " 10khz", &setup10, &k).expect("format");
    println!("{line}");
    line.clear();
    write_footprint(&mut line).expect("format");
    println!("{line}");
    if !m.is_finite() || !x.is_finite() || !k.is_finite() {
        eprintln!("run did not complete with finite metrics");
        std::process::exit(1);
    }
}
