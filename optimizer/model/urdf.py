"""URDF text from a user, checked before Pinocchio's parser sees it.

urdfdom (behind ``pinocchio.buildModelFromXML``) recurses over the kinematic tree, so a deep
enough chain crashes the process, and it silently drops an ``<inertial>`` whose numbers it cannot
parse, so a different, massless robot would be analysed. The text is therefore parsed here first,
with Python's expat (no DTD, no entities), and refused with a :class:`ModelError` naming the
limit or the link when it has more than :data:`MAX_LINKS` links or :data:`MAX_JOINTS` joints,
more than :data:`MAX_DOFS` moving joints (the symbolic build grows steeply with them: a 300-joint
chain took 2.4 GB and a minute), a chain deeper than :data:`MAX_DEPTH`, or an inertial block whose
mass or inertia is not a finite number (a negative mass too).
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import threading
import xml.etree.ElementTree as ET

import pinocchio as pin

from ..exceptions import ModelError

__all__ = [
    "MAX_DEPTH",
    "MAX_DOFS",
    "MAX_JOINTS",
    "MAX_LINKS",
    "check_urdf",
    "model_from_urdf",
    "parse_xml",
]

#: Limits of a URDF given as text (example-robot-data's own robots have at most 102 joints).
MAX_LINKS = 256
MAX_JOINTS = 256
MAX_DOFS = 128
MAX_DEPTH = 128
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _number(element: ET.Element | None, attribute: str, where: str) -> float:
    text = None if element is None else element.get(attribute)
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value):
        raise ModelError(
            f"urdf: {where}: {attribute}={text!r} is not a finite number (urdfdom would drop the "
            "inertial block and analyse a massless link): give a number"
        )
    return value


def parse_xml(text: str, field: str, kind: str) -> ET.Element:
    """The root of XML ``text`` parsed by expat, without a DTD or entities (no expansion bombs).

    :class:`ModelError` naming ``field`` otherwise; ``kind`` names the format in the message.
    """
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise ModelError(f"{field}: a document type or entity declaration is not allowed in {kind}")
    try:
        return ET.fromstring(text)
    except ET.ParseError as error:
        raise ModelError(f"{field}: cannot parse the {kind} text: {error}") from None


def check_urdf(text: str) -> None:
    """Refuse URDF ``text`` beyond the limits of the module docstring.

    Or with an unparsable inertial; the message names the limit, or the link and the attribute.
    """
    root = parse_xml(text, "urdf", "URDF")
    links, joints = root.findall("link"), root.findall("joint")
    if len(links) > MAX_LINKS or len(joints) > MAX_JOINTS:
        raise ModelError(
            f"urdf: {len(links)} links and {len(joints)} joints; at most {MAX_LINKS} links and "
            f"{MAX_JOINTS} joints are accepted"
        )
    moving = [j for j in joints if j.get("type", "fixed") != "fixed"]
    if len(moving) > MAX_DOFS:
        raise ModelError(f"urdf: {len(moving)} moving joints; at most {MAX_DOFS} are accepted")
    parent = {}
    for joint in joints:
        p, c = joint.find("parent"), joint.find("child")
        if p is not None and c is not None:
            parent[c.get("link")] = p.get("link")
    for link in parent:
        depth, node = 0, link
        while node in parent and depth <= MAX_DEPTH:
            node, depth = parent[node], depth + 1
        if depth > MAX_DEPTH:
            raise ModelError(
                f"urdf: the chain to link {link!r} is deeper than {MAX_DEPTH} joints (or has a "
                "loop); give a shallower tree"
            )
    for link in links:
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"link {link.get('name')!r}"
        mass = _number(inertial.find("mass"), "value", f"{where} mass")
        if mass < 0:
            raise ModelError(f"urdf: {where}: the mass {mass} is negative: give m ≥ 0")
        inertia = inertial.find("inertia")
        if inertia is None:
            raise ModelError(f"urdf: {where}: the inertial block has no <inertia>: give one")
        for attribute in _INERTIA:
            _number(inertia, attribute, f"{where} inertia")


_stderr = threading.Lock()


def _parser_said(text: str) -> str:
    """The parser's own reason, from what urdfdom wrote on standard error (no source lines)."""
    lines = [line.strip() for line in text.splitlines()]
    said = [re.sub(r"^Error:\s*", "", ln) for ln in lines if ln and not ln.startswith("at ")]
    return "; ".join(said)[-400:]


def model_from_urdf(text: str, floating: bool = False) -> pin.Model:
    """The Pinocchio model of checked URDF ``text`` (``floating``: on a free-flyer root).

    urdfdom prints why it refuses a document on the process's standard error and raises only "not
    a valid URDF model": that output is captured (then written on to standard error, so nothing
    is lost) and named in the error.

    Args:
        text: URDF text.
        floating: put the model on a free-flyer root joint.

    Returns:
        The model.

    Raises:
        ModelError: beyond the limits of :func:`check_urdf`, or naming urdfdom's reason.
    """
    check_urdf(text)
    failure = None
    with _stderr, tempfile.TemporaryFile() as capture:
        saved = os.dup(2)
        os.dup2(capture.fileno(), 2)
        try:
            if floating:
                model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
            else:
                model = pin.buildModelFromXML(text)
        except (RuntimeError, ValueError) as error:
            failure = error
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        capture.seek(0)
        printed = capture.read().decode("utf-8", errors="replace")
    if printed:
        os.write(2, printed.encode())
    if failure is not None:
        said = _parser_said(printed)
        reason = f" (the parser says: {said})" if said else ""
        raise ModelError(f"urdf: cannot parse the URDF text: {failure}{reason}") from None
    return model
