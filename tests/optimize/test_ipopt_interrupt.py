"""Ctrl-C during an IPOPT solve is a KeyboardInterrupt, however CasADi reports it.

Seen once in a Ctrl-C of a 1000-start track: the interrupt arrived in CasADi's own call around
IPOPT, which raised ``RuntimeError: Error in Function::call for 'projection' ...
KeyboardInterrupt``; the CLI printed it as an internal error (exit 4), not stopping (exit 130).
"""


import numpy as np
import pytest

from optimizer.optimize.solvers.cache import compiled_problem
from optimizer.optimize.solvers.ipopt import run_ipopt
from problems.optimization import example2


class _Solver:
    """An IPOPT solver that fails as CasADi does, or returns with a given status."""

    def __init__(self, error=None, status="Solve_Succeeded"):
        self.error, self.status = error, status

    def __call__(self, **args):
        if self.error is not None:
            raise self.error
        return {"x": args["x0"]}

    def stats(self):
        return {"return_status": self.status, "success": self.status == "Solve_Succeeded"}


CASADI_INTERRUPT = RuntimeError(
    ".../casadi/core/function.cpp:1655:\nError in Function::call for 'projection' "
    "[IpoptInterface] at .../casadi/core/function.cpp:514:\nKeyboardInterrupt"
)


def test_an_interrupt_in_casadi_s_call_is_a_keyboard_interrupt():
    with pytest.raises(KeyboardInterrupt):
        run_ipopt(_Solver(CASADI_INTERRUPT), x0=np.zeros(2))


@pytest.mark.parametrize("status", ["NonIpopt_Exception_Thrown", "User_Requested_Stop"])
def test_an_interrupt_inside_ipopt_is_a_keyboard_interrupt(status):
    with pytest.raises(KeyboardInterrupt):
        run_ipopt(_Solver(status=status), x0=np.zeros(2))


def test_other_errors_and_solves_pass_through():
    with pytest.raises(RuntimeError, match="other"):
        run_ipopt(_Solver(RuntimeError("other")), x0=np.zeros(2))
    sol, stats = run_ipopt(_Solver(), x0=np.ones(2))
    assert stats["success"] and np.array_equal(sol["x"], np.ones(2))


def test_the_projection_of_a_multistart_start_stops_on_the_interrupt():
    """Through the real projection of Example II, its solver failing as CasADi's did."""
    with compiled_problem(example2("d1")).ipopt.checkout() as ipopt:
        real = ipopt.projector
        try:
            ipopt.projector = _Solver(CASADI_INTERRUPT)
            with pytest.raises(KeyboardInterrupt):
                ipopt.project(np.array([1.0, 0.2, 0.1]), np.array([0.5, 1.5]))
        finally:
            ipopt.projector = real


class _Swallowing(_Solver):
    """A solver that takes Ctrl-C itself and returns as if it had finished (CasADi can)."""

    def __call__(self, **args):
        import os
        import signal
        import time

        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)  # the handler runs here, in the main thread
        except KeyboardInterrupt:
            pass  # swallowed: the solve "succeeds" with a status of its own
        return {"x": args["x0"]}


def test_a_ctrl_c_that_the_solver_swallowed_still_stops_the_work():
    """Seen once in ~12 Ctrl-C'd CLI tracks: the work ran on after Ctrl-C (issue 28's leftover)."""
    from optimizer.progress import catching_interrupts, interrupted

    with catching_interrupts():
        with pytest.raises(KeyboardInterrupt):
            run_ipopt(_Swallowing(status="Maximum_Iterations_Exceeded"), x0=np.zeros(2))
        assert interrupted()
    with catching_interrupts():  # each command starts afresh
        assert not interrupted()
        sol, _ = run_ipopt(_Solver(), x0=np.ones(2))
        assert np.array_equal(sol["x"], np.ones(2))
