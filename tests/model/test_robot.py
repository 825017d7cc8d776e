"""The robot model (eq 1–2).

The paper's planar robots, typed errors for bad models, contacts, quaternions and extreme values,
gravity (optimizer.model.robot).
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import ready_robot

import problems
from optimizer import (
    AccelerationBounds,
    Contact,
    DimensionError,
    DynmanipError,
    FrameError,
    LimitError,
    ModelError,
    PointOfInterest,
    Robot,
    WeightingError,
    dynamic_manipulability,
    state,
)
from problems import planar_quadruped, planar_rrr
from problems.optimization import SOLO12_STANDING


# 5 ------------------------------------------------------------------------------------------
def test_05_bad_contacts_are_model_errors():
    model = ready_robot("planar_rrr").model
    robot = Robot(model, contacts=[Contact.point("tip")])  # z of a planar robot cannot move
    with pytest.raises(ModelError, match=r"'tip'.*rank deficient"):
        dynamic_manipulability(robot, robot.point("joint2", "xy"), [0.3, 0.4, 0.5])
    planar = Robot(model, contacts=[Contact.planar("tip")])
    with pytest.raises(ModelError, match=r"point: 'tip' is held by the contact at 'tip'"):
        dynamic_manipulability(planar, planar.point("tip", "xy"), [0.3, 0.4, 0.5])
    with pytest.raises(ModelError, match="held by the contact"):
        dynamic_manipulability(
            planar, planar.point("tip", "xy"), [0.3, 0.4, 0.5], weighting=AccelerationBounds()
        )
    with pytest.raises(ModelError, match="second time"):
        Robot(model, contacts=[Contact.planar("tip"), Contact.planar("tip", "xy")])


# 6 ------------------------------------------------------------------------------------------
def test_06_quaternions_and_cos_sin_pairs_must_be_unit():
    solo = ready_robot("solo12")
    q = SOLO12_STANDING.copy()
    q[3:7] = [0, 0, 1, 1]
    with pytest.raises(DimensionError, match=r"q: the quaternion .* norm 1\.41"):
        dynamic_manipulability(solo, solo.point("com"), q)
    q[3:7] = 0
    with pytest.raises(DimensionError, match="quaternion"):
        dynamic_manipulability(solo, solo.point("com"), q)
    quad = planar_quadruped()
    with pytest.raises(DimensionError, match="cos, sin"):
        state(quad, quad.point("middle", "xy"), [0, 0, 0, 0, -1, 1, -2, -1])


# 7 ------------------------------------------------------------------------------------------
def test_07_extreme_values_are_refused():
    robot = ready_robot("planar_rrr")
    tip = robot.point("tip", "xy")
    with pytest.raises(DimensionError, match="v: entries must lie within"):
        dynamic_manipulability(robot, tip, [0.3, 0.4, 0.5], v=[1e200, 0, 0])
    with pytest.raises(LimitError, match="torque_limits"):
        Robot(robot.model, torque_limits=[1e300] * 3)
    for norm in (1e-200, 1e200, float("nan"), "1"):
        with pytest.raises(WeightingError, match="norm"):
            AccelerationBounds(norm=norm)
    with pytest.raises(ModelError, match=r"singular.*'joint3'"):
        planar_rrr(masses=(1.0, 1.0, 0.0))
    with pytest.raises(ModelError, match="mass"):
        planar_rrr(masses=(1.0, -1.0, 1.0))
    model = pin.buildSampleModelManipulator()  # no effort limits: pinocchio's max-float
    model.effortLimit[:] = np.finfo(float).max
    with pytest.raises(LimitError, match="torque_limits="):
        Robot(model)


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


def test_gravity_switch():
    model = ready_robot("planar_rrr").model
    on = Robot(model, gravity=[0, -9.81, 0])
    off = Robot(model, gravity=False)
    q, v = np.zeros(3), np.zeros(3)
    assert np.abs(np.array(off.symbolic.h(q, v))).max() == 0
    # Gravity torque at joint 1 with the arm stretched along x: g Σ m_i x_i = 9.81 (0.5+1.5+2.5).
    assert float(on.symbolic.h(q, v)[0]) == pytest.approx(9.81 * 4.5)
