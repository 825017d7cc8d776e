"""The configuration-optimisation problem of eq 36 and beyond, built step by step and checked as it
is built: a robot, a point of interest, a weighting, an objective and constraints."""

from __future__ import annotations

import json
import pathlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import tomli_w

from .documents import read_document
from .ellipsoid import unit_direction
from .exceptions import DimensionError, LimitError, ProblemError
from .robot import COM, PointOfInterest, Robot, bounded
from .weighting import AccelerationBounds, TorqueBounds, Weighting

OBJECTIVES = ("length", "projection", "volume")


@dataclass(frozen=True)
class Objective:
    """What to maximise: ``length`` d (eq 33) along the direction — the worst case, in epigraph
    form, when several directions are given — ``projection`` s (eq 35), or ``volume`` √det A."""

    kind: str = "length"
    directions: tuple[tuple[float, ...], ...] = ()


@dataclass
class Problem:
    """A robot, a point of interest and a weighting (default :class:`TorqueBounds`), then an
    objective and constraints added with the builder methods, each checked when called."""

    robot: Robot
    point: PointOfInterest
    weighting: Weighting = field(default_factory=TorqueBounds)
    objective: Objective = field(default_factory=Objective)
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    target: np.ndarray | None = None
    target_axes: tuple[str, ...] = ()
    orientation: np.ndarray | None = None
    hold: np.ndarray | None = None
    reference: np.ndarray | None = None
    robot_name: str | None = None
    #: The symbolic NLP built from this problem (see ``solver``); reset by every builder call.
    nlp: object | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.robot.point(self.point.frame, self.point.axes)
        self.lower = self.robot.lower.copy() if self.lower is None else self.lower
        self.upper = self.robot.upper.copy() if self.upper is None else self.upper
        if self.reference is None:
            self.reference = pin.neutral(self.robot.model)

    @property
    def task_dimension(self) -> int:
        return len(self.point.axes)

    # -- objectives -----------------------------------------------------------------------------
    def maximize_length(self, *directions: Sequence[float]) -> Problem:
        """Maximise d along a direction (eq 33), or the smallest d over several (max-min)."""
        if not directions:
            raise ProblemError("maximize_length needs at least one direction")
        units = tuple(tuple(unit_direction(u, self.task_dimension)) for u in directions)
        self.objective = Objective("length", units)
        self.nlp = None
        return self

    def maximize_projection(self, direction: Sequence[float]) -> Problem:
        """Maximise s along ``direction`` (eq 35)."""
        self.objective = Objective(
            "projection", (tuple(unit_direction(direction, self.task_dimension)),)
        )
        self.nlp = None
        return self

    def maximize_volume(self) -> Problem:
        """Maximise √det A (§4)."""
        self.objective = Objective("volume", ())
        self.nlp = None
        return self

    # -- constraints ----------------------------------------------------------------------------
    def limit_joints(self, lower: Sequence[float], upper: Sequence[float]) -> Problem:
        """Override the robot's joint position limits (nq values each)."""
        lower = np.asarray(lower, dtype=float).ravel()
        upper = np.asarray(upper, dtype=float).ravel()
        if lower.shape != (self.robot.nq,) or upper.shape != (self.robot.nq,):
            raise DimensionError(f"joint limits need {self.robot.nq} values each")
        if np.any(np.isnan(lower)) or np.any(np.isnan(upper)) or np.any(lower > upper):
            raise LimitError(
                f"lower joint limit above upper at {np.flatnonzero(~(lower <= upper))}"
            )
        self.lower, self.upper = lower, upper
        self.nlp = None
        return self

    def reach(self, position: Sequence[float], axes: str | Sequence[str] | None = None) -> Problem:
        """Hold the point at ``position`` on its translational task axes (or the given ones)."""
        names = tuple(a for a in self.point.axes if a in "xyz") if axes is None else tuple(axes)
        if not names or any(a not in ("x", "y", "z") for a in names):
            raise DimensionError(f"position axes must be among x, y, z, got {axes!r}")
        position = np.asarray(position, dtype=float).ravel()
        if position.shape != (len(names),) or not np.all(np.isfinite(position)):
            raise DimensionError(f"the target needs {len(names)} finite values for axes {names}")
        self.target, self.target_axes = position, names
        self.nlp = None
        return self

    def orient(self, rotation: np.ndarray) -> Problem:
        """Hold the point's frame at the rotation matrix ``rotation`` as well."""
        R = np.asarray(rotation, dtype=float)
        if self.point.frame == COM:
            raise ProblemError("the centre of mass has no orientation")
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9):
            raise DimensionError("the orientation must be a 3×3 rotation matrix")
        self.orientation = R
        self.nlp = None
        return self

    def hold_contacts(self, q: Sequence[float] | None = None) -> Problem:
        """Keep every contact of the robot where it is at ``q`` (default the reference)."""
        if not self.robot.contacts:
            raise ProblemError(f"robot {self.robot.name!r} has no contacts to hold")
        q = self.reference if q is None else q
        self.hold, _ = self.robot.check_configuration(q)
        self.nlp = None
        return self

    def start_from(self, q: Sequence[float]) -> Problem:
        """The reference configuration: first start, and the tangent-space origin."""
        self.reference, _ = self.robot.check_configuration(q)
        self.nlp = None
        return self

    # -- serialisation --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        if self.robot_name is None:
            raise ProblemError("only problems on a ready robot (robot_name=...) can be saved")
        w = self.weighting
        if isinstance(w, TorqueBounds):
            weighting = {"type": "torque_bounds", "per_actuator": w.per_actuator}
            if w.limits is not None:
                weighting["limits"] = list(w.limits)
        elif isinstance(w, AccelerationBounds) and w.Wq is None:
            weighting = {"type": "acceleration_bounds", "norm": w.norm}
        else:
            raise ProblemError(f"weighting {w!r} cannot be saved")
        data: dict = {
            "robot": self.robot_name,
            "point": {"frame": self.point.frame, "axes": list(self.point.axes)},
            "weighting": weighting,
            "objective": {
                "type": self.objective.kind,
                "directions": [list(u) for u in self.objective.directions],
            },
            "joint_limits": {"lower": _finite(self.lower), "upper": _finite(self.upper)},
            "reference": list(map(float, self.reference)),
        }
        if self.target is not None:
            data["position"] = {
                "target": list(map(float, self.target)),
                "axes": list(self.target_axes),
            }
        if self.orientation is not None:
            data["orientation"] = self.orientation.tolist()
        if self.hold is not None:
            data["hold_contacts"] = list(map(float, self.hold))
        return data

    @classmethod
    def from_dict(cls, data: dict, robots: dict[str, Callable[[], Robot]] | None = None) -> Problem:
        """Rebuild a problem; ``robots`` maps names to factories (default the ready robots)."""
        if robots is None:
            from problems import ROBOTS

            robots = ROBOTS
        try:
            name = data["robot"]
            if name not in robots:
                raise ProblemError(f"unknown robot {name!r}; ready robots: {sorted(robots)}")
            robot = robots[name]()
            point = robot.point(data["point"]["frame"], data["point"].get("axes", "xyz"))
            w = data.get("weighting", {"type": "torque_bounds"})
            if w["type"] == "torque_bounds":
                limits = tuple(w["limits"]) if "limits" in w else None
                weighting: Weighting = TorqueBounds(limits, w.get("per_actuator", True))
            elif w["type"] == "acceleration_bounds":
                weighting = AccelerationBounds(norm=w.get("norm", 1.0))
            else:
                raise ProblemError(f"unknown weighting type {w['type']!r}")
            problem = cls(robot, point, weighting, robot_name=name)
            if "reference" in data:
                problem.start_from(data["reference"])
            objective = data.get("objective", {"type": "length"})
            kind, directions = objective["type"], objective.get("directions", [])
            if kind == "length":
                problem.maximize_length(*directions)
            elif kind == "projection":
                problem.maximize_projection(directions[0])
            elif kind == "volume":
                problem.maximize_volume()
            else:
                raise ProblemError(f"unknown objective {kind!r}; choose one of {OBJECTIVES}")
            if "joint_limits" in data:
                limits = data["joint_limits"]
                problem.limit_joints(
                    [float(v) for v in limits["lower"]], [float(v) for v in limits["upper"]]
                )
            if "position" in data:
                problem.reach(data["position"]["target"], data["position"].get("axes"))
            if "orientation" in data:
                problem.orient(np.array(data["orientation"]))
            if "hold_contacts" in data:
                problem.hold_contacts(data["hold_contacts"])
        except (KeyError, IndexError, TypeError) as error:
            raise ProblemError(f"malformed problem description: {error!r}") from error
        return problem

    def save(self, path: str | pathlib.Path) -> pathlib.Path:
        """Write the problem as ``.json`` or ``.toml``."""
        path = pathlib.Path(path)
        if path.suffix == ".json":
            path.write_text(json.dumps(self.to_dict(), indent=2))
        elif path.suffix == ".toml":
            path.write_text(tomli_w.dumps(self.to_dict()))
        else:
            raise ProblemError(f"problem files are .json or .toml, not {path.suffix!r}")
        return path

    @classmethod
    def load(cls, path: str | pathlib.Path) -> Problem:
        """Read a problem written by :meth:`save` (or by hand)."""
        return cls.from_dict(read_document(path, ProblemError, "problem file"))


def _finite(x: np.ndarray) -> list[float | str]:
    """JSON/TOML have no infinity: unbounded limits are written as "inf"/"-inf"."""
    return [float(v) if bounded(v) else ("inf" if v > 0 else "-inf") for v in x]
