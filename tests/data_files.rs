//! Scenarios, controllers and rigs as data: the shipped files, the CLI's
//! `--scenario-file`, `--config`, `--rig-file`, `--axes`, `tune --output`,
//! and the errors of bad input.

use diarc::DiarcConfig;
use pneu::controllers::ControllerKind;
use pneu::runner::{run, run_all, ControllerSpec, RunOptions};
use pneu::scenario::{Channel, FaultKind, Scenario, TruthField, NAMES};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn pneu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pneu"))
        .args(args)
        .output()
        .unwrap()
}

fn json_of(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pneu-data-files-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// The five paper scenarios are shipped as files equal to the built-in
/// presets, and survive JSON and TOML round trips.
#[test]
fn the_shipped_scenario_files_are_the_presets() {
    for name in NAMES {
        let preset = Scenario::preset(name).unwrap();
        let file = Scenario::load(&root().join(format!("scenarios/{name}.json"))).unwrap();
        assert_eq!(file, preset, "{name}");
        let toml = Scenario::parse(&preset.to_toml().unwrap(), true).unwrap();
        assert_eq!(toml, preset, "{name} (TOML)");
    }
}

/// The issue's example: a one-period measurement delay, a 50 ms NaN burst
/// on one velocity, a friction change at 10 s and a 5 bar supply.
fn example() -> PathBuf {
    root().join("scenarios/examples/delay-nan-friction-supply.json")
}

#[test]
fn the_example_scenario_holds_what_it_says() {
    let s = Scenario::load(&example()).unwrap();
    assert_eq!(s.delay.position, 1);
    assert_eq!(s.delay.velocity, 1);
    assert_eq!(s.faults.len(), 1);
    assert_eq!(s.faults[0].channel, Channel::Velocity);
    assert_eq!(s.faults[0].kind, FaultKind::Nan);
    assert_eq!(s.faults[0].duration, 0.05);
    assert!(s
        .truth
        .iter()
        .any(|c| c.at == 10.0 && matches!(c.change, TruthField::Coulomb(_))));
    assert!(s
        .truth
        .iter()
        .any(|c| c.change == TruthField::SupplyPressure(5e5)));
}

#[test]
fn a_scenario_file_runs_from_the_cli_with_the_runners_numbers() {
    let s = Scenario::load(&example()).unwrap();
    let path = example();
    let cli = json_of(&pneu(&[
        "--scenario-file",
        path.to_str().unwrap(),
        "--controller",
        "diarc,pid",
        "--format",
        "json",
    ]));
    let jobs: Vec<RunOptions> = [ControllerKind::Diarc, ControllerKind::Pid]
        .iter()
        .map(|k| RunOptions::new(s.clone(), *k))
        .collect();
    let lib = run_all(&jobs, |_, _, _| {});
    for (r, j) in lib.iter().zip(cli["runs"].as_array().unwrap()) {
        let m = serde_json::to_value(r.metrics.as_ref().unwrap()).unwrap();
        assert_eq!(j["metrics"], m);
    }
    // The schedule acts: each piece changes the result.
    let base = run(&RunOptions::new(s.clone(), ControllerKind::Pid));
    for strip in 0..4 {
        let mut t = s.clone();
        match strip {
            0 => t.delay = Default::default(),
            1 => t.faults.clear(),
            2 => t.truth.retain(|c| c.at != 10.0),
            _ => t.truth.retain(|c| c.at == 10.0),
        }
        let other = run(&RunOptions::new(t, ControllerKind::Pid));
        assert_ne!(other.metrics, base.metrics, "piece {strip} had no effect");
    }
}

#[test]
fn three_and_four_axes_run_every_scenario_and_two_axes_are_unchanged() {
    for axes in [3usize, 4] {
        let out = pneu(&["--axes", &axes.to_string(), "--format", "json"]);
        let doc = json_of(&out);
        let runs = doc["runs"].as_array().unwrap();
        assert_eq!(runs.len(), 25);
        for r in runs {
            assert_eq!(r["outcome"]["status"], "completed", "{axes} axes: {r}");
            assert_eq!(r["axes"], axes);
            assert_eq!(r["metrics"]["l2_e"].as_array().unwrap().len(), axes);
            assert_eq!(
                r["metrics"]["l2_sigma_pairs"].as_array().unwrap().len(),
                axes
            );
            // Every axis tracks: L2[e_i] below 2 mm for every controller.
            for v in r["metrics"]["l2_e"].as_array().unwrap() {
                assert!(v.as_f64().unwrap() < 2.0, "{axes} axes: {r}");
            }
        }
    }
    // N = 2 is the pinned suite (tests/pinned.rs); `--axes 2` is the default.
    let a = json_of(&pneu(&[
        "-s",
        "sine-0.25",
        "-c",
        "diarc",
        "--format",
        "json",
    ]));
    let b = json_of(&pneu(&[
        "-s",
        "sine-0.25",
        "-c",
        "diarc",
        "--axes",
        "2",
        "--format",
        "json",
    ]));
    assert_eq!(a["runs"][0]["metrics"], b["runs"][0]["metrics"]);
}

/// `pneu tune --output F` writes a controller file; `pneu --config F` and
/// the library give the in-memory configuration's results exactly.
#[test]
fn a_tuned_config_file_runs_like_the_in_memory_config() {
    let file = tmp("tuned.json");
    let out = pneu(&[
        "tune",
        "--iterations",
        "2",
        "--scenario",
        "sine-0.25",
        "--param",
        "beta,k_sigma",
        "--format",
        "json",
        "--output",
        file.to_str().unwrap(),
    ]);
    let report = json_of(&out);
    let loaded = pneu::files::load_controller(&file).unwrap();
    let ControllerSpec::Two(cfg, _) = &loaded else {
        panic!("a two-axis file")
    };
    let pneu::controllers::ControllerConfig::Diarc(cfg) = **cfg else {
        panic!("a DIARC file")
    };
    // The file holds the tuned gains of the report.
    let beta = report["gains"]["beta"].as_f64().unwrap();
    assert_eq!(cfg.beta[0], beta);
    let sc = Scenario::preset("sine-0.5").unwrap();
    let in_memory = run(&RunOptions::new(sc.clone(), ControllerSpec::diarc(cfg)));
    let from_file = run(&RunOptions::new(sc, loaded));
    assert_eq!(in_memory.metrics, from_file.metrics);
    let cli = json_of(&pneu(&[
        "-s",
        "sine-0.5",
        "--config",
        file.to_str().unwrap(),
        "--format",
        "json",
    ]));
    assert_eq!(
        cli["runs"][0]["metrics"],
        serde_json::to_value(in_memory.metrics.unwrap()).unwrap()
    );
    // The same file from TOML.
    let toml = tmp("tuned.toml");
    pneu::files::save_controller(
        &toml,
        "tuned",
        &pneu::controllers::ControllerConfig::Diarc(cfg),
    )
    .unwrap();
    let again = pneu::files::load_controller(&toml).unwrap();
    let ControllerSpec::Two(c2, _) = again else {
        panic!()
    };
    assert_eq!(*c2, pneu::controllers::ControllerConfig::Diarc(cfg));
}

/// An extended two-axis controller file of the repository: its name and
/// configuration.
fn extended_file(rel: &str) -> (String, diarc::extended::ExtendedConfig<f64, 2>) {
    let ControllerSpec::Two(c, name) = pneu::files::load_controller(&root().join(rel)).unwrap()
    else {
        panic!("a two-axis controller file")
    };
    let pneu::controllers::ControllerConfig::Extended(e) = *c else {
        panic!("an extended configuration")
    };
    (name, *e)
}

/// The start file of docs/family.md's integral-action study is the
/// previous `diarc-robust` (`docs/data/robust_previous.json`) with `k_i` 8
/// 1/s on both axes, its valve governor included, and nothing else
/// changed.
#[test]
fn the_integral_study_start_file_is_the_previous_diarc_robust_with_k_i_8() {
    let (name, start) = extended_file("docs/data/robust_integral_start.json");
    assert_eq!(name, "robust-integral-start");
    let (_, mut want) = extended_file("docs/data/robust_previous.json");
    want.k_i = nalgebra::SVector::repeat(8.0);
    assert!(want.governor.is_some());
    assert_eq!(start, want);
}

/// `diarc-robust` is the previous one (`docs/data/robust_governed_rate.json`)
/// with beta 0.05, K_sigma 13 000 N/m, the theta1 estimator held below
/// 2 mm/s and K_sigma under the governor (docs/family.md, "The estimator
/// held at rest and K_sigma under the governor"). That one is the
/// reversal study (`docs/data/reversal_study.json`) with the slip release
/// and the governor's floor 0.1, its action on the fast compensation's
/// rate and its engagement on the time at a limit alone; the one before
/// (`docs/data/robust_slip_release.json`) is the same with the study's
/// governor but the floor.
#[test]
fn diarc_robust_is_the_governed_rate_with_the_estimator_held_at_rest_and_k_sigma_governed() {
    let robust = diarc::extended::ExtendedConfig::<f64, 2>::robust();
    let (name, governed_rate) = extended_file("docs/data/robust_governed_rate.json");
    assert_eq!(name, "diarc-robust-governed-rate");
    let mut want = governed_rate;
    want.inner.beta = nalgebra::SVector::repeat(0.05);
    want.inner.k_sigma = nalgebra::SVector::repeat(13000.0);
    want.law.estimation_min_speed = 0.002;
    if let Some(g) = want.governor.as_mut() {
        g.sync = Some(diarc::extended::SyncGovernor::robust());
    }
    assert_eq!(robust, want);
    let (_, study) = extended_file("docs/data/reversal_study.json");
    let mut want = study;
    want.slip_release = Some(diarc::extended::SlipRelease::robust());
    if let Some(g) = want.governor.as_mut() {
        g.min_scale = 0.1;
        g.fast_rate = true;
        g.min_reversal_rate = 0.0;
    }
    assert_eq!(governed_rate, want);
    let (name, before) = extended_file("docs/data/robust_slip_release.json");
    assert_eq!(name, "diarc-robust-slip-release");
    let mut back = governed_rate;
    if let Some(g) = back.governor.as_mut() {
        g.fast_rate = false;
        g.min_reversal_rate = 3.0;
    }
    assert_eq!(before, back);
    // The one before those had the same law and governor but none of the
    // three layers: no integral action, no reversal, no slip release. Its
    // file predates `fast_rate`, which reads as false.
    let (_, prev) = extended_file("docs/data/robust_previous.json");
    assert!(prev.k_i.iter().all(|k| *k == 0.0));
    assert!(prev.reversal.is_none() && prev.slip_release.is_none());
    assert!(prev
        .governor
        .is_some_and(|g| !g.fast_rate && g.sync.is_none()));
    assert_eq!(prev.law, governed_rate.law);
}

#[test]
fn named_controller_and_rig_files_round_trip() {
    let f = tmp("tuned-harsh.json");
    let out = pneu(&[
        "config",
        "diarc-tuned-harsh",
        "--output",
        f.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let ControllerSpec::Two(c, name) = pneu::files::load_controller(&f).unwrap() else {
        panic!()
    };
    assert_eq!(name, "diarc-tuned-harsh");
    assert_eq!(
        *c,
        pneu::controllers::ControllerConfig::Diarc(DiarcConfig::tuned_harsh())
    );
    let r = tmp("harsh-rig.json");
    assert!(
        pneu(&["config", "--rig", "harsh", "-o", r.to_str().unwrap()])
            .status
            .success()
    );
    let a = json_of(&pneu(&[
        "-s",
        "sine-0.25",
        "-c",
        "pid",
        "--rig",
        "harsh",
        "--format",
        "json",
    ]));
    let b = json_of(&pneu(&[
        "-s",
        "sine-0.25",
        "-c",
        "pid",
        "--rig-file",
        r.to_str().unwrap(),
        "--format",
        "json",
    ]));
    assert_eq!(a["runs"][0]["metrics"], b["runs"][0]["metrics"]);
    // A misspelt field is an error naming it.
    let bad = tmp("bad.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    v["config"]["betta"] = v["config"]["beta"].clone();
    std::fs::write(&bad, v.to_string()).unwrap();
    let e = pneu::files::load_controller(&bad).unwrap_err();
    assert!(e.contains("betta"), "{e}");
    // A file for 3 axes does not silently run 2.
    let f3 = tmp("pid3.json");
    assert!(
        pneu(&["config", "pid", "--axes", "3", "-o", f3.to_str().unwrap()])
            .status
            .success()
    );
    let out = pneu(&["-s", "sine-0.25", "--config", f3.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("3 axes"));
    assert!(pneu(&[
        "-s",
        "sine-0.25",
        "--axes",
        "3",
        "--config",
        f3.to_str().unwrap()
    ])
    .status
    .success());
}

fn fails_with(args: &[&str], needle: &str) {
    let out = pneu(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err}");
}

/// Found while trying it: each of these printed a NaN table and exited 0,
/// or failed with "unexpected argument '-1'".
#[test]
fn bad_numbers_get_range_errors_naming_the_option() {
    fails_with(&["-s", "sine-0.25", "--settle", "25"], "settle");
    fails_with(&["--ts", "-1"], "--ts must be in (0, 0.01]");
    fails_with(&["--seed", "-1"], "must be in [0, 2^64)");
    fails_with(&["--axes", "5"], "must be 2, 3 or 4");
    fails_with(&["map", "--friction", "-1"], "friction");
    fails_with(&["tune", "--ts", "-1"], "--ts must be in (0, 0.01]");
}

#[test]
fn a_scenario_with_bad_fields_is_refused_naming_the_field() {
    let half = 0.25;
    let mut s = Scenario::preset("sine-0.25").unwrap();
    s.settle = 30.0;
    assert!(s.validate(2, half).unwrap_err().contains("settle"));
    let mut s = Scenario::preset("sine-0.25").unwrap();
    s.reference = pneu::reference::Traj::Sine(diarc::trajectory::Sine::new(0.3, 0.25));
    assert!(s.validate(2, half).unwrap_err().contains("stroke"));
    let mut s = Scenario::preset("disturbance").unwrap();
    s.loads[0].axis = 2;
    assert!(s.validate(2, half).unwrap_err().contains("loads[0].axis"));
    assert!(s.validate(3, half).is_ok());
    let e = Scenario::parse(r#"{"name": "x", "reference": {"kind": "sine", "amplitude": 0.1, "frequency_hz": -1}, "duration": 5}"#, false).unwrap_err();
    assert!(e.contains("frequency"), "{e}");
    let e = Scenario::parse(
        r#"{"name": "x", "reference": {"kind": "constant", "x": 0}, "duration": 5, "dealy": {}}"#,
        false,
    )
    .unwrap_err();
    assert!(e.contains("dealy"), "{e}");
    assert!(Path::new(&example()).exists());
}
