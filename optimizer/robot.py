"""The robot model of eq 1: a pinocchio model with its actuation (selection matrix B), torque and
joint limits, gravity and contacts (eq 2), plus the points of interest the analysis looks at."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from .bridge import SymbolicModel, symbolic_model
from .exceptions import DimensionError, FrameError, LimitError, ModelError

#: Rows of a 6-D frame quantity (linear first, as the bridge returns them).
AXES = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}
COM = "com"
#: Limits at or beyond this magnitude mean "unbounded" (pinocchio stores ±max-float for them).
UNBOUNDED = 1e10
_FLOATING = {"JointModelFreeFlyer", "JointModelPlanar"}


def bounded(limits: np.ndarray) -> np.ndarray:
    """Which entries of ``limits`` are real bounds (below :data:`UNBOUNDED` in magnitude)."""
    return np.abs(np.asarray(limits, dtype=float)) < UNBOUNDED


def _axes(axes: str | Sequence[str], allowed: Sequence[str]) -> tuple[str, ...]:
    """Parse ``"xy"`` or ``("x", "rz")`` into a tuple of axis names, checked against ``allowed``."""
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
        raise DimensionError(f"axes {axes!r} must be distinct names among {list(allowed)}")
    return tuple(parsed)


@dataclass(frozen=True)
class PointOfInterest:
    """A frame of the robot (or its centre of mass, ``"com"``) and the task coordinates that
    matter, e.g. ``axes="xy"`` for a planar robot or ``"xyz"`` for a point in space."""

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
    translations of a planar robot, ``Contact.surface(f)`` all six coordinates."""

    frame: str
    axes: tuple[str, ...]

    def __init__(self, frame: str, axes: str | Sequence[str]) -> None:
        object.__setattr__(self, "frame", frame)
        object.__setattr__(self, "axes", _axes(axes, tuple(AXES)))

    @classmethod
    def point(cls, frame: str) -> Contact:
        return cls(frame, "xyz")

    @classmethod
    def planar(cls, frame: str, plane: str = "xy") -> Contact:
        return cls(frame, plane)

    @classmethod
    def surface(cls, frame: str) -> Contact:
        return cls(frame, ("x", "y", "z", "rx", "ry", "rz"))

    @property
    def rows(self) -> list[int]:
        return [AXES[a] for a in self.axes]


class Robot:
    """A pinocchio model plus everything eq 1 needs.

    Args:
        model: the pinocchio model (copied; gravity is set on the copy).
        actuated: names of the actuated joints; default every joint but a floating root
            (free-flyer or planar). They define the n×k selection matrix ``B``.
        torque_limits: k positive limits; default the model's (URDF ``effort``) limits.
        position_limits: ``(lower, upper)`` over the nq coordinates; default the model's.
        gravity: ``True`` (the model's gravity), ``False`` (none) or a 3-vector.
        contacts: bilateral contacts that give ``Jc`` and ``J̇c q̇`` (eq 2).
        name: a label.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        actuated: Sequence[str] | None = None,
        torque_limits: Sequence[float] | None = None,
        position_limits: tuple[Sequence[float], Sequence[float]] | None = None,
        gravity: bool | Sequence[float] = True,
        contacts: Sequence[Contact] = (),
        name: str = "",
    ) -> None:
        if not isinstance(model, pin.Model):
            raise ModelError(f"expected a pinocchio.Model, got {type(model).__name__}")
        self.model = pin.Model(model)
        self.name = name or model.name
        self._set_gravity(gravity)
        self.actuated = self._actuated_joints(actuated)
        self.B = self._selection_matrix()
        self.k = self.B.shape[1]
        self.torque_limits = self._torque_limits(torque_limits)
        self.lower, self.upper = self._position_limits(position_limits)
        for contact in contacts:
            self._check_frame(contact.frame)
        self.contacts = tuple(contacts)

    # -- construction helpers -------------------------------------------------------------------
    def _set_gravity(self, gravity: bool | Sequence[float]) -> None:
        if gravity is True:
            return
        g = np.zeros(3) if gravity is False else np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise DimensionError(f"gravity must be True, False or a finite 3-vector, got {gravity}")
        self.model.gravity = pin.Motion(g, np.zeros(3))

    def _actuated_joints(self, actuated: Sequence[str] | None) -> tuple[str, ...]:
        names = list(self.model.names)[1:]
        if actuated is None:
            return tuple(
                n
                for n in names
                if self.model.joints[self.model.getJointId(n)].shortname() not in _FLOATING
            )
        unknown = [n for n in actuated if n not in names]
        if unknown:
            raise ModelError(f"unknown actuated joints {unknown}; the model's joints: {names}")
        if len(set(actuated)) != len(actuated):
            raise ModelError(f"actuated joints listed twice: {list(actuated)}")
        return tuple(actuated)

    def _selection_matrix(self) -> np.ndarray:
        columns = []
        for name in self.actuated:
            joint = self.model.joints[self.model.getJointId(name)]
            for i in range(joint.nv):
                column = np.zeros(self.model.nv)
                column[joint.idx_v + i] = 1.0
                columns.append(column)
        if not columns:
            raise ModelError("the robot has no actuated joint")
        return np.column_stack(columns)

    def _torque_limits(self, limits: Sequence[float] | None) -> np.ndarray:
        if limits is None:
            tau = self.B.T @ np.asarray(self.model.effortLimit, dtype=float)
        else:
            tau = np.asarray(limits, dtype=float).ravel()
            if tau.size == 1:
                tau = np.full(self.k, float(tau[0]))
            if tau.shape != (self.k,):
                raise DimensionError(f"{self.k} torque limits expected, got {tau.size}")
            if not np.all(np.isfinite(tau)) or np.any(tau <= 0):
                raise LimitError(f"torque limits must be positive and finite, got {tau}")
        return tau

    def _position_limits(self, limits) -> tuple[np.ndarray, np.ndarray]:
        if limits is None:
            lower = np.array(self.model.lowerPositionLimit, dtype=float)
            upper = np.array(self.model.upperPositionLimit, dtype=float)
        else:
            lower, upper = (np.asarray(x, dtype=float).ravel() for x in limits)
        if lower.shape != (self.model.nq,) or upper.shape != (self.model.nq,):
            raise DimensionError(
                f"position limits need {self.model.nq} values each, got {lower.size} and "
                f"{upper.size}"
            )
        if np.any(np.isnan(lower)) or np.any(np.isnan(upper)) or np.any(lower > upper):
            bad = np.flatnonzero(~(lower <= upper))
            raise LimitError(f"lower limit above upper limit (or NaN) at coordinates {bad}")
        return lower, upper

    def _check_frame(self, name: str) -> None:
        if name != COM and (not isinstance(name, str) or not self.model.existFrame(name)):
            known = ", ".join(f.name for f in self.model.frames)
            raise FrameError(f"unknown frame {name!r}; the model's frames are: {known}")

    # -- accessors ------------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def frames(self) -> list[str]:
        return [f.name for f in self.model.frames]

    @property
    def has_floating_base(self) -> bool:
        return self.model.nv > 0 and self.model.joints[1].shortname() in _FLOATING

    @cached_property
    def symbolic(self) -> SymbolicModel:
        """The CasADi Functions of this robot's model (built once, cached in memory and disk)."""
        return symbolic_model(self.model)

    def point(self, frame: str, axes: str | Sequence[str] = "xyz") -> PointOfInterest:
        """A checked :class:`PointOfInterest` of this robot."""
        self._check_frame(frame)
        return PointOfInterest(frame, axes)

    def limited_torques(self) -> np.ndarray:
        """The torque limits, or :class:`LimitError` if the model gives none usable."""
        tau = self.torque_limits
        if not np.all(np.isfinite(tau)) or np.any(tau <= 0):
            raise LimitError(
                f"robot {self.name!r} has no usable torque limits ({tau}): give torque_limits="
            )
        return tau

    def check_configuration(self, q: Sequence[float], v: Sequence[float] | None = None):
        """``q`` (nq) and ``v`` (nv, default zero) as float arrays, checked for size and NaN."""
        q = np.asarray(q, dtype=float).ravel()
        v = np.zeros(self.nv) if v is None else np.asarray(v, dtype=float).ravel()
        if q.shape != (self.nq,):
            raise DimensionError(f"q must have {self.nq} entries, got {q.size}")
        if v.shape != (self.nv,):
            raise DimensionError(f"v must have {self.nv} entries, got {v.size}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise DimensionError("q and v must be finite")
        return q, v

    def random_configurations(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count × nq`` configurations drawn uniformly within the joint limits; unbounded
        coordinates (see :func:`bounded`) are drawn in [−1, 1], orientations uniformly."""
        lower = np.where(bounded(self.lower), self.lower, -1.0)
        upper = np.where(bounded(self.upper), self.upper, 1.0)
        Q = np.tile(pin.neutral(self.model), (count, 1))
        for joint in self.model.joints[1:]:
            a, kind = joint.idx_q, joint.shortname()
            if kind in _FLOATING:
                t = 3 if kind == "JointModelFreeFlyer" else 2
                Q[:, a : a + t] = rng.uniform(lower[a : a + t], upper[a : a + t], (count, t))
                if t == 3:
                    quat = rng.normal(size=(count, 4))
                    Q[:, a + 3 : a + 7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
                else:
                    theta = rng.uniform(-np.pi, np.pi, count)
                    Q[:, a + 2], Q[:, a + 3] = np.cos(theta), np.sin(theta)
            elif joint.nq == joint.nv:
                b = a + joint.nq
                Q[:, a:b] = rng.uniform(lower[a:b], upper[a:b], (count, joint.nq))
            else:  # unbounded revolute joints (cos, sin)
                theta = rng.uniform(-np.pi, np.pi, count)
                Q[:, a], Q[:, a + 1] = np.cos(theta), np.sin(theta)
        return Q

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """One configuration as :meth:`random_configurations` draws them."""
        return self.random_configurations(rng, 1)[0]

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, k={self.k}, "
            f"contacts={[c.frame for c in self.contacts]})"
        )
