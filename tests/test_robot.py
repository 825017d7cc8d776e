"""Robot construction: actuation, limits, contacts and the errors bad input gets."""

import pathlib

import numpy as np
import pinocchio as pin
import pytest
from conftest import ready_robot

import problems
from optimizer import (
    Contact,
    DimensionError,
    DynmanipError,
    FrameError,
    LimitError,
    ModelError,
    PointOfInterest,
    Robot,
)


def test_planar_rrr_matches_the_paper():
    robot = ready_robot("planar_rrr")
    assert (robot.nq, robot.nv, robot.k) == (3, 3, 3)
    np.testing.assert_allclose(robot.torque_limits, [0.5, 0.5, 0.5])
    np.testing.assert_allclose(robot.lower, [0, -np.pi / 2, -np.pi / 2])
    np.testing.assert_allclose(robot.upper, [np.pi, np.pi / 2, np.pi / 2])
    model, data = robot.model, robot.model.createData()
    q = np.array([0.3, -0.2, 0.9])
    pin.framesForwardKinematics(model, data, q)
    angles = np.cumsum(q)
    tip = [np.cos(angles).sum(), np.sin(angles).sum(), 0.0]
    np.testing.assert_allclose(data.oMf[model.getFrameId("tip")].translation, tip, atol=1e-14)
    # M(0) of three unit rods: the classical closed form of the outermost entry, m l²/3.
    M = pin.crba(model, data, np.zeros(3))
    assert M[2, 2] == pytest.approx(1.0 / 3.0)
    assert pin.computeTotalMass(model) == pytest.approx(3.0)


def test_planar_quadruped_structure():
    robot = ready_robot("planar_quadruped")
    assert (robot.nq, robot.nv, robot.k) == (8, 7, 4)
    assert robot.has_floating_base
    np.testing.assert_allclose(robot.torque_limits, [2, 1, 2, 1])
    assert pin.computeTotalMass(robot.model) == pytest.approx(6.0)
    model, data = robot.model, robot.model.createData()
    q = problems.quadruped_configuration(120, 120)
    pin.framesForwardKinematics(model, data, q)
    left = data.oMf[model.getFrameId("foot_left")].translation
    right = data.oMf[model.getFrameId("foot_right")].translation
    assert left[1] == pytest.approx(right[1])  # both feet on one ground line
    assert left[0] == pytest.approx(-right[0])  # symmetric
    assert left[1] < 0  # below the middle link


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


def test_errors_share_one_base_class():
    for error in (DimensionError, FrameError, LimitError, ModelError):
        assert issubclass(error, DynmanipError)


def test_bad_inputs_raise_clear_errors():
    model = ready_robot("planar_rrr").model
    with pytest.raises(ModelError, match=r"pinocchio\.Model"):
        Robot("not a model")
    with pytest.raises(LimitError, match="positive"):
        Robot(model, torque_limits=[0.5, -1.0, 0.5])
    with pytest.raises(DimensionError, match="give 3 values"):
        Robot(model, torque_limits=[0.5, 0.5])
    with pytest.raises(LimitError, match="lower limit above upper"):
        Robot(model, position_limits=([0, 1, 0], [1, 0, 1]))
    with pytest.raises(DimensionError, match="list of 3 numbers"):
        Robot(model, position_limits=([0, 0], [1, 1]))
    with pytest.raises(ModelError, match="unknown joints"):
        Robot(model, actuated=["elbow"])
    with pytest.raises(FrameError, match="unknown frame 'hand'"):
        Robot(model, contacts=[Contact.point("hand")])
    with pytest.raises(DimensionError, match="gravity"):
        Robot(model, gravity=[0, 1])
    robot = Robot(model, torque_limits=0.5)
    with pytest.raises(FrameError, match="tip"):  # the message lists the frames there are
        robot.point("hand")
    with pytest.raises(DimensionError, match="axes"):
        PointOfInterest("tip", "xw")
    with pytest.raises(DimensionError, match="axes"):
        PointOfInterest("com", "rz")
    with pytest.raises(DimensionError, match="list of 3 numbers"):
        robot.check_configuration([0.0, 1.0])
    with pytest.raises(DimensionError, match="finite"):
        robot.check_configuration([0.0, np.nan, 1.0])
    with pytest.raises(FrameError):
        robot.symbolic.frame("hand")


def test_missing_urdf_torque_limits_are_reported():
    model = pin.buildSampleModelManipulator()
    model.effortLimit[:] = 0.0
    with pytest.raises(LimitError, match="torque_limits="):
        Robot(model)


def test_gravity_switch():
    model = ready_robot("planar_rrr").model
    on = Robot(model, gravity=[0, -9.81, 0])
    off = Robot(model, gravity=False)
    q, v = np.zeros(3), np.zeros(3)
    assert np.abs(np.array(off.symbolic.h(q, v))).max() == 0
    # Gravity torque at joint 1 with the arm stretched along x: g Σ m_i x_i = 9.81 (0.5+1.5+2.5).
    assert float(on.symbolic.h(q, v)[0]) == pytest.approx(9.81 * 4.5)


def _ur5_urdf() -> str:
    import example_robot_data

    return pathlib.Path(example_robot_data.ROBOTS["ur5"]().df_path).read_text()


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
    from optimizer.io.schema import ProblemDoc, parse

    with pytest.raises(SchemaError, match="exactly one of 'name' and 'urdf'"):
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


def test_every_example_robot_data_robot():
    """Every robot example-robot-data ships loads by name with inferred defaults and gives finite
    metrics at a valid configuration, or a typed error that says what to give."""
    from optimizer import DynmanipError, LimitError, dynamic_manipulability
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
