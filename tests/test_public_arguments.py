"""Every public function refuses wrong-typed arguments with a DynmanipError (issue 28, item 10).

The walk: each callable of ``optimizer.__all__`` and of each subpackage's ``__all__`` is called with
valid arguments, then with each argument in turn replaced by values of the wrong type. It must
either accept the value (an optional argument's ``None``) or raise a ``DynmanipError``; Python's
own ``AttributeError``, ``TypeError`` or ``ValueError`` is a defect.
"""

import importlib
import inspect
import pathlib
import tempfile
import threading

import numpy as np
import pytest

import optimizer
import problems
from optimizer import DynmanipError, TorqueBounds
from optimizer.io import ProblemDoc, parse
from optimizer.sweep.run import SweepSpec, run_sweep
from problems.design import rrr_design
from problems.optimization import example2

WRONG = [None, "abc", object(), True, [["a", 1]], -1, float("nan"), {"a": 1}]
SUBPACKAGES = ["design", "dynamics", "io", "model", "optimize", "realtime", "sweep", "viz"]


def _valid():
    """Valid arguments of each public callable: name -> (callable, args, kwargs)."""
    rrr = problems.planar_rrr()
    point = rrr.point("tip", "xy")
    q = np.array([0.3, 0.2, 0.1])
    s = optimizer.state(rrr, point, q)
    J = np.array([[1.0, 0.5, 0.2], [0.1, 1.0, 0.4]])
    w = TorqueBounds()
    problem = example2("d1")
    design, tasks = rrr_design()
    from optimizer.sweep import design_sweep

    return {
        "state": (optimizer.state, (rrr, point, q), {}),
        "ellipsoid": (optimizer.ellipsoid, (s, w), {}),
        "minimum_torques": (optimizer.minimum_torques, (s, [1.0, 0.0], w), {}),
        "dynamic_manipulability": (optimizer.dynamic_manipulability, (rrr, point, q), {}),
        "capability": (optimizer.capability, (s, [1.0, 0.0]), {"weighting": w}),
        "feasible_accelerations": (optimizer.feasible_accelerations, (s,), {"tolerance": 1e-9}),
        "identity_weighting": (optimizer.identity_weighting, (rrr,), {}),
        "acceleration_polytope": (optimizer.acceleration_polytope, (np.eye(2, 3), np.ones(3)), {}),
        "velocity_polytope": (optimizer.velocity_polytope, (J, np.ones(3)),
                              {"velocity_min": -np.ones(3)}),
        "velocity_ellipsoid": (optimizer.velocity_ellipsoid, (J,),
                               {"velocity_limits": None, "weighting": np.eye(3), "contacts": None}),
        "force_ellipsoid": (optimizer.force_ellipsoid, (J, np.ones(3)), {}),
        "force_polytope": (optimizer.force_polytope, (J, np.ones(3)),
                           {"torque_min": -np.ones(3), "torque_bias": np.zeros(3)}),
        "force_polytope_intersection": (optimizer.force_polytope_intersection,
                                        (J, J, np.ones(3), np.ones(3)), {}),
        "force_polytope_sum": (optimizer.force_polytope_sum, (J, J, np.ones(3), np.ones(3)), {}),
        "build_scene": (optimizer.build_scene, (rrr, point, q), {}),
        "symbolic_model": (optimizer.symbolic_model, (rrr.model,), {}),
        "json_schema": (optimizer.json_schema, ("problem",), {}),
        "optimize_configuration": (optimizer.optimize_configuration, (problem,),
                                   {"starts": 1, "cancel": threading.Event()}),
        "track": (optimizer.track, (problem, [[0.5, 1.5], [0.55, 1.45]]),
                  {"starts": 1, "cancel": threading.Event()}),
        "Resolver": (optimizer.Resolver, (problem,), {}),
        "export": (optimizer.realtime.export, (optimizer.Resolver(problem),
                                               pathlib.Path(tempfile.mkdtemp()) / "rrr"), {}),
        "Robot": (optimizer.Robot, (rrr.model,), {"torque_limits": [1.0, 1.0, 1.0]}),
        "Budget": (optimizer.Budget, (list(design.names),), {"upper": 3.5}),
        "optimize_design": (optimizer.optimize_design, (design, tasks),
                            {"starts": 1, "verify_starts": 1}),
        "design_sweep": (design_sweep, (design, tasks, [design.nominal]),
                         {"starts": 1, "workers": 1}),
        "parse_field": (optimizer.design.parse_field, ("length(joint2)",), {}),
        "length": (optimizer.design.length, ("joint2",), {"axis": "x", "stretch": False}),
        "mass": (optimizer.design.mass, ("joint2",), {}),
        "com": (optimizer.design.com, ("joint2", "x"), {}),
        "gear": (optimizer.design.gear, ("joint2",), {}),
        "parse": (parse, (ProblemDoc, problem.to_dict(), "problem"), {}),
        "verify": (optimizer.verify, (problem, problem.reference, None), {}),
        "manipulability_function": (optimizer.manipulability_function, (rrr, point),
                                    {"weighting": w}),
        "torque_and_acceleration_region": (
            optimizer.torque_and_acceleration_region,
            (s.mapping.Jp, rrr.torque_limits, s.mapping.Jq, np.eye(3)), {"directions": 8},
        ),
        "run_sweep": (run_sweep, (SweepSpec(factory="problems:planar_rrr_design",
                                            parameters={"m3": [1.0]},
                                            compute={"kind": "metrics", "point": "tip",
                                                     "axes": "xy", "direction": [1.0, 0.0],
                                                     "configurations": 4}),
                                  pathlib.Path(tempfile.mkdtemp()) / "sweep.nc"),
                      {"workers": 1, "progress": False}),
    }


VALID = _valid()
#: Slow to call with accepted values: the walk replaces only their first arguments.
FIRST_ONLY = {"optimize_design", "design_sweep", "run_sweep"}


def _cases():
    for name, (function, args, kwargs) in VALID.items():
        names = list(inspect.signature(function).parameters)
        slots = [(i, names[i]) for i in range(len(args))] + [(None, k) for k in kwargs]
        if name == "export":  # any string is a folder it may write: its folder is tested apart
            slots = slots[:1]
        if name in FIRST_ONLY:
            slots = slots[:2] + [s for s in slots if s[1] in ("starts", "seed", "workers",
                                                              "cancel", "objective")]  # fmt: skip
        for slot in slots:
            yield pytest.param(name, slot, id=f"{name}-{slot[1]}")


def _call(name, slot, value):
    function, args, kwargs = VALID[name]
    args, kwargs = list(args), dict(kwargs)
    index, key = slot
    if index is None:
        kwargs[key] = value
    else:
        args[index] = value
    return function(*args, **kwargs)


@pytest.mark.parametrize(("name", "slot"), list(_cases()))
def test_wrong_typed_arguments_raise_dynmanip_errors(name, slot):
    for value in WRONG:
        try:
            _call(name, slot, value)
        except DynmanipError:
            continue
        except Exception as error:  # the defect this test looks for
            pytest.fail(f"{name}({slot[1]}={value!r}) raised {type(error).__name__}: {error}")


def test_the_walk_covers_the_public_functions():
    """Every public function of the package's ``__all__``s has valid arguments in the walk."""
    public = set()
    for module in ["optimizer", *(f"optimizer.{p}" for p in SUBPACKAGES)]:
        mod = importlib.import_module(module)
        for n in mod.__all__:
            obj = getattr(mod, n)
            if inspect.isfunction(obj) and not n.startswith("_"):
                public.add(n)
    # plain() takes any value by design (it makes JSON-ready copies); build_count() takes none
    uncovered = public - set(VALID) - {"plain", "build_count"}
    assert uncovered == set()
