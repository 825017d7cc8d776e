"""The sweep spec: a robot factory, its parameters' grid or sample, and what to compute.

The factory is named ``"module:function"`` and may come only from the ready robots (``problems``)
or a module the caller allows; the name is checked before anything is imported. The whole spec is
validated (:class:`~optimizer.io.schema.SweepDoc`, the factory's signature, the first point's
robot and problem) before any point runs.
"""

from __future__ import annotations

import importlib
import inspect
import itertools
from collections.abc import Callable, Sequence

import numpy as np

from ..exceptions import DynmanipError, InputError, SweepError
from ..io.documents import read_document
from ..io.parsing import parse
from ..io.schema import GridDoc, SampleDoc, SweepDoc
from ..validate import MAX_CONFIGURATIONS

__all__ = ["ALLOWED_MODULES", "STATISTICS", "SweepSpec"]

STATISTICS = ("max", "mean", "min")
#: Modules whose factories a sweep may call without ``allow``: the ready robots.
ALLOWED_MODULES = ("problems",)


def _allowed(module: str, allow: Sequence[str]) -> bool:
    return any(module == m or module.startswith(m + ".") for m in (*ALLOWED_MODULES, *allow))


def _factory(name: str, allow: Sequence[str] = ()) -> Callable:
    """``"module:function"`` → the function, from ``problems`` or an allowed module only.

    ``"module:function"`` → the function, only from ``problems`` (and its submodules) or a module in
    ``allow``: the name is checked before anything is imported.
    """
    if not isinstance(name, str) or name.count(":") != 1:
        raise SweepError(f"factory: give 'module:function', got {name!r}")
    module, attr = name.split(":")
    if not _allowed(module, allow) or attr.startswith("_"):
        raise SweepError(
            f"factory: {name!r} is not allowed: factories come from {list(ALLOWED_MODULES)} or a "
            "module you allow (--allow-module MODULE, or allow=[...])"
        )
    try:
        function = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as error:
        raise SweepError(f"factory: cannot import {name!r}: {error}") from None
    if not callable(function):
        raise SweepError(f"factory: {name!r} is not a function")
    return function


class SweepSpec:
    """What to sweep, validated whole (:class:`~optimizer.io.schema.SweepDoc`) before anything runs.

    Attributes:
        factory: ``"module:function"`` returning a :class:`Robot` from keyword parameters; the
            module is ``problems`` or one named in ``allow``.
        parameters: name → list of values (a grid axis); ``{"sample": n, "low": a, "high": b,
            "seed": s}`` draws n sorted values uniformly instead.
        compute: ``{"kind": "metrics", "point": ..., "axes": ..., "direction": [...],
            "weighting": "torque"|"acceleration", "configurations": n | {"grid": n},
            "seed": s}`` — d, s and volume (max, mean, min) over n random configurations or a
            grid of n values per joint — or ``{"kind": "optimize",
            "problem": {...}}`` with a problem document as in :meth:`Problem.from_dict` but
            without ``robot`` (value, status and the optimal q).
        fixed: keyword arguments passed to the factory unchanged.
        allow: further modules whose factories may be called.
    """

    def __init__(
        self,
        factory: str,
        parameters: dict,
        compute: dict,
        fixed: dict | None = None,
        allow: Sequence[str] = (),
    ) -> None:
        data = {"factory": factory, "parameters": parameters, "compute": compute}
        if fixed is not None:
            data["fixed"] = fixed
        self.doc = parse(SweepDoc, data, "sweep spec", SweepError)
        self.allow = tuple(allow)
        self.function = _factory(self.doc.factory, self.allow)
        self._check_signature()
        self.axes = {name: _values(spec) for name, spec in self.doc.parameters.items()}

    def _check_signature(self) -> None:
        try:
            signature = inspect.signature(self.function)
        except (TypeError, ValueError):
            return
        if any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values()):
            return
        unknown = sorted(set(self.doc.parameters) | set(self.doc.fixed)) and sorted(
            (set(self.doc.parameters) | set(self.doc.fixed)) - set(signature.parameters)
        )
        if unknown:
            raise SweepError(
                f"parameters: {self.factory} takes no parameter {unknown}; it takes "
                f"{list(signature.parameters)}"
            )

    @property
    def factory(self) -> str:
        """The ``"module:function"`` that builds each point's problem or robot."""
        return self.doc.factory

    @property
    def parameters(self) -> dict:
        """The design parameters and their values along each axis."""
        return self.doc.model_dump()["parameters"]

    @property
    def compute(self) -> dict:
        """What each point computes (metrics or an optimisation) and its options."""
        return self.doc.compute.model_dump(exclude_none=True)

    @property
    def fixed(self) -> dict:
        """The factory's arguments held fixed at every point."""
        return dict(self.doc.fixed)

    @property
    def points(self) -> list[dict]:
        """Every grid point, as the factory's keyword arguments."""
        names = list(self.axes)
        return [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*self.axes.values())
        ]

    @property
    def outputs(self) -> list[str]:
        """The variables each point stores."""
        if self.doc.compute.kind == "metrics":
            return [f"{m}_{s}" for m in ("length", "projection", "volume") for s in STATISTICS]
        return ["value", "success", "d1", "d2"]

    def robot(self, point: dict):
        """The factory's robot at one design point."""
        try:
            return self.function(**self.fixed, **point)
        except DynmanipError:
            raise
        except (TypeError, ValueError, ArithmeticError, RuntimeError) as error:
            raise SweepError(f"the factory {self.factory} failed at {point}: {error}") from None

    def check(self) -> None:
        """A dry run at the first design point whose robot builds.

        The compute part fits it (frame, axes, direction size, problem document). When no point
        builds, the first point's error; points that fail in the run are recorded.
        """
        first, robot = None, None
        for point in self.points:
            try:
                robot = self.robot(point)
                break
            except DynmanipError as error:
                first = first or error
        if robot is None:
            raise SweepError(f"no design point builds a robot; the first: {first}") from first
        compute = self.doc.compute
        try:
            self._fits(robot, compute)
        except SweepError:
            raise
        except InputError as error:
            raise SweepError(f"compute: {error}") from None

    def _fits(self, robot, compute) -> None:
        if compute.kind == "metrics":
            point = robot.point(compute.point, compute.axes)
            if len(compute.direction) != len(point.axes):
                raise SweepError(
                    f"compute.direction: give {len(point.axes)} values (axes "
                    f"{''.join(point.axes)}), got {len(compute.direction)}"
                )
            count = _configuration_count(robot, compute.configurations)
            if count > MAX_CONFIGURATIONS:
                raise SweepError(
                    f"compute.configurations: a grid of {count} configurations exceeds "
                    f"{MAX_CONFIGURATIONS}"
                )
        else:
            from ..optimize.problem import Problem

            Problem.from_document(compute.problem, robot)

    def to_dict(self) -> dict:
        """The spec as a document."""
        return self.doc.model_dump(exclude_none=True)

    @classmethod
    def from_dict(cls, data, allow: Sequence[str] = (), what: str = "sweep spec") -> SweepSpec:
        """A spec from a document (see :class:`~optimizer.io.schema.SweepDoc`), validated whole."""
        spec = parse(SweepDoc, data, what, SweepError)
        return cls(**spec.model_dump(exclude_none=True), allow=allow)

    @classmethod
    def load(cls, path, allow: Sequence[str] = ()) -> SweepSpec:
        """A spec from a ``.toml`` or ``.json`` file."""
        data = read_document(path, SweepError, "sweep spec")
        return cls.from_dict(data, allow, f"sweep spec {path}")


def _values(spec: list | SampleDoc) -> list:
    if isinstance(spec, SampleDoc):
        rng = np.random.default_rng(spec.seed)
        return sorted(rng.uniform(spec.low, spec.high, spec.sample).tolist())
    return list(spec)


def _configuration_count(robot, spec: int | GridDoc) -> int:
    return spec.grid**robot.nq if isinstance(spec, GridDoc) else int(spec)
