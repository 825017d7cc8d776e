"""The multi-start.

Global optima, other objectives, contacts and orientations, verified results, starts and failures
counted (optimizer.optimize.drivers.multistart).
"""

import numpy as np
import pinocchio as pin
import pytest
from helpers import (
    EXPECTED,
    independently_feasible,
    ready_robot,
    recheck,
    rrr_problem,
    run,
    tip_position,
)

from optimizer import (
    AccelerationBounds,
    DimensionError,
    DynmanipError,
    Problem,
    ProblemError,
    TorqueBounds,
    ellipsoid,
    optimize_configuration,
    state,
)
from optimizer.app.cli import EXIT_ERROR, main
from optimizer.optimize.checks.objective import objective_value
from optimizer.optimize.problem.result import Status
from problems import planar_quadruped
from problems.optimization import example2, panda_problem, solo12_problem


# 1 ------------------------------------------------------------------------------------------
def test_01_one_sided_limits_are_bounds():
    problem = (
        rrr_problem()
        .limit_joints([-np.inf, -np.pi, -np.pi], [0.6, np.pi, np.pi])
        .start_from([0.5, 0.5, 0.5])
        .maximize_length([1, 0])
    )
    result = optimize_configuration(problem, starts=8)
    assert result.success, result.status
    assert result.q[0] <= 0.6 + 1e-12
    independently_feasible(problem, result)
    for o in result.optima:
        assert o.q[0] <= 0.6 + 1e-12


# 11 -----------------------------------------------------------------------------------------
def test_11_singular_objective_is_reported(capsys):
    code, _, err = run(
        capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--direction", 1, 0, 0
    )
    assert code == EXIT_ERROR and "objective" in err and "singular" in err
    robot = ready_robot("planar_rrr")
    problem = Problem(robot, robot.point("tip", "xyz")).maximize_volume()
    with pytest.raises(ProblemError, match="flat"):
        optimize_configuration(problem)
    free = Problem(robot, robot.point("tip", "xy")).maximize_length([1, 0])
    result = optimize_configuration(free, starts=4)
    assert result.success and result.value > 0


# 13 -----------------------------------------------------------------------------------------
def test_13_huge_start_counts_are_refused_at_once(capsys):
    code, _, err = run(capsys, "optimize", "example2_d1", "--starts", 1000000000)
    assert code == EXIT_ERROR and "starts" in err and "1000" in err
    with pytest.raises(DynmanipError, match="starts"):
        optimize_configuration(example2("d1"), starts=10**9)


# 18 -----------------------------------------------------------------------------------------
def test_18_starts_and_seed_are_integers(capsys):
    problem = example2("d1")
    for starts, seed in ((2.5, 0), (4, -1), (4, "abc"), (True, 0)):
        with pytest.raises(DynmanipError, match=r"starts|seed"):
            optimize_configuration(problem, starts=starts, seed=seed)
    for argv in (("--starts", "2.5"), ("--seed", "abc")):
        with pytest.raises(SystemExit) as usage:
            main(["optimize", "example2_d1", *argv])
        assert usage.value.code == 2
    code, _, err = run(capsys, "optimize", "example2_d1", "--seed", -1)
    assert code == EXIT_ERROR and "seed" in err


# 26 -----------------------------------------------------------------------------------------
def test_26_a_solve_prints_nothing(capfd):
    robot = planar_quadruped()
    from problems import quadruped_configuration

    q0 = quadruped_configuration(120, 135)
    problem = (
        Problem(robot, robot.point("middle", "xy"), AccelerationBounds())
        .start_from(q0)
        .hold_contacts()
        .maximize_length([0.0, 1.0])
    )
    result = optimize_configuration(problem, starts=16)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == "", captured.err[:500]
    assert result.success
    independently_feasible(problem, result)
    assert len(result.warnings) == result.starts - result.converged


@pytest.mark.parametrize("metric", EXPECTED)
def test_example2_global_optimum_for_20_seeds(metric):
    problem = example2(metric)
    for seed in range(20):
        result = optimize_configuration(problem, seed=seed)
        recheck(problem, result)
        assert result.value == pytest.approx(EXPECTED[metric][0], abs=1e-3), seed


def test_other_objectives_improve_and_hold_the_task():
    problem = example2("d1")
    u = [np.cos(np.pi / 3), np.sin(np.pi / 3)]

    def ellipse(q):
        return ellipsoid(state(problem.robot, problem.point, q), TorqueBounds())

    start = objective_value(problem.maximize_volume(), problem.reference)
    volume = optimize_configuration(problem.maximize_volume())
    assert volume.success and volume.value > start
    assert volume.value == pytest.approx(ellipse(volume.q).volume, rel=1e-12)
    np.testing.assert_allclose(tip_position(problem, volume.q), [0.5, 1.5], atol=1e-8)
    projection = optimize_configuration(problem.maximize_projection(u))
    assert projection.value >= ellipse(volume.q).projection(u) - 1e-9
    assert projection.value >= ellipse(problem.reference).projection(u)
    # Worst case over two directions (epigraph form): its optimum beats the single-direction
    # optimum on the worse of the two.
    worst = optimize_configuration(problem.maximize_length(u, [1.0, 0.0]))
    e = ellipse(worst.q)
    assert worst.success
    assert worst.value == pytest.approx(min(e.length(u), e.length([1.0, 0.0])), rel=1e-9)
    single = optimize_configuration(problem.maximize_length(u))
    e_single = ellipse(single.q)
    assert worst.value >= min(e_single.length(u), e_single.length([1.0, 0.0])) - 1e-9


def test_panda_problem_converges_and_improves():
    problem = panda_problem()
    start = objective_value(problem, problem.reference)
    result = optimize_configuration(problem, starts=8)
    assert result.success, result.message
    recheck(problem, result)
    assert result.value > 1.2 * start
    assert result.constraint_violation <= 1e-8
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, result.q)
    hand = data.oMf[model.getFrameId("panda_hand")].translation
    np.testing.assert_allclose(hand, problem.target, atol=1e-8)
    assert np.all(result.q >= problem.lower - 1e-8) and np.all(result.q <= problem.upper + 1e-8)


def test_floating_base_problem_keeps_feet_and_quaternion():
    problem = solo12_problem()
    start = objective_value(problem, problem.reference)
    result = optimize_configuration(problem, starts=3)
    assert result.success, result.message
    recheck(problem, result)
    assert result.value > start
    assert np.linalg.norm(result.q[3:7]) == pytest.approx(1.0, abs=1e-12)
    model = problem.robot.model
    before, after = model.createData(), model.createData()
    pin.framesForwardKinematics(model, before, problem.reference)
    pin.framesForwardKinematics(model, after, result.q)
    for contact in problem.robot.contacts:
        fid = model.getFrameId(contact.frame)
        np.testing.assert_allclose(
            after.oMf[fid].translation, before.oMf[fid].translation, atol=1e-8
        )
    pin.centerOfMass(model, after, result.q)
    np.testing.assert_allclose(after.com[0], problem.target, atol=1e-8)
    assert np.all(result.q[7:] >= problem.lower[7:] - 1e-8)
    assert np.all(result.q[7:] <= problem.upper[7:] + 1e-8)


def test_target_outside_workspace_is_infeasible():
    problem = example2("d1").reach([3.5, 0.2])
    result = optimize_configuration(problem, starts=4)
    assert result.status == "infeasible" and not result.success
    assert "beyond the chain's reach" in result.message and result.starts == 0


def test_orientation_constraint_on_panda():
    problem = panda_problem()
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, problem.reference)
    hand = model.getFrameId("panda_hand")
    rotation = data.oMf[hand].rotation.copy()
    problem = problem.orient(rotation)
    start = objective_value(problem, problem.reference)
    result = optimize_configuration(problem, starts=4)
    assert result.success, result.message
    recheck(problem, result)
    assert result.value >= start
    pin.framesForwardKinematics(model, data, result.q)
    np.testing.assert_allclose(data.oMf[hand].rotation, rotation, atol=1e-8)
    np.testing.assert_allclose(data.oMf[hand].translation, problem.target, atol=1e-8)
    with pytest.raises(DimensionError, match="orthonormal"):
        problem.orient(2 * np.eye(3))


def test_a_failed_check_is_never_called_optimal(monkeypatch):
    """With the check's tolerance below the solver's accuracy, the same solve is rejected.

    The status names the residual that failed and no value is reported.
    """
    import optimizer.optimize.checks.verification

    problem = example2("d1")
    monkeypatch.setattr(optimizer.optimize.checks.verification, "VERIFY_TOLERANCE", 1e-300)
    result = optimize_configuration(problem, starts=2)
    assert result.status == "rejected" and any("residual" in r for r in result.rejections)
    assert not result.success and result.value is None and result.metrics == {}
    assert result.constraint_violation == max(result.residuals.values()) > 0


def test_starts_lie_within_one_sided_limits():
    from optimizer.optimize.solvers.sampling import starts as draw_starts

    problem = example2("d1").start_from([0.5, 0.0, 0.0])
    problem = problem.limit_joints([-np.inf, -0.5, -np.inf], [0.6, np.inf, 0.2])
    starts = np.array(list(draw_starts(problem, 200, np.random.default_rng(0))))
    assert np.all(starts[:, 0] <= 0.6) and np.all(starts[:, 1] >= -0.5)
    assert np.all(starts[:, 2] <= 0.2)
    assert starts[:, 0].min() < -3.0 and starts[:, 1].max() > 3.0  # the open sides are explored


def test_failed_starts_are_counted_by_reason():
    problem = example2("d1")
    # within the chain's reach, outside its joint limits: every start is tried and fails
    far = optimize_configuration(problem, starts=6, target=[0.0, -2.5], method="ipopt")
    assert far.status == "infeasible" and far.failures == {"no feasible projection": 6}
    result = optimize_configuration(problem, starts=32, seed=3)
    assert sum(result.failures.values()) == result.starts - result.converged
    assert set(result.failures) <= {"SQP did not converge"}


@pytest.mark.parametrize("method", ["sqp", "ipopt"])
def test_a_start_that_misses_a_reachable_task_is_not_infeasible(method):
    """Issue 16: a start that misses a reachable task does not make it ``infeasible``.

    One start from (0.8, −0.036, 0.027) on Example II missed the task (residual 0.679) and was
    reported ``infeasible``, though other starts reach that very target.
    """
    problem = example2("d1").start_from([0.8, -0.036, 0.027])
    result = optimize_configuration(problem, starts=1, method=method)
    assert not result.success and result.status == Status.NOT_CONVERGED
    assert "reachable" in result.message and "missed the task" in result.message
    assert optimize_configuration(example2("d1"), starts=8).success  # the same target, reached
    # within the chain's reach but not its joint limits (y below -2): the probes decide
    far = optimize_configuration(example2("d1").reach([0.0, -2.5]), starts=4, method=method)
    assert far.status == Status.INFEASIBLE and "projected onto the task" in far.message
    beyond = optimize_configuration(example2("d1").reach([5.0, 5.0]), starts=4, method=method)
    assert beyond.status == Status.INFEASIBLE and "beyond the chain's reach" in beyond.message


def test_a_best_optimum_that_fails_its_check_gives_way_to_the_next(monkeypatch):
    """The result is the best optimum that passes the independent check, and says what it passed.

    Regression: the best optimum alone was checked, so one whose check failed (Solo12's
    unconstrained capability, seed 7: the base carried 17 m out of its box) made the whole
    multi-start ``rejected`` though 29 other optima were there.
    """
    from optimizer.optimize.checks.verification import Verification
    from optimizer.optimize.drivers import multistart

    real, calls = multistart.check_optimum, []

    def first_fails(problem, q, *args, **kwargs):
        check = real(problem, q, *args, **kwargs)
        calls.append(q)
        if len(calls) == 1:
            return Verification(check.residuals, ("planted failure",))
        return check

    monkeypatch.setattr(multistart, "check_optimum", first_fails)
    problem = example2("d1")
    result = optimize_configuration(problem, starts=16, seed=0)
    assert result.status == "optimal", result.message
    assert "failed its check" in result.message and "planted failure" in result.message
    assert len(calls) == 2 and not np.allclose(calls[0], calls[1])
    assert result.value == pytest.approx(objective_value(problem, calls[1]), rel=1e-12)
    assert result.value <= result.optima[0].value + 1e-12  # not the best: that one failed
