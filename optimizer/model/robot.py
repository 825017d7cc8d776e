"""The robot model of eq 1.

A pinocchio model with its actuation (selection matrix B), torque and joint limits, gravity and
contacts (eq 2), plus the points of interest the analysis looks at.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..exceptions import DimensionError, FrameError, LimitError, ModelError
from ..validate import (
    MAX_CONFIGURATIONS,
    MAX_TORQUE,
    MIN_TORQUE,
    integer,
    real_array,
    vector,
)
from .bounds import bounded
from .bridge import SymbolicModel, model_key, symbolic_model
from .efforts import placeholders
from .gate import check_model
from .inertia import check_inertias
from .joints import check_units, joint_layouts, sample_joints
from .points import COM, Contact, PointOfInterest

_FLOATING = {"JointModelFreeFlyer", "JointModelPlanar"}


def _robot_key(robot: Robot) -> str:
    parts = [
        robot.model_key,
        repr(robot.actuated),
        repr(
            [
                (c.frame, c.axes)
                + ((c.mu, c.normal, c.fmin, c.sole, c.edges) if c.friction else ())
                for c in robot.contacts
            ]
        ),
    ]
    parts += [a.tobytes().hex() for a in (robot.torque_limits, robot.lower, robot.upper)]
    return hashlib.sha256("|".join(parts).encode()).hexdigest()[:32]


class Robot:
    """A pinocchio model plus everything eq 1 needs.

    Args:
        model: the pinocchio model (copied; gravity is set on the copy).
        actuated: names of the actuated joints; default every joint but a floating root
            (free-flyer or planar). They define the n×k selection matrix ``B``.
        torque_limits: k positive limits (or one for all); default the model's (URDF ``effort``)
            limits, which must then be usable: positive and below pinocchio's "unbounded".
        position_limits: ``(lower, upper)`` over the nq coordinates; default the model's.
        gravity: ``True`` (the model's gravity), ``False`` (none) or a 3-vector.
        contacts: bilateral contacts that give ``Jc`` and ``J̇c q̇`` (eq 2).
        name: a label.

    Raises :class:`ModelError` (or a subclass) naming what to fix: a body with a negative mass or
    an inertia that is not positive semi-definite, a joint-space inertia matrix that is singular
    (a massless chain end), contacts listed twice, unusable torque limits.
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
            raise ModelError(f"model: give a pinocchio.Model, got {type(model).__name__}")
        self.model = pin.Model(model)
        self.name = name if isinstance(name, str) and name else model.name
        self._set_gravity(gravity)
        joint_layouts(self.model)  # a joint whose coordinates dynmanip does not know: refused
        check_inertias(self.model)
        check_model(self.model, name=self.name)  # dofs, depth, build memory: every source
        self.actuated = self._actuated_joints(actuated)
        self.B = self._selection_matrix()
        self.k = self.B.shape[1]
        self.torque_limits = self._torque_limits(torque_limits)
        self.lower, self.upper = self._position_limits(position_limits)
        self.contacts = self._contacts(contacts)
        #: The content hash of the model (see :func:`~optimizer.model.bridge.model_key`).
        self.model_key = model_key(self.model)
        for array in (self.B, self.torque_limits, self.lower, self.upper):
            array.flags.writeable = False
        #: What identifies this robot for a compiled solver: its model, actuation, torque and
        #: position limits and contacts (a hash, computed once: a robot is a value).
        self.key = _robot_key(self)
        self._frozen = True

    def __setattr__(self, name: str, value) -> None:
        if getattr(self, "_frozen", False):
            raise AttributeError(f"a Robot is a value: {name!r} cannot be set; build another")
        super().__setattr__(name, value)

    # -- construction helpers -------------------------------------------------------------------
    def _set_gravity(self, gravity: bool | Sequence[float]) -> None:
        if gravity is True:
            return
        g = np.zeros(3) if gravity is False else vector(gravity, "gravity", 3, magnitude=1e3)
        self.model.gravity = pin.Motion(g, np.zeros(3))

    def _actuated_joints(self, actuated: Sequence[str] | None) -> tuple[str, ...]:
        names = list(self.model.names)[1:]
        if actuated is None:
            return tuple(
                n
                for n in names
                if self.model.joints[self.model.getJointId(n)].shortname() not in _FLOATING
            )
        if isinstance(actuated, str) or not all(isinstance(n, str) for n in actuated):
            raise ModelError(f"actuated: give a list of joint names, got {actuated!r}")
        unknown = [n for n in actuated if n not in names]
        if unknown:
            raise ModelError(f"actuated: unknown joints {unknown}; the model's joints: {names}")
        if len(set(actuated)) != len(actuated):
            raise ModelError(f"actuated: joints listed twice: {list(actuated)}")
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
            raise ModelError("actuated: the robot has no actuated joint; name some")
        return np.column_stack(columns)

    def _torque_limits(self, limits: Sequence[float] | None) -> np.ndarray:
        if limits is None:
            effort = np.asarray(self.model.effortLimit, dtype=float)
            columns = np.argmax(self.B, axis=0)  # the actuated coordinates
            tau = effort[columns]
            bad = ~((tau > 0) & bounded(tau))
            if not np.any(bad):
                bad = placeholders(self.model, columns, tau)
            if np.any(bad):
                raise LimitError(
                    f"torque_limits: the model {self.name!r} gives no usable effort limit for "
                    f"actuated coordinates {np.flatnonzero(bad).tolist()} (got "
                    f"{tau[bad].tolist()}: missing, unbounded or placeholders, see "
                    f"optimizer.model.efforts): give torque_limits= (k = {self.k} positive values)"
                )
        else:
            tau = real_array(limits, "torque_limits", magnitude=None, error=LimitError).ravel()
            if tau.size == 1:
                tau = np.full(self.k, float(tau[0]))
            if tau.shape != (self.k,):
                raise DimensionError(
                    f"torque_limits: give {self.k} values (one per actuated coordinate) or one "
                    f"for all, got {tau.size}"
                )
        if np.any(tau < MIN_TORQUE) or np.any(tau > MAX_TORQUE):
            raise LimitError(
                f"torque_limits: give positive values in [{MIN_TORQUE:g}, {MAX_TORQUE:g}], "
                f"got {tau}"
            )
        return tau

    def _position_limits(self, limits) -> tuple[np.ndarray, np.ndarray]:
        nq = self.model.nq
        if limits is None:
            lower = np.array(self.model.lowerPositionLimit, dtype=float)
            upper = np.array(self.model.upperPositionLimit, dtype=float)
        else:
            if isinstance(limits, str) or not isinstance(limits, Sequence) or len(limits) != 2:
                raise DimensionError(
                    f"position_limits: give a pair (lower, upper) of {nq} values each, got "
                    f"{type(limits).__name__}"
                )
            lower, upper = (
                vector(x, f"position_limits[{i}]", nq, finite=False, magnitude=None)
                for i, x in enumerate(limits)
            )
        return check_limits(lower, upper, "position_limits")

    def _contacts(self, contacts: Sequence[Contact]) -> tuple[Contact, ...]:
        if isinstance(contacts, Contact) or not all(isinstance(c, Contact) for c in contacts):
            raise ModelError("contacts: give a list of Contact (Contact.point(frame), ...)")
        seen: dict[int, set[str]] = {}
        for i, contact in enumerate(contacts):
            try:
                self._check_frame(contact.frame)
            except FrameError as error:
                raise FrameError(f"contacts[{i}].frame: {error}") from None
            # Two frames on one body at one place hold the same coordinates twice.
            frame = self.model.frames[self.model.getFrameId(contact.frame)]
            key = (frame.parentJoint, tuple(np.round(frame.placement.translation, 12)))
            held = seen.setdefault(hash(key), set())
            twice = held & set(contact.axes)
            if twice:
                raise ModelError(
                    f"contacts: the contact at {contact.frame!r} holds {sorted(twice)} a second "
                    "time (another contact holds them at the same place): remove one"
                )
            held.update(contact.axes)
        return tuple(contacts)

    def _check_frame(self, name: str) -> None:
        if not isinstance(name, str):
            raise FrameError(f"frame: give a frame name (a string), got {name!r}")
        if name != COM and not self.model.existFrame(name):
            known = ", ".join(f.name for f in self.model.frames)
            raise FrameError(f"unknown frame {name!r}; the model's frames are: {known}")

    # -- accessors ------------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """The number of configuration coordinates, nq."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """The number of velocity (tangent) coordinates, nv = n."""
        return self.model.nv

    @property
    def frames(self) -> list[str]:
        """The model's frame names."""
        return [f.name for f in self.model.frames]

    @property
    def has_floating_base(self) -> bool:
        """Whether the first joint is a free flyer (a floating base)."""
        return self.model.nv > 0 and self.model.joints[1].shortname() in _FLOATING

    @property
    def symbolic(self) -> SymbolicModel:
        """The CasADi Functions of this robot's model.

        Built once, cached by the bridge in memory and on disk.
        """
        return symbolic_model(self.model, self.model_key)

    def point(self, frame: str, axes: str | Sequence[str] = "xyz") -> PointOfInterest:
        """A checked :class:`PointOfInterest` of this robot."""
        self._check_frame(frame)
        return PointOfInterest(frame, axes)

    def check_configuration(
        self, q: Sequence[float], v: Sequence[float] | None = None, field: str = "q"
    ):
        """``q`` (nq) and ``v`` (nv, default zero) as float arrays.

        Sizes, finite values within :data:`~optimizer.validate.MAX_MAGNITUDE`, unit quaternions and
        (cos, sin) pairs.
        """
        q = vector(q, field, self.nq)
        v = np.zeros(self.nv) if v is None else vector(v, "v", self.nv)
        check_units(self.model, q, field)
        return q, v

    def check_contacts(self, q: np.ndarray, point: PointOfInterest | None = None) -> None:
        """With numeric pinocchio at ``q``.

        The held coordinates of the contacts are independent (``Jc`` has full row rank) and no
        contact holds the point of interest; else :class:`ModelError` naming the contact.
        """
        if not self.contacts:
            return
        model, data = self.model, self.model.createData()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows: list[np.ndarray] = []
        for contact in self.contacts:
            fid = model.getFrameId(contact.frame)
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[contact.rows]
            stacked = np.vstack([*rows, J])
            if np.linalg.matrix_rank(stacked, tol=1e-9 * max(1.0, np.abs(stacked).max())) < len(
                stacked
            ):
                raise ModelError(
                    f"contacts: the contact at {contact.frame!r} (axes {''.join(contact.axes)}) "
                    "is rank deficient here: its held coordinates cannot move independently of "
                    "each other or of the contacts before it (hold fewer axes, e.g. "
                    "Contact.planar for a planar robot, or remove a duplicate)"
                )
            rows.append(J)
        if point is not None:
            self._check_point_free(data, point)

    def check_point_free(self, q: np.ndarray, point: PointOfInterest) -> None:
        """No contact holds the point of interest at ``q`` (numeric pinocchio).

        Args:
            q: a checked configuration.
            point: the point of interest.

        Raises:
            ModelError: naming the contact that holds it.
        """
        if self.contacts:
            data = self.model.createData()
            pin.framesForwardKinematics(self.model, data, q)
            self._check_point_free(data, point)

    def _check_point_free(self, data: pin.Data, point: PointOfInterest) -> None:
        model = self.model
        if point.frame == COM:
            return
        here = data.oMf[model.getFrameId(point.frame)].translation
        for contact in self.contacts:
            held = {a for a in contact.axes if a in point.axes}
            there = data.oMf[model.getFrameId(contact.frame)].translation
            if held and (point.frame == contact.frame or np.allclose(here, there, atol=1e-9)):
                raise ModelError(
                    f"point: {point.frame!r} is held by the contact at {contact.frame!r} "
                    f"(axes {sorted(held)}), so it cannot accelerate along them: choose "
                    "another point of interest or remove that contact"
                )

    def random_configurations(
        self,
        rng: np.random.Generator,
        count: int,
        low: np.ndarray | None = None,
        high: np.ndarray | None = None,
    ) -> np.ndarray:
        """``count × nq`` configurations, the project's one sampler.

        Euclidean coordinates uniform in ``[low, high]`` (default the joint limits, an unbounded
        coordinate (see :func:`bounded`) in [−1, 1]), orientations and (cos, sin) pairs uniform. A
        robot whose every joint is Euclidean is drawn in one call
        (``rng.uniform(low, high, (count, nq))``).
        """
        count = integer(count, "count", low=0, high=MAX_CONFIGURATIONS)
        lower = np.where(bounded(self.lower), self.lower, -1.0) if low is None else low
        upper = np.where(bounded(self.upper), self.upper, 1.0) if high is None else high
        if self.nq == self.nv and not self.has_floating_base:
            return rng.uniform(lower, upper, size=(count, self.nq))
        return sample_joints(self.model, rng, count, lower, upper)

    def with_contacts(self, contacts: Sequence[Contact]) -> Robot:
        """This robot with other contacts (e.g. friction ones): same model, actuation and limits."""
        return Robot(
            self.model,
            actuated=self.actuated,
            torque_limits=self.torque_limits,
            position_limits=(self.lower, self.upper),
            contacts=contacts,
            name=self.name,
        )

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """One configuration as :meth:`random_configurations` draws them."""
        return self.random_configurations(rng, 1)[0]

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, k={self.k}, "
            f"contacts={[c.frame for c in self.contacts]})"
        )


def check_limits(lower: np.ndarray, upper: np.ndarray, field: str):
    """``(lower, upper)`` with no NaN and ``lower ≤ upper``; ±inf (or ±max-float) is unbounded."""
    bad = np.flatnonzero(np.isnan(lower) | np.isnan(upper) | (lower > upper))
    if bad.size:
        raise LimitError(
            f"{field}: lower limit above upper limit (or NaN) at coordinates {bad.tolist()}: give "
            "lower ≤ upper (use ±inf for an unbounded side)"
        )
    return lower, upper
