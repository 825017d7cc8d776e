"""Where the analysis looks.

Points of interest (a frame or the centre of mass, with the task coordinates that matter) and
bilateral contacts (eq 2), each naming the coordinates it holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..exceptions import DimensionError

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


@dataclass(frozen=True)
class Contact:
    """A bilateral contact (eq 2) at a frame: which of its 6 coordinates are held.

    ``Contact.point(f)`` holds the 3 translations, ``Contact.planar(f, "xy")`` the two in-plane
    translations of a planar robot, ``Contact.surface(f)`` all six coordinates.
    """

    frame: str
    axes: tuple[str, ...]

    def __init__(self, frame: str, axes: str | Sequence[str]) -> None:
        object.__setattr__(self, "frame", frame)
        object.__setattr__(self, "axes", _axes(axes, tuple(AXES)))

    @classmethod
    def point(cls, frame: str) -> Contact:
        """A point contact that holds its position in x, y and z."""
        return cls(frame, "xyz")

    @classmethod
    def planar(cls, frame: str, plane: str = "xy") -> Contact:
        """A contact that holds its position in ``plane`` (two axes), for planar robots."""
        return cls(frame, plane)

    @classmethod
    def surface(cls, frame: str) -> Contact:
        """A surface contact that holds the frame's position and orientation (six rows)."""
        return cls(frame, ("x", "y", "z", "rx", "ry", "rz"))

    @property
    def rows(self) -> list[int]:
        """The rows of the frame's 6-D Jacobian that the contact holds."""
        return [AXES[a] for a in self.axes]
