"""Design-space sweeps.

The spec (:mod:`.spec`), per-point compute, storage of each point as it arrives, and the
executors (a process pool or Dask); and the grid of a :class:`~optimizer.design.Design` with its
tasks solved at every design (:mod:`.design`, the check of design by gradient).
"""

from .design import DesignSweep, design_sweep
from .run import SweepSpec, run_sweep

__all__ = ["DesignSweep", "SweepSpec", "design_sweep", "run_sweep"]
