"""The tuner's runs elsewhere: `evaluate=` of pneu.tune / pneu.commission
and pneu.cluster.tune / commission on a Dask cluster give the numbers of
the in-process tuner, bit for bit."""

from __future__ import annotations

from typing import Any, Dict, List

import pytest
from _same import assert_same

import pneu
from pneu import _pneu

#: A tiny search: one scenario, two gains, two iterations, a family rig with
#: a slower valve and one period of delay (so the runs differ by rig).
TINY: Dict[str, Any] = {
    "rig": "paper-like",
    "scenarios": ["sine-0.25"],
    "iterations": 2,
    "params": ["k_r", "lambda"],
    "family": [(pneu.RigConfig("paper-like", valve_frequency=[110.0, 130.0]), 1)],
    "aggregate": "worst",
}


def same_tune(a: Dict[str, Any], b: Dict[str, Any]) -> None:
    a, b = dict(a), dict(b)
    a.pop("wall_s")
    b.pop("wall_s")
    assert_same(a, b)


@pytest.fixture(scope="module")
def here() -> Dict[str, Any]:
    return pneu.tune(**TINY)


def test_an_evaluate_callable_gives_the_same_search(here: Dict[str, Any]) -> None:
    batches: List[int] = []

    def evaluate(runs: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
        batches.append(len(runs))
        return [_pneu._tune_run(r) for r in runs]

    there = pneu.tune(**TINY, evaluate=evaluate)
    same_tune(here, there)
    # One batch per evaluation plus the start's and the final check; each
    # has every rig x scenario x noise seed.
    assert len(batches) == there["evaluations"] + 2
    assert set(batches) == {2}


def test_an_evaluate_error_is_raised() -> None:
    class Gone(Exception):
        pass

    def broken(runs: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
        raise Gone("cluster gone")

    with pytest.raises(Gone, match="cluster gone"):
        pneu.tune(**TINY, evaluate=broken)
    with pytest.raises(ValueError, match="1 results for 2 runs"):
        pneu.tune(**TINY, evaluate=lambda runs: [_pneu._tune_run(runs[0])])
    with pytest.raises(TypeError, match="evaluate"):
        pneu.tune(**TINY, evaluate=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="run"):
        _pneu._tune_run({"rig_index": 0})


def test_cluster_tune_equals_tune(here: Dict[str, Any]) -> None:
    distributed = pytest.importorskip("dask.distributed")
    import pneu.cluster

    # Worker processes: every run pickled to a worker and its metrics back.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        there = pneu.cluster.tune(client, **TINY)
    same_tune(here, there)


def test_cluster_commission_equals_commission() -> None:
    distributed = pytest.importorskip("dask.distributed")
    import pneu.cluster

    kw: Dict[str, Any] = {"seed": 2, "draws": 1, "iterations": 1}
    a = pneu.commission(**kw).to_dict()
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2,
                            dashboard_address=None) as client:
        b = pneu.cluster.commission(client, **kw).to_dict()
    a["tune"].pop("wall_s")
    b["tune"].pop("wall_s")
    assert_same(a, b)
