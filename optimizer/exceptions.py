"""Exceptions of dynmanip: every error the library raises derives from :class:`DynmanipError`.

Errors about what the caller gave (a value, a file, a document) also derive from ``ValueError``,
and their messages name the field and say what to give instead.
"""


class DynmanipError(Exception):
    """Base class of all errors raised by dynmanip."""


class InputError(DynmanipError, ValueError):
    """A value the caller gave is malformed: wrong type, size, range, or not finite."""


class BridgeError(DynmanipError):
    """The compiled Pinocchio/CasADi bridge is missing, mismatched or failed."""


class ModelError(InputError):
    """A robot model, its limits or its contacts are inconsistent."""


class FrameError(ModelError):
    """A frame name is not in the model."""


class DimensionError(InputError):
    """A vector or matrix has the wrong size or holds something other than finite numbers."""


class LimitError(ModelError):
    """Joint or torque limits that make no sense (lower above upper, non-positive torque...)."""


class WeightingError(InputError):
    """A weighting matrix is not symmetric positive definite or does not fit the robot."""


class ProblemError(InputError):
    """A problem description that cannot be built or read."""


class SchemaError(ProblemError):
    """A document (problem file, sweep spec, request) that does not match its schema.

    ``errors`` lists ``(field, message)`` pairs, the field as a dotted path.
    """

    def __init__(self, message: str, errors: list[tuple[str, str]] | None = None) -> None:
        super().__init__(message)
        self.errors = errors or []


class DesignError(ProblemError):
    """A design (its parameters, bounds, budget or tasks) that cannot be built or solved for."""


class SweepError(SchemaError):
    """A sweep spec that cannot be run, or a sweep that could not finish."""


class SingularError(DynmanipError):
    """A quantity that is not defined at this (singular or rank-deficient) state."""


class NumericalError(DynmanipError):
    """A computation gave a non-finite number (an overflow): the inputs are out of scale."""


class CancelledError(DynmanipError):
    """The caller's time is up.

    The work stopped between two of its steps (starts, path steps) when its ``cancel`` event was
    set.
    """
