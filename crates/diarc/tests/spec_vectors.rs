//! The first controller tick of `spec_vectors.json`, reproduced in f64.

use diarc::{Controller, DiarcConfig, Reference, ValveDirection};
use nalgebra::{SVector, Vector2};
use pneu_model::Measurement;
use serde_json::Value;

const VECTORS: &str = include_str!("../../../tests/data/spec_vectors.json");

fn v2(v: &Value) -> Vector2<f64> {
    Vector2::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

fn close(name: &str, case: usize, got: &SVector<f64, 2>, want: &Value) {
    let want = v2(want);
    for i in 0..2 {
        let (g, w) = (got[i], want[i]);
        let tol = 1e-9 * w.abs().max(1e-300);
        assert!(
            (g - w).abs() <= tol,
            "case {case} {name}[{i}]: got {g:e}, want {w:e} (rel {:e})",
            ((g - w) / w).abs()
        );
    }
}

#[test]
fn first_tick_matches_spec_vectors() {
    let doc: Value = serde_json::from_str(VECTORS).unwrap();
    let cases = doc["first_controller_tick"]["cases"].as_array().unwrap();
    assert!(cases.len() >= 6);
    for (k, case) in cases.iter().enumerate() {
        let mm = &case["measurement"];
        let m = Measurement::<f64, 2> {
            x: v2(&mm["x"]),
            xdot: v2(&mm["xdot"]),
            pa: v2(&mm["pa"]),
            pb: v2(&mm["pb"]),
            p_supply: mm["p_s"].as_f64().unwrap(),
        };
        let rr = &case["reference"];
        let r = Reference {
            x: rr["x_d"].as_f64().unwrap(),
            xdot: rr["xdot_d"].as_f64().unwrap(),
            xddot: rr["xddot_d"].as_f64().unwrap(),
            xdddot: rr["xdddot_d"].as_f64().unwrap(),
        };
        let mut ctrl = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
        let out = ctrl.update(&m, &r);
        let d = &out.diagnostics;
        let x = &case["expected"];
        assert_eq!(d.fault, None);
        close("e", k, &d.e, &x["e"]);
        close("sigma", k, &d.sigma, &x["sigma"]);
        close("E", k, &d.e_c, &x["E"]);
        close("Edot", k, &d.e_c_dot, &x["Edot"]);
        close("r", k, &d.r, &x["r"]);
        close("p_Ld", k, &d.p_ld, &x["p_Ld"]);
        close("p_Ld terms", k, &d.p_ld_terms.total(), &x["p_Ld"]);
        close("e_p", k, &d.e_p, &x["e_p"]);
        close("xddot_hat", k, &d.xddot_hat, &x["xddot_hat"]);
        close("dc1_rate", k, &d.dc1_rate, &x["dc1_rate"]);
        close("pdot_Ldc", k, &d.pdot_ldc, &x["pdot_Ldc"]);
        close("T_a", k, &d.temperature_a, &x["T_a"]);
        close("T_b", k, &d.temperature_b, &x["T_b"]);
        close("F_p", k, &d.f_p, &x["F_p"]);
        close("q_Ld", k, &d.q_ld, &x["q_Ld"]);
        close("q_Ld terms", k, &d.q_ld_terms.total(), &x["q_Ld"]);
        close(
            "valve_area_demand",
            k,
            &d.valve_area,
            &x["valve_area_demand"],
        );
        for i in 0..2 {
            let want = x["valve_direction"][i].as_str().unwrap();
            let got = match d.valve_direction[i] {
                ValveDirection::TowardsA => "+",
                ValveDirection::TowardsB => "-",
            };
            assert_eq!(got, want, "case {k} direction[{i}]");
            // The command goes the same way and stays in range.
            let u = out.u[i];
            assert!((0.0..=10.0).contains(&u));
            if want == "+" {
                assert!(u >= 5.0);
            } else {
                assert!(u <= 5.0);
            }
        }
    }
}
