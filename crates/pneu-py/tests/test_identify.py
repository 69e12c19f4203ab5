"""pneu.identify: the simulated rig and the callback pair (a real rig's
interface), the plumbing check's refusal, the result object."""

from __future__ import annotations

from typing import Any, Dict

import numpy as np
import pytest

import pneu


def _close(est: pneu.Estimate, truth: float, rel: float) -> None:
    assert abs(est.value - truth) <= rel * abs(truth), (est, truth)
    assert abs(est.value - truth) <= 3.0 * est.sigma, (est, truth)


def test_identify_simulated_rig_config() -> None:
    truth = pneu.RigConfig("harsh", valve_frequency=[90.0, 180.0], mass=[4.0, 5.5])
    r = pneu.identify(rig=truth, seed=7, delay=1)
    assert isinstance(r, pneu.IdentifyResult)
    assert r.dead_time == 1 and r.supply_source == "sensor"
    _close(r.supply_pressure, 7e5, 0.02)
    for i, a in enumerate(r.axes):
        assert a.dead_time == 1
        _close(a.valve_frequency, float(truth.valve_frequency[i]), 0.15)
        _close(a.mass, float(truth.mass[i]), 0.10)
        _close(a.coulomb, float(truth.coulomb[i]), 0.20)
        _close(a.stiction, float(truth.stiction[i]), 0.20)
        assert a.periods <= 10_000
    assert r.truth is not None
    # to_dict is the JSON document of `pneu identify --json`.
    d: Dict[str, Any] = r.to_dict()
    assert d["schema"] == "pneu.identify/1"
    assert d["truth"]["delay"] == 1
    assert set(d["result"]["axes"][0]["mass"]) == {"value", "sigma"}
    # The identified rig as a RigConfig, ready for a family around it.
    cfg = r.to_rig_config()
    assert isinstance(cfg, pneu.RigConfig)
    np.testing.assert_allclose(cfg.valve_frequency, truth.valve_frequency, rtol=0.15)
    np.testing.assert_allclose(cfg.mass, truth.mass, rtol=0.10)
    assert "valve_frequency [Hz]" in r.table()


def test_identify_through_measure_and_apply_callbacks() -> None:
    """The callback pair of a real rig, here wrapping a simulated pneu.Rig
    without its supply sensor (p_supply left out of the dict)."""
    rig = pneu.Rig(pneu.RigConfig("paper-like", coulomb=[40.0, 90.0]), seed=3)
    periods = [0]

    def measure() -> Dict[str, Any]:
        m = rig.measure()
        return {"x": m.x, "xdot": m.xdot, "pa": m.pa, "pb": m.pb}

    def apply(u: np.ndarray) -> None:
        assert u.shape == (2,)
        periods[0] += 1
        rig.step(u)

    r = pneu.identify(measure=measure, apply=apply)
    assert r.truth is None
    assert r.supply_source == "chambers"
    assert periods[0] == r.periods
    _close(r.supply_pressure, 7e5, 0.02)
    truth = rig.config
    for i, a in enumerate(r.axes):
        assert a.dead_time == 0
        _close(a.valve_frequency, 150.0, 0.15)
        _close(a.mass, float(truth.mass[i]), 0.10)
        _close(a.coulomb, float(truth.coulomb[i]), 0.20)


def test_a_miswired_rig_is_refused_by_name() -> None:
    rig = pneu.Rig("paper-like", seed=2)

    def apply(u: np.ndarray) -> None:
        rig.step(u)

    def swapped() -> Dict[str, Any]:
        m = rig.measure()
        pa, pb = m.pa.copy(), m.pb.copy()
        pa[1], pb[1] = pb[1], pa[1]
        return {"x": m.x, "xdot": m.xdot, "pa": pa, "pb": pb, "p_supply": m.p_supply}

    with pytest.raises(pneu.PlumbingError) as e:
        pneu.identify(measure=swapped, apply=apply)
    msg, axis, fault = e.value.args
    assert axis == 1 and fault == "swapped_tubes"
    assert "axis 2" in msg and "swapped tubes" in msg

    rig.reset()

    def inverted(u: np.ndarray) -> None:
        rig.step(np.array([10.0 - u[0], u[1]]))

    with pytest.raises(pneu.PlumbingError) as e:
        pneu.identify(measure=rig.measure, apply=inverted)
    assert e.value.args[1:] == (0, "inverted_valve")


def test_callback_errors_and_bad_arguments() -> None:
    rig = pneu.Rig("paper-like", seed=2)

    def broken() -> Any:
        raise KeyError("sensor card unplugged")

    with pytest.raises(KeyError, match="unplugged"):
        pneu.identify(measure=broken, apply=rig.step)
    with pytest.raises(TypeError, match="measure, apply"):
        pneu.identify(measure=rig.measure)
    with pytest.raises(ValueError, match="window"):
        pneu.identify(window=0.5)
    with pytest.raises(ValueError, match="spool dynamics"):
        pneu.identify(rig="ideal")
    with pytest.raises(ValueError, match="seed"):
        pneu.identify(seed=1, measure=rig.measure, apply=rig.step)
