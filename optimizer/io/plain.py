"""Numbers as strict JSON: what the CLI prints and the service answers."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["plain"]


def plain(x):
    """``x`` as JSON-ready data.

    Numpy arrays and scalars become lists and numbers, keys strings, and a non-finite float ``None``
    (strict JSON has no NaN; the fields beside it say why).

    Args:
        x: any value.

    Returns:
        Its JSON-ready copy.
    """
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return plain(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
