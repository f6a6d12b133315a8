"""Type stubs of eda's Python package (units: rad, m, kg, N, N·m, s)."""

from os import PathLike
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Path = Union[str, PathLike]

__version__: str

class EdaError(ValueError): ...

class Model:
    @staticmethod
    def iiwa14(armature: bool = True) -> "Model": ...
    @staticmethod
    def from_urdf(
        path: Path,
        tip: Optional[str] = None,
        armature: bool = True,
        tools: Optional[Sequence[Tuple[str, str, Sequence[float], Sequence[float]]]] = None,
    ) -> "Model": ...
    name: str
    dof: int
    revolute_chain: bool
    joint_names: list[str]
    lower: Array
    upper: Array
    velocity_limits: Array
    effort_limits: Array
    frame_names: list[str]
    def frame_pose(self, q: ArrayLike, frame: Optional[str] = None) -> Array:
        """4×4 homogeneous pose of `frame` (default: the tip) in the world."""
    def frame_jacobian(self, q: ArrayLike, frame: Optional[str] = None) -> Array:
        """6×n world-aligned Jacobian [linear; angular]."""
    def frame_pose_and_jacobian(self, q: ArrayLike, frame: Optional[str] = None) -> Tuple[Array, Array]:
        """(pose, Jacobian) from one forward pass."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """τ = M q̈ + c + g (N·m)."""
    def crba(self, q: ArrayLike) -> Array:
        """M(q), n×n, armature included."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
        """q̈ for torque τ, gravity acting."""
    def gravity(self, q: ArrayLike) -> Array:
        """g(q) (N·m)."""
    def frame_pose_batch(self, q: ArrayLike, frame: Optional[str] = None) -> Array: ...
    def frame_jacobian_batch(self, q: ArrayLike, frame: Optional[str] = None) -> Array: ...
    def rnea_batch(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array: ...
    def aba_batch(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array: ...
    def gravity_batch(self, q: ArrayLike) -> Array: ...
    def crba_batch(self, q: ArrayLike) -> Array: ...

def submovement(
    t: ArrayLike,
    start: Sequence[float],
    goal: Sequence[float],
    t0: float,
    duration: float,
    basis: str = "minimum_jerk",
) -> Tuple[Array, Array]:
    """Positions and velocities (len(t) × 3) of a submovement from `start` to `goal` (m)."""

def oscillation(
    t: ArrayLike,
    radius: float,
    omega: float,
    plane: str = "xy",
    phase: float = 0.0,
    start: float = 0.0,
    stop: Optional[float] = None,
    ramp: float = 0.0,
    radius2: Optional[float] = None,
) -> Tuple[Array, Array]:
    """Positions and velocities (len(t) × 3) of a circle or ellipse."""

class Dmp:
    @staticmethod
    def learn(
        t: ArrayLike,
        x: ArrayLike,
        n_basis: int = 100,
        alpha_z: float = 1000.0,
        beta_z: float = 250.0,
        alpha_s: float = 1.0,
        ridge: float = 0.0,
        regression: str = "least_squares",
        smooth_window_s: Optional[float] = None,
        central: bool = False,
        names: Optional[Sequence[str]] = None,
    ) -> "Dmp": ...
    def rollout(
        self,
        dt: Optional[float] = None,
        duration: Optional[float] = None,
        start: Optional[Sequence[float]] = None,
        goal: Optional[Sequence[float]] = None,
        tau: Optional[float] = None,
    ) -> Tuple[Array, Array, Array, Array]:
        """(t, x, ẋ, ẍ)."""
    def to_json(self) -> str: ...
    def save(self, path: Path) -> None: ...
    @staticmethod
    def load(path: Path) -> "Dmp": ...
    tau: float
    dim: int
    names: list[str]
    warnings: list[str]

class RhythmicDmp:
    @staticmethod
    def learn(
        t: ArrayLike,
        x: ArrayLike,
        n_basis: int = 50,
        alpha_z: float = 1000.0,
        beta_z: float = 250.0,
        ridge: float = 1e-9,
    ) -> "RhythmicDmp": ...
    def rollout(self, dt: float, duration: float) -> Tuple[Array, Array, Array, Array]: ...
    period: float

class Controller:
    def __init__(self, model: Model) -> None: ...
    # a gain is a number (× identity), a list (a diagonal) or a matrix, as in task files
    def add_joint_damping(self, b: Union[float, ArrayLike]) -> None: ...
    def add_position(
        self,
        frame: str,
        k: Union[float, ArrayLike],
        b: Union[float, ArrayLike],
        p0: Optional[Sequence[float]] = None,
        damping_mode: str = "velocity_error",
        times: Optional[ArrayLike] = None,
        positions: Optional[ArrayLike] = None,
        trajectory: Optional[Union[str, dict, list[dict]]] = None,
        period_s: float = 0.001,
        base_dir: Optional[Path] = None,
    ) -> None:
        """A position impedance held at p0, following sampled positions (a C² spline), or the
        sum of `trajectory`'s terms as a task file gives them (dicts or TOML text)."""
    def add_orientation(
        self,
        frame: str,
        k: Union[float, ArrayLike],
        b: Union[float, ArrayLike],
        r0: ArrayLike,
        damping_mode: str = "absolute",
        turn: Optional[Union[str, dict]] = None,
    ) -> None:
        """An orientation impedance held at R0, or turning from it as a task file's `turn`
        (a dict or TOML text: to_rpy_rad / to_matrix / to_quaternion, start_s, duration_s)."""
    def add_joint_impedance(
        self,
        k: Union[float, ArrayLike],
        b: Union[float, ArrayLike],
        q0: ArrayLike,
        moves: Optional[Union[str, dict, list[dict]]] = None,
    ) -> None:
        """A joint impedance from q0 with a task file's joint submovements (amplitude_rad or
        to_rad, start_s, duration_s), each checked within the joint limits."""
    def add_null_space_posture(
        self, frame: str, k: Union[float, ArrayLike], b: Union[float, ArrayLike], posture: ArrayLike
    ) -> None: ...
    def step(self, t: float, q: ArrayLike, qd: ArrayLike) -> Array:
        """The torque (N·m)."""

class Task:
    """A task file prepared for eda's simulator by the constructor every back end uses:
    `load` and `from_toml` raise EdaError on any value a run would refuse before it starts."""
    @staticmethod
    def load(path: Path) -> "Task": ...
    @staticmethod
    def from_toml(text: str, origin: str = "task.toml", base_dir: Path = ".") -> "Task": ...
    name: str
    phases: list[str]
    model: Model
    """The task's model with its tool frames."""
    def check(self) -> None: ...
    def run(self, time_scale: float = 1.0) -> "Run": ...

class Run:
    log: dict[str, Array]
    metrics: dict[str, dict[str, float]]
    fault: Optional[str]
    start_q: Array
    status: str
    """"completed", "interrupted", "fault" or "refused"."""
    checks: list[dict]
    """The task's [[checks]] with their values and verdicts."""
    record: dict
    """The run record (record.json of eda run)."""
    t: Array
    q: Array
    """(N, n) measured joint positions; qd, tau likewise."""
    qd: Array
    tau: Array
    q0: Optional[Array]
    """(N, n) the first joint impedance's reference, or None."""
    p: Optional[Array]
    """(N, 3) the first position element's frame position; p0 its virtual position."""
    p0: Optional[Array]
    def save(self, dir: Path, report: str = "full", log_every: int = 1) -> PathLike:
        """Write log.csv, record.json, metrics.json and, by ``report`` ("none", "figures",
        "full"), the figures and report.html into ``dir/<task name>``, as ``eda run --out dir``;
        returns that folder."""
        ...
    def _repr_html_(self) -> str:
        """The summary, checks, metrics and key figures (Jupyter)."""
        ...

class SimState:
    """The simulated arm after a step: exact q and q̇ (no sensor noise)."""
    t: float
    q: Array
    qd: Array
    tool_position: Array
    contact_force: Array

class Sim:
    """eda's simulated arm, stepped by the caller as eda's run loop steps it.

    ``Sim(task)`` is the task's world (tool frames, table, canvas, drives and friction, the
    calibration file applied, the first phase's tool mounted) at its start; ``Sim(model)`` a bare
    arm. A loop ``t, q, qd = sim.read(); sim.step(controller.step(t, q, qd))`` is ``eda run``'s."""
    def __init__(
        self,
        source: Union[Task, Model],
        q: Optional[ArrayLike] = None,
        period_s: float = 0.001,
        velocity_filter_alpha: float = 1.0,
    ) -> None: ...
    def reset(self, q: Optional[ArrayLike] = None, qd: Optional[ArrayLike] = None) -> None:
        """Start again (the canvas blank, the first phase's tool mounted)."""
    def mount(self, phase: Union[str, int]) -> None:
        """Mount the tool of a task's phase (by name or index), as the run loop does."""
    ink: Optional[Array]
    """(N, 2) inked points of the task's canvas (m, world x, y); None without a canvas."""
    def read(self) -> tuple[float, Array, Array]:
        """(t since reset, measured q, q̇ estimated as the run loop estimates it)."""
    def step(self, tau: ArrayLike) -> SimState:
        """Command tau (N·m, without gravity) for one period; raises EdaError on a fault."""
    state: SimState
    period_s: float
    dof: int
