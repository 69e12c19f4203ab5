"""pneu.commission: identification, family and tuning from Python, the same
numbers as `pneu commission --json`, refusals of bad options and of a
miswired rig.

One small commissioning (two iterations, one draw) is shared by the tests
(module fixture), and so is the CLI's run of the same options."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest
from _same import assert_same

import pneu

ROOT = Path(__file__).resolve().parents[3]
#: A small run: two Nelder-Mead iterations on the identified rig and one draw.
SMALL: Dict[str, Any] = {"draws": 1, "iterations": 2}


@pytest.fixture(scope="module")
def small() -> pneu.CommissionResult:
    # Seed 2: the tuned gains win step 4 there, so step 5 runs on the rig
    # (with seed 1 the start's gains win step 4 and nothing runs on it).
    return pneu.commission(seed=2, **SMALL)


@pytest.fixture(scope="module")
def cli_small() -> Dict[str, Any]:
    """`pneu commission --draws 1 --iterations 2 --json` (paper-like, seed 2;
    every other option at its default)."""
    cargo = shutil.which("cargo")
    if cargo is None:
        if os.environ.get("PNEU_ALLOW_NO_CARGO"):
            pytest.skip("cargo not found (PNEU_ALLOW_NO_CARGO set)")
        pytest.fail("cargo not found: the CLI parity test needs the Rust toolchain")
    out = subprocess.run(
        [cargo, "run", "--release", "-q", "--", "commission", "--seed", "2",
         "--draws", str(SMALL["draws"]), "--iterations", str(SMALL["iterations"]), "--json"],
        cwd=ROOT, capture_output=True, text=True, timeout=900,
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_the_commissioned_config_simulates(small: pneu.CommissionResult) -> None:
    # By default the gains of diarc-robust's law (desired compensation)
    # and its layers; its integral gain is not among the tuned parameters.
    assert isinstance(small.config, pneu.ExtendedConfig)
    assert small.config.compensation_velocity == "desired"
    assert small.config.k_i.tolist() == pneu.ExtendedConfig.robust().k_i.tolist()
    assert small.config.reversal.enabled and small.config.slip_release.enabled
    # diarc-robust's valve governor, attached after the tuning.
    assert small.config.governor.enabled
    assert small.config.governor.min_reversal_rate == 0.0
    assert small.config.governor.fast_rate
    assert "valve governor attached" in small.report
    assert isinstance(small.start_kept, bool)
    assert "with the governor, on the same rigs" in small.report
    # Step 5: the tuned gains won on the tuning's rigs, so both ran on the
    # rig itself (its measured positions, no air) and the choice is there.
    v = small.verification
    assert v is not None and "== verification on the rig" in small.report
    assert [c["label"] for c in v["candidates"]] == ["tuned", "start"]
    for c in v["candidates"]:
        assert [r["scenario"] for r in c["runs"]] == ["sine-0.25", "sine-0.5", "multisine"]
        for r in c["runs"]:
            assert r["stopped"] is None and r["metrics"]["valve"]["air_g_per_s"] == 0.0
    assert small.start_kept == v["start_kept"]
    assert small.to_dict()["verification"]["start_kept"] == v["start_kept"]
    res = pneu.simulate("sine-0.25", controller=small.config, seed=5)
    assert res.completed
    assert math.isfinite(res.metrics()["l2_sigma"])
    # And it drives a Controller directly.
    ctrl = pneu.Controller(small.config)
    u = ctrl.step(pneu.Rig("paper-like", seed=1).measure(), 0.0)
    assert u.shape == (2,)
    assert small.objective <= small.start_objective
    assert set(small.gains) >= {"k_r", "lambda", "k_sigma"}


def test_a_diarc_config_start_commissions_the_plain_law() -> None:
    r = pneu.commission("paper-like", seed=3, draws=0, iterations=1,
                        start=pneu.DiarcConfig("robust"))
    assert isinstance(r.config, pneu.DiarcConfig)
    no_governor = pneu.ExtendedConfig.robust().replace(governor={"enabled": False})
    r = pneu.commission("paper-like", seed=3, draws=0, iterations=1,
                        start=no_governor)
    assert isinstance(r.config, pneu.ExtendedConfig)
    assert not r.config.governor.enabled  # the start's governor (off)
    assert r.config.inner.k_sigma.tolist() != pneu.DiarcConfig("robust").k_sigma.tolist()


def test_the_result_has_the_identification_and_the_family(
        small: pneu.CommissionResult) -> None:
    idr = small.identified
    assert isinstance(idr, pneu.IdentifyResult)
    assert idr is small.identified  # one object
    fam = small.family
    assert isinstance(fam["centre"], pneu.RigConfig)
    np.testing.assert_array_equal(fam["centre"].mass, idr.to_rig_config().mass)
    assert len(fam["axes"]) == 2 and fam["axes"][0]["mass"] >= 0.1  # the 10 % floor
    assert fam["delay"] == (idr.dead_time, idr.dead_time + 1)
    assert small.rig_delays[0] == idr.dead_time
    # The report has the identified values (4 decimals, as the table).
    text = small.report
    assert "== identified" in text and "== family" in text
    for a in idr.axes:
        assert f"{a.mass.value:.4f}" in text
        assert f"{a.valve_frequency.value:.4f}" in text


def test_one_predicted_row_per_rig(small: pneu.CommissionResult) -> None:
    rows = small.predicted
    assert len(rows) == 1 + SMALL["draws"]
    assert [r["rig"] for r in rows] == list(range(1 + SMALL["draws"]))
    for r in rows:
        assert r["runs"] == 3 and r["completed"] == 3  # three scenarios, noise seed 1
        for k in ("at_limit_fraction", "mean_abs_du", "air_g_per_s", "limit_cycle_s",
                  "l2_sigma", "objective"):
            assert math.isfinite(r[k]) and r[k] >= 0.0, k
    # The rows are the means of the runs of their rig.
    mine = [run for run in small.runs if run["rig"] == 0]
    du = sum(run["metrics"]["valve"]["mean_abs_du"] for run in mine) / len(mine)
    assert rows[0]["mean_abs_du"] == pytest.approx(du, rel=1e-12)
    pd = pytest.importorskip("pandas")
    df = small.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.index) == [0, 1] and "at_limit_fraction" in df.columns


def test_results_equal_the_cli(small: pneu.CommissionResult, cli_small: Dict[str, Any]) -> None:
    mine = small.to_dict()
    theirs = dict(cli_small)
    # The command adds the simulated rig's name and noise seed.
    assert theirs.pop("rig") == "paper-like" and theirs.pop("seed") == 2
    # Wall time is the only number that differs.
    mine["tune"].pop("wall_s")
    theirs["tune"].pop("wall_s")
    assert mine["schema"] == "pneu.commission/1"
    assert_same(mine, theirs)
    assert mine["tune"]["weights"]["air"] == 0.05  # the commissioning default


@pytest.mark.parametrize("kw, field", [
    ({"widen": -1.0}, "widen"),
    ({"floor": 0.7}, "floor"),
    ({"floor": float("nan")}, "floor"),
    ({"draws": -1}, "draws"),
    ({"iterations": -3}, "iterations"),
    ({"family_seed": -1}, "family_seed"),
    ({"tune_seed": 2**64}, "tune_seed"),
    ({"aggregate": "median"}, "aggregate"),
    ({"weights": {"speed": 1.0}}, "weights"),
    ({"start": "fastest"}, "start"),
    ({"window": 0.5}, "window"),
])
def test_a_bad_option_names_the_field(kw: Dict[str, Any], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        pneu.commission(**kw)


def test_a_miswired_rig_is_refused() -> None:
    rig = pneu.Rig("paper-like", seed=2)

    def swapped() -> Dict[str, Any]:
        m = rig.measure()
        pa, pb = m.pa.copy(), m.pb.copy()
        pa[0], pb[0] = pb[0], pa[0]
        return {"x": m.x, "xdot": m.xdot, "pa": pa, "pb": pb, "p_supply": m.p_supply}

    with pytest.raises(pneu.PlumbingError) as e:
        pneu.commission(measure=swapped, apply=rig.step, iterations=1, draws=0)
    msg, axis, fault = e.value.args
    assert (axis, fault) == (0, "swapped_tubes") and "axis 1" in msg


def test_verify_false_skips_the_run_on_the_rig() -> None:
    r = pneu.commission(seed=2, verify=False, **SMALL)
    assert not r.to_dict()["governed"]["start_kept"]  # step 5 would have run
    assert r.verification is None
    assert "== verification on the rig" not in r.report
    assert r.to_dict()["verification"] is None
