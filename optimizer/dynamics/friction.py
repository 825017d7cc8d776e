"""Friction contacts: the ground's reactions are affine in the torques, and their cones linear.

While the contacts are held (eqs 2–12), eq 3 gives the contact forces as an affine function of
the torques, ``fc = Jf τ + fvg`` (eqs 4–5). By eq 1 (``M q̈ + h = B τ − Jcᵀ fc``) ``fc`` is what
the robot applies to the ground; the ground's reaction on the robot is ``λ = −fc``. A friction
contact asks ``λ`` to lie in a polyhedral cone, ``C λ ≤ d``, so the torques that keep every
contact in its cone form the polyhedron

    ``G τ ≤ h``,  ``G = −C Jf``,  ``h = d + C fvg``                                   (F1)

(:func:`reaction_constraints`), linear in ``τ`` at a configuration, with ``C`` and ``d`` from
:func:`contact_cones`:

- **Point foot** (:meth:`~optimizer.model.points.Contact.point`): the pyramid with ``k`` edges
  ``n + μ (cos θ_i t₁ + sin θ_i t₂)``, ``θ_i = 2πi/k``, inscribed in the Coulomb cone
  ``‖λ_t‖ ≤ μ λ_n`` about the unit normal ``n`` (``t₁`` is world x projected onto the tangent
  plane, ``t₂ = n × t₁``). Its facets, one between consecutive edges, are
  ``(cos φ_i t₁ + sin φ_i t₂ − μ cos(π/k) n)ᵀ λ ≤ 0`` with ``φ_i = 2π(i + ½)/k``.
- **Planar foot**: ``|tᵀ λ| ≤ μ nᵀ λ`` in the plane, ``t`` the normal turned by 90°.
- **Rectangular sole** of half-sides ``X = lx/2``, ``Y = ly/2`` (:meth:`Contact.surface`): the
  closed-form contact wrench cone of Caron, Pham and Nakamura ("Stability of surface contacts for
  humanoid robots", ICRA 2015), i.e. the wrenches that forces at the four corners, each in the
  pyramid ``|fx|, |fy| ≤ μ fz`` of the sole's axes, can produce. In the sole frame, with force
  ``f`` and moment ``τ`` about the sole's centre: ``|fx| ≤ μ fz``, ``|fy| ≤ μ fz`` (sliding),
  ``|τx| ≤ Y fz``, ``|τy| ≤ X fz`` (the centre of pressure in the sole), and
  ``τz,min ≤ τz ≤ τz,max`` with ``τz,min = −μ(X+Y) fz + |Y fx − μ τx| + |X fy − μ τy|`` and
  ``τz,max = μ(X+Y) fz − |Y fx + μ τx| − |X fy + μ τy|`` (the yaw moment), 16 rows. The
  world-aligned wrench of eq 2's rows is turned into the sole frame by the frame's rotation, so
  these rows depend on ``q``.
- Every friction contact also asks ``nᵀ λ ≥ f_min`` (the sole's ``fz ≥ f_min``).

Bilateral contacts add no rows: without any friction contact (F1) is empty and the feasible
accelerations are the torque box's zonotope (:mod:`optimizer.dynamics.polytope`). Each function
is written once on CasADi types: numbers at a state, symbols in the optimiser.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from ..model.points import Contact
from ..model.robot import Robot
from .quantities import Matrix

__all__ = ["contact_cones", "has_friction", "reaction_constraints", "reactions"]


def has_friction(robot: Robot) -> bool:
    """Whether any contact of ``robot`` has a friction model."""
    return any(c.friction for c in robot.contacts)


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(t₁, t₂)``: world x projected onto the plane normal to ``n`` (y if ``n`` is along x)."""
    for axis in np.eye(3)[:2]:
        t = axis - (axis @ n) * n
        if np.linalg.norm(t) > 1e-6:
            t1 = t / np.linalg.norm(t)
            return t1, np.cross(n, t1)
    raise AssertionError("unreachable: a unit vector is not along both x and y")


@functools.lru_cache(maxsize=1024)
def point_cone(contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    """``(C, d)`` of a point or planar foot: ``C λ ≤ d`` (the pyramid, then ``−nᵀλ ≤ −f_min``)."""
    n = np.array(contact.normal)
    mu = contact.mu
    if n.size == 2:
        t = np.array([-n[1], n[0]])
        rows = [t - mu * n, -t - mu * n]
    else:
        t1, t2 = _tangents(n)
        k = contact.edges
        phis = 2 * np.pi * (np.arange(k) + 0.5) / k
        rows = [np.cos(p) * t1 + np.sin(p) * t2 - mu * np.cos(np.pi / k) * n for p in phis]
    C = np.vstack([*rows, -n])
    d = np.zeros(len(C))
    d[-1] = -contact.fmin
    return C, d


@functools.lru_cache(maxsize=1024)
def sole_cone(contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    """``(H, d)`` of a rectangular sole: ``H w ≤ d`` for the wrench ``w = (f, τ)`` in its frame."""
    mu = contact.mu
    X, Y = contact.sole[0] / 2, contact.sole[1] / 2
    rows = [
        [1, 0, -mu, 0, 0, 0],
        [-1, 0, -mu, 0, 0, 0],
        [0, 1, -mu, 0, 0, 0],
        [0, -1, -mu, 0, 0, 0],
        [0, 0, -Y, 1, 0, 0],
        [0, 0, -Y, -1, 0, 0],
        [0, 0, -X, 0, 1, 0],
        [0, 0, -X, 0, -1, 0],
    ]
    for a in (1, -1):
        for b in (1, -1):
            # τz ≥ τz,min:  a(Y fx − μ τx) + b(X fy − μ τy) − μ(X+Y) fz − τz ≤ 0
            rows.append([a * Y, b * X, -mu * (X + Y), -a * mu, -b * mu, -1])
            # τz ≤ τz,max:  a(Y fx + μ τx) + b(X fy + μ τy) − μ(X+Y) fz + τz ≤ 0
            rows.append([a * Y, b * X, -mu * (X + Y), a * mu, b * mu, 1])
    rows.append([0, 0, -1, 0, 0, 0])
    H = np.array(rows, dtype=float)
    d = np.zeros(len(H))
    d[-1] = -contact.fmin
    return H, d


def contact_cones(
    robot: Robot, q: Matrix, rotations: dict[str, np.ndarray] | None = None
) -> tuple[Matrix, np.ndarray]:
    """``(C, d)`` on the stacked reactions of all contacts (``l`` columns, eq 2's row order).

    One block of rows per friction contact (module docstring); bilateral contacts have none.
    ``C`` depends on ``q`` only through the soles' rotations: numbers at a numeric ``q`` (a numpy
    array), an expression at a symbolic one. ``rotations``: the soles' rotations by frame, when
    the caller has them from elsewhere (the independent check's numeric pinocchio).
    """
    symbolic = isinstance(q, ca.SX | ca.MX)
    blocks, offsets, column = [], [], 0
    for contact in robot.contacts:
        width = len(contact.axes)
        if contact.friction:
            if contact.kind == "surface":
                H, d = sole_cone(contact)
                if rotations is not None:
                    R = np.asarray(rotations[contact.frame])
                else:
                    R = robot.symbolic.frame(contact.frame)(q, ca.DM.zeros(robot.nv))[1]
                    R = R if symbolic else R.full()
                block = ca.horzcat(ca.mtimes(H[:, :3], R.T), ca.mtimes(H[:, 3:], R.T)) if symbolic \
                    else np.hstack([H[:, :3] @ R.T, H[:, 3:] @ R.T])  # fmt: skip
            else:
                block, d = point_cone(contact)
            blocks.append((column, width, block))
            offsets.append(d)
        column += width
    d = np.concatenate(offsets) if offsets else np.zeros(0)
    if not symbolic:
        C = np.zeros((d.size, column))
        row = 0
        for start, width, block in blocks:
            C[row : row + block.shape[0], start : start + width] = block
            row += block.shape[0]
        return C, d
    if not blocks:
        return ca.SX(0, column), d
    rows = []
    for start, width, block in blocks:
        left = ca.SX(block.shape[0], start)
        right = ca.SX(block.shape[0], column - start - width)
        rows.append(ca.horzcat(left, ca.SX(block), right))
    return ca.vertcat(*rows), d


def reactions(Jf: Matrix, fvg: Matrix, tau: Matrix) -> Matrix:
    """The ground's reactions ``−(Jf τ + fvg)`` at the torques ``τ`` (eq 3's forces, negated).

    One row per held contact coordinate; numbers for numpy arguments, expressions for CasADi ones.

    Args:
        Jf: the forces' map from the torques (l × k).
        fvg: their part from velocity and gravity (l).
        tau: the torques (k), or one set per column.

    Returns:
        The reactions.
    """
    if isinstance(Jf, np.ndarray) and isinstance(tau, np.ndarray):
        fvg = np.asarray(fvg).reshape(-1, *([1] * (tau.ndim - 1)))
        return -(Jf @ tau + fvg)
    return -(ca.mtimes(Jf, tau) + fvg)


def reaction_constraints(
    C: Matrix, d: np.ndarray, Jf: Matrix, fvg: Matrix
) -> tuple[Matrix, Matrix]:
    """Eq F1: ``(G, h)`` with ``G τ ≤ h`` ⇔ the reactions ``−(Jf τ + fvg)`` lie in their cones.

    Numbers for numpy arguments, expressions for CasADi ones.
    """
    if isinstance(C, np.ndarray) and isinstance(Jf, np.ndarray):
        return -C @ Jf, d + C @ np.asarray(fvg).ravel()
    return -ca.mtimes(C, Jf), ca.DM(d) + ca.mtimes(C, fvg)
