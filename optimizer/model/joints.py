"""The kinds of a model's joints and the layout of their coordinates, written once.

Every sampler, checker and integrator that needs to know which coordinates of ``q`` are Euclidean
and which form a unit-norm block (a quaternion, a (cos, sin) pair) asks this module. The kind is
read from the model's joint type (pinocchio's ``shortname``), never guessed from the coordinate
counts:

=======================  ====  ====  ==========================================
kind                     nq    nv    coordinates
=======================  ====  ====  ==========================================
``free_flyer``           7     6     x y z, then the quaternion (qx qy qz qw)
``spherical``            4     3     the quaternion (qx qy qz qw)
``planar``               4     3     x y, then (cos θ, sin θ)
``unbounded_revolute``   2     1     (cos θ, sin θ)
``euclidean``            n     n     revolute, prismatic, translation, ZYX, …
=======================  ====  ====  ==========================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import DimensionError, ModelError
from ..validate import UNIT_TOLERANCE

__all__ = [
    "COS_SIN",
    "QUATERNION",
    "JointLayout",
    "check_units",
    "joint_layouts",
    "sample_joints",
    "unit_error",
]

QUATERNION = "quaternion"
COS_SIN = "(cos, sin) pair"

# shortname -> (kind, nq, nv, Euclidean prefix, unit block's kind)
_KINDS = {
    "JointModelFreeFlyer": ("free_flyer", 7, 6, 3, QUATERNION),
    "JointModelSpherical": ("spherical", 4, 3, 0, QUATERNION),
    "JointModelPlanar": ("planar", 4, 3, 2, COS_SIN),
    "JointModelRUBX": ("unbounded_revolute", 2, 1, 0, COS_SIN),
    "JointModelRUBY": ("unbounded_revolute", 2, 1, 0, COS_SIN),
    "JointModelRUBZ": ("unbounded_revolute", 2, 1, 0, COS_SIN),
    "JointModelRevoluteUnboundedUnaligned": ("unbounded_revolute", 2, 1, 0, COS_SIN),
}


@dataclass(frozen=True)
class JointLayout:
    """Where one joint's coordinates sit in ``q`` and what they are.

    Attributes:
        id: the joint's index in the model.
        name: the joint's name.
        kind: one of the module's kinds (``euclidean``, ``free_flyer``, ...).
        euclidean: the slice of ``q`` holding the joint's Euclidean coordinates.
        unit: the slice of ``q`` holding its unit-norm block (empty for a Euclidean joint).
        unit_kind: ``"quaternion"`` or ``"(cos, sin) pair"`` (``""`` for a Euclidean joint).
    """

    id: int
    name: str
    kind: str
    euclidean: slice
    unit: slice
    unit_kind: str


def joint_layouts(model: pin.Model) -> tuple[JointLayout, ...]:
    """Every moving joint's :class:`JointLayout`, in the model's order.

    Args:
        model: a pinocchio model.

    Returns:
        One layout per joint but the universe.

    Raises:
        ModelError: a joint whose coordinates are not Euclidean and whose kind this module does not
            know (a composite joint holding a ball, say): its coordinates cannot be checked or
            sampled honestly.
    """
    out = []
    for joint in model.joints[1:]:
        a, nq, nv = joint.idx_q, joint.nq, joint.nv
        short = joint.shortname()
        kind = _KINDS.get(short)
        if kind is None:
            if nq != nv:
                raise ModelError(
                    f"joint {model.names[joint.id]!r}: its type {short} has {nq} configuration "
                    f"and {nv} velocity coordinates, a layout dynmanip does not know: give a "
                    "model with free-flyer, spherical, planar, revolute (bounded or not) or "
                    "prismatic joints"
                )
            out.append(JointLayout(joint.id, model.names[joint.id], "euclidean",
                                   slice(a, a + nq), slice(a, a), ""))  # fmt: skip
            continue
        name, knq, knv, prefix, unit_kind = kind
        if (knq, knv) != (nq, nv):  # pinocchio's own types: a guard against a changed layout
            raise ModelError(f"joint {model.names[joint.id]!r}: {short} with nq={nq}, nv={nv}")
        out.append(JointLayout(joint.id, model.names[joint.id], name, slice(a, a + prefix),
                               slice(a + prefix, a + nq), unit_kind))  # fmt: skip
    return tuple(out)


def unit_error(model: pin.Model, Q: np.ndarray) -> np.ndarray:
    """The largest ``| ‖block‖ − 1 |`` over the unit-norm blocks of each row of ``Q``.

    Args:
        model: a pinocchio model.
        Q: configurations, ``(nq,)`` or ``(count, nq)``.

    Returns:
        One number per row (a scalar for one configuration); 0 for a robot with no unit block.
    """
    Q = np.asarray(Q, dtype=float)
    rows = np.atleast_2d(Q)
    worst = np.zeros(len(rows))
    for _, norm in _unit_norms(model, rows):
        worst = np.maximum(worst, np.abs(norm - 1.0))
    return worst if Q.ndim == 2 else worst[0]


def _unit_norms(model: pin.Model, rows: np.ndarray):
    """``(layout, norms)`` of each joint with a unit block: its block's norm in every row."""
    for layout in joint_layouts(model):
        if layout.unit_kind:
            yield layout, np.linalg.norm(rows[:, layout.unit], axis=1)


def check_units(model: pin.Model, Q: np.ndarray, field: str) -> None:
    """Every quaternion and (cos, sin) pair in ``Q`` has unit norm.

    Args:
        model: a pinocchio model.
        Q: configurations, ``(nq,)`` or ``(count, nq)``.
        field: the argument's name, for the message.

    Raises:
        DimensionError: naming the joint, its block and (for several rows) the rows.
    """
    rows = np.atleast_2d(np.asarray(Q, dtype=float))
    for layout, norm in _unit_norms(model, rows):
        bad = np.flatnonzero(~(np.abs(norm - 1.0) <= UNIT_TOLERANCE))
        if bad.size:
            where = f"rows {bad[:10].tolist()}: " if np.ndim(Q) == 2 else ""
            block = np.round(rows[bad[0], layout.unit], 6).tolist()
            raise DimensionError(
                f"{field}: {where}the {layout.unit_kind} {block} of joint {layout.name!r} "
                f"(coordinates {layout.unit.start}–{layout.unit.stop - 1}) has norm "
                f"{norm[bad[0]]:.6g}; give a unit one (divide it by its norm)"
            )


def sample_joints(
    model: pin.Model,
    rng: np.random.Generator,
    count: int,
    low: np.ndarray,
    high: np.ndarray,
    base: np.ndarray | None = None,
) -> np.ndarray:
    """``count × nq`` configurations drawn joint by joint, each by its kind.

    Euclidean coordinates uniform in ``[low, high]``, quaternions uniform on the unit sphere (a
    normalised Gaussian), angles of (cos, sin) pairs uniform in [−π, π).

    Args:
        model: a pinocchio model.
        rng: the random generator.
        count: how many configurations.
        low: the lower bound of each of the nq coordinates (finite where it is drawn).
        high: the upper bound of each of the nq coordinates.
        base: where the coordinates of joints not drawn come from (default the neutral
            configuration); every joint is drawn.

    Returns:
        The configurations, one per row.
    """
    Q = np.tile(pin.neutral(model) if base is None else base, (count, 1))
    for layout in joint_layouts(model):
        e = layout.euclidean
        if e.stop > e.start:
            Q[:, e] = rng.uniform(low[e], high[e], (count, e.stop - e.start))
        if layout.unit_kind == QUATERNION:
            quat = rng.normal(size=(count, 4))
            Q[:, layout.unit] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        elif layout.unit_kind == COS_SIN:
            theta = rng.uniform(-np.pi, np.pi, count)
            Q[:, layout.unit] = np.column_stack([np.cos(theta), np.sin(theta)])
    return Q
