"""The resolver on Yoshikawa's index against pink's ManipulabilityTask (issue 30's oracle).

pink 4.4 (a test oracle): a position-only FrameTask on Panda's hand and a ManipulabilityTask
(position rows), DAQP, 200 ticks of 10 ms from the ready pose, the same hand target (where the
ready pose puts the hand). pink trades the hand's error against the index by its costs: with the
hand held to 3e-8 m (position cost 1000) it reaches 0.07674810 after 200 ticks, 1.1e-7 above
the resolver's 0.07674809: what its 2.8e-8 m off the target buys. On the exact task, IPOPT from
pink's final configuration finds the resolver's value to 1e-9, so the resolver must reach at
least that optimum (and pink's index to 5e-7, pink's hand error's worth).
"""

import numpy as np
import pinocchio as pin
import pytest

from optimizer import Resolver, optimize_configuration
from optimizer.objectives.oracle import numeric_quantities
from problems.optimization import PANDA_READY, panda_problem

pink = pytest.importorskip("pink", reason="pin-pink (the test extra) is not installed")

DT, TICKS = 0.01, 200


def _index(problem, q):
    J = numeric_quantities(problem, q)[0].J.full()
    return float(np.prod(np.linalg.svd(J, compute_uv=False)))


def _hand_error(problem, q):
    model = problem.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    hand = data.oMf[model.getFrameId("panda_hand")].translation
    return float(np.abs(hand - problem.target).max())


def test_the_resolver_reaches_at_least_pinks_index_with_the_hand_held():
    from pink.tasks import FrameTask, ManipulabilityTask

    problem = panda_problem().maximize("yoshikawa")
    model = problem.robot.model
    hand = FrameTask("panda_hand", position_cost=1000.0, orientation_cost=0.0)
    hand.set_target(pin.SE3(np.eye(3), problem.target))
    manipulability = ManipulabilityTask("panda_hand", model, mask="position")
    configuration = pink.Configuration(model, model.createData(), PANDA_READY.copy())
    for _ in range(TICKS):
        velocity = pink.solve_ik(configuration, [hand, manipulability], DT, solver="daqp")
        configuration.integrate_inplace(velocity, DT)
    theirs, their_error = _index(problem, configuration.q), _hand_error(problem, configuration.q)
    resolver = Resolver(problem, velocity_limits=model.velocityLimit, dt=DT)
    for _ in range(TICKS):
        tick = resolver.step()
    ours, our_error = _index(problem, resolver.q), _hand_error(problem, resolver.q)
    optimum = optimize_configuration(problem.start_from(resolver.q), starts=1, method="ipopt")
    theirs_held = optimize_configuration(problem.start_from(configuration.q), starts=1,
                                         method="ipopt")  # fmt: skip
    print(f"after {TICKS} ticks: dynmanip {ours:.10f} (hand {our_error:.1e} m), pink "
          f"{theirs:.10f} (hand {their_error:.1e} m); IPOPT from each: {optimum.value:.10f}, "
          f"{theirs_held.value:.10f}")  # fmt: skip
    assert their_error < 1e-6  # pink held the hand too: the same task
    assert our_error < 1e-10
    assert tick.value == pytest.approx(ours, rel=1e-12)
    assert ours >= theirs * (1 - 5e-7)
    assert theirs_held.status == "optimal" and ours >= theirs_held.value * (1 - 1e-9)
    assert optimum.status == "optimal"
    assert ours == pytest.approx(optimum.value, rel=1e-9)
    assert ours > _index(problem, PANDA_READY) * 1.003  # it ascended from the ready pose
