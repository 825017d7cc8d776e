"""Held contacts hold at every tick, whatever the target (issue 28, item 2).

Solo12's feet stayed up to 1.8 mm off over 400 ticks toward a CoM target 1 m above reach, and its
ticks never settled (each of the last 100 moved by the whole 0.2 trust region); Talos' soles
slipped up to 1.3 cm after a large target jump. A relaxed tick relaxes the objective and the
task, never the contacts: checked here with numeric pinocchio on the held axes at every tick.
"""

import itertools

import numpy as np
import pinocchio as pin

from optimizer import Resolver
from problems.optimization import example2, solo12_problem, talos_problem

#: The issue's bound on a held contact's drift (m, rad): the resolver's HELD.
HELD = 1e-8


def contact_error(problem, q) -> float:
    """The largest held coordinate's distance from where the problem holds it (m or rad)."""
    model = problem.robot.model
    now, then = model.createData(), model.createData()
    pin.framesForwardKinematics(model, now, q)
    pin.framesForwardKinematics(model, then, problem.hold)
    worst = 0.0
    for contact in problem.robot.contacts:
        f = model.getFrameId(contact.frame)
        a, b = then.oMf[f], now.oMf[f]
        linear = [r for r in contact.rows if r < 3]
        worst = max(worst, np.abs((b.translation - a.translation)[linear]).max(initial=0.0))
        angular = [r - 3 for r in contact.rows if r >= 3]
        if angular:
            worst = max(worst, np.abs(pin.log3(a.rotation.T @ b.rotation)[angular]).max())
    return worst


def com_of(problem, q) -> np.ndarray:
    model = problem.robot.model
    return pin.centerOfMass(model, model.createData(), q).copy()


def test_solo12_toward_a_com_target_above_reach_holds_its_feet_and_settles():
    problem = solo12_problem()
    resolver = Resolver(problem)
    target = com_of(problem, problem.reference) + np.array([0.0, 0.0, 1.0])
    ticks = [resolver.step(target) for _ in range(400)]
    assert all(t.status == "relaxed" for t in ticks)  # the target is out of reach throughout
    assert max(contact_error(problem, t.q) for t in ticks) <= HELD
    model = problem.robot.model
    moves = [np.abs(pin.difference(model, a.q, b.q)).max() for a, b in itertools.pairwise(ticks)]
    assert max(moves[-50:]) < 1e-8  # settled: not the whole 0.2 trust region
    last = [t.value for t in ticks[-10:]]
    assert max(last) - min(last) <= 1e-9 * last[0]
    assert com_of(problem, ticks[-1].q)[2] > com_of(problem, problem.reference)[2] + 0.05


def test_talos_soles_hold_through_large_target_jumps():
    problem = talos_problem()
    resolver = Resolver(problem)
    com = com_of(problem, problem.reference)
    jump = np.array([0.3, 0.2, -0.2])
    errors = []
    for i in range(200):
        tick = resolver.step(com + (jump if (i // 50) % 2 else 0.0))
        assert tick.status in ("sqp", "relaxed")
        errors.append(contact_error(problem, tick.q))
    assert max(errors) <= HELD


def test_a_measured_state_off_its_contacts_is_brought_back_onto_them():
    """From feet 2 mm off (a measured state), each tick halves the error until it is held."""
    problem = solo12_problem()
    resolver = Resolver(problem)
    q = problem.reference.copy()
    q[7:] += 0.01  # every leg joint: the feet move by millimetres
    assert contact_error(problem, q) > 1e-3
    tick = resolver.step(q=q)
    errors = [contact_error(problem, tick.q)]
    for _ in range(5):
        errors.append(contact_error(problem, resolver.step().q))
    assert errors[0] <= 0.5 * contact_error(problem, q)
    assert errors[-1] <= HELD


def test_an_unreachable_target_settles_at_the_nearest_point():
    """The RRR (links 1 m) toward (0, 5): the ℓ1-nearest reachable point is (0, 3), stretched up.

    The ticks settle where the merit ``f + PENALTY · |g|₁`` is least: the nearest point moved off
    it by what the objective's weight (1/PENALTY) buys, here 5e-4 m of 2 m.
    """
    problem = example2("d1")
    resolver = Resolver(problem)
    ticks = [resolver.step((0.0, 5.0)) for _ in range(400)]
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, ticks[-1].q)
    tip = data.oMf[model.getFrameId("tip")].translation[:2]
    assert np.abs(tip - [0.0, 3.0]).max() < 1e-3
    assert np.abs(ticks[-1].q - ticks[-50].q).max() < 1e-8
    assert ticks[-1].status == "relaxed"
