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
use pneu::controllers::ControllerKind;
use pneu::runner::{self, RigPreset, RigSpec, RunOptions, RunResult};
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
#[command(name = "pneu", version, about, args_conflicts_with_subcommands = true)]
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
}

#[derive(Args, Debug)]
struct TuneArgs {
    /// Rig preset.
    #[arg(long, value_enum, default_value_t = RigPreset::PaperLike)]
    rig: RigPreset,
    /// Scenarios of every evaluation (default: sine-0.25, sine-0.5,
    /// multisine).
    #[arg(short, long = "scenario", value_name = "NAME")]
    scenarios: Vec<String>,
    /// Sensor-noise seeds of every evaluation (repeatable; default 1).
    #[arg(long = "noise-seed", value_name = "N")]
    noise_seeds: Vec<u64>,
    /// Seed of the initial simplex.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Nelder-Mead iterations.
    #[arg(long, default_value_t = 80)]
    iterations: u64,
    /// Objective weights acc,sync,valve,air[,peak[,du]] (per mm of mean
    /// L2[e], mm of L2[sigma], unit at-limit fraction, g/s of air, mm of
    /// max(max|e1|, max|e2|, max|sigma|), V of mean |du|).
    #[arg(long)]
    weights: Option<String>,
    /// Gains searched, comma-separated (k_r, k_r_ratio, k_pl, lambda,
    /// k_sigma, beta, gamma_c1, dc1_max, af_max, fl_max; default all; see
    /// `pneu::tune::Param`).
    #[arg(long)]
    params: Option<String>,
    /// Size of the initial simplex (natural log).
    #[arg(long, default_value_t = 0.5)]
    spread: f64,
    /// Start configuration.
    #[arg(long, value_enum, default_value_t = Start::Valve)]
    start: Start,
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
}

#[derive(Args, Debug)]
struct MapArgs {
    /// Scenario of every cell.
    #[arg(short, long = "scenario", default_value = "sine-0.25")]
    scenario: String,
    /// Valve natural frequencies, Hz, comma-separated.
    #[arg(long, default_value = "60,100,150,200,250", value_delimiter = ',')]
    valve_hz: Vec<f64>,
    /// Coulomb-friction scales (F_c and F_s of paper_like), comma-separated.
    #[arg(long, default_value = "0.5,1,1.5,2", value_delimiter = ',')]
    friction: Vec<f64>,
    /// Configurations (default: faithful, tuned, tuned-harsh).
    #[arg(short, long = "config", value_enum, value_name = "CONFIG")]
    configs: Vec<pneu::maps::MapConfig>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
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
    /// Scenarios to run (default: all). One of: sine-0.25, sine-0.5,
    /// smooth-step, multisine, disturbance.
    #[arg(short, long = "scenario", value_name = "NAME")]
    scenarios: Vec<String>,
    /// Rig preset.
    #[arg(long, value_enum, default_value_t = RigPreset::PaperLike)]
    rig: RigPreset,
    /// Controllers to run (default: diarc, diarc-uncoupled, pid and
    /// diarc-tuned).
    #[arg(short, long = "controller", value_enum, value_name = "CONTROLLER")]
    controllers: Vec<ControllerKind>,
    /// Controller sample period, s.
    #[arg(long, default_value_t = 1e-3)]
    ts: f64,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Settling window excluded from the metrics, s.
    #[arg(long, default_value_t = pneu::metrics::SETTLE)]
    settle: f64,
    /// Write every run's time series as CSV into this directory.
    #[arg(long, value_name = "DIR")]
    csv: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run(cli.suite),
        Some(Command::Tune(a)) => tune(a),
        Some(Command::Map(a)) => map(a),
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

fn tune(a: TuneArgs) -> Result<ExitCode, String> {
    use pneu::tune::{Param, TuneOptions, Weights};
    check_ts_settle(a.ts, a.settle)?;
    let mut o = TuneOptions::new(a.rig);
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
    if let Some(p) = &a.params {
        o.params = p
            .split(',')
            .map(|n| {
                Param::parse(n.trim()).ok_or_else(|| {
                    format!(
                        "unknown parameter `{n}` (known: {})",
                        Param::ALL.map(|p| p.name()).join(", ")
                    )
                })
            })
            .collect::<Result<_, _>>()?;
    }
    o.spread = a.spread;
    o.start = match a.start {
        Start::Valve => o.start,
        Start::Paper => diarc::DiarcConfig::paper(),
        Start::Tuned => diarc::DiarcConfig::tuned(),
        Start::TunedHarsh => diarc::DiarcConfig::tuned_harsh(),
    };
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
    if a.start != Start::Valve {
        command += &format!(
            " --start {}",
            a.start
                .to_possible_value()
                .map(|v| v.get_name().to_string())
                .unwrap_or_default()
        );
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

fn run(cli: SuiteArgs) -> Result<ExitCode, String> {
    if !(cli.ts > 0.0 && cli.ts <= 0.01) {
        return Err(format!("--ts must be in (0, 0.01] s, got {}", cli.ts));
    }
    if !(cli.settle >= 0.0 && cli.settle.is_finite()) {
        return Err(format!("--settle must be >= 0, got {}", cli.settle));
    }
    let names: Vec<String> = if cli.scenarios.is_empty() {
        NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        cli.scenarios.clone()
    };
    let mut scenarios = Vec::new();
    for n in &names {
        match Scenario::preset(n) {
            Some(s) => scenarios.push(s),
            None => {
                return Err(format!(
                    "unknown scenario `{n}` (known: {})",
                    NAMES.join(", ")
                ))
            }
        }
    }
    let controllers = if cli.controllers.is_empty() {
        ControllerKind::suite().to_vec()
    } else {
        cli.controllers.clone()
    };
    let mut jobs = Vec::new();
    for s in &scenarios {
        for c in &controllers {
            jobs.push(RunOptions {
                scenario: s.clone(),
                controller: (*c).into(),
                rig: RigSpec::Preset(cli.rig),
                axes: 2,
                ts: cli.ts,
                seed: cli.seed,
                settle: cli.settle,
            });
        }
    }
    let started = std::time::Instant::now();
    let results: Vec<RunResult> = runner::run_all(&jobs, |done, total, r| {
        eprintln!(
            "[{done:>2}/{total}] {:<12} {:<16} {}",
            r.options.scenario.name,
            r.options.controller.label(),
            r.outcome.describe()
        );
    });
    eprintln!(
        "{} runs in {:.1} s",
        results.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(dir) = &cli.csv {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        for r in &results {
            let path = dir.join(format!(
                "{}_{}_{}_seed{}.csv",
                r.options.scenario.name,
                r.options.controller.label(),
                r.options.rig.label(),
                r.options.seed
            ));
            let f = std::fs::File::create(&path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            r.record
                .write_csv(std::io::BufWriter::new(f))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        eprintln!("CSV written to {}", dir.display());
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
