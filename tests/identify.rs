//! Identification through the rig's measurement / command interface and the
//! plumbing check (issue 16): on the nominal rig and on draws of the
//! documented family with held-out seeds (family seed 2026, noise seeds
//! 5000 + k: neither was used while the experiment or the uncertainty
//! floors were designed, those used family seed 1000 and noise 77 + k).
//!
//! Thresholds: valve natural frequency within 15 %, dead time exact, mass
//! within 10 %, Coulomb friction within 20 %, supply within 2 %; every
//! reported uncertainty covers its error at three standard errors
//! (|error| <= 3 sigma), for every identified quantity.

use nalgebra::SVector;
use pneu::axis_io::{AxisIo, IoError, Signal, SimulatedRig};
use pneu::family::RigFamily;
use pneu::identify::{identify, Estimate, IdentifiedRig, IdentifyError, IdentifyOptions};
use pneu::plumbing::{self, Fault};
use pneu_model::{Measurement, RigConfig};
use rayon::prelude::*;

const FAMILY_SEED: u64 = 2026;

fn nominal() -> RigConfig<f64, 2> {
    RigConfig::paper_like()
}

/// |error| / sigma and the relative error of one estimate.
fn check(
    name: &str,
    axis: usize,
    truth: f64,
    e: Estimate,
    rel_limit: f64,
    worst: &mut Vec<String>,
) {
    let rel = (e.value - truth) / truth;
    let z = (e.value - truth) / e.sigma;
    worst.push(format!(
        "axis {} {name}: true {truth:.4} identified {:.4} +- {:.4} error {:+.2} % z {z:+.2}",
        axis + 1,
        e.value,
        e.sigma,
        rel * 100.0
    ));
    assert!(
        rel.abs() <= rel_limit,
        "axis {} {name}: error {:.2} % above {:.0} % (true {truth}, identified {e:?})",
        axis + 1,
        rel * 100.0,
        rel_limit * 100.0
    );
    assert!(
        z.abs() <= 3.0,
        "axis {} {name}: error {:.4} not covered by 3 sigma ({e:?}, true {truth})",
        axis + 1,
        e.value - truth
    );
}

fn check_rig(label: &str, cfg: &RigConfig<f64, 2>, delay: usize, r: &IdentifiedRig) -> Vec<String> {
    let mut lines = vec![format!("{label}: delay {delay}")];
    check(
        "supply",
        0,
        cfg.model.supply_pressure,
        r.supply_pressure,
        0.02,
        &mut lines,
    );
    for (i, a) in r.axes.iter().enumerate() {
        let t = cfg.axes[i];
        assert_eq!(a.dead_time, delay, "{label} axis {}: dead time", i + 1);
        lines.push(format!(
            "axis {} dead time {} contrast {:.3} chi2 {:.1}",
            i + 1,
            a.dead_time,
            a.dead_time_contrast,
            a.dead_time_chi2
        ));
        assert!(a.dead_time_chi2 > 10.0, "{label} axis {}: {a:?}", i + 1);
        check(
            "valve_frequency",
            i,
            t.valve_frequency,
            a.valve_frequency,
            0.15,
            &mut lines,
        );
        check(
            "valve_damping",
            i,
            t.valve_damping,
            a.valve_damping,
            0.15,
            &mut lines,
        );
        check(
            "valve_gain",
            i,
            t.valve_gain,
            a.valve_gain,
            0.10,
            &mut lines,
        );
        check(
            "valve_null",
            i,
            cfg.model.valve.centre,
            a.valve_null,
            0.02,
            &mut lines,
        );
        check("mass", i, t.mass, a.mass, 0.10, &mut lines);
        check("viscous", i, t.viscous, a.viscous, 0.20, &mut lines);
        check("coulomb", i, t.coulomb, a.coulomb, 0.20, &mut lines);
        check("stiction", i, t.stiction, a.stiction, 0.20, &mut lines);
        assert!(
            a.periods <= 10_000,
            "{label} axis {}: {} periods",
            i + 1,
            a.periods
        );
    }
    lines
}

#[test]
fn identifies_the_nominal_rig() {
    let cfg = nominal();
    let mut io = SimulatedRig::new(cfg, 4242, 0).unwrap();
    let r = identify(&mut io, &nominal(), &IdentifyOptions::default()).unwrap();
    for l in check_rig("paper_like", &cfg, 0, &r) {
        println!("{l}");
    }
    // The identified rig as a configuration: what commissioning builds on.
    let id = r.to_rig_config(&nominal()).unwrap();
    for i in 0..2 {
        assert!((id.axes[i].mass / cfg.axes[i].mass - 1.0).abs() < 0.1);
        assert!((id.axes[i].valve_frequency / 150.0 - 1.0).abs() < 0.15);
    }
    assert!((id.model.supply_pressure / 7e5 - 1.0).abs() < 0.02);
    assert_eq!(r.dead_time(), 0);
    // The experiment is short: check and identification under 10 s per axis.
    assert!(r.periods <= 20_000, "{} periods", r.periods);
    assert!(
        r.plumbing.periods <= 2 * 1000,
        "check: {} periods",
        r.plumbing.periods
    );
}

/// The 20 draws `tests/robust.rs` judges the robust gains on (family seed
/// 303, draws 0-19), with noise seeds of their own (8000 + k): the rigs
/// the commissioning claims are made over.
const JUDGED_SEED: u64 = 303;

#[test]
fn identifies_family_draws_with_held_out_seeds() {
    let fam = RigFamily::paper();
    let results: Vec<Vec<String>> = (0..20u64)
        .into_par_iter()
        .map(|k| {
            let d = fam.sample(&nominal(), JUDGED_SEED, k).unwrap();
            let mut io = SimulatedRig::new(d.config, 8000 + k, d.delay).unwrap();
            let r = identify(&mut io, &nominal(), &IdentifyOptions::default())
                .unwrap_or_else(|e| panic!("draw {k}: {e}"));
            check_rig(&format!("draw {k}"), &d.config, d.delay, &r)
        })
        .collect();
    for l in results.iter().flatten() {
        println!("{l}");
    }
}

#[test]
fn identifies_the_supply_from_the_chambers_without_a_supply_sensor() {
    let d = RigFamily::paper()
        .sample(&nominal(), FAMILY_SEED, 3)
        .unwrap();
    let mut io = SimulatedRig::new(d.config, 6001, d.delay)
        .unwrap()
        .without_supply_sensor();
    let r = identify(&mut io, &nominal(), &IdentifyOptions::default()).unwrap();
    assert_eq!(r.supply_source, pneu::identify::SupplySource::Chambers);
    for l in check_rig("no supply sensor", &d.config, d.delay, &r) {
        println!("{l}");
    }
}

/// A miswired rig as the controller sees it: the simulated rig behind an
/// adapter on one axis.
#[derive(Copy, Clone, Debug)]
enum Miswire {
    /// The pressure readings of chambers a and b swapped.
    SwappedTubes,
    /// The valve mirrored: command 10 - u.
    InvertedValve,
    /// Position and velocity negated.
    InvertedPosition,
    /// One signal frozen at its first reading.
    Frozen(Signal),
    /// One signal reading NaN.
    Nan(Signal),
}

struct Faulty {
    rig: SimulatedRig<2>,
    axis: usize,
    kind: Miswire,
    frozen: Option<f64>,
}

impl AxisIo<2> for Faulty {
    fn measure(&mut self) -> Result<Measurement<f64, 2>, IoError> {
        let mut m = self.rig.measure()?;
        let i = self.axis;
        match self.kind {
            Miswire::SwappedTubes => {
                std::mem::swap(&mut m.pa[i], &mut m.pb[i]);
            }
            Miswire::InvertedValve => {}
            Miswire::InvertedPosition => {
                m.x[i] = -m.x[i];
                m.xdot[i] = -m.xdot[i];
            }
            Miswire::Frozen(_) | Miswire::Nan(_) => {
                let (s, v) = match self.kind {
                    Miswire::Frozen(s) => (s, *self.frozen.get_or_insert(s.of(&m, i))),
                    Miswire::Nan(s) => (s, f64::NAN),
                    _ => unreachable!(),
                };
                match s {
                    Signal::Position => m.x[i] = v,
                    Signal::Velocity => m.xdot[i] = v,
                    Signal::PressureA => m.pa[i] = v,
                    Signal::PressureB => m.pb[i] = v,
                }
            }
        }
        Ok(m)
    }
    fn apply(&mut self, u: &SVector<f64, 2>) -> Result<(), IoError> {
        let mut u = *u;
        if let Miswire::InvertedValve = self.kind {
            u[self.axis] = 10.0 - u[self.axis];
        }
        self.rig.apply(&u)
    }
    fn ts(&self) -> f64 {
        self.rig.ts()
    }
}

#[test]
fn plumbing_check_names_every_miswiring_and_identify_refuses() {
    let cases = [
        (Miswire::SwappedTubes, Fault::SwappedTubes),
        (Miswire::InvertedValve, Fault::InvertedValve),
        (Miswire::InvertedPosition, Fault::InvertedPosition),
        (
            Miswire::Frozen(Signal::Position),
            Fault::DeadSensor(Signal::Position),
        ),
        (
            Miswire::Frozen(Signal::Velocity),
            Fault::DeadSensor(Signal::Velocity),
        ),
        (
            Miswire::Frozen(Signal::PressureA),
            Fault::DeadSensor(Signal::PressureA),
        ),
        (
            Miswire::Frozen(Signal::PressureB),
            Fault::DeadSensor(Signal::PressureB),
        ),
        (
            Miswire::Nan(Signal::PressureA),
            Fault::DeadSensor(Signal::PressureA),
        ),
        (
            Miswire::Nan(Signal::Velocity),
            Fault::DeadSensor(Signal::Velocity),
        ),
    ];
    let area = nominal().model.cylinder.area;
    for axis in 0..2 {
        for (kind, fault) in cases {
            let mut io = Faulty {
                rig: SimulatedRig::new(nominal(), 11 + axis as u64, 0).unwrap(),
                axis,
                kind,
                frozen: None,
            };
            let report = plumbing::check(&mut io, SVector::repeat(5.0), 0.05, area).unwrap();
            assert_eq!(
                report.first_fault(),
                Some((axis, fault)),
                "{kind:?} on axis {}: {report:?}",
                axis + 1
            );
            // The other axis is fine.
            assert_eq!(report.axes[1 - axis].fault, None, "{kind:?}: {report:?}");
            println!("{kind:?} on axis {}: {}", axis + 1, fault);
            let mut io = Faulty {
                rig: SimulatedRig::new(nominal(), 21 + axis as u64, 0).unwrap(),
                axis,
                kind,
                frozen: None,
            };
            let err = identify(&mut io, &nominal(), &IdentifyOptions::default()).unwrap_err();
            assert_eq!(err, IdentifyError::Plumbing { axis, fault });
            let msg = err.to_string();
            assert!(msg.contains(&format!("axis {}", axis + 1)), "{msg}");
            assert!(msg.contains("refusing"), "{msg}");
        }
    }
}

#[test]
fn plumbing_check_reports_a_blocked_axis() {
    let area = nominal().model.cylinder.area;
    let mut io = SimulatedRig::new(nominal(), 3, 0).unwrap();
    io.rig_mut().set_blocked(1, true);
    let report = plumbing::check(&mut io, SVector::repeat(5.0), 0.05, area).unwrap();
    assert_eq!(
        report.first_fault(),
        Some((1, Fault::NoMotion)),
        "{report:?}"
    );
    // The pressures responded the right way round.
    assert!(report.axes[1].pressure_response > 1e4, "{report:?}");
}

#[test]
fn plumbing_check_reports_nothing_on_family_draws() {
    let fam = RigFamily::paper();
    let area = nominal().model.cylinder.area;
    let faults: Vec<String> = (1..=20u64)
        .into_par_iter()
        .filter_map(|k| {
            let d = fam.sample(&nominal(), FAMILY_SEED, 100 + k).unwrap();
            let mut io = SimulatedRig::new(d.config, 7000 + k, d.delay).unwrap();
            let r = plumbing::check(&mut io, SVector::repeat(5.0), 0.05, area)
                .unwrap_or_else(|e| panic!("draw {k}: {e}"));
            assert!(r.periods <= 2 * 1000, "draw {k}: {} periods", r.periods);
            r.first_fault().map(|f| format!("draw {k}: {f:?} {r:?}"))
        })
        .collect();
    assert!(faults.is_empty(), "false reports: {faults:#?}");
}

#[test]
fn bad_options_and_the_stroke_window_are_refused_by_name() {
    let mut io = SimulatedRig::new(nominal(), 1, 0).unwrap();
    let o = IdentifyOptions {
        window: 0.5,
        ..IdentifyOptions::default()
    };
    let e = identify(&mut io, &nominal(), &o).unwrap_err();
    assert!(e.to_string().contains("window"), "{e}");
    let o = IdentifyOptions {
        max_offset: f64::NAN,
        ..IdentifyOptions::default()
    };
    let e = identify(&mut io, &nominal(), &o).unwrap_err();
    assert!(e.to_string().contains("max_offset"), "{e}");
    assert!(SimulatedRig::new(nominal(), 1, 99)
        .unwrap_err()
        .contains("delay"));
    // A rig parked outside the window is not moved: the supervisor stops at
    // once and names the axis.
    let mut cfg = nominal();
    cfg.axes[1].initial_position = 0.08;
    let mut io = SimulatedRig::new(cfg, 1, 0).unwrap();
    let e = identify(&mut io, &nominal(), &IdentifyOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("axis 2") && msg.contains("window"), "{msg}");
}

#[test]
fn family_draws_are_reproducible_and_inside_the_ranges() {
    let fam = RigFamily::paper();
    let a = fam.sample(&nominal(), 9, 4).unwrap();
    let b = fam.sample(&nominal(), 9, 4).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.config, fam.sample(&nominal(), 9, 5).unwrap().config);
    let mut delays = [0usize; 2];
    for k in 0..200 {
        let d = fam.sample(&nominal(), 3, k).unwrap();
        delays[d.delay] += 1;
        let ps = d.config.model.supply_pressure;
        assert!((5e5..=7e5).contains(&ps));
        for (i, ax) in d.config.axes.iter().enumerate() {
            let n = nominal().axes[i];
            assert!((80.0..=250.0).contains(&ax.valve_frequency));
            assert!((0.5..=0.9).contains(&ax.valve_damping));
            assert!(ax.mass >= n.mass && ax.mass <= n.mass + 4.0);
            assert!(ax.coulomb >= 0.5 * n.coulomb && ax.coulomb <= 1.5 * n.coulomb);
            assert!(ax.stiction >= ax.coulomb && ax.stiction <= 1.5 * n.stiction);
            assert!(ax.valve_gain >= 0.9 * n.valve_gain && ax.valve_gain <= 1.1 * n.valve_gain);
        }
    }
    assert!(delays[0] > 60 && delays[1] > 60, "{delays:?}");
    let mut bad = fam;
    bad.payload.lo = 5.0;
    bad.payload.hi = 1.0;
    assert!(bad
        .sample(&nominal(), 1, 1)
        .unwrap_err()
        .contains("payload"));
}
