"""The report's numbers in one call against the numeric path and numeric pinocchio.

The report's numbers in one call (optimizer.dynamics.snapshot) against the numeric path and numeric
pinocchio, and the states it leaves to the numeric path.
"""

import numpy as np
import pinocchio as pin
import pytest

import optimizer.dynamics.report as report
import optimizer.optimize.checks.objective as objective
from optimizer import AccelerationBounds, TorqueBounds
from optimizer.dynamics.snapshot import snapshot
from problems.optimization import example2, panda_problem

PROBLEMS = {
    "rrr_d1": lambda: example2("d1"),
    "rrr_d2": lambda: example2("d2"),
    "panda": panda_problem,
}


def _numeric(monkeypatch):
    """Every caller takes its numbers from ``snapshot.numbers``.

    Without the one-call path, the numeric path answers.
    """
    import optimizer.dynamics.snapshot as one_call

    monkeypatch.setattr(one_call, "snapshot", lambda *args, **kwargs: None)


@pytest.mark.parametrize("name", PROBLEMS)
def test_the_one_call_report_equals_the_numeric_path(name, monkeypatch):
    problem = PROBLEMS[name]()
    rng = np.random.default_rng(7)
    low, high = np.maximum(problem.lower, -3), np.minimum(problem.upper, 3)
    configurations = [rng.uniform(low, high) for _ in range(8)]
    u = rng.normal(size=len(problem.point.axes))
    fast = [objective.configuration_metrics(problem, q, u) for q in configurations]
    fast_values = [objective.objective_value(problem, q) for q in configurations]
    fast_reports = [
        report.metrics_report(problem.robot, problem.point, q, None, problem.weighting, u, True)
        for q in configurations
    ]
    _numeric(monkeypatch)
    for q, a, value, r in zip(configurations, fast, fast_values, fast_reports, strict=True):
        b = objective.configuration_metrics(problem, q, u)
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-12, err_msg=key)
        assert value == pytest.approx(objective.objective_value(problem, q), rel=1e-9)
        slow = report.metrics_report(
            problem.robot, problem.point, q, None, problem.weighting, u, True
        )
        for key in ("A", "center", "radii", "volume", "length", "projection"):
            np.testing.assert_allclose(r[key], slow[key], rtol=1e-9, atol=1e-12, err_msg=key)
        for key in ("tau", "norm", "qdd", "norm_Minv"):
            np.testing.assert_allclose(
                r["minimum_torques"][key], slow["minimum_torques"][key], rtol=1e-9, atol=1e-12
            )
        fast_v, slow_v = (np.round(x["polytope"]["vertices"], 9) for x in (r, slow))
        np.testing.assert_allclose(
            sorted(map(tuple, fast_v)), sorted(map(tuple, slow_v)), atol=1e-8
        )


def test_the_one_call_report_against_numeric_pinocchio():
    """d1 of eq 18 and d2 of eq 22 on the planar RRR, from pinocchio's own M⁻¹ and Jacobian."""
    problem = example2("d1")
    model, data = problem.robot.model, problem.robot.model.createData()
    tip = model.getFrameId("tip")
    u = np.array([0.6, 0.8])
    for q in np.random.default_rng(3).uniform(-2.5, 2.5, size=(6, 3)):
        s = snapshot(problem.robot, problem.point, q, None, TorqueBounds(), u)
        Minv = pin.computeMinverse(model, data, q)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)[:2]
        limits = problem.robot.torque_limits
        A1 = J @ Minv @ (3 * np.diag(limits**2)) @ Minv @ J.T  # eq 18: Wτ⁻¹ = k diag(τmax²)
        A2 = J @ Minv @ J.T  # eq 22 with Wq = M: Jq (Jqᵀ M Jq)⁻¹ Jqᵀ = M⁻¹
        assert s.d1 == pytest.approx(1 / np.sqrt(u @ np.linalg.solve(A1, u)), rel=1e-9)
        assert s.d2 == pytest.approx(1 / np.sqrt(u @ np.linalg.solve(A2, u)), rel=1e-9)
        np.testing.assert_allclose(s.Jp, J @ Minv, rtol=1e-9, atol=1e-12)


def test_the_one_call_report_leaves_singular_and_contact_states_to_the_numeric_path():
    problem = example2("d1")
    assert snapshot(problem.robot, problem.point, np.zeros(3)) is None  # the arm straight
    from problems.optimization import solo12_problem

    solo = solo12_problem()
    assert snapshot(solo.robot, solo.point, solo.reference) is None  # feet held
    # and the numeric path still answers there: length 4.95 along y on the flat ellipsoid
    metrics = objective.configuration_metrics(problem, np.zeros(3), [0.0, 1.0])
    assert metrics["d1"] > 0 and metrics["tau_norm"] is not None
    assert snapshot(problem.robot, problem.point, np.zeros(3), None, AccelerationBounds()) is None
