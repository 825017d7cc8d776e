"""Design-space sweeps.

The spec (:mod:`.spec`), per-point compute, storage of each point as it arrives, and the
executors (a process pool or Dask).
"""

from .run import SweepSpec, run_sweep

__all__ = ["SweepSpec", "run_sweep"]
