//! The paper's experiments on the simulated rig, with the paper's gains
//! (`DiarcConfig::paper()`): what must hold (docs/model.md §6, 8).

use pneu::runner::{run, run_all, ControllerKind, RigPreset, RunOptions, RunResult};
use pneu::scenario::{Scenario, NAMES};

fn opts(name: &str, c: ControllerKind) -> RunOptions {
    RunOptions::new(Scenario::preset(name).unwrap(), c)
}

fn suite(c: ControllerKind) -> Vec<RunResult> {
    let jobs: Vec<RunOptions> = NAMES.iter().map(|n| opts(n, c)).collect();
    run_all(&jobs, |_, _, _| {})
}

#[test]
fn ideal_rig_tracks_the_slow_sine_below_a_tenth_of_a_millimetre() {
    let mut o = opts("sine-0.25", ControllerKind::Diarc);
    o.rig = RigPreset::Ideal.into();
    let r = run(&o);
    let m = r.metrics.expect("completed");
    println!(
        "ideal sine-0.25: L2[e] {:.3}/{:.3} mm",
        m.l2_e[0], m.l2_e[1]
    );
    assert!(m.l2_e[0] < 0.1 && m.l2_e[1] < 0.1, "{:?}", m.l2_e);
}

#[test]
fn paper_like_rig_no_scenario_diverges_and_the_paper_figures_hold() {
    let results = suite(ControllerKind::Diarc);
    for r in &results {
        assert!(
            r.outcome.completed(),
            "{}: {}",
            r.options.scenario.name,
            r.outcome.describe()
        );
    }
    for r in &results {
        let m = r.metrics.as_ref().unwrap();
        let p = r.options.scenario.paper;
        println!(
            "{:<12} L2[e] {:.2}/{:.2} (paper {:?}) max|e| {:.2}/{:.2} (paper {:?}) L2[sig] {:.2} (paper {:?}) max|sig| {:.2} (paper {:?})",
            r.options.scenario.name, m.l2_e[0], m.l2_e[1], p.l2_e, m.max_e[0], m.max_e[1], p.max_e, m.l2_sigma, p.l2_sigma,
            m.max_sigma, p.max_sigma
        );
        if ["sine-0.25", "sine-0.5", "multisine"].contains(&r.options.scenario.name.as_str()) {
            let l2 = p.l2_e.unwrap();
            assert!(
                m.l2_e[0] <= l2[0] && m.l2_e[1] <= l2[1],
                "{}: L2[e] {:?} vs paper {:?}",
                r.options.scenario.name,
                m.l2_e,
                l2
            );
            assert!(
                m.l2_sigma <= p.l2_sigma.unwrap(),
                "{}: L2[sigma]",
                r.options.scenario.name
            );
        }
    }
}

/// The peak errors of the paper's (bang-bang) law are chaotic: a slip at a
/// velocity reversal decides them (docs/model.md, erratum on chaotic
/// peaks), and a change of a few ulp anywhere in the loop redraws them. So
/// they are judged over noise seeds 1-20, as the median and the 90th
/// percentile (the 18th of 20); the worst seed is printed. Measured, max|e|
/// of the worse axis (paper figure: the smaller of the paper's two):
/// sine-0.25 median 1.24 mm (paper 1.31 / 1.40), 90th percentile 1.80
/// (1.37x), worst 2.21; multisine median 2.28 mm (paper 2.79 / 2.68),
/// 90th percentile 3.20 (1.19x), worst 3.30. Before the controller's
/// temperatures came from a table (a few ulp): 1.19 / 1.64 / 1.90 and
/// 2.72 / 3.38 / 3.59 mm - the same distribution (docs/cost.md).
#[test]
fn paper_law_peaks_over_seeds() {
    for (name, median_factor, p90_factor) in [("sine-0.25", 1.0, 1.5), ("multisine", 1.2, 1.35)] {
        let mut peaks = Vec::new();
        let mut paper = [0.0; 2];
        for seed in 1..=20 {
            let mut o = opts(name, ControllerKind::Diarc);
            o.seed = seed;
            let r = run(&o);
            paper = r.options.scenario.paper.max_e.unwrap();
            let m = r.metrics.unwrap();
            peaks.push(m.max_e[0].max(m.max_e[1]));
        }
        peaks.sort_by(f64::total_cmp);
        let (median, p90, worst) = (0.5 * (peaks[9] + peaks[10]), peaks[17], peaks[19]);
        let figure = paper[0].min(paper[1]);
        println!("{name}: max|e| over seeds 1-20 {peaks:.2?}, median {median:.2}, 90th percentile {p90:.2}, worst {worst:.2} (paper {paper:?})");
        assert!(median <= median_factor * figure, "{name}: median {median}");
        assert!(p90 <= p90_factor * figure, "{name}: 90th percentile {p90}");
    }
}

/// sine-0.5's peak errors: documented deviation from the paper's max|e|.
///
/// The peaks come from the piston sticking at velocity reversal (static
/// friction 110 N on cylinder 2) while the 0.5 Hz reference accelerates at
/// 1.2 m/s^2. They vary from seed to seed between about 1.7 and 4.6 mm on a
/// converged rig, with exact stick-slip friction and with the specification's (docs/model.md) tanh
/// smoothing integrated at 5 us alike (`examples/friction_seeds.rs`). The
/// test pins the band, so a change in the controller or rig that moves it is
/// seen; the README explains the gap.
#[test]
fn sine_half_hertz_peaks_stay_in_their_measured_band() {
    let r = run(&opts("sine-0.5", ControllerKind::Diarc));
    let m = r.metrics.unwrap();
    assert!(m.max_e[0] < 5.0 && m.max_e[1] < 5.0, "{:?}", m.max_e);
    assert!(m.l2_e[0] < 0.4 && m.l2_e[1] < 0.4, "{:?}", m.l2_e);
}

/// The paper's law under the load steps is a stick-slip loop that falls
/// into limit cycles: its L2[sigma] varies by 2x from seed to seed
/// (docs/model.md, erratum on chaotic peaks), so coupled and uncoupled are
/// compared by their medians over seeds 1-8, not on one seed (measured:
/// whole run 0.77 vs 0.97 mm, load phase 1.33 vs 1.80 mm; on single seeds
/// either can win).
#[test]
fn cross_coupling_lowers_the_synchronization_error_under_a_load_step() {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0
    };
    let over_seeds = |kind: ControllerKind| {
        let (mut whole, mut load) = (Vec::new(), Vec::new());
        for seed in 1..=8 {
            let mut o = opts("disturbance", kind);
            o.seed = seed;
            let m = run(&o).metrics.unwrap();
            whole.push(m.l2_sigma);
            load.push(m.load_phase.clone().unwrap().l2_sigma_mm);
        }
        println!("{kind:?}: L2[sigma] {whole:.3?}, load phase {load:.3?}");
        (median(whole), median(load))
    };
    let (cw, cl) = over_seeds(ControllerKind::Diarc);
    let (uw, ul) = over_seeds(ControllerKind::DiarcUncoupled);
    println!(
        "disturbance, median over seeds 1-8: L2[sigma] {cw:.3} coupled vs {uw:.3} uncoupled; load phase {cl:.3} vs {ul:.3}"
    );
    assert!(cw < uw);
    assert!(cl < ul);
    // On the sines coupling changes little: both axes already track closely.
    let s_c = run(&opts("sine-0.25", ControllerKind::Diarc))
        .metrics
        .unwrap();
    let s_u = run(&opts("sine-0.25", ControllerKind::DiarcUncoupled))
        .metrics
        .unwrap();
    println!(
        "sine-0.25: L2[sigma] {:.3} coupled vs {:.3} uncoupled",
        s_c.l2_sigma, s_u.l2_sigma
    );
    assert!((s_c.l2_sigma - s_u.l2_sigma).abs() < 0.1);
}

#[test]
fn end_of_dwell_and_load_phase_metrics_are_reported() {
    let step = run(&opts("smooth-step", ControllerKind::Diarc))
        .metrics
        .unwrap();
    let d = step.end_of_dwell.expect("smooth-step has dwells");
    // 20 s: seven complete dwells, the first ending at 2.53 s.
    assert_eq!(d.per_dwell_mm.len(), 7, "{:?}", d.per_dwell_mm);
    assert!(d.per_dwell_mm.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert_eq!(d.max_mm, d.per_dwell_mm.iter().cloned().fold(0.0, f64::max));
    println!("smooth-step end of dwell (mm): {:?}", d.per_dwell_mm);
    let dist = run(&opts("disturbance", ControllerKind::Diarc))
        .metrics
        .unwrap();
    let l = dist.load_phase.expect("disturbance has a load phase");
    assert!(l.l2_sigma_mm.is_finite() && l.l2_sigma_mm > 0.0);
    assert!(dist.end_of_dwell.is_none());
    assert!(run(&opts("sine-0.25", ControllerKind::Diarc))
        .metrics
        .unwrap()
        .load_phase
        .is_none());
}

#[test]
fn identical_seeds_give_bit_identical_runs_and_other_seeds_other_noise() {
    let a = run(&opts("multisine", ControllerKind::Diarc));
    let b = run(&opts("multisine", ControllerKind::Diarc));
    let mut o = opts("multisine", ControllerKind::Diarc);
    o.seed = 2;
    let c = run(&o);
    assert_eq!(a.record, b.record);
    assert_ne!(a.record.u, c.record.u);
    for k in 0..a.record.len() {
        assert_eq!(a.record.u[0][k].to_bits(), b.record.u[0][k].to_bits());
    }
}

#[test]
fn the_pid_baseline_runs_every_scenario() {
    for r in suite(ControllerKind::Pid) {
        assert!(r.outcome.completed(), "{}", r.outcome.describe());
        let m = r.metrics.unwrap();
        assert!(
            m.l2_e[0] < 2.0 && m.l2_e[1] < 2.0,
            "{}: {:?}",
            r.options.scenario.name,
            m.l2_e
        );
    }
}

#[test]
fn a_diverging_run_is_reported_as_such_never_as_a_number() {
    // A rig whose valve is four times stronger than the controller believes
    // and a 40 Hz spool: the loop is violently unstable.
    let mut cfg = RigPreset::PaperLike.config(1e-3);
    for a in cfg.axes.iter_mut() {
        a.valve_gain = 4.0;
        a.valve_frequency = 15.0;
        a.valve_damping = 0.1;
    }
    let mut o = opts("sine-0.5", ControllerKind::Diarc);
    o.rig = pneu::runner::RigSpec::Two(Box::new(cfg), "custom".into());
    let r = run(&o);
    if !r.outcome.completed() {
        assert!(r.metrics.is_none());
    }
    // And the runner's divergence check itself: a rig started at the end stop.
    let mut cfg = RigPreset::PaperLike.config(1e-3);
    cfg.axes[0].initial_position = 0.25;
    let mut o = opts("sine-0.25", ControllerKind::Diarc);
    o.rig = pneu::runner::RigSpec::Two(Box::new(cfg), "custom".into());
    let r = run(&o);
    assert!(!r.outcome.completed());
    assert!(r.metrics.is_none());
    assert!(r.outcome.describe().contains("end stop"));
}
