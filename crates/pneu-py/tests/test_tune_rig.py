"""pneu.tune on any two-axis rig (a RigConfig), not only the presets."""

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
