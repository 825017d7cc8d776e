"""Any robot from the command line (issue 17, item 3).

Contacts, a floating base, torque limits and locked joints on named robots, and messages that name
the flag to change.
"""

import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import run

from optimizer import Contact, Robot, TorqueBounds, ellipsoid, state
from optimizer.app.cli import EXIT_ERROR
from optimizer.model.loader import _example_model

FEET = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]


@pytest.mark.slow  # figures at 200 dpi, a subprocess or a large robot
def test_contacts_on_a_named_robot_give_the_library_s_numbers(capsys):
    """``--contact`` was refused without ``--urdf``; go1 with its four feet held, at a given q."""
    model = _example_model("go1")
    q = pin.neutral(model)
    q[7:] = np.tile([0.0, 0.8, -1.6], 4)
    flags = [a for foot in FEET for a in ("--contact", f"{foot}:xyz")]
    code, out, err = run(capsys, "metrics", "--robot", "go1", *flags, "--point", "com",
                         "--q", *q, "--direction", 0, 0, 1)  # fmt: skip
    assert code == 0, err
    report = json.loads(out)
    robot = Robot(model, contacts=[Contact(f, "xyz") for f in FEET], name="go1")
    expected = ellipsoid(state(robot, robot.point("com"), q), TorqueBounds())
    assert report["length"] == pytest.approx(expected.length([0, 0, 1]), rel=1e-9)
    assert np.allclose(report["A"], expected.A, rtol=1e-9, atol=1e-12)
    # held feet change the answer: the same robot without them
    _, free, _ = run(capsys, "metrics", "--robot", "go1", "--point", "com", "--q", *q,
                     "--direction", 0, 0, 1)  # fmt: skip
    assert json.loads(free)["length"] != pytest.approx(report["length"], rel=1e-3)


def test_a_floating_base_on_a_named_fixed_base_robot(capsys):
    code, out, err = run(capsys, "robots", "ur5")
    fixed = json.loads(out)[0]
    model = _example_model("ur5", floating=True)
    assert model.joints[1].shortname() == "JointModelFreeFlyer" and model.nq == fixed["nq"] + 7
    from optimizer.model.loader import on_free_flyer
    from problems import panda

    code, out, err = run(capsys, "metrics", "--robot", "panda", "--floating", "--point",
                         "panda_hand", "--direction", 0, 0, 1)  # fmt: skip
    assert code == 0, err
    report, ready = json.loads(out), panda()
    robot = Robot(on_free_flyer(ready.model), torque_limits=ready.torque_limits, name="panda")
    assert robot.has_floating_base and len(report["q"]) == ready.nq + 7
    expected = ellipsoid(state(robot, robot.point("panda_hand"), report["q"]), TorqueBounds())
    assert report["length"] == pytest.approx(expected.length([0, 0, 1]), rel=1e-9)


def test_messages_name_the_command_line_flags(capsys):
    code, _, err = run(capsys, "metrics", "--robot", "ur5", "--point", "tool0",
                       "--torque-limits", 1, 2)  # fmt: skip
    assert code == EXIT_ERROR and err.startswith("dynmanip: error: --torque-limits: give 6 values")
    assert "torque_limits" not in err
    code, _, err = run(capsys, "metrics", "--robot", "baxter", "--point", "com")
    assert code == EXIT_ERROR and "give --torque-limits (k = 19" in err
    assert "torque_limits" not in err
    code, _, err = run(capsys, "metrics", "--robot", "ur5", "--point", "tool0", "--lock", "nope*")
    assert code == EXIT_ERROR and "--lock" in err and "'shoulder_pan_joint'" in err


def test_a_massless_finger_says_what_to_lock_and_locking_it_works(capsys):
    """Romeo's massless ``LFinger22`` made M singular, and the advice was to give it a mass."""
    code, _, err = run(capsys, "metrics", "--robot", "romeo", "--point", "com")
    assert code == EXIT_ERROR and "'LFinger22'" in err and "--lock JOINT" in err
    locks = ["LFinger*", "RFinger*", "LThumb*", "RThumb*", "LHand", "RHand"]
    flags = [a for lock in locks for a in ("--lock", lock)]
    code, out, err = run(capsys, "metrics", "--robot", "romeo", *flags, "--point", "LWristPitch",
                         "--direction", 1, 0, 0)  # fmt: skip
    assert code == 0, err
    report = json.loads(out)
    assert len(report["q"]) == 38 and report["length"] > 0 and not report["singular"]


def test_an_sdf_robot_says_the_real_cause(capsys):
    """For cassie, example-robot-data said "require pinocchio >= 3.0.0" with pinocchio 4."""
    code, _, err = run(capsys, "metrics", "--robot", "cassie", "--point", "com")
    assert code == EXIT_ERROR
    if hasattr(pin, "buildModelFromSdf"):
        pytest.skip("this pinocchio reads SDF")
    assert "SDF" in err and "without SDF support" in err and ">= 3.0.0" not in err


def test_a_ready_problem_is_varied_by_flags(capsys):
    """``optimize panda --direction 1 0 0`` was refused.

    The direction, target and reference vary a ready problem or a file; the robot, point and
    weighting stay its own.
    """
    code, out, err = run(capsys, "optimize", "example2_d1", "--target", 0.6, 1.4, "--direction",
                         1, 0, "--starts", 8, "--quiet")  # fmt: skip
    assert code == 0, err
    result = json.loads(out)
    assert result["parameters"] == {"target": [0.6, 1.4], "directions": [[1.0, 0.0]]}
    from problems.optimization import example2

    robot = example2("d1").robot
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.array(result["q"]))
    tip = data.oMf[robot.model.getFrameId("tip")].translation[:2]
    assert np.abs(tip - [0.6, 1.4]).max() < 1e-7
    code, _, err = run(capsys, "optimize", "example2_d1", "--point", "com", "--quiet")
    assert code == EXIT_ERROR and "--point" in err and "--direction, --target or --q" in err
