"""The real-time resolver.

Convergence to the NLP's optimum at a fixed target, paths, joint limits, singular states and bad
ticks (optimizer.realtime.resolver).
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import recheck

from optimizer import ProblemError, Resolver, dynamic_manipulability, optimize_configuration
from problems.optimization import example2, panda_problem


def tip(problem, q):
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    frame = problem.point.frame
    return data.oMf[model.getFrameId(frame)].translation[[["xyz".index(a)] for a in "xyz"]].ravel()


@pytest.mark.parametrize(
    "make, start",
    [
        (lambda: example2("d1"), None),
        (lambda: example2("d2"), None),
        (panda_problem, None),
        (lambda: example2("d1"), "second"),  # near the second local optimum (d = 1.904)
    ],
)
def test_fixed_target_converges_to_the_nlp_optimum(make, start):
    problem = make()
    if start == "second":
        second = optimize_configuration(problem).optima[1]
        problem = problem.start_from(np.clip(second.q + 0.05, problem.lower, problem.upper))
    resolver = Resolver(problem)
    ticks = [resolver.step() for _ in range(200)]
    last = ticks[-1]
    assert last.status == "sqp" and last.task_error <= 1e-8
    # The converged NLP from the configuration the resolver reached: the same branch.
    reference = optimize_configuration(problem.start_from(last.q), starts=1)
    recheck(problem, reference)
    assert last.value == pytest.approx(reference.value, rel=1e-3)
    assert np.abs(last.q - reference.q).max() < 1e-4
    if start == "second":
        assert last.value == pytest.approx(1.904, abs=2e-3)
    assert np.all(last.q >= problem.lower - 1e-12) and np.all(last.q <= problem.upper + 1e-12)
    # The metric ascended from where the resolver first met the task.
    first = next(t for t in ticks if t.status == "sqp" and t.task_error <= 1e-8)
    assert last.value >= first.value * (1 - 1e-9)


def test_a_moving_target_is_tracked_within_velocity_limits():
    problem = panda_problem()
    vmax, dt = np.full(7, 2.0), 1e-3
    resolver = Resolver(problem, velocity_limits=vmax, dt=dt)
    for _ in range(300):  # settle on the task and the metric first
        resolver.step()
    start = problem.target.copy()
    q = resolver.q.copy()
    errors = []
    for i in range(1, 501):  # 0.1 m along y in 0.5 s: 0.2 m/s
        target = start + np.array([0.0, 0.1 * i / 500, 0.0])
        t = resolver.step(target)
        assert np.all(np.abs(t.q - q) <= vmax * dt + 1e-12)
        q = t.q
        errors.append(np.abs(tip(problem, t.q) - target).max())
    assert max(errors) < 2e-3  # a lag of a few ticks at 0.2 m/s
    for _ in range(100):
        t = resolver.step(target)
    assert np.abs(tip(problem, t.q) - target).max() < 1e-8


def test_a_path_onto_a_joint_limit():
    """The resolver holds a joint on its limit exactly.

    With q1 limited to [1.8, π], moving the tip from (0.5, 1.5) to (1.5, 1.5) drives q1 onto its
    lower limit: the resolver holds it there exactly, the other joints keep the task, and it tracks
    back to the start.
    """
    problem = example2("d1").start_from([2.3, -0.9, -1.5])
    problem = problem.limit_joints([1.8, -np.pi / 2, -np.pi / 2], [np.pi, np.pi / 2, np.pi / 2])
    resolver = Resolver(problem)
    for _ in range(100):
        resolver.step()
    statuses, q1, errors = [], [], []
    path = [np.array([0.5 + s, 1.5]) for s in np.linspace(0, 1, 150)]
    for target in path + path[::-1]:
        t = resolver.step(target)
        statuses.append(t.status)
        q1.append(t.q[0])
        errors.append(t.task_error)
        assert np.all(t.q >= problem.lower) and np.all(t.q <= problem.upper)
    assert min(q1) == 1.8  # the limit was reached, not crossed
    assert statuses.count("sqp") == len(statuses)  # the task was met all along
    assert max(errors) < 1.5 / 149  # at most the target's motion in one tick
    for _ in range(50):
        t = resolver.step(path[0])
    assert t.status == "sqp" and np.abs(tip(problem, t.q)[:2] - path[0]).max() < 1e-8


def test_through_a_near_singular_configuration():
    """Out to the edge of the workspace (|p| = 2.999 of 3, the arm nearly straight) and back.

    No NaN, limits hold, and the task is met again on the way back.
    """
    problem = example2("d1").limit_joints([-np.pi, -np.pi, -np.pi], [np.pi, np.pi, np.pi])
    resolver = Resolver(problem)
    for _ in range(100):
        resolver.step()
    direction = np.array([0.5, 1.5]) / np.linalg.norm([0.5, 1.5])
    radii = np.concatenate(
        [np.linspace(np.hypot(0.5, 1.5), 2.999, 200), np.linspace(2.999, 1.2, 200)]
    )
    for r in radii:
        t = resolver.step(r * direction)
        assert np.all(np.isfinite(t.q)) and t.status != "failed"
        assert t.task_error is not None and np.isfinite(t.task_error)
    for _ in range(50):
        t = resolver.step(1.2 * direction)
    assert t.status == "sqp" and np.abs(tip(problem, t.q)[:2] - 1.2 * direction).max() < 1e-8
    # Starting exactly at a singular configuration (the arm straight up) is no failure either,
    # and the tick's value there is the defined one (d off the flat ellipse's span is 0).
    straight = Resolver(example2("d2"))
    first = straight.step()
    problem = example2("d2")
    defined = dynamic_manipulability(
        problem.robot, problem.point, problem.reference, weighting=problem.weighting
    ).length(problem.objective.directions[0])
    assert first.value == defined and first.status == "relaxed" and np.all(np.isfinite(first.q))


def test_bad_resolver_input():
    with pytest.raises(ProblemError, match="single-direction"):
        Resolver(example2("d1").maximize_length([1.0, 0.0], [0.0, 1.0]))
    resolver = Resolver(example2("d1"))
    with pytest.raises(ProblemError, match="velocity_limits"):
        Resolver(example2("d1"), velocity_limits=[1.0, -1.0, 1.0], dt=1e-3)
    from optimizer import DimensionError

    with pytest.raises(DimensionError, match="target"):
        resolver.step([0.5, np.nan])
    with pytest.raises(DimensionError, match="q"):
        resolver.step(q=[0.1, 0.2])


def test_more_rounds_let_a_slow_start_converge():
    """A Solo12 start that needs several compiled calls converges.

    A Solo12 start that needs more than one compiled call of 20 SQP iterations (an engine compiled
    with calls that short) converges when the call goes on from where it stopped, to an optimum
    the engine of 200-iteration calls reaches from one of the starts, with the feet and the CoM
    held (numeric pinocchio).
    """
    from optimizer.optimize.checks.verification import residuals
    from optimizer.optimize.solvers.cache import compiled_problem
    from optimizer.optimize.solvers.engine import SQPEngine
    from optimizer.optimize.solvers.sampling import starts as draw_starts
    from optimizer.optimize.solvers.screening import screened_starts
    from problems.optimization import solo12_problem

    problem = solo12_problem()
    compiled, parameters = compiled_problem(problem), problem.parameters()
    engine = SQPEngine(compiled.nlp, iterations=20)
    drawn = draw_starts(problem, 64, np.random.default_rng(0))
    starts = screened_starts(compiled.screen, problem.robot.model, drawn, 16, parameters)
    one = [engine.converge(q, parameters) for q in starts]
    full = [compiled.sqp.converge(q, parameters) for q in starts]
    slow = [i for i, found in enumerate(one) if not found.converged]
    assert slow, "every start converged in one call: no slow start to test"
    done = 0
    for i in slow:
        found = engine.converge(starts[i], parameters, rounds=4)
        if not found.converged:
            continue
        done += 1
        assert 20 < found.iterations <= 80
        assert max(residuals(problem, found.q).values()) <= 1e-8
        values = [f.value for f in full if f.converged]
        assert min(abs(found.value - v) / v for v in values) <= 1e-6  # an optimum others reach
    assert done >= 1
