"""Robots loaded offline from a document entry.

Ready names, example-robot-data names and inline URDF text, with their torque limits checked
(optimizer.model.loader).
"""

import pathlib

import numpy as np
import pinocchio as pin
import pytest
from helpers import ready_robot

import problems
from optimizer import (
    DynmanipError,
    LimitError,
    ModelError,
    Robot,
)


def _ur5_urdf() -> str:
    import example_robot_data

    return pathlib.Path(example_robot_data.ROBOTS["ur5"]().df_path).read_text()


def test_real_robots_load_offline():
    panda = ready_robot("panda")
    assert (panda.nq, panda.k) == (7, 7)
    np.testing.assert_allclose(panda.torque_limits, [87, 87, 87, 87, 12, 12, 12])
    talos = ready_robot("talos")
    assert talos.nq == talos.nv + 1 and talos.has_floating_base
    assert talos.k == talos.nv - 6
    solo = problems.solo12()
    assert solo.k == 12 and len(solo.contacts) == 4
    ur5 = problems.ur5()
    assert ur5.k == 6
    iiwa = problems.iiwa()
    assert iiwa.k == 7
    np.testing.assert_allclose(iiwa.torque_limits, problems.robots.IIWA14_TORQUES)
    assert pin.computeTotalMass(iiwa.model) == pytest.approx(17.5)
    np.testing.assert_allclose(iiwa.upper[:2], np.deg2rad([170, 120]))


def test_missing_urdf_torque_limits_are_reported():
    model = pin.buildSampleModelManipulator()
    model.effortLimit[:] = 0.0
    with pytest.raises(LimitError, match="torque_limits="):
        Robot(model)


def test_robots_from_a_document_entry():
    """A ready name, an example-robot-data name, or inline URDF text: the same model."""
    from optimizer.io.schema import RobotDoc
    from problems import load_robot

    inline = load_robot(RobotDoc(urdf=_ur5_urdf()))
    named = load_robot("ur5")
    q = np.linspace(-0.5, 0.5, 6)
    for robot in (inline, named):
        assert robot.nq == 6 and robot.k == 6
    np.testing.assert_allclose(inline.torque_limits, named.torque_limits)
    np.testing.assert_allclose(np.array(inline.symbolic.M(q)), np.array(named.symbolic.M(q)))
    go1 = load_robot("go1")  # example-robot-data only: a floating base, 12 actuated joints
    assert go1.has_floating_base and go1.k == 12
    floating = load_robot(RobotDoc(urdf=_ur5_urdf(), floating=True, torque_limits=[100.0] * 6))
    assert floating.has_floating_base and floating.nv == 12
    with pytest.raises(ModelError, match="name: unknown robot 'r2d2'"):
        load_robot("r2d2")
    with pytest.raises(ModelError, match="urdf: cannot parse"):
        load_robot(RobotDoc(urdf="<robot name='x'><link name="))
    from optimizer import SchemaError
    from optimizer.io import ProblemDoc, parse

    with pytest.raises(SchemaError, match="exactly one of 'name', 'urdf' and 'mjcf'"):
        parse(ProblemDoc, {"robot": {"name": "ur5", "urdf": "<robot/>"}, "point": {"frame": "x"},
                           "objective": {"directions": [[1, 0, 0]]}}, "problem")  # fmt: skip


def test_a_problem_file_with_an_inline_urdf(tmp_path):
    from optimizer import Problem, optimize_configuration
    from problems import load_robot

    document = {
        "robot": {"urdf": _ur5_urdf()},
        "point": {"frame": "tool0", "axes": "xyz"},
        "objective": {"type": "length", "directions": [[0.0, 0.0, 1.0]]},
        "reference": [0.0, -1.0, 1.0, -1.5, -1.5, 0.0],
    }
    problem = Problem.from_dict(document, load_robot)
    result = optimize_configuration(problem, starts=4)
    assert result.success and result.value > 0
    path = problem.save(tmp_path / "ur5.json")
    again = Problem.load(path, load_robot)
    assert again.to_dict() == problem.to_dict()


@pytest.mark.slow
def test_every_example_robot_data_robot():
    """Every robot example-robot-data ships loads by name, or is a typed error.

    Every robot example-robot-data ships loads by name with inferred defaults and gives finite
    metrics at a valid configuration, or a typed error that says what to give.
    """
    from optimizer import LimitError, dynamic_manipulability
    from problems import example_robot_names, load_robot

    finite, refused = [], {}
    for name in example_robot_names():
        try:
            robot = load_robot(name)
            held = {c.frame for c in robot.contacts}
            frame = next(f for f in reversed(robot.frames) if f not in held)
            q = robot.random_configuration(np.random.default_rng(0))
            e = dynamic_manipulability(robot, robot.point(frame, "xyz"), q)
            assert np.all(np.isfinite(e.A)) and np.all(np.isfinite(e.center))
            assert e.volume >= 0 and np.all(e.radii >= 0)
            finite.append(name)
        except LimitError as error:
            assert "torque_limits" in str(error), (name, str(error))
            refused[name] = str(error)
        except DynmanipError as error:
            refused[name] = str(error)
    assert len(finite) >= 50, refused
    assert {"ur5", "panda", "talos", "go1"} <= set(finite)


@pytest.mark.parametrize("name", ["ur5", "solo12", "go1", "talos"])
def test_the_model_without_meshes_equals_example_robot_data_s(name):
    """The model read without meshes is example-robot-data's model to the bit.

    ``robots --all`` took 56 s, mostly reading meshes; the model alone takes 1.7 s for all 71.
    Limits, efforts, rotor parameters from the SRDF, inertias, placements and frames must agree.
    """
    import example_robot_data

    from optimizer.model.loader import _loaded

    fast, full = _loaded.__wrapped__(name, False), example_robot_data.load(name).model
    assert (fast.nq, fast.nv, list(fast.names)) == (full.nq, full.nv, list(full.names))
    for field in ("lowerPositionLimit", "upperPositionLimit", "effortLimit", "velocityLimit",
                  "rotorInertia", "rotorGearRatio", "armature"):  # fmt: skip
        np.testing.assert_array_equal(getattr(fast, field), getattr(full, field), err_msg=field)
    for a, b in zip(fast.inertias, full.inertias, strict=True):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    for a, b in zip(fast.jointPlacements, full.jointPlacements, strict=True):
        np.testing.assert_array_equal(a.homogeneous, b.homogeneous)
    assert [f.name for f in fast.frames] == [f.name for f in full.frames]
