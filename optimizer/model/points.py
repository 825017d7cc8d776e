"""Where the analysis looks.

Points of interest (a frame or the centre of mass, with the task coordinates that matter) and
contacts, each naming the coordinates it holds: bilateral (eq 2) or, with a friction
coefficient, unilateral with friction.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import DimensionError, ModelError
from ..validate import integer, scalar, vector

__all__ = ["AXES", "COM", "Contact", "PointOfInterest"]

#: Rows of a 6-D frame quantity (linear first, as the bridge returns them).
AXES = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
COM = "com"


def _axes(axes: str | Sequence[str], allowed: Sequence[str]) -> tuple[str, ...]:
    """Parse ``"xy"`` or ``("x", "rz")`` into a tuple of axis names, checked against ``allowed``."""
    if not isinstance(axes, str) and not (
        isinstance(axes, Sequence) and all(isinstance(a, str) for a in axes)
    ):
        raise DimensionError(f"axes: give a string such as 'xy' or a list of names, got {axes!r}")
    if isinstance(axes, str):
        parsed: list[str] = []
        i = 0
        while i < len(axes):
            step = 2 if axes[i] == "r" else 1
            parsed.append(axes[i : i + step])
            i += step
    else:
        parsed = list(axes)
    if not parsed or any(a not in allowed for a in parsed) or len(set(parsed)) != len(parsed):
        raise DimensionError(
            f"axes: give distinct names among {list(allowed)} (e.g. 'xy', 'xyz'), got {axes!r}"
        )
    return tuple(parsed)


@dataclass(frozen=True)
class PointOfInterest:
    """A frame of the robot (or its centre of mass) and the task coordinates that matter.

    A frame of the robot (or its centre of mass, ``"com"``) and the task coordinates that matter,
    e.g. ``axes="xy"`` for a planar robot or ``"xyz"`` for a point in space.
    """

    frame: str
    axes: tuple[str, ...] = ("x", "y", "z")

    def __init__(self, frame: str, axes: str | Sequence[str] = "xyz") -> None:
        allowed = ("x", "y", "z") if frame == COM else tuple(AXES)
        object.__setattr__(self, "frame", frame)
        object.__setattr__(self, "axes", _axes(axes, allowed))

    @property
    def rows(self) -> list[int]:
        """Rows of the bridge's 6-D (or, for the CoM, 3-D) quantities this point keeps."""
        return [AXES[a] for a in self.axes]


#: Largest friction coefficient accepted (rubber on dry concrete is about 1; 10 is no friction
#: limit at all in practice) and the pyramid's edge counts.
MAX_MU = 10.0
MIN_EDGES, MAX_EDGES = 3, 64
#: Largest sole side (m) and largest minimum normal force (N).
MAX_SOLE, MAX_FMIN = 10.0, 1e6
#: Translation pairs of a planar contact and the axis that is "up" in each plane.
_UP = {("x", "y"): "y", ("x", "z"): "z", ("y", "z"): "z"}


@dataclass(frozen=True)
class Contact:
    """A contact at a frame: which of its 6 coordinates are held, and how it may push.

    Without ``mu`` the contact is bilateral (eq 2): it may pull as hard as it pushes and never
    slips, as in the paper. With a friction coefficient ``mu`` the ground's reaction lies in a
    friction pyramid about ``normal`` with at least ``fmin`` newtons along it
    (:mod:`optimizer.dynamics.friction`):

    - ``Contact.point(f, mu=0.6)``: a point foot holding x, y and z; ``normal`` in world axes
      (default +z), the pyramid with ``edges`` edges (default 4, the first along world x
      projected onto the tangent plane), inscribed in the Coulomb cone.
    - ``Contact.planar(f, "xy", mu=0.6)``: a point foot of a planar robot; ``normal`` in the plane
      (default the plane's vertical axis: y for ``"xy"``, z for ``"xz"`` and ``"yz"``).
    - ``Contact.surface(f, mu=0.6, sole=(lx, ly))``: a rectangular sole of length ``lx`` and width
      ``ly`` (m) along the frame's x and y, centred on the frame, pushing along the frame's z: the
      closed-form contact wrench cone of a rectangular foot.
    """

    frame: str
    axes: tuple[str, ...]
    mu: float | None = None
    normal: tuple[float, ...] | None = None
    fmin: float = 0.0
    sole: tuple[float, float] | None = None
    edges: int = 4

    def __init__(
        self,
        frame: str,
        axes: str | Sequence[str],
        mu: float | None = None,
        normal: Sequence[float] | None = None,
        fmin: float = 0.0,
        sole: Sequence[float] | None = None,
        edges: int = 4,
    ) -> None:
        put = functools.partial(object.__setattr__, self)
        put("frame", frame)
        put("axes", _axes(axes, tuple(AXES)))
        kind = self.kind
        if mu is None:
            given = [n for n, v in (("normal", normal), ("sole", sole)) if v is not None]
            given += [n for n, v, d in (("fmin", fmin, 0.0), ("edges", edges, 4)) if v != d]
            if given:
                raise ModelError(
                    f"{given[0]}: the contact at {frame!r} is bilateral (no mu); give mu (a "
                    "friction coefficient > 0) to make it a friction contact"
                )
            put("mu", None)
            put("normal", None)
            put("fmin", 0.0)
            put("sole", None)
            put("edges", 4)
            return
        if kind == "other":
            raise ModelError(
                f"mu: friction needs a point contact (axes xyz), a planar one (two translations) "
                f"or a surface (all six axes); the contact at {frame!r} holds "
                f"{''.join(self.axes)}: make it bilateral (no mu) or hold those axes"
            )
        put("mu", scalar(mu, "mu", high=MAX_MU, error=ModelError))
        if self.mu <= 0:
            raise ModelError(f"mu: give a friction coefficient > 0 (e.g. 0.6), got {self.mu:g}")
        put("fmin", scalar(fmin, "fmin", low=0.0, high=MAX_FMIN, error=ModelError))
        put("edges", integer(edges, "edges", low=MIN_EDGES, high=MAX_EDGES, error=ModelError))
        if kind == "surface":
            if normal is not None:
                raise ModelError("normal: a surface contact pushes along its frame's z; omit it")
            if sole is None:
                raise ModelError("sole: give the sole's size (lx, ly) in m, e.g. (0.2, 0.1)")
            size = vector(sole, "sole", 2, error=ModelError, magnitude=MAX_SOLE)
            if np.any(size <= 0):
                raise ModelError(f"sole: give a length and a width > 0 (m), got {size.tolist()}")
            put("sole", (float(size[0]), float(size[1])))
            put("normal", None)
            return
        if sole is not None:
            raise ModelError("sole: only a surface contact (Contact.surface) has a sole")
        width = 3 if kind == "point" else 2
        if normal is None:
            up = AXES[_UP[self.axes]] if kind == "planar" else 2  # type: ignore[index]
            n = np.array([1.0 if AXES[a] == up else 0.0 for a in self.axes])
        else:
            n = vector(normal, "normal", width, error=ModelError)
            if not np.any(n):
                raise ModelError(f"normal: give a non-zero direction of {width} values, got zeros")
            n = n / np.linalg.norm(n)
        put("normal", tuple(float(x) for x in n))

    @property
    def kind(self) -> str:
        """``"point"``, ``"planar"``, ``"surface"`` or ``"other"``, by the axes held."""
        if self.axes == ("x", "y", "z"):
            return "point"
        if self.axes in _UP:
            return "planar"
        if set(self.axes) == set(AXES):
            return "surface"
        return "other"

    @property
    def friction(self) -> bool:
        """Whether the contact has a friction model (else it is bilateral, eq 2)."""
        return self.mu is not None

    @classmethod
    def point(
        cls,
        frame: str,
        mu: float | None = None,
        normal: Sequence[float] | None = None,
        fmin: float = 0.0,
        edges: int = 4,
    ) -> Contact:
        """A point contact that holds its position in x, y and z (bilateral without ``mu``)."""
        return cls(frame, "xyz", mu=mu, normal=normal, fmin=fmin, edges=edges)

    @classmethod
    def planar(
        cls,
        frame: str,
        plane: str = "xy",
        mu: float | None = None,
        normal: Sequence[float] | None = None,
        fmin: float = 0.0,
    ) -> Contact:
        """A contact that holds its position in ``plane`` (two axes), for planar robots."""
        return cls(frame, plane, mu=mu, normal=normal, fmin=fmin)

    @classmethod
    def surface(
        cls,
        frame: str,
        mu: float | None = None,
        sole: Sequence[float] | None = None,
        fmin: float = 0.0,
    ) -> Contact:
        """A surface contact that holds the frame's position and orientation (six rows)."""
        return cls(frame, ("x", "y", "z", "rx", "ry", "rz"), mu=mu, sole=sole, fmin=fmin)

    @property
    def rows(self) -> list[int]:
        """The rows of the frame's 6-D Jacobian that the contact holds."""
        return [AXES[a] for a in self.axes]
