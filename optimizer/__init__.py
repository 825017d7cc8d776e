"""dynmanip: dynamic manipulability of robots (Azad, Babič, Mistry, Autonomous Robots 2019).

The package is laid out by role, each layer importing only those below it (``lint-imports``
checks this): :mod:`~optimizer.app` (CLI, view, service) above :mod:`~optimizer.sweep`,
:mod:`~optimizer.viz` and :mod:`~optimizer.realtime`, above :mod:`~optimizer.optimize`, above
:mod:`~optimizer.dynamics`, above :mod:`~optimizer.model`, above :mod:`~optimizer.io`. The names
below are the public API.

The names are loaded on first use (PEP 562): ``import optimizer`` and ``dynmanip --help`` do
not pay for CasADi, Pinocchio, SciPy or pydantic until a name needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .design import (
        Budget,
        Design,
        DesignResult,
        optimize_design,
    )
    from .dynamics import (
        AccelerationBounds,
        Capability,
        Ellipsoid,
        FeasibleAccelerations,
        MinimumTorques,
        Polytope,
        State,
        TorqueBounds,
        TorqueWeighting,
        Weighting,
        acceleration_polytope,
        capability,
        dynamic_manipulability,
        ellipsoid,
        feasible_accelerations,
        force_ellipsoid,
        force_polytope,
        force_polytope_intersection,
        force_polytope_sum,
        identity_weighting,
        manipulability_function,
        minimum_torques,
        state,
        torque_and_acceleration_region,
        velocity_ellipsoid,
        velocity_polytope,
    )
    from .exceptions import (
        BridgeError,
        CancelledError,
        DesignError,
        DimensionError,
        DynmanipError,
        FrameError,
        InputError,
        LimitError,
        ModelError,
        NumericalError,
        ProblemError,
        SchemaError,
        SingularError,
        SweepError,
        WeightingError,
    )
    from .io import (
        ProblemDoc,
        SweepDoc,
        json_schema,
    )
    from .model import (
        COM,
        Contact,
        PointOfInterest,
        Robot,
        SymbolicModel,
        build_count,
        symbolic_model,
    )
    from .optimize import (
        VERIFY_TOLERANCE,
        LocalOptimum,
        Objective,
        Problem,
        Result,
        Verification,
        optimize_configuration,
        track,
        verify,
    )
    from .realtime import (
        Resolver,
        Tick,
    )
    from .viz import (
        Scene,
        build_scene,
    )

#: The subpackages and modules, reachable as attributes (``optimizer.dynamics``) once imported.
_SUBPACKAGES = frozenset(
    ["app", "caching", "design", "dynamics", "exceptions", "io", "model", "optimize", "progress",
     "realtime", "sweep", "validate", "viz"]
)  # fmt: skip

#: Each public name and the subpackage that defines it.
_WHERE = {
    "Budget": "design",
    "Design": "design",
    "DesignResult": "design",
    "optimize_design": "design",
    "AccelerationBounds": "dynamics",
    "Capability": "dynamics",
    "Ellipsoid": "dynamics",
    "FeasibleAccelerations": "dynamics",
    "MinimumTorques": "dynamics",
    "Polytope": "dynamics",
    "State": "dynamics",
    "TorqueBounds": "dynamics",
    "TorqueWeighting": "dynamics",
    "Weighting": "dynamics",
    "acceleration_polytope": "dynamics",
    "capability": "dynamics",
    "dynamic_manipulability": "dynamics",
    "ellipsoid": "dynamics",
    "feasible_accelerations": "dynamics",
    "identity_weighting": "dynamics",
    "manipulability_function": "dynamics",
    "minimum_torques": "dynamics",
    "state": "dynamics",
    "torque_and_acceleration_region": "dynamics",
    "force_ellipsoid": "dynamics",
    "force_polytope": "dynamics",
    "force_polytope_intersection": "dynamics",
    "force_polytope_sum": "dynamics",
    "velocity_ellipsoid": "dynamics",
    "velocity_polytope": "dynamics",
    "BridgeError": "exceptions",
    "CancelledError": "exceptions",
    "DesignError": "exceptions",
    "DimensionError": "exceptions",
    "DynmanipError": "exceptions",
    "FrameError": "exceptions",
    "InputError": "exceptions",
    "LimitError": "exceptions",
    "ModelError": "exceptions",
    "NumericalError": "exceptions",
    "ProblemError": "exceptions",
    "SchemaError": "exceptions",
    "SingularError": "exceptions",
    "SweepError": "exceptions",
    "WeightingError": "exceptions",
    "ProblemDoc": "io",
    "SweepDoc": "io",
    "json_schema": "io",
    "COM": "model",
    "Contact": "model",
    "PointOfInterest": "model",
    "Robot": "model",
    "SymbolicModel": "model",
    "build_count": "model",
    "symbolic_model": "model",
    "LocalOptimum": "optimize",
    "Objective": "optimize",
    "Problem": "optimize",
    "Result": "optimize",
    "VERIFY_TOLERANCE": "optimize",
    "Verification": "optimize",
    "optimize_configuration": "optimize",
    "track": "optimize",
    "verify": "optimize",
    "Resolver": "realtime",
    "Tick": "realtime",
    "Scene": "viz",
    "build_scene": "viz",
}

__all__ = [
    "COM",
    "VERIFY_TOLERANCE",
    "AccelerationBounds",
    "BridgeError",
    "Budget",
    "CancelledError",
    "Capability",
    "Contact",
    "Design",
    "DesignError",
    "DesignResult",
    "DimensionError",
    "DynmanipError",
    "Ellipsoid",
    "FeasibleAccelerations",
    "FrameError",
    "InputError",
    "LimitError",
    "LocalOptimum",
    "MinimumTorques",
    "ModelError",
    "NumericalError",
    "Objective",
    "PointOfInterest",
    "Polytope",
    "Problem",
    "ProblemDoc",
    "ProblemError",
    "Resolver",
    "Result",
    "Robot",
    "Scene",
    "SchemaError",
    "SingularError",
    "State",
    "SweepDoc",
    "SweepError",
    "SymbolicModel",
    "Tick",
    "TorqueBounds",
    "TorqueWeighting",
    "Verification",
    "Weighting",
    "WeightingError",
    "acceleration_polytope",
    "build_count",
    "build_scene",
    "capability",
    "dynamic_manipulability",
    "ellipsoid",
    "feasible_accelerations",
    "force_ellipsoid",
    "force_polytope",
    "force_polytope_intersection",
    "force_polytope_sum",
    "identity_weighting",
    "json_schema",
    "manipulability_function",
    "minimum_torques",
    "optimize_configuration",
    "optimize_design",
    "state",
    "symbolic_model",
    "torque_and_acceleration_region",
    "track",
    "velocity_ellipsoid",
    "velocity_polytope",
    "verify",
]


def __getattr__(name: str):
    """A public name, imported from its subpackage on first use.

    Args:
        name: the attribute asked for.

    Returns:
        The public object.

    Raises:
        AttributeError: ``name`` is not a public name of the package.
    """
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module 'optimizer' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{where}", __name__), name)
    globals()[name] = value  # the next lookup is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
