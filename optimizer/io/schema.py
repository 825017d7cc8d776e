"""The document schema: problem files, sweep specs and solve options as pydantic v2 models.

One schema serves every way in: files (JSON or TOML), the CLI's flags (turned into a document) and,
later, service requests. ``dynmanip schema problem|sweep`` prints its JSON Schema. Documents are
strict: unknown keys, wrong types, NaN or infinity and out-of-range counts are errors that name
the field (:class:`~optimizer.exceptions.SchemaError`). What depends on the robot (sizes, frame
names) is checked when the document is built into a :class:`~optimizer.optimize.problem.Problem`.
"""

from __future__ import annotations

import keyword
import math
import re
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..exceptions import SchemaError
from ..validate import (
    MAX_CONFIGURATIONS,
    MAX_DESIGN_STARTS,
    MAX_DIRECTIONS,
    MAX_MAGNITUDE,
    MAX_NORM,
    MAX_SEED,
    MAX_STARTS,
    MAX_SWEEP_POINTS,
    MAX_TORQUE,
    MAX_URDF_BYTES,
    MIN_NORM,
    MIN_TORQUE,
    accepts,
    rotation_matrix,
)
from .objective_kinds import declared_objectives

Number = Annotated[float, Field(allow_inf_nan=False, ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
Torque = Annotated[float, Field(allow_inf_nan=False, ge=MIN_TORQUE, le=MAX_TORQUE)]
#: A joint limit: a number, or "inf"/"-inf" for an unbounded side (JSON and TOML have no inf).
Limit = Number | Literal["inf", "-inf"]
Axes = (
    Annotated[str, Field(min_length=1, max_length=12, pattern=r"^(r?[xyz])+$")]
    | Annotated[list[Literal["x", "y", "z", "rx", "ry", "rz"]], Field(min_length=1, max_length=6)]
)
Name = Annotated[str, Field(min_length=1, max_length=200)]
Seed = Annotated[int, Field(ge=0, le=MAX_SEED)]
Vector = Annotated[list[Number], Field(max_length=1000)]


class Document(BaseModel):
    """Strict: no unknown keys, no type coercion (``"1.5"`` is not a number), no NaN/inf."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class PointDoc(Document):
    """The point of interest: a frame name or ``"com"``, and its task axes."""

    frame: Name
    axes: Axes = "xyz"


class TorqueBoundsDoc(Document):
    """Bounded joint torques, eq 18 (``limits`` default to the robot's)."""

    type: Literal["torque_bounds"]
    limits: Annotated[list[Torque], Field(min_length=1, max_length=1000)] | None = None
    per_actuator: bool = True


class AccelerationBoundsDoc(Document):
    """Bounded joint accelerations, ``Wq = M/c²`` (eqs 22–27, 30)."""

    type: Literal["acceleration_bounds"]
    norm: Annotated[float, Field(allow_inf_nan=False, ge=MIN_NORM, le=MAX_NORM)] = 1.0


WeightingDoc = Annotated[TorqueBoundsDoc | AccelerationBoundsDoc, Field(discriminator="type")]


def _enum_of_kinds(schema: dict) -> None:
    schema["enum"] = list(declared_objectives())


class ObjectiveDoc(Document):
    """What to maximise: a registered objective kind and its directions (several: a max-min)."""

    type: Annotated[str, Field(json_schema_extra=_enum_of_kinds)] = "length"
    directions: Annotated[list[Vector], Field(max_length=MAX_DIRECTIONS)] = []

    @model_validator(mode="after")
    def _directions_fit(self) -> ObjectiveDoc:
        kinds = declared_objectives()
        if self.type not in kinds:
            raise ValueError(f"unknown objective type {self.type!r}; give one of {list(kinds)}")
        arity, n = kinds[self.type][0], len(self.directions)
        fits = {"one": n == 1, "some": n >= 1, "none": n == 0}[arity]
        if not fits:
            count = {"one": "exactly one", "some": "at least one", "none": "no"}[arity]
            raise ValueError(f"a {self.type!r} objective takes {count} direction, got {n}")
        return self


class JointLimitsDoc(Document):
    """Joint position limits over the nq coordinates; "inf"/"-inf" leave a side unbounded."""

    lower: Annotated[list[Limit], Field(min_length=1, max_length=1000)]
    upper: Annotated[list[Limit], Field(min_length=1, max_length=1000)]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The lower and upper limits as float arrays."""
        return tuple(np.array([float(v) for v in side]) for side in (self.lower, self.upper))


class PositionDoc(Document):
    """Hold the point at ``target`` on ``axes`` (default: its translational task axes)."""

    target: Annotated[list[Number], Field(min_length=1, max_length=3)]
    axes: (
        Annotated[str, Field(pattern=r"^[xyz]{1,3}$")]
        | Annotated[list[Literal["x", "y", "z"]], Field(min_length=1, max_length=3)]
        | None
    ) = None


class ProblemBodyDoc(Document):
    """A problem without its robot (the part a sweep repeats at every design point)."""

    point: PointDoc
    weighting: WeightingDoc = TorqueBoundsDoc(type="torque_bounds")
    objective: ObjectiveDoc
    reference: Vector | None = None
    joint_limits: JointLimitsDoc | None = None
    position: PositionDoc | None = None
    orientation: (
        Annotated[
            list[Annotated[list[Number], Field(min_length=3, max_length=3)]],
            Field(min_length=3, max_length=3),
        ]
        | None
    ) = None
    hold_contacts: Vector | None = None

    @field_validator("orientation")
    @classmethod
    def _proper_rotation(cls, value):
        if value is not None:
            try:
                rotation_matrix(value, "orientation")
            except ValueError as error:  # InputError is a ValueError: pydantic reports it
                raise ValueError(str(error).removeprefix("orientation: ")) from None
        return value


#: A side of a rectangular sole (m).
SoleSide = Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)]


class ContactDoc(Document):
    """A contact at a frame: the coordinates it holds and, with ``mu``, its friction model.

    Without ``mu`` the contact is bilateral (eq 2). With it the ground's reaction lies in a
    friction pyramid (``edges`` edges) about ``normal`` (world axes; default up) with at least
    ``fmin`` newtons along it; a surface contact (all six axes) takes its ``sole`` size
    ``[lx, ly]`` (m) instead of a normal (:class:`optimizer.model.points.Contact`).
    """

    frame: Name
    axes: Axes = "xyz"
    mu: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] | None = None
    normal: Annotated[list[Number], Field(min_length=2, max_length=3)] | None = None
    fmin: Annotated[float, Field(ge=0, le=1e6, allow_inf_nan=False)] = 0.0
    sole: Annotated[list[SoleSide], Field(min_length=2, max_length=2)] | None = None
    edges: Annotated[int, Field(ge=3, le=64)] = 4


class RobotDoc(Document):
    """A robot given inline.

    A ``name`` (ready, or example-robot-data's), ``urdf`` text (meshes are ignored; no file is
    read) or MuJoCo ``mjcf`` text (no file references: :mod:`optimizer.model.mjcf`), with an
    optional free-flyer root (``floating``), torque limits (when the model's efforts are missing or
    placeholders), contacts, and joints to ``lock`` at their neutral position (names or shell
    patterns such as ``"LFinger*"``: a massless finger, a gripper that plays no part).
    """

    name: Name | None = None
    urdf: Annotated[str, Field(max_length=MAX_URDF_BYTES)] | None = None
    mjcf: Annotated[str, Field(max_length=MAX_URDF_BYTES)] | None = None
    floating: bool = False
    torque_limits: Annotated[list[Torque], Field(min_length=1, max_length=1000)] | None = None
    contacts: Annotated[list[ContactDoc], Field(max_length=64)] = []
    lock: Annotated[list[Name], Field(max_length=256)] = []

    @model_validator(mode="after")
    def _one_source(self) -> RobotDoc:
        if sum(x is not None for x in (self.name, self.urdf, self.mjcf)) != 1:
            raise ValueError("give exactly one of 'name', 'urdf' and 'mjcf'")
        return self


class ProblemDoc(ProblemBodyDoc):
    """A whole problem document: a robot (a ready robot's name, or a table), then the problem."""

    robot: Name | RobotDoc


class SampleDoc(Document):
    """``sample`` values drawn uniformly in ``[low, high]`` (sorted), seeded by ``seed``."""

    sample: Annotated[int, Field(ge=1, le=MAX_SWEEP_POINTS)]
    low: Number
    high: Number
    seed: Seed = 0

    @model_validator(mode="after")
    def _ordered(self) -> SampleDoc:
        if self.low > self.high:
            raise ValueError(f"low ({self.low}) must not exceed high ({self.high})")
        return self


class GridDoc(Document):
    """``grid`` values per joint between its limits (bounded fixed-base robots)."""

    grid: Annotated[int, Field(ge=2, le=1000)]


class MetricsComputeDoc(Document):
    """d, s and the volume (max, mean, min) over random configurations or a grid."""

    kind: Literal["metrics"]
    point: Name
    axes: Axes = "xyz"
    direction: Annotated[list[Number], Field(min_length=1, max_length=6)]
    weighting: Literal["torque", "acceleration"] = "torque"
    configurations: Annotated[int, Field(ge=1, le=MAX_CONFIGURATIONS)] | GridDoc = 1000
    seed: Seed = 0


class OptimizeComputeDoc(Document):
    """A :func:`~optimizer.optimize.drivers.multistart.optimize_configuration` at each point."""

    kind: Literal["optimize"]
    problem: ProblemBodyDoc
    starts: Annotated[int, Field(ge=1, le=MAX_STARTS)] = 8
    seed: Seed = 0


Value = Annotated[float, Field(allow_inf_nan=False)] | bool | Annotated[str, Field(max_length=200)]


class SweepDoc(Document):
    """A design-space sweep.

    ``factory`` (``module:function`` returning a Robot; ``problems:*`` or a module the user allows),
    ``parameters`` (name → values, or a sample), ``compute`` and ``fixed`` keyword arguments.
    """

    factory: Annotated[str, Field(max_length=200)]
    parameters: Annotated[
        dict[
            str,
            Annotated[list[Value], Field(min_length=1, max_length=MAX_SWEEP_POINTS)] | SampleDoc,
        ],
        Field(min_length=1, max_length=16),
    ]
    compute: Annotated[MetricsComputeDoc | OptimizeComputeDoc, Field(discriminator="kind")]
    fixed: Annotated[dict[str, Value], Field(max_length=64)] = {}

    @field_validator("factory")
    @classmethod
    def _module_function(cls, value: str) -> str:
        if not re.fullmatch(r"[A-Za-z_][\w.]*:[A-Za-z_]\w*", value):
            raise ValueError(f"give 'module:function' (e.g. 'problems:planar_rrr'), got {value!r}")
        return value

    @model_validator(mode="after")
    def _names(self) -> SweepDoc:
        for name in [*self.parameters, *self.fixed]:
            if not name.isidentifier() or keyword.iskeyword(name):
                raise ValueError(f"{name!r} is not a keyword-argument name")
        both = sorted(set(self.parameters) & set(self.fixed))
        if both:
            raise ValueError(f"{both} appear in both 'parameters' and 'fixed': keep one")
        sizes = [len(v) if isinstance(v, list) else v.sample for v in self.parameters.values()]
        if math.prod(sizes) > MAX_SWEEP_POINTS:
            raise ValueError(
                f"the sweep has {math.prod(sizes)} points; at most {MAX_SWEEP_POINTS} are allowed"
            )
        return self


class DesignParameterDoc(Document):
    """A design parameter: its field and its bounds.

    The field as ``"length(joint2)"``, ``"mass(link3)"``, ``"com(link3, x)"``, ``"gear(joint1)"``
    or ``"length(joint2, y, stretch)"`` (:mod:`optimizer.design.fields`).
    """

    field: Name
    lower: Number
    upper: Number


class BudgetDoc(Document):
    """A budget across parameters.

    Their sum (``weights`` default 1) or product, at most ``upper`` or equal to ``equal``.
    """

    parameters: Annotated[list[Name], Field(min_length=1, max_length=32)]
    kind: Literal["sum", "product"] = "sum"
    upper: Number | None = None
    equal: Number | None = None
    weights: Annotated[list[Number], Field(max_length=32)] | None = None


class DesignDoc(Document):
    """A design document: a robot, its parameters and budgets, and the tasks to design it for.

    Each task is a problem without its robot (point, weighting, a length objective, position,
    ...). ``objective`` is ``worst`` (the smallest d over the tasks) or ``mean``.
    """

    robot: Name | RobotDoc
    parameters: Annotated[list[DesignParameterDoc], Field(min_length=1, max_length=32)]
    budgets: Annotated[list[BudgetDoc], Field(max_length=16)] = []
    tasks: Annotated[list[ProblemBodyDoc], Field(min_length=1, max_length=16)]
    objective: Literal["worst", "mean"] = "worst"
    starts: Annotated[int, Field(ge=1, le=MAX_DESIGN_STARTS)] = 8
    seed: Seed = 0


SCHEMAS: dict[str, type[Document]] = {
    "problem": ProblemDoc,
    "sweep": SweepDoc,
    "design": DesignDoc,
}
@accepts(name=str)
def json_schema(name: str) -> dict:
    """The JSON Schema of the ``problem`` or ``sweep`` document.

    Args:
        name: ``"problem"``, ``"sweep"`` or ``"design"``.

    Returns:
        The JSON Schema.

    Raises:
        SchemaError: an unknown name.
    """
    if name not in SCHEMAS:
        raise SchemaError(f"schema: give one of {sorted(SCHEMAS)}, got {name!r}")
    return SCHEMAS[name].model_json_schema()
