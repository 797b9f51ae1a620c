"""Type stubs of rivet's native module (re-exported by `rivet`)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Gains = Union[float, Sequence[float]]
Metric = Literal["impact", "peak"]
Path = Union[str, "PathLike[str]"]

class Robot:
    """A serial robot: its chain, inertias, limits and collision geometry."""

    @staticmethod
    def panda(tip: str = "bar_tip") -> Robot:
        """The embedded Franka Panda with its bucking bar."""
    @staticmethod
    def from_urdf(path: Path, tip: str, srdf: Optional[Path] = None) -> Robot:
        """A robot from a URDF file, its chain from the root link to the link `tip`; with `srdf`,
        MoveIt's semantic description applied (self-collision pairs, named states)."""
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def lower_limits(self) -> Array: ...
    @property
    def upper_limits(self) -> Array: ...
    def named_state(self, name: str) -> Array:
        """The SRDF's group state `name` (e.g. "ready") as a joint vector."""
    def forward_kinematics(self, q: ArrayLike) -> Array:
        """The tip's pose in the base frame: (4, 4) for q of shape (n,), (N, 4, 4) for (N, n)."""
    def jacobian(self, q: ArrayLike) -> Array:
        """The tip's Jacobian in base axes, linear rows first: (6, n) or (N, 6, n)."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """The joint-space mass matrix: (n, n) or (N, n, n)."""
    def natural_frequencies(self, q: ArrayLike, stiffness: Optional[Gains] = None) -> Array:
        """Undamped natural frequencies (rad/s, ascending) with joint stiffness K (default 1e5): (n,) or (N, n)."""

class VibrationModel:
    """The vibration model of a robot under the hammer."""

    def __init__(
        self,
        robot: Robot,
        stiffness: Optional[Gains] = None,
        damping: Optional[Gains] = None,
        amplitude: float = 550.0,
        duty: float = 0.08,
        harmonics: int = 9,
        rows: int = 3,
        metric: Metric = "impact",
        force_direction: Optional[Tuple[float, float, float]] = None,
    ) -> None: ...
    @overload
    def displacement(self, q: ArrayLike, omega: float, metric: Optional[Metric] = None, gradient: Literal[False] = False) -> Union[float, Array]:
        """The tip displacement d (m) at fundamental ω (rad/s): a float for q of shape (n,), (N,) for (N, n)."""
    @overload
    def displacement(self, q: ArrayLike, omega: float, metric: Optional[Metric] = None, gradient: Literal[True] = ...) -> Tuple[Union[float, Array], Array]:
        """d and ∂d/∂q: (float, (n,)) or ((N,), (N, n))."""
    def natural_frequencies(self, q: ArrayLike) -> Array: ...

class Library:
    """Configurations per hole and ω (LIBRARY.json)."""

    @staticmethod
    def load(path: Path) -> Library: ...
    def save(self, path: Path) -> None: ...
    @staticmethod
    def from_json(text: str, name: str = "<json>") -> Library:
        """A library from its JSON text (`to_json()`)."""
    @staticmethod
    def merge(libraries: Sequence[Library]) -> Library:
        """The library of one run from its shards' libraries, in any order (bit for bit)."""
    @property
    def range(self) -> Tuple[int, int]:
        """The holes of the task it covers, (start, end), end excluded."""
    @property
    def is_shard(self) -> bool: ...
    @property
    def hole_ids(self) -> List[str]: ...
    @property
    def omegas(self) -> List[float]: ...
    @property
    def settings(self) -> Dict[str, Any]: ...
    def __len__(self) -> int: ...
    def configurations(self, hole: str, omega: Optional[float] = None) -> Array:
        """The hole's After configurations at ω, in the library's order: (M, n)."""
    def displacements(self, hole: str, omega: Optional[float] = None) -> Array:
        """Their d (m): (M,)."""
    def to_json(self) -> str: ...

class Plan:
    """A planned tour (PLAN.json)."""

    @staticmethod
    def load(path: Path) -> Plan: ...
    def save(self, path: Path) -> None: ...
    @property
    def path(self) -> Array:
        """Every waypoint, start to end: (N, n)."""
    @property
    def path_holes(self) -> List[Optional[str]]: ...
    @property
    def order(self) -> List[str]: ...
    @property
    def selected(self) -> List[Dict[str, Any]]: ...
    @property
    def skipped(self) -> List[Dict[str, str]]: ...
    @property
    def metrics(self) -> Dict[str, Any]: ...
    @property
    def valid(self) -> bool: ...
    @property
    def partial(self) -> bool: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    @property
    def timing(self) -> Optional[Dict[str, Any]]: ...
    @property
    def stations(self) -> List[Dict[str, Any]]:
        """With [[cell.station]]: per station worked, station, order, first_segment, segments, first_waypoint, waypoints."""

class Trajectory:
    """A timed trajectory (trajectory.json): steps from rest to rest within the joint limits at 1 kHz."""

    @staticmethod
    def from_json(text: str) -> Trajectory: ...
    def to_json(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def steps(self) -> List[Dict[str, Any]]: ...
    @property
    def limits(self) -> Dict[str, List[float]]: ...
    def sample(self, t: float) -> Tuple[Array, Array, Array]:
        """(q, q̇, q̈) at t seconds."""
    def sampled(self, rate: float) -> Dict[str, Any]:
        """t (N,), q, qd, qdd (N, n), step (N,) every 1/rate s."""

class Cell:
    """A riveting cell: robot, structure and holes, collision world, vibration model and settings."""

    @staticmethod
    def load(path: Path) -> Cell: ...
    @staticmethod
    def default() -> Cell: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def hole_ids(self) -> List[str]: ...
    @property
    def source(self) -> str: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def stations(self) -> List[str]:
        """The names of the task's [[cell.station]]s, in the order they are worked."""
    def check(self, q: ArrayLike, station: Optional[str] = None) -> Dict[str, Any]:
        """valid, within_limits, collisions, clearance (m), closest; from the named station's base with station."""
    def optimize(
        self,
        configs_per_hole: Optional[int] = None,
        omega: Optional[Sequence[float]] = None,
        mode: Optional[Literal["fast", "faithful"]] = None,
        metric: Optional[Metric] = None,
        seed: Optional[int] = None,
        resume: Optional[Library] = None,
        threads: Optional[int] = None,
        omega_band: Optional[float] = None,
        soft_poses: bool = False,
        holes: Optional[Tuple[int, int]] = None,
        shard: Optional[Tuple[int, int]] = None,
    ) -> Library: ...
    def plan(
        self,
        library: Library,
        omega: Optional[float] = None,
        selector: Optional[Literal["robotsp", "min-displacement"]] = None,
        lambda_: Optional[float] = None,
        order: Union[Literal["task", "tsp"], Sequence[str], None] = None,
        start: Optional[ArrayLike] = None,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
    ) -> Plan: ...
    def replan(self, plan: Plan, library: Library, at: str, order: Sequence[str], threads: Optional[int] = None) -> Plan: ...
    def time_plan(self, plan: Plan) -> Tuple[Plan, Trajectory]:
        """The plan with its timing, and its trajectory."""
    @property
    def limits(self) -> Dict[str, List[float]]: ...
