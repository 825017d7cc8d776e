"""Maximising the capability c(q, u) under friction cones (Problem.maximize_capability).

Every optimal result is rechecked here by an LP of its own (scipy's HiGHS on the numeric state),
its torques in the box and its reactions in their cones; the optimum beats the d optimum when
both are scored by c; a tampered result is rejected; track and the resolver take it, each step
and tick certified by the independent LP.
"""

import numpy as np
import pytest
from helpers import scipy_capability

import problems
from optimizer import (
    Contact,
    Problem,
    Resolver,
    TorqueBounds,
    capability,
    optimize_configuration,
    state,
    track,
)
from optimizer.dynamics.capability import torque_set
from optimizer.objectives.capability import check_capability
from optimizer.optimize.checks.verification import residuals
from problems.optimization import solo12_friction_problem, solo12_problem


def quadruped_problem(mu=0.6, directions=((0.0, 1.0),)):
    robot = problems.planar_quadruped(torque_limit=30.0, gravity=True)
    robot = robot.with_contacts([Contact.planar(f"foot_{s}", mu=mu) for s in ("left", "right")])
    problem = Problem(robot, robot.point("middle", "xy"), TorqueBounds())
    problem = problem.start_from(problems.quadruped_configuration(120.0, 150.0)).hold_contacts()
    return problem.maximize_capability(*directions)


def independent_lp(problem, q, u):
    data = torque_set(state(problem.robot, problem.point, q), problem.weighting)
    lp = scipy_capability(data, u)
    assert lp.status == 0
    return -lp.fun, data


def assert_verified(problem, result):
    assert result.status == "optimal", (result.message, result.rejections)
    U = result.parameters.columns
    torques = np.array(result.metrics["torques"]).T
    values = []
    for i in range(U.shape[1]):
        best, data = independent_lp(problem, result.q, U[:, i])
        tau = torques[:, i]
        assert np.all(np.abs(tau) <= data.upper * (1 + 1e-9))
        assert np.all(data.G @ tau - data.h <= 1e-7 * max(1.0, np.abs(data.h).max(initial=0.0)))
        np.testing.assert_allclose(
            data.Jp @ tau + data.center, result.metrics["capabilities"][i] * U[:, i], atol=1e-7
        )
        assert result.metrics["capabilities"][i] == pytest.approx(best, rel=1e-6, abs=1e-9)
        values.append(best)
    assert result.value == pytest.approx(min(values), rel=1e-6)
    assert max(residuals(problem, result.q, result.parameters.target).values()) <= 1e-7


def test_quadruped_capability_optimum_is_verified_and_beats_the_start():
    problem = quadruped_problem()
    result = optimize_configuration(problem, starts=6)
    assert_verified(problem, result)
    start = capability(state(problem.robot, problem.point, problem.reference), [0.0, 1.0])
    assert result.value > start.value + 1e-3


def test_the_compiled_sqp_takes_the_capability_with_its_cone_rows():
    """The compiled SQP's QP holds eq F1's cone rows as inequalities (DAQP) beside eqs 1, 2, 11.

    Its optimum passes the independent LP (HiGHS on numeric pinocchio's data) and is a local
    optimum of the same NLP for IPOPT too: IPOPT started there stays there.
    """
    problem = quadruped_problem()
    by_sqp = optimize_configuration(problem, starts=8, method="sqp")
    assert "(SQP)" in by_sqp.message, by_sqp.message
    assert_verified(problem, by_sqp)
    there = optimize_configuration(problem.start_from(by_sqp.q), starts=1, method="ipopt")
    assert there.value == pytest.approx(by_sqp.value, rel=1e-9)
    np.testing.assert_allclose(there.q, by_sqp.q, atol=1e-5)


def test_the_capability_runs_on_the_one_nlp_with_its_own_variables():
    """One NLP for every kind: the capability lifts τ, α, q̈ and f into it, d lifts nothing."""
    from optimizer.optimize.solvers.cache import compiled_problem

    problem = quadruped_problem()
    nlp = compiled_problem(problem).nlp
    robot = problem.robot
    l = sum(len(c.axes) for c in robot.contacts)  # noqa: E741
    assert nlp.n_w == robot.k + 1 + robot.nv + l
    from optimizer.dynamics.friction import contact_cones

    assert nlp.n_rows == contact_cones(robot, problem.reference)[0].shape[0] == 6  # 2 × (2 + 1)
    d_nlp = compiled_problem(problem.maximize_length([0.0, 1.0])).nlp
    assert d_nlp.n_w == 0 and d_nlp.n_rows == 0
    # the start's variables are the LP's there: eq 11 holds, α is c
    w = nlp.start(problem.reference, problem.parameters())
    c = capability(state(robot, problem.point, problem.reference), [0.0, 1.0])
    assert w[robot.k] == pytest.approx(c.value, rel=1e-12)
    np.testing.assert_allclose(w[: robot.k], c.torques, atol=1e-12)


def test_quadruped_worst_case_over_two_directions():
    problem = quadruped_problem(directions=((0.0, 1.0), (1.0, 0.0)))
    result = optimize_configuration(problem, starts=4)
    assert_verified(problem, result)
    assert len(result.metrics["capabilities"]) == 2
    assert result.value == pytest.approx(min(result.metrics["capabilities"]), rel=1e-6)


def test_a_tampered_capability_result_is_rejected():
    problem = quadruped_problem()
    result = optimize_configuration(problem, starts=2)
    torques = np.array(result.metrics["torques"]).T
    alphas = np.array(result.metrics["capabilities"])
    U = result.parameters.columns
    assert check_capability(problem, result.q, torques, alphas, U)[0] == []
    assert check_capability(problem, result.q, torques, alphas + 1e-3, U)[0]  # α not the LP's
    assert check_capability(problem, result.q, 1.2 * torques, alphas, U)[0]  # off eq 11 / box


def test_track_follows_a_path_of_verified_capability_optima():
    """``track`` takes the capability: warm steps (IPOPT, its duals) pass the independent LP."""
    problem = quadruped_problem().reach([0.0], "x")
    path = track(problem, targets=[[0.0], [0.005], [0.01], [0.015]], starts=4)
    for step in path:
        assert_verified(problem, step)
    assert all(step.starts == 1 for step in path[1:]), [s.message for s in path]


def _independently_held(problem, tick, U):
    """The tick's torques and value pass the HiGHS LP on numeric pinocchio's data at its q."""
    failures, _ = check_capability(problem, tick.q, tick.torques, np.array([tick.value]), U)
    assert failures == [], failures
    c = capability(state(problem.robot, problem.point, tick.q), U[:, 0])
    assert tick.value == pytest.approx(c.value, rel=1e-9)


def test_the_resolver_ticks_the_capability_with_certified_torques():
    """Each tick returns q and the torques achieving c there: reactions in their cones, α the LP's.

    The contacts stay held within 1e-8 m and the joints within their limits at every tick.
    """
    from optimizer.realtime.resolver import HELD

    problem = quadruped_problem().reach([0.0], "x")
    resolver = Resolver(problem)
    U = problem.parameters().columns
    for i in range(40):
        tick = resolver.step(target=[0.02 * np.sin(i / 8)])
        assert tick.status == "sqp"
        _independently_held(problem, tick, U)
        found = residuals(problem, tick.q, [0.02 * np.sin(i / 8)])
        assert found["contacts"] <= HELD and found["joint_limits"] == 0.0


@pytest.mark.slow
def test_solo12_resolver_holds_its_feet_and_certifies_its_capability():
    from optimizer.realtime.resolver import HELD

    problem = solo12_friction_problem(0.5, (0.0, 0.0, 1.0))
    resolver = Resolver(problem)
    U, com = problem.parameters().columns, problem.target
    for i in range(120):
        goal = com + np.array([0.04 * np.sin(i / 20), 0.0, 0.0])
        tick = resolver.step(target=goal)
        assert residuals(problem, tick.q, goal)["contacts"] <= HELD
        if i % 10 == 0:
            _independently_held(problem, tick, U)


@pytest.mark.slow
def test_solo12_capability_multistart_finds_the_better_optima():
    """Solo12's CoM along z (μ = 0.5), 16 starts: every seed beats the monotone barrier's 77.29.

    Regression: the capability on IPOPT's shared options (monotone barrier, 1e-10) from screened
    and projected starts ended at 77.285 m/s² for every seed; the kind's own options from the
    seeded draws reach 89.38–97.53.
    """
    problem = solo12_friction_problem(0.5, (0.0, 0.0, 1.0))
    for seed in (0, 1):
        result = optimize_configuration(problem, starts=16, seed=seed)
        assert_verified(problem, result)
        assert result.value >= 89.37, (seed, result.value)


def test_a_capability_tick_whose_stance_cannot_be_held_is_empty_and_stands_still():
    """No torque in the box holds the feet in their (μ = 0.001) cones: "empty", q unchanged."""
    robot = problems.planar_quadruped(torque_limit=0.5, gravity=True)
    robot = robot.with_contacts([Contact.planar(f"foot_{s}", mu=0.001) for s in ("left", "right")])
    problem = Problem(robot, robot.point("middle", "xy"), TorqueBounds())
    problem = problem.start_from(problems.quadruped_configuration(120.0, 150.0))
    problem = problem.hold_contacts().maximize_capability([0.0, 1.0])
    resolver = Resolver(problem)
    before = resolver.q.copy()
    tick = resolver.step()
    assert tick.status == "empty" and tick.value is None and tick.torques is None
    np.testing.assert_array_equal(tick.q, before)
    np.testing.assert_array_equal(resolver.q, before)


def test_capability_problem_documents_round_trip(tmp_path):
    problem = solo12_friction_problem(0.5, (0.0, 0.0, 1.0))
    path = problem.save(tmp_path / "capability.toml")
    text = path.read_text()
    assert 'type = "capability"' in text and "mu = 0.5" in text
    again = Problem.load(path, problems.load_robot)
    assert again.structure_key() == problem.structure_key()
    assert all(c.mu == 0.5 for c in again.robot.contacts)


@pytest.mark.slow
def test_solo12_capability_optimum_beats_the_d_optimum_scored_by_c():
    """Solo12's CoM, μ = 0.5, along z: the posture maximising c against the one maximising d.

    Along x every posture tried reaches c = μ g (the theorem: friction binds before the torques),
    so the comparison is made where the torques bind.
    """
    u = (0.0, 0.0, 1.0)
    problem = solo12_friction_problem(0.5, u)
    result = optimize_configuration(problem, starts=8)
    assert_verified(problem, result)
    by_d = optimize_configuration(solo12_problem(u), starts=8)
    assert by_d.status == "optimal"
    c_of_d = capability(state(problem.robot, problem.point, by_d.q), u).value
    assert result.value > 1.05 * c_of_d


def test_concurrent_capability_solves_of_one_structure_agree():
    """Four threads on one compiled capability NLP (its IPOPT calls are serialised)."""
    from concurrent.futures import ThreadPoolExecutor

    problem = quadruped_problem()
    alone = optimize_configuration(problem, starts=2)
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda _: optimize_configuration(problem, starts=2), range(4)))
    for r in results:
        assert r.status == "optimal"
        np.testing.assert_allclose(r.q, alone.q, atol=1e-9)
        assert r.value == pytest.approx(alone.value, rel=1e-12)


def test_a_robot_without_contacts_has_a_verified_capability_optimum():
    """A fixed base: no contact forces at all (regression: the start's guess failed to reshape)."""
    robot = problems.planar_rrr()
    problem = Problem(robot, robot.point("tip", "xy")).maximize_capability([0.5, np.sqrt(3) / 2])
    result = optimize_configuration(problem, starts=4)
    assert_verified(problem, result)


def test_no_converged_start_is_judged_where_the_starts_ended(monkeypatch):
    """Starts that reached the task but did not converge are not called infeasible.

    Regression: the status was decided by the reference's residual, which misses the target
    here, though the starts ended on it.
    """
    from dataclasses import replace

    from optimizer.optimize.solvers import local

    problem = quadruped_problem().reach([0.1], "x")  # the reference's middle is at x = 0
    for name, solve in list(local.LOCAL_SOLVERS.items()):

        def unconverged(*args, solve=solve, **kwargs):
            outcome = solve(*args, **kwargs)
            return replace(outcome, value=None, failure="stalled", status="stalled")

        monkeypatch.setitem(local.LOCAL_SOLVERS, name, unconverged)
    result = optimize_configuration(problem, starts=2)
    assert result.status == "failed: no start converged", result.message
    assert result.constraint_violation <= 1e-7
    assert max(residuals(problem, result.q, result.parameters.target).values()) <= 1e-7


def test_a_capability_solve_stops_when_its_caller_cancels():
    import threading

    from optimizer import CancelledError

    cancel = threading.Event()
    cancel.set()
    with pytest.raises(CancelledError):
        optimize_configuration(quadruped_problem(), starts=4, cancel=cancel)
