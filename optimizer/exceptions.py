"""Exceptions of dynmanip: every error the library raises derives from :class:`DynmanipError`."""


class DynmanipError(Exception):
    """Base class of all errors raised by dynmanip."""


class BridgeError(DynmanipError):
    """The compiled Pinocchio/CasADi bridge is missing, mismatched or failed."""


class ModelError(DynmanipError):
    """A robot model, its limits or its contacts are inconsistent."""


class FrameError(ModelError):
    """A frame name is not in the model."""


class DimensionError(DynmanipError):
    """A vector or matrix has the wrong size."""


class LimitError(ModelError):
    """Joint or torque limits that make no sense (lower above upper, non-positive torque...)."""


class WeightingError(DynmanipError):
    """A weighting matrix is not symmetric positive definite or does not fit the robot."""


class ProblemError(DynmanipError):
    """A problem description that cannot be built or read."""
