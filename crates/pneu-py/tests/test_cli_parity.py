"""simulate() gives the Rust CLI's numbers: the same closed loop
(`pneu::runner::run`), the same metrics, bit for bit."""

from __future__ import annotations

import pytest
from _same import assert_same

import pneu


def test_sine_025_metrics_equal_cli(cli_sine_diarc):
    (run,) = cli_sine_diarc["runs"]
    res = pneu.simulate("sine-0.25", controller="diarc", seed=1)
    assert res.completed
    assert_same(res.metrics(), run["metrics"])
    # The whole CLI entry (scenario, controller, rig, ts, seed, outcome, paper).
    assert_same(res.to_json(), run, "run")
    # And the headline numbers explicitly.
    m = res.metrics()
    for k in ("l2_e", "max_e"):
        assert m[k] == run["metrics"][k]
    assert m["l2_sigma"] == run["metrics"]["l2_sigma"]
    assert m["max_sigma"] == run["metrics"]["max_sigma"]
    assert m["valve"] == run["metrics"]["valve"]


def test_suite_metrics_equal_cli(cli_suite):
    runs = cli_suite["runs"]
    assert len(runs) == 9
    for run in runs:
        res = pneu.simulate(run["scenario"], controller=run["controller"], seed=7)
        assert_same(res.to_json(), run, f"{run['scenario']}/{run['controller']}")
    # The same through the parallel suite runner.
    results = pneu.run_suite(
        ["sine-0.5", "smooth-step", "disturbance"],
        ["diarc", "diarc-uncoupled", "pid"],
        seed=7,
    )
    by = {(r["scenario"], r["controller"]): r for r in runs}
    for res in results:
        assert_same(res.to_json(), by[(res.scenario, res.controller)], res.scenario)


def test_point_to_point_and_load_metrics_present(cli_suite):
    by = {(r["scenario"], r["controller"]): r for r in cli_suite["runs"]}
    m = pneu.simulate("smooth-step", seed=7).metrics()
    assert m["end_of_dwell"] is not None and m["end_of_dwell"]["per_dwell_mm"]
    assert_same(m, by[("smooth-step", "diarc")]["metrics"])
    m = pneu.simulate("disturbance", seed=7).metrics()
    assert m["load_phase"] is not None
    assert set(m["load_phase"]) == {"l2_sigma_mm", "max_sigma_mm", "recovery_s", "back_in_band_s"}


def test_custom_loop_equals_runner():
    """The package's own loop (used for Trajectories, samples, callables and
    PID configurations) is the runner's loop: same arrays, same metrics."""
    ref = pneu.simulate("sine-0.25", seed=3)
    sc = pneu.Scenario("sine-0.25")
    via_traj = pneu.simulate(sc.reference, duration=sc.duration, seed=3)
    assert_same(via_traj.metrics(), ref.metrics())
    for name in ("x", "u", "e", "sigma", "theta1", "theta2", "dc1", "dc2", "air", "pa", "pb"):
        a, b = getattr(via_traj, name), getattr(ref, name)
        assert a.shape == b.shape and (a == b).all(), name
    pid = pneu.simulate("disturbance", controller="pid", seed=3)
    pid_cfg = pneu.simulate("disturbance", controller=pneu.PidConfig(), seed=3)
    assert pid_cfg.controller == "pid (custom)"
    assert_same(pid_cfg.metrics(), pid.metrics())
    assert (pid_cfg.x == pid.x).all()


@pytest.mark.parametrize("kind", ["diarc", "diarc-uncoupled"])
def test_config_object_equals_kind(kind):
    cfg = pneu.DiarcConfig("paper" if kind == "diarc" else "uncoupled")
    a = pneu.simulate("multisine", controller=kind, seed=2, duration=6.0)
    b = pneu.simulate("multisine", controller=cfg, seed=2, duration=6.0)
    assert_same(a.metrics(), b.metrics())
    assert (a.u == b.u).all()
