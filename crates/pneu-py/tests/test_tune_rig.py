"""pneu.tune on any two-axis rig (a RigConfig), not only the presets."""

import pytest

import pneu


def test_tune_takes_a_rig_config() -> None:
    kw = dict(scenarios=["sine-0.25"], iterations=2, params=["lambda"])
    preset = pneu.tune(rig="harsh", **kw)
    same = pneu.tune(rig=pneu.RigConfig("harsh"), **kw)
    slow = pneu.tune(rig=pneu.RigConfig("harsh", valve_frequency=[80.0, 80.0]), **kw)
    # The harsh preset as a RigConfig tunes exactly like the preset name.
    assert same["objective"] == preset["objective"]
    assert same["start_objective"] == preset["start_objective"]
    assert same["rig"] == "custom" and preset["rig"] == "harsh"
    # An 80 Hz valve is another rig: another objective.
    assert slow["start_objective"] != same["start_objective"]
    # The default is the paper-like rig.
    assert pneu.tune(**kw)["rig"] == "paper-like"


def test_tune_over_a_family_of_rigs() -> None:
    kw = dict(scenarios=["sine-0.25"], iterations=2, params=["lambda"])
    slow = pneu.RigConfig("paper-like", valve_frequency=[80.0, 80.0])
    alone = pneu.tune(**kw)
    worst = pneu.tune(family=[(slow, 1)], aggregate="worst", **kw)
    mean = pneu.tune(family=[slow], aggregate="mean", **kw)
    # The per-rig objectives, the nominal first; the aggregate combines them.
    assert len(worst["per_rig_objective"]) == 2
    assert worst["start_objective"] > alone["start_objective"]
    assert worst["objective"] == max(worst["per_rig_objective"])
    assert mean["aggregate"] == "mean" and worst["aggregate"] == "worst"
    assert sorted({r["rig"] for r in worst["runs"]}) == [0, 1]
    with pytest.raises(ValueError, match="cvar"):
        pneu.tune(family=[slow], aggregate="cvar:2", **kw)
    with pytest.raises(TypeError, match=r"family\[0\]"):
        pneu.tune(family=["not a rig"], **kw)  # type: ignore[list-item]


def test_tune_moves_the_extended_controllers_parameters() -> None:
    kw = dict(scenarios=["sine-0.25"], iterations=1, params=["k_sigma", "k_i"])
    ext = pneu.tune(extended=True, **kw)
    # The extended controller around the tuned gains, its k_i tuned.
    assert isinstance(ext["extension"], pneu.ExtendedConfig)
    assert set(ext["extension_gains"]) == {"k_i"}
    assert ext["extension"].k_i[0] == ext["extension_gains"]["k_i"]
    assert "--extended" in ext["command"]
    # The plain law has neither; an extension parameter alone is refused.
    plain = pneu.tune(scenarios=["sine-0.25"], iterations=1, params=["k_sigma"])
    assert plain["extension"] is None and plain["extension_gains"] is None
    assert plain["start_objective"] != ext["start_objective"]
    with pytest.raises(ValueError, match="k_i"):
        pneu.tune(**kw)
    with pytest.raises(ValueError, match="hold_band"):
        pneu.tune(scenarios=["sine-0.25"], iterations=1, params=["nonsense"])
