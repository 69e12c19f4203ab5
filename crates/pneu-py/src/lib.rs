//! # pneu-py: the `pneu` Python package (module `pneu._pneu`)
//!
//! Python bindings of the pneu workspace, built with maturin
//! (`pip install ./crates/pneu-py`). The Python layer (`python/pneu`) adds
//! plotting and the `python -m pneu` command; this crate provides:
//!
//! * [`controller`]: `Controller` (DIARC or PID, one `step` per period,
//!   diagnostics, estimates);
//! * [`rig`]: `Rig` (the simulated rig) and `Measurement`;
//! * [`config`]: `DiarcConfig`, `PidConfig`, `RigConfig` (every field
//!   readable and writable, validated by the Rust `validate()`);
//! * [`trajectory`]: `Trajectory` and `Scenario`;
//! * [`sim`]: `simulate`, `run_suite` and `RunResult` (the closed loop in
//!   Rust without the GIL; presets through `pneu::runner::run`);
//! * [`analysis`]: `tune` (the gain tuner) and `robustness_map` (valve
//!   frequency x friction maps), without the GIL;
//! * [`identify`]: `identify` (plumbing check and identification, on the
//!   simulated rig or through `measure`/`apply` callbacks), `IdentifyResult`;
//! * [`commission`]: `commission` (identification, family, tuning) and
//!   `CommissionResult`.

use pyo3::prelude::*;
use pyo3::types::PyList;

pub mod analysis;
pub mod commission;
pub mod config;
pub mod controller;
pub mod convert;
pub mod identify;
pub mod rig;
pub mod sim;
pub mod trajectory;

/// Native part of the `pneu` package (import `pneu`, not this).
#[pymodule]
fn _pneu(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<config::PyDiarcConfig>()?;
    m.add_class::<config::PyPidConfig>()?;
    m.add_class::<config::PyRigConfig>()?;
    m.add_class::<config::PyExtendedConfig>()?;
    m.add_class::<config::ConfigSection>()?;
    m.add_class::<rig::PyMeasurement>()?;
    m.add_class::<rig::PyRig>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<trajectory::PyScenario>()?;
    m.add_class::<sim::PyRunResult>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_suite, m)?)?;
    m.add_function(wrap_pyfunction!(sim::simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_result_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(sim::scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(sim::paper_figures, m)?)?;
    m.add_function(wrap_pyfunction!(sim::load_controller_config, m)?)?;
    m.add_function(wrap_pyfunction!(sim::save_controller_config, m)?)?;
    m.add_function(wrap_pyfunction!(controller::bench_step, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::tune, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::tune_run, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::robustness_map, m)?)?;
    identify::register(m)?;
    commission::register(m)?;
    m.add("MAP_CONFIGS", PyList::new(m.py(), analysis::MAP_CONFIGS)?)?;
    let (kinds, rigs) = sim::names(m.py())?;
    m.add("CONTROLLERS", kinds)?;
    m.add("RIG_PRESETS", rigs)?;
    m.add("RUST_VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
