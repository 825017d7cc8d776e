"""Example I recovered.

The six planar-RRR configurations of Fig 5 and Tables 1–2, fitted to the paper's published numbers.

The paper gives no joint angles, but each row of Tables 1–2 fixes 12 numbers at its configuration:
‖τ‖, d1 (Table 1) and ‖τ‖_M⁻¹, d2 (Table 2) along 0°, 45° and 90°. :func:`fit` finds the three
angles that reproduce them best: a least-squares fit of the 12 relative residuals, on CasADi
expressions of the bridge's symbolic A(q) (eq 17 with eq 18 for d1, ``Wτ = I`` for ‖τ‖, eq 27 with
``Wq = M`` for d2 and ‖τ‖_M⁻¹), solved by IPOPT from a grid of starts. The recovered angles are kept
in :data:`RECOVERED` with their residuals; :func:`fit` recomputes them (a test does).
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np

from optimizer import AccelerationBounds, TorqueBounds, identity_weighting, manipulability_function

from .robots import planar_rrr

DIRECTIONS_DEG = (0.0, 45.0, 90.0)
#: Table 1 as published: per plot, (‖τ‖, d1) along →, ↗, ↑.
TABLE1 = (
    ((0.20, 4.43), (1.22, 0.70), (1.77, 0.49)),
    ((0.32, 2.73), (0.59, 1.44), (0.92, 0.94)),
    ((1.18, 0.73), (0.18, 4.80), (1.18, 0.74)),
    ((0.69, 1.26), (0.22, 3.85), (0.83, 1.04)),
    ((2.14, 0.41), (1.50, 0.57), (0.19, 4.65)),
    ((1.02, 0.85), (0.67, 1.28), (0.27, 3.20)),
)
#: Table 2 as published: per plot, (‖τ‖_M⁻¹, d2) along →, ↗, ↑.
TABLE2 = (
    ((0.54, 1.84), (1.10, 0.90), (1.52, 0.66)),
    ((0.78, 1.28), (0.62, 1.61), (1.04, 0.97)),
    ((1.50, 0.67), (0.53, 1.85), (1.50, 0.66)),
    ((0.80, 1.24), (0.89, 1.11), (1.69, 0.59)),
    ((1.73, 0.58), (1.21, 0.82), (0.55, 1.81)),
    ((1.14, 0.88), (0.64, 1.55), (0.79, 1.26)),
)
#: The recovered configurations (rad) and the root-mean-square relative residual of their fit
#: over the 12 published numbers, from :func:`fit` (grid of 8³ starts).
RECOVERED: tuple[tuple[tuple[float, float, float], float], ...] = (
    ((0.056048, -1.451482, -0.124247), 0.00628),
    ((0.223961, 0.070495, -1.264055), 0.00495),
    ((3.141399, -0.473314, -0.276887), 0.00657),
    ((1.541206, -0.171056, 0.459878), 0.00714),
    ((2.028338, 0.568749, 0.426997), 0.00703),
    ((1.659391, -0.066712, 0.947448), 0.00353),
)


def published(plot: int) -> np.ndarray:
    """The 12 published numbers of a plot (1–6): ‖τ‖, d1, ‖τ‖_M⁻¹, d2 for each direction."""
    return np.array(
        [v for deg in range(3) for v in (*TABLE1[plot - 1][deg], *TABLE2[plot - 1][deg])]
    )


def model() -> ca.Function:
    """``q -> the 12 numbers`` in the order of :func:`published`, symbolically."""
    robot = planar_rrr()
    tip = robot.point("tip", "xy")
    q = ca.SX.sym("q", 3)
    zero = ca.DM.zeros(3)
    A1 = manipulability_function(robot, tip, TorqueBounds())(q, zero)[0]
    A_plain = manipulability_function(robot, tip, identity_weighting(robot))(q, zero)[0]
    A2 = manipulability_function(robot, tip, AccelerationBounds())(q, zero)[0]
    values = []
    for deg in DIRECTIONS_DEG:
        u = ca.DM([np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))])
        inv2 = ca.dot(u, ca.solve(A2, u))
        values += [
            ca.sqrt(ca.dot(u, ca.solve(A_plain, u))),  # ‖τ‖ of the Wτ = I minimum torques
            1 / ca.sqrt(ca.dot(u, ca.solve(A1, u))),  # d1, eq 33 with eq 18
            ca.sqrt(inv2),  # ‖τ‖_M⁻¹ = 1/d2 (Wτ = M⁻¹ = Jqᵀ M Jq for this robot)
            1 / ca.sqrt(inv2),  # d2, eq 27 with Wq = M
        ]
    return ca.Function("example1", [q], [ca.vertcat(*values)])


def fit(plot: int, grid: int = 8) -> list[tuple[np.ndarray, float]]:
    """The local minima of the fit for a plot, best first.

    ``(q, rms relative residual)``, distinct to 1e-4 rad (q2, q3 wrapped to (−π, π]; q1 to [0, π):
    turning the arm by π turns the ellipses by π, which leaves every length and torque norm as it
    is).
    """
    f = model()
    q = ca.SX.sym("q", 3)
    target = published(plot)
    r = (f(q) - target) / target
    solver = ca.nlpsol(
        "fit", "ipopt", {"x": q, "f": 0.5 * ca.sumsqr(r)},
        {"ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12}, "print_time": 0,
         "show_eval_warnings": False},
    )  # fmt: skip
    found: list[tuple[np.ndarray, float]] = []
    axis = np.linspace(-np.pi, np.pi, grid, endpoint=False) + np.pi / grid
    for start in itertools.product(axis, axis, axis):
        sol = solver(x0=start, lbx=-4 * np.pi, ubx=4 * np.pi)
        if not solver.stats()["success"]:
            continue
        x = np.angle(np.exp(1j * sol["x"].full().ravel()))
        x[0] = np.mod(x[0], np.pi)  # q1 and q1 + π give the same lengths (the ellipse is symmetric)
        rms = float(np.sqrt(2 * float(sol["f"]) / len(target)))
        if all(np.abs(np.angle(np.exp(1j * (x - y)))).max() > 1e-4 for y, _ in found):
            found.append((x, rms))
    return sorted(found, key=lambda item: item[1])
