"""CompiledFunction: SX Functions compile; a QP that may fail returns when ``tolerate`` says so."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from optimizer.exceptions import BridgeError
from optimizer.model.codegen import CompiledFunction, tolerate_failures


def _qp_function() -> ca.Function:
    """``min ½|x|²  s.t.  x₀ + x₁ = b,  0 ≤ x ≤ 1``: infeasible for b > 2 (or b < 0)."""
    qp = ca.conic(
        "small_qp",
        "daqp",
        {"h": ca.Sparsity.dense(2, 2), "a": ca.Sparsity.dense(1, 2)},
        {"error_on_fail": False},
    )
    b = ca.MX.sym("b")
    x = qp(h=ca.DM.eye(2), g=ca.DM.zeros(2), a=ca.DM([[1, 1]]), lba=b, uba=b, lbx=0, ubx=1)["x"]
    return ca.Function("small", [b], [x])


def test_a_failed_qp_fails_its_compiled_caller_unless_tolerated(tmp_path):
    f = _qp_function()
    strict = CompiledFunction(f, tmp_path, "strict")
    np.testing.assert_allclose(strict(1.0)[0].ravel(), [0.5, 0.5], atol=1e-12)
    with pytest.raises(BridgeError):
        strict(3.0)  # infeasible: CasADi's C fails the whole call
    tolerant = CompiledFunction(f, tmp_path, "tolerant", tolerate=("small_qp",))
    assert tolerant.library != strict.library
    np.testing.assert_allclose(tolerant(1.0)[0].ravel(), [0.5, 0.5], atol=1e-12)
    x = tolerant(3.0)[0].ravel()  # returns: the caller checks the answer
    assert abs(x.sum() - 3.0) > 1e-6 or np.any(x > 1 + 1e-9)  # it does not meet the constraint


def test_an_unknown_solver_is_an_error():
    with pytest.raises(BridgeError, match="no failure check"):
        tolerate_failures("int main(void) { return 0; }\n", ("missing_qp",))


def test_an_sx_function_compiles(tmp_path):
    """An SX Function compiles and gives the VM's numbers (its inputs were once declared twice)."""
    x = ca.SX.sym("x", 3)
    f = ca.Function("sx_function", [x], [ca.sin(x) * ca.sumsqr(x), ca.jacobian(ca.sumsqr(x), x)])
    compiled = CompiledFunction(f, tmp_path, "sx")
    point = np.array([0.3, -1.2, 2.0])
    for got, expected in zip(compiled(point), f(point), strict=True):
        np.testing.assert_allclose(got, np.asarray(expected), rtol=1e-15, atol=0)
