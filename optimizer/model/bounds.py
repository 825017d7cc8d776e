"""What a limit is.

A number below :data:`UNBOUNDED` in magnitude (pinocchio stores ±max-float for a side with no
limit).
"""

from __future__ import annotations

import numpy as np

__all__ = ["UNBOUNDED", "bounded"]

#: Limits at or beyond this magnitude mean "unbounded".
UNBOUNDED = 1e10


def bounded(limits: np.ndarray) -> np.ndarray:
    """Which entries of ``limits`` are real bounds (below :data:`UNBOUNDED` in magnitude)."""
    return np.abs(np.asarray(limits, dtype=float)) < UNBOUNDED
