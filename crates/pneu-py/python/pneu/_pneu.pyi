# Hand-kept type stubs of the native module `pneu._pneu` (crates/pneu-py/src).
# Keep in step with the Rust code: tests/test_stubs.py checks that every
# public name here exists at run time and vice versa.

from os import PathLike
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
#: A float per axis: one float (used for both axes) or a sequence of two.
Axes = Union[float, Sequence[float], npt.ArrayLike]
#: Three floats (theta1's per-parameter settings) or one for all three.
Three = Union[float, Sequence[float], npt.ArrayLike]
#: (x, xdot, xddot, xdddot), a float (hold at x) or a dict with those keys.
ReferenceLike = Union[Tuple[float, float, float, float], Sequence[float], float, Mapping[str, float]]
#: A Measurement, a dict or an object with x, xdot, pa, pb (and optionally p_supply).
MeasurementLike = Union["Measurement", Mapping[str, Any], Any]
ControllerLike = Union[str, "DiarcConfig", "PidConfig", "ExtendedConfig", "Controller"]
RigLike = Union[str, "RigConfig"]
LoadLike = Union[Tuple[int, float, float, float], Mapping[str, float], bool, None]
ReferenceSpec = Union[
    str,
    "Scenario",
    "Trajectory",
    Callable[[float], Sequence[float]],
    npt.ArrayLike,
    Mapping[str, npt.ArrayLike],
]

CONTROLLERS: List[str]
#: The robustness-map configurations: "faithful", "tuned", "tuned-harsh".
MAP_CONFIGS: List[str]
RIG_PRESETS: List[str]
RUST_VERSION: str

class ConfigSection:
    """A section of a configuration (``cfg.theta1``, ``cfg.model``, ...);
    attribute reads and writes go to the configuration it came from."""

    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any) -> None: ...
    def to_dict(self) -> Dict[str, Any]: ...

class _Config:
    @property
    def editable(self) -> bool: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def update(self, **fields: Any) -> None: ...
    def copy(self: Any) -> Any: ...
    def validate(self) -> None: ...
    @staticmethod
    def fields() -> Dict[str, str]: ...
    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any) -> None: ...
    def _get(self, name: str) -> Any: ...
    def _set(self, name: str, value: Any) -> None: ...
    def _section_dict(self, section: str) -> Dict[str, Any]: ...
    def _section_repr(self, section: str) -> str: ...

class _EstimatorSection(ConfigSection):
    gamma0: Any
    forgetting: float
    normalization: float
    rate_limit: Any
    covariance_bound: float
    theta_min: Any
    theta_max: Any
    theta0: Any

class _FilterSection(ConfigSection):
    pole: float
    natural_frequency: float
    damping: float

class _ModelSection(ConfigSection):
    mass: float  # DiarcConfig only
    area: float
    bore: float
    stroke: float
    dead_volume_a: float
    dead_volume_b: float
    heat_transfer: float
    supply_pressure: float
    polytropic_exponent: float
    gamma: float
    r: float
    t_supply: float
    p_exhaust: float
    critical_ratio: float
    laminar_ratio: float
    valve_centre: float
    valve_command_min: float
    valve_command_max: float
    valve_table: Tuple[FloatArray, FloatArray]

class _FaultPolicySection(ConfigSection):
    resume: str  # "automatic" or "rearm"
    safe_command: FloatArray

class _AntiWindupSection(ConfigSection):
    enabled: bool
    stall_velocity: float
    stall_error: float
    stall_force: float
    z_max: FloatArray

class _SupervisorSection(ConfigSection):
    enabled: bool
    hold_above: float
    release_below: float
    release_ramp: float

class _LimitsSection(ConfigSection):
    position_margin: float
    velocity_max: float
    pressure_min: float
    pressure_max_ratio: float
    supply_min: float

class DiarcConfig(_Config):
    """The DIARC controller's gains and parameters (docs/model.md §7), paper defaults.
    Per-axis fields read as read-only arrays of 2 and accept one float or
    two; every change is validated (ValueError naming the field)."""

    beta: FloatArray
    lambda_: FloatArray
    k_sigma: FloatArray
    k_p: FloatArray
    k_q: FloatArray
    h1: FloatArray
    eta1: FloatArray
    h2: FloatArray
    eta2: FloatArray
    gamma_c1: FloatArray
    dc1_max: FloatArray
    gamma_c2: FloatArray
    dc2_max: FloatArray
    ts: float
    fault_policy: _FaultPolicySection
    anti_windup: _AntiWindupSection
    supervisor: _SupervisorSection
    limits: _LimitsSection
    theta1: _EstimatorSection
    theta2: _EstimatorSection
    filter: _FilterSection
    model: _ModelSection
    def __init__(self, preset: str = "paper", **fields: Any) -> None: ...
    @staticmethod
    def paper() -> DiarcConfig: ...
    def uncoupled(self) -> DiarcConfig: ...
    def with_ts(self, ts: float) -> DiarcConfig: ...
    def replace(self, **fields: Any) -> DiarcConfig: ...
    def copy(self) -> DiarcConfig: ...

class PidConfig(_Config):
    """Gains of the PID + feed-forward + cross-coupled PI baseline."""

    kp: FloatArray
    ki: FloatArray
    kd: FloatArray
    kv: FloatArray
    ka: FloatArray
    kc: FloatArray
    kci: FloatArray
    kpl: FloatArray
    integral_limit: FloatArray
    overlap: float
    overlap_width: float
    ts: float
    valve_centre: float
    valve_command_min: float
    valve_command_max: float
    def __init__(self, preset: str = "tuned", **fields: Any) -> None: ...
    @staticmethod
    def tuned() -> PidConfig: ...
    def uncoupled(self) -> PidConfig: ...
    def replace(self, **fields: Any) -> PidConfig: ...
    def copy(self) -> PidConfig: ...

class _BreakawaySection(ConfigSection):
    enabled: bool
    start_preload: float
    rest_preload: float
    moving_speed: float
    stuck_speed: float
    stuck_periods: float
    force_time: float

class ExtendedConfig(_Config):
    """The extended controller (diarc::extended): the inner law plus
    integral action, breakaway preloads and a second law instance for
    moves from rest; paper-like defaults. Every change is validated
    (ValueError naming the field)."""

    #: "measured" (the paper) or "desired" (desired compensation).
    compensation_velocity: str
    #: Speed below which the theta1 estimator holds, m/s (the paper: 0).
    estimation_min_speed: float
    k_i: FloatArray
    k_i_rest: FloatArray
    shift_max: FloatArray
    hold_band: float
    hold_release: float
    release_on_start: bool
    move_state: bool
    breakaway: _BreakawaySection
    def __init__(self, inner: Optional[DiarcConfig] = None, **fields: Any) -> None: ...
    @staticmethod
    def paper() -> ExtendedConfig: ...
    @property
    def inner(self) -> DiarcConfig: ...
    def with_inner(self, inner: DiarcConfig) -> ExtendedConfig: ...
    def replace(self, **fields: Any) -> ExtendedConfig: ...
    def copy(self) -> ExtendedConfig: ...

class RigConfig(_Config):
    """The simulated rig: true parameters per axis, sensors, physics."""

    mass: FloatArray
    viscous: FloatArray
    coulomb: FloatArray
    stiction: FloatArray
    stribeck_velocity: FloatArray
    valve_gain: FloatArray
    valve_frequency: FloatArray
    valve_damping: FloatArray
    initial_position: FloatArray
    friction: Tuple[str, str]
    spool_dynamics: Tuple[bool, bool]
    position_resolution: float
    position_noise: float
    velocity_noise: float
    pressure_noise: float
    supply_noise: float
    thermodynamics: str
    valve_leakage: bool
    #: True supply pressure p_s, Pa absolute (= model.supply_pressure).
    supply_pressure: float
    ts: float
    max_substep: float
    model: _ModelSection
    @property
    def half_stroke(self) -> float: ...
    def __init__(self, preset: str = "paper-like", **fields: Any) -> None: ...
    @staticmethod
    def paper_like() -> RigConfig: ...
    @staticmethod
    def ideal() -> RigConfig: ...
    @staticmethod
    def harsh() -> RigConfig: ...
    def replace(self, **fields: Any) -> RigConfig: ...
    def copy(self) -> RigConfig: ...

class Measurement:
    """Sensor values of one period (or the rig's true values)."""

    def __init__(
        self,
        x: Axes,
        xdot: Axes,
        pa: Axes,
        pb: Axes,
        p_supply: Optional[float] = None,
    ) -> None: ...
    @property
    def x(self) -> FloatArray: ...
    @property
    def xdot(self) -> FloatArray: ...
    @property
    def pa(self) -> FloatArray: ...
    @property
    def pb(self) -> FloatArray: ...
    @property
    def p_supply(self) -> float: ...
    def to_dict(self) -> Dict[str, Union[FloatArray, float]]: ...

class Rig:
    """The simulated two-axis rig (docs/model.md §2.7)."""

    def __init__(
        self,
        config: Optional[RigLike] = None,
        seed: Optional[int] = None,
        ts: Optional[float] = None,
        **fields: Any,
    ) -> None: ...
    def step(self, u: Axes) -> None: ...
    def measure(self) -> Measurement: ...
    def truth(self) -> Measurement: ...
    def reset(self) -> None: ...
    load_force: FloatArray
    def set_truth(self, **fields: Any) -> None: ...
    def set_blocked(self, axis: int, blocked: bool) -> None: ...
    def set_axis_at_rest(self, axis: int, x: float, pa: float, pb: float) -> None: ...
    def axis(self, axis: int) -> Dict[str, Union[float, bool]]: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def ts(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def air_consumed(self) -> float: ...
    @property
    def half_stroke(self) -> float: ...
    @property
    def leakage_equilibrium_pressure(self) -> float: ...
    @property
    def config(self) -> RigConfig: ...

class Controller:
    """DIARC (or the PID baseline): one ``step`` per sample period."""

    def __init__(
        self,
        kind: Optional[Union[str, DiarcConfig, PidConfig, ExtendedConfig, Controller]] = None,
        ts: Optional[float] = None,
    ) -> None: ...
    def step(self, measurement: MeasurementLike, reference: ReferenceLike) -> FloatArray: ...
    def rearm(self) -> None: ...
    def reset(self) -> None: ...
    @property
    def diagnostics(self) -> Optional[Dict[str, Any]]: ...
    @property
    def estimates(self) -> Optional[Dict[str, FloatArray]]: ...
    @property
    def kind(self) -> str: ...
    @property
    def law(self) -> str: ...
    @property
    def preset(self) -> Optional[str]: ...
    @property
    def config(self) -> Union[DiarcConfig, PidConfig, ExtendedConfig]: ...
    @property
    def ts(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def command_range(self) -> FloatArray: ...

class Trajectory:
    """A reference x_d(t) with analytic derivatives, evaluated in Rust."""

    @staticmethod
    def sine(amplitude: float, frequency_hz: float, phase: float = 0.0, offset: float = 0.0) -> Trajectory: ...
    @staticmethod
    def multisine(components: Sequence[Union[Trajectory, Sequence[float], Mapping[str, float]]]) -> Trajectory: ...
    @staticmethod
    def smooth_move(start: float, end: float, v_max: float, a_max: float) -> Trajectory: ...
    @staticmethod
    def smooth_steps(
        start: Optional[float] = None,
        high: Optional[float] = None,
        low: Optional[float] = None,
        v_max: Optional[float] = None,
        a_max: Optional[float] = None,
        dwell: Optional[float] = None,
    ) -> Trajectory: ...
    @staticmethod
    def constant(x: float) -> Trajectory: ...
    @staticmethod
    def samples(
        x: npt.ArrayLike,
        xdot: Optional[npt.ArrayLike] = None,
        xddot: Optional[npt.ArrayLike] = None,
        xdddot: Optional[npt.ArrayLike] = None,
        ts: float = 1e-3,
    ) -> Trajectory: ...
    def offset(self, dx: float) -> Trajectory: ...
    def delayed(self, delay: float) -> Trajectory: ...
    def hold_after(self, duration: float) -> Trajectory: ...
    def at(self, t: Union[float, npt.ArrayLike]) -> Any: ...
    def __call__(self, t: Union[float, npt.ArrayLike]) -> Any: ...

class Scenario:
    """A scenario as data: reference, duration, settle, loads, rig-truth
    changes, measurement delay, sensor faults, noise seed (the CLI's
    scenario files)."""

    def __init__(self, name: str) -> None: ...
    @staticmethod
    def build(name: str, reference: Union[Trajectory, str], duration: float, **fields: Any) -> Scenario: ...
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> Scenario: ...
    @staticmethod
    def from_json(text: str) -> Scenario: ...
    @staticmethod
    def from_toml(text: str) -> Scenario: ...
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Scenario: ...
    def save(self, path: Union[str, PathLike[str]]) -> None: ...
    def to_json(self) -> str: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def replace(self, **fields: Any) -> Scenario: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def settle(self) -> float: ...
    @property
    def reference(self) -> Trajectory: ...
    @property
    def load(self) -> Optional[Dict[str, float]]: ...
    @property
    def loads(self) -> List[Dict[str, float]]: ...
    @property
    def truth(self) -> List[Dict[str, Any]]: ...
    @property
    def delay(self) -> Dict[str, int]: ...
    @property
    def faults(self) -> List[Dict[str, Any]]: ...
    @property
    def seed(self) -> Optional[int]: ...
    @property
    def paper(self) -> Dict[str, Any]: ...
    def load_at(self, t: float, axes: int = 2) -> FloatArray: ...

class RunResult:
    """One closed-loop run: signals (NumPy, fresh copies), outcome, metrics."""

    @property
    def t(self) -> FloatArray: ...
    @property
    def x_d(self) -> FloatArray: ...
    @property
    def xdot_d(self) -> FloatArray: ...
    @property
    def x(self) -> FloatArray: ...
    @property
    def xdot(self) -> FloatArray: ...
    @property
    def pa(self) -> FloatArray: ...
    @property
    def pb(self) -> FloatArray: ...
    @property
    def u(self) -> FloatArray: ...
    @property
    def e(self) -> FloatArray: ...
    @property
    def sigma(self) -> FloatArray: ...
    @property
    def x_measured(self) -> FloatArray: ...
    @property
    def xdot_measured(self) -> FloatArray: ...
    @property
    def pa_measured(self) -> FloatArray: ...
    @property
    def pb_measured(self) -> FloatArray: ...
    @property
    def theta1(self) -> FloatArray: ...
    @property
    def theta2(self) -> FloatArray: ...
    @property
    def dc1(self) -> FloatArray: ...
    @property
    def dc2(self) -> FloatArray: ...
    @property
    def load(self) -> FloatArray: ...
    @property
    def air(self) -> FloatArray: ...
    @property
    def fault(self) -> npt.NDArray[np.uint32]: ...
    @property
    def guard_mode(self) -> npt.NDArray[np.uint8]: ...
    def metrics(self) -> Optional[Dict[str, Any]]: ...
    @property
    def outcome(self) -> Dict[str, Any]: ...
    @property
    def completed(self) -> bool: ...
    @property
    def scenario(self) -> str: ...
    @property
    def scenario_spec(self) -> Scenario: ...
    @property
    def axes(self) -> int: ...
    @property
    def controller(self) -> str: ...
    @property
    def rig(self) -> str: ...
    @property
    def ts(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def settle(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def load_step(self) -> Optional[Dict[str, float]]: ...
    @property
    def paper(self) -> Optional[Dict[str, Any]]: ...
    def to_json(self) -> Dict[str, Any]: ...
    def to_csv(self, path: Union[str, PathLike[str]]) -> None: ...
    def __len__(self) -> int: ...

def simulate(
    reference: ReferenceSpec,
    controller: Optional[ControllerLike] = None,
    rig: Optional[RigLike] = None,
    *,
    duration: Optional[float] = None,
    ts: Optional[float] = None,
    seed: Optional[int] = None,
    settle: Optional[float] = None,
    load: LoadLike = None,
    axes: int = 2,
    guard: Optional[str] = None,
) -> RunResult: ...
def run_suite(
    scenarios: Optional[Sequence[Union[str, Scenario]]] = None,
    controllers: Optional[Sequence[str]] = None,
    rig: str = "paper-like",
    *,
    ts: float = 1e-3,
    seed: Optional[int] = None,
    settle: Optional[float] = None,
    axes: int = 2,
) -> List[RunResult]: ...
def load_controller_config(path: Union[str, PathLike[str]]) -> Union[DiarcConfig, PidConfig, ExtendedConfig]: ...
def save_controller_config(
    config: ControllerLike, path: Union[str, PathLike[str]], name: Optional[str] = None
) -> None: ...
def scenarios() -> List[str]: ...
def paper_figures(name: str) -> Dict[str, Any]: ...
def tune(
    rig: str = "paper-like",
    scenarios: Optional[Sequence[str]] = None,
    seed: int = 1,
    iterations: int = 80,
    weights: Union[None, str, Sequence[float], Mapping[str, float]] = None,
    *,
    noise_seeds: Optional[Sequence[int]] = None,
    params: Optional[Sequence[str]] = None,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
) -> Dict[str, Any]:
    """Tune the DIARC gains (pneu::tune::tune, GIL released). Keys:
    objective, start_objective, gains, config (DiarcConfig), rust_code,
    command, evaluations, iterations, seed, history, termination, wall_s,
    weights, runs, rig. progress: True (tqdm bar, or lines on stderr
    without tqdm) or a callable (done, total) over the iterations, called
    on the calling thread. Ctrl-C raises KeyboardInterrupt within about
    one closed-loop run."""
    ...

def robustness_map(
    frequencies: Optional[Sequence[float]] = None,
    friction_scales: Optional[Sequence[float]] = None,
    configs: Optional[Sequence[str]] = None,
    scenario: str = "sine-0.25",
    seed: int = 1,
    *,
    ts: float = 1e-3,
    settle: float = 2.0,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
) -> Dict[str, Any]:
    """Robustness maps (pneu::maps::robustness_map, GIL released; progress
    and Ctrl-C as in tune, progress over the cells): keys
    scenario, seed, ts, settle, frequencies, friction_scales, configs, maps
    (config -> {l2_sigma, max_sigma, l2_e, at_limit, mean_abs_du,
    air_g_per_s: 2-D float arrays [friction, frequency], NaN where
    diverged; completed: 2-D bool array})."""
    ...
