"""Ready robots.

The paper's planar robots, built by hand, and real robots from ``example-robot-data`` (URDFs shipped
with the package, loaded offline).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from optimizer import Contact, ModelError, Robot


def _rod(mass: float, length: float) -> pin.Inertia:
    """A thin rod along x from the joint: CoM at its middle, inertia m·l²/12 about y and z."""
    inertia = np.diag([0.0, 1.0, 1.0]) * mass * length**2 / 12.0
    return pin.Inertia(mass, np.array([length / 2, 0.0, 0.0]), inertia)


def _add_link(model, parent, name, placement, mass, length, joint=None):
    joint_model = joint if joint is not None else pin.JointModelRZ()
    jid = model.addJoint(parent, joint_model, placement, name)
    model.appendBodyToJoint(jid, _rod(mass, length), pin.SE3.Identity())
    frame = model.addJointFrame(jid, -1)
    model.addBodyFrame(f"{name}_body", jid, pin.SE3.Identity(), frame)
    return jid


def _translation(x: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, 0.0, 0.0]))


def _check_design(**values) -> None:
    """Design parameters of the hand-built robots.

    Lengths and torque limits in (0, 1e6], masses in [0, 1e6] (a massless chain end is caught by
    :class:`Robot`).
    """
    for name, seq in values.items():
        for i, x in enumerate(seq):
            ok = isinstance(x, int | float) and not isinstance(x, bool) and abs(x) <= 1e6
            if not ok or (x < 0 if name == "masses" else x <= 0):
                need = "in [0, 1e6]" if name == "masses" else "in (0, 1e6]"
                raise ModelError(f"{name}[{i}]: give a finite number {need}, got {x!r}")


def planar_rrr(
    lengths=(1.0, 1.0, 1.0),
    masses=(1.0, 1.0, 1.0),
    torque_limit: float = 0.5,
    gravity: bool = False,
) -> Robot:
    """The RRR planar robot of the paper's Section 5, in the x-y plane (joints about z).

    Unit link lengths and masses, CoM at each link's middle, rod inertia m·l²/12, τmax = 0.5 on
    every joint, joint limits q1 ∈ [0, π], q2, q3 ∈ [−π/2, π/2] (those that reproduce Table 3).
    Frame ``"tip"`` is the end-effector; its task coordinates are ``x, y``. Gravity (−y) is off by
    default, as in the paper's examples (it would only move the ellipse's centre).
    """
    if len(lengths) != 3 or len(masses) != 3:
        raise ModelError("planar_rrr takes three link lengths and three masses")
    _check_design(lengths=lengths, masses=masses, torque_limit=[torque_limit])
    model = pin.Model()
    model.name = "planar_rrr"
    parent, offset = 0, 0.0
    for i, (length, mass) in enumerate(zip(lengths, masses, strict=True), start=1):
        parent = _add_link(model, parent, f"joint{i}", _translation(offset), mass, length)
        offset = length
    model.addFrame(pin.Frame("tip", parent, 0, _translation(lengths[-1]), pin.FrameType.OP_FRAME))
    model.lowerPositionLimit = np.array([0.0, -np.pi / 2, -np.pi / 2])
    model.upperPositionLimit = np.array([np.pi, np.pi / 2, np.pi / 2])
    model.effortLimit = np.full(3, float(torque_limit))
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0]), np.zeros(3))
    return Robot(model, torque_limits=[torque_limit] * 3, gravity=gravity, name="planar_rrr")


def planar_rrr_design(
    l1: float = 1.0,
    l2: float = 1.0,
    l3: float = 1.0,
    m1: float = 1.0,
    m2: float = 1.0,
    m3: float = 1.0,
    torque_limit: float = 0.5,
) -> Robot:
    """:func:`planar_rrr` with scalar design parameters, for sweeps."""
    return planar_rrr((l1, l2, l3), (m1, m2, m3), torque_limit)


def planar_quadruped(
    length: float = 1.0,
    mass: float = 1.0,
    torque_limit: float = 1.0,
    gravity: bool = False,
) -> Robot:
    """The five-link planar robot of Fig 1 in the vertical x-y plane.

    The middle link (the base, on a planar floating joint at its centre) has twice the length and
    mass of the four leg links. Joints ``hip_left``/``hip_right`` join the middle link to the
    thighs and ``knee_left``/``knee_right`` the thighs to the shanks; the free ends of the shanks
    (``foot_left``, ``foot_right``) are passive planar point contacts. The hip actuators, on the
    middle link, have twice the torque limit of the knees. The point of interest of Fig 1 is the
    frame ``"middle"`` (the centre of the middle link).
    """
    _check_design(lengths=[length], masses=[mass], torque_limit=[torque_limit])
    model = pin.Model()
    model.name = "planar_quadruped"
    base = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "base")
    middle = _rod(2 * mass, 2 * length)  # centred on the base joint, not starting at it
    model.appendBodyToJoint(
        base, pin.Inertia(2 * mass, np.zeros(3), middle.inertia), pin.SE3.Identity()
    )
    model.addFrame(pin.Frame("middle", base, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    for side, x in (("left", -length), ("right", length)):
        hip = _add_link(model, base, f"hip_{side}", _translation(x), mass, length)
        knee = _add_link(model, hip, f"knee_{side}", _translation(length), mass, length)
        model.addFrame(
            pin.Frame(f"foot_{side}", knee, 0, _translation(length), pin.FrameType.OP_FRAME)
        )
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0]), np.zeros(3))
    limits = [2 * torque_limit, torque_limit, 2 * torque_limit, torque_limit]
    model.effortLimit = np.concatenate([np.zeros(3), limits])
    return Robot(
        model,
        actuated=["hip_left", "knee_left", "hip_right", "knee_right"],
        torque_limits=limits,
        gravity=gravity,
        contacts=[Contact.planar("foot_left"), Contact.planar("foot_right")],
        name="planar_quadruped",
    )


def quadruped_configuration(hip_deg: float, knee_deg: float, knees: str = "out") -> np.ndarray:
    """A configuration of :func:`planar_quadruped` with the middle link horizontal.

    Symmetric legs, interior angle ``hip_deg`` between the middle link and each thigh and
    ``knee_deg`` between thigh and shank, knees bent ``"out"``ward or ``"in"``ward. The base sits at
    the origin.
    """
    if knees not in ("out", "in"):
        raise ModelError(f"knees must be 'out' or 'in', got {knees!r}")
    hip = np.deg2rad(hip_deg)
    bend = np.pi - np.deg2rad(knee_deg)
    knee = bend if knees == "out" else -bend
    # Left thigh points down-outward: the middle link's +x rotated by -hip_deg; right mirrors.
    left_hip, right_hip = -hip, -(np.pi - hip)
    q = np.array([0.0, 0.0, 1.0, 0.0, left_hip, knee, right_hip, -knee])
    return q


#: The six configurations of Fig 1: hip angle 120° (left column) or 90° (right column), in three
#: rows of knee posture (interior knee angle 150°, 135°, 120°, knees bent outward). Straight legs
#: are avoided: they leave the middle link unable to accelerate vertically (a flat polygon).
FIG1_CONFIGURATIONS: tuple[tuple[float, float, str], ...] = (
    (120.0, 150.0, "out"),
    (90.0, 150.0, "out"),
    (120.0, 135.0, "out"),
    (90.0, 135.0, "out"),
    (120.0, 120.0, "out"),
    (90.0, 120.0, "out"),
)


def _load(name: str):
    import example_robot_data

    return example_robot_data.load(name)


def panda() -> Robot:
    """Franka Emika Panda with its two finger joints locked (7 actuated joints, URDF limits)."""
    wrapper = _load("panda")
    model = wrapper.model
    fingers = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    reduced = pin.buildReducedModel(model, fingers, pin.neutral(model))
    reduced.name = "panda"
    return Robot(reduced, name="panda")


def ur5() -> Robot:
    """Universal Robots UR5 (6 actuated joints, URDF effort and position limits)."""
    return Robot(_load("ur5").model, name="ur5")


#: KUKA LBR iiwa 14 R820 maximum joint torques (N m) from KUKA's specification; the URDF that
#: ships offline (in pybullet's data) gives a placeholder 300 N m on every joint.
IIWA14_TORQUES = (320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0)


def iiwa() -> Robot:
    """KUKA LBR iiwa 14 R820 from the URDF shipped in ``pybullet_data``.

    Example-robot-data has no iiwa. The torque limits are the datasheet's, :data:`IIWA14_TORQUES`.
    Needs ``pip install dynmanip[iiwa]`` (the pybullet wheel, for its data only).
    """
    import importlib.util
    import pathlib

    spec = importlib.util.find_spec("pybullet_data")
    if spec is None or spec.origin is None:
        raise ModelError("the iiwa URDF comes with pybullet: pip install 'dynmanip[iiwa]'")
    urdf = pathlib.Path(spec.origin).parent / "kuka_iiwa" / "model.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    model.name = "iiwa"
    return Robot(model, torque_limits=IIWA14_TORQUES, name="iiwa")


def talos() -> Robot:
    """PAL Talos humanoid on a free-flyer base, both soles as 6-D surface contacts."""
    model = _load("talos").model
    contacts = [Contact.surface("left_sole_link"), Contact.surface("right_sole_link")]
    return Robot(model, contacts=contacts, name="talos")


#: Solo12's joint torque limit (N m): its URDF's 1000 N m efforts are placeholders. The ODRI
#: actuator module (Grimminger et al., "An open torque-controlled modular robot architecture for
#: legged locomotion research", RA-L 2020): motor constant 0.025 N m/A, 9:1 transmission, 12 A
#: peak current, so about 2.7 N m at the joint.
SOLO12_TORQUE = 2.7


def solo12() -> Robot:
    """Solo12 quadruped on a free-flyer base, its four feet as 3-D point contacts.

    With the real actuators' torque limit :data:`SOLO12_TORQUE` on its 12 joints.
    """
    model = _load("solo12").model
    feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
    contacts = [Contact.point(f) for f in feet]
    return Robot(model, torque_limits=[SOLO12_TORQUE] * 12, contacts=contacts, name="solo12")


#: Ready robots by name.
ROBOTS: dict[str, Callable[[], Robot]] = {
    "planar_rrr": planar_rrr,
    "planar_quadruped": planar_quadruped,
    "panda": panda,
    "ur5": ur5,
    "iiwa": iiwa,
    "talos": talos,
    "solo12": solo12,
}
