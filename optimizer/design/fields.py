"""Design fields: what one design parameter sets, and where it lives in a robot's model.

A field is written as a call, in Python or in a document:

- ``length(name)``: the distance from the parent joint to the joint or frame ``name`` (its
  placement's translation, scaled along its own direction); ``length(name, y)``: that
  translation's ``y`` entry only, in absolute value. ``stretch=True`` (``length(name, stretch)``
  in a document) also stretches the link it ends, at constant mass: the link's centre of mass and
  inertia follow its length (:data:`~optimizer.model.design_slots.BODY_STRETCH`);
- ``mass(body)``: a body's mass (kg), its inertia scaled with it; ``body`` is a body frame or a
  joint (its whole body, fixed links merged into it included);
- ``com(body, x)``: one entry of a body's centre of mass (m), in the body's frame;
- ``gear(joint)``: a factor on the joint's gear ratio (nominal 1): its torque limit scales by the
  factor and its armature (reflected rotor inertia) by the factor squared.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import DesignError
from ..model.design_slots import (
    ARMATURE,
    BODY_COM,
    BODY_MASS,
    BODY_STRETCH,
    FRAME_PLACEMENT,
    JOINT_PLACEMENT,
    Slot,
)
from ..model.robot import Robot

__all__ = ["Field", "Resolved", "com", "gear", "length", "mass", "parse_field"]

_AXES = "xyz"
KINDS = ("length", "mass", "com", "gear")


@dataclass(frozen=True)
class Field:
    """One design field.

    ``kind`` (length, mass, com, gear), the joint, frame or body ``name``, an ``axis`` (x, y or
    z, for a length entry or a centre of mass) and ``stretch`` (lengths).
    """

    kind: str
    name: str
    axis: str | None = None
    stretch: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or self.kind not in KINDS:
            raise DesignError(f"parameters: unknown field kind {self.kind!r}; give one of {KINDS}")
        if not isinstance(self.name, str) or not self.name:
            raise DesignError(f"parameters: {self.kind}(...) needs a joint, frame or body name")
        if self.axis is not None and (not isinstance(self.axis, str) or self.axis not in _AXES):
            raise DesignError(
                f"parameters: {self.kind}({self.name}): the axis is x, y or z, not {self.axis!r}"
            )
        if not isinstance(self.stretch, bool):
            raise DesignError(
                f"parameters: {self.kind}({self.name}): stretch is True or False, not "
                f"{self.stretch!r}"
            )
        if self.kind == "com" and self.axis is None:
            raise DesignError(f"parameters: com({self.name}, ...) needs an axis: x, y or z")
        if self.stretch and self.kind != "length":
            raise DesignError(f"parameters: {self}: only a length stretches its link")

    def __str__(self) -> str:
        extra = [a for a in (self.axis, "stretch" if self.stretch else None) if a]
        return f"{self.kind}({', '.join([self.name, *extra])})"


def length(name: str, axis: str | None = None, stretch: bool = False) -> Field:
    """The length from the parent joint to the joint or frame ``name`` (or its ``axis`` entry).

    Args:
        name: a joint's or a leaf frame's name.
        axis: one entry of its placement (``"x"``, ``"y"`` or ``"z"``), or ``None`` for the whole
            placement scaled along itself.
        stretch: the link it ends stretches too, at constant mass (its CoM and inertia follow).

    Returns:
        The :class:`Field`.

    Raises:
        DesignError: no name, or an axis that is not x, y or z (a name the robot lacks is
            refused by the :class:`~optimizer.design.design.Design`).
    """
    return Field("length", name, axis, stretch)


def mass(body: str) -> Field:
    """The mass of ``body`` (a body frame or a joint's body), its inertia scaled with it.

    Args:
        body: a body frame's name, or a joint's (its body).

    Returns:
        The :class:`Field`.

    Raises:
        DesignError: no name (a body the robot lacks is refused by the
            :class:`~optimizer.design.design.Design`).
    """
    return Field("mass", body)


def com(body: str, axis: str) -> Field:
    """One entry of the centre of mass of ``body``, in its frame.

    Args:
        body: a body frame's name, or a joint's (its body).
        axis: ``"x"``, ``"y"`` or ``"z"``.

    Returns:
        The :class:`Field`.

    Raises:
        DesignError: no name, or an axis that is not x, y or z (a name the robot lacks is
            refused by the :class:`~optimizer.design.design.Design`).
    """
    return Field("com", body, axis)


def gear(joint: str) -> Field:
    """A factor on the gear ratio of ``joint``: its torque limit ×factor, its armature ×factor².

    Args:
        joint: an actuated joint's name.

    Returns:
        The :class:`Field`.

    Raises:
        DesignError: no name (a joint the robot lacks is refused by the
            :class:`~optimizer.design.design.Design`).
    """
    return Field("gear", joint)


_WORD = re.compile(r"\w+")


def _call(text: str) -> list[str] | None:
    """``"kind(a, b, c)"`` as ``[kind, a, b, c]`` (one to three entries), else None.

    One pass over the text (a regular expression with nested optional groups took cubic time on
    a malformed field).
    """
    head, paren, tail = text.strip().partition("(")
    kind = head.strip()
    if not paren or not tail.endswith(")") or not _WORD.fullmatch(kind):
        return None
    inner = tail[:-1]
    if "(" in inner or ")" in inner:
        return None
    entries = [entry.strip() for entry in inner.split(",")]
    if len(entries) > 3 or not all(entries):
        return None
    return [kind, *entries]


def parse_field(text: str | Field) -> Field:
    """A :class:`Field` from text: ``"length(joint2)"``, ``"com(link3, x)"``, ...

    Or ``"length(joint2, y, stretch)"``; a :class:`Field` is returned as it is. Linear in the
    text's length.

    Args:
        text: the field's text, or a :class:`Field`.

    Returns:
        The field.

    Raises:
        DesignError: the text is not of the form ``kind(name[, entry[, entry]])``.
    """
    if isinstance(text, Field):
        return text
    match = _call(text) if isinstance(text, str) else None
    if match is None:
        shown = repr(text) if len(repr(text)) <= 80 else repr(text)[:77] + "..."
        raise DesignError(
            f"parameters: {shown} is not a field; write e.g. 'length(joint2)', 'mass(link3)', "
            "'com(link3, x)' or 'gear(joint1)'"
        )
    kind, name, *rest = match
    stretch = "stretch" in rest
    axes = [r for r in rest if r != "stretch"]
    if len(axes) > 1 or (axes and axes[0] not in _AXES):
        raise DesignError(f"parameters: {text!r}: the optional entries are an axis and 'stretch'")
    return Field(kind, name, axes[0] if axes else None, stretch)


@dataclass(frozen=True)
class Resolved:
    """A field on a robot: its slots, nominal value, and its torque column (gears only)."""

    field: Field
    slots: tuple[Slot, ...]
    nominal: float
    torque_column: int | None = None


def _joint(model: pin.Model, name: str) -> int | None:
    return model.getJointId(name) if model.existJointName(name) else None


def _unknown(field: Field, what: str, names) -> DesignError:
    listed = ", ".join(list(names)[:40])
    return DesignError(f"parameters: {field}: {field.name!r} is not {what}; give one of: {listed}")


def _length(model: pin.Model, field: Field) -> Resolved:
    joint = _joint(model, field.name)
    if joint is not None and joint > 0:
        translation, kind, index = model.jointPlacements[joint].translation, JOINT_PLACEMENT, joint
        body = model.parents[joint]
    elif model.existFrame(field.name):
        index = model.getFrameId(field.name)
        frame = model.frames[index]
        children = [
            f.name for f in model.frames if f.parentFrame == index and f.name != frame.name
        ]
        if frame.type == pin.FrameType.JOINT or children:
            raise DesignError(
                f"parameters: {field}: frame {field.name!r} has frames placed after it "
                f"({', '.join(children[:5])}); give the length of the joint instead"
            )
        translation, kind, body = frame.placement.translation, FRAME_PLACEMENT, frame.parentJoint
    else:
        raise _unknown(field, "a joint or a frame", [f.name for f in model.frames])
    t = np.array(translation, dtype=float)
    if field.axis is None:
        nominal = float(np.linalg.norm(t))
        base, direction = np.zeros(3), t / max(nominal, 1e-300)
    else:
        a = _AXES.index(field.axis)
        nominal = abs(float(t[a]))
        base, direction = t.copy(), np.zeros(3)
        base[a], direction[a] = 0.0, np.sign(t[a])
    if nominal <= 1e-9:
        raise DesignError(
            f"parameters: {field}: the nominal length is 0 ({t.tolist()}), so it has no "
            "direction to scale along; give a component with length(name, axis)"
        )
    slots = [Slot(kind, index, (*base, *direction))]
    if field.stretch:
        if body == 0:
            raise DesignError(f"parameters: {field}: the link before {field.name!r} is fixed")
        slots.append(Slot(BODY_STRETCH, body, (-1.0, *direction, nominal)))
    return Resolved(field, tuple(slots), nominal)


def _body(model: pin.Model, field: Field) -> tuple[int, int, pin.Inertia]:
    """``(joint, frame or −1, nominal inertia)`` of a body frame or a joint's body."""
    joint = _joint(model, field.name)
    if joint is None and model.existFrame(field.name):
        frame = model.frames[model.getFrameId(field.name)]
        if frame.type == pin.FrameType.BODY:
            if frame.inertia.mass > 0:
                return frame.parentJoint, model.getFrameId(field.name), frame.inertia
            identity = np.allclose(frame.placement.homogeneous, np.eye(4))
            if identity and frame.parentJoint > 0:
                joint = frame.parentJoint
            elif frame.parentJoint > 0:
                owner = model.names[frame.parentJoint]
                raise DesignError(
                    f"parameters: {field}: the model keeps no inertia of its own for "
                    f"{field.name!r}: it is merged into the body of joint {owner!r}; give "
                    f"{field.kind}({owner}{', ' + field.axis if field.axis else ''}) instead"
                )
    if joint is None or joint == 0:
        bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        raise _unknown(field, "a moving body or joint", bodies + list(model.names[1:]))
    return joint, -1, model.inertias[joint]


def resolve(robot: Robot, field: Field) -> Resolved:
    """Where ``field`` lives in ``robot``'s model, or :class:`DesignError` naming it."""
    model = robot.model
    if field.kind == "length":
        return _length(model, field)
    if field.kind in ("mass", "com"):
        joint, frame, inertia = _body(model, field)
        if field.kind == "mass":
            if inertia.mass <= 0:
                raise DesignError(f"parameters: {field}: the body's nominal mass is 0")
            return Resolved(field, (Slot(BODY_MASS, joint, (float(frame),)),), float(inertia.mass))
        a = _AXES.index(field.axis)
        slot = Slot(BODY_COM, joint, (float(frame), float(a)))
        return Resolved(field, (slot,), float(inertia.lever[a]))
    joint = _joint(model, field.name)
    if joint is None or joint == 0:
        raise _unknown(field, "a joint", model.names[1:])
    if field.name not in robot.actuated or model.joints[joint].nv != 1:
        raise DesignError(
            f"parameters: {field}: {field.name!r} is not a one-dof actuated joint; give one of "
            f"{', '.join(robot.actuated)}"
        )
    v = model.joints[joint].idx_v
    column = int(np.flatnonzero(robot.B[v])[0])
    slots = (Slot(ARMATURE, v, (float(model.armature[v]),)),) if model.armature[v] else ()
    return Resolved(field, slots, 1.0, column)
