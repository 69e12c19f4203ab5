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
