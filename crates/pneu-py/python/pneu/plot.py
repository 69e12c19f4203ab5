"""The paper's figures from a :class:`pneu.RunResult` (needs matplotlib).

Every function returns a :class:`matplotlib.figure.Figure` built without
pyplot (no global state, no GUI backend needed; ``fig.savefig("x.png")``
renders with Agg). In Jupyter the figure displays itself.

========  ==============================================  =====================
paper     content                                         function
========  ==============================================  =====================
Fig. 4    errors, 0.25 Hz sine                            :func:`tracking_errors`
Fig. 5    parameter estimates, 0.25 Hz sine               :func:`parameter_estimates`
Fig. 6    errors, 0.5 Hz sine                             :func:`tracking_errors`
Fig. 7    parameter estimates, 0.5 Hz sine                :func:`parameter_estimates`
Fig. 8    steady-state response, smooth steps             :func:`step_response`
Fig. 9    errors, multisine (period 8 s)                  :func:`tracking_errors`
Fig. 10   parameter estimates, multisine                  :func:`parameter_estimates`
Fig. 11   synchronization error with a load disturbance   :func:`synchronization_error`
========  ==============================================  =====================

:func:`valve_commands` and :func:`chamber_pressures` draw the valve
commands and the chamber pressures, :func:`signals` any signals (behind
``RunResult.plot``). Every drawing function takes ``ax=`` (a matplotlib
Axes, or one per panel) to draw into an existing figure, and returns the
figure it drew into.

:func:`paper_figure` draws figure N (running its scenario if needed),
:func:`reproduce` writes all of them as PNG files.

:func:`robustness_map_figure` draws one colour map of a
:func:`pneu.robustness_map` result (valve Hz x friction scale),
:func:`robustness_maps` writes L2[sigma] and the valve at-limit fraction of
every configuration as PNG files.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ._pneu import RunResult

#: ``ax=``: None (a new figure), one matplotlib Axes or a sequence of them.
AxesLike = Union[None, "Axes", Sequence["Axes"]]

#: Paper figure number -> (scenario, kind of plot).
FIGURES: Dict[int, Tuple[str, str]] = {
    4: ("sine-0.25", "errors"),
    5: ("sine-0.25", "estimates"),
    6: ("sine-0.5", "errors"),
    7: ("sine-0.5", "estimates"),
    8: ("smooth-step", "step"),
    9: ("multisine", "errors"),
    10: ("multisine", "estimates"),
    11: ("disturbance", "sigma"),
}

_TITLES = {
    4: "Tracking errors and synchronization error, 0.25 Hz sine",
    5: "Parameter estimation, 0.25 Hz sine",
    6: "Tracking errors and synchronization error, 0.5 Hz sine",
    7: "Parameter estimation, 0.5 Hz sine",
    8: "Steady-state tracking response, smooth step trajectory",
    9: "Tracking errors and synchronization error, periodic trajectory (period 8 s)",
    10: "Parameter estimation, periodic trajectory (period 8 s)",
    11: "Synchronization error, 0.5 Hz sine with a load disturbance on cylinder 1",
}


def _figure(nrows: int, height: float = 2.0, width: float = 8.0) -> Tuple[Any, List[Any]]:
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "pneu.plot needs matplotlib: pip install 'pneu[plot]' (or pip install matplotlib)"
        ) from e
    fig = Figure(figsize=(width, 0.8 + height * nrows), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _panels(ax: AxesLike, nrows: int, height: float = 2.0) -> Tuple[Any, List[Any], bool]:
    """(figure, one Axes per panel, whether the figure is new): a new figure
    of ``nrows`` panels for ``ax=None``; for one Axes every panel draws into
    it; for a sequence of Axes, one per panel."""
    if ax is None:
        fig, axes = _figure(nrows, height=height)
        return fig, axes, True
    if hasattr(ax, "plot"):
        return ax.figure, [ax] * nrows, False
    axes = list(ax)  # type: ignore[arg-type]
    if len(axes) != nrows:
        raise ValueError(f"ax: expected one Axes or {nrows} of them, got {len(axes)}")
    return axes[0].figure, axes, False


def _finish(fig: Any, axes: List[Any], own: bool, title: Optional[str], default: str) -> None:
    if own:
        fig.suptitle(title or default, fontsize=10)
    elif title:
        axes[0].set_title(title, fontsize=10)
    if not own and len(set(map(id, axes))) < len(axes):
        # Several panels in one Axes: a legend tells the curves apart.
        axes[0].legend(fontsize=8, loc="upper right")


def _note(ax: Any, text: str) -> None:
    ax.text(0.99, 0.95, text, transform=ax.transAxes, ha="right", va="top", fontsize=8,
            bbox=dict(facecolor="white", alpha=0.85, lw=0, pad=1.5))


def _label(result: "RunResult") -> str:
    return f"{result.scenario}, {result.controller}, rig {result.rig}, seed {result.seed}"


def _shade_load(ax: Any, result: "RunResult") -> None:
    load = result.load_step
    if load and not getattr(ax, "_pneu_load_shaded", False):
        ax.axvspan(load["start"], load["end"], color="tab:orange", alpha=0.12, lw=0,
                   label="load step")
        ax._pneu_load_shaded = True


def _settle(ax: Any, result: "RunResult") -> None:
    """The settling line, labelled: the metrics use t >= settle."""
    if result.settle > 0 and not getattr(ax, "_pneu_settle_drawn", False):
        ax.axvline(result.settle, color="0.6", lw=0.8, ls=":",
                   label=f"settle: metrics from t = {result.settle:g} s")
        ax.text(result.settle, 0.02, f" metrics from {result.settle:g} s",
                transform=ax.get_xaxis_transform(), ha="left", va="bottom",
                fontsize=7, color="0.45")
        ax._pneu_settle_drawn = True


#: The start-up transient the y-limits of the error plots leave out, s.
TRANSIENT_S = 0.1


def _ylim_after(ax: Any, t: np.ndarray, *ys: np.ndarray, t0: float = TRANSIENT_S) -> None:
    """Y-limits from the data after ``t0`` (the start-up transient would
    flatten everything else); the curves themselves are drawn whole."""
    keep = t >= t0
    vals = np.concatenate([np.asarray(y)[keep].ravel() for y in ys]) if ys else np.empty(0)
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return
    lo, hi = float(vals.min()), float(vals.max())
    prev = getattr(ax, "_pneu_ylim", None)
    if prev is not None:  # several calls into one Axes: the union
        lo, hi = min(lo, prev[0]), max(hi, prev[1])
    ax._pneu_ylim = (lo, hi)
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1e-9) * 0.1
    ax.set_ylim(lo - pad, hi + pad)


#: Axis label of the synchronization error sigma_1 (the text's "sigma").
SIGMA_LABEL = r"$\sigma_1$ (mm)"


def tracking_errors(result: "RunResult", title: Optional[str] = None, *,
                    ax: AxesLike = None) -> "Figure":
    """Tracking errors e1, e2 and the synchronization error sigma_1 (mm)
    against time (paper Figs. 4, 6, 9). The dotted line marks the settling
    window of the metrics; the y-limits leave out the first 0.1 s.
    ``ax``: one matplotlib Axes (every curve in it) or three; returns the
    figure drawn into."""
    fig, (a1, a2, a3), own = _panels(ax, 3)
    t = result.t
    e = result.e * 1e3
    s = result.sigma * 1e3
    m = result.metrics()
    for a, y, name, i in ((a1, e[:, 0], "$e_1$", 0), (a2, e[:, 1], "$e_2$", 1)):
        a.plot(t, y, lw=0.8, color="tab:blue" if own else None, label=name)
        a.set_ylabel(f"{name} (mm)" if own else "error (mm)")
        if m and own:
            _note(a, f"L2 {m['l2_e'][i]:.3f} mm, max {m['max_e'][i]:.3f} mm")
        _ylim_after(a, t, y)
    a3.plot(t, s, lw=0.8, color="tab:red", label=r"$\sigma_1$")
    a3.set_ylabel(SIGMA_LABEL if own else "error (mm)")
    _ylim_after(a3, t, s)
    if m and own:
        _note(a3, f"L2 {m['l2_sigma']:.3f} mm, max {m['max_sigma']:.3f} mm")
    for a in (a1, a2, a3):
        a.grid(True, lw=0.3)
        _settle(a, result)
        _shade_load(a, result)
    a3.set_xlabel("t (s)")
    _finish(fig, [a1, a2, a3], own, title,
            f"Tracking and synchronization errors ({_label(result)})")
    return fig


def synchronization_error(result: "RunResult", title: Optional[str] = None, *,
                          ax: AxesLike = None) -> "Figure":
    """The synchronization error sigma_1 (mm) and the load force (N) against
    time, the load phase shaded (paper Fig. 11). ``ax``: two Axes (or one:
    sigma only)."""
    single = ax is not None and hasattr(ax, "plot")
    fig, axes, own = _panels(ax, 1 if single else 2, height=2.2)
    a1 = axes[0]
    t = result.t
    s = result.sigma * 1e3
    a1.plot(t, s, lw=0.8, color="tab:red", label=r"$\sigma_1$")
    a1.set_ylabel(SIGMA_LABEL)
    _ylim_after(a1, t, s)
    m = result.metrics()
    lp = m.get("load_phase") if m else None
    if lp:
        _note(a1, f"load phase: L2 {lp['l2_sigma_mm']:.3f} mm, max {lp['max_sigma_mm']:.3f} mm")
    if not single:
        a2 = axes[1]
        load = result.load
        a2.plot(t, load[:, 0], lw=1.0, label="cylinder 1")
        a2.plot(t, load[:, 1], lw=1.0, ls="--", label="cylinder 2")
        a2.set_ylabel("$F_L$ (N)")
        a2.legend(fontsize=8, loc="upper right")
        a2.set_xlabel("t (s)")
    else:
        a1.set_xlabel("t (s)")
    for a in axes:
        a.grid(True, lw=0.3)
        _shade_load(a, result)
        _settle(a, result)
    if own:
        fig.suptitle(title or f"Synchronization error under a load step ({_label(result)})",
                     fontsize=10)
    elif title:
        a1.set_title(title, fontsize=10)
    return fig


def parameter_estimates(result: "RunResult", title: Optional[str] = None, *,
                        ax: AxesLike = None) -> "Figure":
    """The online estimates theta1 = [b, A_f, -F_L + f_n] and theta2 = d_n
    of both cylinders against time (paper Figs. 5, 7, 10). DIARC only.
    ``ax``: four Axes (or one: every estimate in it)."""
    th1 = result.theta1
    th2 = result.theta2
    if th1.size == 0 or np.all(np.isnan(th1)):
        raise ValueError(
            f"{result.controller!r} has no parameter estimates (only DIARC controllers do)"
        )
    fig, axes, own = _panels(ax, 4, height=1.7)
    t = result.t
    names = [r"$\hat b$ (N s/m)", r"$\hat A_f$ (N)", r"$-\hat F_L + \hat f_n$ (N)"]
    short = [r"$\hat b$", r"$\hat A_f$", r"$-\hat F_L + \hat f_n$"]
    for j in range(3):
        axes[j].plot(t, th1[:, 0, j], lw=1.0, label="cylinder 1" if own else f"{short[j]} 1")
        axes[j].plot(t, th1[:, 1, j], lw=1.0, ls="--",
                     label="cylinder 2" if own else f"{short[j]} 2")
        if own:
            axes[j].set_ylabel(names[j])
    axes[3].plot(t, th2[:, 0], lw=1.0, label="cylinder 1" if own else r"$\hat d_n$ 1")
    axes[3].plot(t, th2[:, 1], lw=1.0, ls="--", label="cylinder 2" if own else r"$\hat d_n$ 2")
    axes[3].set_ylabel(r"$\hat d_n$ (Pa/s)" if own else "estimate")
    if own:
        axes[0].legend(fontsize=8, loc="best")
    for a in axes:
        a.grid(True, lw=0.3)
        _shade_load(a, result)
    axes[-1].set_xlabel("t (s)")
    _finish(fig, axes, own, title, f"Parameter estimates ({_label(result)})")
    return fig


def step_response(result: "RunResult", title: Optional[str] = None, *,
                  ax: AxesLike = None) -> "Figure":
    """Reference and both positions (m), and the synchronization error
    (mm), for a point-to-point run (paper Fig. 8). The end-of-dwell metric
    is annotated if the run has one. ``ax``: two Axes."""
    fig, axes, own = _panels(ax, 2, height=2.6)
    a1, a2 = axes
    if a1 is a2:
        raise ValueError("step_response: ax needs two Axes (positions in m, sigma in mm)")
    t = result.t
    x = result.x
    a1.plot(t, result.x_d, lw=1.6, color="0.7", label="$x_d$")
    a1.plot(t, x[:, 0], lw=0.9, label="$x_1$")
    a1.plot(t, x[:, 1], lw=0.9, ls="--", label="$x_2$")
    a1.set_ylabel("position (m)")
    a1.legend(fontsize=8, ncol=3, loc="lower right", bbox_to_anchor=(1.0, 1.0), frameon=False)
    s = result.sigma * 1e3
    a2.plot(t, s, lw=0.8, color="tab:red")
    a2.set_ylabel(SIGMA_LABEL)
    _ylim_after(a2, t, s)
    m = result.metrics()
    eod = m.get("end_of_dwell") if m else None
    text = []
    if m:
        text.append(f"max {m['max_sigma']:.3f} mm")
    if eod:
        text.append(f"end of dwell max {eod['max_mm']:.3f} mm")
    if text:
        _note(a2, ", ".join(text))
    for a in (a1, a2):
        a.grid(True, lw=0.3)
        _settle(a, result)
    a2.set_xlabel("t (s)")
    _finish(fig, axes, own, title, f"Step response ({_label(result)})")
    return fig


def valve_commands(result: "RunResult", title: Optional[str] = None, *,
                   ax: AxesLike = None) -> "Figure":
    """The valve commands u_i (V) of every axis against time, the valve's
    centre dotted. ``ax``: one Axes."""
    fig, (a,), own = _panels(ax, 1, height=2.6)
    t = result.t
    u = result.u
    for i in range(u.shape[1]):
        a.plot(t, u[:, i], lw=0.8, ls="-" if i == 0 else "--", label=f"$u_{i + 1}$")
    a.set_ylabel("valve command (V)")
    a.set_xlabel("t (s)")
    m = result.metrics()
    if m:
        v = m["valve"]
        _note(a, f"at a limit {100 * v['at_limit_fraction']:.1f} % of periods, "
                 f"mean |du| {v['mean_abs_du']:.3f} V, air {v['air_g_per_s']:.2f} g/s")
    a.grid(True, lw=0.3)
    a.legend(fontsize=8, loc="lower right", ncol=u.shape[1])
    _settle(a, result)
    _shade_load(a, result)
    _finish(fig, [a], own, title, f"Valve commands ({_label(result)})")
    return fig


def chamber_pressures(result: "RunResult", title: Optional[str] = None, *,
                      ax: AxesLike = None, measured: bool = False) -> "Figure":
    """The chamber pressures p_a, p_b (bar absolute) of every axis against
    time, one panel per axis (``measured``: the sensor values instead of
    the true ones). ``ax``: one Axes (every curve) or one per axis."""
    pa = (result.pa_measured if measured else result.pa) / 1e5
    pb = (result.pb_measured if measured else result.pb) / 1e5
    n = pa.shape[1]
    fig, axes, own = _panels(ax, n, height=2.0)
    t = result.t
    for i, a in enumerate(axes):
        a.plot(t, pa[:, i], lw=0.8, label=f"$p_{{a{i + 1}}}$")
        a.plot(t, pb[:, i], lw=0.8, ls="--", label=f"$p_{{b{i + 1}}}$")
        a.set_ylabel("pressure (bar)" if not own else f"cylinder {i + 1} (bar)")
        a.grid(True, lw=0.3)
        if own:
            a.legend(fontsize=8, loc="upper right", ncol=2)
        _settle(a, result)
        _shade_load(a, result)
    axes[-1].set_xlabel("t (s)")
    what = "measured" if measured else "true"
    _finish(fig, axes, own, title, f"Chamber pressures, {what} ({_label(result)})")
    return fig


#: How :func:`signals` draws a signal: (scale, unit shown, y-limits after the
#: start-up transient).
_SCALES: Dict[str, Tuple[float, str, bool]] = {
    "e": (1e3, "mm", True),
    "sigma": (1e3, "mm", True),
    "pa": (1e-5, "bar", False),
    "pb": (1e-5, "bar", False),
    "pa_measured": (1e-5, "bar", False),
    "pb_measured": (1e-5, "bar", False),
    "air": (1e3, "g", False),
}


def signals(result: "RunResult", signals: Optional[Sequence[str]] = None, *,
            ax: AxesLike = None, title: Optional[str] = None) -> "Figure":
    """Any signals of a run against time (``RunResult.plot``): names of
    RunResult attributes (default ``("e", "sigma")``; errors in mm,
    pressures in bar, others in ``result.units``). ``ax``: one Axes (every
    signal in it) or one per signal; default a new figure with one panel
    per signal. Returns the figure."""
    names = list(signals) if signals is not None else ["e", "sigma"]
    if isinstance(signals, str):
        names = [signals]
    if not names:
        raise ValueError("signals: no signal named")
    units = result.units
    for s in names:
        if s not in units or s in ("t", "metrics", "ts", "settle"):
            raise ValueError(f"signals: unknown signal {s!r} (one of: "
                             + ", ".join(k for k in units if k not in
                                         ("t", "metrics", "ts", "settle")
                                         and not k.startswith("theta1_")) + ")")
    fig, axes, own = _panels(ax, len(names), height=1.8)
    t = result.t
    ylabels: Dict[int, Tuple[Any, List[str]]] = {}
    for s, a in zip(names, axes):
        scale, unit, trim = _SCALES.get(s, (1.0, units[s], False))
        y = np.asarray(getattr(result, s), dtype=float) * scale
        if y.ndim == 1:
            a.plot(t, y, lw=0.8, label=s)
        elif y.ndim == 2:
            for i in range(y.shape[1]):
                a.plot(t, y[:, i], lw=0.8, label=f"{s}{i + 1}")
        else:  # theta1: n x axes x 3
            for i in range(y.shape[1]):
                for j, p in enumerate(("b", "Af", "Fn")):
                    a.plot(t, y[:, i, j], lw=0.8, label=f"theta1_{p}{i + 1}")
        if trim:
            _ylim_after(a, t, y)
        ylabels.setdefault(id(a), (a, []))[1].append(f"{s} ({unit})" if unit else s)
        a.grid(True, lw=0.3)
        a.legend(fontsize=8, loc="upper right")
        _settle(a, result)
        _shade_load(a, result)
    for a, labels in ylabels.values():
        a.set_ylabel(", ".join(labels))
    axes[-1].set_xlabel("t (s)")
    if own:
        fig.suptitle(title or _label(result), fontsize=10)
    elif title:
        axes[0].set_title(title, fontsize=10)
    return fig


def compare(results: Sequence["RunResult"], title: Optional[str] = None, *,
            ax: AxesLike = None) -> "Figure":
    """The synchronization error and the first tracking error of several
    runs (e.g. diarc, diarc-uncoupled and pid on one scenario) overlaid.
    ``ax``: two Axes (e_1, sigma_1)."""
    if not results:
        raise ValueError("compare: no results")
    fig, axes, own = _panels(ax, 2, height=2.4)
    a1, a2 = axes
    for r in results:
        e1 = r.e[:, 0] * 1e3
        s = r.sigma * 1e3
        a1.plot(r.t, e1, lw=0.8, label=r.controller)
        a2.plot(r.t, s, lw=0.8, label=r.controller)
        _ylim_after(a1, r.t, e1)
        _ylim_after(a2, r.t, s)
    a1.set_ylabel("$e_1$ (mm)")
    a2.set_ylabel(SIGMA_LABEL)
    a1.legend(fontsize=8, loc="upper right")
    for a in (a1, a2):
        a.grid(True, lw=0.3)
        _settle(a, results[0])
        _shade_load(a, results[0])
    a2.set_xlabel("t (s)")
    if own:
        fig.suptitle(title or f"Controllers compared ({results[0].scenario}, "
                     f"rig {results[0].rig})", fontsize=10)
    elif title:
        a1.set_title(title, fontsize=10)
    return fig


_DRAW = {
    "errors": tracking_errors,
    "estimates": parameter_estimates,
    "step": step_response,
    "sigma": synchronization_error,
}


def paper_figure(number: int, result: Optional["RunResult"] = None, **simulate_kw) -> "Figure":
    """Paper figure ``number`` (4-11) from ``result``, or from a fresh
    ``pneu.simulate(<its scenario>, **simulate_kw)`` (default: DIARC with
    the paper's gains, paper-like rig, seed 1)."""
    if number not in FIGURES:
        raise ValueError(f"no such figure: {number} (the paper's result figures are 4-11)")
    scenario, kind = FIGURES[number]
    if result is None:
        from . import simulate

        result = simulate(scenario, **simulate_kw)
    elif result.scenario != scenario:
        raise ValueError(
            f"Fig. {number} shows scenario {scenario!r}, the result is {result.scenario!r}"
        )
    return _DRAW[kind](result, title=f"Fig. {number}: {_TITLES[number]}\n({_label(result)})")


def reproduce(
    outdir: "os.PathLike[str] | str",
    *,
    controller: str = "diarc",
    rig: str = "paper-like",
    seed: int = 1,
    ts: float = 1e-3,
    dpi: int = 110,
    compare_controllers: Iterable[str] = (),
    results: Optional[Sequence["RunResult"]] = None,
) -> Dict[str, str]:
    """Run every scenario and write the paper's Figs. 4-11 as PNG files into
    ``outdir`` (``fig04_sine-0.25_errors.png``, ...). With
    ``compare_controllers`` (e.g. ``("diarc", "diarc-uncoupled", "pid")``)
    also one comparison figure per scenario (``compare_<scenario>.png``).
    ``results``: runs already made (e.g. by ``run_suite``) to draw instead
    of running again (every needed scenario / controller pair must be
    there). Returns {file name: path}."""
    from . import run_suite

    os.makedirs(outdir, exist_ok=True)
    scen: List[str] = []
    for s, _ in FIGURES.values():
        if s not in scen:
            scen.append(s)
    kinds = [controller] + [c for c in compare_controllers if c != controller]
    if results is None:
        results = run_suite(scen, kinds, rig, ts=ts, seed=seed)
    by = {(r.scenario, r.controller): r for r in results}
    missing = [(s, k) for s in scen for k in kinds if (s, k) not in by]
    if missing:
        raise ValueError(f"reproduce: results lack {missing}")
    written: Dict[str, str] = {}
    for number, (s, kind) in FIGURES.items():
        r = by[(s, controller)]
        if not r.completed:
            raise RuntimeError(f"{s} / {controller} diverged: {r.outcome}")
        fig = paper_figure(number, r)
        name = f"fig{number:02d}_{s}_{kind}.png"
        path = os.path.join(os.fspath(outdir), name)
        fig.savefig(path, dpi=dpi)
        written[name] = path
    if len(kinds) > 1:
        for s in scen:
            fig = compare([by[(s, k)] for k in kinds])
            name = f"compare_{s}.png"
            path = os.path.join(os.fspath(outdir), name)
            fig.savefig(path, dpi=dpi)
            written[name] = path
    return written


#: The colour maps :func:`robustness_maps` writes: result key -> (file
#: prefix, colour-bar label, scale to apply, colour map).
MAP_METRICS: Dict[str, Tuple[str, str, float, str]] = {
    "l2_sigma": ("l2_sigma", "L2[sigma], mm", 1.0, "viridis"),
    "at_limit": ("at_limit", "valve command at a limit, % of periods", 100.0, "magma"),
}


def robustness_map_figure(
    result: Dict, config: str, metric: str = "l2_sigma", *, norm=None,
    title: Optional[str] = None,
) -> "Figure":
    """A colour map of one metric of one configuration of
    :func:`pneu.robustness_map` (or :func:`pneu.cluster.map_sweep`): valve
    natural frequency (Hz, columns) x friction scale (rows), every cell
    annotated with its value ("DIV" where the run diverged)."""
    from matplotlib.figure import Figure

    prefix, label, scale, cmap_name = MAP_METRICS[metric]
    grid = np.asarray(result["maps"][config][metric], dtype=float) * scale
    freqs = np.asarray(result["frequencies"], dtype=float)
    scales = np.asarray(result["friction_scales"], dtype=float)
    fig = Figure(figsize=(1.1 * len(freqs) + 3.0, 0.8 * len(scales) + 2.0),
                 layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    masked = np.ma.masked_invalid(grid)
    import matplotlib

    cmap = matplotlib.colormaps[cmap_name].with_extremes(bad="lightgrey")
    im = ax.imshow(masked, origin="lower", aspect="auto", cmap=cmap, norm=norm,
                   interpolation="nearest")
    ax.set_xticks(range(len(freqs)), [f"{f:g}" for f in freqs])
    ax.set_yticks(range(len(scales)), [f"x{s:g}" for s in scales])
    ax.set_xlabel("valve natural frequency, Hz")
    ax.set_ylabel("friction scale (F_c, F_s)")
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            v = grid[i, j]
            if not np.isfinite(v):
                ax.text(j, i, "DIV", ha="center", va="center", fontsize=8, color="black")
                continue
            frac = im.norm(v)
            colour = "white" if (np.ma.is_masked(frac) or frac < 0.6) else "black"
            ax.text(j, i, f"{v:.2f}" if abs(v) < 100 else f"{v:.0f}", ha="center",
                    va="center", fontsize=8, color=colour)
    cb = fig.colorbar(im, ax=ax)
    cb.set_label(label)
    ax.set_title(title or f"{config}: {label}\n{result.get('scenario', '')}, seed "
                 f"{result.get('seed', '')}", fontsize=9)
    return fig


def _shared_norm(result: Dict, metric: str):
    """One colour scale for every configuration (logarithmic when the values
    span more than a factor of 20)."""
    from matplotlib.colors import LogNorm, Normalize

    scale = MAP_METRICS[metric][2]
    vals = np.concatenate([
        np.asarray(result["maps"][c][metric], dtype=float).ravel() * scale
        for c in result["configs"]
    ])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    if metric == "at_limit":
        return Normalize(vmin=0.0, vmax=100.0)
    if lo > 0 and hi / lo > 20:
        return LogNorm(vmin=lo, vmax=hi)
    return Normalize(vmin=min(lo, 0.0), vmax=hi if hi > lo else lo + 1.0)


def robustness_maps(
    result: Dict, directory: "os.PathLike[str] | str", *, dpi: int = 110,
    shared_scale: bool = True,
) -> Dict[str, str]:
    """Write the colour maps of a :func:`pneu.robustness_map` (or
    :func:`pneu.cluster.map_sweep`) result as PNG files into ``directory``:
    ``l2_sigma_<config>.png`` (L2[sigma], mm) and ``at_limit_<config>.png``
    (valve at-limit fraction, %) per configuration (``-`` in names becomes
    ``_``: ``l2_sigma_tuned_harsh.png``). With ``shared_scale`` every
    configuration of a metric uses one colour scale (logarithmic for
    L2[sigma] when it spans more than a factor of 20), so the maps compare.
    Returns {file name: path}."""
    os.makedirs(directory, exist_ok=True)
    written: Dict[str, str] = {}
    for metric, (prefix, _, _, _) in MAP_METRICS.items():
        norm = _shared_norm(result, metric) if shared_scale else None
        for config in result["configs"]:
            fig = robustness_map_figure(result, config, metric, norm=norm)
            name = f"{prefix}_{config.replace('-', '_')}.png"
            path = os.path.join(os.fspath(directory), name)
            fig.savefig(path, dpi=dpi)
            written[name] = path
    return written


__all__ = [
    "FIGURES",
    "MAP_METRICS",
    "compare",
    "paper_figure",
    "parameter_estimates",
    "reproduce",
    "robustness_map_figure",
    "robustness_maps",
    "signals",
    "step_response",
    "synchronization_error",
    "tracking_errors",
    "valve_commands",
    "chamber_pressures",
]
