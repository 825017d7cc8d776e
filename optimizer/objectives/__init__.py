"""Objectives: what a problem maximises, one registered kind per module.

:mod:`~optimizer.objectives.base` holds the contract (:class:`ObjectiveKind`) and the registry;
each other module holds one kind and registers it: ``length`` (d, eq 33), ``projection`` (s, eq
35), ``volume`` (√det A, §4), ``capability`` (c(q, u) under the friction cones) and
``yoshikawa`` (√det(J Jᵀ), the velocity manipulability), and on the contract of
:mod:`~optimizer.objectives.spectral` the extreme-eigenvalue indices ``minsingular`` (σ_min),
``invcondition`` (σ_min/σ_max) and ``asada`` (Asada's inertia isotropy). To add one,
write a module with a registered subclass and import it here; the problem's builders, the NLPs,
the drivers, the schema, the CLI and the service then take it by its name.
"""

# isort: off
from . import length, projection, volume, capability, yoshikawa  # noqa: F401  (each registers)
from . import minsingular, invcondition, asada  # noqa: F401
# isort: on
from .base import ObjectiveKind, objective_kind, objective_names, register

__all__ = ["ObjectiveKind", "objective_kind", "objective_names", "register"]
