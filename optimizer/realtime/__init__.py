"""Real-time redundancy resolution.

The resolver, one compiled QP per control tick, with the joint, velocity and trust-region limits
held at every tick; its C program (:mod:`.program`, the same from Python and from a controller),
the library it is compiled into (:mod:`.library`), and its export as a CMake project
(:mod:`.project`).
"""

from .project import export
from .resolver import Resolver, Tick

__all__ = ["Resolver", "Tick", "export"]
