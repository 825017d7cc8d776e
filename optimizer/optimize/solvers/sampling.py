"""Where the multi-start begins.

The reference, then configurations drawn within the problem's joint limits (lazily, deterministic
for a seed).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from ...model.bounds import bounded
from ...model.joints import COS_SIN, QUATERNION, joint_layouts
from ..problem.definition import Problem

__all__ = ["sampling_box", "starts"]

#: A floating robot's joints are drawn this far (rad or m, one standard deviation) from the
#: reference, so its contacts stay reachable.
STANCE_SCALE = 0.3


def sampling_box(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Where starts are drawn, per coordinate.

    The joint limits, a side left unbounded replaced by the other side ∓ 2π (or the reference ± π
    when both are unbounded).
    """
    lo, hi, ref = problem.lower, problem.upper, problem.reference
    low = np.where(bounded(lo), lo, np.where(bounded(hi), hi - 2 * np.pi, ref - np.pi))
    high = np.where(bounded(hi), hi, np.where(bounded(lo), lo + 2 * np.pi, ref + np.pi))
    return low, high


def starts(problem: Problem, count: int, rng: np.random.Generator) -> Iterator[np.ndarray]:
    """The reference first, then ``count − 1`` configurations.

    For a fixed base drawn by the robot's sampler within :func:`sampling_box`, for a floating base
    the reference's base with the joints drawn near the stance (normal, :data:`STANCE_SCALE`,
    clipped to the limits).
    """
    robot, model = problem.robot, problem.robot.model
    yield problem.reference.copy()
    if not robot.has_floating_base:
        low, high = sampling_box(problem)
        if model.nq == model.nv:  # the same draws, in one call
            yield from robot.random_configurations(rng, count - 1, low, high)
            return
        for _ in range(count - 1):  # lazily: many starts of a large robot
            yield robot.random_configurations(rng, 1, low, high)[0]
        return
    layouts = joint_layouts(model)[1:]  # the base stays at the reference's
    for _ in range(count - 1):
        q = problem.reference.copy()
        for layout in layouts:
            e = layout.euclidean
            if e.stop > e.start:
                draw = q[e] + rng.normal(scale=STANCE_SCALE, size=e.stop - e.start)
                q[e] = np.clip(draw, problem.lower[e], problem.upper[e])
            if layout.unit_kind == QUATERNION:  # a small rotation of the reference's
                turn = pin.exp3(rng.normal(scale=STANCE_SCALE, size=3))
                now = pin.Quaternion(q[layout.unit]).normalized().matrix()
                q[layout.unit] = pin.Quaternion(now @ turn).coeffs()
            elif layout.unit_kind == COS_SIN:
                angle = rng.uniform(-np.pi, np.pi)
                q[layout.unit] = [np.cos(angle), np.sin(angle)]
        yield q
