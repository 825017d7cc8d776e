"""Converged tracking along a path.

Warm steps by SQP and IPOPT alike, directions, branch switches, true residuals
(optimizer.optimize.drivers.tracking).
"""

import numpy as np
import pytest
from helpers import independently_feasible, recheck, tip_position

from optimizer import (
    DimensionError,
    DynmanipError,
    ProblemError,
    optimize_configuration,
    track,
)
from optimizer.optimize.checks.verification import residuals
from problems.optimization import example2, panda_problem


# 10 -----------------------------------------------------------------------------------------
def test_10_track_reports_true_residuals_and_recovers():
    problem = example2("d1")
    path = track(problem, [[5, 5], [0.5, 1.5], [0.6, 1.5]], starts=8)
    assert not path[0].success and path[0].status == "infeasible"
    assert path[0].value is None
    distance = residuals(problem, path[0].q, np.array([5.0, 5.0]))["position"]
    assert path[0].constraint_violation == pytest.approx(distance)
    assert path[0].constraint_violation > 1.0
    assert path[1].success and path[2].success  # recovered after the infeasible step
    assert path[1].value == pytest.approx(3.1755, abs=1e-3)
    for r, t in zip(path[1:], ([0.5, 1.5], [0.6, 1.5]), strict=True):
        independently_feasible(problem, r, np.array(t))


def test_track_a_line_of_targets():
    problem = example2("d1")
    targets = np.column_stack([np.linspace(0.5, 0.9, 50), np.linspace(1.5, 1.2, 50)])
    path = track(problem, targets)
    assert len(path) == 50 and all(r.success for r in path)
    qs = np.array([r.q for r in path])
    step = np.linalg.norm(np.diff(targets, axis=0), axis=1).max()
    assert np.linalg.norm(np.diff(qs, axis=0), axis=1).max() < 20 * step  # no branch jump
    for r, target in zip(path, targets, strict=True):
        np.testing.assert_allclose(tip_position(problem, r.q), target, atol=1e-8)
        recheck(problem, r, target)
    for i in range(0, 50, 7):  # each step is the cold multi-start optimum at its target
        cold = optimize_configuration(problem, starts=16, target=targets[i])
        assert path[i].value == pytest.approx(cold.value, rel=1e-6)
        np.testing.assert_allclose(path[i].q, cold.q, atol=1e-5)
    warm_iterations = np.mean([r.iterations for r in path[1:]])
    cold_path = track(problem, targets[:10], warm=False)
    assert warm_iterations < np.mean([r.iterations for r in cold_path[1:]])


def test_track_directions():
    problem = example2("d2")
    angles = np.linspace(np.pi / 3, np.pi / 3 + 0.2, 10)
    path = track(problem, directions=np.column_stack([np.cos(angles), np.sin(angles)]))
    assert all(r.success for r in path)
    assert np.linalg.norm(np.diff([r.q for r in path], axis=0), axis=1).max() < 0.2
    for r in path:
        recheck(problem, r)


def test_track_allow_switch_follows_the_global_optimum():
    problem = example2("d1")
    targets = np.column_stack([np.linspace(0.5, 1.2, 4), np.linspace(1.5, 0.6, 4)])
    path = track(problem, targets, allow_switch=True, starts=12)
    for r, target in zip(path, targets, strict=True):
        cold = optimize_configuration(problem, starts=12, target=target)
        assert r.value >= cold.value * (1 - 1e-6)
    with pytest.raises(DynmanipError, match="single-direction"):
        track(example2("d1").maximize_length([1.0, 0.0], [0.0, 1.0]), directions=[[1.0, 0.0]])
    with pytest.raises(DimensionError, match="non-zero"):
        track(problem, directions=[[0.0, 0.0]])


@pytest.mark.parametrize("make, offset", [(lambda: example2("d2"), [0.4, -0.3]),
                                          (panda_problem, [0.0, 0.3, 0.0])])  # fmt: skip
def test_lean_sqp_tracking_equals_ipopt_tracking(make, offset):
    """Warm steps by the compiled SQP reach the same optimum as IPOPT's warm steps."""
    problem = make()
    targets = [problem.target + np.array(offset) * i / 20 for i in range(21)]
    lean = track(problem, targets, method="sqp")
    ipopt = track(problem, targets, method="ipopt")
    assert sum("(SQP)" in r.message for r in lean[1:]) >= 15
    for a, b, target in zip(lean, ipopt, targets, strict=True):
        assert a.status == b.status
        if a.success:
            recheck(problem, a, target)
            assert a.value == pytest.approx(b.value, rel=1e-8)
            np.testing.assert_allclose(a.q, b.q, atol=1e-6)
    with pytest.raises(ProblemError, match="method"):
        track(problem, targets[:2], method="newton")


def test_a_failed_warm_step_is_re_solved_and_its_status_is_true():
    """Issue 16: a failed warm step is solved again by the multi-start.

    Issue 16: tracking (0.5, 1.5) → (5, 5) → (−2.9, 0.1) → (0.5, 1.5) reported the last step
    ``infeasible``, though step 0 had solved that very target. A warm step that fails is now
    re-solved by a multi-start; an unreachable step still says ``infeasible``.
    """
    problem = example2("d1")
    targets = [[0.5, 1.5], [5.0, 5.0], [-2.9, 0.1], [0.5, 1.5]]
    path = track(problem, targets)
    assert path[0].success and path[1].status == "infeasible"
    assert path[3].success and path[3].value == pytest.approx(path[0].value, rel=1e-9)
    recheck(problem, path[3], targets[3])


def test_a_target_on_the_workspace_boundary_is_not_called_infeasible():
    """Issue 16: a target reachable only at the stretched arm is not infeasible.

    Example II with the target (0, 3), reachable only with the arm straight up, was reported
    ``infeasible`` with a smallest residual of 9.3e-18.
    """
    problem = example2("d1").reach([0.0, 3.0])
    one = optimize_configuration(problem, starts=1)  # met the task, did not converge
    assert one.status == "failed: no start converged" and one.constraint_violation <= 1e-15
    result = optimize_configuration(problem)  # the optimum: d ≈ 0 at the straight arm
    assert result.success and result.constraint_violation <= 1e-7
    assert 0 <= result.value < 1e-6


def test_track_and_the_multi_start_solve_through_the_one_registry(monkeypatch):
    """Every local solve of a track is a registered solver's: its first starts, then warm steps."""
    from optimizer.optimize.solvers import local

    calls = []
    for name, solver in list(local.LOCAL_SOLVERS.items()):
        def counted(*args, _solver=solver, _name=name, **kwargs):
            calls.append((_name, kwargs.get("warm") is not None))
            return _solver(*args, **kwargs)

        monkeypatch.setitem(local.LOCAL_SOLVERS, name, counted)
    problem = example2("d1")
    targets = np.column_stack([np.linspace(0.5, 0.6, 4), np.linspace(1.5, 1.45, 4)])
    path = track(problem, targets, starts=2)
    assert all(r.success for r in path)
    assert ("sqp", True) in calls  # the warm steps
    assert sum(1 for _, warm in calls if not warm) >= 2  # the first target's starts
