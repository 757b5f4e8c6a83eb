"""Typed stubs of the extension module ``flatsense._flatsense`` (the Rust library)."""

import os
from typing import Dict, List, Optional, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str
BUILTIN_NAMES: List[str]
"""Names ``Scenario.load`` accepts besides paths: unicycle, quadrotor, car, ..."""
METHODS: List[str]
"""Gramian methods: ``as``, ``as-fl``, ``as-fl-brunovsky``, ``as-fl-corrected``."""

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

class Trajectory(TypedDict):
    """A path at the ``S = 2N + 1`` half-step samples ``t = j dT / 2``."""

    t: FloatArray
    """(S,) sample times, s"""
    q: FloatArray
    """(S, n) state"""
    u: FloatArray
    """(S, m) input (right limits on a spline knot)"""
    eta: FloatArray
    """(S, r k) Brunovsky state (xi, xi', ..., xi^(r-1))"""
    v: FloatArray
    """(S, k) flat input xi^(r) (right limits on a spline knot)"""

class MethodEvaluation(TypedDict):
    """One method's Gramian and spectrum along a path."""

    gramian: Optional[FloatArray]
    """(n, n) G_c(-inf, t_f); None when ``error`` is set"""
    lambda_min: float
    """smallest eigenvalue (NaN when ``error`` is set)"""
    mu_norm: float
    """mu-norm (NaN when ``error`` is set)"""
    error: Optional[str]
    """why the Gramian could not be computed"""

class Evaluation(TypedDict):
    """The content of ``flatsense evaluate --json``."""

    methods: Dict[str, MethodEvaluation]
    feasible: bool
    max_violation: float
    worst_constraint: str
    path_length: float
    initial_state: FloatArray
    final_state: FloatArray
    check_grid: int
    max_violation_fine: float
    worst_constraint_fine: str
    feasible_between_samples: bool

class Plan:
    """A solution of Problem 1, returned by ``Scenario.plan``."""

    @property
    def method(self) -> str:
        """The method whose Gramian was maximised."""
    @property
    def status(self) -> str:
        """converged, iteration_limit, time_limit, infeasible, infeasible_between_samples,
        numerical_failure or initial."""
    @property
    def evaluations(self) -> int:
        """Objective evaluations of the solve."""
    @property
    def refinements(self) -> int:
        """Re-solves that added rows where the plan broke a bound between its samples."""
    @property
    def solve_seconds(self) -> float:
        """Wall time of the solve, s."""
    @property
    def objective(self) -> float:
        """The mu-norm of the method's Gramian at the plan."""
    @property
    def lambda_min(self) -> float:
        """lambda_min of the method's Gramian at the plan."""
    @property
    def lambda_min_as(self) -> float:
        """lambda_min of the exact (as) Gramian at the plan."""
    @property
    def max_violation(self) -> float:
        """Largest constraint violation at the samples (>= 0)."""
    @property
    def max_violation_fine(self) -> Optional[float]:
        """Largest violation on a grid ten times finer; None when it cannot be sampled."""
    @property
    def worst_constraint_fine(self) -> str:
        """The constraint most violated on the fine grid, or why it cannot be sampled."""
    @property
    def feasible_between_samples(self) -> bool:
        """Whether every constraint holds on the fine grid too."""
    @property
    def message(self) -> Optional[str]:
        """The solver's last evaluation error, if any."""
    @property
    def control_points(self) -> FloatArray:
        """(L, 2) control points of the plan, m."""
    @property
    def initial_guess(self) -> FloatArray:
        """(L, 2) control points the solve started from, m."""
    def trajectory(self) -> Trajectory:
        """The plan at the half-step samples."""

class Results:
    """An experiment's results (or one shard's): the content of ``results.json`` and ``results.csv``."""

    @property
    def summary(self) -> Dict[str, Dict[str, Dict[str, float]]]:
        """Per method, per metric key: ``{"mean", "std", "count"}``."""
    @property
    def comparisons(self) -> List[Dict[str, object]]:
        """``[{"a", "b", "metric", "estimator", "improvement_percent", "p_value"}]``."""
    @property
    def paths(self) -> List[Dict[str, object]]:
        """Per path: ``{"index", "error", "methods": {method: {metric: value, estimator: {...}}}}``."""
    @property
    def correlations(self) -> List[Dict[str, object]]:
        """Spearman's rho of each Gramian's ``lambda_min`` against each filter's information."""
    @property
    def online(self) -> Optional[Dict[str, object]]:
        """The online variants' replan latency, or ``None`` without them."""
    @property
    def shard(self) -> Optional[Tuple[int, int]]:
        """``(i, n)`` for a shard's results."""
    @property
    def wall_seconds(self) -> float:
        """Wall time of the computation, s (a merge: the shards' sum)."""
    def to_dict(self) -> Dict[str, object]:
        """The whole ``results.json``."""
    def to_records(self) -> List[Dict[str, Union[float, int, bool, str, None]]]:
        """The rows of ``results.csv`` as flat dicts (``pandas.DataFrame(records)``)."""
    def write(self, out: Union[str, "os.PathLike[str]"], force: bool = False) -> "os.PathLike[str]":
        """Writes the run's folder as ``flatsense experiment --out`` does (a shard's with ``shard.json``)."""

def merge(
    out: Union[str, "os.PathLike[str]"], dirs: List[Union[str, "os.PathLike[str]"]], force: bool = False
) -> Results:
    """Combines shard folders into the folder one run would have written (``flatsense merge``)."""

class Scenario:
    """A validated scenario with its Problem 1."""

    @staticmethod
    def load(name_or_path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """A built-in scenario by name, or the TOML file at a path."""
    @staticmethod
    def from_toml(text: str) -> "Scenario":
        """A scenario parsed and validated from TOML text."""
    def to_toml(self) -> str:
        """The fully resolved scenario as TOML."""
    @property
    def name(self) -> str: ...
    @property
    def robot_kind(self) -> str:
        """unicycle, planar_quadrotor or car."""
    @property
    def robot_parameters(self) -> Dict[str, float]: ...
    @property
    def sensor_kind(self) -> str:
        """range, bearing or position."""
    @property
    def markers(self) -> FloatArray:
        """(p, 2) marker positions, m."""
    @property
    def noise_covariance(self) -> FloatArray:
        """(p, p) noise covariance R of one sample."""
    @property
    def state_names(self) -> List[str]: ...
    @property
    def input_names(self) -> List[str]: ...
    @property
    def extended_names(self) -> List[str]: ...
    @property
    def relative_degree(self) -> int: ...
    @property
    def initial_state(self) -> FloatArray:
        """(n,) nominal initial state q0."""
    @property
    def initial_covariance(self) -> FloatArray:
        """(n, n) prior covariance P0."""
    @property
    def state_bounds(self) -> Dict[str, Tuple[float, float]]: ...
    @property
    def input_bounds(self) -> Dict[str, Tuple[float, float]]: ...
    @property
    def singularity_margin(self) -> float: ...
    @property
    def spline_control_points(self) -> int:
        """The number L of control points."""
    @property
    def spline_degree(self) -> int: ...
    @property
    def timing_law(self) -> str:
        """constant_speed or uniform."""
    @property
    def timing_speed(self) -> Optional[float]: ...
    @property
    def horizon_duration(self) -> float:
        """T, s."""
    @property
    def horizon_step(self) -> float:
        """dT, s."""
    @property
    def horizon_steps(self) -> int:
        """N = T / dT."""
    @property
    def mu(self) -> float: ...
    @property
    def experiment_paths(self) -> int: ...
    @property
    def experiment_runs(self) -> int: ...
    @property
    def experiment_seed(self) -> int:
        """The default seed of ``plan``."""
    @property
    def experiment_methods(self) -> List[str]: ...
    @property
    def experiment_estimators(self) -> Optional[List[str]]: ...
    def plan(
        self,
        method: str = "as-fl",
        seed: Optional[int] = None,
        initial_guess: Optional[ArrayLike] = None,
    ) -> Plan:
        """Solves Problem 1 for ``method`` from a seeded random path or ``initial_guess``."""
    def evaluate(self, control_points: ArrayLike, check_grid: int = 10) -> Evaluation:
        """Every method's Gramian and the constraints along a path, checked on a grid
        ``check_grid`` times finer than the half-step samples too."""
    def trajectory(self, control_points: ArrayLike) -> Trajectory:
        """A path at the half-step samples."""
    def experiment(
        self,
        paths: Optional[int] = None,
        runs: Optional[int] = None,
        seed: Optional[int] = None,
        methods: Optional[List[str]] = None,
        estimators: Optional[List[str]] = None,
        truth: Optional[str] = None,
        control: Optional[str] = None,
        online: bool = False,
        replan_every: Optional[int] = None,
        threads: Optional[int] = None,
        shard: Optional[Tuple[int, int]] = None,
    ) -> Results:
        """The Monte-Carlo study of ``flatsense experiment`` (the GIL released while it runs)."""
