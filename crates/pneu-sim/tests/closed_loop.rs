//! The shared closed loop on the host, in f32 and f64: it completes, its
//! metrics are finite and plausible (rms well below a few mm), it is
//! deterministic, the probe sees every section of every period, and the
//! metrics line has the format the firmware comparison relies on.

use pneu_sim::{
    run_extended_sine, run_paper_sine, write_metrics, write_metrics_tagged, LoopMetrics, LoopSetup,
    NoProbe, Probe, Section,
};

const MM: f64 = 1e-3;

fn check_sane<T: Into<f64> + Copy + core::fmt::Debug>(
    name: &str,
    m: &LoopMetrics<T>,
    setup: &LoopSetup,
) {
    println!("{name}: {m:?}");
    assert!(m.completed, "{name}: did not complete");
    assert_eq!(m.periods, setup.periods);
    assert_eq!(m.samples, setup.periods - setup.settle_periods);
    let rms = [m.rms_e1.into(), m.rms_e2.into(), m.rms_sigma.into()];
    let max = [m.max_e1.into(), m.max_e2.into(), m.max_sigma.into()];
    for (k, v) in rms.iter().chain(max.iter()).enumerate() {
        assert!(v.is_finite() && *v > 0.0, "{name}: metric {k} = {v}");
    }
    // docs/model.md §7 orientation for this rig and gains: L2[e] ~ 0.15 mm.
    for v in rms {
        assert!(v < 1.0 * MM, "{name}: rms {v} m");
    }
    for v in max {
        assert!(v < 3.0 * MM, "{name}: max {v} m");
    }
    // The paper's gains drive the valve bang-bang (the README's suite:
    // 95.8 % of axis-periods at a limit, 1.39 V mean |du|, 24.3 g/s of air on
    // the 20 s run): the same character over this run's window.
    let window_axis_periods = 2 * m.samples;
    let at_limit = m.at_limit as f64 / window_axis_periods as f64;
    assert!(
        (0.9..=0.99).contains(&at_limit),
        "{name}: at limit {at_limit}"
    );
    let du: f64 = m.mean_abs_du.into();
    assert!((1.0..=2.0).contains(&du), "{name}: mean |du| {du} V");
    let air_g_s = m.air.into() * 1e3 / (m.samples as f64 * setup.ts());
    assert!(
        (20.0..=28.0).contains(&air_g_s),
        "{name}: air {air_g_s} g/s"
    );
}

#[test]
fn f32_and_f64_runs_are_sane_and_close() {
    let setup = LoopSetup::FIRMWARE;
    let m32 = run_paper_sine::<f32, _>(&setup, &mut NoProbe).expect("paper config validates");
    let m64 = run_paper_sine::<f64, _>(&setup, &mut NoProbe).expect("paper config validates");
    check_sane("f32", &m32, &setup);
    check_sane("f64", &m64, &setup);
    assert!(m32.is_finite() && m64.is_finite());
    // The loop is a noisy bang-bang modulator: f32 and f64 trajectories part
    // after a while, but the statistics must agree.
    let pairs = [
        (m32.rms_e1 as f64, m64.rms_e1),
        (m32.rms_e2 as f64, m64.rms_e2),
        (m32.rms_sigma as f64, m64.rms_sigma),
    ];
    for (a, b) in pairs {
        assert!((a - b).abs() < 0.3 * b, "f32 {a} vs f64 {b}");
    }
    let mut s = String::new();
    write_metrics(&mut s, &setup, &m64).unwrap();
    println!("{s}");
    s.clear();
    write_metrics(&mut s, &setup, &m32).unwrap();
    println!("{s}");
}

/// The 10 kHz loop: the paper's gains at Ts = 0.1 ms (the law is
/// continuous-time; Z, dc1, dc2 are integrated by forward Euler and the
/// regressor filter is discretized for the period) against the rig at
/// 0.1 ms track as well as at 1 ms over the same window, t in [1 s, 3 s)
/// of the 0.25 Hz sine, and stay sane: the gains carry over.
#[test]
fn ten_khz_loop_tracks_like_the_1_ms_loop() {
    let fast = LoopSetup::FIRMWARE_10KHZ;
    let slow = LoopSetup {
        periods: 3_000,
        settle_periods: 1_000,
        ..LoopSetup::FIRMWARE
    };
    assert_eq!(fast.duration_s(), slow.duration_s());
    assert_eq!(fast.settle_s(), slow.settle_s());
    for seed in 1..=3 {
        let f = run_paper_sine::<f64, _>(&LoopSetup { seed, ..fast }, &mut NoProbe).unwrap();
        let s = run_paper_sine::<f64, _>(&LoopSetup { seed, ..slow }, &mut NoProbe).unwrap();
        println!("seed {seed}\n 10 kHz {f:?}\n 1 kHz {s:?}");
        assert!(f.completed && f.is_finite());
        assert_eq!(f.samples, 20_000);
        for (a, b, what) in [
            (f.rms_e1, s.rms_e1, "rms e1"),
            (f.rms_e2, s.rms_e2, "rms e2"),
            (f.rms_sigma, s.rms_sigma, "rms sigma"),
        ] {
            println!("  {what}: 10 kHz {:.3} mm, 1 kHz {:.3} mm", a / MM, b / MM);
            assert!(a < 1.25 * b, "seed {seed} {what}: 10 kHz {a} vs 1 kHz {b}");
            assert!(a < 0.5 * MM, "seed {seed} {what}: {a}");
        }
        assert!(
            f.max_sigma < 3.0 * MM,
            "seed {seed}: max sigma {}",
            f.max_sigma
        );
    }
}

#[test]
fn deterministic_bit_for_bit() {
    let setup = LoopSetup::FIRMWARE.with_periods(3000);
    let a = run_paper_sine::<f32, _>(&setup, &mut NoProbe).unwrap();
    let b = run_paper_sine::<f32, _>(&setup, &mut NoProbe).unwrap();
    assert_eq!(a.rms_e1.to_bits(), b.rms_e1.to_bits());
    assert_eq!(a.max_sigma.to_bits(), b.max_sigma.to_bits());
    assert_eq!(a.air.to_bits(), b.air.to_bits());
    assert_eq!(a, b);
    // Another seed is another noise realization.
    let c = run_paper_sine::<f32, _>(&LoopSetup { seed: 2, ..setup }, &mut NoProbe).unwrap();
    assert_ne!(a.rms_e1.to_bits(), c.rms_e1.to_bits());
}

#[derive(Default)]
struct Counting {
    open: Option<Section>,
    counts: [u32; 4],
}

impl Probe for Counting {
    fn enter(&mut self, s: Section) {
        assert_eq!(self.open, None, "sections nest");
        self.open = Some(s);
    }
    fn leave(&mut self, s: Section) {
        assert_eq!(self.open, Some(s), "leave without enter");
        self.open = None;
        self.counts[s as usize] += 1;
    }
}

#[test]
fn probe_sees_every_section_of_every_period() {
    let setup = LoopSetup::FIRMWARE.with_periods(50);
    let mut p = Counting::default();
    let m = run_paper_sine::<f32, _>(&setup, &mut p).unwrap();
    assert_eq!(p.open, None);
    assert_eq!(p.counts, [50; 4]);
    // Shorter than the settling window: no samples, NaN metrics, not "finite".
    assert_eq!(m.samples, 0);
    assert!(!m.is_finite());
}

#[test]
fn metrics_line_format() {
    let setup = LoopSetup::FIRMWARE.with_periods(2100);
    let m = run_paper_sine::<f32, _>(&setup, &mut NoProbe).unwrap();
    let mut s = String::new();
    write_metrics(&mut s, &setup, &m).unwrap();
    assert!(
        s.starts_with("metrics f32: seed=1 periods=2100 settle=2000 samples=100 completed=1 "),
        "{s}"
    );
    assert!(!s.contains('\n'));
    let fields: Vec<&str> = s.split(' ').filter(|f| f.contains('/')).collect();
    assert_eq!(fields.len(), 8, "{s}");
    for f in fields {
        let (name_val, bits) = f.split_once('/').unwrap();
        let (_, val) = name_val.split_once('=').unwrap();
        let v: f32 = val.parse().unwrap();
        assert_eq!(bits.len(), 8);
        assert_eq!(u32::from_str_radix(bits, 16).unwrap(), v.to_bits(), "{f}");
    }
}

/// The extended controller in the same no_std loop: completes, tracks the
/// slow sine, and its tagged metrics line parses like the paper law's.
#[test]
fn extended_controller_runs_in_the_same_loop() {
    let setup = LoopSetup::FIRMWARE.with_periods(4000);
    for m in [
        run_extended_sine::<f64, _>(&setup, &mut NoProbe)
            .unwrap()
            .rms_e1,
        run_extended_sine::<f32, _>(&setup, &mut NoProbe)
            .unwrap()
            .rms_e1 as f64,
    ] {
        assert!(m.is_finite() && m < 0.3e-3, "{m}");
    }
    let x = run_extended_sine::<f32, _>(&setup, &mut NoProbe).unwrap();
    let mut s = String::new();
    write_metrics_tagged(&mut s, " extended", &setup, &x).unwrap();
    assert!(
        s.starts_with("metrics f32 extended: seed=1 periods=4000 "),
        "{s}"
    );
}
