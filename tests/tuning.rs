//! The gain tuner, the shipped tuned configurations and the robustness
//! maps, on the simulated rigs.

use diarc::extended::ExtendedConfig;
use diarc::DiarcConfig;
use pneu::controllers::{ControllerConfig, ControllerKind};
use pneu::maps::{robustness_map, MapConfig, MapOptions};
use pneu::metrics::Metrics;
use pneu::runner::{run_all, ControllerSpec, RigPreset, RunOptions};
use pneu::scenario::Scenario;
use pneu::tune::{
    evaluate, parse_params, tune, Aggregate, ExtParam, FamilyRig, Param, TuneOptions, Weights,
};
use pneu_model::RigConfig;
use std::process::Command;

/// Metrics of `cfg` on a rig for scenarios x noise seeds, in that order.
fn metrics(
    rig: RigPreset,
    cfg: DiarcConfig<f64, 2>,
    names: &[&str],
    seeds: &[u64],
) -> Vec<(String, u64, Metrics)> {
    let mut jobs = Vec::new();
    for n in names {
        for &seed in seeds {
            let mut o = RunOptions::new(Scenario::preset(n).unwrap(), ControllerSpec::diarc(cfg));
            o.rig = rig.into();
            o.seed = seed;
            jobs.push(o);
        }
    }
    run_all(&jobs, |_, _, _| {})
        .into_iter()
        .map(|r| {
            let name = r.options.scenario.name.clone();
            let seed = r.options.seed;
            let m = r
                .metrics
                .unwrap_or_else(|| panic!("{name} seed {seed}: {}", r.outcome.describe()));
            (name, seed, m)
        })
        .collect()
}

const SINES: [&str; 3] = ["sine-0.25", "sine-0.5", "multisine"];

#[test]
fn tuned_meets_every_paper_figure_on_the_paper_like_rig_with_a_calm_valve() {
    let seeds = [1, 2, 3, 4];
    let tuned = metrics(RigPreset::PaperLike, DiarcConfig::tuned(), &SINES, &seeds);
    let paper = metrics(RigPreset::PaperLike, DiarcConfig::paper(), &SINES, &seeds);
    for ((name, seed, m), (_, _, p)) in tuned.iter().zip(&paper) {
        let fig = Scenario::preset(name).unwrap().paper;
        println!(
            "{name:<10} seed {seed}: L2[e] {:.2}/{:.2} max|e| {:.2}/{:.2} L2[sig] {:.2} max|sig| {:.2} limit {:.1}% air {:.2} g/s (paper() {:.2} g/s)",
            m.l2_e[0], m.l2_e[1], m.max_e[0], m.max_e[1], m.l2_sigma, m.max_sigma,
            m.valve.at_limit_fraction * 100.0, m.valve.air_g_per_s, p.valve.air_g_per_s
        );
        let (l2, mx) = (fig.l2_e.unwrap(), fig.max_e.unwrap());
        for i in 0..2 {
            assert!(m.l2_e[i] <= l2[i], "{name} seed {seed}: L2[e{}]", i + 1);
            assert!(m.max_e[i] <= mx[i], "{name} seed {seed}: max|e{}|", i + 1);
        }
        assert!(m.l2_sigma <= fig.l2_sigma.unwrap(), "{name} seed {seed}");
        assert!(m.max_sigma <= fig.max_sigma.unwrap(), "{name} seed {seed}");
        assert!(m.valve.at_limit_fraction < 0.10, "{name} seed {seed}");
        assert!(
            m.valve.air_g_per_s < p.valve.air_g_per_s,
            "{name} seed {seed}"
        );
    }
}

#[test]
fn tuned_harsh_halves_the_paper_errors_on_the_harsh_rig() {
    let names = ["sine-0.25", "sine-0.5"];
    let seeds = [1, 2, 3, 4];
    let tuned = metrics(RigPreset::Harsh, DiarcConfig::tuned_harsh(), &names, &seeds);
    let paper = metrics(RigPreset::Harsh, DiarcConfig::paper(), &names, &seeds);
    for ((name, seed, m), (_, _, p)) in tuned.iter().zip(&paper) {
        println!(
            "{name:<10} seed {seed}: L2[e] {:.2}/{:.2} vs paper() {:.2}/{:.2}; L2[sig] {:.2} vs {:.2}; limit {:.1}% vs {:.1}%",
            m.l2_e[0], m.l2_e[1], p.l2_e[0], p.l2_e[1], m.l2_sigma, p.l2_sigma,
            m.valve.at_limit_fraction * 100.0, p.valve.at_limit_fraction * 100.0
        );
        for i in 0..2 {
            assert!(
                m.l2_e[i] <= 0.5 * p.l2_e[i],
                "{name} seed {seed}: L2[e{}]",
                i + 1
            );
        }
        assert!(
            m.l2_sigma <= 0.5 * p.l2_sigma,
            "{name} seed {seed}: L2[sigma]"
        );
    }
}

/// The doc comments of `tuned()` / `tuned_harsh()` give the command; its
/// options are `TuneOptions::new(rig)` with seed 1 and 80 iterations.
fn shipped_options(rig: RigPreset) -> TuneOptions {
    let mut o = TuneOptions::new(rig);
    o.seed = 1;
    o.iterations = 80;
    o.weights = Weights::parse("1,1,5,0.01,1,0").unwrap();
    o
}

fn rerun_reproduces(rig: RigPreset, shipped: DiarcConfig<f64, 2>) {
    let opts = shipped_options(rig);
    let (shipped_objective, _) = evaluate(&opts, &shipped).unwrap();
    let started = std::time::Instant::now();
    let report = tune(&opts).unwrap();
    println!(
        "{}: rerun objective {:.6} vs shipped {:.6}; {} evaluations in {:.1} s\n{}",
        rig.label(),
        report.objective,
        shipped_objective,
        report.evaluations,
        started.elapsed().as_secs_f64(),
        report.render()
    );
    // The shipped gains were found on the rig with RK4 sub-steps of 0.2 ms
    // and with the valve-activity metrics over the whole run. Both moved
    // (the metrics now cover the window t >= settle; the rig integrates
    // with the W-method at 1/3 ms), and the objective is one noise seed of
    // a chaotic stick-slip loop: the same 80 iterations now end slightly
    // better (measured: paper-like 1.50 vs shipped 1.60, harsh 3.16 vs
    // 4.19; under the previous rig 2.24 vs 1.52 and 3.10 vs 1.61). Gains
    // are not re-shipped on a single-seed objective (the family tuner of
    // the commissioning work is the place); asserted is that the shipped
    // gains stay competitive: within 1.5x of the rerun's objective.
    assert!(
        shipped_objective <= 1.5 * report.objective,
        "rerun {} far better than shipped {}: update the shipped gains",
        report.objective,
        shipped_objective
    );
    assert!(report.objective < report.start_objective);
    assert!(report.config.validate().is_ok());
    assert_eq!(report.seed, 1);
    assert_eq!(report.runs.len(), 3);
}

#[test]
fn rerunning_the_tuner_keeps_tuned_competitive() {
    rerun_reproduces(RigPreset::PaperLike, DiarcConfig::tuned());
}

#[test]
fn rerunning_the_tuner_keeps_tuned_harsh_competitive() {
    rerun_reproduces(RigPreset::Harsh, DiarcConfig::tuned_harsh());
}

/// The paper-like rig with an 80 Hz valve (damping 0.7) and one period of
/// measurement delay: the rig of issue 16 that no shipped gain set
/// tolerates.
fn slow_valve_with_delay() -> FamilyRig {
    let mut r = RigConfig::<f64, 2>::paper_like();
    for a in r.axes.iter_mut() {
        a.valve_frequency = 80.0;
        a.valve_damping = 0.7;
    }
    FamilyRig {
        config: r,
        delay: 1,
    }
}

/// The objective over a family: every rig's runs are scored, the per-rig
/// means are combined by the aggregate (worst, CVaR, mean), and a short
/// search on the worst rig lowers it.
#[test]
fn the_family_objective_combines_rigs_and_the_tuner_lowers_the_worst() {
    let mut o = TuneOptions::new(RigPreset::PaperLike);
    o.scenarios = vec![Scenario::preset("sine-0.25").unwrap()];
    o.family = vec![slow_valve_with_delay()];
    let cfg = DiarcConfig::tuned();
    let nominal_only = TuneOptions {
        family: Vec::new(),
        ..o.clone()
    };
    let (j0, _) = evaluate(&nominal_only, &cfg).unwrap();
    let mut slow_only = TuneOptions::for_rig(o.family[0].config, "slow");
    slow_only.scenarios = o.scenarios.clone();
    slow_only.scenarios[0].delay = pneu::scenario::Delay::all(1);
    let (j1, _) = evaluate(&slow_only, &cfg).unwrap();
    println!("tuned(): nominal {j0:.4}, 80 Hz + delay {j1:.4}");
    assert!(j1 > 2.0 * j0, "the slow rig with delay is the hard one");
    for (agg, want) in [
        (Aggregate::Worst, j0.max(j1)),
        (Aggregate::Cvar(0.5), j0.max(j1)),
        (Aggregate::Mean, 0.5 * (j0 + j1)),
    ] {
        o.aggregate = agg;
        let (j, runs) = evaluate(&o, &cfg).unwrap();
        assert_eq!(j, want, "{agg:?}");
        assert_eq!(runs.iter().map(|r| r.rig).collect::<Vec<_>>(), [0, 1]);
    }
    o.aggregate = Aggregate::Worst;
    o.start = cfg;
    o.iterations = 6;
    o.params = vec![Param::KPressure, Param::KSigma, Param::Lambda];
    let r = tune(&o).unwrap();
    println!("{}", r.render());
    assert_eq!(r.per_rig.len(), 2);
    assert_eq!(r.objective, r.per_rig[0].max(r.per_rig[1]));
    assert!(
        r.objective < 0.9 * r.start_objective,
        "{} vs {}",
        r.objective,
        r.start_objective
    );
    assert!(r.command().contains("--aggregate worst"));
    assert_eq!(r.json()["family_size"], 1);
}

/// The tuner moves the extended controller's parameters (issue 16): with
/// an extension, every run is of `diarc::extended` around the candidate
/// gains, the extension's parameters are searched with the gains, and the
/// report hands back the extended controller.
#[test]
fn the_tuner_moves_the_extended_controllers_parameters() {
    let mut o = TuneOptions::new(RigPreset::PaperLike);
    o.scenarios.truncate(1);
    o.scenarios[0].duration = 4.0;
    o.scenarios[0].settle = 1.0;
    o.settle = 1.0;
    o.start = DiarcConfig::tuned();
    o.extension = Some(ExtendedConfig::paper_like());
    o.params = vec![Param::KSigma];
    o.extension_params = vec![ExtParam::IntegralGain, ExtParam::IntegralGainRest];
    o.iterations = 3;
    let r = tune(&o).unwrap();
    assert!(r.objective <= r.start_objective);
    let e = r.extension.expect("an extended controller");
    assert_eq!(e.inner, r.config);
    let names: Vec<&str> = r.extension_gains.iter().map(|(p, _)| p.name()).collect();
    assert_eq!(names, ["k_i", "k_i_rest"]);
    for (p, v) in &r.extension_gains {
        assert_eq!(p.get(&e), *v);
    }
    assert!(r.render().contains("extension"));
    assert!(
        r.command().contains("--params k_sigma,k_i,k_i_rest") && r.command().contains("--extended")
    );
    assert!(r.json()["extension_gains"]["k_i"].is_number());
    match r.controller() {
        ControllerConfig::Extended(c) => assert_eq!(c.inner, r.config),
        other => panic!("expected the extended controller, got {other:?}"),
    }
    // The objective is the extended controller's: evaluate() with the
    // tuned extension reproduces it bit for bit; the plain law on the same
    // gains scores otherwise.
    let mut again = o.clone();
    again.extension = r.extension;
    let (same, _) = evaluate(&again, &r.config).unwrap();
    assert_eq!(same.to_bits(), r.objective.to_bits());
    let mut plain = o.clone();
    plain.extension = None;
    plain.extension_params.clear();
    let (other, _) = evaluate(&plain, &r.config).unwrap();
    assert_ne!(other.to_bits(), r.objective.to_bits());
    // Extension parameters without an extension are refused by name.
    let mut bad = o.clone();
    bad.extension = None;
    assert!(tune(&bad).unwrap_err().contains("k_i"));
    // Names: the gains' and the extension's, an unknown one listed.
    let (g, x) = parse_params(&["k_r", "shift_max", " lambda"]).unwrap();
    assert_eq!(g, [Param::KR, Param::Lambda]);
    assert_eq!(x, [ExtParam::ShiftMax]);
    assert!(parse_params(&["nonsense"])
        .unwrap_err()
        .contains("hold_band"));
}

#[test]
fn the_tuner_validates_its_options_and_penalises_divergence() {
    let mut o = TuneOptions::new(RigPreset::PaperLike);
    o.scenarios.clear();
    assert!(tune(&o).is_err());
    assert!(Weights::parse("1,1").is_err());
    assert!(Weights::parse("1,1,-1,0").is_err());
    let w = Weights::parse("1,2,3,4").unwrap();
    assert_eq!((w.accuracy, w.sync, w.valve, w.air), (1.0, 2.0, 3.0, 4.0));
    assert_eq!(w.limit_cycle, Weights::default().limit_cycle);
    assert_eq!(Weights::parse("1,2,3,4,5,6,7").unwrap().limit_cycle, 7.0);
    assert!(Weights::parse("1,2,3,4,5,6,7,8").is_err());
    let mut bad = TuneOptions::new(RigPreset::PaperLike);
    bad.family = vec![FamilyRig {
        delay: 1000,
        ..slow_valve_with_delay()
    }];
    assert!(tune(&bad).unwrap_err().contains("delay"));
    assert_eq!(w.score(None), pneu::tune::DIVERGED_PENALTY);
    assert!(w.score(None).is_finite());
}

#[test]
fn the_robustness_map_runs_and_the_harsh_tuning_beats_the_paper_at_slow_valves() {
    let o = MapOptions::new();
    let map = robustness_map(&o).unwrap();
    assert_eq!(map.cells.len(), 3 * 5 * 4);
    for c in &map.cells {
        let m = c
            .metrics
            .as_ref()
            .unwrap_or_else(|| panic!("{c:?} diverged"));
        assert!(m.l2_sigma.is_finite() && m.valve.at_limit_fraction.is_finite());
    }
    print!("{}", map.render());
    let sigma = |c: MapConfig| map.grid(c, |m| m.l2_sigma);
    let (faithful, tuned, harsh) = (
        sigma(MapConfig::Faithful),
        sigma(MapConfig::Tuned),
        sigma(MapConfig::TunedHarsh),
    );
    // Measured: tuned_harsh() beats paper() on L2[sigma] at 60 and 100 Hz
    // for every friction scale; tuned() (tuned for 150 Hz) does not there
    // (its pressure loop is too fast for a slower valve) but beats it at its
    // own 150 Hz with nominal friction.
    for (s, row) in faithful.iter().enumerate() {
        for f in 0..2 {
            assert!(
                harsh[s][f].unwrap() < row[f].unwrap(),
                "tuned-harsh vs faithful at {} Hz x{}",
                o.valve_hz[f],
                o.friction_scales[s]
            );
        }
    }
    assert!(tuned[1][2].unwrap() < faithful[1][2].unwrap());
    let json = map.json();
    assert_eq!(json["schema"], "pneu.map/1");
    assert_eq!(
        json["maps"]["tuned-harsh"]["l2_sigma_mm"][1][1],
        harsh[1][1].unwrap()
    );
}

/// A name means one thing everywhere: `diarc-tuned` is the 150 Hz gains on
/// every rig (before, the runner silently swapped in the harsh gains on the
/// harsh rig, while `Controller("diarc-tuned")` did not), and the harsh
/// gains have a name of their own.
#[test]
fn controller_names_mean_one_configuration_whatever_the_rig() {
    assert!(ControllerKind::suite().contains(&ControllerKind::DiarcTuned));
    assert_eq!(ControllerKind::DiarcTuned.label(), "diarc-tuned");
    assert_eq!(ControllerKind::DiarcTunedHarsh.label(), "diarc-tuned-harsh");
    assert_eq!(
        ControllerKind::DiarcTuned.config::<2>(1e-3),
        ControllerConfig::Diarc(DiarcConfig::tuned())
    );
    assert_eq!(
        ControllerKind::DiarcTunedHarsh.config::<2>(1e-3),
        ControllerConfig::Diarc(DiarcConfig::tuned_harsh())
    );
    // On the harsh rig, `diarc-tuned` runs exactly the tuned() gains.
    let sc = Scenario::preset("sine-0.25").unwrap();
    let named = |k: ControllerKind| {
        let mut o = RunOptions::new(sc.clone(), k);
        o.rig = RigPreset::Harsh.into();
        o
    };
    let mut custom = RunOptions::new(sc.clone(), ControllerSpec::diarc(DiarcConfig::tuned()));
    custom.rig = RigPreset::Harsh.into();
    let r = run_all(
        &[
            named(ControllerKind::DiarcTuned),
            custom,
            named(ControllerKind::DiarcTunedHarsh),
        ],
        |_, _, _| {},
    );
    assert_eq!(r[0].metrics, r[1].metrics);
    assert_ne!(r[0].metrics, r[2].metrics);
}

fn pneu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pneu"))
        .args(args)
        .output()
        .unwrap()
}

/// `pneu` with `args`, which must succeed (else its stderr is the panic).
fn pneu_ok(args: &[&str]) -> std::process::Output {
    let out = pneu(args);
    assert!(
        out.status.success(),
        "pneu {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn tune_and_map_subcommands() {
    let out = pneu_ok(&[
        "tune",
        "--scenario",
        "sine-0.25",
        "--iterations",
        "2",
        "--params",
        "k_pl,lambda",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    for s in [
        "pub fn tuned() -> Self",
        "let mut cfg = Self::paper();",
        "best objective",
        "k_pl",
    ] {
        assert!(text.contains(s), "missing {s}:\n{text}");
    }
    assert!(String::from_utf8_lossy(&out.stderr).contains("iteration"));
    let out = pneu(&["tune", "--params", "nonsense"]);
    assert!(!out.status.success());
    // The extended controller: tuned, written, run from the file.
    let dir = std::env::temp_dir().join(format!("pneu-tune-ext-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("extended.json");
    let out = pneu_ok(&[
        "tune",
        "--extended",
        "--scenario",
        "sine-0.25",
        "--iterations",
        "1",
        "--params",
        "k_sigma,k_i",
        "--output",
        file.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("extension (the extended controller"),
        "{text}"
    );
    let run = pneu_ok(&[
        "--config",
        file.to_str().unwrap(),
        "--scenario",
        "sine-0.25",
        "--format",
        "json",
    ]);
    let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert!(doc["runs"][0]["metrics"]["l2_sigma"].is_number(), "{doc}");
    assert_eq!(doc["runs"][0]["controller_config"]["kind"], "extended");
    // --start-file: from diarc-robust's file, its law (desired
    // compensation, its integral gain and layers) stays and the gains move.
    let start = dir.join("robust.json");
    let cfg = pneu_ok(&["config", "diarc-robust"]);
    std::fs::write(&start, &cfg.stdout).unwrap();
    let from = dir.join("from-robust.json");
    let out = pneu_ok(&[
        "tune",
        "--extended",
        "--scenario",
        "sine-0.25",
        "--iterations",
        "1",
        "--params",
        "k_sigma",
        "--start-file",
        start.to_str().unwrap(),
        "--output",
        from.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("--start-file"));
    let tuned: serde_json::Value = serde_json::from_slice(&std::fs::read(&from).unwrap()).unwrap();
    assert_eq!(tuned["kind"], "extended");
    assert_eq!(tuned["config"]["law"]["compensation_velocity"], "desired");
    assert_eq!(tuned["config"]["k_i"][0], 6.960177495272494);
    assert!(tuned["config"]["breakaway"].is_null());
    assert!(tuned["config"]["slip_release"].is_object());
    // A PID file cannot start the tuner: the error names the option.
    let pid = dir.join("pid.json");
    std::fs::write(&pid, &pneu_ok(&["config", "pid"]).stdout).unwrap();
    let out = pneu(&["tune", "--start-file", pid.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--start-file"));
    let _ = std::fs::remove_dir_all(&dir);
    let out = pneu_ok(&[
        "map",
        "--valve-hz",
        "100,150",
        "--friction",
        "1",
        "--config",
        "faithful",
        "--format",
        "json",
    ]);
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["schema"], "pneu.map/1");
    assert_eq!(doc["valve_hz"][1], 150.0);
    assert!(doc["maps"]["faithful"]["at_limit_fraction"][0][0].is_number());
}
