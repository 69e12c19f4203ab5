//! The `pneu` command: options, errors, JSON.

use std::process::Command;

fn pneu(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pneu"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn json_output_has_the_documented_schema() {
    let out = pneu(&[
        "--scenario",
        "sine-0.25",
        "--controller",
        "diarc",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["schema"], "pneu.suite/2");
    assert_eq!(doc["version"], env!("CARGO_PKG_VERSION"));
    let run = &doc["runs"][0];
    assert_eq!(run["scenario"], "sine-0.25");
    assert_eq!(run["controller"], "diarc");
    assert_eq!(run["rig"], "paper-like");
    assert_eq!(run["outcome"]["status"], "completed");
    for key in [
        "l2_e",
        "max_e",
        "l2_sigma",
        "max_sigma",
        "valve",
        "settle_s",
    ] {
        assert!(!run["metrics"][key].is_null(), "{key}");
    }
    assert_eq!(run["paper"]["l2_e"][0], 0.72);
    // What the run used: the scenario, the controller's and the rig's full
    // configuration, loadable as files.
    assert_eq!(run["scenario_spec"]["reference"]["kind"], "sine");
    assert_eq!(run["controller_config"]["kind"], "diarc");
    assert_eq!(run["controller_config"]["config"]["beta"][0], 0.3);
    assert_eq!(run["rig_config"]["config"]["axes"][1]["stiction"], 110.0);
    // Results on stdout; on stderr (not a terminal here: no progress bar)
    // only the summary line, and nothing with --quiet.
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 runs in"));
    let quiet = pneu(&[
        "-s",
        "sine-0.25",
        "-c",
        "pid",
        "--quiet",
        "--format",
        "json",
    ]);
    assert!(quiet.status.success() && quiet.stderr.is_empty());
}

#[test]
fn table_output_names_every_row() {
    let out = pneu(&["--scenario", "smooth-step"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for row in [
        "diarc ",
        "diarc-uncoupled",
        "pid",
        "paper (exp.)",
        "end-of-dwell",
        "settling window 2 s",
    ] {
        assert!(text.contains(row), "missing {row}:\n{text}");
    }
}

#[test]
fn bad_options_get_a_clear_message_and_a_non_zero_exit() {
    let out = pneu(&["--scenario", "sine-9"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown scenario `sine-9`"));
    let out = pneu(&["--ts=-1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--ts"));
    let out = pneu(&["--rig", "moon"]);
    assert!(!out.status.success());
}

#[test]
fn csv_files_are_written_per_run() {
    let dir = std::env::temp_dir().join(format!("pneu-csv-{}", std::process::id()));
    let out = pneu(&[
        "--scenario",
        "sine-0.25",
        "--controller",
        "pid",
        "--csv",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let file = dir.join("sine-0.25_pid_paper-like_seed1.csv");
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.starts_with("t_s,x_d_m,xdot_d_m_s,x1_m,x2_m,"),
        "units in the header"
    );
    assert_eq!(text.lines().count(), 20_001);
    let _ = std::fs::remove_dir_all(dir);
}

/// Found while trying it: `pneu --help` named the wrong default
/// controllers; lists take repetition and commas alike.
#[test]
fn help_names_the_default_suite_and_lists_take_both_forms() {
    let out = pneu(&["--help"]);
    let help = String::from_utf8_lossy(&out.stdout).replace(['\n', ' '], "");
    assert!(
        help.contains("diarc,diarc-uncoupled,pid,diarc-tuned,diarc-extended"),
        "{help}"
    );
    let a = pneu(&[
        "-s",
        "sine-0.25",
        "-c",
        "pid",
        "-c",
        "diarc",
        "--format",
        "json",
    ]);
    let b = pneu(&["-s", "sine-0.25", "-c", "pid,diarc", "--format", "json"]);
    assert!(a.status.success() && b.status.success());
    let ja: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    let jb: serde_json::Value = serde_json::from_slice(&b.stdout).unwrap();
    assert_eq!(ja["runs"], jb["runs"]);
    assert_eq!(ja["runs"].as_array().unwrap().len(), 2);
}

/// `pneu tune --rig-file`: the tuner takes any two-axis rig. The harsh
/// preset written as a file tunes exactly like `--rig harsh` (same
/// objective, bit for bit); the same file with an 80 Hz valve gives another
/// objective, and the report names the file.
#[test]
fn tune_accepts_a_rig_file() {
    let dir = std::env::temp_dir().join(format!("pneu-tune-rig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let harsh = dir.join("harsh.json");
    let out = pneu(&["config", "--rig", "harsh", "-o", harsh.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&harsh).unwrap()).unwrap();
    for axis in v["config"]["axes"].as_array_mut().unwrap() {
        axis["valve_frequency"] = serde_json::json!(80.0);
    }
    let slow = dir.join("slow-valve.json");
    std::fs::write(&slow, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let tune = |rig: &[&str]| -> serde_json::Value {
        let mut args = vec!["tune"];
        args.extend_from_slice(rig);
        args.extend_from_slice(&[
            "--iterations",
            "2",
            "--scenario",
            "sine-0.25",
            "--param",
            "lambda",
            "--format",
            "json",
        ]);
        let out = pneu(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let preset = tune(&["--rig", "harsh"]);
    let same = tune(&["--rig-file", harsh.to_str().unwrap()]);
    let other = tune(&["--rig-file", slow.to_str().unwrap()]);
    assert_eq!(preset["objective"], same["objective"]);
    assert_eq!(preset["start_objective"], same["start_objective"]);
    assert_eq!(same["rig"], harsh.to_str().unwrap());
    assert!(same["command"]
        .as_str()
        .unwrap()
        .starts_with("pneu tune --rig-file "));
    assert_ne!(other["start_objective"], same["start_objective"]);
    println!(
        "objective: harsh preset {} = harsh file {}; 80 Hz file {}",
        preset["objective"], same["objective"], other["objective"]
    );
    // A family: the slow file as a family rig, or draws of issue 16's
    // family; the objective is their aggregate, the command reproduces it.
    let fam = tune(&[
        "--rig",
        "harsh",
        "--family-rig",
        slow.to_str().unwrap(),
        "--aggregate",
        "worst",
    ]);
    assert_eq!(fam["family_size"], 1);
    let per: Vec<f64> = fam["per_rig_objective"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(fam["objective"].as_f64().unwrap(), per[0].max(per[1]));
    let draws = tune(&[
        "--family-draws",
        "2",
        "--family-seed",
        "7",
        "--aggregate",
        "cvar:0.5",
    ]);
    assert_eq!(draws["family_size"], 2);
    assert!(draws["command"]
        .as_str()
        .unwrap()
        .contains("--family-draws 2 --family-seed 7 --aggregate cvar:0.5"));
    // A three-axis rig and a missing file are refused, naming the file.
    let three = dir.join("three.json");
    let out = pneu(&[
        "config",
        "--rig",
        "harsh",
        "--axes",
        "3",
        "-o",
        three.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [three.to_str().unwrap(), "/nonexistent/rig.json"] {
        let out = pneu(&["tune", "--rig-file", f]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(f), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn identify_prints_identified_and_true_values_with_uncertainties() {
    let out = pneu(&[
        "identify", "--rig", "harsh", "--seed", "5", "--delay", "1", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["schema"], "pneu.identify/1");
    assert_eq!(doc["rig"], "harsh");
    assert_eq!(doc["seed"], 5);
    assert_eq!(doc["dead_time"], 1);
    assert_eq!(doc["truth"]["delay"], 1);
    for (i, a) in doc["result"]["axes"].as_array().unwrap().iter().enumerate() {
        let f = a["valve_frequency"]["value"].as_f64().unwrap();
        assert!((f / 100.0 - 1.0).abs() < 0.15, "axis {i}: {f} Hz");
        assert!(a["valve_frequency"]["sigma"].as_f64().unwrap() > 0.0);
        let m = a["mass"]["value"].as_f64().unwrap();
        let mt = doc["truth"]["axes"][i]["mass"].as_f64().unwrap();
        assert!((m / mt - 1.0).abs() < 0.1, "axis {i}: {m} kg vs {mt}");
        assert_eq!(a["dead_time"], 1);
    }
    assert_eq!(
        doc["result"]["plumbing"]["axes"][0]["fault"],
        serde_json::Value::Null
    );
    // The identified rig is a rig file.
    assert_eq!(doc["rig_config"]["axes"], 2);
    let ps = doc["rig_config"]["config"]["model"]["supply_pressure"]
        .as_f64()
        .unwrap();
    assert!((ps / 7e5 - 1.0).abs() < 0.02, "{ps}");

    // The table, from a rig file (the harsh preset as a file), and the
    // identified rig written as a file that loads as --rig-file.
    let dir = std::env::temp_dir().join(format!("pneu-identify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig = dir.join("harsh.json");
    let ident = dir.join("identified.json");
    assert!(
        pneu(&["config", "--rig", "harsh", "-o", rig.to_str().unwrap()])
            .status
            .success()
    );
    let out = pneu(&[
        "identify",
        "--rig-file",
        rig.to_str().unwrap(),
        "--seed",
        "5",
        "-o",
        ident.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    for s in [
        "plumbing check: ok",
        "axis 2",
        "valve_frequency [Hz]",
        "mass [kg]",
        "+- 1 se",
        "true",
    ] {
        assert!(table.contains(s), "{s}: {table}");
    }
    let out = pneu(&[
        "identify",
        "--rig-file",
        ident.to_str().unwrap(),
        "--seed",
        "6",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn identify_refuses_bad_input_by_name() {
    for (args, field) in [
        (&["identify", "--delay", "99"][..], "delay"),
        (&["identify", "--window", "0.5"][..], "window"),
        (&["identify", "--max-offset", "9"][..], "max_offset"),
        (&["identify", "--rig", "ideal"][..], "spool dynamics"),
        (&["identify", "--seed", "-1"][..], "seed"),
    ] {
        let out = pneu(args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(field), "{args:?}: {err}");
    }
}
