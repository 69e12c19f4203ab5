"""Configuration objects: paper defaults, read/write, validation, copies."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest

import pneu

PAPER = {
    "beta": [0.3, 0.3],
    "lambda_": [100.0, 100.0],
    "k_sigma": [45.0, 45.0],
    "k_p": [30.0, 40.0],
    "k_q": [400.0, 400.0],
    "h1": [100.0, 100.0],
    "eta1": [4.0, 4.0],
    "h2": [400.0, 400.0],
    "eta2": [10.0, 10.0],
    "gamma_c1": [150.0, 150.0],
    "dc1_max": [10.0, 10.0],
    "gamma_c2": [10.0, 10.0],
    "dc2_max": [10.0, 10.0],
}


def test_paper_defaults():
    cfg = pneu.DiarcConfig()
    for k, v in PAPER.items():
        assert getattr(cfg, k).tolist() == v, k
    assert cfg.ts == 1e-3
    assert cfg.theta1.gamma0.tolist() == [100.0] * 3
    assert cfg.theta1.forgetting == 0.1 and cfg.theta1.normalization == 0.1
    assert cfg.theta1.rate_limit.tolist() == [10.0] * 3
    assert cfg.theta1.covariance_bound == 1000.0
    assert cfg.theta1.theta_min.tolist() == [0.0, 0.0, -100.0]
    assert cfg.theta1.theta_max.tolist() == [300.0, 250.0, 100.0]
    assert cfg.theta1.theta0.tolist() == [100.0, 80.0, 0.0]
    assert cfg.theta2.gamma0 == 10.0 and cfg.theta2.rate_limit == 5.0
    assert cfg.theta2.covariance_bound == 100.0
    assert (cfg.theta2.theta_min, cfg.theta2.theta_max, cfg.theta2.theta0) == (-100.0, 100.0, 0.0)
    assert (cfg.filter.pole, cfg.filter.natural_frequency, cfg.filter.damping) == (50.0, 100.0, 1.0)
    assert cfg.model.mass == 2.6 and cfg.model.supply_pressure == 7e5
    assert cfg == pneu.DiarcConfig.paper()
    u = pneu.DiarcConfig("uncoupled")
    assert u.beta.tolist() == [0, 0] and u.k_sigma.tolist() == [0, 0]
    assert u == cfg.uncoupled()


def test_write_fields():
    cfg = pneu.DiarcConfig()
    cfg.k_p = [35, 45]
    cfg.beta = 0.2  # one value for both axes
    cfg.theta1.forgetting = 0.2
    cfg.theta1.theta0 = [90, 70, 0]
    cfg.theta2.gamma0 = 5
    cfg.filter.pole = 40
    cfg.model.mass = 2.7
    cfg.ts = 5e-4
    assert cfg.k_p.tolist() == [35, 45] and cfg.beta.tolist() == [0.2, 0.2]
    assert cfg.theta1.forgetting == 0.2 and cfg.theta1.theta0.tolist() == [90, 70, 0]
    assert cfg.theta2.gamma0 == 5 and cfg.filter.pole == 40 and cfg.model.mass == 2.7
    assert cfg.ts == 5e-4
    d = cfg.to_dict()
    assert d["k_p"] == [35, 45] and d["theta1"]["forgetting"] == 0.2
    assert pneu.DiarcConfig(**d) == cfg
    # Arrays are read-only copies: an in-place edit raises instead of being lost.
    with pytest.raises(ValueError):
        cfg.k_p[0] = 1.0


def test_validation_names_the_field():
    cfg = pneu.DiarcConfig()
    cases = [
        ("k_p", [-1.0, 40.0], "k_p"),
        ("beta", math.nan, "beta"),
        ("lambda_", 0.0, "lambda"),
        ("eta2", [10.0, math.inf], "eta2"),
        ("ts", -1e-3, "ts"),
    ]
    for name, value, field in cases:
        with pytest.raises(ValueError, match=f"`{field}`"):
            setattr(cfg, name, value)
    with pytest.raises(ValueError, match="theta1.*forgetting"):
        cfg.theta1.forgetting = -0.5
    with pytest.raises(ValueError, match="theta_max|theta0"):
        cfg.theta1.theta0 = [1000, 0, 0]
    with pytest.raises(ValueError, match="pole"):
        cfg.filter.pole = math.nan
    # A rejected change leaves the configuration as it was.
    assert cfg == pneu.DiarcConfig()
    with pytest.raises(ValueError, match="k_q"):
        pneu.DiarcConfig(k_q=-5)


def test_update_is_atomic_and_rig_fields():
    rig = pneu.RigConfig()
    assert rig.friction == ("stribeck", "stribeck")
    # coulomb above stiction alone is invalid; together with stiction it is fine.
    with pytest.raises(ValueError, match="stiction"):
        rig.coulomb = [100, 100]
    rig.update(coulomb=[100, 100], stiction=[120, 130])
    assert rig.coulomb.tolist() == [100, 100] and rig.stiction.tolist() == [120, 130]
    rig.valve_frequency = [120, 140]
    rig.valve_gain = [1.0, 1.1]
    rig.pressure_noise = 0
    rig.thermodynamics = "polytropic"
    rig.spool_dynamics = False
    rig.friction = ["smooth", "stribeck"]
    assert rig.spool_dynamics == (False, False) and rig.friction == ("smooth", "stribeck")
    with pytest.raises(ValueError, match="friction"):
        rig.friction = "sticky"
    with pytest.raises(ValueError, match="mass"):
        rig.mass = [2.6, -1]
    offsets, areas = rig.model.valve_table
    assert offsets[0] == 0 and len(offsets) == len(areas) == 7
    rig.model.valve_table = (offsets, areas * 1.1)
    with pytest.raises(ValueError, match="valve_map"):
        rig.model.valve_table = ([0.0, 1.0], [1e-6])
    assert pneu.RigConfig("ideal") == pneu.RigConfig.ideal()
    assert pneu.RigConfig("harsh").valve_frequency.tolist() == [100, 100]


def test_copies_and_pickle():
    cfg = pneu.DiarcConfig(k_p=[31, 41])
    for c in (cfg.copy(), copy.copy(cfg), copy.deepcopy(cfg), pickle.loads(pickle.dumps(cfg))):
        assert c == cfg and c is not cfg
    c = cfg.replace(beta=0.1)
    assert c.beta.tolist() == [0.1, 0.1] and cfg.beta.tolist() == [0.3, 0.3]
    pid = pneu.PidConfig(kp=1000)
    assert pickle.loads(pickle.dumps(pid)) == pid
    rig = pneu.RigConfig(mass=[2.7, 2.5])
    assert pickle.loads(pickle.dumps(rig)) == rig
    m = pneu.Rig().measure()
    assert pickle.loads(pickle.dumps(m)) == m


def test_fields_and_repr():
    f = pneu.DiarcConfig.fields()
    assert "k_p" in f and "theta1.forgetting" in f and "K_p" in f["k_p"]
    assert "DiarcConfig(beta=[0.3, 0.3]" in repr(pneu.DiarcConfig())
    assert "k_p" in dir(pneu.DiarcConfig()) and "theta1" in dir(pneu.DiarcConfig())
    assert "forgetting" in dir(pneu.DiarcConfig().theta1)
    assert set(pneu.PidConfig.fields()) >= {"kp", "ki", "kd", "kc", "kci"}
    assert set(pneu.RigConfig.fields()) >= {"mass", "viscous", "coulomb", "stiction",
                                            "valve_gain", "valve_frequency", "pressure_noise"}


def test_copies_from_rig_and_controller_are_read_only():
    rig = pneu.Rig(mass=[2.7, 2.5])
    cfg = rig.config
    assert cfg.mass.tolist() == [2.7, 2.5] and not cfg.editable
    with pytest.raises(AttributeError, match="read-only copy of the rig's configuration"):
        cfg.mass = [2.6, 2.6]
    with pytest.raises(AttributeError, match="read-only copy"):
        cfg.model.supply_pressure = 6e5
    with pytest.raises(AttributeError, match="read-only copy"):
        cfg.update(viscous=1.0)
    editable = cfg.copy()
    editable.mass = [2.6, 2.6]
    assert editable.editable and pneu.Rig(editable).config.mass.tolist() == [2.6, 2.6]
    ctrl = pneu.Controller("diarc")
    with pytest.raises(AttributeError, match="controller's configuration"):
        ctrl.config.k_p = 1.0
    with pytest.raises(AttributeError, match="controller's configuration"):
        ctrl.config.theta1.forgetting = 0.3
    c2 = ctrl.config.replace(k_p=[50, 60])
    assert c2.editable and pneu.Controller(c2).config.k_p.tolist() == [50, 60]


def test_compensation_velocity_and_estimation_gate():
    # The options beyond the paper belong to the extended controller's
    # configuration; DiarcConfig is the paper's law only.
    paper = pneu.DiarcConfig()
    for name in ("compensation_velocity", "estimation_min_speed"):
        with pytest.raises(AttributeError):
            getattr(paper, name)
    ext = pneu.ExtendedConfig()
    assert ext.compensation_velocity == "desired"
    assert ext.estimation_min_speed == 0.01
    off = pneu.ExtendedConfig.paper()
    assert off.compensation_velocity == "measured"
    assert off.estimation_min_speed == 0.0
    inner = pneu.DiarcConfig("extended")
    for k, v in PAPER.items():
        assert getattr(inner, k).tolist() == v, k
    cfg = pneu.ExtendedConfig(compensation_velocity="measured")
    assert cfg.compensation_velocity == "measured"
    with pytest.raises(ValueError):
        cfg.compensation_velocity = "predicted"
    with pytest.raises(ValueError, match="estimation_min_speed"):
        cfg.estimation_min_speed = -1.0
    # The estimator updates spread over the axes: a whole number 1-64.
    assert ext.estimation_stride == 1 and off.estimation_stride == 1
    spread = pneu.ExtendedConfig.paper()
    spread.estimation_stride = 2
    assert spread.estimation_stride == 2
    for bad in (0, 65, 2.5, float("nan")):
        with pytest.raises(ValueError, match="estimation_stride"):
            spread.estimation_stride = bad
    s = pneu.simulate("sine-0.25", controller=spread, duration=2.0, settle=0.5)
    p = pneu.simulate("sine-0.25", controller=off, duration=2.0, settle=0.5)
    assert np.all(np.isfinite(s.u)) and not np.array_equal(s.u, p.u)
    # The desired compensation is a different law: different runs in motion.
    a = pneu.simulate("sine-0.5", controller=cfg, duration=2.0, settle=0.5)
    b = pneu.simulate("sine-0.5", controller=ext, duration=2.0, settle=0.5)
    assert not np.array_equal(a.u, b.u)


def test_extended_config_fields_validation_and_runs():
    ext = pneu.ExtendedConfig()
    assert ext.k_i.tolist() == [10.0, 10.0] and ext.k_i_rest.tolist() == [40.0, 40.0]
    assert ext.hold_band == 2e-5 and ext.release_on_start and ext.move_state
    assert ext.breakaway.enabled
    assert ext.breakaway.start_preload == 60.0 and ext.breakaway.rest_preload == 45.0
    assert ext.breakaway.stuck_periods == 20
    assert ext.inner == pneu.DiarcConfig("extended")
    with pytest.raises(AttributeError):
        ext.inner.k_p = 1.0  # a read-only copy
    with pytest.raises(ValueError, match="start_preload"):
        ext.breakaway.start_preload = -1.0
    with pytest.raises(ValueError, match="stuck_periods"):
        ext.breakaway.stuck_periods = 2.5
    with pytest.raises(ValueError, match="shift_max"):
        pneu.ExtendedConfig(shift_max=0.0)
    with pytest.raises(ValueError, match="k_p"):
        ext.with_inner(pneu.DiarcConfig("extended").replace(k_p=0.0))
    # Round trips.
    assert pneu.ExtendedConfig(**ext.to_dict()) == ext
    assert pickle.loads(pickle.dumps(ext)) == ext
    # The default is the CLI's diarc-extended, bit for bit.
    a = pneu.simulate("smooth-step", controller="diarc-extended", duration=6.0)
    b = pneu.simulate("smooth-step", controller=ext, duration=6.0)
    assert np.array_equal(a.u, b.u)
    assert b.controller == "diarc-extended (custom)"
    # A rig with half the Coulomb friction and F_s = 1.3 F_c: the default
    # 60 / 45 N preloads break the pistons away by themselves; set for the
    # rig (2/3 and 1/2 of its smallest breakaway force, 39 N) every dwell
    # ends below 0.05 mm again (README sensitivity table).
    rig = pneu.RigConfig(coulomb=[30.0, 37.5], stiction=[39.0, 48.75])
    set_for_rig = ext.replace(breakaway={"start_preload": 26.0, "rest_preload": 19.5})
    r_default = pneu.simulate("smooth-step", controller=ext, rig=rig)
    r_set = pneu.simulate("smooth-step", controller=set_for_rig, rig=rig)
    d_default = r_default.metrics()["end_of_dwell"]["max_mm"]
    d_set = r_set.metrics()["end_of_dwell"]["max_mm"]
    assert d_set < 0.05, d_set
    assert d_set < d_default, (d_set, d_default)
    # Everything off: the paper-faithful law.
    off = pneu.ExtendedConfig.paper()
    assert not off.breakaway.enabled and not off.move_state
    p = pneu.simulate("sine-0.25", controller="diarc", duration=2.0, settle=0.5)
    q = pneu.simulate("sine-0.25", controller=off, duration=2.0, settle=0.5)
    assert np.array_equal(p.u, q.u)


def test_extended_config_governor_section() -> None:
    robust = pneu.ExtendedConfig.robust()
    assert robust.governor.enabled
    assert robust.governor.min_scale == 0.1 and robust.governor.min_reversal_rate == 0.0
    # diarc-robust's governor lowers the fast compensation's rate as well.
    assert robust.governor.fast_rate
    pressure_only = robust.replace(**{"governor.fast_rate": False})
    assert not pressure_only.governor.fast_rate and pressure_only != robust
    # ... and, from 5 % at a limit, K_sigma to half its value at most.
    assert robust.governor.sync_engage == 0.05 and robust.governor.sync_min_scale == 0.5
    unsynced = robust.replace(**{"governor.sync_engage": 0.0})
    assert unsynced.governor.sync_engage == 0.0 and unsynced.governor.sync_min_scale == 1.0
    assert unsynced != robust
    assert unsynced.replace(**{"governor.sync_min_scale": 0.5}).governor.sync_engage == 0.05
    with pytest.raises(ValueError, match="sync"):
        robust.replace(**{"governor.sync_engage": 1.5})
    assert pneu.ExtendedConfig(pressure_only.inner, **pressure_only.to_dict()) == pressure_only
    # to_dict() has the extension's fields; the inner law is passed apart.
    # Sections that are off (breakaway here) stay off.
    assert pneu.ExtendedConfig(robust.inner, **robust.to_dict()) == robust
    off = robust.replace(governor={"enabled": False})
    assert not off.governor.enabled
    assert pneu.ExtendedConfig(off.inner, **off.to_dict()) == off
    # Writing a field switches it on; a bad value names the field.
    on = off.replace(**{"governor.window": 1.0})
    assert on.governor.enabled and on.governor.window == 1.0
    with pytest.raises(ValueError, match="min_scale"):
        robust.replace(**{"governor.min_scale": 0.0})
    with pytest.raises(ValueError, match="release"):
        robust.replace(**{"governor.release": 0.5})


def test_extended_config_reversal_section() -> None:
    # diarc-robust reverses the whole of dc1_hat at any speed, no release.
    full = pneu.ExtendedConfig.robust()
    assert full.reversal.enabled and full.reversal.gain == 1.0
    assert full.reversal.release_gain == 1.0 and full.reversal.skip_while_governed
    robust = full.replace(reversal={"enabled": False})
    assert not robust.reversal.enabled
    on = robust.replace(**{"reversal.gain": 0.5})
    # Switched on with Reversal::released()'s other values.
    assert on.reversal.enabled and on.reversal.gain == 0.5
    assert on.reversal.skip_while_governed
    assert on.reversal.release_speed == 0.02 and on.reversal.release_gain == 0.3
    assert pneu.ExtendedConfig(on.inner, **on.to_dict()) == on
    off = on.replace(reversal={"enabled": False})
    assert not off.reversal.enabled and off == robust
    with pytest.raises(ValueError, match="reversal.gain"):
        robust.replace(**{"reversal.gain": 1.5})
    with pytest.raises(ValueError, match="reversal.max_speed"):
        robust.replace(**{"reversal.max_speed": 0.0})
    with pytest.raises(ValueError, match="reversal.release_gain"):
        robust.replace(**{"reversal.release_gain": -0.1})
    # The layer acts where the reference turns: sine-0.25 turns at t = 3 s.
    a = pneu.simulate("sine-0.25", controller=robust, duration=3.5, settle=0.5)
    b = pneu.simulate("sine-0.25", controller=on, duration=3.5, settle=0.5)
    assert not np.array_equal(a.u, b.u)


def test_extended_config_slip_release_section() -> None:
    robust = pneu.ExtendedConfig.robust()
    # diarc-robust clears the pushing dc1_hat at every breakaway.
    s = robust.slip_release
    assert s.enabled and s.stuck_speed == 0.002 and s.stuck_periods == 1
    assert s.release_speed == 0.05 and s.release_gain == 0.0
    assert pneu.ExtendedConfig(robust.inner, **robust.to_dict()) == robust
    off = robust.replace(slip_release={"enabled": False})
    assert not off.slip_release.enabled
    assert pneu.ExtendedConfig(off.inner, **off.to_dict()) == off
    # Writing a field switches it on with the other values of robust().
    on = off.replace(**{"slip_release.release_gain": 0.5})
    assert on.slip_release.enabled and on.slip_release.release_gain == 0.5
    assert on.slip_release.release_speed == 0.05
    with pytest.raises(ValueError, match="slip_release.release_gain"):
        robust.replace(**{"slip_release.release_gain": 1.5})
    with pytest.raises(ValueError, match="slip_release.stuck_periods"):
        robust.replace(**{"slip_release.stuck_periods": 0.5})
    with pytest.raises(ValueError, match="slip_release.release_speed"):
        robust.replace(**{"slip_release.release_speed": 0.001})
    # It acts where a piston breaks away: with the estimator held at rest,
    # already at the start of sine-0.25 (the commands differ from
    # t = 0.021 s on; before the estimator's gate, from the first turn).
    a = pneu.simulate("sine-0.25", controller=off, duration=2.0, settle=0.5)
    b = pneu.simulate("sine-0.25", controller=robust, duration=2.0, settle=0.5)
    assert np.array_equal(a.u[:21], b.u[:21])
    assert not np.array_equal(a.u[:30], b.u[:30])
