"""The solvers: from a problem's structure to local optima.

The symbolic NLPs (:mod:`.nlp` for the ellipsoid's objectives, :mod:`.capability` for the
friction capability), the step's QPs (:mod:`.qps`) and the compiled SQP (:mod:`.sqp`,
:mod:`.engine`), IPOPT's solvers (:mod:`.ipopt`), the screening of samples (:mod:`.screening`)
and the draws of starts (:mod:`.sampling`), the compiled-problem cache that builds each once per
structure (:mod:`.cache`), and the one registry of local solvers (:mod:`.local`).
"""

from .cache import CompiledProblem, compiled_problem, problem_cache
from .local import LOCAL_SOLVERS, local_solver

__all__ = ["LOCAL_SOLVERS", "CompiledProblem", "compiled_problem", "local_solver", "problem_cache"]
