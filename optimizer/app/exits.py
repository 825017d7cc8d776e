"""The ``dynmanip`` command's exit codes, in one place (the CLI and its commands share them)."""

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_NO_SOLUTION", "EXIT_USAGE"]

#: A library error (bad input: the message says what to fix).
EXIT_ERROR = 1
#: A usage error (argparse's own).
EXIT_USAGE = 2
#: An optimisation that found no feasible optimum (the JSON still says why).
EXIT_NO_SOLUTION = 3
#: An internal error (a bug).
EXIT_INTERNAL = 4
