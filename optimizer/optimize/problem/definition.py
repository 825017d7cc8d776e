"""The configuration-optimisation problem of eq 36 and beyond, as a value.

The configuration-optimisation problem of eq 36 and beyond, built step by step and checked as it is
built: a robot, a point of interest, a weighting, an objective and constraints.
"""

from __future__ import annotations

import contextlib
import functools
import json
import pathlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin
import tomli_w

from ...dynamics.weighting import (
    AccelerationBounds,
    TorqueBounds,
    Weighting,
    weighting_key,
    weighting_of,
)
from ...exceptions import DimensionError, InputError, LimitError, ProblemError
from ...io.documents import read_document
from ...io.parsing import parse
from ...io.schema import ProblemBodyDoc, ProblemDoc, RobotDoc
from ...model.bounds import bounded
from ...model.limits import inside_limits
from ...model.points import COM, PointOfInterest
from ...model.robot import Robot, check_limits
from ...objectives import ObjectiveKind, objective_kind
from ...validate import MAX_DIRECTIONS, frozen_array, rotation_matrix, unit_vector, vector
from .parameters import Parameters, parameters_of

#: How an application finds robots: the ``robot`` entry of a document (a name or a table) → Robot.
RobotLoader = Callable[[str | RobotDoc], Robot]


@dataclass(frozen=True)
class Objective:
    """What to maximise.

    ``length`` d (eq 33) along the direction — the worst case, in epigraph form, when several
    directions are given — ``projection`` s (eq 35), ``volume`` √det A, or ``capability``
    c(q, u) under the friction cones (its worst case over several directions).
    """

    kind: str = "length"
    directions: tuple[tuple[float, ...], ...] = ()

    def __post_init__(self) -> None:
        objective_kind(self.kind)  # a registered kind, or a ProblemError naming them

    @property
    def spec(self) -> ObjectiveKind:
        """The registered kind (:mod:`optimizer.objectives`): what solvers and drivers ask."""
        return objective_kind(self.kind)


@dataclass(frozen=True, eq=False)
class Problem:
    """A robot, a point of interest, a weighting, an objective and constraints.

    A robot, a point of interest and a weighting (default :class:`TorqueBounds`), then an objective
    and constraints added with the builder methods, each checked when called.

    A problem is a value: it cannot be changed, and every builder returns a new problem
    (``problem = problem.reach(target)``). What a compiled solver depends on is
    :meth:`structure_key`; the target and the directions are its :meth:`parameters`.
    """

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
    #: The document's ``robot`` entry when it was a table (saved back as it came).
    robot_document: RobotDoc | None = field(default=None, repr=False)
    #: Whether the reference was given (else it is the neutral configuration, kept inside the
    #: joint limits as they change).
    reference_given: bool = field(default=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.robot, Robot):
            raise ProblemError(f"robot: give a Robot, got {type(self.robot).__name__}")
        if not isinstance(self.point, PointOfInterest):
            raise ProblemError(
                f"point: give a PointOfInterest, e.g. robot.point('tip', 'xy'), got {self.point!r}"
            )
        if not isinstance(self.weighting, Weighting):
            raise ProblemError(
                "weighting: give TorqueBounds(), AccelerationBounds() or TorqueWeighting(W), got "
                f"{self.weighting!r}"
            )
        self.robot.point(self.point.frame, self.point.axes)
        put = functools.partial(object.__setattr__, self)
        put("lower", frozen_array(self.robot.lower if self.lower is None else self.lower))
        put("upper", frozen_array(self.robot.upper if self.upper is None else self.upper))
        for name in ("target", "orientation", "hold"):
            put(name, frozen_array(getattr(self, name)))
        if self.reference is None or not self.reference_given:
            start = pin.neutral(self.robot.model) if self.reference is None else self.reference
            inside = inside_limits(self.robot.model, start, self.lower, self.upper)
            put("reference", frozen_array(inside))
        else:
            q, _ = self.robot.check_configuration(self.reference, field="reference")
            outside = np.flatnonzero((q < self.lower) | (q > self.upper))
            if outside.size:
                raise LimitError(
                    f"reference: coordinates {outside.tolist()} ({q[outside].tolist()}) lie "
                    f"outside the joint limits [{self.lower[outside].tolist()}, "
                    f"{self.upper[outside].tolist()}]: give a start inside them"
                )
            put("reference", frozen_array(q))

    @property
    def task_dimension(self) -> int:
        """The number of task coordinates of the point of interest, m."""
        return len(self.point.axes)

    def structure_key(self) -> tuple:
        """What a compiled solver of this problem depends on.

        Everything but the :meth:`parameters` (the target's values and the directions' values).
        Problems with equal keys share one compiled problem
        (:mod:`optimizer.optimize.solvers.cache`).
        """

        def raw(x):
            return None if x is None else x.tobytes()

        return (
            self.robot.key,
            self.point.frame,
            self.point.axes,
            weighting_key(self.weighting),
            self.objective.kind,
            len(self.objective.directions),
            self.target_axes,
            raw(self.orientation),
            raw(self.hold),
            raw(self.lower),
            raw(self.upper),
            raw(self.reference),
        )

    def parameters(self, target=None, directions=None) -> Parameters:
        """The parameters to solve for.

        The problem's own target and directions, or the given ones, checked against the problem
        (:class:`~optimizer.optimize.problem.parameters.Parameters`).
        """
        return parameters_of(self.target, len(self.target_axes), self.objective.directions,
                             self.task_dimension, target, directions)  # fmt: skip

    # -- objectives -----------------------------------------------------------------------------
    def _units(self, directions: Sequence[Sequence[float]]) -> tuple[tuple[float, ...], ...]:
        """1 to :data:`MAX_DIRECTIONS` task directions as unit vectors, each checked."""
        if not 1 <= len(directions) <= MAX_DIRECTIONS:
            raise ProblemError(
                f"directions: give 1 to {MAX_DIRECTIONS} directions, got {len(directions)}"
            )
        return tuple(
            tuple(unit_vector(u, f"directions[{i}]", self.task_dimension))
            for i, u in enumerate(directions)
        )

    def maximize(self, kind: str, *directions: Sequence[float]) -> Problem:
        """Maximise the registered objective ``kind`` along ``directions`` (as many as it takes).

        Args:
            kind: an objective's name (:func:`~optimizer.objectives.objective_names`).
            *directions: task directions (unit vectors after normalising).

        Returns:
            The problem with that objective.

        Raises:
            ProblemError: an unknown kind, or a count of directions it does not take.
        """
        spec = objective_kind(kind)
        count = len(directions)
        if spec.directions == "none" and count:
            raise ProblemError(f"directions: the {kind} objective takes none, got {count}")
        if spec.directions == "one" and count != 1:
            raise ProblemError(f"directions: the {kind} objective takes one, got {count}")
        units = self._units(directions) if count else ()
        return replace(self, objective=Objective(kind, units))

    def maximize_length(self, *directions: Sequence[float]) -> Problem:
        """Maximise d along a direction (eq 33), or the smallest d over several (max-min)."""
        return self.maximize("length", *directions)

    def maximize_capability(self, *directions: Sequence[float]) -> Problem:
        """Maximise the capability c(q, u) along a direction, or the smallest over several.

        The largest acceleration along ``u`` that the torque box and the contacts' friction cones
        allow (:mod:`optimizer.dynamics.capability`), as one NLP in the configuration, the
        torques and α (:mod:`optimizer.objectives.capability`), on d's screened multi-start.
        """
        return self.maximize("capability", *directions)

    def maximize_projection(self, direction: Sequence[float]) -> Problem:
        """Maximise s along ``direction`` (eq 35)."""
        return self.maximize("projection", unit_vector(direction, "direction", self.task_dimension))

    def maximize_volume(self) -> Problem:
        """Maximise √det A (§4)."""
        return self.maximize("volume")

    # -- constraints ----------------------------------------------------------------------------
    def limit_joints(self, lower: Sequence[float], upper: Sequence[float]) -> Problem:
        """Override the robot's joint position limits.

        ``nq`` values each; ±inf leaves a side unbounded. A one-sided limit is kept as a bound.
        """
        nq = self.robot.nq
        lower = vector(lower, "joint_limits.lower", nq, finite=False, magnitude=None)
        upper = vector(upper, "joint_limits.upper", nq, finite=False, magnitude=None)
        lower, upper = check_limits(lower, upper, "joint_limits")
        return replace(self, lower=lower, upper=upper)

    def reach(self, position: Sequence[float], axes: str | Sequence[str] | None = None) -> Problem:
        """Hold the point at ``position`` on its translational task axes (or the given ones)."""
        if axes is None:
            names = tuple(a for a in self.point.axes if a in "xyz")
        elif isinstance(axes, str) and all(a in "xyz" for a in axes):
            names = tuple(axes)
        elif not isinstance(axes, str) and all(isinstance(a, str) for a in axes):
            names = tuple(axes)
        else:
            names = ()
        if (
            not names
            or any(a not in ("x", "y", "z") for a in names)
            or len(set(names)) != len(names)
        ):
            raise DimensionError(
                f"position.axes: give distinct axes among x, y, z (e.g. 'xy'), got {axes!r}"
            )
        target = vector(position, "position.target", len(names))
        return replace(self, target=target, target_axes=names)

    def orient(self, rotation: np.ndarray) -> Problem:
        """Hold the point's frame at the rotation matrix ``rotation`` as well."""
        if self.point.frame == COM:
            raise ProblemError("orientation: the centre of mass has no orientation")
        return replace(self, orientation=rotation_matrix(rotation, "orientation"))

    def hold_contacts(self, q: Sequence[float] | None = None) -> Problem:
        """Keep every contact of the robot where it is at ``q`` (default the reference)."""
        if not self.robot.contacts:
            raise ProblemError(f"hold_contacts: robot {self.robot.name!r} has no contacts to hold")
        q = self.reference if q is None else q
        hold, _ = self.robot.check_configuration(q, field="hold_contacts")
        return replace(self, hold=hold)

    def start_from(self, q: Sequence[float]) -> Problem:
        """The reference configuration: first start, and the tangent-space origin.

        It must lie within the joint limits.
        """
        return replace(self, reference=q, reference_given=True)

    # -- serialisation --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The problem as a document (the schema of :mod:`optimizer.io.schema`)."""
        document = self.robot_document
        if self.robot_name is None and document is None:
            raise ProblemError("only problems on a named or inline robot can be saved")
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
            "robot": self.robot_name
            if self.robot_name is not None
            else document.model_dump(exclude_none=True),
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
    def from_dict(
        cls, data: dict, robots: Mapping[str, Callable[[], Robot]] | RobotLoader
    ) -> Problem:
        """Build a problem from a document (see :class:`~optimizer.io.schema.ProblemDoc`).

        The application hands in how robots are found: a registry (names to factories) or a loader
        (a callable taking the ``robot`` entry, a name or a :class:`~optimizer.io.schema.RobotDoc`).
        Errors name the document's field.
        """
        doc = parse(ProblemDoc, data, "problem document")
        if callable(robots) and not isinstance(robots, Mapping):
            with _field("robot"):
                robot = robots(doc.robot)
            name = doc.robot if isinstance(doc.robot, str) else None
            problem = cls.from_document(doc, robot, robot_name=name)
            return replace(problem, robot_document=doc.robot)
        if not isinstance(doc.robot, str):
            raise ProblemError("robot: this registry resolves robot names only; give a name")
        if doc.robot not in robots:
            raise ProblemError(f"robot: unknown robot {doc.robot!r}; give one of {sorted(robots)}")
        return cls.from_document(doc, robots[doc.robot](), robot_name=doc.robot)

    @classmethod
    def from_document(
        cls, doc: ProblemBodyDoc, robot: Robot, robot_name: str | None = None
    ) -> Problem:
        """Build a problem on ``robot`` from a validated document body."""
        with _field("point"):
            point = robot.point(doc.point.frame, doc.point.axes)
        with _field("weighting"):
            weighting = weighting_of(doc.weighting)
            if isinstance(weighting, TorqueBounds):
                weighting.limits_of(robot)
        problem = cls(robot, point, weighting, robot_name=robot_name)
        if doc.joint_limits is not None:
            problem = problem.limit_joints(*doc.joint_limits.arrays())
        if doc.reference is not None:
            problem = problem.start_from(doc.reference)
        objective = doc.objective
        with _field("objective"):
            problem = problem.maximize(objective.type, *objective.directions)
        if doc.position is not None:
            problem = problem.reach(doc.position.target, doc.position.axes)
        if doc.orientation is not None:
            problem = problem.orient(np.array(doc.orientation))
        if doc.hold_contacts is not None:
            problem = problem.hold_contacts(doc.hold_contacts)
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
    def load(cls, path: str | pathlib.Path, robots: Mapping[str, Callable[[], Robot]]) -> Problem:
        """Read a problem written by :meth:`save` or by hand; ``robots`` as in :meth:`from_dict`."""
        return cls.from_dict(read_document(path, ProblemError, "problem file"), robots)


@contextlib.contextmanager
def _field(name: str):
    """Prefix the message of an input error raised inside with the document field ``name``."""
    try:
        yield
    except InputError as error:
        message = str(error)
        if not message.startswith(name):
            raise type(error)(f"{name}: {message}") from None
        raise


def _finite(x: np.ndarray) -> list[float | str]:
    """JSON/TOML have no infinity: unbounded limits are written as "inf"/"-inf"."""
    return [float(v) if bounded(v) else ("inf" if v > 0 else "-inf") for v in x]
