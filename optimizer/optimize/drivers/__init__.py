"""The drivers: whole jobs built on the solvers.

The screened multi-start of one problem, whatever its objective (:mod:`.multistart`), and the
tracking of a path of targets, warm-started
step to step (:mod:`.tracking`). Each checks the caller's cancel event between two pieces of work.
"""

from .multistart import optimize_configuration
from .tracking import track

__all__ = ["optimize_configuration", "track"]
