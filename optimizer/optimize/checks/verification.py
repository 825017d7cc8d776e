"""The independent check of a result.

Every constraint of the problem recomputed at ``q`` with numeric pinocchio (not the CasADi
expressions the solver used), every reported number finite.

A result is called optimal only when the solver converged *and* this check passed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ...exceptions import InputError
from ...model.joints import unit_error
from ...model.points import COM
from ...validate import accepts
from ..problem.definition import Problem

#: The largest residual an optimal result may have: metres for positions and contacts, radians
#: for orientations and joint limits (the solver's own tolerance is 1e-10).
VERIFY_TOLERANCE = 1e-7


@dataclass(frozen=True)
class Verification:
    """The task's residuals by constraint, their maximum and what failed.

    ``residuals`` by constraint (position, orientation, contacts, joint_limits, configuration),
    their maximum ``violation``, and what failed (empty when all passed).
    """

    residuals: dict[str, float]
    failures: tuple[str, ...]

    @property
    def violation(self) -> float:
        """The largest residual."""
        return max(self.residuals.values(), default=0.0)

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return not self.failures


def _angle(R: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(R)))


def residuals(problem: Problem, q: np.ndarray, target: np.ndarray | None = None) -> dict:
    """The problem's constraint residuals at ``q``, from numeric pinocchio."""
    robot, model = problem.robot, problem.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    out: dict[str, float] = {}
    target = problem.target if target is None else target
    if problem.target is not None:
        if problem.point.frame == COM:
            position = pin.centerOfMass(model, data, q)
        else:
            position = data.oMf[model.getFrameId(problem.point.frame)].translation
        rows = ["xyz".index(a) for a in problem.target_axes]
        out["position"] = float(np.abs(position[rows] - np.asarray(target)).max())
    if problem.orientation is not None:
        R = data.oMf[model.getFrameId(problem.point.frame)].rotation
        out["orientation"] = _angle(problem.orientation.T @ R)
    if problem.hold is not None:
        held = model.createData()
        pin.framesForwardKinematics(model, held, problem.hold)
        worst = 0.0
        for contact in robot.contacts:
            fid = model.getFrameId(contact.frame)
            now, then = data.oMf[fid], held.oMf[fid]
            rows = [r for r in contact.rows if r < 3]
            if rows:
                worst = max(worst, np.abs(now.translation[rows] - then.translation[rows]).max())
            rot = [r - 3 for r in contact.rows if r >= 3]
            if rot:
                worst = max(worst, np.abs(pin.log3(then.rotation.T @ now.rotation)[rot]).max())
        out["contacts"] = float(worst)
    below = np.where(np.isfinite(problem.lower), problem.lower - q, 0.0)
    above = np.where(np.isfinite(problem.upper), q - problem.upper, 0.0)
    out["joint_limits"] = float(max(below.max(initial=0.0), above.max(initial=0.0), 0.0))
    unit = float(unit_error(model, q))
    out["configuration"] = float(unit)
    return out


def _finite(x) -> bool:
    if x is None or isinstance(x, bool | str):
        return True
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, list | tuple):
        return all(_finite(v) for v in x)
    return bool(np.all(np.isfinite(np.asarray(x, dtype=float))))


@accepts(problem=Problem, value=(float, None), metrics=(dict, None), recomputed=(float, None))
def verify(
    problem: Problem,
    q: np.ndarray,
    value: float | None,
    metrics: dict | None = None,
    target: np.ndarray | None = None,
    recomputed: float | None = None,
) -> Verification:
    """Check a result.

    Finite numbers, every residual within :data:`VERIFY_TOLERANCE`, and the reported ``value`` equal
    (to 1e-9 relative) to ``recomputed``, the metric evaluated anew.

    Args:
        problem: the problem.
        q: the result's configuration.
        value: the result's value, or ``None``.
        metrics: the result's metrics, or ``None``.
        target: the target it was solved for, or ``None`` for the problem's.
        recomputed: the value evaluated anew, or ``None``.

    Returns:
        The :class:`Verification`: the residuals and what failed.
    """
    failures = []
    try:
        q = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"q: give {problem.robot.nq} numbers, got {type(q).__name__}") from None
    if q.shape != (problem.robot.nq,):
        raise InputError(f"q: give {problem.robot.nq} numbers, got shape {q.shape}")
    if not _finite(q):
        return Verification({}, ("q is not finite",))
    found = residuals(problem, q, target)
    for name, r in found.items():
        if not np.isfinite(r) or r > VERIFY_TOLERANCE:
            failures.append(f"{name} residual {r:.3g} > {VERIFY_TOLERANCE:g}")
    if value is None or not _finite(value) or not _finite(metrics):
        failures.append("a reported number is not finite")
    elif recomputed is not None and not abs(value - recomputed) <= 1e-9 * max(1.0, abs(value)):
        failures.append(f"the value {value:.12g} differs from its recomputation {recomputed:.12g}")
    return Verification(found, tuple(failures))


def check_optimum(
    problem: Problem,
    q: np.ndarray,
    value: float | None,
    report: dict,
    parameters,
    variables: np.ndarray | None,
    recomputed: float | None = None,
) -> Verification:
    """:func:`verify`, and the objective's own independent check (the capability's LP).

    What the objective's check measured is added to ``report`` (the result's metrics).

    Args:
        problem: the problem.
        q: the optimum's configuration.
        value: the solver's value there.
        report: the result's metrics so far (updated).
        parameters: the :class:`~optimizer.optimize.problem.parameters.Parameters` solved for.
        variables: the solver's values of the objective's own variables (or ``None``).
        recomputed: the value evaluated anew, to compare with ``value``.

    Returns:
        The verification, with the objective's failures among its own.
    """
    rejected, measured = problem.objective.spec.check(problem, q, variables, parameters.columns)
    report.update(measured)
    check = verify(problem, q, value, report, parameters.target, recomputed=recomputed)
    return Verification(check.residuals, (*check.failures, *rejected)) if rejected else check
