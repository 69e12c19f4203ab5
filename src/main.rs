//! `pneu`: reproduce the paper's experiments on the simulated rig.
//!
//! `cargo run --release` runs the whole suite on the paper-like rig and
//! prints a table per scenario: ours (DIARC with cross-coupling, the paper's
//! gains), the paper's published figures, the beta = 0 baseline and the PID
//! baseline. See `pneu --help`.

use clap::{Parser, ValueEnum};
use pneu::runner::{self, ControllerKind, RigPreset, RunOptions, RunResult};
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
#[command(name = "pneu", version, about)]
struct Cli {
    /// Scenarios to run (default: all). One of: sine-0.25, sine-0.5,
    /// smooth-step, multisine, disturbance.
    #[arg(short, long = "scenario", value_name = "NAME")]
    scenarios: Vec<String>,
    /// Rig preset.
    #[arg(long, value_enum, default_value_t = RigPreset::PaperLike)]
    rig: RigPreset,
    /// Controllers to run (default: diarc, diarc-uncoupled and pid).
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
    match run(cli) {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("pneu: {msg}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode, String> {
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
                scenario: *s,
                controller: *c,
                rig: cli.rig,
                rig_config: None,
                diarc_config: None,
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
