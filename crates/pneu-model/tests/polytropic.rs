//! `PolytropicLaw` (the controller's table-and-polynomial evaluation of
//! Eq. 6) against `exp(a ln ratio)` in f64 and against the f64 value for
//! f32, over every octave of the table and beyond it: sqrt(T) within 4
//! ulp, T (= T_s root^2, which doubles the root's error and rounds twice)
//! within 8 ulp.

use pneu_model::{polytropic_temperature, PolytropicLaw};

fn ulps64(a: f64, b: f64) -> u64 {
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
}

fn ulps32(a: f32, b: f32) -> u64 {
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
}

/// Pressures from 0.1 % to 400 % of the supply, geometric, plus the
/// octave and piece boundaries of the ratio.
fn pressures(ps: f64) -> Vec<f64> {
    let mut v: Vec<f64> = (0..20_000)
        .map(|i| ps * 1e-3 * (4000.0f64).powf(i as f64 / 19_999.0))
        .collect();
    for e in -9..3 {
        for j in 0..=8 {
            let r = 2f64.powi(e) * (1.0 + j as f64 / 8.0);
            v.push(r * ps * 0.8077);
        }
    }
    v
}

#[test]
fn f64_within_8_ulp_of_exp_ln() {
    let (ps, ts) = (7e5, 293.15);
    let mut worst = (0u64, 0u64);
    for n in [1.05, 1.2, 1.35, 1.4] {
        let law = PolytropicLaw::new(ts, n);
        for p in pressures(ps) {
            let (t, root) = law.temperature_and_root(p, ps);
            let want = polytropic_temperature(p, ps, ts, n);
            let ratio = p / (ps * 0.8077);
            let want_root = ts.sqrt() * ((n - 1.0) / (2.0 * n) * ratio.ln()).exp();
            worst.0 = worst.0.max(ulps64(t, want));
            worst.1 = worst.1.max(ulps64(root, want_root));
        }
    }
    println!(
        "f64: T within {} ulp, sqrt(T) within {} ulp",
        worst.0, worst.1
    );
    assert!(worst.0 <= 8 && worst.1 <= 4, "{worst:?}");
}

#[test]
fn f32_within_8_ulp_of_the_f64_value() {
    let (ps, ts) = (7e5f32, 293.15f32);
    let mut worst = (0u64, 0u64);
    for n in [1.05f32, 1.2, 1.35, 1.4] {
        let law = PolytropicLaw::new(ts, n);
        for p in pressures(ps as f64) {
            let p = p as f32;
            let (t, root) = law.temperature_and_root(p, ps);
            let (p64, ps64, ts64, n64) = (p as f64, ps as f64, ts as f64, n as f64);
            let want = polytropic_temperature(p64, ps64, ts64, n64) as f32;
            let ratio = p64 / (ps64 * 0.8077);
            let want_root = (ts64.sqrt() * ((n64 - 1.0) / (2.0 * n64) * ratio.ln()).exp()) as f32;
            worst.0 = worst.0.max(ulps32(t, want));
            worst.1 = worst.1.max(ulps32(root, want_root));
        }
    }
    println!(
        "f32: T within {} ulp, sqrt(T) within {} ulp",
        worst.0, worst.1
    );
    assert!(worst.0 <= 8 && worst.1 <= 4, "{worst:?}");
}

#[test]
fn bad_input_gives_the_supply_temperature() {
    let law = PolytropicLaw::new(293.15f64, 1.35);
    for p in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(law.temperature_and_root(p, 7e5), (293.15, 293.15f64.sqrt()));
    }
}
