"""Robots from a document's ``robot`` entry.

A ready robot's name (from a registry the application hands in), an example-robot-data name, or
inline URDF or MJCF text (:class:`~optimizer.io.schema.RobotDoc`). The application binds its
registry and hands the loader to :meth:`optimizer.Problem.from_dict`; it reads no file a user names
(example-robot-data's own files only) and ignores meshes.
"""

from __future__ import annotations

import fnmatch
import functools
from collections.abc import Callable, Mapping, Sequence

import pinocchio as pin

from ..exceptions import InputError, ModelError
from ..io.schema import ContactDoc, RobotDoc
from .mjcf import model_from_mjcf
from .points import Contact
from .robot import Robot
from .urdf import model_from_urdf

#: A registry of ready robots: names to factories.
Registry = Mapping[str, Callable[[], Robot]]


def _example_model(name: str, floating: bool = False) -> pin.Model:
    """example-robot-data's model of ``name``, loaded once per process.

    ``floating``: on a free-flyer root joint (a model that has one already is returned as it is).
    """
    return _loaded(name, bool(floating))


@functools.cache
def _loaded(name: str, floating: bool) -> pin.Model:
    import example_robot_data
    from example_robot_data.robots_loader import ROBOTS, RobotLoader

    loader = ROBOTS[name]
    if getattr(loader, "sdf_filename", "") and not hasattr(pin, "buildModelFromSdf"):
        # example-robot-data then says "require pinocchio >= 3.0.0", whatever the version
        raise ModelError(
            f"name: {name!r} is an SDF model, and this pinocchio {pin.__version__} was built "
            "without SDF support; give the robot as URDF text (--urdf) instead"
        )
    if loader.__init__ is RobotLoader.__init__ and loader.urdf_filename:
        return _model_only(loader, floating or loader.free_flyer)
    if floating and not loader.free_flyer:
        return type(loader.__name__, (loader,), {"free_flyer": True})().robot.model
    return example_robot_data.load(name).model


def _model_only(loader, free_flyer: bool) -> pin.Model:
    """What example-robot-data's own loader builds of the model, without reading its meshes.

    The URDF on an optional free-flyer root (its position limits ±1, as the loader sets them),
    then the SRDF's parameters (rotor inertias and gear ratios where the loader reads them).
    Loading the meshes took most of the 56 s of ``dynmanip robots --all``.
    """
    from os.path import join

    from example_robot_data.robots_loader import getModelPath, readParamsFromSrdf

    relative = join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    folder = loader.model_path or getModelPath(relative)
    path = join(folder, relative)
    if free_flyer:
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromUrdf(path)
    if loader.srdf_filename:
        srdf = join(folder, loader.path, loader.srdf_subpath, loader.srdf_filename)
        readParamsFromSrdf(model, srdf, False, loader.has_rotor_parameters, loader.ref_posture)
    if free_flyer:
        lower, upper = model.lowerPositionLimit, model.upperPositionLimit
        lower[:7], upper[:7] = -1.0, 1.0
        model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    return model


def example_robot_names() -> list[str]:
    """The robots example-robot-data ships (loaded offline)."""
    import example_robot_data

    return sorted(example_robot_data.ROBOTS)


def contacts_from(documents: Sequence[ContactDoc], field: str = "contacts") -> list[Contact]:
    """The contacts of a document's ``contacts`` entries; an error names ``contacts[i].<key>``."""
    contacts = []
    for i, c in enumerate(documents):
        try:
            friction = {"mu": c.mu, "normal": c.normal, "fmin": c.fmin, "sole": c.sole}
            contacts.append(Contact(c.frame, c.axes, **friction, edges=c.edges))
        except InputError as error:
            raise type(error)(f"{field}[{i}].{error}") from None
    return contacts


def load_robot(entry: str | RobotDoc, ready: Registry | None = None) -> Robot:
    """The robot an entry names or describes (see the module docstring).

    ``ready`` is the application's registry of ready robots (names to factories).
    """
    registry = {} if ready is None else ready
    if isinstance(entry, str):
        entry = RobotDoc(name=entry)
    torque_limits = entry.torque_limits
    contacts = contacts_from(entry.contacts)
    overrides = entry.torque_limits is not None or bool(contacts or entry.lock) or entry.floating
    ready_robot = None
    if entry.urdf is not None:
        model = model_from_urdf(entry.urdf, entry.floating)  # checked before urdfdom
        name = model.name or "urdf"
    elif entry.mjcf is not None:
        model = model_from_mjcf(entry.mjcf, entry.floating)
        name = model.name or "mjcf"
    elif entry.name in registry and not overrides:
        return registry[entry.name]()
    elif entry.name in registry:
        ready_robot = registry[entry.name]()
        model, name = ready_robot.model, entry.name
        if entry.floating and not ready_robot.has_floating_base:
            model = on_free_flyer(model)
        contacts = contacts or list(ready_robot.contacts)
    elif entry.name in example_robot_names():
        try:
            model, name = _example_model(entry.name, entry.floating), entry.name
        except ImportError as error:  # e.g. an SDF model this pinocchio build cannot read
            raise ModelError(f"name: {entry.name!r} cannot be loaded here: {error}") from None
    else:
        raise ModelError(
            f"name: unknown robot {entry.name!r}; give a ready robot {sorted(registry)} or one of "
            "example-robot-data's (dynmanip robots --all), or 'urdf' text"
        )
    if entry.lock:
        model = _locked(model, entry.lock)
    actuated = None
    if ready_robot is not None and torque_limits is None:  # the ready robot's own (datasheet)
        actuated, torque_limits = _kept_limits(ready_robot, model)
    return Robot(
        model, actuated=actuated, torque_limits=torque_limits, contacts=contacts, name=name
    )


def _kept_limits(ready: Robot, model: pin.Model) -> tuple[list[str], list[float]]:
    """The ready robot's actuated joints still in ``model`` (some may be locked), their limits."""
    limits, at = {}, 0
    for name in ready.actuated:
        nv = ready.model.joints[ready.model.getJointId(name)].nv
        limits[name], at = ready.torque_limits[at : at + nv].tolist(), at + nv
    kept = [n for n in ready.actuated if model.existJointName(n)]
    return kept, [t for n in kept for t in limits[n]]


def on_free_flyer(model: pin.Model) -> pin.Model:
    """``model`` on a free-flyer root joint (Pinocchio's ``appendModel``: its base body moves)."""
    base = pin.Model()
    joint = base.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    base.addJointFrame(joint, -1)
    base.addBodyFrame("floating_base", joint, pin.SE3.Identity(), -1)
    return pin.appendModel(base, model, base.getFrameId("floating_base"), pin.SE3.Identity())


def _locked(model: pin.Model, patterns: list[str]) -> pin.Model:
    """``model`` with the joints ``patterns`` match locked at their neutral value."""
    names = list(model.names)[1:]
    ids = set()
    for i, pattern in enumerate(patterns):
        found = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not found:
            raise ModelError(
                f"lock[{i}]: no joint matches {pattern!r}; the joints are {names[:40]}"
                + (" …" if len(names) > 40 else "")
            )
        ids.update(model.getJointId(n) for n in found)
    return pin.buildReducedModel(model, sorted(ids), pin.neutral(model))


def visual_model_of(robot: Robot) -> pin.GeometryModel | None:
    """The meshes of an example-robot-data robot, matched to ``robot``'s joints.

    A ready robot may lock some joints (the Panda's fingers). ``None`` when ``robot`` is not that
    model (another robot, or a URDF that only shares a name: the view draws its skeleton). Only
    example-robot-data's own mesh files are read.
    """
    if robot.name not in example_robot_names():
        return None
    import example_robot_data

    try:
        wrapper = example_robot_data.load(robot.name)
    except (ImportError, ValueError, RuntimeError):
        return None
    model, visual = wrapper.model, wrapper.visual_model
    names = set(robot.model.names)
    locked = [model.getJointId(n) for n in model.names[1:] if n not in names]
    if locked:
        model, visual = pin.buildReducedModel(model, visual, locked, pin.neutral(model))
    return visual if model == robot.model else None  # the same kinematics and inertias
