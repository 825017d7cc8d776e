"""MuJoCo MJCF text from a user, checked and then built by Pinocchio's MJCF parser.

Pinocchio reads MJCF only from a file, and an MJCF file may pull in others (``<include>``,
meshes, textures, height fields). The text is therefore checked here first, with Python's expat
(no DTD, no entities), and refused with a :class:`ModelError` naming the limit or the element when:
- it is not a ``<mujoco>`` document, or it has an ``<include>`` or any ``file`` attribute (no file
  is read beyond the document: give primitive geoms or ``<inertial>`` elements instead of meshes);
- it has more than :data:`~optimizer.model.urdf.MAX_LINKS` bodies,
  :data:`~optimizer.model.urdf.MAX_JOINTS` joints (of which at most
  :data:`~optimizer.model.urdf.MAX_DOFS` move), or a body tree deeper than
  :data:`~optimizer.model.urdf.MAX_DEPTH` (the limits of URDF text). The built model then passes
  the one gate of every source (:mod:`optimizer.model.gate`: its build memory).

The checked text is then written to a private temporary file, parsed by
``pinocchio.buildModelFromMJCF`` and deleted. MuJoCo's own conventions hold: angles in degrees
unless ``<compiler angle="radian">``, inertias from geoms where a body has no ``<inertial>``.
MJCF actuators are not read: give torque limits.
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET

import pinocchio as pin

from ..exceptions import ModelError
from .urdf import MAX_DEPTH, MAX_DOFS, MAX_JOINTS, MAX_LINKS, parse_xml

__all__ = ["check_mjcf", "model_from_mjcf"]

_JOINTS = ("joint", "freejoint")
#: Attributes that hold numbers (each token must be a finite number).
_NUMERIC = frozenset(
    "mass diaginertia fullinertia pos quat euler axisangle xyaxes zaxis axis range size fromto "
    "density armature damping stiffness frictionloss ref springref gear ctrlrange forcerange "
    "margin".split()
)


def _check_numbers(root: ET.Element) -> None:
    """Every numeric attribute holds finite numbers (Pinocchio says only "conversion failed")."""
    parents = {child: parent for parent in root.iter() for child in parent}
    for element in root.iter():
        for attribute in _NUMERIC.intersection(element.attrib):
            text = element.get(attribute, "")
            try:
                finite = all(math.isfinite(float(token)) for token in text.split())
            except ValueError:
                finite = False
            if not finite:
                name, parent = element.get("name"), parents.get(element)
                where = f"<{element.tag}>" + (f" {name!r}" if name else "")
                if not name and parent is not None and parent.get("name"):
                    where += f" of <{parent.tag}> {parent.get('name')!r}"
                raise ModelError(
                    f"mjcf: {where}: {attribute}={text!r} is not a list of finite numbers: give "
                    "numbers"
                )


def _depth(body: ET.Element) -> int:
    """The depth of the body tree under ``body`` (iterative: no recursion on user input)."""
    deepest, stack = 0, [(body, 0)]
    while stack:
        element, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in element.findall("body"))
    return deepest


def check_mjcf(text: str) -> None:
    """Refuse MJCF ``text`` beyond the rules of the module docstring, naming what to change."""
    root = parse_xml(text, "mjcf", "MJCF")
    if root.tag != "mujoco":
        raise ModelError(f"mjcf: the root element is <{root.tag}>; an MJCF model is <mujoco>")
    for element in root.iter():
        if element.tag == "include" or "file" in element.attrib:
            name = element.get("name") or element.get("file")
            raise ModelError(
                f"mjcf: <{element.tag}> {name!r} refers to a file; no file is read beyond the "
                "document: give primitive geoms or <inertial> elements instead"
            )
    _check_numbers(root)
    bodies = sum(1 for _ in root.iter("body"))
    joints = sum(1 for e in root.iter() if e.tag in _JOINTS)
    if bodies > MAX_LINKS or joints > MAX_JOINTS:
        raise ModelError(
            f"mjcf: {bodies} bodies and {joints} joints; at most {MAX_LINKS} bodies and "
            f"{MAX_JOINTS} joints are accepted"
        )
    if joints > MAX_DOFS:
        raise ModelError(f"mjcf: {joints} joints; at most {MAX_DOFS} moving joints are accepted")
    world = root.find("worldbody")
    if world is None or world.find("body") is None:
        raise ModelError("mjcf: no <worldbody> with a <body>: there is no robot in the document")
    depth = _depth(world)
    if depth > MAX_DEPTH:
        raise ModelError(f"mjcf: a body tree {depth} deep; at most {MAX_DEPTH} is accepted")


def model_from_mjcf(text: str, floating: bool = False) -> pin.Model:
    """The Pinocchio model of checked MJCF ``text`` (``floating``: on a free-flyer root)."""
    check_mjcf(text)
    with tempfile.TemporaryDirectory(prefix="dynmanip-mjcf-") as folder:
        path = os.path.join(folder, "model.xml")
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(text)
        try:
            if floating:
                return pin.buildModelFromMJCF(path, pin.JointModelFreeFlyer())
            return pin.buildModelFromMJCF(path)
        except (RuntimeError, ValueError) as error:
            raise ModelError(f"mjcf: cannot build a model from the MJCF text: {error}") from None
