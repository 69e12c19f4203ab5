"""Controller: step output, diagnostics, estimates, faults, kinds."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pneu


def rest_measurement(rig=None):
    rig = rig or pneu.Rig("ideal")
    return rig.measure()


def test_step_returns_two_commands_in_range():
    ctrl = pneu.Controller("diarc")
    u = ctrl.step(rest_measurement(), (0.01, 0.0, 0.0, 0.0))
    assert isinstance(u, np.ndarray) and u.shape == (2,) and u.dtype == np.float64
    lo, hi = ctrl.command_range
    assert ((u >= lo) & (u <= hi)).all()
    assert ctrl.steps == 1 and ctrl.ts == 1e-3 and ctrl.kind == "diarc" and ctrl.preset == "diarc"


def test_diagnostics_and_estimates():
    ctrl = pneu.Controller()
    assert ctrl.diagnostics == {}
    m = rest_measurement()
    ctrl.step(m, (0.01, 0.0, 0.0, 0.0))
    d = ctrl.diagnostics
    for k in ("e", "sigma", "r", "p_ld", "e_p", "q_ld", "dc1", "dc2", "theta2", "z"):
        assert d[k].shape == (2,), k
    assert d["theta1"].shape == (2, 3) and d["theta1_rate"].shape == (2, 3)
    assert d["fault"] is None
    np.testing.assert_allclose(d["e"], m.x - 0.01)
    np.testing.assert_allclose(d["sigma"], [d["e"][0] - d["e"][1], d["e"][1] - d["e"][0]])
    # The first period uses the initial estimates.
    np.testing.assert_array_equal(d["theta1"], [[100, 80, 0], [100, 80, 0]])
    assert set(d["p_ld_terms"]) == {"model", "compensation", "feedback", "robust"}
    est = ctrl.estimates
    assert est["theta1"].shape == (2, 3) and est["theta2"].shape == (2,)
    assert set(est) >= {"theta1", "theta2", "dc1", "dc2", "z"}


def test_non_finite_measurement_is_a_fault_not_an_exception():
    ctrl = pneu.Controller()
    m = rest_measurement()
    bad = m.to_dict()
    bad["x"] = [math.nan, 0.0]
    u = ctrl.step(bad, (0.0, 0.0, 0.0, 0.0))
    assert np.isfinite(u).all()
    assert ctrl.diagnostics["fault"] is not None
    u = ctrl.step(m, (math.nan, 0.0, 0.0, 0.0))
    assert ctrl.diagnostics["fault"] == "non-finite-reference"


def test_pid_controller():
    ctrl = pneu.Controller("pid")
    assert ctrl.kind == "pid" and ctrl.estimates is None
    m = rest_measurement()
    u = ctrl.step(m, (0.01, 0.0, 0.0, 0.0))
    d = ctrl.diagnostics
    assert u.shape == (2,) and set(d) >= {"e", "sigma", "p", "i", "d", "feedforward", "coupling"}
    assert isinstance(ctrl.config, pneu.PidConfig)


def test_from_config_and_ts_override():
    cfg = pneu.DiarcConfig(beta=0.1)
    ctrl = pneu.Controller(cfg)
    assert ctrl.preset is None and ctrl.config.beta.tolist() == [0.1, 0.1]
    ctrl = pneu.Controller(cfg, ts=5e-4)
    assert ctrl.ts == 5e-4 and ctrl.config.ts == 5e-4
    assert pneu.Controller("diarc-uncoupled").config.k_sigma.tolist() == [0.0, 0.0]


def test_reference_forms():
    m = rest_measurement()
    outs = []
    for ref in [(0.02, 0.0, 0.0, 0.0), [0.02, 0, 0, 0], np.array([0.02, 0, 0, 0]), 0.02,
                {"x": 0.02, "xdot": 0.0, "xddot": 0.0, "xdddot": 0.0}]:
        c = pneu.Controller()
        outs.append(c.step(m, ref))
    for o in outs[1:]:
        np.testing.assert_array_equal(o, outs[0])
    # Default supply pressure when the measurement has none.
    d = m.to_dict()
    del d["p_supply"]
    c = pneu.Controller()
    c.step(d, 0.02)


def test_measurement_fault_names_axis_and_signal():
    import math

    import pneu

    ctrl = pneu.Controller("diarc")
    rig = pneu.Rig("paper-like", seed=1)
    m = rig.measure()
    ctrl.step(m, (0.0, 0.0, 0.0, 0.0))
    assert ctrl.diagnostics["measurement_fault"] is None
    bad = {"x": list(m.x), "xdot": list(m.xdot), "pa": [m.pa[0], math.nan], "pb": list(m.pb), "p_supply": m.p_supply}
    u = ctrl.step(bad, (0.0, 0.0, 0.0, 0.0))
    d = ctrl.diagnostics
    assert d["fault"] is not None and d["fault_code"] != 0
    assert d["measurement_fault"] == {"axis": 1, "signal": "pressure-a", "kind": "non-finite"}
    assert list(u) == [5.0, 5.0]


def test_rearm_policy_latches_the_safe_command_until_rearm():
    import math

    import pneu

    cfg = pneu.DiarcConfig()
    assert cfg.fault_policy.resume == "automatic"
    assert cfg.supervisor.hold_above == 2e-3 and cfg.supervisor.enabled
    assert cfg.anti_windup.enabled and cfg.limits.supply_min == 2e5
    cfg.fault_policy.resume = "rearm"
    cfg.fault_policy.safe_command = [4.0, 6.0]
    with pytest.raises(ValueError, match="safe_command"):
        cfg.fault_policy.safe_command = 11.0
    with pytest.raises(ValueError):
        cfg.fault_policy.resume = "never"
    for kind in (cfg, "diarc-extended"):
        ctrl = pneu.Controller(kind)
        rig = pneu.Rig("paper-like", seed=1)
        m = rig.measure()
        ctrl.step(m, (0.0, 0.0, 0.0, 0.0))
        bad = {"x": list(m.x), "xdot": list(m.xdot), "pa": [m.pa[0], math.nan], "pb": list(m.pb), "p_supply": m.p_supply}
        ctrl.step(bad, (0.0, 0.0, 0.0, 0.0))
        u = ctrl.step(m, (0.0, 0.0, 0.0, 0.0))
        if kind is cfg:
            # Latched: the safe command stays although the data are valid again.
            assert list(u) == [4.0, 6.0]
            assert ctrl.diagnostics["fault"] is not None
            ctrl.rearm()
            u = ctrl.step(m, (0.0, 0.0, 0.0, 0.0))
        assert ctrl.diagnostics["fault"] is None
        assert all(0.0 <= v <= 10.0 for v in u)
