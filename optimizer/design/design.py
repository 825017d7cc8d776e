"""A design: a robot, the fields that vary, their bounds and budgets, as a value.

``Design(robot, {"length(joint2)": (0.5, 1.5), mass("link3"): (1, 3)}, budgets=[...])``. The
parameters' vector ``p`` follows the order given. The symbolic model takes the slots' values
``E p`` (:attr:`Design.selection`); :meth:`Design.robot_at` rebuilds a numeric robot at ``p``.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import DesignError
from ..model.bridge import SymbolicModel, symbolic_model
from ..model.design_slots import apply
from ..model.robot import Robot
from ..validate import sequence, vector
from .fields import Field, Resolved, parse_field, resolve

__all__ = ["MAX_PARAMETERS", "Budget", "Design"]

#: Most design parameters a design takes (each one is a column of every Jacobian).
MAX_PARAMETERS = 32


@dataclass(frozen=True)
class Budget:
    """A constraint across parameters.

    ``kind="sum"``: ``Σ wᵢ pᵢ`` (weights default 1), e.g. a total length or mass; ``"product"``:
    ``Π pᵢ``, e.g. of gear factors. ``upper`` bounds it, or ``equal`` fixes it.
    """

    parameters: tuple[str, ...]
    kind: str = "sum"
    upper: float | None = None
    equal: float | None = None
    weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        names = sequence(self.parameters, "budget.parameters", "fields", DesignError)
        object.__setattr__(self, "parameters", tuple(str(parse_field(p)) for p in names))
        if not isinstance(self.kind, str) or self.kind not in ("sum", "product"):
            raise DesignError(f"budget.kind: give 'sum' or 'product', got {self.kind!r}")
        if (self.upper is None) == (self.equal is None):
            raise DesignError("budget: give exactly one of upper and equal")
        value = self.upper if self.equal is None else self.equal
        vector([value], "budget.upper" if self.equal is None else "budget.equal", 1)
        if not self.parameters:
            raise DesignError("budget.parameters: name at least one parameter")
        if self.weights is not None:
            w = vector(self.weights, "budget.weights", len(self.parameters))
            if self.kind == "product":
                raise DesignError("budget.weights: a product budget takes no weights")
            object.__setattr__(self, "weights", tuple(map(float, w)))
        if self.kind == "product" and value <= 0:
            raise DesignError(f"budget: a product of positive factors cannot be {value} or less")

    @property
    def bound(self) -> float:
        """The budget's value (its upper bound or its fixed value)."""
        return float(self.upper if self.equal is None else self.equal)

    def holds(self, value: float) -> bool:
        """Whether the budget's quantity ``value`` meets it.

        At most ``upper`` (+1e-9), or ``equal`` within 1e-9 (relative above 1).
        """
        if self.equal is None:
            return value <= self.bound + 1e-9
        return abs(value - self.bound) <= 1e-9 * max(1.0, self.bound)

    def extent(self, bounds: Mapping[str, tuple[float, float]]) -> tuple[float, float]:
        """The least and greatest values of the budget's quantity over the parameters' ``bounds``.

        Args:
            bounds: each parameter's ``(lower, upper)``.

        Returns:
            ``(least, greatest)``; a product over factors that may be zero or negative gives
            ``(-inf, inf)`` (no claim).
        """
        box = [bounds[n] for n in self.parameters]
        if self.kind == "sum":
            weights = self.weights or (1.0,) * len(self.parameters)
            ends = [sorted((w * lo, w * hi)) for w, (lo, hi) in zip(weights, box, strict=True)]
            return sum(e[0] for e in ends), sum(e[1] for e in ends)
        if any(lo <= 0 for lo, _ in box):
            return -math.inf, math.inf
        return math.prod(lo for lo, _ in box), math.prod(hi for _, hi in box)

    def value(self, p: Mapping[str, float]):
        """The budget's quantity at the named values (numbers or CasADi expressions)."""
        if self.kind == "sum":
            weights = self.weights or (1.0,) * len(self.parameters)
            return sum(w * p[n] for w, n in zip(weights, self.parameters, strict=True))
        out = 1.0
        for name in self.parameters:
            out = out * p[name]
        return out


def _bounds(name: str, bounds, nominal: float) -> tuple[float, float]:
    lo, hi = vector(bounds, f"parameters[{name!r}]", 2, magnitude=1e6)
    if not lo < hi:
        raise DesignError(f"parameters[{name!r}]: give (lower, upper) with lower < upper")
    if not lo <= nominal <= hi:
        raise DesignError(
            f"parameters[{name!r}]: the bounds [{lo:g}, {hi:g}] exclude the nominal value "
            f"{nominal:g}; give bounds around it"
        )
    return float(lo), float(hi)


@dataclass(frozen=True, eq=False)
class Design:
    """A robot and its design parameters, each a field with ``(lower, upper)`` bounds.

    Raises :class:`~optimizer.exceptions.DesignError` naming the parameter: an unknown joint or
    body, bounds that exclude the nominal value, a mass or a length or a gear that could reach
    zero, a budget the nominal design breaks or that names no parameter of the design.
    """

    robot: Robot
    parameters: Mapping[str | Field, Sequence[float]]
    budgets: Sequence[Budget] = ()
    resolved: tuple[Resolved, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.robot, Robot):
            raise DesignError(f"robot: give a Robot, got {type(self.robot).__name__}")
        if not isinstance(self.parameters, Mapping) or not self.parameters:
            raise DesignError("parameters: give {field: (lower, upper), ...} with one or more")
        if len(self.parameters) > MAX_PARAMETERS:
            raise DesignError(f"parameters: at most {MAX_PARAMETERS}, got {len(self.parameters)}")
        resolved, bounds = [], {}
        for key, value in self.parameters.items():
            r = resolve(self.robot, parse_field(key))
            name = str(r.field)
            if name in bounds:
                raise DesignError(f"parameters: {name} is given twice")
            lo, hi = _bounds(name, value, r.nominal)
            if r.field.kind in ("length", "mass", "gear") and lo <= 0:
                raise DesignError(
                    f"parameters[{name!r}]: a {r.field.kind} stays positive: give lower > 0"
                )
            resolved.append(r)
            bounds[name] = (lo, hi)
        put = object.__setattr__
        put(self, "resolved", tuple(resolved))
        put(self, "parameters", bounds)
        budgets = tuple(self.budgets)
        for i, budget in enumerate(budgets):
            if not isinstance(budget, Budget):
                raise DesignError(f"budgets[{i}]: give a Budget, got {type(budget).__name__}")
            missing = [n for n in budget.parameters if n not in bounds]
            if missing:
                raise DesignError(
                    f"budgets[{i}]: {missing} are not parameters of this design ({list(bounds)})"
                )
            value = budget.value(dict(zip(self.names, self.nominal, strict=True)))
            if budget.equal is None and not budget.holds(value):
                raise DesignError(
                    f"budgets[{i}]: the nominal design gives {value:g} above {budget.bound:g}"
                )
            low, high = budget.extent(bounds)
            if budget.equal is not None and not low - 1e-9 <= budget.bound <= high + 1e-9:
                raise DesignError(
                    f"budgets[{i}]: within the parameters' bounds its {budget.kind} lies in "
                    f"[{low:g}, {high:g}], so it can never equal {budget.bound:g}: widen the "
                    "bounds or change the budget"
                )
        put(self, "budgets", budgets)

    # -- the parameter vector -------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The parameters' names, in the order of ``p``."""
        return tuple(str(r.field) for r in self.resolved)

    @property
    def nominal(self) -> np.ndarray:
        """The robot's own values of the parameters."""
        return np.array([r.nominal for r in self.resolved])

    @property
    def lower(self) -> np.ndarray:
        """The parameters' lower bounds."""
        return np.array([self.parameters[n][0] for n in self.names])

    @property
    def upper(self) -> np.ndarray:
        """The parameters' upper bounds."""
        return np.array([self.parameters[n][1] for n in self.names])

    @property
    def slots(self) -> tuple:
        """Every parameter's slots, in order (the symbolic model's ``p``)."""
        return tuple(s for r in self.resolved for s in r.slots)

    @property
    def selection(self) -> np.ndarray:
        """``E``: the slots' values are ``E p`` (a parameter may set several slots, or none)."""
        E = np.zeros((len(self.slots), len(self.resolved)))
        row = 0
        for j, r in enumerate(self.resolved):
            E[row : row + len(r.slots), j] = 1.0
            row += len(r.slots)
        return E

    def gears(self, p) -> list:
        """The factor on each torque limit at ``p`` (numbers or CasADi expressions; 1 if fixed)."""
        out: list = [1.0] * self.robot.k
        for j, r in enumerate(self.resolved):
            if r.torque_column is not None:
                out[r.torque_column] = p[j]
        return out

    def check(self, p, name: str = "p") -> np.ndarray:
        """``p`` as a float vector within the bounds, or :class:`DesignError` naming the entry."""
        p = vector(p, name, len(self.resolved), magnitude=1e6)
        outside = [n for n, v, lo, hi in zip(self.names, p, self.lower, self.upper, strict=True)
                   if not lo - 1e-12 <= v <= hi + 1e-12]  # fmt: skip
        if outside:
            raise DesignError(f"{name}: {outside} lie outside the design's bounds")
        return p

    @property
    def key(self) -> str:
        """What identifies the design: the robot, the slots, bounds and budgets."""
        text = repr((self.robot.key, self.slots, self.names, self.lower.tobytes(),
                     self.upper.tobytes(), self.budgets))  # fmt: skip
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    # -- models ---------------------------------------------------------------------------------
    @property
    def symbolic(self) -> SymbolicModel:
        """The robot's symbolic model with the slots as its last input ``p`` (cached)."""
        return symbolic_model(self.robot.model, self.robot.model_key, self.slots)

    def model_at(self, p):
        """A numeric pinocchio model with the parameters at ``p``."""
        p = self.check(p)
        return apply(self.robot.model, self.slots, self.selection @ p)

    def robot_at(self, p) -> Robot:
        """The robot rebuilt at ``p``: its model, torque limits scaled by the gears."""
        p = self.check(p)
        r = self.robot
        limits = r.torque_limits * np.array(self.gears(p), dtype=float)
        return Robot(
            apply(r.model, self.slots, self.selection @ p),
            actuated=r.actuated,
            torque_limits=limits,
            position_limits=(r.lower, r.upper),
            gravity=True,  # the model keeps the robot's gravity
            contacts=r.contacts,
            name=r.name,
        )
