//! The ABI called from Rust the way C calls it.

use super::sim::*;
use super::*;
use diarc::trajectory::Sine;
use diarc::{SyncController, Trajectory};
use pneu_model::Rig;
use pneu_sim::LoopSetup;
use std::vec::Vec;

#[repr(C, align(8))]
struct Storage([u8; 4096]);

impl Storage {
    fn new() -> std::boxed::Box<Self> {
        std::boxed::Box::new(Storage([0; 4096]))
    }
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
}

fn init_paper(s: &mut Storage) -> *mut DiarcController {
    // SAFETY: 4096 aligned bytes owned by the test.
    let st = unsafe { diarc_init_paper(s.ptr(), DIARC_CONTROLLER_SIZE) };
    assert_eq!(st, DiarcStatus::Ok);
    s.ptr().cast()
}

fn step(
    h: *mut DiarcController,
    m: &DiarcMeasurement,
    r: &DiarcReference,
) -> ([f32; 2], DiarcStatus) {
    let mut u = [f32::NAN; 2];
    // SAFETY: valid handle and pointers.
    let st = unsafe { diarc_step(h, m, r, u.as_mut_ptr()) };
    (u, st)
}

/// A recorded closed-loop sequence: the Rust controller against the rig.
fn record(periods: usize) -> Vec<(DiarcMeasurement, DiarcReference, [f32; 2])> {
    let mut ctrl = Controller::<f32, 2>::paper().unwrap();
    let mut rig = Rig::<f32, 2>::paper_like().with_seed(7);
    let traj = Sine::<f32>::spec_025();
    (0..periods)
        .map(|k| {
            let m = rig.measure();
            let r = traj.at(k as f32 * 1e-3);
            let u = ctrl.step(&m, &r);
            rig.step(&u);
            (
                DiarcMeasurement::from_measurement(&m),
                DiarcReference::from_reference(&r),
                [u[0], u[1]],
            )
        })
        .collect()
}

#[test]
fn step_equals_the_rust_controller_bit_for_bit() {
    let seq = record(3000);
    let mut s = Storage::new();
    let h = init_paper(&mut s);
    let mut moved = 0;
    for (k, (m, r, u_rust)) in seq.iter().enumerate() {
        let (u, st) = step(h, m, r);
        assert_eq!(st, DiarcStatus::Ok, "period {k}");
        assert_eq!(u[0].to_bits(), u_rust[0].to_bits(), "period {k} axis 0");
        assert_eq!(u[1].to_bits(), u_rust[1].to_bits(), "period {k} axis 1");
        if u[0] != DIARC_VALVE_CENTRE {
            moved += 1;
        }
    }
    // The sequence exercises the law (the valve is not just centred).
    assert!(moved > 2000, "{moved}");
    let mut d = DiarcDiagnostics::default();
    // SAFETY: valid handle and output.
    assert_eq!(unsafe { diarc_diagnostics(h, &mut d) }, DiarcStatus::Ok);
    assert_eq!(d.periods, 3000);
    assert_eq!(d.fault_periods, 0);
    assert_eq!(d.fault, 0);
    assert_eq!(d.fault_axis, -1);
    assert_eq!(d.u, seq[2999].2);
    // sigma = e1 - e2 for the ring coupling of two axes.
    assert_eq!(d.sigma[0], d.e[0] - d.e[1]);
    assert!(d.e[0].abs() < 5e-3 && d.e[1].abs() < 5e-3, "{:?}", d.e);
    // theta1 moved from its initial [100, 80, 0].
    assert_ne!(d.theta1[0], [100.0, 80.0, 0.0]);
}

#[test]
fn init_with_paper_gains_equals_init_paper() {
    let seq = record(500);
    let mut a = Storage::new();
    let mut b = Storage::new();
    let ha = init_paper(&mut a);
    let mut g = DiarcGains {
        ts: 0.0,
        ..DiarcGains::paper()
    };
    // SAFETY: valid output.
    assert_eq!(unsafe { diarc_gains_paper(&mut g) }, DiarcStatus::Ok);
    assert_eq!(g.k_p, [30.0, 40.0]);
    assert_eq!(g.ts, 1e-3);
    // SAFETY: valid storage and gains.
    let st = unsafe { diarc_init(b.ptr(), DIARC_CONTROLLER_SIZE, &g) };
    assert_eq!(st, DiarcStatus::Ok);
    let hb: *mut DiarcController = b.ptr().cast();
    for (m, r, _) in &seq {
        assert_eq!(step(ha, m, r), step(hb, m, r));
    }
    // Other gains give other commands.
    g.k_q = [800.0, 800.0];
    // SAFETY: as above.
    let st = unsafe { diarc_init(b.ptr(), DIARC_CONTROLLER_SIZE, &g) };
    assert_eq!(st, DiarcStatus::Ok);
    let ha = init_paper(&mut a);
    let differ = seq
        .iter()
        .filter(|(m, r, _)| step(ha, m, r).0 != step(hb, m, r).0)
        .count();
    assert!(differ > 0);
}

#[test]
fn every_gain_field_is_named_when_rejected() {
    let names = [
        "beta",
        "lambda",
        "k_sigma",
        "k_p",
        "k_q",
        "h1",
        "eta1",
        "h2",
        "eta2",
        "gamma_c1",
        "dc1_max",
        "gamma_c2",
        "dc2_max",
        "ts",
        "estimation_stride",
    ];
    for (i, name) in names.iter().enumerate() {
        let mut g = DiarcGains::paper();
        let bad = -1.0;
        match i {
            0 => g.beta[1] = bad,
            1 => g.lambda[0] = bad,
            2 => g.k_sigma[1] = bad,
            3 => g.k_p[0] = bad,
            4 => g.k_q[1] = bad,
            5 => g.h1[0] = bad,
            6 => g.eta1[1] = bad,
            7 => g.h2[0] = bad,
            8 => g.eta2[1] = bad,
            9 => g.gamma_c1[0] = bad,
            10 => g.dc1_max[1] = bad,
            11 => g.gamma_c2[0] = bad,
            12 => g.dc2_max[1] = bad,
            13 => g.ts = bad,
            _ => g.estimation_stride = 0,
        }
        let mut s = Storage::new();
        // SAFETY: valid storage and gains.
        let st = unsafe { diarc_init(s.ptr(), DIARC_CONTROLLER_SIZE, &g) };
        assert_eq!(st as i32, 16 + i as i32, "{name}");
        let field = diarc_error_field(st as i32);
        assert!(!field.is_null());
        // SAFETY: a static NUL-terminated string.
        let field = unsafe { core::ffi::CStr::from_ptr(field) };
        assert_eq!(field.to_str().unwrap(), *name);
        // NaN is rejected with the same code.
        let mut g2 = g;
        if i == 13 {
            g2.ts = f32::NAN;
        }
        if i == 14 {
            g2.estimation_stride = 65;
        }
        // SAFETY: as above.
        let st2 = unsafe { diarc_init(s.ptr(), DIARC_CONTROLLER_SIZE, &g2) };
        assert_eq!(st2, st);
        // The storage is not a handle after a failed init.
        let (u, st) = step(
            s.ptr().cast(),
            &DiarcMeasurement::default(),
            &DiarcReference::default(),
        );
        assert_eq!(st, DiarcStatus::NotInitialized);
        assert_eq!(u, [DIARC_VALVE_CENTRE; 2]);
    }
    assert!(diarc_error_field(0).is_null());
    assert!(diarc_error_field(15).is_null());
    assert!(diarc_error_field(31).is_null());
    assert!(!diarc_status_str(-5).is_null());
}

#[test]
fn pointers_and_storage_errors_are_defined() {
    let mut s = Storage::new();
    // SAFETY: (all calls below) the pointers are null, or into the test's
    // own storage with the stated lengths.
    unsafe {
        assert_eq!(
            diarc_init_paper(ptr::null_mut(), 4096),
            DiarcStatus::NullPointer
        );
        assert_eq!(
            diarc_init_paper(s.ptr(), diarc_controller_size() - 1),
            DiarcStatus::StorageTooSmall
        );
        assert_eq!(
            diarc_init_paper(s.ptr().cast::<u8>().add(4).cast(), 4000),
            DiarcStatus::Misaligned
        );
        assert_eq!(
            diarc_init(s.ptr(), 4096, ptr::null()),
            DiarcStatus::NullPointer
        );
        assert_eq!(
            diarc_init(ptr::null_mut(), 4096, &DiarcGains::paper()),
            DiarcStatus::NullPointer
        );
        // Zeroed storage is no handle.
        let h: *mut DiarcController = s.ptr().cast();
        assert_eq!(diarc_rearm(h), DiarcStatus::NotInitialized);
        assert_eq!(diarc_rearm(ptr::null_mut()), DiarcStatus::NullPointer);
        let mut d = DiarcDiagnostics::default();
        assert_eq!(diarc_diagnostics(h, &mut d), DiarcStatus::NotInitialized);
        assert_eq!(
            diarc_diagnostics(h, ptr::null_mut()),
            DiarcStatus::NullPointer
        );
        let m = DiarcMeasurement::default();
        let r = DiarcReference::default();
        let mut u = [0.0f32; 2];
        assert_eq!(
            diarc_step(h, &m, &r, ptr::null_mut()),
            DiarcStatus::NullPointer
        );
        assert_eq!(
            diarc_step(h, &m, &r, u.as_mut_ptr()),
            DiarcStatus::NotInitialized
        );
        assert_eq!(u, [5.0, 5.0]);
        // A valid handle with null inputs: the safe command, no state change.
        let h = init_paper(&mut s);
        u = [0.0; 2];
        assert_eq!(
            diarc_step(h, ptr::null(), &r, u.as_mut_ptr()),
            DiarcStatus::NullPointer
        );
        assert_eq!(u, [5.0, 5.0]);
        assert_eq!(
            diarc_step(h, &m, ptr::null(), u.as_mut_ptr()),
            DiarcStatus::NullPointer
        );
        assert_eq!(diarc_diagnostics(h, &mut d), DiarcStatus::Ok);
        assert_eq!(d.periods, 0);
        assert_eq!(diarc_rearm(h), DiarcStatus::Ok);
        assert!(diarc_controller_size() <= DIARC_CONTROLLER_SIZE);
        assert!(size_of::<PneuRig>() <= PNEU_RIG_SIZE);
    }
}

#[test]
fn fault_codes_match_diarc_and_fault_periods_apply_the_safe_command() {
    for (f, code) in [
        (
            Fault::NonFiniteMeasurement,
            DiarcFault::NonFiniteMeasurement,
        ),
        (Fault::NonFiniteReference, DiarcFault::NonFiniteReference),
        (Fault::NonFiniteDemand, DiarcFault::NonFiniteDemand),
        (
            Fault::MeasurementOutOfRange,
            DiarcFault::MeasurementOutOfRange,
        ),
        (Fault::SupplyLow, DiarcFault::SupplyLow),
        (Fault::AwaitingRearm, DiarcFault::AwaitingRearm),
    ] {
        assert_eq!(f.code(), code as u32, "{f:?}");
    }
    let seq = record(1200);
    let mut s = Storage::new();
    let h = init_paper(&mut s);
    let mut d = DiarcDiagnostics::default();
    let mut faults = 0;
    for (k, (m, r, _)) in seq.iter().enumerate() {
        let mut m = *m;
        let mut r = *r;
        let expect = match k {
            1000..=1009 => {
                m.pa[1] = f32::NAN;
                Some((1, 1, DiarcSignal::PressureA, DiarcFaultKind::NonFinite))
            }
            1050..=1051 => {
                m.p_supply = 1.5e5;
                Some((5, -1, DiarcSignal::Supply, DiarcFaultKind::Low))
            }
            1060 => {
                m.x[0] = 0.3;
                Some((4, 0, DiarcSignal::Position, DiarcFaultKind::OutOfRange))
            }
            1070 => {
                r.x = f32::INFINITY;
                Some((2, -1, DiarcSignal::None, DiarcFaultKind::None))
            }
            _ => None,
        };
        let (u, st) = step(h, &m, &r);
        // SAFETY: valid handle and output.
        assert_eq!(unsafe { diarc_diagnostics(h, &mut d) }, DiarcStatus::Ok);
        match expect {
            Some((fault, axis, signal, kind)) => {
                faults += 1;
                assert_eq!(st, DiarcStatus::FaultPeriod, "period {k}");
                assert_eq!(u, [5.0, 5.0]);
                assert_eq!(d.fault, fault, "period {k}");
                assert_eq!(d.fault_axis, axis, "period {k}");
                assert_eq!(d.signal, signal as u32, "period {k}");
                assert_eq!(d.kind, kind as u32, "period {k}");
            }
            None => {
                assert_eq!(st, DiarcStatus::Ok, "period {k}");
                assert_eq!(d.fault, 0);
                assert!(u.iter().all(|v| (0.0..=10.0).contains(v)));
            }
        }
    }
    assert_eq!(d.fault_periods, faults);
    assert_eq!(faults, 14);
    assert_eq!(d.periods, 1200);
}

/// The C example's loop, written against the ABI, gives the metrics line
/// of `pneu_sim::run_paper_sine` exactly.
#[test]
fn the_abi_loop_prints_the_run_paper_sine_line() {
    let periods = 2600u32;
    let setup = LoopSetup::FIRMWARE.with_periods(periods);
    let rust = pneu_sim::run_paper_sine::<f32, _>(&setup, &mut pneu_sim::NoProbe).unwrap();
    let mut expected = std::string::String::new();
    pneu_sim::write_metrics(&mut expected, &setup, &rust).unwrap();

    let (mut cs, mut rs, mut ms) = (Storage::new(), Storage::new(), Storage::new());
    let ctl = init_paper(&mut cs);
    let rig: *mut PneuRig = rs.ptr().cast();
    let met: *mut PneuMetrics = ms.ptr().cast();
    let mut buf = [0 as c_char; 512];
    let mut n = 0usize;
    // SAFETY: the test's own storage and locals.
    unsafe {
        assert_eq!(
            pneu_rig_init_paper_like(rs.ptr(), PNEU_RIG_SIZE, 1),
            DiarcStatus::Ok
        );
        assert_eq!(
            pneu_metrics_write(met, buf.as_mut_ptr(), 512, &mut n),
            DiarcStatus::NotInitialized
        );
        assert_eq!(
            pneu_metrics_init(ms.ptr(), PNEU_METRICS_SIZE, rig, setup.settle_periods),
            DiarcStatus::Ok
        );
        for k in 0..periods {
            let mut r = DiarcReference::default();
            let mut m = DiarcMeasurement::default();
            let mut u = [0.0f32; 2];
            assert_eq!(
                pneu_reference_sine025(k as f64 * 1e-3, &mut r),
                DiarcStatus::Ok
            );
            assert_eq!(pneu_rig_measure(rig, &mut m), DiarcStatus::Ok);
            assert_eq!(diarc_step(ctl, &m, &r, u.as_mut_ptr()), DiarcStatus::Ok);
            assert_eq!(
                pneu_metrics_push(met, k, &r, rig, u.as_ptr()),
                DiarcStatus::Ok
            );
            assert_eq!(pneu_rig_step(rig, u.as_ptr()), DiarcStatus::Ok);
        }
        assert_eq!(pneu_metrics_finish(met, rig), DiarcStatus::Ok);
        assert_eq!(
            pneu_metrics_write(met, buf.as_mut_ptr(), 100, &mut n),
            DiarcStatus::StorageTooSmall
        );
        assert_eq!(
            pneu_metrics_write(met, buf.as_mut_ptr(), 512, &mut n),
            DiarcStatus::Ok
        );
        let line = core::ffi::CStr::from_ptr(buf.as_ptr()).to_str().unwrap();
        assert_eq!(n, line.len());
        assert_eq!(line, expected);
        assert!(line
            .starts_with("metrics f32: seed=1 periods=2600 settle=2000 samples=600 completed=1"));
    }
}

#[test]
fn a_diverging_run_is_reported() {
    let (mut rs, mut ms) = (Storage::new(), Storage::new());
    let rig: *mut PneuRig = rs.ptr().cast();
    let met: *mut PneuMetrics = ms.ptr().cast();
    // SAFETY: the test's own storage and locals.
    unsafe {
        assert_eq!(
            pneu_rig_init_paper_like(rs.ptr(), PNEU_RIG_SIZE, 1),
            DiarcStatus::Ok
        );
        assert_eq!(
            pneu_metrics_init(ms.ptr(), PNEU_METRICS_SIZE, rig, 0),
            DiarcStatus::Ok
        );
        let r = DiarcReference::default();
        // Full opening towards one end: the piston runs into the stop.
        let u = [10.0f32, 5.0];
        let mut k = 0;
        while pneu_metrics_push(met, k, &r, rig, u.as_ptr()) == DiarcStatus::Ok {
            assert_eq!(pneu_rig_step(rig, u.as_ptr()), DiarcStatus::Ok);
            k += 1;
            assert!(k < 20_000, "no end stop reached");
        }
        assert_eq!(
            pneu_metrics_push(met, k + 1, &r, rig, u.as_ptr()),
            DiarcStatus::Diverged
        );
        assert_eq!(pneu_metrics_finish(met, rig), DiarcStatus::Ok);
        let mut buf = [0 as c_char; 512];
        assert_eq!(
            pneu_metrics_write(met, buf.as_mut_ptr(), 512, ptr::null_mut()),
            DiarcStatus::Ok
        );
        let line = core::ffi::CStr::from_ptr(buf.as_ptr()).to_str().unwrap();
        assert!(line.contains(" completed=0 "), "{line}");
    }
}

#[test]
fn a_latched_fault_holds_the_safe_command_until_rearm() {
    let seq = record(300);
    let g = DiarcGains {
        latch_faults: 1,
        ..DiarcGains::paper()
    };
    assert_eq!(DiarcGains::paper().latch_faults, 0);
    let mut s = Storage::new();
    // SAFETY: valid storage and gains.
    let st = unsafe { diarc_init(s.ptr(), DIARC_CONTROLLER_SIZE, &g) };
    assert_eq!(st, DiarcStatus::Ok);
    let h: *mut DiarcController = s.ptr().cast();
    let mut d = DiarcDiagnostics::default();
    for (k, (m, r, u_rust)) in seq.iter().enumerate() {
        let mut m = *m;
        if k == 100 {
            m.xdot[0] = f32::NAN;
        }
        if k == 200 {
            // SAFETY: valid handle.
            assert_eq!(unsafe { diarc_rearm(h) }, DiarcStatus::Ok);
        }
        let (u, st) = step(h, &m, r);
        // SAFETY: valid handle and output.
        assert_eq!(unsafe { diarc_diagnostics(h, &mut d) }, DiarcStatus::Ok);
        match k {
            0..=99 => {
                assert_eq!(st, DiarcStatus::Ok);
                assert_eq!(u, *u_rust, "period {k}");
            }
            100 => assert_eq!((st, d.fault), (DiarcStatus::FaultPeriod, 1)),
            101..=199 => {
                assert_eq!(st, DiarcStatus::FaultPeriod, "period {k}");
                assert_eq!(d.fault, DiarcFault::AwaitingRearm as u32);
                assert_eq!(u, [5.0, 5.0]);
            }
            _ => assert_eq!((st, d.fault), (DiarcStatus::Ok, 0), "period {k}"),
        }
    }
    assert_eq!(d.fault_periods, 100);
}

/// `DiarcGains::estimation_stride` is the Rust controller's
/// `LawOptions::estimation_stride`: the same commands bit for bit, and
/// other commands than the paper's.
#[test]
fn the_estimation_stride_is_the_rust_option() {
    assert_eq!(DiarcGains::paper().estimation_stride, 1);
    let seq = record(2000);
    let g = DiarcGains {
        estimation_stride: 2,
        ..DiarcGains::paper()
    };
    let mut s = Storage::new();
    // SAFETY: valid storage and gains.
    let st = unsafe { diarc_init(s.ptr(), DIARC_CONTROLLER_SIZE, &g) };
    assert_eq!(st, DiarcStatus::Ok);
    let h: *mut DiarcController = s.ptr().cast();
    let opts = LawOptions {
        estimation_stride: 2,
        ..LawOptions::paper()
    };
    let mut rust = Controller::<f32, 2>::with_options(DiarcConfig::paper(), opts).unwrap();
    let mut differ = 0;
    for (k, (m, r, u_paper)) in seq.iter().enumerate() {
        let (u, st) = step(h, m, r);
        assert_eq!(st, DiarcStatus::Ok, "period {k}");
        let want = rust.step(&m.to_measurement(), &r.to_reference());
        assert_eq!(u[0].to_bits(), want[0].to_bits(), "period {k} axis 0");
        assert_eq!(u[1].to_bits(), want[1].to_bits(), "period {k} axis 1");
        differ += usize::from(u != *u_paper);
    }
    assert!(differ > 100, "{differ}");
}
