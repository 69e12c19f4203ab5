"""RunResult in the Python ecosystem: units, config, pandas, xarray,
python-control, pickling, plot(ax=...), the measured signals."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import pneu


@pytest.fixture(scope="module")
def res() -> pneu.RunResult:
    return pneu.simulate("sine-0.25", controller="diarc", seed=3, duration=3.0, settle=1.0)


def test_units_name_every_signal(res):
    u = res.units
    assert u["t"] == "s" and u["x"] == "m" and u["xdot"] == "m/s"
    assert u["pa"] == u["pb"] == "Pa" and u["u"] == "V"
    assert u["e"] == u["sigma"] == "m" and u["load"] == "N" and u["air"] == "kg"
    assert u["theta1_b"] == "N s/m" and u["theta1_Af"] == u["theta1_Fn"] == "N"
    assert u["metrics"] == "mm"
    for name in u:
        if name not in ("metrics", "theta1_b", "theta1_Af", "theta1_Fn"):
            assert hasattr(res, name), name


def test_config_is_the_configuration_that_ran(res):
    cfg = res.config
    assert isinstance(cfg, pneu.DiarcConfig)
    assert cfg.to_dict() == pneu.DiarcConfig("paper").to_dict()
    pid = pneu.simulate("sine-0.25", controller=pneu.PidConfig(kp=[40.0, 41.0]), duration=1.0,
                        settle=0.5)
    assert isinstance(pid.config, pneu.PidConfig)
    np.testing.assert_array_equal(pid.config.kp, [40.0, 41.0])
    # An existing controller: its configuration too.
    ctrl = pneu.Controller(pneu.DiarcConfig(k_p=[33.0, 44.0]))
    r = pneu.simulate("sine-0.25", controller=ctrl, duration=1.0, settle=0.5)
    np.testing.assert_array_equal(r.config.k_p, [33.0, 44.0])
    # Three axes: the file value.
    r3 = pneu.simulate("sine-0.25", axes=3, duration=1.0, settle=0.5)
    assert isinstance(r3.config, dict) and r3.config["axes"] == 3
    assert r3.config == r3.to_json()["controller_config"]


def test_to_pandas_columns_units_and_values(res):
    pd = pytest.importorskip("pandas")
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert len(df) == len(res)
    np.testing.assert_array_equal(df.index.to_numpy(), res.t)
    assert df.index.name == "t [s]"
    for i in (0, 1):
        np.testing.assert_array_equal(df[f"x{i + 1} [m]"], res.x[:, i])
        np.testing.assert_array_equal(df[f"x_measured{i + 1} [m]"], res.x_measured[:, i])
        np.testing.assert_array_equal(df[f"u{i + 1} [V]"], res.u[:, i])
        np.testing.assert_array_equal(df[f"pa{i + 1} [Pa]"], res.pa[:, i])
        np.testing.assert_array_equal(df[f"theta1_b{i + 1} [N s/m]"], res.theta1[:, i, 0])
        np.testing.assert_array_equal(df[f"theta1_Fn{i + 1} [N]"], res.theta1[:, i, 2])
    np.testing.assert_array_equal(df["sigma [m]"], res.sigma)
    np.testing.assert_array_equal(df["x_d [m]"], res.x_d)
    np.testing.assert_array_equal(df["fault"], res.fault)
    units = df.attrs["units"]
    assert units["x1 [m]"] == "m" and units["u2 [V]"] == "V" and units["t [s]"] == "s"
    assert set(units) == set(df.columns) | {"t [s]"}
    assert df.attrs["scenario"] == "sine-0.25" and df.attrs["metrics"] == res.metrics()


def test_to_xarray_dims_and_units(res):
    xr = pytest.importorskip("xarray")
    ds = res.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["x"].dims == ("time", "axis") and ds["sigma"].dims == ("time",)
    assert ds["theta1"].dims == ("time", "axis", "parameter")
    assert ds["x"].attrs["units"] == "m" and ds["time"].attrs["units"] == "s"
    np.testing.assert_array_equal(ds["u"].values, res.u)
    np.testing.assert_array_equal(ds["time"].values, res.t)
    assert list(ds["axis"].values) == [1, 2]


def test_missing_pandas_is_a_clear_import_error(res, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_pandas(name, *a, **k):
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("No module named 'pandas'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    import importlib

    monkeypatch.setattr(importlib, "import_module",
                        lambda n, *a: no_pandas(n) if n == "pandas" else real(n))
    with pytest.raises(ImportError, match="to_pandas.*pip install pandas"):
        res.to_pandas()


def test_to_control_time_response(res):
    ct = pytest.importorskip("control")
    tr = res.to_control()
    assert isinstance(tr, ct.TimeResponseData)
    np.testing.assert_array_equal(tr.time, res.t)
    np.testing.assert_array_equal(tr.outputs, res.x.T)
    np.testing.assert_array_equal(tr.inputs, res.u.T)
    assert tr.output_labels == ["x1", "x2"] and tr.input_labels == ["u1", "u2"]
    assert isinstance(res.to_timeresponse(), ct.TimeResponseData)


def test_pickle_round_trip_equal_arrays_and_metrics(res):
    copy = pickle.loads(pickle.dumps(res))
    assert isinstance(copy, pneu.RunResult)
    assert copy.metrics() == res.metrics() and copy.outcome == res.outcome
    assert len(copy) == len(res)
    for name in res.units:
        if name in ("metrics", "theta1_b", "theta1_Af", "theta1_Fn"):
            continue
        a, b = getattr(res, name), getattr(copy, name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape, name
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            assert a == b, name
    for name in ("scenario", "controller", "rig", "seed", "ts", "settle", "axes", "duration",
                 "paper", "load_step"):
        assert getattr(copy, name) == getattr(res, name), name
    assert copy.to_json() == res.to_json()
    assert copy.scenario_spec.to_dict() == res.scenario_spec.to_dict()
    assert repr(copy) == repr(res)
    assert copy.config.to_dict() == res.config.to_dict()


def test_pickle_of_a_diverged_run_and_of_three_axes():
    rig = pneu.RigConfig(initial_position=[0.25, 0.0])
    bad = pneu.simulate("sine-0.25", rig=rig, duration=2.0, settle=0.5)
    assert not bad.completed
    copy = pickle.loads(pickle.dumps(bad))
    assert copy.metrics() == {} and copy.outcome == bad.outcome
    np.testing.assert_array_equal(copy.x, bad.x)
    r3 = pneu.simulate("disturbance", axes=3, duration=3.0, settle=1.0)
    c3 = pickle.loads(pickle.dumps(r3, protocol=pickle.HIGHEST_PROTOCOL))
    assert c3.metrics() == r3.metrics() and c3.x.shape == r3.x.shape == (3000, 3)
    np.testing.assert_array_equal(c3.theta1, r3.theta1)


def test_measured_signals_differ_by_the_configured_noise(res):
    # The paper-like rig: position noise about 2 um rms, quantisation.
    dx = res.x_measured - res.x
    for i in (0, 1):
        assert 1e-6 < np.std(dx[:, i]) < 4e-6, np.std(dx[:, i])
    assert not np.array_equal(res.pa_measured, res.pa)
    ideal = pneu.simulate("sine-0.25", rig="ideal", duration=1.0, settle=0.5)
    assert np.std(ideal.x_measured - ideal.x) < 1e-7


def test_plot_draws_into_the_given_axes(res):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    out = res.plot(ax=ax, signals=["sigma", "e"])
    assert out is fig
    curves = [ln for ln in ax.lines if not ln.get_label().startswith("settle")]
    assert [ln.get_label() for ln in curves] == ["sigma", "e1", "e2"]
    np.testing.assert_allclose(curves[0].get_ydata(), res.sigma * 1e3)
    assert ax.get_ylabel() == "sigma (mm), e (mm)"
    # One Axes per signal.
    fig2 = Figure()
    axs = fig2.subplots(2, 1)
    assert res.plot(ax=axs, signals=["u", "x"]) is fig2
    assert [ln.get_label() for ln in axs[0].lines][:2] == ["u1", "u2"]
    assert [ln.get_label() for ln in axs[1].lines][:2] == ["x1", "x2"]
    # A new figure: one panel per signal.
    new = res.plot(signals=["pa", "pb", "load"])
    assert [a.get_ylabel() for a in new.axes] == ["pa (bar)", "pb (bar)", "load (N)"]
    with pytest.raises(ValueError, match="unknown signal"):
        res.plot(signals=["nope"])


def test_plot_functions_take_ax_and_label_settle_and_sigma(res):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from pneu import plot

    for draw in (plot.tracking_errors, plot.valve_commands, plot.chamber_pressures,
                 plot.synchronization_error):
        fig = Figure()
        ax = fig.add_subplot(1, 1, 1)
        assert draw(res, ax=ax) is fig, draw.__name__
        assert ax.lines, draw.__name__
        labels = [line.get_label() for line in ax.lines]
        assert any(lab.startswith("settle") for lab in labels), (draw.__name__, labels)
    fig = plot.tracking_errors(res)
    ylabels = [a.get_ylabel() for a in fig.axes]
    assert r"$\sigma_1$ (mm)" in ylabels and not any("varsigma" in y for y in ylabels)
    # The y-limits leave out the first 0.1 s.
    sig_ax = fig.axes[2]
    s = res.sigma * 1e3
    late = s[res.t >= 0.1]
    lo, hi = sig_ax.get_ylim()
    assert lo <= late.min() and hi >= late.max()
    assert hi - lo < 1.5 * (late.max() - late.min()) + 1e-9 or abs(s).max() <= hi


def test_reproduce_with_an_unwritable_plots_dir_fails_fast_in_one_line(tmp_path):
    import subprocess
    import sys
    import time

    blocker = tmp_path / "file"
    blocker.write_text("")
    for target in ("/proc/nope", str(blocker / "figs")):
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "pneu", "reproduce", "--plots", target],
                           capture_output=True, text=True, cwd=tmp_path, timeout=60)
        assert p.returncode == 2, p.stderr
        assert "Traceback" not in p.stderr and p.stdout == ""
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and target in lines[0] and "cannot write" in lines[0], lines
        assert time.perf_counter() - t0 < 20  # nothing ran


def test_run_suite_reports_progress():
    seen = []
    res = pneu.run_suite(["sine-0.25"], ["diarc", "pid"], settle=1.0,
                         progress=lambda done, total: seen.append((done, total)))
    assert len(res) == 2 and seen and seen[-1] == (2, 2)
    assert all(t == 2 for _, t in seen)


def test_to_parquet_round_trip(res, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    p = tmp_path / "run.parquet"
    res.to_parquet(p)
    df = pd.read_parquet(p)
    np.testing.assert_array_equal(df["x1 [m]"].to_numpy(), res.x[:, 0])
    assert json.loads(df.attrs["units"])["x1 [m]"] == "m"
