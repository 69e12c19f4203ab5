//! Flow function, temperature and valve map against docs/model.md §2.4-2.5 and the
//! reference vectors.

use pneu_model::{polytropic_temperature, Gas, ValveMap};
use proptest::prelude::*;

fn vectors() -> serde_json::Value {
    let text = include_str!("../../../tests/data/spec_vectors.json");
    serde_json::from_str(text).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        ((a - b) / b).abs()
    }
}

#[test]
fn flow_function_matches_reference_vectors() {
    let v = vectors();
    let gas = Gas::<f64>::paper();
    assert!(rel(gas.flow_constant(), v["constants"]["C1"].as_f64().unwrap()) < 1e-12);
    for case in v["flow_function"]["cases"].as_array().unwrap() {
        let pu = case["p_u"].as_f64().unwrap();
        let pd = case["p_d"].as_f64().unwrap();
        let tu = case["T_u"].as_f64().unwrap();
        let expect = case["K_q"].as_f64().unwrap();
        let got = gas.mass_flux(pu, pd, tu);
        assert!(rel(got, expect) < 1e-9, "{pu} {pd} {tu}: {got} vs {expect}");
    }
}

#[test]
fn polytropic_temperature_matches_reference_vectors() {
    let v = vectors();
    for case in v["polytropic_temperature"].as_array().unwrap() {
        let p = case["p"].as_f64().unwrap();
        let t = case["T"].as_f64().unwrap();
        let got = polytropic_temperature(p, 7e5, 300.0, 1.35);
        assert!(rel(got, t) < 1e-9, "{p}: {got} vs {t}");
    }
}

#[test]
fn flow_is_zero_at_equal_pressures_and_defined_for_bad_input() {
    let gas = Gas::<f64>::paper();
    for p in [1e3, 1e5, 4e5, 7e5, 1e7] {
        assert_eq!(gas.mass_flux(p, p, 300.0), 0.0);
    }
    for (pu, pd, t) in [
        (f64::NAN, 1e5, 300.0),
        (7e5, f64::NAN, 300.0),
        (7e5, 1e5, f64::NAN),
        (-1.0, 1e5, 300.0),
        (7e5, 1e5, 0.0),
        (f64::INFINITY, 1e5, 300.0),
    ] {
        assert!(gas.mass_flux(pu, pd, t).is_finite(), "{pu} {pd} {t}");
    }
}

/// The isentropic nozzle: mdot/A = p_u sqrt(2 gamma / (R T (gamma-1)) (r^(2/gamma) - r^((gamma+1)/gamma))).
fn isentropic(pu: f64, pd: f64, t: f64) -> f64 {
    let g = 1.4;
    let r = 287.0;
    let ratio = pd / pu;
    pu * (2.0 * g / (r * t * (g - 1.0)) * (ratio.powf(2.0 / g) - ratio.powf((g + 1.0) / g))).sqrt()
}

#[test]
fn subsonic_branch_follows_the_isentropic_nozzle_within_half_a_percent() {
    let gas = Gas::<f64>::paper();
    let mut worst: f64 = 0.0;
    // Subsonic range up to where the laminar branch takes over.
    let mut ratio = 0.53;
    while ratio <= 0.99 {
        let got = gas.mass_flux(7e5, 7e5 * ratio, 300.0);
        let nozzle = isentropic(7e5, 7e5 * ratio, 300.0);
        worst = worst.max(rel(got, nozzle));
        ratio += 0.001;
    }
    assert!(worst < 5e-3, "worst relative deviation {worst}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn flow_is_antisymmetric_and_finite(pu in 1.0f64..2e7, pd in 1.0f64..2e7, t in 1.0f64..2000.0) {
        let gas = Gas::<f64>::paper();
        let f = gas.mass_flux(pu, pd, t);
        let b = gas.mass_flux(pd, pu, t);
        prop_assert!(f.is_finite());
        prop_assert!((f + b).abs() <= 1e-12 * f.abs().max(1e-300));
        prop_assert!(f.signum() == (pu - pd).signum() || f == 0.0);
    }

    #[test]
    fn flow_is_continuous_in_the_pressures(pu in 1e4f64..1e7, ratio in 0.0f64..1.0) {
        // Continuity everywhere, in particular across p_r and lambda: a tiny
        // change of the downstream pressure changes the flux only a little.
        let gas = Gas::<f64>::paper();
        let choked = gas.flow_constant() * pu / 300f64.sqrt();
        let pd = pu * ratio;
        let dp = pu * 1e-9;
        let jump = (gas.mass_flux(pu, pd + dp, 300.0) - gas.mass_flux(pu, pd, 300.0)).abs();
        // Steepest slope of the law is at the laminar branch: choked*k/(1-lambda) per unit ratio.
        prop_assert!(jump <= choked * 70.0 * 1e-9 + 1e-12, "jump {jump}");
    }

    #[test]
    fn flow_is_monotone_in_the_pressure_ratio(pu in 1e4f64..1e7, r1 in 0.0f64..1.0, r2 in 0.0f64..1.0) {
        let gas = Gas::<f64>::paper();
        let (lo, hi) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
        // A higher downstream pressure never gives more flow.
        prop_assert!(gas.mass_flux(pu, pu * hi, 300.0) <= gas.mass_flux(pu, pu * lo, 300.0));
    }

    #[test]
    fn valve_inverse_undoes_the_map_on_its_monotone_part(offset in 0.15f64..5.0) {
        let map = ValveMap::<f64>::paper();
        let back = map.offset_for_area(map.area(offset));
        prop_assert!((back - offset).abs() < 1e-9, "{offset} -> {back}");
    }
}

#[test]
fn flow_continuity_at_the_branch_points() {
    let gas = Gas::<f64>::paper();
    for edge in [0.528, 0.999] {
        let below = gas.mass_flux(1.0e6, 1.0e6 * (edge - 1e-12), 300.0);
        let above = gas.mass_flux(1.0e6, 1.0e6 * (edge + 1e-12), 300.0);
        assert!(rel(above, below) < 1e-6, "{edge}: {below} {above}");
    }
}

#[test]
fn valve_map_ends_and_inverse_edges() {
    let map = ValveMap::<f64>::paper();
    assert_eq!(map.area(0.0), 2e-7);
    assert_eq!(map.area(0.1), 2e-7);
    assert!((map.area(5.0) - 1.2e-5).abs() < 1e-18);
    assert!((map.area(7.0) - 1.2e-5).abs() < 1e-18);
    assert_eq!(map.offset_for_area(1e-7), 0.0);
    assert_eq!(map.offset_for_area(1.0), 5.0);
    assert_eq!(map.offset_for_area(f64::NAN), 5.0);
    assert!(ValveMap::new(&[0.0, 1.0, 0.5], &[0.0, 1.0, 2.0], 5.0, 0.0, 10.0).is_err());
    assert_eq!(
        ValveMap::new(&[0.0, 1.0], &[2.0, 1.0], 5.0, 0.0, 10.0),
        Err(pneu_model::Error::NotMonotone("valve_map.areas"))
    );
}
