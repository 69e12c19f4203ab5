# Hand-kept type stubs of the native module `pneu._pneu` (crates/pneu-py/src).
# Keep in step with the Rust code: tests/test_stubs.py checks that every
# public name here exists at run time and vice versa.

from os import PathLike
from typing import (
    Any,
    Callable,
    Dict,
    List,
    Literal,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    Union,
    final,
)

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, disjoint_base

from .types import (
    CommissionFamily,
    ControllerName,
    Diagnostics,
    DiarcPreset,
    Estimates,
    GuardName,
    MapConfigName,
    Metrics,
    PidPreset,
    PredictedRig,
    RigName,
    ScenarioName,
)

FloatArray = npt.NDArray[np.float64]
#: A float per axis: one float (used for both axes) or a sequence of two.
Axes = Union[float, Sequence[float], npt.NDArray[Any]]
#: Three floats (theta1's per-parameter settings) or one for all three.
Three = Union[float, Sequence[float], npt.NDArray[Any]]
#: (x, xdot, xddot, xdddot), a float (hold at x) or a dict with those keys.
ReferenceLike = Union[Tuple[float, float, float, float], Sequence[float], float, Mapping[str, float]]
#: A Measurement, a dict or an object with x, xdot, pa, pb (and optionally p_supply).
MeasurementLike = Union[Measurement, Mapping[str, Any], Any]
ControllerLike = Union[ControllerName, DiarcConfig, PidConfig, ExtendedConfig, Controller]
RigLike = Union[RigName, RigConfig]
LoadLike = Union[Tuple[int, float, float, float], Mapping[str, float], bool, None]
ReferenceSpec = Union[
    ScenarioName,
    Scenario,
    Trajectory,
    Callable[[float], Sequence[float]],
    npt.ArrayLike,
    Mapping[str, npt.ArrayLike],
]

CONTROLLERS: List[ControllerName]
#: The robustness-map configurations: "faithful", "tuned", "tuned-harsh".
MAP_CONFIGS: List[MapConfigName]
RIG_PRESETS: List[RigName]
RUST_VERSION: str

@disjoint_base
class ConfigSection:
    """A section of a configuration (``cfg.theta1``, ``cfg.model``, ...);
    attribute reads and writes go to the configuration it came from."""

    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any, /) -> None: ...
    def to_dict(self) -> Dict[str, Any]: ...

class _Config:
    @property
    def editable(self) -> bool: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def update(self, **fields: Any) -> None: ...
    def copy(self: Any) -> Any: ...
    def __copy__(self) -> Self: ...
    def __deepcopy__(self, memo: Any, /) -> Self: ...
    def validate(self) -> None: ...
    @staticmethod
    def fields() -> Dict[str, str]: ...
    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any, /) -> None: ...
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
    @property
    def safe_command(self) -> FloatArray: ...
    @safe_command.setter
    def safe_command(self, value: Axes) -> None: ...

class _AntiWindupSection(ConfigSection):
    enabled: bool
    stall_velocity: float
    stall_error: float
    stall_force: float
    @property
    def z_max(self) -> FloatArray: ...
    @z_max.setter
    def z_max(self, value: Axes) -> None: ...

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

@final
class DiarcConfig(_Config):
    """The DIARC controller's gains and parameters (docs/model.md §7), paper defaults.
    Per-axis fields read as read-only arrays of 2 and accept one float or
    two; every change is validated (ValueError naming the field)."""

    @property
    def beta(self) -> FloatArray: ...
    @beta.setter
    def beta(self, value: Axes) -> None: ...
    @property
    def lambda_(self) -> FloatArray: ...
    @lambda_.setter
    def lambda_(self, value: Axes) -> None: ...
    @property
    def k_sigma(self) -> FloatArray: ...
    @k_sigma.setter
    def k_sigma(self, value: Axes) -> None: ...
    @property
    def k_p(self) -> FloatArray: ...
    @k_p.setter
    def k_p(self, value: Axes) -> None: ...
    @property
    def k_q(self) -> FloatArray: ...
    @k_q.setter
    def k_q(self, value: Axes) -> None: ...
    @property
    def h1(self) -> FloatArray: ...
    @h1.setter
    def h1(self, value: Axes) -> None: ...
    @property
    def eta1(self) -> FloatArray: ...
    @eta1.setter
    def eta1(self, value: Axes) -> None: ...
    @property
    def h2(self) -> FloatArray: ...
    @h2.setter
    def h2(self, value: Axes) -> None: ...
    @property
    def eta2(self) -> FloatArray: ...
    @eta2.setter
    def eta2(self, value: Axes) -> None: ...
    @property
    def gamma_c1(self) -> FloatArray: ...
    @gamma_c1.setter
    def gamma_c1(self, value: Axes) -> None: ...
    @property
    def dc1_max(self) -> FloatArray: ...
    @dc1_max.setter
    def dc1_max(self, value: Axes) -> None: ...
    @property
    def gamma_c2(self) -> FloatArray: ...
    @gamma_c2.setter
    def gamma_c2(self, value: Axes) -> None: ...
    @property
    def dc2_max(self) -> FloatArray: ...
    @dc2_max.setter
    def dc2_max(self, value: Axes) -> None: ...
    ts: float
    fault_policy: _FaultPolicySection
    anti_windup: _AntiWindupSection
    supervisor: _SupervisorSection
    limits: _LimitsSection
    theta1: _EstimatorSection
    theta2: _EstimatorSection
    filter: _FilterSection
    model: _ModelSection
    def __new__(cls, preset: DiarcPreset = "paper", **fields: Any) -> Self: ...
    @staticmethod
    def paper() -> DiarcConfig: ...
    def uncoupled(self) -> DiarcConfig: ...
    def with_ts(self, ts: float) -> DiarcConfig: ...
    def replace(self, **fields: Any) -> DiarcConfig: ...
    def copy(self) -> DiarcConfig: ...

@final
class PidConfig(_Config):
    """Gains of the PID + feed-forward + cross-coupled PI baseline."""

    @property
    def kp(self) -> FloatArray: ...
    @kp.setter
    def kp(self, value: Axes) -> None: ...
    @property
    def ki(self) -> FloatArray: ...
    @ki.setter
    def ki(self, value: Axes) -> None: ...
    @property
    def kd(self) -> FloatArray: ...
    @kd.setter
    def kd(self, value: Axes) -> None: ...
    @property
    def kv(self) -> FloatArray: ...
    @kv.setter
    def kv(self, value: Axes) -> None: ...
    @property
    def ka(self) -> FloatArray: ...
    @ka.setter
    def ka(self, value: Axes) -> None: ...
    @property
    def kc(self) -> FloatArray: ...
    @kc.setter
    def kc(self, value: Axes) -> None: ...
    @property
    def kci(self) -> FloatArray: ...
    @kci.setter
    def kci(self, value: Axes) -> None: ...
    @property
    def kpl(self) -> FloatArray: ...
    @kpl.setter
    def kpl(self, value: Axes) -> None: ...
    @property
    def integral_limit(self) -> FloatArray: ...
    @integral_limit.setter
    def integral_limit(self, value: Axes) -> None: ...
    overlap: float
    overlap_width: float
    ts: float
    valve_centre: float
    valve_command_min: float
    valve_command_max: float
    def __new__(cls, preset: PidPreset = "tuned", **fields: Any) -> Self: ...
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

class _GovernorSection(ConfigSection):
    enabled: bool
    window: float
    engage: float
    release: float
    min_scale: float
    down_rate: float
    up_rate: float
    min_reversal_rate: float
    fast_rate: bool
    sync_engage: float
    sync_min_scale: float

class _ReversalSection(ConfigSection):
    enabled: bool
    gain: float
    max_speed: float
    skip_while_governed: bool
    release_speed: float
    release_gain: float

class _SlipReleaseSection(ConfigSection):
    enabled: bool
    stuck_speed: float
    stuck_periods: float
    release_speed: float
    release_gain: float

@final
class ExtendedConfig(_Config):
    """The extended controller (diarc::extended): the inner law plus
    integral action, breakaway preloads and a second law instance for
    moves from rest; paper-like defaults. Every change is validated
    (ValueError naming the field)."""

    #: "measured" (the paper) or "desired" (desired compensation).
    compensation_velocity: str
    #: Speed below which the theta1 estimator holds, m/s (the paper: 0).
    estimation_min_speed: float
    #: Periods over which the axes' estimator updates are spread (a whole
    #: number 1-64; the paper: 1): axis i's estimators update on the
    #: periods n with n mod stride = i mod stride, each at stride * ts.
    estimation_stride: float
    @property
    def k_i(self) -> FloatArray: ...
    @k_i.setter
    def k_i(self, value: Axes) -> None: ...
    @property
    def k_i_rest(self) -> FloatArray: ...
    @k_i_rest.setter
    def k_i_rest(self, value: Axes) -> None: ...
    @property
    def shift_max(self) -> FloatArray: ...
    @shift_max.setter
    def shift_max(self, value: Axes) -> None: ...
    hold_band: float
    hold_release: float
    release_on_start: bool
    move_state: bool
    breakaway: _BreakawaySection
    governor: _GovernorSection
    #: dc1_hat reversed where the reference turns (diarc::extended section 7).
    reversal: _ReversalSection
    slip_release: _SlipReleaseSection
    def __new__(cls, inner: Optional[DiarcConfig] = None, **fields: Any) -> Self: ...
    @staticmethod
    def paper() -> ExtendedConfig: ...
    @staticmethod
    def robust() -> ExtendedConfig: ...
    @property
    def inner(self) -> DiarcConfig: ...
    def with_inner(self, inner: DiarcConfig) -> ExtendedConfig: ...
    def replace(self, **fields: Any) -> ExtendedConfig: ...
    def copy(self) -> ExtendedConfig: ...

@final
class RigConfig(_Config):
    """The simulated rig: true parameters per axis, sensors, physics."""

    @property
    def mass(self) -> FloatArray: ...
    @mass.setter
    def mass(self, value: Axes) -> None: ...
    @property
    def viscous(self) -> FloatArray: ...
    @viscous.setter
    def viscous(self, value: Axes) -> None: ...
    @property
    def coulomb(self) -> FloatArray: ...
    @coulomb.setter
    def coulomb(self, value: Axes) -> None: ...
    @property
    def stiction(self) -> FloatArray: ...
    @stiction.setter
    def stiction(self, value: Axes) -> None: ...
    @property
    def stribeck_velocity(self) -> FloatArray: ...
    @stribeck_velocity.setter
    def stribeck_velocity(self, value: Axes) -> None: ...
    @property
    def valve_gain(self) -> FloatArray: ...
    @valve_gain.setter
    def valve_gain(self, value: Axes) -> None: ...
    @property
    def valve_frequency(self) -> FloatArray: ...
    @valve_frequency.setter
    def valve_frequency(self, value: Axes) -> None: ...
    @property
    def valve_damping(self) -> FloatArray: ...
    @valve_damping.setter
    def valve_damping(self, value: Axes) -> None: ...
    @property
    def initial_position(self) -> FloatArray: ...
    @initial_position.setter
    def initial_position(self, value: Axes) -> None: ...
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
    def __new__(cls, preset: RigName = "paper-like", **fields: Any) -> Self: ...
    @staticmethod
    def paper_like() -> RigConfig: ...
    @staticmethod
    def ideal() -> RigConfig: ...
    @staticmethod
    def harsh() -> RigConfig: ...
    def replace(self, **fields: Any) -> RigConfig: ...
    def copy(self) -> RigConfig: ...

@final
class Measurement:
    """Sensor values of one period (or the rig's true values)."""

    def __new__(
        cls,
        x: Axes,
        xdot: Axes,
        pa: Axes,
        pb: Axes,
        p_supply: Optional[float] = None,
    ) -> Self: ...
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

@final
class Rig:
    """The simulated two-axis rig (docs/model.md §2.7)."""

    def __new__(
        cls,
        config: Optional[RigLike] = None,
        seed: Optional[int] = None,
        ts: Optional[float] = None,
        **fields: Any,
    ) -> Self: ...
    def step(self, u: Axes) -> None: ...
    def measure(self) -> Measurement: ...
    def truth(self) -> Measurement: ...
    def reset(self) -> None: ...
    @property
    def load_force(self) -> FloatArray: ...
    @load_force.setter
    def load_force(self, value: Axes) -> None: ...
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

@final
class Controller:
    """DIARC (or the PID baseline): one ``step`` per sample period."""

    def __new__(
        cls,
        kind: Optional[ControllerLike] = None,
        ts: Optional[float] = None,
    ) -> Self: ...
    def step(self, measurement: MeasurementLike, reference: ReferenceLike) -> FloatArray: ...
    def rearm(self) -> None: ...
    def reset(self) -> None: ...
    @property
    def diagnostics(self) -> Diagnostics: ...
    @property
    def estimates(self) -> Optional[Estimates]: ...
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

@final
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

@final
class Scenario:
    """A scenario as data: reference, duration, settle, loads, rig-truth
    changes, measurement delay, sensor faults, noise seed (the CLI's
    scenario files)."""

    def __new__(cls, name: ScenarioName) -> Self: ...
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

@final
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
    def metrics(self) -> Metrics: ...
    @property
    def units(self) -> Dict[str, str]: ...
    @property
    def config(self) -> Union[DiarcConfig, PidConfig, ExtendedConfig, Dict[str, Any], None]: ...
    def to_pandas(self) -> Any: ...
    def to_parquet(self, path: Union[str, PathLike[str]]) -> None: ...
    def to_xarray(self) -> Any: ...
    def to_control(self) -> Any: ...
    def to_timeresponse(self) -> Any: ...
    def plot(self, ax: Any = None, signals: Optional[Sequence[str]] = None) -> Any: ...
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
    guard: Optional[GuardName] = None,
) -> RunResult: ...
def simulate_many(
    runs: Sequence[Mapping[str, Any]],
    *,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
) -> List[RunResult]:
    """Many simulate() calls in parallel (GIL released): a list of dicts of
    simulate's keyword arguments; results in order, identical to serial."""

def run_suite(
    scenarios: Optional[Sequence[Union[ScenarioName, Scenario]]] = None,
    controllers: Optional[Sequence[ControllerName]] = None,
    rig: RigName = "paper-like",
    *,
    ts: float = 1e-3,
    seed: Optional[int] = None,
    settle: Optional[float] = None,
    axes: int = 2,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
) -> List[RunResult]: ...
def load_controller_config(path: Union[str, PathLike[str]]) -> Union[DiarcConfig, PidConfig, ExtendedConfig]: ...
def save_controller_config(
    config: ControllerLike, path: Union[str, PathLike[str]], name: Optional[str] = None
) -> None: ...
def scenarios() -> List[ScenarioName]: ...
def _run_result_from_state(state: Dict[str, Any]) -> RunResult: ...
def _bench_step(kind: ControllerName, n: int) -> float: ...
def paper_figures(name: ScenarioName) -> Dict[str, Any]: ...
def tune(
    rig: Union[RigName, RigConfig, None] = None,
    scenarios: Optional[Sequence[ScenarioName]] = None,
    seed: int = 1,
    iterations: int = 80,
    weights: Union[None, str, Sequence[float], Mapping[str, float]] = None,
    *,
    noise_seeds: Optional[Sequence[int]] = None,
    params: Optional[Sequence[str]] = None,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
    family: Optional[Sequence[Union[RigConfig, Tuple[RigConfig, int]]]] = None,
    aggregate: str = "mean",
    evaluate: Optional[Callable[[List[Dict[str, Any]]], Sequence[Dict[str, Any]]]] = None,
    extended: bool = False,
) -> Dict[str, Any]:
    """Tune the DIARC gains (pneu::tune::tune, GIL released) on a rig preset
    or any two-axis RigConfig (None: paper-like; the search starts at the
    rig's slowest valve), and over a family of more rigs (RigConfig or
    (RigConfig, delay periods)) combined by aggregate: "mean", "worst" or
    "cvar:ALPHA". Keys:
    objective, start_objective, gains, config (DiarcConfig), rust_code,
    command, evaluations, iterations, seed, history, termination, wall_s,
    weights, runs, rig, aggregate, per_rig_objective. progress: True (tqdm bar, or lines on stderr
    without tqdm) or a callable (done, total) over the iterations, called
    on the calling thread. Ctrl-C raises KeyboardInterrupt within about
    one closed-loop run. evaluate: a callable that runs each evaluation's
    runs elsewhere (pneu.cluster.tune); same numbers. extended: tune the
    extended controller (ExtendedConfig.paper_like() around the gains):
    params may then name the extension's parameters too (k_i, k_i_rest,
    shift_max, hold_band, hold_release, estimation_min_speed; default all);
    the keys extension (ExtendedConfig) and extension_gains are then set
    (None otherwise)."""

def _tune_run(run: Mapping[str, Any]) -> Dict[str, Any]: ...
def robustness_map(
    frequencies: Optional[Sequence[float]] = None,
    friction_scales: Optional[Sequence[float]] = None,
    configs: Optional[Sequence[MapConfigName]] = None,
    scenario: ScenarioName = "sine-0.25",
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

class PlumbingError(RuntimeError):
    """The plumbing check found a fault: the rig is refused. ``args`` is
    (message naming the axis and fault, axis (0-based), fault name: one of
    swapped_tubes, inverted_valve, inverted_position, dead_sensor:<signal>,
    no_motion)."""

@final
class Estimate:
    """An identified value with one standard error (same unit)."""

    @property
    def value(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    def __float__(self) -> float: ...

@final
class AxisIdentification:
    """What pneu.identify found on one axis."""

    @property
    def valve_frequency(self) -> Estimate: ...
    @property
    def valve_damping(self) -> Estimate: ...
    @property
    def valve_gain(self) -> Estimate: ...
    @property
    def valve_null(self) -> Estimate: ...
    @property
    def dead_time(self) -> int: ...
    @property
    def dead_time_contrast(self) -> float: ...
    @property
    def dead_time_chi2(self) -> float: ...
    @property
    def mass(self) -> Estimate: ...
    @property
    def viscous(self) -> Estimate: ...
    @property
    def coulomb(self) -> Estimate: ...
    @property
    def stiction(self) -> Estimate: ...
    @property
    def load(self) -> Estimate: ...
    @property
    def periods(self) -> int: ...

@final
class IdentifyResult:
    """The result of pneu.identify: per axis, the supply, the plumbing check."""

    @property
    def axes(self) -> List[AxisIdentification]: ...
    @property
    def supply_pressure(self) -> Estimate: ...
    @property
    def supply_source(self) -> str: ...
    @property
    def dead_time(self) -> int: ...
    @property
    def periods(self) -> int: ...
    @property
    def plumbing(self) -> Dict[str, Any]: ...
    @property
    def truth(self) -> Optional[RigConfig]: ...
    def to_rig_config(self) -> RigConfig: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def table(self) -> str: ...

def identify(
    rig: Optional[RigLike] = None,
    seed: Optional[int] = None,
    *,
    delay: int = 0,
    supply_sensor: bool = True,
    measure: Optional[Callable[[], MeasurementLike]] = None,
    apply: Optional[Callable[[FloatArray], Any]] = None,
    window: float = 0.05,
    max_offset: float = 1.5,
) -> IdentifyResult:
    """Plumbing check, then identification of every axis (pneu::identify):
    valve frequency and damping, dead time, valve null and gain, mass,
    viscous, Coulomb and static friction, supply pressure, each with one
    standard error. Simulated (``rig``, ``seed``, ``delay``,
    ``supply_sensor``; GIL released) or a real rig through ``measure()`` /
    ``apply(u)`` callbacks (``rig`` is then the datasheet). Raises
    PlumbingError on a miswired rig, ValueError on bad options."""

@final
class CommissionResult:
    """The result of pneu.commission: the identification, the family, the
    commissioned configuration and its predicted metrics on every rig."""

    @property
    def identified(self) -> IdentifyResult: ...
    @property
    def family(self) -> CommissionFamily: ...
    @property
    def config(self) -> Union[DiarcConfig, ExtendedConfig]: ...
    @property
    def gains(self) -> Dict[str, float]: ...
    @property
    def objective(self) -> float: ...
    @property
    def start_objective(self) -> float: ...
    @property
    def start_kept(self) -> bool: ...
    @property
    def verification(self) -> Optional[Dict[str, Any]]: ...
    @property
    def rig_delays(self) -> List[int]: ...
    @property
    def predicted(self) -> List[PredictedRig]: ...
    @property
    def runs(self) -> List[Dict[str, Any]]: ...
    @property
    def report(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...

def commission(
    rig: Optional[RigLike] = None,
    seed: Optional[int] = None,
    *,
    delay: int = 0,
    supply_sensor: bool = True,
    measure: Optional[Callable[[], MeasurementLike]] = None,
    apply: Optional[Callable[[FloatArray], Any]] = None,
    window: float = 0.05,
    max_offset: float = 1.5,
    widen: float = 3.0,
    floor: float = 0.1,
    draws: int = 4,
    family_seed: int = 1,
    aggregate: str = "cvar:0.3",
    weights: Union[None, str, Sequence[float], Mapping[str, float]] = None,
    iterations: int = 60,
    start: Union[None, DiarcConfig, ExtendedConfig, DiarcPreset, Literal["valve"]] = None,
    tune_seed: int = 1,
    verify: bool = True,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
    evaluate: Optional[Callable[[List[Dict[str, Any]]], Sequence[Dict[str, Any]]]] = None,
) -> CommissionResult:
    """Commission a rig (pneu::commission): identify it as pneu.identify
    does (simulated, or through measure() / apply(u)), build a family of
    rigs around the identification (widen standard errors, at least floor,
    draws rigs of seed family_seed) and tune the DIARC gains on it
    (aggregate, weights, iterations, start, tune_seed; GIL released, Ctrl-C
    raises KeyboardInterrupt). Defaults: those of `pneu commission`. An
    ExtendedConfig start (or the default, diarc-robust) is tuned without its
    valve governor, which is attached to the result's config afterwards.
    When the tuned gains win on the tuning's rigs, verify=True runs them
    and the start's on the rig itself (the same simulated rig or
    callbacks) and keeps the tuned ones only if they do better there
    without worse synchronisation or valve activity (`verification`).
    Raises PlumbingError on a miswired rig, ValueError naming a bad option."""
