"""One gate for every robot source: its size, checked before any symbolic build.

A URDF or MJCF text, an example-robot-data name, a ready robot or a user's ``pinocchio.Model``
all pass here (from :class:`~optimizer.model.robot.Robot` and
:func:`~optimizer.model.bridge.symbolic_model`), after Pinocchio has built the model and before
CasADi sees it. A model is refused with a :class:`ModelError` that names the limit when:

- it has more than :data:`~optimizer.model.urdf.MAX_DOFS` moving joints;
- a chain from the root is deeper than :data:`~optimizer.model.urdf.MAX_DEPTH` joints;
- its symbolic build is estimated to need more than :func:`max_build_bytes` of memory
  (``$DYNMANIP_MAX_BUILD_GB``, default :data:`MAX_BUILD_GB`), or more than a caller's time limit
  (the service's request time).

The estimate grows with ``nv² · depth`` for the analysis (the frame Jacobians, M⁻¹ and their
products on ``casadi::SX``) and ``nv² · depth²`` for an optimisation's NLP (its derivatives). Its
constants were measured on serial chains, the steepest case (a chain's depth is its dof count),
on this project's 2-core machine: the analysis of a 64-, 96- and 128-joint chain peaked at
0.82, 2.46 and about 5.5 GB (7, 24 and about 57 s); the NLP of a 24- and 32-joint chain at 0.41
and 1.11 GB (21 and 56 s). A tree of the same dofs (a humanoid) is shallower and costs less.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import pinocchio as pin

from ..exceptions import ModelError
from .urdf import MAX_DEPTH, MAX_DOFS

__all__ = ["MAX_BUILD_GB", "BuildEstimate", "check_model", "estimate", "max_build_bytes"]

#: Default memory limit of one symbolic build (GB), overridden by ``$DYNMANIP_MAX_BUILD_GB``.
MAX_BUILD_GB = 4.0
#: The estimate's constants (see the module docstring): bytes and seconds per unit of size.
_BASE_BYTES = 0.15e9
_ANALYSIS = (3.0e3, 2.8e-5)  # per nv² · depth
_NLP = (1.0e3, 6.5e-5)  # per nv² · depth²


@dataclass(frozen=True)
class BuildEstimate:
    """About what a model's symbolic builds cost: peak bytes and seconds on 2 cores.

    Attributes:
        analysis_bytes: the symbolic quantities and the metrics' functions.
        analysis_seconds: their build time.
        nlp_bytes: an optimisation's NLP and its derivatives, on top of the analysis.
        nlp_seconds: its build and compile time.
    """

    analysis_bytes: float
    analysis_seconds: float
    nlp_bytes: float
    nlp_seconds: float


def depth(model: pin.Model) -> int:
    """The number of joints on the longest chain from the root (0 for a model with none)."""
    return max((len(model.supports[j]) - 1 for j in range(1, model.njoints)), default=0)


def estimate(model: pin.Model) -> BuildEstimate:
    """The :class:`BuildEstimate` of ``model`` (from its nv and depth; see the module docstring).

    Args:
        model: a pinocchio model.

    Returns:
        The estimate.
    """
    return _estimate(model.nv, depth(model))


def _estimate(nv: int, deepest: int) -> BuildEstimate:
    size = float(nv) ** 2 * deepest
    return BuildEstimate(
        _BASE_BYTES + _ANALYSIS[0] * size,
        _ANALYSIS[1] * size,
        _NLP[0] * size * deepest,
        _NLP[1] * size * deepest,
    )


def max_build_bytes() -> float:
    """The memory limit of one symbolic build: ``$DYNMANIP_MAX_BUILD_GB`` or :data:`MAX_BUILD_GB`.

    Raises:
        ModelError: the variable is set but not a positive number.
    """
    text = os.environ.get("DYNMANIP_MAX_BUILD_GB")
    if text is None:
        return MAX_BUILD_GB * 1e9
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise ModelError(f"$DYNMANIP_MAX_BUILD_GB={text!r}: give a positive number of GB")
    return value * 1e9


def check_model(
    model: pin.Model, *, nlp: bool = False, seconds: float | None = None, name: str = ""
) -> BuildEstimate:
    """Refuse ``model`` when it is beyond the limits of the module docstring.

    Args:
        model: a pinocchio model.
        nlp: also check an optimisation's NLP build.
        seconds: the caller's time limit, if any (the build must fit in it).
        name: the robot's name for the message.

    Returns:
        The model's :class:`BuildEstimate`.

    Raises:
        ModelError: naming the limit and what to change.
    """
    what = f"robot {name or model.name or '(unnamed)'!r}"
    moving, deepest = model.njoints - 1, depth(model)
    if moving > MAX_DOFS:
        raise ModelError(
            f"{what}: {moving} moving joints; at most {MAX_DOFS} are accepted (lock joints "
            "with --lock / 'lock', or give a smaller model)"
        )
    if deepest > MAX_DEPTH:
        raise ModelError(f"{what}: a chain {deepest} joints deep; at most {MAX_DEPTH} is accepted")
    cost = _estimate(model.nv, deepest)
    needed = cost.analysis_bytes + (cost.nlp_bytes if nlp else 0.0)
    took = cost.analysis_seconds + (cost.nlp_seconds if nlp else 0.0)
    stage = "an optimisation's symbolic build" if nlp else "its symbolic build"
    size = f"{model.nv} dofs on chains up to {deepest} joints deep"
    if needed > max_build_bytes():
        raise ModelError(
            f"{what} ({size}): {stage} would need about {needed / 1e9:.1f} GB, over the limit "
            f"of {max_build_bytes() / 1e9:g} GB ($DYNMANIP_MAX_BUILD_GB); lock joints (--lock / "
            "'lock') or give a smaller model"
        )
    if seconds is not None and took > seconds:
        raise ModelError(
            f"{what} ({size}): {stage} would take about {took:.0f} s, over the time limit of "
            f"{seconds:g} s; lock joints (--lock / 'lock') or give a smaller model"
        )
    return cost
