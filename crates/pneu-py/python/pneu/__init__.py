"""pneu: adaptive robust synchronization control of two pneumatic cylinders.

DIARC (direct-integration adaptive robust control) with cross-coupling of
the synchronization error, after Meng, Tao et al., on a simulated rig of two
rodless cylinders with proportional valves. Everything numerical runs in
Rust; this package is its NumPy interface.

Real-time use (one call per sample period from a rig driver)::

    import pneu
    ctrl = pneu.Controller("diarc")                 # the paper's gains, Ts = 1 ms
    u = ctrl.step(measurement, (x_d, xd_d, xdd_d, xddd_d))   # -> array of 2 V
    ctrl.diagnostics["sigma"], ctrl.estimates["theta1"]

The simulated rig, stepped from Python::

    rig = pneu.Rig("paper-like", seed=1)
    m = rig.measure(); u = ctrl.step(m, ref); rig.step(u)

Whole closed-loop runs in Rust (GIL released)::

    res = pneu.simulate("sine-0.25", controller="diarc", seed=1)
    res.metrics()          # identical to `pneu --scenario sine-0.25 --format json`
    res.t, res.e, res.sigma, res.theta1

Gain tuning and robustness maps (Rust, all cores, GIL released)::

    rep = pneu.tune(rig="harsh", scenarios=["sine-0.25"], iterations=20)
    rep["objective"], rep["gains"], rep["config"]   # a validated DiarcConfig
    maps = pneu.robustness_map()   # valve Hz x friction scale, per config
    maps["maps"]["tuned"]["l2_sigma"]              # 2-D array [friction, Hz]

Identification of a rig (plumbing check first; simulated, or a real rig
through ``measure()`` / ``apply(u)`` callbacks)::

    idr = pneu.identify(rig=pneu.RigConfig("harsh"), seed=3)
    idr.axes[0].valve_frequency.value, idr.axes[0].mass.sigma
    idr.to_rig_config(), idr.to_dict()

Commissioning: identify, a family of rigs around the identification, gains
tuned for that family (``pneu commission``)::

    com = pneu.commission(rig=pneu.RigConfig("harsh"), seed=3, iterations=20)
    com.config, com.predicted, print(com.report)   # DiarcConfig, per-rig rows

The same maps on a Dask cluster: ``pneu.cluster.map_sweep(client, ...)``.

Figures of the paper: ``pneu.plot`` (needs matplotlib) and
``python -m pneu reproduce --plots DIR``; the maps as colour maps:
``pneu.plot.robustness_maps`` and ``python -m pneu maps --plots DIR``.
"""

from __future__ import annotations

from ._pneu import (
    CONTROLLERS,
    MAP_CONFIGS,
    RIG_PRESETS,
    RUST_VERSION,
    AxisIdentification,
    CommissionResult,
    ConfigSection,
    Controller,
    DiarcConfig,
    Estimate,
    ExtendedConfig,
    IdentifyResult,
    Measurement,
    PidConfig,
    PlumbingError,
    Rig,
    RigConfig,
    RunResult,
    Scenario,
    Trajectory,
    commission,
    identify,
    load_controller_config,
    paper_figures,
    robustness_map,
    run_suite,
    save_controller_config,
    scenarios,
    simulate,
    simulate_many,
    tune,
)

try:  # the installed distribution's version
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _version

    try:
        __version__ = _version("pneu")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        from ._pneu import RUST_VERSION as __version__
except ImportError:  # pragma: no cover
    from ._pneu import RUST_VERSION as __version__


def scenario(name: str) -> Scenario:
    """The scenario preset ``name`` (see :func:`scenarios`)."""
    return Scenario(name)


def __getattr__(name: str):
    # `pneu.plot` and `pneu.cluster` are imported lazily: matplotlib and
    # dask are optional.
    if name in ("plot", "cluster"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'pneu' has no attribute {name!r}")


__all__ = [
    "CONTROLLERS",
    "MAP_CONFIGS",
    "RIG_PRESETS",
    "RUST_VERSION",
    "AxisIdentification",
    "CommissionResult",
    "ConfigSection",
    "Controller",
    "DiarcConfig",
    "Estimate",
    "ExtendedConfig",
    "IdentifyResult",
    "Measurement",
    "PidConfig",
    "PlumbingError",
    "Rig",
    "RigConfig",
    "RunResult",
    "Scenario",
    "Trajectory",
    "__version__",
    "commission",
    "identify",
    "load_controller_config",
    "paper_figures",
    "robustness_map",
    "run_suite",
    "save_controller_config",
    "scenario",
    "scenarios",
    "simulate",
    "simulate_many",
    "tune",
]
