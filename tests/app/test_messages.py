"""Messages that name the flag or the field and tell the cause (issue 28, item 11).

Each case was a message that named neither the flag nor the true cause, or a status that hid an
input error.
"""

import sys

import pytest
from helpers import run

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1] / "model"))
from test_mjcf import MJCF
from test_urdf import INERTIAL, chain

from optimizer import DesignError, FrameError, ModelError
from optimizer.app.exits import EXIT_ERROR
from optimizer.design import Budget, Design
from optimizer.io.schema import RobotDoc
from problems import load_robot
from problems.design import RRR_LENGTHS
from problems.robots import planar_rrr


@pytest.mark.parametrize(
    "flags",
    [
        ["--robot", "solo12", "--contact", "nope:xyz", "--point", "com"],
        ["--robot", "solo12", "--contact", "nope:xyz", "--mu", "0.5", "--point", "com"],
        ["--robot", "planar_rrr", "--contact", "nope:xy", "--point", "tip"],
    ],
)
def test_an_unknown_contact_frame_names_the_contact_flag(capsys, flags):
    code, _, err = run(capsys, "metrics", *flags, "--quiet")
    assert code == EXIT_ERROR
    assert "--contact[0].frame: unknown frame 'nope'" in err


def test_an_unknown_contact_frame_names_the_document_field():
    with pytest.raises(FrameError, match=r"contacts\[1\]\.frame: unknown frame 'nope'"):
        load_robot(RobotDoc(name="solo12", contacts=[{"frame": "FL_FOOT"}, {"frame": "nope"}]))


def _heavy(mass: str) -> str:
    light = INERTIAL.format(m="1.0", i="1e-3")
    return chain(3).replace(f'<link name="l2">{light}', f'<link name="l2">'
                            f"{INERTIAL.format(m=mass, i='1e-3')}")  # fmt: skip


@pytest.mark.parametrize("mass", ["1e300", "1e20"])
def test_a_huge_mass_is_out_of_scale_not_massless(mass):
    with pytest.raises(ModelError, match="ill-conditioned") as error:
        load_robot(RobotDoc(urdf=_heavy(mass)))
    assert "moves no mass" not in str(error.value) and "j1" in str(error.value)


def test_a_massless_chain_end_is_still_called_massless():
    text = chain(2).replace(f'<link name="l2">{INERTIAL.format(m="1.0", i="1e-3")}',
                            '<link name="l2">')  # fmt: skip
    with pytest.raises(ModelError, match="joint 'j1' moves no mass"):
        load_robot(RobotDoc(urdf=text))


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        (('<link name="l2">', '<link name="l1">'), "link 'l1' is not unique"),
        (('<joint name="j1"', '<joint name="j0"'), "joint 'j0' is not unique"),
        (('<child link="l2"/>', '<child link="zz"/>'), "child link [zz] of joint [j1] not found"),
    ],
)
def test_urdfdoms_reason_is_in_the_error(capsys, tmp_path, change, reason):
    text = chain(2).replace(*change)
    with pytest.raises(ModelError, match="cannot parse the URDF text") as error:
        load_robot(RobotDoc(urdf=text))
    assert reason in str(error.value)
    (tmp_path / "bad.urdf").write_text(text)
    code, _, err = run(capsys, "metrics", "--urdf", tmp_path / "bad.urdf", "--point", "l2")
    assert code == EXIT_ERROR and reason in err


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (('mass="2"', 'mass="nan"'), "<inertial> of <body> 'link1': mass='nan'"),
        (('mass="1.5"', 'mass="heavy"'), "<inertial> of <body> 'link2': mass='heavy'"),
        (('range="-3 3"', 'range="-3 inf"'), "<joint> 'j1': range='-3 inf'"),
        (('diaginertia="0.01 0.17 0.17"', 'diaginertia="0.01 nan 0.17"'), "diaginertia="),
    ],
)
def test_an_mjcf_number_that_is_not_finite_is_named(change, words):
    with pytest.raises(ModelError, match="is not a list of finite numbers") as error:
        load_robot(RobotDoc(mjcf=MJCF.replace(*change), torque_limits=[1.0]))
    assert words in str(error.value)


def test_a_capability_whose_contact_holds_the_point_is_a_model_error(capsys):
    code, out, err = run(capsys, "optimize", "--robot", "solo12", "--mu", "0.5", "--point",
                         "FL_FOOT", "--direction", 0, 0, 1, "--objective", "capability",
                         "--starts", 2, "--quiet")  # fmt: skip
    assert code == EXIT_ERROR and out == ""
    assert "'FL_FOOT' is held by the contact at 'FL_FOOT'" in err


@pytest.mark.parametrize(("budget", "extent"), [(10.0, "[1.5, 4.5]"), (1.0, "[1.5, 4.5]")])
def test_a_budget_the_bounds_cannot_meet_is_refused_naming_it(budget, extent):
    bounds = {name: (0.5, 1.5) for name in RRR_LENGTHS}
    with pytest.raises(DesignError, match=r"budgets\[0\]") as error:
        Design(planar_rrr(), bounds, budgets=[Budget(RRR_LENGTHS, equal=budget)])
    assert f"lies in {extent}, so it can never equal {budget:g}" in str(error.value)
    weighted = Budget(RRR_LENGTHS, equal=-1.0, weights=(1.0, -2.0, 1.0))
    Design(planar_rrr(), bounds, budgets=[weighted])  # within [-2, 2]: accepted
    product = Budget(RRR_LENGTHS, kind="product", equal=4.0)
    with pytest.raises(DesignError, match=r"lies in \[0.125, 3.375\]"):
        Design(planar_rrr(), bounds, budgets=[product])


def test_locking_a_joint_keeps_the_other_joints_limits(capsys):
    robot = load_robot(RobotDoc(name="solo12", lock=["FL_*"]))
    assert robot.k == 9 and robot.torque_limits.tolist() == [2.7] * 9
    panda = load_robot(RobotDoc(name="panda", lock=["panda_joint7"]))
    assert panda.torque_limits.tolist() == [87.0] * 4 + [12.0] * 2
    code, _, err = run(capsys, "metrics", "--robot", "solo12", "--lock", "FL_*", "--point",
                         "com", "--quiet")  # fmt: skip
    assert code == 0, err
