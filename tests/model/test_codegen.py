"""Compiled functions: the optimisation level of large generated C does not change a bit."""

import casadi as ca
import numpy as np
import pytest
from helpers import ready_robot

from optimizer.dynamics import metrics
from optimizer.dynamics.mapping import torque_mapping
from optimizer.dynamics.quantities import evaluate
from optimizer.model import codegen


@pytest.mark.slow
def test_o1_and_o2_libraries_give_bit_identical_results(tmp_path, monkeypatch):
    """Panda's −log d at its hand and the gradient, built at both levels, at 20 points.

    ``-O1`` serves the large sources (:data:`~optimizer.model.codegen.LARGE_SOURCE`) because
    neither level reorders floating-point arithmetic: the two libraries must agree exactly.
    """
    robot = ready_robot("panda")
    q = ca.SX.sym("q", robot.nq)
    x = evaluate(robot, robot.point("panda_hand", "xyz"), q, ca.DM.zeros(robot.nv))
    m = torque_mapping(x)
    A = ca.mtimes(m.Jp, m.Jp.T)
    f = -metrics.log_length(A, ca.DM([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93]))
    inner = ca.Function("inner", [q], [f, ca.gradient(f, q)])
    qm = ca.MX.sym("q", robot.nq)
    function = ca.Function("objective", [qm], inner(qm))
    outputs = {}
    for level, threshold in (("-O1", 0), ("-O2", 10**12)):
        monkeypatch.setattr(codegen, "LARGE_SOURCE", threshold)
        compiled = codegen.CompiledFunction(function, tmp_path / level, "objective")
        rng = np.random.default_rng(0)
        outputs[level] = [compiled(robot.random_configuration(rng)) for _ in range(20)]
    for a, b in zip(outputs["-O1"], outputs["-O2"], strict=True):
        for x1, x2 in zip(a, b, strict=True):
            assert np.isfinite(x1).all() and np.array_equal(x1, x2)
    reference = function(robot.random_configuration(np.random.default_rng(0)))
    np.testing.assert_allclose(outputs["-O1"][0][1].ravel(), np.asarray(reference[1]).ravel(),
                               rtol=1e-9, atol=1e-12)  # fmt: skip
