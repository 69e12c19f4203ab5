"""Conversions of a :class:`pneu.RunResult` to pandas, xarray and
python-control (behind ``RunResult.to_pandas``, ``to_xarray`` and
``to_control``), and of a :class:`pneu.CommissionResult`'s predicted
metrics to pandas (``CommissionResult.to_pandas``). Each library is imported only when its method is called.
"""

from __future__ import annotations

import inspect
import json
from typing import TYPE_CHECKING, Any, Dict, List, Tuple

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ._pneu import CommissionResult, RunResult

#: theta1's parameters: column suffix, long name, unit.
THETA1: Tuple[Tuple[str, str, str], ...] = (
    ("b", "b (viscous friction)", "N s/m"),
    ("Af", "A_f (Coulomb friction)", "N"),
    ("Fn", "-F_L + f_n (load and lumped force)", "N"),
)

#: One value per period.
SCALAR = ("x_d", "xdot_d", "sigma", "air", "fault", "guard_mode")
#: One value per period and axis.
PER_AXIS = (
    "x", "xdot", "pa", "pb", "x_measured", "xdot_measured", "pa_measured",
    "pb_measured", "u", "e", "theta2", "dc1", "dc2", "load",
)


def _need(module: str, method: str, pip: str, owner: str = "RunResult") -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"{owner}.{method}() needs {pip}: pip install {pip}"
        ) from e


def _name(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def columns(result: "RunResult") -> Tuple[Dict[str, np.ndarray], Dict[str, str]]:
    """Every signal as flat columns {"x1 [m]": array, ...} (t excluded) and
    {column: unit}."""
    units = result.units
    out: Dict[str, np.ndarray] = {}
    col_units: Dict[str, str] = {}
    for s in ("x_d", "xdot_d"):
        c = _name(s, units[s])
        out[c] = getattr(result, s)
        col_units[c] = units[s]
    for s in PER_AXIS:
        v = getattr(result, s)
        for i in range(v.shape[1]):
            c = _name(f"{s}{i + 1}", units[s])
            out[c] = v[:, i]
            col_units[c] = units[s]
    th = result.theta1
    for j, (p, _, unit) in enumerate(THETA1):
        for i in range(th.shape[1]):
            c = _name(f"theta1_{p}{i + 1}", unit)
            out[c] = th[:, i, j]
            col_units[c] = unit
    for s in ("sigma", "air", "fault", "guard_mode"):
        c = _name(s, units[s])
        out[c] = getattr(result, s)
        col_units[c] = units[s]
    return out, col_units


def _meta(result: "RunResult") -> Dict[str, Any]:
    return {
        "scenario": result.scenario,
        "controller": result.controller,
        "rig": result.rig,
        "seed": result.seed,
        "ts": result.ts,
        "settle": result.settle,
        "axes": result.axes,
    }


def to_pandas(result: "RunResult") -> Any:
    pd = _need("pandas", "to_pandas", "pandas")
    data, col_units = columns(result)
    index = pd.Index(result.t, name="t [s]")
    df = pd.DataFrame(data, index=index)
    df.attrs["units"] = {"t [s]": "s", **col_units}
    df.attrs.update(_meta(result))
    df.attrs["metrics"] = result.metrics()
    return df


def commission_to_pandas(result: "CommissionResult") -> Any:
    """``CommissionResult.predicted`` as a DataFrame indexed by rig."""
    pd = _need("pandas", "to_pandas", "pandas", "CommissionResult")
    df = pd.DataFrame(result.predicted).set_index("rig")
    df.attrs["family"] = result.family["description"]
    df.attrs["objective"] = result.objective
    return df


def to_parquet(result: "RunResult", path: Any) -> None:
    _need("pyarrow", "to_parquet", "pyarrow")
    df = to_pandas(result)
    # Parquet keeps string metadata: the units (and what ran) as JSON.
    df.attrs = {"units": json.dumps(df.attrs["units"]), "metrics": json.dumps(df.attrs["metrics"])}
    df.to_parquet(path)


def to_xarray(result: "RunResult") -> Any:
    xr = _need("xarray", "to_xarray", "xarray")
    units = result.units
    n_axes = result.axes
    coords = {
        "time": ("time", result.t, {"units": "s", "long_name": "time"}),
        "axis": ("axis", np.arange(1, n_axes + 1), {"long_name": "cylinder"}),
        "parameter": ("parameter", [p for p, _, _ in THETA1],
                      {"long_name": "theta1 parameter"}),
    }
    data: Dict[str, Any] = {}
    for s in SCALAR:
        data[s] = (("time",), getattr(result, s), {"units": units[s]})
    for s in PER_AXIS:
        data[s] = (("time", "axis"), getattr(result, s), {"units": units[s]})
    data["theta1"] = (
        ("time", "axis", "parameter"), result.theta1,
        {"units": ", ".join(u for _, _, u in THETA1),
         "long_name": "theta1 = [" + ", ".join(n for _, n, _ in THETA1) + "]"},
    )
    attrs: Dict[str, Any] = dict(_meta(result))
    attrs["metrics_json"] = json.dumps(result.metrics())
    attrs["metrics_units"] = units["metrics"]
    return xr.Dataset(data, coords=coords, attrs=attrs)


def to_control(result: "RunResult") -> Any:
    ct = _need("control", "to_control", "control")
    n_axes = result.axes
    outputs: List[str] = [f"x{i + 1}" for i in range(n_axes)]
    inputs: List[str] = [f"u{i + 1}" for i in range(n_axes)]
    kwargs: Dict[str, Any] = dict(
        inputs=np.ascontiguousarray(result.u.T),
        output_labels=outputs,
        input_labels=inputs,
        title=f"{result.scenario}, {result.controller}, rig {result.rig}, seed {result.seed}",
        sysname=result.controller,
        success=result.completed,
        message=None if result.completed else str(result.outcome.get("reason")),
    )
    # Older python-control (0.9.x, the newest for CPython 3.9) knows only
    # some of these: pass what this version's TimeResponseData accepts.
    accepted = inspect.signature(ct.TimeResponseData.__init__).parameters
    kwargs = {k: v for k, v in kwargs.items() if k in accepted}
    return ct.TimeResponseData(result.t, np.ascontiguousarray(result.x.T), **kwargs)
