"""Joint kinds read from the model, not from coordinate counts (issue 28, item 1).

A ball joint's quaternion, a planar base's and an unbounded revolute's (cos, sin) pair, a
free-flyer's quaternion: sampled on their manifold, checked for unit norm in every entry point, and
a composite joint of an unknown layout refused.
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import run

from optimizer import DimensionError, ModelError, Robot, TorqueBounds, ellipsoid, state
from optimizer.dynamics.batch import BatchMetric
from optimizer.io.schema import RobotDoc
from optimizer.model.joints import check_units, joint_layouts, unit_error
from optimizer.model.loader import load_robot

BALL = """<mujoco model="ballarm">
  <worldbody>
    <body name="upper" pos="0 0 0">
      <joint name="shoulder" type="ball"/>
      <inertial pos="0 0 -0.25" mass="2" diaginertia="0.05 0.05 0.01"/>
      <body name="lower" pos="0 0 -0.5">
        <joint name="elbow" type="hinge" axis="0 1 0" range="-2.5 2.5"/>
        <inertial pos="0 0 -0.2" mass="1" diaginertia="0.02 0.02 0.005"/>
        <site name="tip" pos="0 0 -0.4"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def ball_robot():
    return load_robot(RobotDoc(mjcf=BALL, torque_limits=[20.0, 20.0, 20.0, 10.0]))


def mixed_model():
    """A planar base, a ball, an unbounded revolute and a prismatic joint in one chain."""
    model = pin.Model()
    inertia = pin.Inertia(1.0, np.array([0.0, 0.0, -0.1]), np.diag([0.02, 0.02, 0.01]))
    parent = 0
    for name, joint in (
        ("base", pin.JointModelPlanar()),
        ("ball", pin.JointModelSpherical()),
        ("spin", pin.JointModelRUBZ()),
        ("slide", pin.JointModelPZ()),
    ):
        parent = model.addJoint(parent, joint, pin.SE3(np.eye(3), np.array([0, 0, -0.3])), name)
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        frame = model.addJointFrame(parent, -1)
        model.addBodyFrame(name + "_body", parent, pin.SE3.Identity(), frame)
    model.lowerPositionLimit = np.full(model.nq, -1.0)
    model.upperPositionLimit = np.full(model.nq, 1.0)
    return model


def test_the_kinds_come_from_the_joint_types():
    kinds = [(j.name, j.kind, j.unit_kind) for j in joint_layouts(mixed_model())]
    assert kinds == [
        ("base", "planar", "(cos, sin) pair"),
        ("ball", "spherical", "quaternion"),
        ("spin", "unbounded_revolute", "(cos, sin) pair"),
        ("slide", "euclidean", ""),
    ]
    layouts = joint_layouts(ball_robot().model)
    assert [(j.kind, j.unit.start, j.unit.stop) for j in layouts] == [
        ("spherical", 0, 4),
        ("euclidean", 4, 4),
    ]


@pytest.mark.parametrize("maker", [ball_robot, lambda: Robot(mixed_model(), torque_limits=[5.0])])
def test_random_configurations_are_on_the_manifold(maker):
    robot = maker()
    Q = robot.random_configurations(np.random.default_rng(0), 500)
    assert unit_error(robot.model, Q).max() < 1e-12
    for q in Q[:20]:  # pinocchio agrees: a normalised configuration is itself
        np.testing.assert_allclose(pin.normalize(robot.model, q), q, atol=1e-12)
    for layout in joint_layouts(robot.model):  # Euclidean coordinates within the limits
        e = layout.euclidean
        assert np.all(Q[:, e] >= robot.lower[e]) and np.all(Q[:, e] <= robot.upper[e])


def test_a_ball_joint_quaternion_spans_rotations():
    """Uniform on the sphere: the rotation angles of the draws reach past π/2 (not one axis)."""
    robot = ball_robot()
    Q = robot.random_configurations(np.random.default_rng(1), 400)
    angles = [np.linalg.norm(pin.log3(pin.Quaternion(q[:4]).matrix())) for q in Q]
    assert max(angles) > 2.5 and np.std(Q[:, :3], axis=0).min() > 0.3


def test_a_non_unit_quaternion_of_a_ball_joint_is_refused_everywhere():
    robot = ball_robot()
    q = np.array([1.0, 0.0, 0.0, 1.0, 0.3])  # norm √2
    with pytest.raises(DimensionError, match=r"quaternion .* of joint 'shoulder'"):
        state(robot, robot.point("tip"), q)
    with pytest.raises(DimensionError, match="quaternion"):
        BatchMetric(robot, robot.point("tip"), "length", TorqueBounds())(q[None, :], [0, 0, 1])
    unit = np.array([0.0, 0.0, 0.0, 1.0, 0.3])
    e = ellipsoid(state(robot, robot.point("tip"), unit), TorqueBounds())
    assert np.all(np.isfinite(e.radii))


@pytest.mark.parametrize("block", [slice(0, 2), slice(2, 4)])
def test_non_unit_pairs_of_a_planar_base_and_unbounded_joint_are_refused(block):
    model = mixed_model()
    q = pin.neutral(model)
    q[block] *= 1.5 if block.start == 2 else 1.0
    if block.start == 0:  # the planar base's pair is coordinates 2–3
        q[2:4] = [1.0, 1.0]
    with pytest.raises(DimensionError, match=r"\(cos, sin\) pair"):
        check_units(model, q, "q")


def test_a_composite_joint_of_an_unknown_layout_is_refused():
    model = pin.Model()
    composite = pin.JointModelComposite(pin.JointModelSpherical())
    composite.addJoint(pin.JointModelRX())
    joint = model.addJoint(0, composite, pin.SE3.Identity(), "odd")
    model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(ModelError, match=r"'odd'.*layout"):
        Robot(model, torque_limits=[1.0])


def test_the_cli_refuses_a_non_unit_ball_quaternion(tmp_path, capsys):
    path = tmp_path / "ball.xml"
    path.write_text(BALL)
    flags = ["--torque-limits", "20", "20", "20", "10", "--point", "tip"]
    code, _, err = run(capsys, "metrics", "--mjcf", path, *flags, "--q", 1, 0, 0, 1, 0.3)
    assert code == 1 and "quaternion" in err and "shoulder" in err
