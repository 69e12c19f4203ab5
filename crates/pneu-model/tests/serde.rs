//! JSON round trips of the configuration presets and the errors of bad
//! files (feature `serde`).
#![cfg(feature = "serde")]

use pneu_model::{AxisTruth, PlantModel, RigConfig, ValveMap};

fn round_trip<C>(c: &C) -> C
where
    C: serde::Serialize + serde::de::DeserializeOwned,
{
    let s = serde_json::to_string_pretty(c).unwrap();
    serde_json::from_str(&s).unwrap()
}

#[test]
fn presets_round_trip_through_json() {
    for cfg in [
        RigConfig::<f64, 2>::paper_like(),
        RigConfig::harsh(),
        RigConfig::ideal(),
    ] {
        assert_eq!(round_trip(&cfg), cfg);
    }
    let four = RigConfig::<f64, 4>::paper_like();
    assert_eq!(round_trip(&four), four);
    let f32_cfg = RigConfig::<f32, 3>::paper_like();
    assert_eq!(round_trip(&f32_cfg), f32_cfg);
    let model = PlantModel::<f64>::paper();
    assert_eq!(round_trip(&model), model);
}

#[test]
fn file_layout_uses_the_field_names() {
    let v = serde_json::to_value(RigConfig::<f64, 2>::paper_like()).unwrap();
    assert_eq!(v["axes"].as_array().map(Vec::len), Some(2));
    assert_eq!(v["axes"][1]["coulomb"], 75.0);
    assert_eq!(v["axes"][0]["friction"], "stribeck");
    assert_eq!(v["thermodynamics"], "ideal_gas");
    assert_eq!(v["model"]["supply_pressure"], 7e5);
    assert_eq!(
        v["model"]["valve"]["offsets"].as_array().map(Vec::len),
        Some(7)
    );
    assert_eq!(v["model"]["valve"]["centre"], 5.0);
}

#[test]
fn unknown_field_is_an_error_naming_it() {
    let mut v = serde_json::to_value(RigConfig::<f64, 2>::paper_like()).unwrap();
    v["axes"][0]["coulmb"] = 60.0.into();
    let e = serde_json::from_value::<RigConfig<f64, 2>>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `coulmb`"), "{e}");
    let mut v = serde_json::to_value(RigConfig::<f64, 2>::paper_like()).unwrap();
    v["sensors"]["noise"] = 1.0.into();
    let e = serde_json::from_value::<RigConfig<f64, 2>>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `noise`"), "{e}");
}

#[test]
fn wrong_number_of_axes_is_an_error() {
    let v = serde_json::to_value(RigConfig::<f64, 3>::paper_like()).unwrap();
    let e = serde_json::from_value::<RigConfig<f64, 2>>(v)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("invalid length 3, expected an array of 2 elements"),
        "{e}"
    );
    let v = serde_json::to_value(RigConfig::<f64, 2>::paper_like()).unwrap();
    let e = serde_json::from_value::<RigConfig<f64, 3>>(v)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("invalid length 2, expected an array of 3 elements"),
        "{e}"
    );
    let one: [AxisTruth<f64>; 1] = [RigConfig::<f64, 1>::paper_like().axes[0]];
    let s = serde_json::to_string(&pneu_model::serde_array::Array(one)).unwrap();
    let back: pneu_model::serde_array::Array<AxisTruth<f64>, 1> = serde_json::from_str(&s).unwrap();
    assert_eq!(back.0, one);
}

#[test]
fn valve_table_is_validated_when_read() {
    let mut v = serde_json::to_value(ValveMap::<f64>::paper()).unwrap();
    v["areas"][3] = 1e-9.into(); // decreasing
    let e = serde_json::from_value::<ValveMap<f64>>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("valve_map.areas"), "{e}");
    let mut v = serde_json::to_value(ValveMap::<f64>::paper()).unwrap();
    v["offsets"] = (0..17).map(f64::from).collect::<Vec<_>>().into();
    v["areas"] = (0..17).map(f64::from).collect::<Vec<_>>().into();
    let e = serde_json::from_value::<ValveMap<f64>>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at most 16"), "{e}");
    // A measured table with other points reads back as built.
    let m = ValveMap::new(&[0.0, 0.1, 5.0], &[1e-7, 1e-7, 1e-5], 5.0, 0.0, 10.0).unwrap();
    assert_eq!(round_trip(&m), m);
}
