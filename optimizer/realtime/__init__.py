"""Real-time redundancy resolution.

The resolver, one compiled QP per control tick, with the joint, velocity and trust-region limits
held at every tick.
"""

from .resolver import Resolver, Tick

__all__ = ["Resolver", "Tick"]
