"""URDF text from a user is checked before Pinocchio's parser sees it (issue 16, item 2).

A deep chain that crashed urdfdom, a chain whose symbolic build would exhaust memory, and inertials
that urdfdom silently drops are refused with a typed error naming the limit or the link.
"""

import subprocess
import sys

import pytest

from optimizer import ModelError
from optimizer.io.schema import RobotDoc
from optimizer.model.loader import load_robot
from optimizer.model.urdf import MAX_DEPTH, MAX_DOFS, MAX_LINKS

INERTIAL = '<inertial><mass value="{m}"/><inertia ixx="{i}" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>'  # noqa: E501


def chain(n: int, kind: str = "revolute", mass="1.0", ixx="1e-3", inertial=True) -> str:
    body = INERTIAL.format(m=mass, i=ixx) if inertial else ""
    links = [f'<link name="l{i}">{body}</link>' for i in range(n + 1)]
    joints = [
        f'<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>'
        f'<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
        for i in range(n)
    ]
    return f'<robot name="chain">{"".join(links)}{"".join(joints)}</robot>'


def test_a_small_chain_loads():
    robot = load_robot(RobotDoc(urdf=chain(3)))
    assert robot.nv == 3 and robot.model.inertias[1].mass == pytest.approx(1.0)


def test_a_deep_chain_of_fixed_joints_is_refused_and_would_have_crashed_the_parser():
    """A 5000-link chain of fixed joints (about 500 KB) segfaulted ``pin.buildModelFromXML``."""
    text = chain(5000, "fixed", inertial=False)
    assert len(text) < 1024 * 1024  # within the inline-URDF size limit
    with pytest.raises(ModelError, match=f"at most {MAX_LINKS} links"):
        load_robot(RobotDoc(urdf=text))
    crash = "import sys, pinocchio as pin; pin.buildModelFromXML(sys.stdin.read())"
    done = subprocess.run([sys.executable, "-c", crash], input=text, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode != 0  # what the check keeps from the service, the CLI and files


def test_a_long_moving_chain_is_refused_before_its_symbolic_build():
    with pytest.raises(ModelError, match=f"at most {MAX_DOFS} are accepted"):
        load_robot(RobotDoc(urdf=chain(MAX_DOFS + 1)))


def test_a_chain_deeper_than_the_limit_is_refused():
    text = chain(MAX_DEPTH + 1, "fixed")
    with pytest.raises(ModelError, match=f"deeper than {MAX_DEPTH}"):
        load_robot(RobotDoc(urdf=text))


@pytest.mark.parametrize(
    "mass, ixx, what",
    [("nan", "1e-3", "mass"), ("heavy", "1e-3", "mass"), ("1.0", "nan", "inertia"),
     ("inf", "1e-3", "mass"), ("-1", "1e-3", "negative")],
)  # fmt: skip
def test_unparsable_inertials_are_refused_naming_the_link(mass, ixx, what):
    """Urdfdom skipped such an inertial block: a massless-link robot was optimised as optimal."""
    with pytest.raises(ModelError, match=rf"link 'l0'.*{what}|{what}.*link 'l0'|link 'l0'"):
        load_robot(RobotDoc(urdf=chain(2, mass=mass, ixx=ixx)))


def test_entities_are_refused():
    bomb = '<!DOCTYPE r [<!ENTITY a "aaaaaaaa">]><robot name="r">&a;</robot>'
    with pytest.raises(ModelError, match="entity"):
        load_robot(RobotDoc(urdf=bomb))
