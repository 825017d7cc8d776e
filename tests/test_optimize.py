"""optimize_configuration and track: Example II (Table 3), real and floating-base robots, paths,
bad problems, serialisation."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import recheck

from optimizer import (
    DimensionError,
    DynmanipError,
    FrameError,
    LimitError,
    Problem,
    ProblemError,
    TorqueBounds,
    ellipsoid,
    state,
)
from optimizer.optimize.multistart import optimize_configuration
from optimizer.optimize.objective import objective_value
from optimizer.optimize.tracking import track
from problems import ROBOTS
from problems.optimization import example2, panda_problem, solo12_problem

EXPECTED = {
    # metric: (global value, q, second local optimum)
    "d1": (3.1755, (2.3256, -0.9631, -np.pi / 2), 1.904),
    "d2": (1.7778, (0.0277, 1.1900, 1.3605), 1.561),
}


def tip_position(problem, q):
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("tip")].translation[:2]


@pytest.mark.parametrize("metric", EXPECTED)
def test_example2_table3(metric):
    value, q, second = EXPECTED[metric]
    problem = example2(metric)
    result = optimize_configuration(problem)
    assert result.success, result.message
    recheck(problem, result)
    assert result.value == pytest.approx(value, abs=1e-3)
    np.testing.assert_allclose(result.q, q, atol=2e-3)
    np.testing.assert_allclose(tip_position(problem, result.q), [0.5, 1.5], atol=1e-8)
    assert np.all(result.q >= problem.lower - 1e-8) and np.all(result.q <= problem.upper + 1e-8)
    if metric == "d1":  # q3 sits on its lower limit
        assert result.q[2] == pytest.approx(-np.pi / 2, abs=1e-8)
    values = [o.value for o in result.optima]
    assert values[0] == pytest.approx(value, abs=1e-3)
    assert any(abs(v - second) < 2e-3 for v in values[1:]), values
    metrics = result.metrics
    assert metrics["d1"] * metrics["tau_norm"] == pytest.approx(np.sqrt(3) / 2, rel=1e-8)
    assert metrics["d2"] * metrics["tau_norm_Minv"] == pytest.approx(1.0, rel=1e-8)
    assert result.iterations > 0 and result.wall_time > 0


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


def test_target_outside_workspace_is_infeasible():
    problem = example2("d1").reach([3.5, 0.2])
    result = optimize_configuration(problem, starts=4)
    assert result.status == "infeasible" and not result.success
    assert "outside the workspace" in result.message


def test_bad_problems_raise_at_build_time():
    problem = example2("d1")
    with pytest.raises(DimensionError, match="non-zero"):
        problem.maximize_length([0.0, 0.0])
    with pytest.raises(DimensionError, match="list of 2 numbers"):
        problem.maximize_length([1.0, 0.0, 0.0])
    with pytest.raises(LimitError, match="lower limit above upper"):
        problem.limit_joints([1, 0, 0], [0, 1, 1])
    with pytest.raises(DimensionError, match="list of 3 numbers"):
        problem.limit_joints([0, 0], [1, 1])
    with pytest.raises(FrameError, match="unknown frame"):
        Problem(problem.robot, problem.robot.point("hand", "xy"))
    with pytest.raises(DimensionError, match="list of 2 numbers"):
        problem.reach([0.5])
    with pytest.raises(ProblemError, match="no contacts"):
        problem.hold_contacts()
    with pytest.raises(ProblemError, match="unknown robot"):
        Problem.from_dict(
            {"robot": "r2d2", "point": {"frame": "tip"}, "objective": {"directions": [[1, 0]]}},
            ROBOTS,
        )


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_problem_files_round_trip(tmp_path, suffix):
    problem = solo12_problem() if suffix == ".toml" else example2("d2")
    path = problem.save(tmp_path / f"problem{suffix}")
    loaded = Problem.load(path, ROBOTS)
    assert loaded.to_dict() == problem.to_dict()
    if suffix == ".json":
        assert optimize_configuration(loaded).value == pytest.approx(1.7778, abs=1e-3)
    with pytest.raises(ProblemError, match="cannot parse"):
        bad = tmp_path / f"bad{suffix}"
        bad.write_text("{ not valid")
        Problem.load(bad, ROBOTS)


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
    """With the check's tolerance below the solver's accuracy, the same solve is rejected: the
    status names the residual that failed and no value is reported."""
    import optimizer.optimize.verification

    problem = example2("d1")
    monkeypatch.setattr(optimizer.optimize.verification, "VERIFY_TOLERANCE", 1e-300)
    result = optimize_configuration(problem, starts=2)
    assert result.status == "rejected" and any("residual" in r for r in result.rejections)
    assert not result.success and result.value is None and result.metrics == {}
    assert result.constraint_violation == max(result.residuals.values()) > 0


def test_starts_lie_within_one_sided_limits():
    from optimizer.optimize.sampling import starts as draw_starts

    problem = example2("d1").start_from([0.5, 0.0, 0.0])
    problem = problem.limit_joints([-np.inf, -0.5, -np.inf], [0.6, np.inf, 0.2])
    starts = np.array(list(draw_starts(problem, 200, np.random.default_rng(0))))
    assert np.all(starts[:, 0] <= 0.6) and np.all(starts[:, 1] >= -0.5)
    assert np.all(starts[:, 2] <= 0.2)
    assert starts[:, 0].min() < -3.0 and starts[:, 1].max() > 3.0  # the open sides are explored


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


def test_failed_starts_are_counted_by_reason():
    problem = example2("d1")
    far = optimize_configuration(problem, starts=6, target=[3.5, 0.2], method="ipopt")
    assert far.status == "infeasible" and far.failures == {"no feasible projection": 6}
    result = optimize_configuration(problem, starts=32, seed=3)
    assert sum(result.failures.values()) == result.starts - result.converged
    assert set(result.failures) <= {"SQP did not converge"}
