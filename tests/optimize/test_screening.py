"""Screened starts.

On the task, distinct, ranked by the metric; parallel starts give the sequential answer
(optimizer.optimize.solvers.screening).
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import recheck

import optimizer.optimize.checks.objective as objective
from optimizer import optimize_configuration
from optimizer.optimize.solvers.cache import compiled_problem
from optimizer.optimize.solvers.sampling import starts as draw_starts
from optimizer.optimize.solvers.screening import REACHED, SEPARATION, screened_starts
from problems.optimization import example2, panda_problem


@pytest.mark.parametrize("metric", ["d1", "d2"])
def test_screened_starts_reach_the_task_and_are_distinct(metric):
    problem = example2(metric)
    compiled, parameters = compiled_problem(problem), problem.parameters()
    u = parameters.direction
    drawn = draw_starts(problem, 64, np.random.default_rng(1))
    chosen = screened_starts(compiled.screen, problem.robot.model, drawn, 8, parameters)
    assert 2 <= len(chosen) <= 8
    np.testing.assert_array_equal(chosen[0], problem.reference)
    model, data = problem.robot.model, problem.robot.model.createData()
    tip = model.getFrameId("tip")
    values = []
    for q in chosen[1:]:
        pin.framesForwardKinematics(model, data, q)
        assert np.abs(data.oMf[tip].translation[:2] - problem.target).max() <= REACHED
        assert np.all(q >= problem.lower) and np.all(q <= problem.upper)
        values.append(objective.objective_value(problem, q))
    assert values == sorted(values, reverse=True)  # ranked by the metric
    for i, a in enumerate(chosen):
        for b in chosen[i + 1 :]:
            assert np.linalg.norm(a - b) > SEPARATION
    # the metric the screen ranks by is the problem's, at the projected configuration
    qs, _, metrics = compiled.screen.project(np.array(chosen[1:3]), u, problem.target)
    for q, m in zip(qs, metrics, strict=True):
        assert m == pytest.approx(objective.objective_value(problem, q), rel=1e-9)


@pytest.mark.parametrize("metric", ["d1", "d2"])
def test_screened_multistart_is_global_on_example2(metric):
    """Four screened starts (from 64 samples) find Table 3's optimum in every seed."""
    problem = example2(metric)
    best = {"d1": 3.1755, "d2": 1.7778}[metric]
    for seed in range(8):
        result = optimize_configuration(problem, starts=4, seed=seed, screen=16)
        assert result.status == "optimal"
        assert result.value == pytest.approx(best, abs=1e-4)
        assert result.starts <= 4
        recheck(problem, result)


def test_screen_is_checked():
    problem = example2("d1")
    for bad in (0, 65, 2.5, "4", None):
        with pytest.raises(ValueError, match="screen"):
            optimize_configuration(problem, starts=4, screen=bad)


def test_parallel_starts_give_the_sequential_answer(monkeypatch):
    """The starts shared out among threads give the same optima as one thread.

    The starts shared out among threads (each call on its own loaded copy of the compiled SQP) give
    the same optima, in the same order, as one thread.
    """
    import optimizer.optimize.drivers.multistart as solver

    problem = panda_problem()
    monkeypatch.setattr(solver, "THREADS", 1)
    one = optimize_configuration(problem, starts=12, seed=3)
    monkeypatch.setattr(solver, "THREADS", 2)
    two = optimize_configuration(problem, starts=12, seed=3)
    assert one.status == two.status == "optimal"
    np.testing.assert_array_equal(one.q, two.q)
    assert [o.value for o in one.optima] == [o.value for o in two.optima]
    assert one.converged == two.converged and one.iterations == two.iterations
    recheck(problem, two)
    assert compiled_problem(problem).sqp._converge.copies_loaded == 2  # one per thread
