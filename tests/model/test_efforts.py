"""Placeholder efforts are not torque limits (issue 16, item 5).

``dynmanip robots solo12`` reported its URDF's 1000 N·m as usable limits (its actuators give about
2.7 N·m), and Baxter's 50000 and pybullet's KUKA 300 were taken as real.
"""

import json
import pathlib

import numpy as np
import pinocchio as pin
import pytest
from helpers import run

from optimizer import LimitError, Robot
from optimizer.model.loader import load_robot


@pytest.mark.parametrize("name", ["solo12", "baxter", "bolt"])
def test_placeholder_efforts_of_example_robot_data_robots_are_refused(name):
    with pytest.raises(LimitError, match=r"placeholders.*give torque_limits"):
        load_robot(name)


def test_pybullets_iiwa_300_on_every_joint_is_a_placeholder_on_the_wrist():
    import pybullet_data

    urdf = pathlib.Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    with pytest.raises(LimitError, match=r"coordinates \[4, 5, 6\]"):
        Robot(model)
    datasheet = (320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0)
    assert tuple(Robot(model, torque_limits=datasheet).torque_limits) == datasheet


@pytest.mark.parametrize("name, first", [("panda", 87.0), ("ur5", 150.0), ("talos", 100.0)])
def test_real_efforts_are_kept(name, first):
    robot = load_robot(name)
    assert robot.torque_limits[0] == first


def test_the_ready_solo12_reports_its_real_limits(capsys):
    code, out, _ = run(capsys, "robots", "solo12")
    assert code == 0
    entry = json.loads(out)[0]
    assert entry["usable_limits"] and np.allclose(entry["torque_limits"], 2.7)
