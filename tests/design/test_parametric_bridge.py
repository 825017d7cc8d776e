"""The parametric bridge against numeric pinocchio on models rebuilt from scratch.

Each oracle model is built independently of the design code: the planar RRR by its own factory
with the new lengths and masses, Panda and Solo12 from their URDFs with the XML edited (joint
origins, link masses and inertias, inertial origins). At 10 random designs and states, every
symbolic quantity must equal numeric pinocchio on the rebuilt model to 1e-12.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from optimizer import Robot
from optimizer.design import Design
from problems.robots import SOLO12_TORQUE, planar_rrr


def _urdf(name: str) -> str:
    import example_robot_data.robots_loader as loaders

    loader = {"panda": loaders.PandaLoader, "solo12": loaders.Solo12Loader}[name]()
    return loader.df_path


def _close(actual, expected, what, tolerance=1e-12):
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    if actual.size == expected.size and expected.ndim == 1:
        actual = actual.ravel()
    assert actual.shape == expected.shape, what
    scale = max(1.0, np.abs(expected).max())
    assert np.abs(actual - expected).max() <= tolerance * scale, what


def _check(design: Design, p: np.ndarray, oracle: pin.Model, frames, rng) -> None:
    """Every symbolic quantity at p against numeric pinocchio on ``oracle``."""
    s, P = design.symbolic, design.selection @ p
    data = oracle.createData()
    pin.seed(int(rng.integers(2**31)))  # pinocchio's own generator: the same draws in any order
    for _ in range(3):
        q = pin.randomConfiguration(oracle, *_box(oracle))
        v = rng.normal(size=oracle.nv)
        M = pin.crba(oracle, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        _close(s.M(q, P), M, "M")
        # Two inverses of M differ by up to ε·cond(M) of its scale (1e-8 on Solo12 at cond 1e4)
        _close(s.Minv(q, P), np.linalg.inv(M), "Minv", max(1e-12, 1e-15 * np.linalg.cond(M)))
        _close(s.h(q, v, P), pin.nonLinearEffects(oracle, data, q, v), "h")
        position, jacobian, bias = s.com(q, v, P)
        _close(position, pin.centerOfMass(oracle, data, q, v, np.zeros(oracle.nv)), "com")
        _close(bias, data.acom[0], "com bias")
        _close(jacobian, pin.jacobianCenterOfMass(oracle, data, q), "com jacobian")
        pin.forwardKinematics(oracle, data, q, v, np.zeros(oracle.nv))
        pin.updateFramePlacements(oracle, data)
        for name in frames:
            f = oracle.getFrameId(name)
            pos, R, J, b = s.frame(name)(q, v, P)
            _close(pos, data.oMf[f].translation, f"{name} position")
            _close(R, data.oMf[f].rotation, f"{name} rotation")
            Jf = pin.computeFrameJacobian(oracle, data, q, f, pin.LOCAL_WORLD_ALIGNED)
            _close(J, Jf, f"{name} jacobian")
            a = pin.getFrameClassicalAcceleration(oracle, data, f, pin.LOCAL_WORLD_ALIGNED)
            _close(b, np.concatenate([a.linear, a.angular]), f"{name} bias")
    _close(design.model_at(p).inertias[1].toDynamicParameters(),
           oracle.inertias[1].toDynamicParameters(), "model_at")  # fmt: skip


def _box(model):
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -1.0)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, 1.0)
    return np.maximum(lo, -3.0), np.minimum(hi, 3.0)


def _draw(design: Design, rng) -> np.ndarray:
    return rng.uniform(design.lower, design.upper)


def test_planar_rrr_lengths_and_masses_match_the_rebuilt_robot():
    robot = planar_rrr()
    lengths = ["length(joint2, stretch)", "length(joint3, stretch)", "length(tip, stretch)"]
    masses = ["mass(joint1)", "mass(joint2_body)", "mass(joint3)"]
    design = Design(robot, {n: (0.5, 1.5) for n in lengths + masses})
    rng = np.random.default_rng(1)
    for _ in range(10):
        p = _draw(design, rng)
        oracle = planar_rrr(tuple(p[:3]), tuple(p[3:])).model
        _check(design, p, oracle, ["tip", "joint2", "joint3_body"], rng)


def _edit_panda(xml: str, p: dict) -> pin.Model:
    root = ET.fromstring(xml)
    joints = {j.get("name"): j for j in root.iter("joint")}
    links = {link.get("name"): link for link in root.iter("link")}
    for joint, key in (("panda_joint3", "j3"), ("panda_joint5", "j5")):
        origin = joints[joint].find("origin")
        xyz = [float(x) for x in origin.get("xyz").split()]
        xyz[1] = float(np.sign(xyz[1]) * p[key])
        origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    inertial = links["panda_link3"].find("inertial")
    mass = inertial.find("mass")
    scale = p["m3"] / float(mass.get("value"))
    mass.set("value", repr(float(p["m3"])))
    tensor = inertial.find("inertia")
    for key, value in tensor.attrib.items():
        tensor.set(key, repr(float(float(value) * scale)))
    origin = links["panda_link5"].find("inertial").find("origin")
    xyz = [float(x) for x in origin.get("xyz").split()]
    xyz[0] = float(p["c5"])
    origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    fingers = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    return pin.buildReducedModel(model, fingers, pin.neutral(model))


ARMATURE = np.array([0.3, 0.3, 0.25, 0.25, 0.2, 0.1, 0.1])


def test_panda_link_lengths_mass_com_and_gears_match_the_edited_urdf():
    xml = open(_urdf("panda")).read()
    nominal = _edit_panda(xml, {"j3": 0.316, "j5": 0.384, "m3": 3.228604, "c5": -1.1953e-02})
    nominal.armature = ARMATURE
    robot = Robot(nominal, name="panda")
    design = Design(
        robot,
        {
            "length(panda_joint3, y)": (0.316 * 0.8, 0.316 * 1.2),
            "length(panda_joint5, y)": (0.384 * 0.8, 0.384 * 1.2),
            "mass(panda_link3)": (2.5, 4.0),
            "com(panda_link5, x)": (-0.05, 0.05),
            "gear(panda_joint2)": (0.8, 1.2),
            "gear(panda_joint4)": (0.8, 1.2),
        },
    )
    rng = np.random.default_rng(2)
    for _ in range(10):
        p = _draw(design, rng)
        oracle = _edit_panda(xml, {"j3": p[0], "j5": p[1], "m3": p[2], "c5": p[3]})
        armature = ARMATURE.copy()
        armature[[1, 3]] *= p[4:6] ** 2  # a gear reflects the rotor's inertia by its square
        oracle.armature = armature
        _check(design, p, oracle, ["panda_hand_tcp", "panda_link4"], rng)
        rebuilt = design.robot_at(p)
        expected = robot.torque_limits.copy()
        expected[[1, 3]] *= p[4:6]
        np.testing.assert_allclose(rebuilt.torque_limits, expected, rtol=1e-15)


def _edit_solo(xml: str, p: dict) -> pin.Model:
    root = ET.fromstring(xml)
    joint = {j.get("name"): j for j in root.iter("joint")}["FL_KFE"]
    origin = joint.find("origin")
    xyz = [float(x) for x in origin.get("xyz").split()]
    xyz[2] = -float(p["knee"])
    origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    link = {link.get("name"): link for link in root.iter("link")}["FL_UPPER_LEG"]
    inertial = link.find("inertial")
    mass = inertial.find("mass")
    scale = p["mass"] / float(mass.get("value"))
    mass.set("value", repr(float(p["mass"])))
    for key, value in inertial.find("inertia").attrib.items():
        inertial.find("inertia").set(key, repr(float(float(value) * scale)))
    io = inertial.find("origin")
    xyz = [float(x) for x in io.get("xyz").split()]
    xyz[2] = float(p["com"])
    io.set("xyz", " ".join(repr(float(x)) for x in xyz))
    return pin.buildModelFromXML(ET.tostring(root, encoding="unicode"), pin.JointModelFreeFlyer())


@pytest.mark.slow
def test_solo12_leg_length_mass_and_com_match_the_edited_urdf():
    xml = open(_urdf("solo12")).read()
    nominal = _edit_solo(xml, {"knee": 0.16, "mass": 0.14853845, "com": -0.078707})
    robot = Robot(nominal, torque_limits=[SOLO12_TORQUE] * 12, name="solo12")
    design = Design(
        robot,
        {
            "length(FL_KFE, z)": (0.12, 0.2),
            "mass(FL_UPPER_LEG)": (0.1, 0.2),
            "com(FL_UPPER_LEG, z)": (-0.1, -0.05),
        },
    )
    rng = np.random.default_rng(3)
    for _ in range(10):
        p = _draw(design, rng)
        oracle = _edit_solo(xml, {"knee": p[0], "mass": p[1], "com": p[2]})
        _check(design, p, oracle, ["FL_FOOT", "HR_FOOT"], rng)
