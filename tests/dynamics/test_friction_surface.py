"""Surface contacts with friction on a humanoid: Talos on two rectangular soles.

The theorem of the point feet holds for soles too (each corner's force in its pyramid), and the
polytope of the CoM is exact, inside the bilateral one.
"""

import numpy as np
import pytest
from helpers import ready_robot

from optimizer import Contact, Robot, capability, feasible_accelerations, state
from problems.robots import _load

SOLES = ("left_sole_link", "right_sole_link")


def talos(mu=None, limit=None, sole=(0.2, 0.1)):
    robot = ready_robot("talos")
    contacts = [Contact.surface(f) if mu is None else Contact.surface(f, mu=mu, sole=sole)
                for f in SOLES]  # fmt: skip
    if limit is None:
        return robot.with_contacts(contacts)
    return Robot(robot.model, torque_limits=[limit] * robot.k, contacts=contacts, name="talos")


def test_talos_com_capability_along_x_is_mu_g_on_soles():
    """μ g to 1e-5: the half-sitting pose tilts both soles by 2 mrad (c moves by 1.5e-6)."""
    robot = talos(mu=0.4, limit=1e5)
    q = _load("talos").q0
    c = capability(state(robot, robot.point("com", "xyz"), q), [1.0, 0.0, 0.0])
    assert c.value == pytest.approx(0.4 * 9.81, rel=1e-5)
    wrenches = c.reactions.reshape(2, 6)
    assert np.all(wrenches[:, 2] >= -1e-9)  # the soles push


def test_talos_friction_polytope_is_exact_and_inside_the_bilateral_one():
    q = _load("talos").q0
    friction = talos(mu=0.5)
    P = feasible_accelerations(state(friction, friction.point("com", "xyz"), q))
    bilateral = talos()
    B = feasible_accelerations(state(bilateral, bilateral.point("com", "xyz"), q))
    assert P.status == B.status == "exact"
    assert B.contains(P.vertices).all() and not P.contains(B.vertices).all()
