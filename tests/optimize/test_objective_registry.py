"""Objectives are registered values (issue 29, item 1).

One module per kind, one registry; the problem's builders, the schema, the CLI, the drivers and
the solvers ask it. No objective name is compared as a string outside its own module.
"""

import ast
import pathlib
import re

import numpy as np
import pytest
from helpers import run, strict_json

from optimizer import ProblemError, Resolver, dynamic_manipulability, track
from optimizer.io import ProblemDoc, json_schema, parse
from optimizer.objectives import ObjectiveKind, objective_kind, objective_names
from optimizer.optimize.checks.objective import objective_value
from problems.optimization import example2

ROOT = pathlib.Path(__file__).resolve().parents[2] / "optimizer"
BUILT_IN = ["length", "projection", "volume", "capability", "yoshikawa", "minsingular",
            "invcondition", "asada"]  # fmt: skip


def test_the_registry_holds_the_built_in_kinds_and_the_schema_reads_it():
    assert objective_names() == BUILT_IN
    assert all(isinstance(objective_kind(n), ObjectiveKind) for n in BUILT_IN)
    enum = json_schema("problem")["$defs"]["ObjectiveDoc"]["properties"]["type"]["enum"]
    assert enum == BUILT_IN
    with pytest.raises(ProblemError, match=r"unknown kind 'nope'; give one of \['length'"):
        objective_kind("nope")
    document = example2("d1").to_dict()
    document["objective"] = {"type": "nope", "directions": [[1.0, 0.0]]}
    with pytest.raises(ProblemError, match="unknown objective type 'nope'"):
        parse(ProblemDoc, document, "problem")


#: Names that mean something else where the other side is one of these: a design field's kind
#: (``length(joint2)``) and a batch metric (``BatchMetric``'s length, projection and volume).
_OTHER_MEANINGS = ("field", "metric")


def _compares_a_name(node: ast.Compare, names: set[str]) -> bool:
    """A comparison with an objective's name, or with an objective's ``kind`` or ``type``."""
    sides = [node.left, *node.comparators]
    text = ast.unparse(node)
    for side in sides:
        values = side.elts if isinstance(side, ast.Tuple | ast.List | ast.Set) else [side]
        named = any(isinstance(v, ast.Constant) and v.value in names for v in values)
        if named and not any(word in text for word in _OTHER_MEANINGS):
            return True
        if isinstance(side, ast.Attribute) and side.attr in ("kind", "type"):
            if "objective" in ast.unparse(side.value):
                return True
    return False


def test_no_objective_name_is_compared_outside_its_module():
    """Design fields (``design/fields.py``) have a ``length`` kind of their own."""
    found = []
    for path in ROOT.rglob("*.py"):
        if "objectives" in path.parts:
            continue
        names = set(BUILT_IN) - ({"length"} if path.name == "fields.py" else set())
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare) and _compares_a_name(node, names):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    assert found == []


def test_a_builder_takes_each_kind_by_name_and_checks_its_directions():
    problem = example2("d1")
    assert problem.maximize("projection", (0.0, 2.0)).objective.directions == ((0.0, 1.0),)
    assert problem.maximize("volume").objective.directions == ()
    with pytest.raises(ProblemError, match="the volume objective takes none, got 1"):
        problem.maximize("volume", (1.0, 0.0))
    with pytest.raises(ProblemError, match="the projection objective takes one, got 2"):
        problem.maximize("projection", (1.0, 0.0), (0.0, 1.0))
    with pytest.raises(ProblemError, match="unknown kind 'speed'"):
        problem.maximize("speed", (1.0, 0.0))


@pytest.mark.parametrize("kind", ["length", "projection", "volume"])
def test_each_kinds_value_is_the_ellipsoids(kind):
    """The registered value against the ellipsoid's own metric, at a configuration of Table 3."""
    problem = example2("d1")
    u = np.array([0.5, np.sqrt(3) / 2])
    varied = problem.maximize(kind) if kind == "volume" else problem.maximize(kind, u)
    q = np.array([0.3, 0.4, -0.5])
    e = dynamic_manipulability(problem.robot, problem.point, q)
    expected = {"length": e.length(u), "projection": e.projection(u), "volume": e.volume}[kind]
    assert objective_value(varied, q) == pytest.approx(expected, rel=1e-12)


def test_drivers_refuse_a_kind_they_do_not_take_naming_those_they_do(monkeypatch):
    """A kind whose flags say no is refused before any build, naming the kinds that are taken."""
    from optimizer.objectives.capability import Capability
    from problems.optimization import solo12_friction_problem

    monkeypatch.setattr(Capability, "tracks", False)
    monkeypatch.setattr(Capability, "realtime", False)
    problem = solo12_friction_problem()
    taken = re.escape(str([n for n in BUILT_IN if n != "capability"]))
    with pytest.raises(ProblemError, match="track takes " + taken):
        track(problem, targets=[problem.parameters().target])
    with pytest.raises(ProblemError, match="resolver takes " + taken):
        Resolver(problem)


def test_the_command_line_takes_every_registered_kind(capsys):
    code, out, err = run(capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--axes",
                         "xy", "--direction", 1, 0, "--objective", "projection", "--starts", 2,
                         "--quiet")  # fmt: skip
    assert code == 0, err
    assert strict_json(out)["status"] == "optimal"
    code, _, err = run(capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--axes",
                       "xy", "--direction", 1, 0, "--objective", "speed", "--quiet")  # fmt: skip
    assert code != 0 and "unknown objective type 'speed'" in err and "length" in err
