"""MuJoCo MJCF robots (issue 17, item 3).

The same numbers as the same robot in URDF, and the checks URDF text gets (size, depth, no file
read beyond the document).
"""

import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import run

from optimizer import ModelError, TorqueBounds, ellipsoid, state
from optimizer.io.schema import RobotDoc
from optimizer.model.loader import load_robot

#: A planar two-link arm (lengths 1 and 0.8, masses 2 and 1.5), angles in radians.
MJCF = """<mujoco model="arm2">
  <compiler angle="radian"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 0 1" range="-3 3"/>
      <inertial pos="0.5 0 0" mass="2" diaginertia="0.01 0.17 0.17"/>
      <body name="link2" pos="1 0 0">
        <joint name="j2" type="hinge" axis="0 0 1" range="-2.5 2.5"/>
        <inertial pos="0.4 0 0" mass="1.5" diaginertia="0.01 0.08 0.08"/>
        <site name="tip" pos="0.8 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""

URDF = """<robot name="arm2">
  <link name="base"/>
  <link name="link1"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.17" izz="0.17" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="link2"><inertial><origin xyz="0.4 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" iyy="0.08" izz="0.08" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="4" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="3" velocity="1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="link2"/><child link="tip"/>
    <origin xyz="0.8 0 0"/></joint>
</robot>"""

Q = np.array([0.4, -1.1])


def test_an_mjcf_robot_equals_the_same_robot_in_urdf():
    mjcf = load_robot(RobotDoc(mjcf=MJCF, torque_limits=[4.0, 3.0]))
    urdf = load_robot(RobotDoc(urdf=URDF))
    assert (mjcf.nq, mjcf.lower.tolist(), mjcf.upper.tolist()) == (2, [-3, -2.5], [3, 2.5])
    Mm = pin.crba(mjcf.model, mjcf.model.createData(), Q)
    Mu = pin.crba(urdf.model, urdf.model.createData(), Q)
    np.testing.assert_allclose(np.triu(Mm), np.triu(Mu), rtol=1e-12, atol=1e-12)
    em = ellipsoid(state(mjcf, mjcf.point("tip", "xy"), Q), TorqueBounds())
    eu = ellipsoid(state(urdf, urdf.point("tip", "xy"), Q), TorqueBounds())
    np.testing.assert_allclose(em.A, eu.A, rtol=1e-12, atol=1e-12)
    assert em.length([1.0, 0.0]) == pytest.approx(eu.length([1.0, 0.0]), rel=1e-12)


def test_mjcf_from_the_command_line_and_a_document(capsys, tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(MJCF)
    base = ["--point", "tip", "--axes", "xy", "--q", *Q, "--direction", 1, 0]
    code, out, err = run(capsys, "metrics", "--mjcf", path, "--torque-limits", 4, 3, *base)
    assert code == 0, err
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(URDF)
    _, reference, _ = run(capsys, "metrics", "--urdf", urdf, *base)
    assert json.loads(out)["length"] == pytest.approx(json.loads(reference)["length"], rel=1e-12)
    code, _, err = run(capsys, "metrics", "--mjcf", path, *base)  # MJCF actuators are not read
    assert code == 1 and "--torque-limits" in err
    problem = tmp_path / "problem.json"
    problem.write_text(json.dumps({
        "robot": {"mjcf": MJCF, "torque_limits": [4, 3]},
        "point": {"frame": "tip", "axes": "xy"},
        "objective": {"type": "length", "directions": [[1, 0]]},
    }))  # fmt: skip
    code, out, err = run(capsys, "optimize", problem, "--starts", 4)
    assert code == 0, err
    assert json.loads(out)["status"] == "optimal"


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (MJCF.replace("<worldbody>", '<include file="other.xml"/><worldbody>'), "refers to a file"),
        (MJCF.replace("<worldbody>", '<asset><mesh name="m" file="/etc/passwd"/></asset>'
                      "<worldbody>"), "'m' refers to a file"),
        ('<!DOCTYPE m [<!ENTITY a "aaaa">]><mujoco>&a;</mujoco>', "entity"),
        (URDF, "the root element is <robot>"),
        ("<mujoco><worldbody/></mujoco>", "no <worldbody> with a <body>"),
        ("<mujoco><worldbody>" + '<body><inertial mass="1" '
         'diaginertia="1 1 1" pos="0 0 0"/>' * 130 + "</body>" * 130 + "</worldbody></mujoco>",
         "130 deep"),
        ("<mujoco><worldbody>" + '<body><joint type="hinge"/><inertial mass="1" '
         'diaginertia="1 1 1" pos="0 0 0"/>' * 130 + "</body>" * 130 + "</worldbody></mujoco>",
         "130 joints; at most 128 moving joints"),
        ("<mujoco><worldbody><body>", "cannot parse"),
    ],
)
def test_mjcf_text_is_checked_before_pinocchio_reads_it(text, words):
    with pytest.raises(ModelError, match="mjcf: ") as error:
        load_robot(RobotDoc(mjcf=text, torque_limits=[1.0]))
    assert words in str(error.value)
