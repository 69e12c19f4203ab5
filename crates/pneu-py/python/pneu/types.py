"""Names and dict shapes of the pneu API, for type checkers.

``Literal`` types of the accepted names (scenarios, controllers, rigs,
guard settings, configuration presets) and ``TypedDict`` s of the dicts the
API returns (``RunResult.metrics()``, ``Controller.diagnostics``,
``Controller.estimates``, ``CommissionResult.family`` and ``.predicted``). They exist at run time too, so they can be
imported::

    from pneu.types import Metrics, ScenarioName

    def l2(res: pneu.RunResult) -> float:
        m: Metrics = res.metrics()
        return m["l2_sigma"]

The TypedDicts whose keys depend on the run or the controller are
``total=False``: a diverged run's ``metrics()`` and the ``diagnostics``
before the first step are empty dicts, and the PID's diagnostics have other
keys than DIARC's.
"""

from __future__ import annotations

from typing import Any, Dict, List, Literal, Optional, Tuple, TypedDict

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: The scenario presets (``pneu.scenarios()``).
ScenarioName = Literal["sine-0.25", "sine-0.5", "smooth-step", "multisine", "disturbance"]
#: The controller names (``pneu.CONTROLLERS``).
ControllerName = Literal[
    "diarc", "diarc-tuned", "diarc-tuned-harsh", "diarc-robust", "diarc-uncoupled", "pid",
    "diarc-extended"
]
#: The rig presets (``pneu.RIG_PRESETS``).
RigName = Literal["paper-like", "ideal", "harsh"]
#: The sensor-fault guard settings (``simulate(guard=...)``).
GuardName = Literal["off", "on", "position-only"]
#: The robustness-map configurations (``pneu.MAP_CONFIGS``).
MapConfigName = Literal["faithful", "tuned", "tuned-harsh"]
#: The presets of ``DiarcConfig(preset)``.
DiarcPreset = Literal[
    "paper", "faithful", "uncoupled", "tuned", "tuned-harsh", "robust", "extended", "diarc",
    "diarc-uncoupled", "diarc-extended", "diarc-robust",
]
#: The presets of ``PidConfig(preset)``.
PidPreset = Literal["tuned", "pid", "uncoupled"]


class EndOfDwell(TypedDict):
    """``metrics()["end_of_dwell"]``: point-to-point scenarios."""

    per_dwell_mm: List[float]
    max_mm: float


class LoadPhase(TypedDict):
    """``metrics()["load_phase"]``: scenarios with a load step."""

    l2_sigma_mm: float
    max_sigma_mm: float
    recovery_s: List[Optional[float]]
    back_in_band_s: List[Optional[float]]


class ValveActivity(TypedDict):
    """``metrics()["valve"]``."""

    at_limit_fraction: float
    mean_abs_du: float
    air_g_per_s: float


class GuardSummary(TypedDict):
    """``metrics()["guard"]``: runs with the sensor-fault guard."""

    detections: int
    transitions: int
    final_mode: str
    first_detection_s: Optional[float]
    stop: Optional[str]


class Metrics(TypedDict, total=False):
    """``RunResult.metrics()`` (mm unless named otherwise, over t >=
    settle_s); empty for a diverged run; ``guard`` only with a guard."""

    settle_s: float
    l2_e: List[float]
    max_e: List[float]
    l2_sigma: float
    max_sigma: float
    l2_sigma_pairs: List[float]
    max_sigma_pairs: List[float]
    end_of_dwell: Optional[EndOfDwell]
    load_phase: Optional[LoadPhase]
    valve: ValveActivity
    limit_cycle_s: float
    limit_cycle_hz: float
    guard: GuardSummary


class MeasurementFault(TypedDict):
    """``diagnostics["measurement_fault"]``: what a measurement fault names."""

    axis: int
    signal: str
    kind: str


class Diagnostics(TypedDict, total=False):
    """``Controller.diagnostics``: the last step (one value per axis;
    theta1 and theta1_rate 2 x 3). Empty before the first step. DIARC has
    every key but the PID's terms; the PID has e, sigma, p, i, d,
    feedforward, coupling, pressure and fault."""

    e: FloatArray
    sigma: FloatArray
    e_c: FloatArray
    e_c_dot: FloatArray
    r: FloatArray
    z: FloatArray
    p_ld: FloatArray
    e_p: FloatArray
    q_ld: FloatArray
    pdot_ldc: FloatArray
    xddot_hat: FloatArray
    valve_area: FloatArray
    u_unclamped: FloatArray
    theta1: FloatArray
    theta2: FloatArray
    theta1_rate: FloatArray
    dc1: FloatArray
    dc1_rate: FloatArray
    dc2: FloatArray
    dc2_rate: FloatArray
    temperature_a: FloatArray
    temperature_b: FloatArray
    f_p: FloatArray
    p_ld_terms: Dict[str, FloatArray]
    q_ld_terms: Dict[str, FloatArray]
    valve_direction: List[str]
    eps1: FloatArray
    eps2: FloatArray
    fault: Optional[str]
    fault_code: int
    measurement_fault: Optional[MeasurementFault]
    # The PID's terms, V.
    p: FloatArray
    i: FloatArray
    d: FloatArray
    feedforward: FloatArray
    coupling: FloatArray
    pressure: FloatArray


class Estimates(TypedDict):
    """``Controller.estimates`` (DIARC): theta1 2 x 3, the rest one per axis."""

    theta1: FloatArray
    theta2: FloatArray
    dc1: FloatArray
    dc2: FloatArray
    z: FloatArray
    theta1_rate: FloatArray
    last_command: FloatArray


class AxisSpread(TypedDict):
    """``CommissionResult.family["axes"][i]``: relative half widths of the
    family around the identified axis."""

    valve_frequency: float
    valve_damping: float
    valve_gain: float
    mass: float
    coulomb: float
    stiction: float


class CommissionFamily(TypedDict):
    """``CommissionResult.family``: the rigs the gains were tuned for
    (``centre`` is a ``pneu.RigConfig``)."""

    centre: Any
    axes: List[AxisSpread]
    supply: float
    delay: Tuple[int, int]
    description: str


class PredictedRig(TypedDict):
    """``CommissionResult.predicted[k]``: the commissioned configuration on
    rig k of the family (0: the identified rig), means over its completed
    runs (max_sigma: the largest), mm, V, g/s, s."""

    rig: int
    delay: int
    objective: float
    runs: int
    completed: int
    l2_e: float
    l2_sigma: float
    max_sigma: float
    at_limit_fraction: float
    mean_abs_du: float
    air_g_per_s: float
    limit_cycle_s: float


__all__ = [
    "AxisSpread",
    "CommissionFamily",
    "ControllerName",
    "DiarcPreset",
    "Diagnostics",
    "EndOfDwell",
    "Estimates",
    "GuardName",
    "GuardSummary",
    "LoadPhase",
    "MapConfigName",
    "MeasurementFault",
    "Metrics",
    "PidPreset",
    "PredictedRig",
    "RigName",
    "ScenarioName",
    "ValveActivity",
]
