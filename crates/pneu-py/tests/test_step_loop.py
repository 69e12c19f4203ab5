"""A closed loop stepped from Python (Rig and Controller, one call each per
period) reproduces simulate() bit for bit with the same seed. The order is
the runner's (src/runner.rs): set the load, evaluate the reference, measure,
controller step, record the truth, rig step."""

from __future__ import annotations

import numpy as np
import pytest

import pneu


def python_loop(scenario: str, controller, seed: int, duration: float, ts: float = 1e-3,
                rig="paper-like"):
    sc = pneu.Scenario(scenario)
    plant = pneu.Rig(rig, seed=seed, ts=ts)
    ctrl = pneu.Controller(controller, ts=ts) if isinstance(controller, str) else pneu.Controller(controller)
    n = int(round(duration / ts))
    x = np.empty((n, 2))
    u = np.empty((n, 2))
    pa = np.empty((n, 2))
    theta1 = np.full((n, 2, 3), np.nan)
    for k in range(n):
        t = k * ts  # the runner's `k as f64 * ts`
        plant.load_force = sc.load_at(t)
        ref = sc.reference(t)
        m = plant.measure()
        u[k] = ctrl.step(m, ref)
        truth = plant.truth()
        x[k] = truth.x
        pa[k] = truth.pa
        d = ctrl.diagnostics
        if ctrl.law == "diarc":
            theta1[k] = d["theta1"]
        plant.step(u[k])
    return x, u, pa, theta1


@pytest.mark.parametrize(
    "scenario,controller,seed,duration",
    [
        ("sine-0.25", "diarc", 1, 20.0),
        ("disturbance", "diarc", 5, 9.0),  # includes the load step at 7.5 s
        ("smooth-step", "pid", 2, 5.0),
        ("sine-0.5", "diarc-uncoupled", 11, 4.0),
    ],
)
def test_step_loop_equals_simulate(scenario, controller, seed, duration):
    res = pneu.simulate(scenario, controller=controller, seed=seed, duration=duration)
    assert res.completed
    x, u, pa, theta1 = python_loop(scenario, controller, seed, duration)
    assert len(res) == len(x)
    np.testing.assert_array_equal(x, res.x)
    np.testing.assert_array_equal(u, res.u)
    np.testing.assert_array_equal(pa, res.pa)
    if controller.startswith("diarc"):
        np.testing.assert_array_equal(theta1, res.theta1)


def test_step_loop_custom_config_and_rig():
    cfg = pneu.DiarcConfig(k_q=300.0, h2=[350.0, 380.0])
    rig = pneu.RigConfig("harsh", mass=[2.7, 2.5], pressure_noise=100.0)
    res = pneu.simulate("sine-0.25", controller=cfg, rig=rig, seed=4, duration=3.0)
    assert res.rig == "custom" and res.controller == "diarc (custom)"
    x, u, _, _ = python_loop("sine-0.25", cfg, 4, 3.0, rig=rig)
    np.testing.assert_array_equal(x, res.x)
    np.testing.assert_array_equal(u, res.u)


def test_dict_and_object_measurements_equal_measurement():
    rig = pneu.Rig("paper-like", seed=9)
    a, b, c = pneu.Controller("diarc"), pneu.Controller("diarc"), pneu.Controller("diarc")
    sc = pneu.Scenario("sine-0.5")

    class Obj:
        def __init__(self, m):
            self.x, self.xdot, self.pa, self.pb, self.p_supply = m.x, m.xdot, m.pa, m.pb, m.p_supply

    for k in range(500):
        t = k * 1e-3
        r = sc.reference(t)
        m = rig.measure()
        ua = a.step(m, r)
        ub = b.step(m.to_dict(), np.array(r))
        uc = c.step(Obj(m), list(r))
        np.testing.assert_array_equal(ua, ub)
        np.testing.assert_array_equal(ua, uc)
        rig.step(ua)


def test_reset_reproduces():
    sc = pneu.Scenario("sine-0.25")
    rig = pneu.Rig(seed=3)
    ctrl = pneu.Controller()

    def run():
        us = []
        for k in range(300):
            m = rig.measure()
            u = ctrl.step(m, sc.reference(k * 1e-3))
            us.append(u)
            rig.step(u)
        return np.array(us), ctrl.estimates["theta1"].copy()

    u1, th1 = run()
    rig.reset()
    ctrl.reset()
    assert ctrl.steps == 0 and rig.steps == 0 and ctrl.diagnostics == {}
    u2, th2 = run()
    np.testing.assert_array_equal(u1, u2)
    np.testing.assert_array_equal(th1, th2)


def test_rig_truth_changes_live_without_a_reset():
    import numpy as np
    import pytest

    import pneu

    rig = pneu.Rig("paper-like", seed=3)
    ctrl = pneu.Controller("diarc")
    for _ in range(500):
        rig.step(ctrl.step(rig.measure(), 0.0))
    before = rig.truth()
    t0 = rig.time
    rig.set_truth(coulomb=[80.0, 90.0], stiction=[120.0, 130.0], mass=3.0)
    after = rig.truth()
    # The state is kept, only the physics changed.
    assert rig.time == t0
    assert list(after.x) == list(before.x) and list(after.pa) == list(before.pa)
    assert rig.config.coulomb.tolist() == [80.0, 90.0]
    assert rig.config.mass.tolist() == [3.0, 3.0]
    with pytest.raises(ValueError, match="stiction"):
        rig.set_truth(stiction=[10.0, 10.0])  # below Coulomb
    assert rig.config.stiction.tolist() == [120.0, 130.0]
    with pytest.raises(ValueError, match="per-axis truth"):
        rig.set_truth(pressure_noise=0.0)
    # Heavier friction: the loop keeps running, commands stay in range.
    for _ in range(500):
        u = ctrl.step(rig.measure(), 0.0)
        assert np.all((u >= 0.0) & (u <= 10.0))
        rig.step(u)
    assert abs(rig.truth().x[0]) < 0.01


def test_set_truth_coulomb_above_stiction_names_coulomb():
    rig = pneu.Rig("paper-like", seed=1)
    with pytest.raises(ValueError, match="coulomb") as info:
        rig.set_truth(coulomb=[200.0, 200.0])  # above the static friction
    assert "stiction" in str(info.value)
    assert rig.config.coulomb.tolist() == [60.0, 75.0]


def test_supply_pressure_changes_live_without_a_reset():
    cfg = pneu.RigConfig()
    assert cfg.supply_pressure == 7e5 == cfg.model.supply_pressure
    low = cfg.replace(supply_pressure=6e5)
    assert low.supply_pressure == 6e5 and low.model.supply_pressure == 6e5
    with pytest.raises(ValueError, match="supply_pressure"):
        cfg.supply_pressure = 0.5e5  # below the exhaust pressure

    rig = pneu.Rig("paper-like", seed=2)
    ctrl = pneu.Controller("diarc")
    for _ in range(300):
        rig.step(ctrl.step(rig.measure(), 0.0))
    before = rig.truth()
    t0 = rig.time
    rig.set_truth(supply_pressure=5e5)
    after = rig.truth()
    assert rig.time == t0
    assert list(after.x) == list(before.x) and list(after.pa) == list(before.pa)
    assert after.p_supply == 5e5 and rig.config.supply_pressure == 5e5
    # A rejected set changes nothing (neither the supply nor the axes).
    with pytest.raises(ValueError, match="supply_pressure"):
        rig.set_truth(supply_pressure=-1.0, mass=3.0)
    assert rig.config.supply_pressure == 5e5
    assert rig.config.mass.tolist() != [3.0, 3.0]
    # Both at once.
    rig.set_truth(supply_pressure=6e5, mass=3.0)
    assert rig.config.supply_pressure == 6e5 and rig.config.mass.tolist() == [3.0, 3.0]
    for _ in range(300):
        u = ctrl.step(rig.measure(), 0.0)
        assert np.all((u >= 0.0) & (u <= 10.0))
        rig.step(u)
