"""A design document (:class:`~optimizer.io.schema.DesignDoc`) as a design and its tasks."""

from __future__ import annotations

import pathlib
from collections.abc import Callable
from dataclasses import dataclass

from ..exceptions import DesignError, InputError
from ..io.documents import read_document
from ..io.parsing import parse
from ..io.schema import DesignDoc, RobotDoc
from ..model.robot import Robot
from ..optimize.problem import Problem
from .design import Budget, Design

__all__ = ["DesignSpec", "read_design"]


@dataclass(frozen=True)
class DesignSpec:
    """What a design document asks: the design, its tasks and how to solve them."""

    design: Design
    tasks: tuple[Problem, ...]
    objective: str
    starts: int
    seed: int


def _prefixed(field: str, error: InputError) -> DesignError:
    message = str(error)
    return DesignError(message if message.startswith(field) else f"{field}: {message}")


def read_design(data: dict | str | pathlib.Path, robots: Callable[[str | RobotDoc], Robot]):
    """The :class:`DesignSpec` of a document (a dict, or a ``.toml``/``.json`` file).

    ``robots`` turns the document's ``robot`` entry (a name or a table) into a robot. Errors name
    the document's field.
    """
    if not isinstance(data, dict):
        data = read_document(data, DesignError, "design document")
    doc = parse(DesignDoc, data, "design document")
    try:
        robot = robots(doc.robot)
    except InputError as error:
        raise _prefixed("robot", error) from None
    names = [p.field for p in doc.parameters]
    if len(set(names)) != len(names):
        raise DesignError(f"parameters: a field is given twice in {names}")
    budgets = []
    for i, b in enumerate(doc.budgets):
        try:
            budgets.append(Budget(tuple(b.parameters), b.kind, b.upper, b.equal,
                                  None if b.weights is None else tuple(b.weights)))  # fmt: skip
        except InputError as error:
            raise _prefixed(f"budgets[{i}]", error) from None
    design = Design(robot, {p.field: (p.lower, p.upper) for p in doc.parameters}, budgets)
    tasks = []
    for i, task in enumerate(doc.tasks):
        try:
            tasks.append(Problem.from_document(task, robot))
        except InputError as error:
            raise _prefixed(f"tasks[{i}]", error) from None
    return DesignSpec(design, tuple(tasks), doc.objective, doc.starts, doc.seed)
