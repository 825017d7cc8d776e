"""Design slots: the model fields the bridge replaces by symbols.

A slot names one field of a pinocchio model and how one scalar sets it. The compiled bridge
(``src/bridge/design.cpp``) substitutes a symbol for each slot into a cast of the model before
Pinocchio's algorithms run; :func:`apply` sets the same fields to numbers on a copy of a numeric
model, for the numeric checks of a design. The kinds and their ``data``:

- :data:`JOINT_PLACEMENT` (index: joint): the joint's placement translation ``b + d·value``,
  ``data = (b, d)`` (six numbers);
- :data:`FRAME_PLACEMENT` (index: frame): the same for a frame's placement in its joint;
- :data:`BODY_MASS` (index: joint; ``data = (frame,)``, ``-1`` for the joint's own inertia): the
  body's mass, its rotational inertia scaled with it;
- :data:`BODY_COM` (index: joint; ``data = (frame, axis)``): one entry of the body's centre of
  mass, in the body's frame;
- :data:`ARMATURE` (index: velocity coordinate; ``data = (armature,)``): the armature
  ``armature · value²`` (a gear ratio reflects the rotor's inertia by its square);
- :data:`BODY_STRETCH` (index: joint; ``data = (frame, axis (3), length)``): the body stretched
  along the unit axis by ``value / length``: each mass point ``r`` goes to ``S r`` with
  ``S = 1 + (s − 1) a aᵀ``, so the centre of mass goes to ``S c`` and the second moment about it,
  ``Σ = ½ tr(I) 1 − I``, to ``S Σ S`` (a rod's inertia across it grows with its length squared).

Changes to one body apply in the order stretch, mass, centre of mass.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = [
    "ARMATURE",
    "BODY_COM",
    "BODY_MASS",
    "BODY_STRETCH",
    "FRAME_PLACEMENT",
    "JOINT_PLACEMENT",
    "Slot",
    "Slots",
    "apply",
    "slots_key",
]

JOINT_PLACEMENT, FRAME_PLACEMENT, BODY_MASS, BODY_COM, ARMATURE, BODY_STRETCH = range(6)


@dataclass(frozen=True)
class Slot:
    """One model field set by one scalar: its ``kind``, ``index`` and ``data`` (see above)."""

    kind: int
    index: int
    data: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", int(self.kind))
        object.__setattr__(self, "index", int(self.index))
        object.__setattr__(self, "data", tuple(float(x) for x in self.data))


Slots = Sequence[Slot]


def slots_key(slots: Slots) -> str:
    """A content hash of ``slots`` (part of a parametric model's cache key)."""
    text = repr([(s.kind, s.index, [float(x).hex() for x in s.data]) for s in slots])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _changed(nominal: pin.Inertia, stretch, mass, com) -> pin.Inertia:
    """The body's inertia after a stretch ``(axis, factor)``, a new mass and new CoM entries."""
    m, c, inertia = nominal.mass, np.array(nominal.lever), np.array(nominal.inertia)
    if stretch is not None:
        a, s = stretch
        S = np.eye(3) + (s - 1.0) * np.outer(a, a)
        sigma = S @ (0.5 * np.trace(inertia) * np.eye(3) - inertia) @ S
        c, inertia = S @ c, np.trace(sigma) * np.eye(3) - sigma
    if mass is not None:
        inertia, m = inertia * (mass / nominal.mass), mass
    for axis, value in com.items():
        c[axis] = value
    return pin.Inertia(m, c, inertia)


def apply(model: pin.Model, slots: Slots, values: Sequence[float]) -> pin.Model:
    """A copy of ``model`` with each slot's field set from its value (numeric pinocchio)."""
    out = pin.Model(model)
    bodies: dict[tuple[int, int], dict] = {}
    for slot, value in zip(slots, np.asarray(values, dtype=float), strict=True):
        kind, index, data = slot.kind, slot.index, slot.data
        if kind in (JOINT_PLACEMENT, FRAME_PLACEMENT):
            b, d = np.array(data[:3]), np.array(data[3:6])
            if kind == JOINT_PLACEMENT:
                placement = out.jointPlacements[index]
                placement.translation = b + d * value
                out.jointPlacements[index] = placement
            else:
                frame = out.frames[index]
                frame.placement.translation = b + d * value
                out.frames[index] = frame
        elif kind == ARMATURE:
            armature = np.array(out.armature)
            armature[index] = data[0] * value**2
            out.armature = armature
        else:
            change = bodies.setdefault((index, int(data[0])), {"com": {}})
            if kind == BODY_MASS:
                change["mass"] = value
            elif kind == BODY_COM:
                change["com"][int(data[1])] = value
            else:
                axis = np.array(data[1:4]) / np.linalg.norm(data[1:4])
                change["stretch"] = (axis, value / data[4])
    for (joint, frame), change in sorted(bodies.items()):
        args = (change.get("stretch"), change.get("mass"), change["com"])
        if frame < 0:
            out.inertias[joint] = _changed(model.inertias[joint], *args)
            continue
        body = model.frames[frame]
        before = body.placement.act(body.inertia).toDynamicParameters()
        after = body.placement.act(_changed(body.inertia, *args)).toDynamicParameters()
        params = out.inertias[joint].toDynamicParameters()
        out.inertias[joint] = pin.Inertia.FromDynamicParameters(params - before + after)
    return out
