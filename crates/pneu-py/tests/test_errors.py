"""Bad input raises a Python exception with a clear message, never a crash."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pneu


def test_unknown_names():
    with pytest.raises(ValueError, match="unknown scenario `sine-9`.*sine-0.25"):
        pneu.simulate("sine-9")
    with pytest.raises(ValueError, match="unknown scenario"):
        pneu.Scenario("nope")
    with pytest.raises(ValueError, match="unknown scenario"):
        pneu.paper_figures("nope")
    with pytest.raises(ValueError, match="unknown controller `lqr`"):
        pneu.simulate("sine-0.25", controller="lqr")
    with pytest.raises(ValueError, match="unknown controller"):
        pneu.Controller("lqr")
    with pytest.raises(ValueError, match="unknown rig preset `soft`"):
        pneu.simulate("sine-0.25", rig="soft")
    with pytest.raises(ValueError, match="unknown rig preset"):
        pneu.Rig("soft")
    with pytest.raises(ValueError, match="unknown scenario"):
        pneu.run_suite(["nope"])
    with pytest.raises(AttributeError, match="no field `k_pp`"):
        _ = pneu.DiarcConfig().k_pp
    with pytest.raises(AttributeError, match="no field `k_pp`"):
        pneu.DiarcConfig().k_pp = 1
    with pytest.raises(TypeError, match="no field `k_pp`"):
        pneu.DiarcConfig(k_pp=1)


def test_bad_durations_and_periods():
    for d in (-1.0, 0.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="duration"):
            pneu.simulate("sine-0.25", duration=d)
    with pytest.raises(ValueError, match="duration"):
        pneu.simulate("sine-0.25", duration=1e9)
    for ts in (0.0, -1e-3, 0.5, math.nan):
        with pytest.raises(ValueError, match="ts"):
            pneu.simulate("sine-0.25", ts=ts)
    with pytest.raises(ValueError, match="settle"):
        pneu.simulate("sine-0.25", settle=-1)
    with pytest.raises(ValueError, match="seed"):
        pneu.simulate("sine-0.25", seed=-1)
    with pytest.raises(TypeError, match="seed"):
        pneu.simulate("sine-0.25", seed="one")
    with pytest.raises(ValueError, match="duration is required"):
        pneu.simulate(pneu.Trajectory.sine(0.1, 0.5))
    with pytest.raises(ValueError, match="duration is required"):
        pneu.simulate(lambda t: (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="ts"):
        pneu.Controller("diarc", ts=-1.0)


def test_wrong_shapes():
    rig = pneu.Rig()
    ctrl = pneu.Controller()
    m = rig.measure()
    with pytest.raises(ValueError, match="commands: expected 2 values"):
        rig.step([5.0, 5.0, 5.0])
    with pytest.raises(ValueError, match="expected a 1-D array"):
        rig.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="reference: expected 4 values"):
        ctrl.step(m, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="reference"):
        ctrl.step(m, np.zeros(5))
    with pytest.raises(ValueError, match=r"measurement.x: expected 2 values"):
        ctrl.step({"x": [0.0], "xdot": [0, 0], "pa": [3e5, 3e5], "pb": [3e5, 3e5]}, 0.0)
    with pytest.raises(TypeError, match="no `pb`"):
        ctrl.step({"x": [0, 0], "xdot": [0, 0], "pa": [3e5, 3e5]}, 0.0)
    with pytest.raises(TypeError, match="measurement"):
        ctrl.step("x", 0.0)
    with pytest.raises(TypeError, match="expected a float"):
        ctrl.step(m, ("a", 0, 0, 0))
    with pytest.raises(ValueError, match="load_force"):
        rig.load_force = [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="Measurement.pa"):
        pneu.Measurement([0, 0], [0, 0], [1, 2, 3], [1, 1])
    with pytest.raises(ValueError, match="k_p: expected 2 values"):
        pneu.DiarcConfig().k_p = [1, 2, 3]
    with pytest.raises(ValueError, match="gamma0: expected 3 values"):
        pneu.DiarcConfig().theta1.gamma0 = [1, 2]
    with pytest.raises(TypeError, match="expected a float"):
        pneu.DiarcConfig().ts = "fast"
    with pytest.raises(ValueError, match="axis must be 0 or 1"):
        rig.set_blocked(2, True)
    # A failed call leaves the controller usable.
    assert ctrl.step(m, 0.0).shape == (2,)


def test_element_names_in_errors():
    # The names are formatted only when a call fails (the fast paths build
    # no strings); they still say which element was wrong.
    rig = pneu.Rig()
    ctrl = pneu.Controller()
    m = rig.measure()
    with pytest.raises(TypeError, match=r"commands\[1\]: expected a float, got str"):
        rig.step((5.0, "a"))
    with pytest.raises(TypeError, match=r"commands\[1\]: expected a float, got str"):
        rig.step([5.0, "a"])
    bad_x = {"x": (0.0, "a"), "xdot": (0, 0), "pa": (3e5, 3e5), "pb": (3e5, 3e5)}
    with pytest.raises(TypeError, match=r"measurement\.x\[1\]: expected a float, got str"):
        ctrl.step(bad_x, 0.0)
    bad_ref = {"x": 0.0, "xdot": "a", "xddot": 0.0, "xdddot": 0.0}
    with pytest.raises(TypeError, match=r"reference\.xdot: expected a float, got str"):
        ctrl.step(m, bad_ref)
    assert ctrl.steps == 0
    assert rig.steps == 0


def test_bad_references_for_simulate():
    with pytest.raises(ValueError, match=r"shape \(n,\) .* or \(n, 4\)"):
        pneu.simulate(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="not finite"):
        pneu.simulate(np.array([0.0, math.nan, 0.0]))
    with pytest.raises(ValueError, match="at least one sample"):
        pneu.simulate(np.array([]))
    with pytest.raises(ValueError, match="xdot: expected 3 samples"):
        pneu.simulate({"x": [0.0, 0.0, 0.0], "xdot": [0.0, 0.0]})
    with pytest.raises(TypeError, match="reference"):
        pneu.simulate(object())
    with pytest.raises(ValueError, match="load"):
        pneu.simulate("sine-0.25", load=(3, 10.0, 1.0, 2.0))
    with pytest.raises(ValueError, match="load"):
        pneu.simulate("sine-0.25", load=(0, 10.0, 2.0, 1.0))
    with pytest.raises(ValueError, match="Trajectory.sine.*finite"):
        pneu.Trajectory.sine(math.nan, 1.0)
    with pytest.raises(ValueError, match="components"):
        pneu.Trajectory.multisine([(0.01, 0.1)] * 9)
    with pytest.raises(ValueError, match="v_max"):
        pneu.Trajectory.smooth_move(0.0, 0.1, -1.0, 1.0)


def test_python_reference_errors_propagate():
    def boom(t):
        if t > 0.05:
            raise RuntimeError("sensor unplugged")
        return (0.0, 0.0, 0.0, 0.0)

    with pytest.raises(RuntimeError, match="sensor unplugged"):
        pneu.simulate(boom, duration=1.0, settle=0.0)
    with pytest.raises(ValueError, match="reference function at t = 0"):
        pneu.simulate(lambda t: (0.0, 0.0), duration=1.0, settle=0.0)
    with pytest.raises(TypeError, match="reference function"):
        pneu.simulate(lambda t: None, duration=1.0, settle=0.0)


def test_invalid_rig_configs():
    with pytest.raises(ValueError, match="max_substep"):
        pneu.Rig(max_substep=1e-12)
    with pytest.raises(ValueError, match="ts"):
        pneu.Rig(ts=-1.0)
    with pytest.raises(ValueError, match="valve_frequency"):
        pneu.RigConfig(valve_frequency=[150, 0])


def test_divergence_is_reported_not_raised():
    # A piston starting at its end stop: the runner stops the run at once
    # and says why; nothing raises, nothing crashes.
    rig = pneu.RigConfig(initial_position=[0.25, 0.0])
    res = pneu.simulate("sine-0.25", rig=rig, duration=2.0, settle=0.5)
    assert not res.completed
    assert res.outcome["status"] == "diverged" and "end stop" in res.outcome["reason"]
    assert res.metrics() == {} and res.to_json()["metrics"] is None
    assert len(res) >= 1


def test_unit_and_range_mistakes_raise_naming_the_field():
    ctrl = pneu.Controller()
    m = {"x": [0.0, 0.0], "xdot": [0.0, 0.0], "pa": [5.0, 5.0], "pb": [5e5, 5e5]}
    with pytest.raises(ValueError, match=r"pa\[0\] = 5.*absolute, in Pa"):
        ctrl.step(m, (0.0, 0.0, 0.0, 0.0))
    assert ctrl.steps == 0
    # NaN stays a reported fault, not an exception.
    m["pa"] = [math.nan, 5e5]
    ctrl.step(m, (0.0, 0.0, 0.0, 0.0))
    assert ctrl.diagnostics["fault"] is not None
    rig = pneu.Rig()
    with pytest.raises(ValueError, match=r"commands\[0\] = NaN: .*finite"):
        rig.step([math.nan, 5.0])
    with pytest.raises(ValueError, match=r"commands\[1\] = 20.*outside the valve's range"):
        rig.step([5.0, 20.0])
    assert rig.steps == 0
    with pytest.raises(ValueError, match="frequency_hz"):
        pneu.Trajectory.sine(0.1, -0.5)
    with pytest.raises(ValueError, match="outside the stroke"):
        pneu.simulate(pneu.Trajectory.sine(0.3, 0.25), duration=3.0, settle=1.0)
