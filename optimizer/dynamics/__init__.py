"""The dynamics of the paper, each equation written once on CasADi types.

The rigid-body quantities (eq 1–2), the torque-to-acceleration mapping (eqs 3–13), the weightings
and metrics (eqs 14–35), the ellipsoid and the minimum torques in numbers, the exact polytope, the
feasible accelerations and capability under friction cones, the report in one call, and the
compiled batch metric.
"""

from .capability import Capability, FeasibleAccelerations, capability, feasible_accelerations
from .ellipsoid import (
    Ellipsoid,
    MinimumTorques,
    State,
    dynamic_manipulability,
    ellipsoid,
    manipulability_function,
    minimum_torques,
    state,
)
from .force_polytope import force_polytope, force_polytope_intersection, force_polytope_sum
from .kinematic import force_ellipsoid, velocity_ellipsoid
from .polytope import (
    Polytope,
    acceleration_polytope,
    torque_and_acceleration_region,
    velocity_polytope,
)
from .weighting import (
    AccelerationBounds,
    TorqueBounds,
    TorqueWeighting,
    Weighting,
    identity_weighting,
)

__all__ = [
    "AccelerationBounds",
    "Capability",
    "Ellipsoid",
    "FeasibleAccelerations",
    "MinimumTorques",
    "Polytope",
    "State",
    "TorqueBounds",
    "TorqueWeighting",
    "Weighting",
    "acceleration_polytope",
    "capability",
    "dynamic_manipulability",
    "ellipsoid",
    "feasible_accelerations",
    "force_ellipsoid",
    "force_polytope",
    "force_polytope_intersection",
    "force_polytope_sum",
    "identity_weighting",
    "manipulability_function",
    "minimum_torques",
    "state",
    "torque_and_acceleration_region",
    "velocity_ellipsoid",
    "velocity_polytope",
]
