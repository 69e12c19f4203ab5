//! The control law as pure functions: the calculable derivative of p_Ld,
//! the inversion of Step 3, the coupling transform, and the uncoupled
//! configuration against single-axis controllers.

use diarc::trajectory::Sine;
use diarc::{
    CompensationVelocity, Controller, Coupling, Diarc, DiarcConfig, LawOptions, SyncController,
    Trajectory,
};
use nalgebra::{SVector, Vector2, Vector3};
use pneu_model::{smooth_sign, ChamberConditions, Measurement, PathCoefficients, Rig};
use proptest::prelude::*;

/// A smooth motion of both axes (not a closed loop): x_i(t) analytic.
fn motion(t: f64) -> [(f64, f64, f64); 2] {
    let w = 2.0 * std::f64::consts::PI;
    let ax = |a: f64, f: f64, ph: f64, off: f64| {
        let p = w * f * t + ph;
        (
            off + a * p.sin(),
            a * w * f * p.cos(),
            -a * (w * f) * (w * f) * p.sin(),
        )
    };
    [ax(0.05, 0.6, 0.2, 0.01), ax(0.048, 0.63, 0.25, 0.008)]
}

const THETA0: [[f64; 3]; 2] = [[100.0, 80.0, 2.0], [90.0, 70.0, -3.0]];
const THETA_RATE: [[f64; 3]; 2] = [[3.0, -2.0, 1.5], [-4.0, 5.0, -1.0]];

fn theta_at(t: f64) -> [Vector3<f64>; 2] {
    core::array::from_fn(|i| Vector3::from(THETA0[i]) + Vector3::from(THETA_RATE[i]) * t)
}

/// Everything p_Ld depends on, at time t, with Z and dc1 given.
struct Point {
    x: Vector2<f64>,
    xd: Vector2<f64>,
    pl: Vector2<f64>,
    theta: [Vector3<f64>; 2],
}

fn point(d: &Diarc<f64, 2>, t: f64) -> Point {
    let m = motion(t);
    let model = &d.config().model;
    let theta = theta_at(t);
    let x = Vector2::new(m[0].0, m[1].0);
    let xd = Vector2::new(m[0].1, m[1].1);
    let xdd = Vector2::new(m[0].2, m[1].2);
    // Load pressure for which the model acceleration is exact:
    // M xdd = A pL + phi1^T theta1.
    let f = Diarc::<f64, 2>::model_force(&xd, &theta);
    let pl = (xdd * model.mass - f) / model.cylinder.area;
    Point { x, xd, pl, theta }
}

/// RK4 of dZ/dt = sigma(t), d dc1/dt = gamma_c1 r(t, Z) from t0 to t1.
fn integrate(
    d: &Diarc<f64, 2>,
    tr: &Sine<f64>,
    mut z: Vector2<f64>,
    mut dc: Vector2<f64>,
    t0: f64,
    t1: f64,
    n: usize,
) -> (Vector2<f64>, Vector2<f64>) {
    let g = d.config().gamma_c1;
    let f = |t: f64, z: &Vector2<f64>| {
        let p = point(d, t);
        let e = d.sync_errors(&p.x, &p.xd, z, &tr.at(t));
        (e.sigma, g.component_mul(&e.r))
    };
    let h = (t1 - t0) / n as f64;
    for k in 0..n {
        let t = t0 + h * k as f64;
        let (a1, b1) = f(t, &z);
        let (a2, b2) = f(t + h / 2.0, &(z + a1 * (h / 2.0)));
        let (a3, b3) = f(t + h / 2.0, &(z + a2 * (h / 2.0)));
        let (a4, b4) = f(t + h, &(z + a3 * h));
        z += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        dc += (b1 + b2 * 2.0 + b3 * 2.0 + b4) * (h / 6.0);
    }
    (z, dc)
}

/// Both compensation velocities: the measured one (paper; the derivative
/// goes through xdd_hat) and the reference's (desired compensation; through
/// the known xdd_d).
#[test]
fn pdot_ldc_matches_finite_difference_of_p_ld() {
    for v in [
        CompensationVelocity::Measured,
        CompensationVelocity::Desired,
    ] {
        let opts = LawOptions {
            compensation_velocity: v,
            ..LawOptions::paper()
        };
        check_pdot_ldc(DiarcConfig::<f64, 2>::paper(), opts);
    }
}

fn check_pdot_ldc(cfg: DiarcConfig<f64, 2>, opts: LawOptions<f64>) {
    let d = Diarc::with_options(cfg, opts).unwrap();
    let tr = Sine {
        amplitude: 0.05,
        frequency_hz: 0.6,
        phase: 0.15,
        offset: 0.009,
    };
    // Small enough that the truncation error stays below 1e-5 relative
    // even where S_f(xd) curves fast (|xd| of a few mm/s).
    let h = 2e-6;
    let mut checked = 0;
    let mut min_speed = f64::INFINITY;
    for k in 0..40 {
        let t0 = 0.05 + 0.0413 * k as f64;
        // Some state for Z and dc1 at t0 - h, inside the dc1 bound.
        let z_start = Vector2::new(1e-5, -2e-5);
        let dc_start = Vector2::new(0.5, -0.3);
        let (z_mid, dc_mid) = integrate(&d, &tr, z_start, dc_start, t0 - h, t0, 50);
        let (z_end, dc_end) = integrate(&d, &tr, z_mid, dc_mid, t0, t0 + h, 50);
        let p_ld = |t: f64, z: &Vector2<f64>, dc: &Vector2<f64>| {
            let p = point(&d, t);
            d.load_pressure_demand(
                &p.x,
                &p.xd,
                &p.theta,
                dc,
                z,
                &tr.at(t),
                &d.coulomb_shapes(&p.xd, &tr.at(t)),
            )
            .p_ld
        };
        let fd = (p_ld(t0 + h, &z_end, &dc_end) - p_ld(t0 - h, &z_start, &dc_start)) / (2.0 * h);
        let p = point(&d, t0);
        let shapes = d.coulomb_shapes(&p.xd, &tr.at(t0));
        let dem =
            d.load_pressure_demand(&p.x, &p.xd, &p.theta, &dc_mid, &z_mid, &tr.at(t0), &shapes);
        assert!(dc_mid.amax() < 10.0, "dc1 must stay inside its bound here");
        let dc1_rate = d.config().gamma_c1.component_mul(&dem.errors.r);
        let rate = d.load_pressure_rate(
            &p.x,
            &p.xd,
            &p.pl,
            &p.theta,
            &THETA_RATE.map(Vector3::from),
            &dc1_rate,
            &tr.at(t0),
            &shapes,
        );
        // The model acceleration is exact on this motion.
        let m = motion(t0);
        for i in 0..2 {
            assert!((rate.xddot_hat[i] - m[i].2).abs() < 1e-9 * (1.0 + m[i].2.abs()));
            let (a, b) = (rate.pdot_ldc[i], fd[i]);
            let tol = 1e-5 * a.abs().max(1e6);
            assert!(
                (a - b).abs() <= tol,
                "{:?} t0={t0} axis {i}: pdot_Ldc {a:e} vs finite difference {b:e}",
                opts.compensation_velocity
            );
            min_speed = min_speed.min(m[i].1.abs());
        }
        checked += 1;
    }
    assert_eq!(checked, 40);
    // The samples include slow phases where S_f'(xd) matters.
    assert!(min_speed < 0.02, "min speed {min_speed}");
}

#[test]
fn coupling_transform() {
    let t2 = Coupling::<f64, 2>::ring();
    assert_eq!(
        *t2.matrix(),
        nalgebra::Matrix2::new(1.0, -1.0, -1.0, 1.0),
        "N = 2 must be the paper's T"
    );
    assert_eq!(*t2.gram(), nalgebra::Matrix2::new(2.0, -2.0, -2.0, 2.0));
    let t3 = Coupling::<f64, 3>::ring();
    let e = nalgebra::Vector3::new(0.3, -1.1, 0.7);
    let s = t3.sync_error(&e);
    for i in 0..3 {
        assert_eq!(s[i], e[i] - e[(i + 1) % 3]);
    }
    assert_eq!(*t3.transpose(), t3.matrix().transpose());
    assert_eq!(
        *Coupling::<f64, 1>::ring().matrix(),
        nalgebra::Matrix1::new(0.0)
    );
    // The controller uses it: N = 3 sigma in the diagnostics.
    let mut c = Controller::new(DiarcConfig::<f64, 3>::paper()).unwrap();
    let m = Measurement::<f64, 3> {
        x: nalgebra::Vector3::new(0.01, 0.02, -0.005),
        xdot: nalgebra::Vector3::zeros(),
        pa: nalgebra::Vector3::repeat(4e5),
        pb: nalgebra::Vector3::repeat(4e5),
        p_supply: 7e5,
    };
    let out = c.update(&m, &diarc::Reference::hold(0.0));
    for i in 0..3 {
        assert!((out.diagnostics.sigma[i] - (m.x[i] - m.x[(i + 1) % 3])).abs() < 1e-15);
    }
    // N = 3 gains alternate 30 / 40.
    assert_eq!(
        c.diarc().config().k_p,
        nalgebra::Vector3::new(30.0, 40.0, 30.0)
    );
    assert!(
        Coupling::<f64, 2>::from_matrix(nalgebra::Matrix2::new(f64::NAN, 0.0, 0.0, 0.0)).is_err()
    );
}

#[test]
fn uncoupled_axes_equal_single_axis_controllers() {
    let tr = Sine::<f64>::spec_025();
    let cfg2 = DiarcConfig::<f64, 2>::paper().uncoupled();
    let mut c2 = Controller::new(cfg2).unwrap();
    let mut singles: [Controller<f64, 1>; 2] = core::array::from_fn(|i| {
        let mut c = DiarcConfig::<f64, 1>::paper();
        c.k_p[0] = cfg2.k_p[i];
        Controller::new(c).unwrap()
    });
    // beta = 0 alone still couples through -K_sigma T^T sigma.
    let mut beta0 = DiarcConfig::<f64, 2>::paper();
    beta0.beta = Vector2::zeros();
    let mut c_beta0 = Controller::new(beta0).unwrap();
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut differs = false;
    for k in 0..3000 {
        let m = rig.measure();
        let r = tr.at(k as f64 * 1e-3);
        let u = c2.step(&m, &r);
        for (i, s) in singles.iter_mut().enumerate() {
            let mi = Measurement::<f64, 1> {
                x: SVector::from([m.x[i]]),
                xdot: SVector::from([m.xdot[i]]),
                pa: SVector::from([m.pa[i]]),
                pb: SVector::from([m.pb[i]]),
                p_supply: m.p_supply,
            };
            let ui = s.step(&mi, &r)[0];
            assert_eq!(ui, u[i], "k={k} axis {i}");
        }
        let ub = c_beta0.step(&m, &r);
        differs |= (ub - u).amax() > 1e-6;
        rig.step(&u);
    }
    assert!(differs, "beta = 0 with K_sigma > 0 is expected to couple");
}

fn conditions(x: f64, xd: f64, pa: f64, pb: f64) -> ChamberConditions<f64> {
    ChamberConditions::from_measurement(&DiarcConfig::<f64, 1>::paper().model, x, xd, pa, pb, 7e5)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Step 3 inverts the nominal open-path flow model: the command applied
    /// to `PathCoefficients::load_flow(open_port_areas(u))` gives q_Ld back,
    /// within the table's resolution (the leakage/overlap region) when not
    /// clamped.
    #[test]
    fn step3_inverts_the_open_path_model(
        x in -0.25f64..0.25,
        xd in -1.0f64..1.0,
        pa in 1.0e5f64..7.0e5,
        pb in 1.0e5f64..7.0e5,
        log_q in 3.0f64..9.5,
        positive in any::<bool>(),
    ) {
        let d = Diarc::new(DiarcConfig::<f64, 1>::paper()).unwrap();
        let valve = d.config().model.valve;
        let k = conditions(x, xd, pa, pb);
        let paths = PathCoefficients::new(&d.config().model, &k);
        let q = if positive { 10f64.powf(log_q) } else { -(10f64.powf(log_q)) };
        let v = d.valve_command(&SVector::from([q]), &[paths]);
        let u = v.u[0];
        prop_assert!((0.0..=10.0).contains(&u));
        let got = paths.load_flow(&valve.open_port_areas(u));
        let gain = if q >= 0.0 { paths.gain_towards_a() } else { paths.gain_towards_b() };
        prop_assume!(gain > 0.0);
        let area = v.area[0];
        prop_assert!((area - q.abs() / gain).abs() <= 1e-12 * area);
        if area <= valve.leakage_area() {
            // Inside the overlap: the valve centres; the miss is at most the
            // leakage area's worth of flow (at the centre the nominal model
            // counts the leakage on one pair of paths).
            prop_assert_eq!(u, valve.centre);
            let g = paths.gain_towards_a().abs() + paths.gain_towards_b().abs();
            prop_assert!((got - q).abs() <= g * valve.leakage_area() * (1.0 + 1e-12));
        } else if area < valve.full_area() {
            prop_assert!(u > 0.0 && u < 10.0);
            prop_assert!((got - q).abs() <= 1e-9 * q.abs(), "q_Ld {} got {}", q, got);
        } else {
            // Saturated: full opening in the right direction.
            prop_assert_eq!(u, if q > 0.0 { 10.0 } else { 0.0 });
            prop_assert!(got.abs() <= q.abs() * (1.0 + 1e-12) && got * q > 0.0);
        }
    }
}

#[test]
fn step3_corner_cases() {
    let d = Diarc::new(DiarcConfig::<f64, 1>::paper()).unwrap();
    let model = d.config().model;
    // No pressure difference to drive the flow towards a: pa = p_s, pb = p0.
    let k = ChamberConditions::from_measurement(&model, 0.0, 0.0, 7e5, 1e5, 7e5);
    let paths = PathCoefficients::new(&model, &k);
    assert_eq!(paths.gain_towards_a(), 0.0);
    let v = d.valve_command(&SVector::from([1e7]), &[paths]);
    assert_eq!(v.u[0], 10.0, "zero denominator: full opening towards a");
    // Non-finite demand: centre.
    let v = d.valve_command(&SVector::from([f64::NAN]), &[paths]);
    assert_eq!(v.u[0], 5.0);
    assert!(v.invalid[0]);
    // q_Ld = 0: centre.
    let v = d.valve_command(&SVector::from([0.0]), &[paths]);
    assert_eq!(v.u[0], 5.0);
    let _ = smooth_sign(0.0f64);
}
