//! JSON round trips of the configuration presets and the errors of bad
//! files (feature `serde`).
#![cfg(feature = "serde")]

use diarc::extended::{Breakaway, ExtendedConfig};
use diarc::pid::PidConfig;
use diarc::trajectory::{MultiSine, Sine};
use diarc::{Coupling, DiarcConfig, LawOptions};

fn round_trip<C>(c: &C) -> C
where
    C: serde::Serialize + serde::de::DeserializeOwned,
{
    let s = serde_json::to_string_pretty(c).unwrap();
    serde_json::from_str(&s).unwrap()
}

#[test]
fn presets_round_trip_through_json() {
    for c in [
        DiarcConfig::<f64, 2>::paper(),
        DiarcConfig::tuned(),
        DiarcConfig::tuned_harsh(),
        DiarcConfig::paper().uncoupled(),
    ] {
        assert_eq!(round_trip(&c), c);
    }
    let c3 = DiarcConfig::<f64, 3>::paper();
    assert_eq!(round_trip(&c3), c3);
    let c32 = DiarcConfig::<f32, 2>::paper();
    assert_eq!(round_trip(&c32), c32);
    for e in [
        ExtendedConfig::<f64, 2>::paper_like(),
        ExtendedConfig::paper(),
    ] {
        assert_eq!(round_trip(&e), e);
    }
    let p = PidConfig::<f64, 2>::tuned();
    assert_eq!(round_trip(&p), p);
    let b = Breakaway::<f64>::paper_like();
    assert_eq!(round_trip(&b), b);
    let l = LawOptions::<f64>::paper();
    assert_eq!(round_trip(&l), l);
    let s = Sine::<f64>::spec_05();
    assert_eq!(round_trip(&s), s);
    let m = MultiSine::<f64>::spec();
    assert_eq!(round_trip(&m), m);
}

#[test]
fn file_layout_uses_the_field_names() {
    let v = serde_json::to_value(ExtendedConfig::<f64, 2>::paper_like()).unwrap();
    assert_eq!(v["law"]["compensation_velocity"], "desired");
    assert_eq!(v["law"]["estimation_min_speed"], 0.01);
    assert_eq!(v["law"]["estimation_stride"], 1);
    // A file written before the stride existed reads as the paper's 1.
    let old: LawOptions<f64> = serde_json::from_value(serde_json::json!({
        "compensation_velocity": "desired",
        "estimation_min_speed": 0.01
    }))
    .unwrap();
    assert_eq!(old.estimation_stride, 1);
    assert_eq!(v["inner"]["k_p"], serde_json::json!([30.0, 40.0]));
    assert_eq!(
        v["inner"]["coupling"],
        serde_json::json!([[1.0, -1.0], [-1.0, 1.0]])
    );
    assert_eq!(v["inner"]["fault_policy"]["resume"], "automatic");
    assert_eq!(
        v["inner"]["theta1"]["theta0"],
        serde_json::json!([100.0, 80.0, 0.0])
    );
    assert_eq!(v["breakaway"]["stuck_periods"], 20);
    let off = serde_json::to_value(ExtendedConfig::<f64, 2>::paper()).unwrap();
    assert!(off["breakaway"].is_null());
    // A user-defined (non-symmetric) transform keeps its rows.
    let t = nalgebra::Matrix2::new(1.0, -0.5, 0.0, 2.0);
    let c = Coupling::<f64, 2>::from_matrix(t).unwrap();
    assert_eq!(
        serde_json::to_value(c).unwrap(),
        serde_json::json!([[1.0, -0.5], [0.0, 2.0]])
    );
    assert_eq!(round_trip(&c), c);
}

#[test]
fn unknown_field_is_an_error_naming_it() {
    let with = |path: &[&str], key: &str| {
        let mut v = serde_json::to_value(ExtendedConfig::<f64, 2>::paper_like()).unwrap();
        let mut o = &mut v;
        for p in path {
            o = &mut o[*p];
        }
        o.as_object_mut().unwrap().insert(key.into(), 1.0.into());
        serde_json::from_value::<ExtendedConfig<f64, 2>>(v)
            .unwrap_err()
            .to_string()
    };
    for (path, key) in [
        (&[][..], "k_ii"),
        (&["inner"][..], "kp"),
        (&["inner", "theta1"][..], "forgeting"),
        (&["inner", "anti_windup"][..], "z_maximum"),
        (&["inner", "supervisor"][..], "hold"),
        (&["inner", "limits"][..], "velocity"),
        (&["inner", "fault_policy"][..], "safe"),
        (&["inner", "model"][..], "mas"),
        (&["inner", "model", "valve"][..], "centr"),
        (&["law"][..], "min_speed"),
        (&["breakaway"][..], "preload"),
    ] {
        let e = with(path, key);
        assert!(
            e.contains(&format!("unknown field `{key}`")),
            "{path:?}: {e}"
        );
    }
    let e = serde_json::from_str::<PidConfig<f64, 2>>(r#"{"kpp": 1}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `kpp`"), "{e}");
}

#[test]
fn bad_values_in_a_file_are_errors() {
    // Wrong number of axes.
    let v = serde_json::to_value(DiarcConfig::<f64, 3>::paper()).unwrap();
    assert!(serde_json::from_value::<DiarcConfig<f64, 2>>(v).is_err());
    // A misspelt enum value.
    let mut v = serde_json::to_value(LawOptions::<f64>::paper()).unwrap();
    v["compensation_velocity"] = "predicted".into();
    let e = serde_json::from_value::<LawOptions<f64>>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown variant `predicted`"), "{e}");
    // Too many sines.
    let many = vec![Sine::<f64>::spec_05(); 9];
    let s = serde_json::to_string(&many).unwrap();
    assert!(serde_json::from_str::<MultiSine<f64>>(&s).is_err());
    // Values are read as written; validation stays with validate().
    let mut c = DiarcConfig::<f64, 2>::paper();
    c.k_p[0] = -1.0;
    let back = round_trip(&c);
    assert_eq!(back.validate(), Err(diarc::Error::NonPositive("k_p")));
}
