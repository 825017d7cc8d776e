"""The values a compiled problem takes as parameters.

The task position's target and the objective's directions. Problems that differ only in them share
one compiled solver (:meth:`~optimizer.optimize.problem.Problem.structure_key`), so every solve is
handed its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...exceptions import DimensionError, ProblemError
from ...validate import real_array, vector

__all__ = ["Parameters", "parameters_of"]


def _frozen(x: np.ndarray) -> np.ndarray:
    x = np.array(x, dtype=float)
    x.flags.writeable = False
    return x


@dataclass(frozen=True, eq=False)
class Parameters:
    """``target``: the position target on the problem's task axes (empty without a position task).

    ``directions``: the objective's unit directions as the columns of an ``m × n`` array (``m`` task
    coordinates; ``n = 0`` for the volume).
    """

    target: np.ndarray
    directions: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", _frozen(self.target))
        object.__setattr__(self, "directions", _frozen(self.directions))

    @property
    def direction(self) -> np.ndarray:
        """The first direction (zeros for the volume, which takes none)."""
        if self.directions.shape[1]:
            return self.directions[:, 0]
        return np.zeros(self.directions.shape[0])

    @property
    def first(self) -> np.ndarray | None:
        """The first direction, or ``None`` for the volume."""
        return self.directions[:, 0] if self.directions.shape[1] else None

    @property
    def columns(self) -> np.ndarray:
        """The directions as the NLP takes them: at least one column (zeros for the volume)."""
        return self.directions if self.directions.shape[1] else self.direction[:, None]

    def to_dict(self) -> dict:
        """JSON-ready: the target and the directions as rows."""
        return {"target": self.target.tolist(), "directions": self.directions.T.tolist()}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Parameters):
            return NotImplemented
        return np.array_equal(self.target, other.target) and np.array_equal(
            self.directions, other.directions
        )

    __hash__ = None  # type: ignore[assignment]


def parameters_of(
    own_target: np.ndarray | None,
    target_size: int,
    own_directions: tuple[tuple[float, ...], ...],
    task_dimension: int,
    target=None,
    directions=None,
) -> Parameters:
    """The parameters to solve a problem for.

    Its own target and directions, or the given ones (checked against the problem's: sizes,
    finite, non-zero directions, normalised).

    Args:
        own_target: the problem's target (``None`` when it holds no position).
        target_size: how many coordinates its target has.
        own_directions: the objective's directions.
        task_dimension: the task's dimension m.
        target: a target instead of its own.
        directions: directions instead of its own (as columns, or one direction).

    Returns:
        The parameters.

    Raises:
        ProblemError: a target for a problem that holds no position, directions for one that
            takes none.
        DimensionError: sizes that do not fit, a zero direction.
    """
    if target is None:
        goal = own_target if own_target is not None else np.zeros(0)
    elif own_target is None:
        raise ProblemError("target: the problem holds no position; add one with reach(...)")
    else:
        goal = vector(target, "target", target_size)
    m, n = task_dimension, len(own_directions)
    if directions is None:
        U = np.array(own_directions, dtype=float).reshape(n, m).T
    elif n == 0:
        raise ProblemError("directions: a volume objective takes no direction")
    else:
        U = real_array(directions, "directions", [(m, n), (m,)] if n == 1 else [(m, n)])
        U = U.reshape(m, n, order="F")
        norms = np.linalg.norm(U, axis=0)
        if np.any(norms == 0):
            raise DimensionError("directions: give directions with a non-zero entry")
        U = U / norms
    return Parameters(goal, U)
