//! JSON round trips of the configurations and the error of a misspelt
//! field (feature `serde`).
#![cfg(feature = "serde")]

use nalgebra::Vector3;
use rlse::{FilterConfig, RlsConfig};

fn config() -> RlsConfig<f64, 3> {
    RlsConfig {
        gamma0: Vector3::repeat(100.0),
        forgetting: 0.1,
        normalization: 0.1,
        rate_limit: Vector3::repeat(10.0),
        covariance_bound: 1000.0,
        theta_min: Vector3::new(0.0, 0.0, -100.0),
        theta_max: Vector3::new(300.0, 250.0, 100.0),
        theta0: Vector3::new(100.0, 80.0, 0.0),
        ts: 1e-3,
    }
}

#[test]
fn configurations_round_trip_through_json() {
    let c = config();
    let s = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<RlsConfig<f64, 3>>(&s).unwrap(), c);
    let f = FilterConfig::<f64>::paper();
    let s = serde_json::to_string(&f).unwrap();
    assert_eq!(serde_json::from_str::<FilterConfig<f64>>(&s).unwrap(), f);
    let v = serde_json::to_value(c).unwrap();
    assert_eq!(v["theta_max"], serde_json::json!([300.0, 250.0, 100.0]));
}

#[test]
fn misspelt_field_and_wrong_length_are_errors() {
    let mut v = serde_json::to_value(config()).unwrap();
    let obj = v.as_object_mut().unwrap();
    let f = obj.remove("forgetting").unwrap();
    obj.insert("forgeting".into(), f);
    let e = serde_json::from_value::<RlsConfig<f64, 3>>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `forgeting`"), "{e}");
    let mut v = serde_json::to_value(config()).unwrap();
    v["theta0"] = serde_json::json!([1.0, 2.0]);
    assert!(serde_json::from_value::<RlsConfig<f64, 3>>(v).is_err());
    let e = serde_json::from_str::<FilterConfig<f64>>(
        r#"{"pole": 1, "natural_frequency": 2, "damping": 1, "zeta": 1}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("unknown field `zeta`"), "{e}");
}
