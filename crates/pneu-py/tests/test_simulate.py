"""simulate(): references of every form, results, the suite."""

from __future__ import annotations

import csv
import math

import numpy as np

import pneu


def test_result_arrays():
    r = pneu.simulate("sine-0.25", duration=3.0, seed=2)
    n = len(r)
    assert n == 3000
    assert r.t.shape == (n,) and r.t[1] == 1e-3
    for name in ("x", "xdot", "pa", "pb", "u", "e", "theta2", "dc1", "dc2", "load"):
        assert getattr(r, name).shape == (n, 2), name
    for name in ("x_d", "xdot_d", "sigma", "air"):
        assert getattr(r, name).shape == (n,), name
    assert r.theta1.shape == (n, 2, 3) and r.fault.dtype == np.uint32
    np.testing.assert_array_equal(r.e, r.x - r.x_d[:, None])
    np.testing.assert_array_equal(r.sigma, r.e[:, 0] - r.e[:, 1])
    assert (r.air[1:] >= r.air[:-1]).all()
    m = r.metrics()
    assert set(m) == {"settle_s", "l2_e", "max_e", "l2_sigma", "max_sigma", "l2_sigma_pairs",
                      "max_sigma_pairs", "end_of_dwell", "load_phase", "valve", "limit_cycle_s",
                      "limit_cycle_hz"}
    # What the sensors measured, beside the truth: noise of the configured size.
    dx = r.x_measured - r.x
    assert 1e-6 < dx.std() < 4e-6  # 2 um rms noise plus 1 um quantisation
    assert 0.5e-3 < (r.xdot_measured - r.xdot).std() < 1.5e-3  # 1 mm/s rms
    assert set(m["valve"]) == {"at_limit_fraction", "mean_abs_du", "air_g_per_s"}
    assert m["settle_s"] == 2.0
    # Metrics recomputed from the arrays (rms over t >= settle, mm).
    keep = r.t >= 2.0
    l2 = np.sqrt(np.mean(r.e[keep] ** 2, axis=0)) * 1e3
    np.testing.assert_allclose(m["l2_e"], l2, rtol=1e-12)
    np.testing.assert_allclose(m["max_sigma"], np.abs(r.sigma[keep]).max() * 1e3, rtol=1e-12)
    assert r.outcome == {"status": "completed"} and r.completed
    assert r.paper == pneu.paper_figures("sine-0.25")
    assert "sine-0.25" in repr(r)


def test_reference_forms_agree():
    sc = pneu.Scenario("sine-0.5")
    t = np.arange(4000) * 1e-3
    ref = sc.reference(t)  # n x 4
    base = pneu.simulate(sc.reference, duration=4.0, seed=5)
    full = pneu.simulate(ref, seed=5)
    as_dict = pneu.simulate({"x": ref[:, 0], "xdot": ref[:, 1], "xddot": ref[:, 2],
                             "xdddot": ref[:, 3]}, seed=5)
    samples = pneu.simulate(pneu.Trajectory.samples(*ref.T), seed=5)
    func = pneu.simulate(lambda tt: sc.reference(tt), duration=4.0, seed=5)
    for r in (full, as_dict, samples, func):
        assert r.scenario == "custom"
        np.testing.assert_array_equal(r.u, base.u)
        assert r.metrics() == base.metrics()
    # Only x_d samples: derivatives by finite differences, close but not equal.
    xonly = pneu.simulate(ref[:, 0], seed=5)
    assert xonly.completed
    assert abs(xonly.metrics()["l2_sigma"] - base.metrics()["l2_sigma"]) < 0.5


def test_trajectories():
    s = pneu.Trajectory.sine(0.1, 0.5)
    x, v, a, j = s(0.5)
    w = 2 * math.pi * 0.5
    assert math.isclose(x, 0.1 * math.sin(w * 0.5)) and math.isclose(v, 0.1 * w * math.cos(w * 0.5))
    m = pneu.Trajectory.multisine([(0.05, 0.625), (0.05, 0.5), s])
    assert m(0.0)[0] == 0.0
    mv = pneu.Trajectory.smooth_move(0.0, 0.1, 0.3, 0.75 * math.pi)
    assert mv(100.0) == (0.1, 0.0, 0.0, 0.0)
    st = pneu.Trajectory.smooth_steps()
    assert st(0.0)[0] == 0.0 and math.isclose(st(1.5)[0], 0.1)
    c = pneu.Trajectory.constant(0.02).offset(0.01).delayed(1.0).hold_after(5.0)
    assert math.isclose(c(3.0)[0], 0.03)
    arr = st(np.linspace(0, 10, 11))
    assert arr.shape == (11, 4)
    res = pneu.simulate(mv.delayed(0.5), duration=3.0, controller="pid", seed=1)
    assert res.completed and abs(res.x[-1].mean() - 0.1) < 2e-3


def test_load_override():
    a = pneu.simulate("sine-0.25", duration=4.0, load=(1, 80.0, 1.0, 3.0), seed=1)
    assert a.load_step == {"axis": 1, "force": 80.0, "start": 1.0, "end": 3.0}
    assert a.load[1500].tolist() == [0.0, 80.0] and a.load[500].tolist() == [0.0, 0.0]
    assert a.metrics()["load_phase"] is not None
    b = pneu.simulate("disturbance", duration=10.0, load=False, seed=1)
    assert b.load_step is None and (b.load == 0).all()
    c = pneu.simulate(pneu.Trajectory.sine(0.1, 0.5), duration=4.0,
                      load={"axis": 0, "force": 50.0, "start": 1.0, "end": 2.0})
    assert c.load[1200, 0] == 50.0


def test_rig_options():
    ideal = pneu.simulate("sine-0.25", rig="ideal", duration=4.0)
    assert ideal.rig == "ideal" and ideal.completed
    custom = pneu.simulate("sine-0.25", rig=pneu.RigConfig("ideal"), duration=4.0)
    assert custom.rig == "custom"
    np.testing.assert_array_equal(ideal.x, custom.x)
    # The seed changes the sensor noise and so the run.
    a = pneu.simulate("sine-0.25", duration=1.0, seed=1, settle=0.0)
    b = pneu.simulate("sine-0.25", duration=1.0, seed=2, settle=0.0)
    assert not np.array_equal(a.u, b.u)


def test_existing_controller_and_ts():
    ctrl = pneu.Controller(pneu.DiarcConfig(k_q=350.0))
    r1 = pneu.simulate("sine-0.25", controller=ctrl, duration=1.0, settle=0.0)
    r2 = pneu.simulate("sine-0.25", controller=pneu.DiarcConfig(k_q=350.0), duration=1.0, settle=0.0)
    np.testing.assert_array_equal(r1.u, r2.u)
    half = pneu.simulate("sine-0.25", duration=1.0, ts=5e-4, settle=0.0)
    assert len(half) == 2000 and half.ts == 5e-4


def test_csv(tmp_path):
    r = pneu.simulate("smooth-step", duration=0.5, settle=0.0)
    path = tmp_path / "run.csv"
    r.to_csv(path)
    rows = list(csv.reader(open(path)))
    # Units in the header.
    assert rows[0][:4] == ["t_s", "x_d_m", "xdot_d_m_s", "x1_m"] and len(rows) == len(r) + 1


def test_run_suite_and_scenarios():
    assert pneu.scenarios() == ["sine-0.25", "sine-0.5", "smooth-step", "multisine", "disturbance"]
    assert pneu.CONTROLLERS == ["diarc", "diarc-tuned", "diarc-tuned-harsh", "diarc-robust",
                                "diarc-uncoupled", "pid", "diarc-extended"]
    sc = pneu.scenario("disturbance")
    assert sc.duration == 20.0 and sc.load == {"axis": 0, "force": 100.0, "start": 7.5, "end": 12.5}
    assert sc.load_at(8.0).tolist() == [100.0, 0.0]
    assert pneu.paper_figures("sine-0.25")["l2_e"] == [0.72, 0.68]
    res = pneu.run_suite(["sine-0.25", "multisine"], ["diarc", "pid"], seed=3)
    assert [(r.scenario, r.controller) for r in res] == [
        ("sine-0.25", "diarc"), ("sine-0.25", "pid"), ("multisine", "diarc"), ("multisine", "pid")]
    single = pneu.simulate("multisine", controller="pid", seed=3)
    assert single.metrics() == res[3].metrics()


def test_simulate_releases_the_gil():
    """While simulate() runs in one thread, Python code keeps running in
    another (the loop runs in Rust without the GIL)."""
    import threading
    import time

    done = []
    th = threading.Thread(target=lambda: done.append(pneu.simulate("sine-0.25", duration=60.0)))
    gaps = []
    th.start()
    start = last = time.perf_counter()
    while th.is_alive():
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    elapsed = time.perf_counter() - start
    th.join()
    assert done and done[0].completed
    # With the GIL held for the whole run this thread would stall for all of
    # it; released, it keeps looping (generous margin for noisy machines).
    assert len(gaps) > 100
    assert max(gaps) < 0.5 * elapsed, (max(gaps), elapsed)


def test_tuned_and_extended_controllers_run_from_python():
    for kind in ["diarc-tuned", "diarc-extended"]:
        r = pneu.simulate("sine-0.25", controller=kind, duration=4.0)
        m = r.metrics()
        assert r.completed and m["l2_sigma"] < 0.5, (kind, m["l2_sigma"])
        ctrl = pneu.Controller(kind)
        # The name it was built from, and the law it runs (before, `kind`
        # said "diarc" for "diarc-tuned").
        assert ctrl.kind == kind
        assert ctrl.law in ("diarc", "diarc-extended")
        assert ctrl.estimates is not None
