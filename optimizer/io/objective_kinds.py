"""The objective kinds a document may name, as their registry declares them.

The registry (:mod:`optimizer.objectives`) lives above the documents; each kind it registers
declares its name and how many directions it takes here, and :class:`~optimizer.io.schema.
ObjectiveDoc` checks a document's ``objective`` against them.
"""

from __future__ import annotations

import importlib

__all__ = ["declare_objective", "declared_objectives"]

#: The objective kinds, name -> (directions, summary), declared by :mod:`optimizer.objectives`.
_OBJECTIVES: dict[str, tuple[str, str]] = {}


def declare_objective(name: str, directions: str, summary: str) -> None:
    """Declare an objective kind to the schema (its registry, :mod:`optimizer.objectives`, does).

    Args:
        name: the kind's name (a document's ``objective.type``).
        directions: ``"one"``, ``"some"`` or ``"none"``.
        summary: one line for the schema.
    """
    _OBJECTIVES[name] = (directions, summary)


def declared_objectives() -> dict[str, tuple[str, str]]:
    """The declared kinds, name -> (directions, summary).

    The built-in kinds are loaded on first use (importing them declares them): a document read
    before any objective module was imported still sees them.

    Returns:
        The kinds.
    """
    if not _OBJECTIVES:
        importlib.import_module("optimizer.objectives")
    return _OBJECTIVES
