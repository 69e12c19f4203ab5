"""pneu.tune, pneu.robustness_map, pneu.plot.robustness_maps,
`python -m pneu maps` and pneu.cluster.map_sweep (Dask)."""

from __future__ import annotations

import math
import struct
import subprocess
import sys

import numpy as np
import pytest

import pneu

FREQS = [100.0, 150.0]
SCALES = [1.0, 2.0]


@pytest.fixture(scope="module")
def small_map():
    return pneu.robustness_map(FREQS, SCALES, ["faithful", "tuned-harsh"])


# --- tune --------------------------------------------------------------------

def test_tune_cheap_run():
    rep = pneu.tune(rig="harsh", scenarios=["sine-0.25"], seed=1, iterations=3)
    assert math.isfinite(rep["objective"])
    assert rep["objective"] <= rep["start_objective"]
    assert rep["evaluations"] > 0 and rep["iterations"] == 3
    assert set(rep["gains"]) == {"k_r", "k_r_ratio", "k_pl", "lambda", "k_sigma", "beta",
                                 "gamma_c1", "dc1_max", "af_max", "fl_max"}
    assert "pub fn" in rep["rust_code"] and "cfg.lambda" in rep["rust_code"]
    assert rep["command"].startswith("pneu tune --rig harsh --scenario sine-0.25")
    assert len(rep["history"]) == 3
    cfg = rep["config"]
    assert isinstance(cfg, pneu.DiarcConfig)
    cfg.validate()
    assert cfg.lambda_[0] == pytest.approx(rep["gains"]["lambda"])
    # The configuration drives a controller and a run; the run of the tuner's
    # objective is the same run.
    pneu.Controller(cfg)
    r = pneu.simulate("sine-0.25", controller=cfg, rig="harsh", seed=1)
    assert r.completed
    assert r.metrics()["l2_sigma"] == rep["runs"][0]["metrics"]["l2_sigma"]


def test_tune_is_deterministic_and_takes_weights():
    a = pneu.tune("paper-like", ["sine-0.25"], seed=3, iterations=1,
                  weights={"valve": 1.0}, params=["lambda", "k_sigma"])
    b = pneu.tune("paper-like", ["sine-0.25"], seed=3, iterations=1,
                  weights="1,1,1,0.01", params=["lambda", "k_sigma"])
    assert set(a["gains"]) == {"lambda", "k_sigma"}
    assert a["objective"] == b["objective"] and a["gains"] == b["gains"]
    assert a["weights"]["valve"] == 1.0


@pytest.mark.parametrize("kw, exc", [
    ({"rig": "nope"}, ValueError),
    ({"scenarios": ["nope"]}, ValueError),
    ({"scenarios": []}, ValueError),
    ({"weights": {"bogus": 1.0}}, ValueError),
    ({"weights": [1, 2]}, ValueError),
    ({"params": ["nope"]}, ValueError),
])
def test_tune_errors(kw, exc):
    with pytest.raises(exc):
        pneu.tune(iterations=1, **kw)


# --- robustness_map ----------------------------------------------------------

def test_robustness_map_structure(small_map):
    r = small_map
    assert r["scenario"] == "sine-0.25" and r["seed"] == 1
    np.testing.assert_array_equal(r["frequencies"], FREQS)
    np.testing.assert_array_equal(r["friction_scales"], SCALES)
    assert r["configs"] == ["faithful", "tuned-harsh"]
    for c in r["configs"]:
        m = r["maps"][c]
        for k in ("l2_sigma", "max_sigma", "l2_e", "at_limit", "mean_abs_du", "air_g_per_s"):
            assert m[k].shape == (2, 2) and m[k].dtype == np.float64, k
        assert m["completed"].dtype == bool and m["completed"].all()
        assert np.isfinite(m["l2_sigma"]).all()
        assert ((m["at_limit"] >= 0) & (m["at_limit"] <= 1)).all()
    # The faithful gains run the valve at a limit almost always (docs/model.md §7).
    assert r["maps"]["faithful"]["at_limit"].min() > 0.9


def test_robustness_map_cell_is_simulate_on_that_rig(small_map):
    rig = pneu.RigConfig.paper_like()
    rig = rig.replace(valve_frequency=[150.0, 150.0],
                      coulomb=[c * 2.0 for c in rig.coulomb],
                      stiction=[s * 2.0 for s in rig.stiction])
    m = pneu.simulate("sine-0.25", controller=pneu.DiarcConfig("tuned-harsh"), rig=rig,
                      seed=1).metrics()
    cell = small_map["maps"]["tuned-harsh"]
    assert m["l2_sigma"] == cell["l2_sigma"][1, 1]
    assert m["valve"]["at_limit_fraction"] == cell["at_limit"][1, 1]


def test_robustness_map_defaults_and_errors():
    assert pneu.MAP_CONFIGS == ["faithful", "tuned", "tuned-harsh"]
    with pytest.raises(ValueError):
        pneu.robustness_map([0.0], [1.0], ["tuned"])
    with pytest.raises(ValueError):
        pneu.robustness_map([100.0], [-1.0], ["tuned"])
    with pytest.raises(ValueError):
        pneu.robustness_map([100.0], [1.0], ["nope"])
    with pytest.raises(ValueError):
        pneu.robustness_map([], [1.0], ["tuned"])
    with pytest.raises(ValueError):
        pneu.robustness_map([100.0], [1.0], ["tuned"], scenario="nope")


# --- plots -------------------------------------------------------------------

def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_plot_robustness_maps(small_map, tmp_path):
    pytest.importorskip("matplotlib")
    import pneu.plot

    written = pneu.plot.robustness_maps(small_map, tmp_path)
    assert set(written) == {"l2_sigma_faithful.png", "l2_sigma_tuned_harsh.png",
                            "at_limit_faithful.png", "at_limit_tuned_harsh.png"}
    for path in written.values():
        w, h = _png_size(path)
        assert w > 200 and h > 150
    fig = pneu.plot.robustness_map_figure(small_map, "faithful", "at_limit")
    ax = fig.axes[0]
    assert "Hz" in ax.get_xlabel() and "friction" in ax.get_ylabel()
    assert len(fig.axes) == 2  # the colour bar


def test_cli_maps_plots(tmp_path):
    pytest.importorskip("matplotlib")
    out = subprocess.run(
        [sys.executable, "-m", "pneu", "maps", "--plots", str(tmp_path),
         "--config", "tuned", "--hz", "150", "--friction", "1"],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr
    assert "L2[sigma]" in out.stdout and "tuned" in out.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["at_limit_tuned.png",
                                                          "l2_sigma_tuned.png"]


def test_cli_maps_json():
    out = subprocess.run(
        [sys.executable, "-m", "pneu", "maps", "--format", "json",
         "--config", "faithful", "--hz", "150", "--friction", "1"],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr
    import json

    doc = json.loads(out.stdout)
    ref = pneu.robustness_map([150.0], [1.0], ["faithful"])
    assert doc["maps"]["faithful"]["l2_sigma"] == ref["maps"]["faithful"]["l2_sigma"].tolist()


# --- cluster (Dask) ----------------------------------------------------------

def test_cluster_map_sweep_matches_robustness_map(small_map):
    distributed = pytest.importorskip("dask.distributed")
    import pneu.cluster

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        r = pneu.cluster.map_sweep(client, FREQS, SCALES, ["faithful", "tuned-harsh"])
    assert r["configs"] == small_map["configs"]
    np.testing.assert_array_equal(r["frequencies"], small_map["frequencies"])
    np.testing.assert_array_equal(r["friction_scales"], small_map["friction_scales"])
    # One task per cell running pneu.simulate on the cell's RigConfig: the
    # very runs of pneu::maps::robustness_map, so the numbers are identical.
    for c in small_map["configs"]:
        for k, grid in small_map["maps"][c].items():
            np.testing.assert_array_equal(r["maps"][c][k], grid, err_msg=f"{c} {k}")


def test_cluster_map_sweep_errors():
    pytest.importorskip("dask.distributed")
    import pneu.cluster

    with pytest.raises(ValueError):
        pneu.cluster.map_sweep(None, [100.0], [1.0], ["nope"])
    with pytest.raises(ValueError):
        pneu.cluster.map_sweep(None, [-5.0], [1.0], ["tuned"])
