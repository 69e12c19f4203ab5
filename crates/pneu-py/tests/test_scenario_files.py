"""Scenarios, controllers and rigs as data, from Python: the same files as
the CLI's, the same numbers."""

from __future__ import annotations

import json
import math
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pneu

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "scenarios" / "examples" / "delay-nan-friction-supply.json"


def cli(*args: str) -> dict:
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "--", *args, "--format", "json"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout)


def test_shipped_scenario_files_are_the_presets_and_round_trip(tmp_path):
    for name in pneu.scenarios():
        sc = pneu.Scenario.from_file(ROOT / "scenarios" / f"{name}.json")
        assert sc == pneu.Scenario(name)
        for ext in ("json", "toml"):
            p = tmp_path / f"{name}.{ext}"
            sc.save(p)
            assert pneu.Scenario.from_file(p) == sc
        assert pickle.loads(pickle.dumps(sc)) == sc
        assert pneu.Scenario.from_dict(sc.to_dict()) == sc


def test_the_example_scenario_from_the_cli_and_from_python_gives_identical_metrics():
    sc = pneu.Scenario.from_file(EXAMPLE)
    assert sc.delay == {"position": 1, "velocity": 1, "pressure": 1, "supply": 1}
    assert sc.faults[0]["kind"] == "nan" and sc.faults[0]["duration"] == 0.05
    doc = cli("--scenario-file", str(EXAMPLE), "--controller", "diarc,pid,diarc-extended")
    for run in doc["runs"]:
        res = pneu.simulate(sc, controller=run["controller"])
        assert res.completed
        assert res.metrics() == run["metrics"], run["controller"]
        assert res.to_json()["scenario_spec"] == run["scenario_spec"]


def test_a_scenario_built_in_python_equals_the_file():
    sc = pneu.Scenario.build(
        "delay-nan-friction-supply",
        pneu.Trajectory.sine(0.125, 0.25),
        20.0,
        description=pneu.Scenario.from_file(EXAMPLE).description,
        delay={"position": 1, "velocity": 1, "pressure": 1, "supply": 1},
        faults=[{"axis": 0, "channel": "velocity", "kind": "nan", "start": 5.0, "duration": 0.05}],
        truth=[{"at": 0.0, "field": "supply_pressure", "value": 5e5},
               {"at": 10.0, "axis": 1, "field": "coulomb", "value": 95.0}],
    )
    assert sc == pneu.Scenario.from_file(EXAMPLE)
    with pytest.raises(ValueError, match="dealy"):
        pneu.Scenario.build("x", "sine-0.25", 5.0, dealy={})


def hand_loop(controller: str, seed: int = 1):
    """The example scenario written by hand around Controller.step and
    Rig.step: delay line, NaN burst, friction change and supply by hand."""
    ts = 1e-3
    rig = pneu.Rig("paper-like", seed=seed)
    ctrl = pneu.Controller(controller)
    traj = pneu.Trajectory.sine(0.125, 0.25)
    rig.set_truth(supply_pressure=5e5)
    prev = None
    e = []
    for k in range(20_000):
        t = k * ts
        if k == 10_000:
            rig.set_truth(coulomb=[rig.config.coulomb[0], 95.0])
        ref = traj(t)
        m = rig.measure()
        now = {"x": m.x, "xdot": m.xdot, "pa": m.pa, "pb": m.pb, "p_supply": m.p_supply}
        seen = dict(prev if prev is not None else now)
        prev = now
        if 5.0 <= t < 5.05:
            seen["xdot"] = np.array([math.nan, seen["xdot"][1]])
        u = ctrl.step(seen, ref)
        x = rig.truth().x
        e.append((x[0] - ref[0], x[1] - ref[0]))
        rig.step(u)
    return np.array(e)


def test_the_same_case_written_by_hand_around_controller_step_gives_the_same_numbers():
    sc = pneu.Scenario.from_file(EXAMPLE)
    for controller in ("pid", "diarc"):
        res = pneu.simulate(sc, controller=controller)
        e = hand_loop(controller)
        np.testing.assert_array_equal(e, res.e)
        # The metrics as the engine sums them: in period order, over t >= 2 s.
        w = e[2000:]
        m = res.metrics()
        for i in range(2):
            ss = 0.0
            for v in w[:, i]:
                ss += v * v
            assert math.sqrt(ss / len(w)) * 1e3 == m["l2_e"][i]
            assert np.abs(w[:, i]).max() * 1e3 == m["max_e"][i]


def test_three_and_four_axes_from_python():
    for axes in (3, 4):
        for name in pneu.scenarios():
            r = pneu.simulate(name, controller="diarc-tuned", axes=axes)
            assert r.completed, (axes, name)
            assert r.x.shape == (len(r), axes) and r.theta1.shape == (len(r), axes, 3)
            m = r.metrics()
            assert len(m["l2_e"]) == axes and len(m["l2_sigma_pairs"]) == axes
            assert max(m["l2_e"]) < 1.0, (axes, name, m["l2_e"])
    suite = pneu.run_suite(["sine-0.25"], ["pid"], axes=3)
    assert suite[0].axes == 3
    with pytest.raises(ValueError, match="axes"):
        pneu.simulate("sine-0.25", axes=5)


def test_a_controller_file_loads_unchanged(tmp_path):
    p = tmp_path / "harsh.json"
    subprocess.run(["cargo", "run", "--release", "-q", "--", "config", "diarc-tuned-harsh",
                    "-o", str(p)], cwd=ROOT, check=True, capture_output=True)
    cfg = pneu.load_controller_config(p)
    assert isinstance(cfg, pneu.DiarcConfig) and cfg == pneu.DiarcConfig("tuned-harsh")
    a = pneu.simulate("sine-0.25", controller=cfg, rig="harsh")
    b = pneu.simulate("sine-0.25", controller="diarc-tuned-harsh", rig="harsh")
    assert a.metrics() == b.metrics()
    doc = cli("--scenario", "sine-0.25", "--rig", "harsh", "--config", str(p))
    assert doc["runs"][0]["metrics"] == a.metrics()
    # Python writes what the CLI reads.
    q = tmp_path / "mine.toml"
    pneu.save_controller_config(pneu.DiarcConfig(k_q=350.0), q, name="mine")
    doc = cli("--scenario", "sine-0.25", "--config", str(q))
    assert doc["runs"][0]["controller"] == "mine"
    assert doc["runs"][0]["metrics"] == pneu.simulate(
        "sine-0.25", controller=pneu.DiarcConfig(k_q=350.0)).metrics()


def test_settle_longer_than_the_run_is_an_error():
    with pytest.raises(ValueError, match="settle"):
        pneu.simulate("sine-0.25", duration=1.0)
    with pytest.raises(ValueError, match="settle"):
        pneu.simulate("sine-0.25", settle=25.0)


def test_found_while_trying_it():
    # The extended controller's configuration is its ExtendedConfig, not
    # the inner law's DiarcConfig.
    assert isinstance(pneu.Controller("diarc-extended").config, pneu.ExtendedConfig)
    assert pneu.Controller("diarc-tuned-harsh").kind == "diarc-tuned-harsh"
    # The Rust version is on the package, not only on the native module.
    assert pneu.RUST_VERSION == pneu._pneu.RUST_VERSION
    # A negative frequency is a clear error.
    with pytest.raises(ValueError, match="frequency_hz"):
        pneu.Trajectory.sine(0.1, -0.25)


def test_the_guard_from_python():
    sc = pneu.Scenario.from_file(ROOT / "scenarios" / "faults" / "velocity-nan-bursts.json")
    bare = pneu.simulate(sc, controller="diarc-tuned")
    guarded = pneu.simulate(sc, controller="diarc-tuned", guard="on")
    clean = pneu.simulate("sine-0.25", controller="diarc-tuned")
    g = guarded.metrics()["guard"]
    assert g["detections"] == 4 and g["final_mode"] == "normal"
    assert guarded.metrics()["max_sigma"] <= clean.metrics()["max_sigma"] + 0.5
    assert bare.metrics()["max_sigma"] > 3.0
    # The limit-cycle metric names what the bursts do to the unguarded loop
    # (a ~15 Hz oscillation of cylinder 1) and sees none with the guard.
    assert bare.metrics()["limit_cycle_s"] > 1.0 and 10 < bare.metrics()["limit_cycle_hz"] < 25
    assert guarded.metrics()["limit_cycle_s"] == 0.0
    # The mode per period: degraded during each burst (and its blend out).
    mode = guarded.guard_mode
    assert mode[2500] == 1 and mode[2000] == 0
    # The measured velocity is NaN in the burst; the true one is not.
    assert np.isnan(guarded.xdot_measured[2500, 0]) and np.isfinite(guarded.xdot[2500, 0])
    with pytest.raises(ValueError, match="guard"):
        pneu.simulate("sine-0.25", guard="maybe")
    # No velocity sensor at all: still within the paper's L2 figures.
    po = pneu.simulate("sine-0.25", controller="diarc", guard="position-only").metrics()
    assert po["l2_e"][0] < 0.72 and po["l2_e"][1] < 0.68 and po["l2_sigma"] < 0.48


def test_simulate_many_equals_serial_simulate_calls():
    runs = [
        {"reference": "sine-0.25", "controller": "pid", "seed": 3, "duration": 3.0, "settle": 1.0},
        {"reference": "sine-0.5", "controller": "diarc-tuned", "axes": 3, "duration": 3.0, "settle": 1.0},
        {"reference": pneu.Scenario.from_file(EXAMPLE), "controller": pneu.DiarcConfig("tuned"),
         "guard": "on", "duration": 6.0},
        {"reference": pneu.Trajectory.sine(0.05, 1.0), "duration": 3.0, "settle": 1.0, "rig": "harsh"},
    ]
    batch = pneu.simulate_many(runs)
    assert len(batch) == len(runs)
    for b, kw in zip(batch, runs):
        s = pneu.simulate(**kw)
        assert b.metrics() == s.metrics()
        np.testing.assert_array_equal(b.x, s.x)
        np.testing.assert_array_equal(b.u, s.u)
    with pytest.raises(TypeError, match="unknown argument"):
        pneu.simulate_many([{"reference": "sine-0.25", "sead": 1}])
    with pytest.raises(ValueError, match="only in simulate"):
        pneu.simulate_many([{"reference": lambda t: (0.0, 0.0, 0.0, 0.0), "duration": 3.0, "settle": 1.0}])
