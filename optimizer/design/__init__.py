"""Design by gradient: robot design parameters as symbols, optimised with the configurations.

Owns the design fields (:mod:`~optimizer.design.fields`: lengths, masses, centres of mass, gear
factors), the :class:`Design` value with its bounds and budgets, the joint NLP over the design
and every task's configuration (:mod:`~optimizer.design.nlp`), its cached solvers, the
multi-start with its verification on a rebuilt model (:func:`optimize_design`), the grid
evaluation (:mod:`~optimizer.design.grid`: the sweep of :mod:`optimizer.sweep.design` and the
picture of :mod:`optimizer.viz.design_picture` run it), design documents
(:mod:`~optimizer.design.document`) and the :class:`DesignResult`. The parametric rigid-body
quantities come from the bridge (:mod:`optimizer.model.design_slots`).
"""

from .design import Budget, Design
from .fields import Field, com, gear, length, mass, parse_field
from .optimize import optimize_design
from .result import DesignResult

__all__ = [
    "Budget",
    "Design",
    "DesignResult",
    "Field",
    "com",
    "gear",
    "length",
    "mass",
    "optimize_design",
    "parse_field",
]
