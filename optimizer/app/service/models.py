"""Request and response models of the service.

The requests reuse the document schema of :mod:`optimizer.io.schema` (strict: unknown keys, wrong
types, NaN are 422 errors naming the field).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, Field, model_validator

from optimizer.io.schema import (
    ContactDoc,
    Document,
    Name,
    PointDoc,
    ProblemDoc,
    Seed,
    TorqueBoundsDoc,
    Vector,
    WeightingDoc,
)
from optimizer.validate import MAX_SCREEN, MAX_STARTS, MAX_TRACK_STEPS

Starts = Annotated[int, Field(ge=1, le=MAX_STARTS)]


class MetricsRequest(Document):
    """The ellipsoid and metrics of a ready robot's point at a configuration."""

    robot: Name
    point: PointDoc
    q: Vector
    v: Vector | None = None
    weighting: WeightingDoc = TorqueBoundsDoc(type="torque_bounds")
    direction: Vector | None = None
    polytope: bool = False
    #: The robot's contacts in place of its own, e.g. friction ones (``ContactDoc``).
    contacts: Annotated[list[ContactDoc], Field(max_length=64)] | None = None


def _rows_of_one_length(rows: list[list[float]] | None, field: str) -> None:
    """Every row of a matrix given as rows has the same length (else a 422 naming ``field``)."""
    if rows and len({len(r) for r in rows}) > 1:
        raise ValueError(
            f"{field}: give rows of one length, got lengths {sorted({len(r) for r in rows})}"
        )


class OptimizeRequest(Document):
    """A problem document and the multi-start's options.

    ``target`` and ``directions`` override the document's (they are parameters: requests that differ
    only in them share one solver).
    """

    problem: ProblemDoc
    starts: Starts = 32
    seed: Seed = 0
    screen: Annotated[int, Field(ge=1, le=MAX_SCREEN)] = 4
    target: Vector | None = None
    directions: Annotated[list[Vector], Field(min_length=1, max_length=32)] | None = None

    @model_validator(mode="after")
    def _rectangular(self) -> OptimizeRequest:
        _rows_of_one_length(self.directions, "directions")
        return self


class TrackRequest(Document):
    """Converged tracking along rows of ``targets`` and/or ``directions``."""

    problem: ProblemDoc
    targets: Annotated[list[Vector], Field(min_length=1, max_length=MAX_TRACK_STEPS)] | None = None
    directions: Annotated[list[Vector], Field(min_length=1, max_length=MAX_TRACK_STEPS)] | None = (
        None
    )
    starts: Starts = 16

    @model_validator(mode="after")
    def _rectangular(self) -> TrackRequest:
        _rows_of_one_length(self.targets, "targets")
        _rows_of_one_length(self.directions, "directions")
        return self


class ResolveStart(Document):
    """The first WebSocket message of a resolver session."""

    problem: ProblemDoc
    velocity_limits: Vector | None = None
    dt: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] | None = None


class ResolveTick(Document):
    """Each later message: the current target, and optionally the measured configuration."""

    target: Vector | None = None
    q: Vector | None = None
    direction: Vector | None = None


class Optimum(BaseModel):
    """A configuration with its metric value."""
    q: list[float]
    value: float


class ParametersOut(BaseModel):
    """The parameters a result was solved for: the target and the directions (rows)."""

    target: list[float]
    directions: list[list[float]]


class ResultOut(BaseModel):
    """The fields of :class:`optimizer.Result`."""

    status: str
    message: str
    q: list[float]
    value: float | None
    metrics: dict
    iterations: int
    wall_time: float
    starts: int
    converged: int
    constraint_violation: float
    residuals: dict[str, float]
    failed_starts: dict[str, int]
    optima: list[Optimum]
    rejections: list[str]
    parameters: ParametersOut | None


class RobotOut(BaseModel):
    """A robot's description, as ``dynmanip robots`` prints it."""
    name: str
    nq: int
    nv: int
    floating_base: bool
    actuated: list[str]
    torque_limits: list[float]
    contacts: list[str]
    frames: list[str]


class MetricsOut(BaseModel):
    """The ellipsoid (eq 31) and its metrics along ``direction``.

    The ellipsoid (eq 31: centre and A), its radii, axes, volume, and along ``direction`` its length
    d (eq 33), projection s (eq 35) and the minimum torques (eqs 15–16; ``None`` with a reason where
    not defined), the capability c(q, u) with its torques and reactions, and the exact polytope when
    asked for (under the friction cones when the contacts have them).
    """

    A: list[list[float]]
    center: list[float]
    radii: list[float]
    axes: list[list[float]]
    volume: float
    singular: bool
    length: float | None = None
    projection: float | None = None
    minimum_torques: dict | None = None
    minimum_torques_status: str | None = None
    capability: dict | None = None
    capability_status: str | None = None
    polytope: dict | None = None
    polytope_status: str | None = None


class DesignTaskOut(BaseModel):
    """One task of a design result: its configuration, d, and ∂d/∂p by parameter."""

    q: list[float]
    value: float | None
    sensitivity: dict[str, float] | None


class DesignCheckOut(BaseModel):
    """One independent re-solve of the verification."""

    status: str
    value: float | None
    violation: float


class DesignOut(BaseModel):
    """The fields of :class:`optimizer.design.DesignResult`."""

    status: str
    message: str
    objective: str
    value: float | None
    nominal_value: float | None
    parameters: dict[str, float]
    tasks: list[DesignTaskOut]
    gradient: dict[str, float] | None
    starts: int
    converged: int
    wall_time: float
    nlp: dict
    rejections: list[str]
    checks: list[DesignCheckOut]


class TickOut(BaseModel):
    """One resolver tick's answer: the next configuration, its metric and status.

    ``torques``: what achieves an LP-certified objective's value (the capability's), one row per
    direction.
    """
    q: list[float]
    value: float | None
    task_error: float | None
    status: str
    torques: list[list[float]] | None = None


class Health(BaseModel):
    """The worker's health: status, version and free solve slots."""
    status: str
    version: str
