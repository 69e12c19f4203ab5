//! Accuracy of the rig's integrator (issue 19): the default W-method (ROS2,
//! 3 sub-steps per 1 ms period) against itself at a much finer step and
//! against the old classical RK4 at 25 us, on 2 s open-loop runs with a
//! smooth command, bang-bang commands against the end stops, and a slow
//! command under which the pistons stick and break away repeatedly; the
//! pieces it is made of (exact spool, flux slopes, the Stribeck shortcut).
//!
//! The tolerances are the measured differences (in the comments) with a
//! margin of about 2x; they are maxima over the whole trajectory (every
//! period, both axes), not only the end state.

use nalgebra::{ComplexField, Vector2};
use pneu_model::friction::{stribeck_magnitude, STRIBECK_EXP_CUTOFF};
use pneu_model::rig::Integrator;
use pneu_model::{Gas, Rig, RigConfig};
use std::f64::consts::PI;

#[derive(Copy, Clone, Debug)]
enum Command {
    /// Sines that move both pistons back and forth inside the stroke.
    Smooth,
    /// Full-open bang-bang, 0.4 s each way: both pistons slam into the
    /// stops at 2.5 m/s and are held there, then reverse.
    Stops,
    /// Bang-bang every period, duty cycle following a slow sine (what the
    /// paper's gains do near saturation): the spool never settles.
    BangBang,
    /// A slow small command around the centre: the pistons creep, stick
    /// and break away again and again.
    StickSlip,
}

fn command(kind: Command, k: usize) -> Vector2<f64> {
    let t = k as f64 * 1e-3;
    match kind {
        Command::Smooth => Vector2::new(
            5.0 + 1.2 * (2.0 * PI * 0.8 * t).sin(),
            5.0 - 1.0 * (2.0 * PI * 1.1 * t).sin(),
        ),
        Command::Stops => {
            let v = if (k / 400) % 2 == 0 { 10.0 } else { 0.0 };
            Vector2::new(v, 10.0 - v)
        }
        Command::BangBang => {
            let h = ((k as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0;
            let duty = 0.5 + 0.3 * (2.0 * PI * 0.5 * t).sin();
            let v = if h < duty { 10.0 } else { 0.0 };
            Vector2::new(v, 10.0 - v)
        }
        Command::StickSlip => Vector2::new(
            5.0 + 1.0 * (2.0 * PI * 2.0 * t).sin(),
            5.0 - 0.9 * (2.0 * PI * 1.7 * t).sin(),
        ),
    }
}

/// Per period and axis: (x, pa, pb); and the number of stick events.
struct Run {
    states: Vec<[f64; 3]>,
    sticks: usize,
    breakaways: usize,
}

fn run(kind: Command, cfg: RigConfig<f64, 2>) -> Run {
    let mut rig = Rig::new(cfg, 1).unwrap();
    let mut states = Vec::new();
    let (mut sticks, mut breakaways) = (0, 0);
    let mut was_stuck = [true; 2];
    for k in 0..2000 {
        rig.step(&command(kind, k));
        for (i, was) in was_stuck.iter_mut().enumerate() {
            let s = rig.axis(i).unwrap();
            if s.stuck && !*was {
                sticks += 1;
            }
            if !s.stuck && *was {
                breakaways += 1;
            }
            *was = s.stuck;
            states.push([s.x, s.pa, s.pb]);
        }
    }
    Run {
        states,
        sticks,
        breakaways,
    }
}

/// Largest position (m) and pressure (Pa) difference over the runs.
fn difference(a: &Run, b: &Run) -> (f64, f64) {
    a.states
        .iter()
        .zip(&b.states)
        .fold((0.0f64, 0.0f64), |(dx, dp), (p, q)| {
            (
                dx.max((p[0] - q[0]).abs()),
                dp.max((p[1] - q[1]).abs()).max((p[2] - q[2]).abs()),
            )
        })
}

fn with_substep(sub: f64, integrator: Integrator) -> RigConfig<f64, 2> {
    let mut cfg = RigConfig::paper_like();
    cfg.max_substep = sub;
    cfg.integrator = integrator;
    cfg
}

fn check(kind: Command, fine_dx: f64, fine_dp: f64, rk4_dx: f64, rk4_dp: f64) {
    let default = RigConfig::<f64, 2>::paper_like();
    assert_eq!(default.integrator, Integrator::Ros2);
    assert_eq!(default.substeps(), 3);
    let a = run(kind, default);
    // The same scheme at an 8x finer step (42 us).
    let fine = run(
        kind,
        with_substep(default.max_substep / 8.0, Integrator::Ros2),
    );
    // The old scheme (classical RK4) at 25 us.
    let old = run(kind, with_substep(2.5e-5, Integrator::Rk4));
    let (dx, dp) = difference(&a, &fine);
    let (ox, op) = difference(&a, &old);
    println!(
        "{kind:?}: vs fine {:.2} um {dp:.0} Pa, vs RK4 25 us {:.2} um {op:.0} Pa, sticks {} {} {}",
        dx * 1e6,
        ox * 1e6,
        a.sticks,
        fine.sticks,
        old.sticks
    );
    assert!(
        dx < fine_dx && dp < fine_dp,
        "{kind:?}: default vs 8x finer step: {:.2} um, {dp:.0} Pa",
        dx * 1e6
    );
    let (dx, dp) = difference(&a, &old);
    assert!(
        dx < rk4_dx && dp < rk4_dp,
        "{kind:?}: default vs RK4 at 25 us: {:.2} um, {dp:.0} Pa",
        dx * 1e6
    );
    // The events happen alike (RK4 puts them on its sub-step grid; at
    // the stops it can see one stick more or less).
    assert_eq!(a.sticks, fine.sticks, "{kind:?}: stick events");
    assert!(a.sticks.abs_diff(old.sticks) <= 1, "{kind:?}: stick events");
    assert!(
        a.states.iter().any(|s| s[0].abs() > 1e-3),
        "{kind:?}: moves"
    );
}

#[test]
fn smooth_command_converges() {
    // Measured: 9.3 um / 34 Pa against the fine step, 9.5 um / 48 Pa
    // against RK4 at 25 us (old RK4 at 0.2 ms: 2.5 um / 206 Pa).
    check(Command::Smooth, 20e-6, 80.0, 20e-6, 100.0);
}

#[test]
fn bang_bang_against_the_stops_converges() {
    // Measured: 15 um / 1220 Pa (the impact at 2.5 m/s: the chamber
    // pressure jumps by ~1e5 Pa within a millisecond) against the fine
    // step, 20 um / 1250 Pa against RK4 at 25 us; old RK4 at 0.2 ms:
    // 107 um / 1230 Pa.
    check(Command::Stops, 30e-6, 2500.0, 40e-6, 2500.0);
}

#[test]
fn bang_bang_every_period_converges() {
    // Measured: 51 um / 637 Pa against the fine step, 50 um / 657 Pa
    // against RK4 at 25 us (a breakaway ~30 us apart, then 1.7 m/s); old
    // RK4 at 0.2 ms: 102 um / 1346 Pa.
    check(Command::BangBang, 110e-6, 1300.0, 110e-6, 1300.0);
}

#[test]
fn stick_slip_near_rest_converges() {
    let a = run(Command::StickSlip, RigConfig::paper_like());
    assert!(
        a.sticks >= 6 && a.breakaways >= 6,
        "sticks {} breakaways {}",
        a.sticks,
        a.breakaways
    );
    // Measured: 9.9 um / 35 Pa against the fine step, 10.1 um / 35 Pa
    // against RK4 at 25 us.
    check(Command::StickSlip, 20e-6, 80.0, 20e-6, 80.0);
}

/// The `ideal` preset's smooth friction has the slope `A_f (2/pi) 1000`
/// N s/m at rest (h*lambda = 6.5 at 1/3 ms, beyond any explicit scheme's
/// bound; RK4 at 0.2 ms chattered there). The W-method carries that slope
/// in its matrix: halving the sub-step on a run that decelerates through
/// it (a small push, then the centred valve) changes nothing that matters
/// and the velocity does not chatter.
#[test]
fn the_ideal_rigs_friction_slope_is_stable_and_converges_near_rest() {
    let cfg = RigConfig::<f64, 2>::ideal();
    assert_eq!(cfg.integrator, Integrator::Ros2);
    let h = cfg.ts / cfg.substeps() as f64;
    let a = &cfg.axes[0];
    let slope = a.coulomb * 2.0 / PI * pneu_model::friction::SMOOTH_SIGN_SLOPE + a.viscous;
    assert!(h * slope / a.mass > 2.78, "the case is stiff for RK4");
    let run = |max_substep: f64| {
        let mut c = cfg;
        c.max_substep = max_substep;
        let mut rig = Rig::new(c, 1).unwrap();
        let mut vmax_late = 0.0f64;
        let mut xs = Vec::new();
        for k in 0..1500 {
            let u = if k < 100 { 5.6 } else { 5.0 };
            rig.step(&Vector2::new(u, 10.0 - u));
            if k > 1000 {
                vmax_late = vmax_late.max(rig.axis(0).unwrap().xdot.abs());
            }
            xs.push(rig.axis(0).unwrap().x);
        }
        (xs, vmax_late)
    };
    let (x1, v1) = run(cfg.max_substep);
    let (x2, v2) = run(cfg.max_substep / 2.0);
    let dx = x1
        .iter()
        .zip(&x2)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(dx < 2e-6, "x differs by {dx}");
    assert!(x1[199] > 1e-3, "the push moves the piston");
    assert!((v1 - v2).abs() < 1e-4, "late |v| {v1} vs {v2}: chatter");
    assert!(v1 < 1e-3, "late |v| {v1}: chatter");
}

/// The spool is integrated exactly: after a command step its position at
/// every period end is the closed-form step response of the 2nd-order
/// spool (underdamped, critically damped, overdamped).
#[test]
fn spool_follows_the_closed_form_step_response() {
    for damping in [0.7, 1.0, 1.8] {
        let mut cfg = RigConfig::<f64, 2>::paper_like();
        for a in cfg.axes.iter_mut() {
            a.valve_damping = damping;
        }
        let mut rig = Rig::new(cfg, 1).unwrap();
        let wn = 2.0 * PI * cfg.axes[0].valve_frequency;
        for k in 1..=30 {
            rig.step(&Vector2::new(6.0, 4.5));
            let t = k as f64 * 1e-3;
            let z = damping;
            // Unit step response of s'' + 2 z wn s' + wn^2 s = wn^2.
            let r = if z < 1.0 {
                let wd = wn * (1.0 - z * z).sqrt();
                1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin())
            } else if z == 1.0 {
                1.0 - (-wn * t).exp() * (1.0 + wn * t)
            } else {
                let wd = wn * (z * z - 1.0).sqrt();
                let (r1, r2) = (-z * wn + wd, -z * wn - wd);
                1.0 - (r1 * (r2 * t).exp() - r2 * (r1 * t).exp()) / (r1 - r2)
            };
            let s0 = rig.axis(0).unwrap().spool;
            let s1 = rig.axis(1).unwrap().spool;
            assert!((s0 - (5.0 + r)).abs() < 1e-9, "zeta {z}, {k} ms: {s0}");
            assert!(
                (s1 - (5.0 - 0.5 * r)).abs() < 1e-9,
                "zeta {z}, {k} ms: {s1}"
            );
        }
    }
}

/// The W-method's slopes: the flux is path_flux's to the bit, the slopes
/// are the law's derivatives (central differences) on every branch and for
/// reverse flow.
#[test]
fn flux_slopes_match_the_law_and_its_derivatives() {
    let law = Gas::<f64>::paper().flow_law();
    let (t1, t2) = (300.0, 260.0);
    for &(p1, p2) in &[
        (7e5, 2e5),      // choked
        (7e5, 5e5),      // subsonic
        (7e5, 6.99e5),   // near lambda, subsonic side
        (7e5, 6.9996e5), // laminar
        (1.5e5, 1e5),    // subsonic to exhaust
        (1.0005e5, 1e5), // laminar to exhaust
        (3e5, 7e5),      // reverse, subsonic
        (6.9998e5, 7e5), // reverse, laminar
    ] {
        let (k, d1, d2) = law.path_flux_slopes(p1, t1, p2, t2);
        assert_eq!(k.to_bits(), law.path_flux(p1, t1, p2, t2).to_bits());
        let e = 1e-3;
        let n1 =
            (law.path_flux(p1 + e, t1, p2, t2) - law.path_flux(p1 - e, t1, p2, t2)) / (2.0 * e);
        let n2 =
            (law.path_flux(p1, t1, p2 + e, t2) - law.path_flux(p1, t1, p2 - e, t2)) / (2.0 * e);
        let scale = d1.abs().max(d2.abs()).max(1e-12);
        assert!((d1 - n1).abs() < 1e-5 * scale, "{p1} {p2}: d1 {d1} vs {n1}");
        assert!((d2 - n2).abs() < 1e-5 * scale, "{p1} {p2}: d2 {d2} vs {n2}");
    }
    // Bad input: no flow, no slope.
    assert_eq!(law.path_flux_slopes(-1.0, t1, 1e5, t2), (0.0, 0.0, 0.0));
}

/// Skipping the Stribeck `exp` at high speed changes no bit (f64 and f32).
#[test]
fn stribeck_shortcut_is_exact() {
    let full64 = |v: f64, fc: f64, fs: f64, vs: f64| {
        let q = v / vs;
        fc + (fs - fc) * ComplexField::exp(-(q * q))
    };
    let full32 = |v: f32, fc: f32, fs: f32, vs: f32| {
        let q = v / vs;
        fc + (fs - fc) * ComplexField::exp(-(q * q))
    };
    for &(fc, fs) in &[
        (60.0, 90.0),
        (75.0, 110.0),
        (1.0, 900.0),
        (0.001, 1.0),
        (64.0, 64.0),
    ] {
        for k in 0..2000 {
            let v = 1e-4 * 1.01f64.powi(k);
            assert_eq!(
                stribeck_magnitude(v, fc, fs, 0.01).to_bits(),
                full64(v, fc, fs, 0.01).to_bits(),
                "{v} {fc} {fs}"
            );
            let (v32, fc32, fs32) = (v as f32, fc as f32, fs as f32);
            assert_eq!(
                stribeck_magnitude(v32, fc32, fs32, 0.01f32).to_bits(),
                full32(v32, fc32, fs32, 0.01f32).to_bits(),
                "{v} {fc} {fs} (f32)"
            );
        }
    }
    // The bound behind the cutoff: up to F_s - F_c = 1000 F_c the skipped
    // term is below a quarter of F_c's last bit.
    assert!(1000.0 * ComplexField::exp(-STRIBECK_EXP_CUTOFF) < f64::EPSILON / 4.0);
}

/// A stuck piston breaks away exactly when the applied force exceeds the
/// static friction, and a blocked one never moves.
#[test]
fn breakaway_at_the_static_friction() {
    let mut rig = Rig::<f64, 2>::paper_like();
    let fs = rig.config().axes[0].stiction;
    let centre = Vector2::new(5.0, 5.0);
    // Just below F_s: stuck (the chambers are balanced at the leakage
    // equilibrium; the load alone is the applied force).
    rig.set_load_force(Vector2::new(
        fs - 0.5,
        -(rig.config().axes[1].stiction - 0.5),
    ));
    for _ in 0..50 {
        rig.step(&centre);
    }
    for i in 0..2 {
        let s = rig.axis(i).unwrap();
        assert!(s.stuck && s.x == 0.0 && s.xdot == 0.0, "axis {i}: {s:?}");
    }
    // Just above: both slide, in the direction of the force.
    rig.set_load_force(Vector2::new(
        fs + 0.5,
        -(rig.config().axes[1].stiction + 0.5),
    ));
    rig.set_blocked(1, true);
    for _ in 0..50 {
        rig.step(&centre);
    }
    let (a, b) = (rig.axis(0).unwrap(), rig.axis(1).unwrap());
    assert!(a.x < -1e-5, "a load above F_s pushes towards -x: {}", a.x);
    assert!(b.stuck && b.x == 0.0, "the blocked axis holds");
}
