"""Sweeps and tunings on an existing cluster (Dask distributed) through the
Python API.

:func:`tune` and :func:`commission` are :func:`pneu.tune` and
:func:`pneu.commission` with the tuner's closed-loop runs submitted to the
cluster: the one tuner (Rust, on the calling machine) hands every
evaluation's runs to an ``evaluate`` callable that submits each as a task
(``pneu._pneu._tune_run``: the run the tuner would have made itself) and
gathers their metrics. Same options, same evaluations, same numbers, bit
for bit; the search itself stays sequential (each Nelder-Mead step needs
the previous one's objective), so a cluster helps as far as one
evaluation has runs (rigs x scenarios x noise seeds).

:func:`map_sweep` computes the robustness maps of :func:`pneu.robustness_map`
with one task per grid cell submitted to a ``dask.distributed.Client``:
each task builds the cell's rig as a :class:`pneu.RigConfig` (``paper_like()``
with every axis' spool natural frequency set to the cell's and the Coulomb
and static friction scaled) and runs :func:`pneu.simulate` with the
configuration's :class:`pneu.DiarcConfig`. These are the very runs of
``pneu::maps::robustness_map`` (same rig values, same controller, same
seed, same loop), so the numbers are identical, bit for bit; the cluster
only spreads them over more machines.

Needs ``dask[distributed]`` (``pip install 'pneu[cluster]'``); dask is
imported only when :func:`map_sweep` runs::

    from dask.distributed import Client
    import pneu.cluster
    client = Client("tcp://scheduler:8786")
    result = pneu.cluster.map_sweep(client, [100, 150], [1.0, 2.0], ["tuned"])
    pneu.plot.robustness_maps(result, "maps/")
    rep = pneu.cluster.tune(client, rig="harsh", iterations=20)   # as pneu.tune
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import pneu

#: The map's default axes and configurations (as ``pneu.robustness_map``).
DEFAULT_FREQUENCIES: Tuple[float, ...] = (60.0, 100.0, 150.0, 200.0, 250.0)
DEFAULT_FRICTION_SCALES: Tuple[float, ...] = (0.5, 1.0, 1.5, 2.0)
DEFAULT_CONFIGS: Tuple[str, ...] = ("faithful", "tuned", "tuned-harsh")

#: The metric grids of a map (keys of ``result["maps"][config]``).
_METRICS = ("l2_sigma", "max_sigma", "l2_e", "at_limit", "mean_abs_du", "air_g_per_s")


def cell_rig(valve_hz: float, friction_scale: float, base: Any = None):
    """The rig of one map cell: ``base`` (default ``RigConfig.paper_like()``)
    with every axis' ``valve_frequency`` set to ``valve_hz`` and ``coulomb``
    and ``stiction`` multiplied by ``friction_scale`` (as
    ``pneu::maps::MapOptions::rig``)."""
    import pneu

    base = pneu.RigConfig.paper_like() if base is None else base
    coulomb = [float(c) * friction_scale for c in base.coulomb]
    stiction = [float(s) * friction_scale for s in base.stiction]
    return base.replace(
        valve_frequency=[float(valve_hz), float(valve_hz)],
        coulomb=coulomb,
        stiction=stiction,
    )


def run_cell(
    config: str,
    valve_hz: float,
    friction_scale: float,
    scenario: str = "sine-0.25",
    seed: int = 1,
    ts: float = 1e-3,
    settle: float = 2.0,
) -> Optional[Dict[str, float]]:
    """One map cell (the task a worker runs): the metrics of the run, None if
    it diverged."""
    import pneu

    rig = cell_rig(valve_hz, friction_scale)
    r = pneu.simulate(scenario, controller=pneu.DiarcConfig(config), rig=rig,
                      ts=ts, seed=seed, settle=settle)
    m = r.metrics()
    if not m:
        return None
    return {
        "l2_sigma": m["l2_sigma"],
        "max_sigma": m["max_sigma"],
        "l2_e": 0.5 * (m["l2_e"][0] + m["l2_e"][1]),
        "at_limit": m["valve"]["at_limit_fraction"],
        "mean_abs_du": m["valve"]["mean_abs_du"],
        "air_g_per_s": m["valve"]["air_g_per_s"],
    }


def map_sweep(
    client: Any,
    frequencies: Optional[Sequence[float]] = None,
    friction_scales: Optional[Sequence[float]] = None,
    configs: Optional[Sequence[str]] = None,
    scenario: str = "sine-0.25",
    seed: int = 1,
    *,
    ts: float = 1e-3,
    settle: float = 2.0,
) -> Dict[str, Any]:
    """The robustness maps on a Dask cluster: one task per (configuration,
    friction scale, valve frequency) cell submitted to ``client`` (a
    ``dask.distributed.Client``; every worker needs ``pneu`` installed).

    Returns the structure of :func:`pneu.robustness_map`: scenario, seed,
    ts, settle, frequencies, friction_scales, configs and maps: config ->
    {l2_sigma, max_sigma, l2_e, at_limit, mean_abs_du, air_g_per_s:
    2-D arrays [friction, frequency] (NaN: diverged), completed: bool}.
    """
    try:
        from dask.distributed import wait  # noqa: F401  (lazy: dask is optional)
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "pneu.cluster.map_sweep needs dask[distributed]: pip install 'pneu[cluster]'"
        ) from e
    import pneu

    freqs = [float(f) for f in (DEFAULT_FREQUENCIES if frequencies is None else frequencies)]
    scales = [float(s) for s in (DEFAULT_FRICTION_SCALES if friction_scales is None
                                 else friction_scales)]
    names = list(DEFAULT_CONFIGS if configs is None else configs)
    if not freqs or not scales or not names:
        raise ValueError("empty grid")
    for f in freqs:
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"valve frequency must be > 0 Hz, got {f}")
    for s in scales:
        if not (np.isfinite(s) and s >= 0):
            raise ValueError(f"friction scale must be >= 0, got {s}")
    labels = [n.replace("_", "-").lower() for n in names]
    for n in labels:
        if n not in pneu.MAP_CONFIGS:
            raise ValueError(
                f"unknown map configuration `{n}` (one of: {', '.join(pneu.MAP_CONFIGS)})")
    pneu.Scenario(scenario)  # fail early on a bad name

    keys: List[Tuple[str, int, int]] = []
    futures = []
    for c in labels:
        for i, s in enumerate(scales):
            for j, f in enumerate(freqs):
                keys.append((c, i, j))
                futures.append(client.submit(
                    run_cell, c, f, s, scenario, seed, ts, settle,
                    pure=False, key=f"pneu-map-{c}-{s!r}-{f!r}-{seed}-{id(keys)}",
                ))
    results = client.gather(futures)

    shape = (len(scales), len(freqs))
    maps: Dict[str, Dict[str, np.ndarray]] = {
        c: {**{m: np.full(shape, np.nan) for m in _METRICS},
            "completed": np.zeros(shape, dtype=bool)}
        for c in labels
    }
    for (c, i, j), r in zip(keys, results):
        if r is None:
            continue
        for m in _METRICS:
            maps[c][m][i, j] = r[m]
        maps[c]["completed"][i, j] = True
    return {
        "scenario": scenario,
        "seed": seed,
        "ts": ts,
        "settle": settle,
        "frequencies": np.array(freqs),
        "friction_scales": np.array(scales),
        "configs": labels,
        "maps": maps,
    }


def _need_dask(what: str) -> None:
    try:
        import dask.distributed  # noqa: F401  (lazy: dask is optional)
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"pneu.cluster.{what} needs dask[distributed]: pip install 'pneu[cluster]'"
        ) from e


def evaluator(client: Any) -> Callable[[List[Dict[str, Any]]], List[Dict[str, Any]]]:
    """The ``evaluate`` callable of :func:`pneu.tune` / :func:`pneu.commission`
    that runs every closed-loop run of an evaluation as one task on
    ``client`` (a ``dask.distributed.Client``) and gathers the results in
    order."""
    from . import _pneu

    def evaluate(runs: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
        futures = client.map(_pneu._tune_run, runs, pure=False)
        results: List[Dict[str, Any]] = client.gather(futures)
        return results

    return evaluate


def tune(client: Any, *args: Any, **kwargs: Any) -> Dict[str, Any]:
    """:func:`pneu.tune` (same arguments, same result) with every closed-loop
    run on ``client``, a ``dask.distributed.Client`` whose workers have
    ``pneu`` installed."""
    _need_dask("tune")
    import pneu

    return pneu.tune(*args, evaluate=evaluator(client), **kwargs)


def commission(client: Any, *args: Any, **kwargs: Any) -> "pneu.CommissionResult":
    """:func:`pneu.commission` (same arguments, same result) with the
    tuning's closed-loop runs on ``client`` (the identification runs here:
    it drives the rig)."""
    _need_dask("commission")
    import pneu

    return pneu.commission(*args, evaluate=evaluator(client), **kwargs)


__all__ = ["cell_rig", "commission", "evaluator", "map_sweep", "run_cell", "tune"]
