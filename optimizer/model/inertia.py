"""The physical checks of a model's inertias (eq 1's M must be positive definite)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import ModelError

__all__ = ["check_inertias"]


def check_inertias(model: pin.Model) -> None:
    """Every body's inertia is physical and the joint-space inertia matrix is positive definite.

    Every body has a finite, non-negative mass and a positive semi-definite rotational inertia, and
    the joint-space inertia matrix is positive definite at the neutral configuration (a massless
    link at a chain's end leaves it singular).
    """
    for jid, inertia in enumerate(model.inertias):
        if jid == 0:
            continue
        I3 = np.asarray(inertia.inertia)
        name = model.names[jid]
        if not (np.isfinite(inertia.mass) and np.all(np.isfinite(I3))) or inertia.mass < 0:
            raise ModelError(f"the body on joint {name!r} has mass {inertia.mass}: give m ≥ 0")
        if np.linalg.eigvalsh(0.5 * (I3 + I3.T)).min() < -1e-9 * max(1.0, np.abs(I3).max()):
            raise ModelError(
                f"the body on joint {name!r} has a rotational inertia that is not positive "
                "semi-definite"
            )
    if model.nv == 0:
        raise ModelError("the model has no joints")
    M = pin.crba(model, model.createData(), pin.neutral(model))
    M = 0.5 * (M + M.T)
    if not np.all(np.isfinite(M)):
        raise ModelError(
            "the joint-space inertia matrix M overflows: masses or lengths out of scale"
        )
    eig, vectors = np.linalg.eigh(M)
    if not eig[0] > 1e-12 * max(eig[-1], 1e-300):
        index = int(np.argmax(np.abs(vectors[:, 0])))
        joint = next(j for j in model.joints[1:] if j.idx_v <= index < j.idx_v + j.nv)
        raise ModelError(_singular(model, joint.id, eig[-1] / max(eig[0], 1e-300)))


def _singular(model: pin.Model, joint: int, condition: float) -> str:
    """Why M is singular at ``joint``: it moves no mass, or the masses are out of scale."""
    name = model.names[joint]
    data = model.createData()
    pin.computeSubtreeMasses(model, data)
    heaviest = max(range(1, model.njoints), key=lambda j: model.inertias[j].mass)
    if data.mass[joint] > 0:
        return (
            f"the joint-space inertia matrix M is ill-conditioned (condition number "
            f"{condition:.1e}): joint {name!r} moves a mass of {data.mass[joint]:g} kg, but the "
            f"body on joint {model.names[heaviest]!r} has {model.inertias[heaviest].mass:g} kg: "
            "give masses and inertias of a physical scale"
        )
    return (
        f"the joint-space inertia matrix M is singular: joint {name!r} moves "
        "no mass or inertia (a massless link at a chain's end?): give its links a mass, or "
        "lock the joint at its neutral position (lock = [...] in a robot document)"
    )
