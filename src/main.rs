//! `pneu`: reproduce the paper's experiments on the simulated rig.
//!
//! `cargo run --release` runs the whole suite on the paper-like rig and
//! prints a table per scenario: ours (DIARC with cross-coupling, the paper's
//! gains), the paper's published figures, the beta = 0 baseline and the PID
//! baseline. See `pneu --help`.
//!
//! `pneu tune ...` searches the DIARC gains by simulation ([`pneu::tune`]),
//! `pneu map ...` runs the robustness maps over valve bandwidth and friction
//! ([`pneu::maps`]).

use clap::{Args, Parser, Subcommand, ValueEnum};
use pneu::controllers::{ControllerConfig, ControllerKind, GuardSetting};
use pneu::runner::{self, ControllerSpec, RigPreset, RigSpec, RunOptions, RunResult};
use pneu::scenario::{Scenario, NAMES};
use pneu::table;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum Format {
    Table,
    Json,
}

/// Reproduce the experiments of Meng, Tao et al. (DIARC with cross-coupling
/// for dual-cylinder pneumatic synchronization) on the simulated rig.
#[derive(Parser, Debug)]
#[command(
    name = "pneu",
    version,
    about,
    args_conflicts_with_subcommands = true,
    allow_negative_numbers = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    suite: SuiteArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Tune the DIARC gains by simulation (Nelder-Mead, argmin) and print
    /// them as Rust code with a report.
    Tune(TuneArgs),
    /// Robustness maps: configurations over a grid of valve natural
    /// frequency x Coulomb-friction scale.
    Map(MapArgs),
    /// Identify a rig through its measurement / command interface (after a
    /// plumbing check): valve frequency and damping, dead time, valve null
    /// and gain, mass, friction, supply, each with its standard error.
    Identify(IdentifyArgs),
    /// Commission a rig: identify it, build a family of rigs around what
    /// was identified (its uncertainties widen it), tune the DIARC gains
    /// for that family; write the configuration and print the report.
    Commission(CommissionArgs),
    /// Print (or write) the file of a named controller, a rig preset or a
    /// preset scenario: the starting point of a `--config`, `--rig-file` or
    /// `--scenario-file` of your own.
    Config(ConfigArgs),
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct ConfigArgs {
    /// A controller name (diarc, diarc-tuned, diarc-tuned-harsh,
    /// diarc-robust, diarc-uncoupled, pid, diarc-extended).
    #[arg(value_enum, conflicts_with_all = ["rig", "scenario"])]
    controller: Option<ControllerKind>,
    /// A rig preset instead.
    #[arg(long, value_enum)]
    rig: Option<RigPreset>,
    /// A preset scenario instead.
    #[arg(long)]
    scenario: Option<String>,
    /// Number of axes (2..=4).
    #[arg(long, default_value_t = 2, value_parser = parse_axes)]
    axes: usize,
    /// Write to this file (JSON, or TOML for .toml) instead of printing.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

/// The simulated rig `identify` and `commission` run on: the "real" rig,
/// seen only through measure / apply.
#[derive(Args, Debug)]
struct SimulatedRigArgs {
    /// Rig preset to simulate (paper-like or harsh).
    #[arg(long, value_enum, default_value_t = RigPreset::PaperLike)]
    rig: RigPreset,
    /// A two-axis rig file to simulate instead of the preset.
    #[arg(long, value_name = "FILE", conflicts_with = "rig")]
    rig_file: Option<PathBuf>,
    /// Seed of the simulated sensor noise.
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    seed: u64,
    /// Measurement delay of the simulated rig, periods (0..=8).
    #[arg(long, default_value_t = 0)]
    delay: usize,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct IdentifyArgs {
    #[command(flatten)]
    sim: SimulatedRigArgs,
    /// Simulate a rig without a supply pressure sensor (the supply is then
    /// identified from the chamber pressures).
    #[arg(long)]
    no_supply_sensor: bool,
    /// Half width of the stroke window around mid-stroke, m.
    #[arg(long, default_value_t = 0.05)]
    window: f64,
    /// Largest command offset from the valve centre, V.
    #[arg(long, default_value_t = 1.5)]
    max_offset: f64,
    /// Print JSON (schema pneu.identify/1) instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the identified rig as a rig file (JSON, or TOML for .toml),
    /// loadable with --rig-file.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
}

/// Where the tuner starts.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum Start {
    /// `pneu::tune::start_for_valve` at the rig's slowest valve.
    Valve,
    /// `DiarcConfig::paper()`.
    Paper,
    /// `DiarcConfig::tuned()`.
    Tuned,
    /// `DiarcConfig::tuned_harsh()`.
    TunedHarsh,
    /// `DiarcConfig::robust()` (the plain law's family gains; for
    /// `diarc-robust` itself: `--extended --start-file` with the file of
    /// `pneu config diarc-robust`).
    Robust,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct TuneArgs {
    /// Rig preset.
    #[arg(long, value_enum, default_value_t = RigPreset::PaperLike)]
    rig: RigPreset,
    /// A two-axis rig file instead of the preset (written by `pneu config
    /// --rig`, then edited to the rig at hand).
    #[arg(long, value_name = "FILE", conflicts_with = "rig")]
    rig_file: Option<PathBuf>,
    /// Scenarios of every evaluation (repeatable or comma-separated;
    /// default: sine-0.25, sine-0.5, multisine).
    #[arg(short, long = "scenario", value_name = "NAME", value_delimiter = ',')]
    scenarios: Vec<String>,
    /// Sensor-noise seeds of every evaluation (repeatable or
    /// comma-separated; default 1).
    #[arg(long = "noise-seed", value_name = "N", value_delimiter = ',', value_parser = parse_seed)]
    noise_seeds: Vec<u64>,
    /// Seed of the initial simplex.
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    seed: u64,
    /// Nelder-Mead iterations.
    #[arg(long, default_value_t = 80)]
    iterations: u64,
    /// Objective weights acc,sync,valve,air[,peak[,du[,cycle]]] (per mm of
    /// mean L2[e], mm of L2[sigma], unit at-limit fraction, g/s of air, mm
    /// of max(max|e1|, max|e2|, max|sigma|), V of mean |du|, s in a limit
    /// cycle).
    #[arg(long)]
    weights: Option<String>,
    /// More two-axis rig files the objective is taken over besides the rig
    /// (repeatable or comma-separated): a family of rigs to tune for.
    #[arg(long = "family-rig", value_name = "FILE", value_delimiter = ',')]
    family_rigs: Vec<PathBuf>,
    /// How the objective combines the rigs: mean, worst, or cvar:ALPHA
    /// (the mean of the worst fraction ALPHA of the rigs).
    #[arg(long, default_value = "mean")]
    aggregate: String,
    /// Rigs drawn from issue 16's family around the rig
    /// (`pneu::family::RigFamily::paper()`: valve 80-250 Hz, damping
    /// 0.5-0.9, delay 0-1 period, supply 5-7 bar, payload 0-4 kg,
    /// friction 0.5-1.5x, valve gain +-10 %) for the objective.
    #[arg(long, default_value_t = 0)]
    family_draws: usize,
    /// Seed of those draws.
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    family_seed: u64,
    /// Gains searched, repeatable or comma-separated (k_r, k_r_ratio, k_pl,
    /// lambda, k_sigma, beta, gamma_c1, dc1_max, af_max, fl_max; default
    /// all; see `pneu::tune::Param`); with `--extended` also the
    /// extension's (k_i, k_i_rest, shift_max, hold_band, hold_release,
    /// estimation_min_speed; `pneu::tune::ExtParam`; default all).
    #[arg(long = "param", visible_alias = "params", value_delimiter = ',')]
    params: Vec<String>,
    /// Tune the extended controller (`diarc::extended`,
    /// `ExtendedConfig::paper_like()` around the start gains): the DIARC
    /// gains inside it and the extension's parameters.
    #[arg(long)]
    extended: bool,
    /// Size of the initial simplex (natural log).
    #[arg(long, default_value_t = 0.5)]
    spread: f64,
    /// Start configuration.
    #[arg(long, value_enum, default_value_t = Start::Valve)]
    start: Start,
    /// Start from a two-axis DIARC controller file instead (`pneu config`,
    /// `pneu tune --output` or `pneu commission --output`, edited); with
    /// `--extended`, an extended controller's file starts the extension's
    /// parameters as well.
    #[arg(long, value_name = "FILE", conflicts_with = "start")]
    start_file: Option<PathBuf>,
    /// Controller sample period, s.
    #[arg(long, default_value_t = 1e-3)]
    ts: f64,
    /// Settling window excluded from the metrics, s.
    #[arg(long, default_value_t = pneu::metrics::SETTLE)]
    settle: f64,
    /// Name of the constructor in the printed Rust code (default: tuned,
    /// tuned_harsh on the harsh rig).
    #[arg(long)]
    name: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write the tuned configuration as a controller file (JSON, or TOML
    /// for .toml) that `pneu --config` and Python's
    /// `pneu.load_controller_config` load unchanged.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct MapArgs {
    /// Scenario of every cell.
    #[arg(short, long = "scenario", default_value = "sine-0.25")]
    scenario: String,
    /// Valve natural frequencies, Hz (repeatable or comma-separated).
    #[arg(long, default_value = "60,100,150,200,250", value_delimiter = ',')]
    valve_hz: Vec<f64>,
    /// Coulomb-friction scales (F_c and F_s of paper_like; repeatable or
    /// comma-separated).
    #[arg(long, default_value = "0.5,1,1.5,2", value_delimiter = ',')]
    friction: Vec<f64>,
    /// Configurations (repeatable or comma-separated; default: faithful,
    /// tuned, tuned-harsh).
    #[arg(
        short,
        long = "config",
        value_enum,
        value_name = "CONFIG",
        value_delimiter = ','
    )]
    configs: Vec<pneu::maps::MapConfig>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    seed: u64,
    /// Controller sample period, s.
    #[arg(long, default_value_t = 1e-3)]
    ts: f64,
    /// Settling window excluded from the metrics, s.
    #[arg(long, default_value_t = pneu::metrics::SETTLE)]
    settle: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(Args, Debug)]
struct SuiteArgs {
    /// Preset scenarios to run (repeatable or comma-separated; default: all
    /// five unless --scenario-file is given). One of: sine-0.25, sine-0.5,
    /// smooth-step, multisine, disturbance.
    #[arg(short, long = "scenario", value_name = "NAME", value_delimiter = ',')]
    scenarios: Vec<String>,
    /// Scenario files to run (JSON, or TOML for .toml; repeatable; format
    /// in the README, "Scenario files").
    #[arg(long = "scenario-file", value_name = "FILE")]
    scenario_files: Vec<PathBuf>,
    /// Rig preset.
    #[arg(long, value_enum, default_value_t = RigPreset::PaperLike)]
    rig: RigPreset,
    /// A rig file instead of the preset (written by `pneu config --rig`).
    #[arg(long = "rig-file", value_name = "FILE")]
    rig_file: Option<PathBuf>,
    /// Named controllers to run (repeatable or comma-separated; default,
    /// unless --config is given: diarc, diarc-uncoupled, pid, diarc-tuned,
    /// diarc-extended).
    #[arg(
        short,
        long = "controller",
        value_enum,
        value_name = "CONTROLLER",
        value_delimiter = ','
    )]
    controllers: Vec<ControllerKind>,
    /// Controller files to run (written by `pneu tune --output` or
    /// `pneu config`; repeatable).
    #[arg(long = "config", value_name = "FILE")]
    configs: Vec<PathBuf>,
    /// Number of cylinders (2..=4): presets give every axis its own mass,
    /// friction and valve.
    #[arg(long, default_value_t = 2, value_parser = parse_axes)]
    axes: usize,
    /// The sensor-fault guard around every controller (diarc::guard): off,
    /// on, or position-only (no velocity sensor).
    #[arg(long, value_enum, default_value_t = GuardSetting::Off)]
    guard: GuardSetting,
    /// Controller sample period, s.
    #[arg(long, default_value_t = 1e-3)]
    ts: f64,
    /// Seed of the sensor noise (a scenario file's own `seed` wins).
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    seed: u64,
    /// Settling window excluded from the metrics, s (default: each
    /// scenario's own, 2 s for the presets).
    #[arg(long)]
    settle: Option<f64>,
    /// No progress on stderr (it is shown, with an ETA, only on a terminal).
    #[arg(long, short)]
    quiet: bool,
    /// Write every run's time series as CSV into this directory.
    #[arg(long, value_name = "DIR")]
    csv: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn parse_seed(s: &str) -> Result<u64, String> {
    let v: i128 = s
        .trim()
        .parse()
        .map_err(|_| format!("must be an integer in [0, 2^64), got `{s}`"))?;
    u64::try_from(v).map_err(|_| format!("must be in [0, 2^64), got {v}"))
}

fn parse_axes(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i64>() {
        Ok(n @ 2..=4) => Ok(n as usize),
        _ => Err(format!("must be 2, 3 or 4, got `{s}`")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run(cli.suite),
        Some(Command::Tune(a)) => tune(a),
        Some(Command::Map(a)) => map(a),
        Some(Command::Config(a)) => config(a),
        Some(Command::Identify(a)) => identify(a),
        Some(Command::Commission(a)) => commission(a),
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("pneu: {msg}");
            ExitCode::from(2)
        }
    }
}

fn scenario(name: &str) -> Result<Scenario, String> {
    Scenario::preset(name)
        .ok_or_else(|| format!("unknown scenario `{name}` (known: {})", NAMES.join(", ")))
}

fn check_ts_settle(ts: f64, settle: f64) -> Result<(), String> {
    if !(ts > 0.0 && ts <= 0.01) {
        return Err(format!("--ts must be in (0, 0.01] s, got {ts}"));
    }
    if !(settle >= 0.0 && settle.is_finite()) {
        return Err(format!("--settle must be >= 0, got {settle}"));
    }
    Ok(())
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct CommissionArgs {
    #[command(flatten)]
    sim: SimulatedRigArgs,
    /// Rigs drawn from the family around the identified one.
    #[arg(long, default_value_t = 4)]
    draws: usize,
    /// Seed of the family's draws.
    #[arg(long, default_value_t = 1, value_parser = parse_seed)]
    family_seed: u64,
    /// Standard errors the family spans on each side.
    #[arg(long, default_value_t = 3.0)]
    widen: f64,
    /// Smallest relative half width of the family (0..=0.5).
    #[arg(long, default_value_t = 0.1)]
    floor: f64,
    /// How the objective combines the rigs: mean, worst or cvar:ALPHA.
    #[arg(long, default_value = "cvar:0.3")]
    aggregate: String,
    /// Nelder-Mead iterations.
    #[arg(long, default_value_t = 60)]
    iterations: u64,
    /// Skip the verification on the rig (step 5: the tuned gains and
    /// diarc-robust's run the motions on the rig, the better is written).
    #[arg(long)]
    no_verify: bool,
    /// Write the commissioned controller file here (loadable with --config).
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print JSON (schema pneu.commission/1) instead of the text report.
    #[arg(long)]
    json: bool,
}

/// The two-axis rig `identify` / `commission` simulate (the preset or the
/// file) and its label; refused by name: other axis counts and rigs
/// without a valve to identify.
fn identifiable_rig(
    sim: &SimulatedRigArgs,
    what: &str,
) -> Result<(pneu_model::RigConfig<f64, 2>, String), String> {
    let rig = sim.rig;
    let (cfg, label) = match sim.rig_file.as_deref() {
        Some(f) => match pneu::files::load_rig(f)? {
            RigSpec::Two(cfg, _) => (*cfg, f.display().to_string()),
            RigSpec::Preset(p) => (p.config_n::<2>(1e-3), p.label().to_string()),
            other => {
                return Err(format!(
                    "{}: {what} runs two-axis rigs; this rig has {} axes",
                    f.display(),
                    other.axes().unwrap_or(0)
                ))
            }
        },
        None => (rig.config_n::<2>(1e-3), rig.label().to_string()),
    };
    if cfg.axes.iter().any(|t| !t.spool_dynamics) {
        return Err(format!(
            "--rig {label}: a rig without spool dynamics (the ideal rig) has no valve to identify"
        ));
    }
    Ok((cfg, label))
}

fn commission(a: CommissionArgs) -> Result<ExitCode, String> {
    use pneu::commission::{commission, CommissionOptions};
    let (cfg, label) = identifiable_rig(&a.sim, "commission")?;
    let opts = CommissionOptions {
        draws: a.draws,
        family_seed: a.family_seed,
        widen: a.widen,
        floor: a.floor,
        aggregate: pneu::tune::Aggregate::parse(&a.aggregate).map_err(|e| format!("--{e}"))?,
        iterations: a.iterations,
        verify: if a.no_verify {
            None
        } else {
            CommissionOptions::default().verify
        },
        ..CommissionOptions::default()
    };
    let (seed, delay) = (a.sim.seed, a.sim.delay);
    let mut io = pneu::axis_io::SimulatedRig::new(cfg, seed, delay)?;
    eprintln!(
        "pneu commission: rig {label} (noise seed {}, measurement delay {} periods): identify, family of {} draws, tune {} iterations",
        seed, delay, a.draws, a.iterations
    );
    let r = commission(&mut io, &cfg, &opts)?;
    if let Some(path) = &a.output {
        pneu::files::save_controller(path, "commissioned", &r.controller())?;
    }
    if a.json {
        let mut doc = r.json();
        doc["rig"] = label.into();
        doc["seed"] = seed.into();
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", r.render());
    }
    Ok(ExitCode::SUCCESS)
}

fn identify(a: IdentifyArgs) -> Result<ExitCode, String> {
    use pneu::identify::{identify_simulated, report_json, report_table, IdentifyOptions};
    let (cfg, label) = identifiable_rig(&a.sim, "identify")?;
    if cfg.sensors.pressure_noise == 0.0 && cfg.sensors.position_noise == 0.0 {
        eprintln!(
            "pneu identify: {label} has perfect sensors: the standard errors are floors only"
        );
    }
    let options = IdentifyOptions {
        window: a.window,
        max_offset: a.max_offset,
        ..IdentifyOptions::default()
    };
    let (seed, delay) = (a.sim.seed, a.sim.delay);
    let r = identify_simulated(&cfg, seed, delay, !a.no_supply_sensor, &options)
        .map_err(|e| e.to_string())?;
    let truth = Some((&cfg, delay));
    if let Some(path) = &a.output {
        let id = r.to_rig_config(&cfg)?;
        let spec = RigSpec::Two(Box::new(id), "identified".into());
        pneu::files::save_value(path, &pneu::files::rig_value(&spec, 2, cfg.ts))?;
    }
    if a.json {
        let mut doc = report_json(&r, &cfg, truth);
        doc["rig"] = label.clone().into();
        doc["seed"] = seed.into();
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "pneu identify: rig {label}, noise seed {}, measurement delay {} periods",
            seed, delay
        );
        print!("{}", report_table(&r, truth));
    }
    Ok(ExitCode::SUCCESS)
}

fn tune(a: TuneArgs) -> Result<ExitCode, String> {
    use pneu::tune::{TuneOptions, Weights};
    check_ts_settle(a.ts, a.settle)?;
    let mut o = match &a.rig_file {
        Some(f) => match pneu::files::load_rig(f)? {
            RigSpec::Two(cfg, _) => TuneOptions::for_rig(*cfg, &f.display().to_string()),
            RigSpec::Preset(p) => TuneOptions::new(p),
            _ => {
                return Err(format!(
                    "{}: the tuner tunes two-axis rigs; this rig has {} axes",
                    f.display(),
                    pneu::files::load_rig(f)?.axes().unwrap_or(0)
                ))
            }
        },
        None => TuneOptions::new(a.rig),
    };
    if !a.scenarios.is_empty() {
        o.scenarios = a
            .scenarios
            .iter()
            .map(|n| scenario(n))
            .collect::<Result<_, _>>()?;
    }
    if !a.noise_seeds.is_empty() {
        o.noise_seeds = a.noise_seeds.clone();
    }
    o.seed = a.seed;
    o.iterations = a.iterations;
    if let Some(w) = &a.weights {
        o.weights = Weights::parse(w)?;
    }
    o.aggregate = pneu::tune::Aggregate::parse(&a.aggregate).map_err(|e| format!("--{e}"))?;
    for f in &a.family_rigs {
        match pneu::files::load_rig(f)? {
            RigSpec::Two(cfg, _) => o.family.push(pneu::tune::FamilyRig::new(*cfg)),
            RigSpec::Preset(p) => o.family.push(pneu::tune::FamilyRig::new(p.config(a.ts))),
            _ => {
                return Err(format!(
                    "--family-rig {}: the tuner tunes two-axis rigs",
                    f.display()
                ))
            }
        }
        o.family_names.push(f.display().to_string());
    }
    if a.family_draws > 0 {
        let nominal = {
            let mut r = o.rig_config.unwrap_or_else(|| o.rig.config(a.ts));
            r.ts = a.ts;
            r
        };
        let fam = pneu::family::RigFamily::paper();
        for k in 0..a.family_draws as u64 {
            let d = fam.sample(&nominal, a.family_seed, k)?;
            o.family.push(pneu::tune::FamilyRig {
                config: d.config,
                delay: d.delay,
            });
        }
        o.family_draws = Some((a.family_draws, a.family_seed));
        o.family_label = Some(format!(
            "RigFamily::paper() around the rig, {} draws of seed {}",
            a.family_draws, a.family_seed
        ));
    }
    if a.extended {
        o.extension = Some(diarc::extended::ExtendedConfig::paper_like());
        o.extension_params = pneu::tune::ExtParam::ALL.to_vec();
    }
    if !a.params.is_empty() {
        let (params, extension_params) = pneu::tune::parse_params(&a.params)?;
        o.params = params;
        o.extension_params = extension_params;
    }
    o.spread = a.spread;
    o.start = match a.start {
        Start::Valve => o.start,
        Start::Paper => diarc::DiarcConfig::paper(),
        Start::Tuned => diarc::DiarcConfig::tuned(),
        Start::TunedHarsh => diarc::DiarcConfig::tuned_harsh(),
        Start::Robust => diarc::DiarcConfig::robust(),
    };
    if let Some(path) = &a.start_file {
        let what = |kind: &str| {
            format!(
                "--start-file {}: {kind}; the tuner starts from a two-axis DIARC or extended controller",
                path.display()
            )
        };
        match pneu::files::load_controller(path)? {
            ControllerSpec::Two(cfg, _) => match *cfg {
                ControllerConfig::Diarc(c) => o.start = c,
                ControllerConfig::Extended(x) => {
                    o.start = x.inner;
                    if let Some(ext) = o.extension.as_mut() {
                        *ext = *x;
                    }
                }
                ControllerConfig::Pid(_) => return Err(what("a PID configuration")),
            },
            ControllerSpec::Kind(_) => return Err(what("a named controller")),
            _ => return Err(what("not two axes")),
        }
    }
    o.ts = a.ts;
    o.settle = a.settle;
    o.progress = true;
    let report = pneu::tune::tune(&o)?;
    let name = a.name.clone().unwrap_or_else(|| {
        if a.rig == RigPreset::Harsh {
            "tuned_harsh".into()
        } else {
            "tuned".into()
        }
    });
    let mut command = report.command();
    if let Some(path) = &a.start_file {
        command += &format!(" --start-file {}", path.display());
    } else if a.start != Start::Valve {
        command += &format!(
            " --start {}",
            a.start
                .to_possible_value()
                .map(|v| v.get_name().to_string())
                .unwrap_or_default()
        );
    }
    if let Some(path) = &a.output {
        pneu::files::save_controller(
            path,
            &name.replace('_', "-"),
            &report.controller().with_ts(a.ts),
        )?;
        eprintln!("tuned configuration written to {}", path.display());
    }
    match a.format {
        Format::Table => {
            println!("// {command}");
            print!(
                "{}",
                report.rust_code(&name, &format!("Reproduce: `{command}`."))
            );
            println!();
            print!("{}", report.render());
        }
        Format::Json => {
            let mut doc = report.json();
            doc["command"] = serde_json::json!(command);
            doc["rust_code"] = serde_json::json!(report.rust_code(&name, ""));
            println!(
                "{}",
                serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn map(a: MapArgs) -> Result<ExitCode, String> {
    use pneu::maps::{robustness_map, MapOptions};
    check_ts_settle(a.ts, a.settle)?;
    let mut o = MapOptions::new();
    o.scenario = scenario(&a.scenario)?;
    o.valve_hz = a.valve_hz.clone();
    o.friction_scales = a.friction.clone();
    if !a.configs.is_empty() {
        o.configs = a.configs.clone();
    }
    o.seed = a.seed;
    o.ts = a.ts;
    o.settle = a.settle;
    o.progress = true;
    let started = std::time::Instant::now();
    let result = robustness_map(&o)?;
    eprintln!(
        "{} runs in {:.1} s",
        result.cells.len(),
        started.elapsed().as_secs_f64()
    );
    match a.format {
        Format::Table => print!("{}", result.render()),
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&result.json()).map_err(|e| e.to_string())?
        ),
    }
    Ok(ExitCode::SUCCESS)
}

fn config(a: ConfigArgs) -> Result<ExitCode, String> {
    let v = match (a.controller, a.rig, &a.scenario) {
        (Some(k), None, None) => pneu::files::named_controller_value(k, a.axes),
        (None, Some(r), None) => pneu::files::preset_rig_value(r, a.axes),
        (None, None, Some(n)) => serde_json::to_value(scenario(n)?).map_err(|e| e.to_string())?,
        _ => return Err("name one controller, or --rig PRESET, or --scenario NAME".into()),
    };
    match &a.output {
        Some(p) => {
            pneu::files::save_value(p, &v)?;
            eprintln!("written to {}", p.display());
        }
        None => println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        ),
    }
    Ok(ExitCode::SUCCESS)
}

fn run(cli: SuiteArgs) -> Result<ExitCode, String> {
    if !(cli.ts > 0.0 && cli.ts <= 0.01) {
        return Err(format!("--ts must be in (0, 0.01] s, got {}", cli.ts));
    }
    if let Some(s) = cli.settle {
        if !(s >= 0.0 && s.is_finite()) {
            return Err(format!("--settle must be >= 0 s, got {s}"));
        }
    }
    let mut scenarios = Vec::new();
    for n in &cli.scenarios {
        scenarios.push(scenario(n)?);
    }
    for f in &cli.scenario_files {
        scenarios.push(Scenario::load(f)?);
    }
    if scenarios.is_empty() {
        scenarios = Scenario::all();
    }
    let mut controllers: Vec<ControllerSpec> =
        cli.controllers.iter().map(|k| (*k).into()).collect();
    for f in &cli.configs {
        let c = pneu::files::load_controller(f)?;
        if let Some(n) = c.axes() {
            if n != cli.axes {
                return Err(format!(
                    "{}: the configuration is for {n} axes, the run has --axes {}",
                    f.display(),
                    cli.axes
                ));
            }
        }
        controllers.push(c);
    }
    if controllers.is_empty() {
        controllers = ControllerKind::suite()
            .iter()
            .map(|k| (*k).into())
            .collect();
    }
    let rig = match &cli.rig_file {
        Some(f) => {
            let r = pneu::files::load_rig(f)?;
            if let Some(n) = r.axes() {
                if n != cli.axes {
                    return Err(format!(
                        "{}: the rig has {n} axes, the run has --axes {}",
                        f.display(),
                        cli.axes
                    ));
                }
            }
            r
        }
        None => RigSpec::Preset(cli.rig),
    };
    let half = pneu_model::PlantModel::<f64>::paper()
        .cylinder
        .half_stroke();
    let mut jobs = Vec::new();
    for s in &scenarios {
        let mut s = s.clone();
        if let Some(settle) = cli.settle {
            s.settle = settle;
        }
        s.validate(cli.axes, half)?;
        for c in &controllers {
            jobs.push(RunOptions {
                rig: rig.clone(),
                axes: cli.axes,
                guard: cli.guard,
                ts: cli.ts,
                seed: cli.seed,
                // The time series only when they are written out.
                record: cli.csv.is_some(),
                ..RunOptions::new(s.clone(), c.clone())
            });
        }
    }
    let started = std::time::Instant::now();
    use std::io::IsTerminal;
    let bar = (!cli.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(jobs.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} runs, {elapsed} elapsed, ETA {eta} {msg}",
        ) {
            b.set_style(style);
        }
        b
    });
    let results: Vec<RunResult> = runner::run_all(&jobs, |_, _, r| {
        if let Some(b) = &bar {
            b.set_message(format!(
                "{} {} {}",
                r.options.scenario.name,
                r.options.controller.label(),
                r.outcome.describe()
            ));
            b.inc(1);
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !cli.quiet {
        for r in results.iter().filter(|r| !r.outcome.completed()) {
            eprintln!(
                "{} {}: {}",
                r.options.scenario.name,
                r.options.controller.label(),
                r.outcome.describe()
            );
        }
        eprintln!(
            "{} runs in {:.1} s",
            results.len(),
            started.elapsed().as_secs_f64()
        );
    }
    if let Some(dir) = &cli.csv {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        for r in &results {
            let safe = |s: String| {
                s.replace(
                    |c: char| !c.is_ascii_alphanumeric() && c != '-' && c != '.',
                    "_",
                )
            };
            let path = dir.join(format!(
                "{}_{}_{}_seed{}.csv",
                safe(r.options.scenario.name.clone()),
                safe(r.options.controller.label()),
                safe(r.options.rig.label()),
                r.options.noise_seed()
            ));
            let f = std::fs::File::create(&path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            r.record
                .write_csv(std::io::BufWriter::new(f))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        if !cli.quiet {
            eprintln!("CSV written to {}", dir.display());
        }
    }
    match cli.format {
        Format::Table => print!("{}", table::render(&results)),
        Format::Json => {
            let doc = table::json(&results);
            println!(
                "{}",
                serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?
            );
        }
    }
    let diverged = results.iter().any(|r| !r.outcome.completed());
    Ok(if diverged {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
