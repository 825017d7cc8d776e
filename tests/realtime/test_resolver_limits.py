"""The resolver is a controller.

Its limits hold at every tick, from any measured state, and a tick's direction and value mean what
they say (issue 16, item 3).
"""

import numpy as np
import pinocchio as pin
import pytest

from optimizer import DimensionError, Resolver, dynamic_manipulability
from problems.optimization import example2

LOWER = np.array([0.0, -np.pi / 2, -np.pi / 2])  # Example II's joint limits
UPPER = np.array([np.pi, np.pi / 2, np.pi / 2])


def test_a_measured_state_far_outside_moves_back_at_the_allowed_rate():
    """With v·dt = 1e-3, a measured q1 0.5 rad below its limit moved 0.5 rad in one tick.

    With no velocity limit and q1 3 rad below, it moved 3 rad against a trust region of 0.2.
    """
    limited = Resolver(example2("d1"), velocity_limits=[1.0] * 3, dt=1e-3)
    q = np.array([-0.5, 0.3, 0.2])
    tick = limited.step(q=q)
    assert np.abs(tick.q - q).max() <= 1e-3 + 1e-12
    assert tick.q[0] == pytest.approx(-0.499, abs=1e-12)  # toward its limit, at v·dt
    free = Resolver(example2("d1"))
    q = np.array([-3.0, 0.3, 0.2])
    tick = free.step(q=q)
    assert np.abs(tick.q - q).max() <= 0.2 + 1e-12
    assert tick.q[0] == pytest.approx(-2.8, abs=1e-12)


@pytest.mark.parametrize("velocity, dt, bound", [(None, None, 0.2), ([1.0, 2.0, 0.5], 1e-2, None)])
def test_every_tick_holds_its_limits_from_random_measured_states(velocity, dt, bound):
    """Random measured states, inside and up to 1 rad outside the joint limits, and random targets.

    Each tick moves each coordinate at most its bound, never leaves a limit it is inside, and moves
    a coordinate that is outside toward its limit by at least the bound (or the whole way).
    """
    resolver = Resolver(example2("d1"), velocity_limits=velocity, dt=dt)
    step = np.full(3, bound) if bound is not None else np.minimum(0.2, np.array(velocity) * dt)
    rng = np.random.default_rng(16)
    for _ in range(300):
        q = rng.uniform(LOWER - 1.0, UPPER + 1.0)
        target = rng.uniform([-2.0, -2.0], [2.0, 2.0])
        moved = resolver.step(target, q=q).q - q
        assert np.all(np.abs(moved) <= step + 1e-12), (q, moved)
        inside = (q >= LOWER) & (q <= UPPER)
        after = q + moved
        assert np.all(after[inside] >= LOWER[inside] - 1e-12)
        assert np.all(after[inside] <= UPPER[inside] + 1e-12)
        below, above = q < LOWER, q > UPPER
        assert np.all(moved[below] >= np.minimum(step, LOWER - q)[below] - 1e-12)
        assert np.all(moved[above] <= -np.minimum(step, q - UPPER)[above] + 1e-12)


def test_a_ticks_direction_is_normalised_and_never_zero():
    """``step(direction=2u).value`` was d/2 and ``1e-3·u`` gave 1000·d."""
    problem = example2("d1")
    u = np.array(problem.objective.directions[0])
    resolver = Resolver(problem)
    values = []
    for scale in (1.0, 2.0, 1e-3):
        resolver.reset(problem.reference)
        values.append(resolver.step(direction=scale * u).value)
    assert values[1] == pytest.approx(values[0], rel=1e-12)
    assert values[2] == pytest.approx(values[0], rel=1e-12)
    with pytest.raises(DimensionError, match="direction"):
        resolver.step(direction=[0.0, 0.0])


def test_a_tick_at_a_singular_state_has_the_defined_value():
    """At the stretched arm the tick's value is the defined extent, not ``None``.

    At the stretched arm q = (π/2, 0, 0) the tick's value was ``None`` where ``length`` gives the
    defined 4.948 across the arm.
    """
    problem = example2("d1")
    q = np.array([np.pi / 2, 0.0, 0.0])
    defined = dynamic_manipulability(problem.robot, problem.point, q).length([1.0, 0.0])
    assert defined == pytest.approx(4.948, abs=1e-3)
    tick = Resolver(problem).step(q=q, direction=[1.0, 0.0])
    assert tick.value == pytest.approx(defined, rel=1e-12)


def test_booleans_are_not_coordinates():
    resolver = Resolver(example2("d1"))
    with pytest.raises(DimensionError, match=r"q: .*boolean"):
        resolver.step(q=[True, False, 0.5])
    with pytest.raises(DimensionError, match="target"):
        resolver.step(target=[True, 1.5])


def test_held_contacts_stay_held_at_every_tick():
    """Solo12 follows its CoM 4 cm sideways and back: the feet stay put to 1e-8 m at every tick.

    A tick's step (up to the 0.2 rad trust region) meets the task only to its linearisation
    error (about 1e-3 m on the feet without the tick's second-order corrections); the corrections
    square that error twice. Checked by numeric pinocchio (the verification's residuals), with
    the joint limits and the step bound.
    """
    from optimizer.optimize.checks.verification import residuals
    from problems.optimization import solo12_problem

    problem = solo12_problem()
    resolver = Resolver(problem)
    start = np.asarray(problem.target, dtype=float)
    path = [start + np.array([0.0, 0.04 * np.sin(np.pi * i / 40), 0.0]) for i in range(81)]
    q = problem.reference
    worst = 0.0
    for target in path:
        tick = resolver.step(target)
        found = residuals(problem, tick.q, target)
        worst = max(worst, found["contacts"])
        assert found["joint_limits"] <= 1e-12
        assert np.abs(pin.difference(problem.robot.model, q, tick.q)).max() <= 0.2 + 1e-12
        q = tick.q
    assert worst <= 1e-8
