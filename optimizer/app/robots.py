"""What the command line and the service share.

Finding a robot by name, describing it, and whether a host is loopback.
"""

from __future__ import annotations

import ipaddress

from problems import ROBOTS, example_robot_names, load_robot

from ..exceptions import ModelError
from ..model.robot import Robot

__all__ = ["describe", "find_robot", "is_loopback", "robot_names"]


def robot_names(every: bool = False) -> list[str]:
    """The ready robots' names, then (with ``every``) example-robot-data's other robots."""
    names = list(ROBOTS)
    if every:
        names += [n for n in example_robot_names() if n not in ROBOTS]
    return names


def find_robot(name: str, field: str = "robot") -> Robot:
    """A ready robot, or one of example-robot-data's, by name.

    :class:`ModelError` naming ``field`` otherwise.
    """
    if not isinstance(name, str) or (name not in ROBOTS and name not in example_robot_names()):
        raise ModelError(
            f"{field}: unknown robot {name!r}; give one of {', '.join(ROBOTS)} or an "
            "example-robot-data name"
        )
    return load_robot(name)


def describe(name: str, robot: Robot) -> dict:
    """A robot's description, as ``dynmanip robots`` prints and ``/v1/robots/{name}`` answers."""
    return {
        "name": name,
        "nq": robot.nq,
        "nv": robot.nv,
        "floating_base": robot.has_floating_base,
        "actuated": list(robot.actuated),
        "torque_limits": robot.torque_limits.tolist(),
        "contacts": [c.frame for c in robot.contacts],
        "frames": robot.frames,
    }


def is_loopback(host: str) -> bool:
    """Whether ``host`` is a loopback address (127.0.0.0/8, ::1) or ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
