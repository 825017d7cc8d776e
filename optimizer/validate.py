"""The numeric input boundary of the Python API: user values in, checked float arrays out.

Every check raises a typed :class:`~optimizer.exceptions.InputError` whose message starts with the
field's name and says what to give instead. The documents (problem files, sweep specs, requests)
are checked by :mod:`optimizer.io.schema` and then pass through these same functions.
"""

from __future__ import annotations

import functools
import inspect
import numbers
from collections.abc import Sequence

import numpy as np

from .exceptions import DimensionError, InputError

#: Largest magnitude accepted for a coordinate, velocity, target or direction entry (m, rad,
#: m/s, rad/s): beyond it squares overflow and nothing physical is described.
MAX_MAGNITUDE = 1e6
#: Torque limits (N m or N) are accepted in ``[MIN_TORQUE, MAX_TORQUE]``.
MIN_TORQUE, MAX_TORQUE = 1e-9, 1e9
#: The norm ``c`` of eq 30 is accepted in ``[MIN_NORM, MAX_NORM]``.
MIN_NORM, MAX_NORM = 1e-6, 1e6
#: Upper limits on the work one call may ask for (each is checked before any work starts).
MAX_STARTS = 1000
#: Joint solves of a design optimisation, and starts of each of its re-solves.
MAX_DESIGN_STARTS = 64
#: Samples screened per start (``optimize_configuration(screen=...)``).
MAX_SCREEN = 64
MAX_TRACK_STEPS = 10_000
MAX_DIRECTIONS = 32
MAX_CONFIGURATIONS = 10_000_000
MAX_SWEEP_POINTS = 100_000
MAX_DOCUMENT_BYTES = 4 * 1024 * 1024
MAX_URDF_BYTES = 1024 * 1024
MAX_SEED = 2**32 - 1
#: A quaternion or a (cos, sin) pair must have a norm within this of 1.
UNIT_TOLERANCE = 1e-6
#: A rotation matrix must satisfy ``‖RᵀR − I‖∞ ≤ ROTATION_TOLERANCE``.
ROTATION_TOLERANCE = 1e-6


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def real_array(
    value,
    field: str,
    shape: tuple[int, ...] | list[tuple[int, ...]] | None = None,
    *,
    finite: bool = True,
    magnitude: float | None = MAX_MAGNITUDE,
    error: type[InputError] = DimensionError,
    copy: bool = True,
) -> np.ndarray:
    """``value`` as a float array of ``shape``, or ``error``.

    ``value`` as a float array of ``shape`` (``-1`` entries match any size; a list of shapes accepts
    any of them), or ``error``.

    Rejected: ``None``, strings, booleans, complex or non-numeric entries, ragged nesting, the
    wrong shape, NaN or infinity (when ``finite``) and entries beyond ``magnitude``. The result is
    a new array unless ``copy`` is false (then a float64 input is returned as it is).
    """
    shapes = [shape] if shape is None or isinstance(shape, tuple) else list(shape)
    want = " or ".join(_shape_words(s) for s in shapes)
    if value is None or isinstance(value, str | bytes | dict):
        raise error(f"{field}: give {want}, got {_describe(value)}")
    if not isinstance(value, np.ndarray) and _holds_bool(value):  # numpy casts [True, 0.5]
        raise error(f"{field}: give {want} (real numbers, not booleans), got {_describe(value)}")
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nesting
        raise error(f"{field}: give {want}, got {_describe(value)}") from exc
    if array.dtype == bool or not (
        np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
    ):
        if not (array.dtype == object and array.size and all(_is_real(v) for v in array.ravel())):
            raise error(f"{field}: give {want} (real numbers), got {_describe(value)}")
    array = array.astype(float, copy=copy)
    if shapes != [None] and not any(_fits(array.shape, s) for s in shapes):
        got = f"shape {array.shape}" if array.ndim != 1 else f"{array.size} entries"
        raise error(f"{field}: give {want}, got {got}")
    # Two passes and no temporary (a NaN makes both NaN, and the comparison below false).
    largest = max(array.max(initial=-np.inf), -array.min(initial=np.inf)) if array.size else 0.0
    if largest <= (np.inf if magnitude is None else magnitude) or (
        not finite and magnitude is None
    ):
        return array
    if finite and not np.all(np.isfinite(array)):
        bad = np.flatnonzero(~np.isfinite(array.ravel()))
        raise error(f"{field}: give finite numbers; entries {bad.tolist()} are NaN or infinite")
    if magnitude is not None and np.any(np.abs(array[np.isfinite(array)]) > magnitude):
        raise error(f"{field}: entries must lie within ±{magnitude:g}, got {_describe(value)}")
    return array


def _fits(actual: tuple[int, ...], wanted: tuple[int, ...]) -> bool:
    return len(actual) == len(wanted) and all(
        w == -1 or a == w for a, w in zip(actual, wanted, strict=True)
    )


def _holds_bool(value) -> bool:
    """Whether ``value`` is, or nests, a boolean (sequences only; arrays say it by dtype)."""
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, list | tuple):
        return any(_holds_bool(v) for v in value)
    return False


def _is_real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def _shape_words(shape: tuple[int, ...] | None) -> str:
    if shape is None:
        return "numbers"
    if len(shape) == 1:
        return "a list of numbers" if shape[0] == -1 else f"a list of {shape[0]} numbers"
    return "a " + "×".join("n" if s == -1 else str(s) for s in shape) + " array of numbers"


def vector(value, field: str, size: int | None = None, **options) -> np.ndarray:
    """A 1-D float vector of ``size`` entries (any size when ``None``); see :func:`real_array`.

    A scalar is not a vector: give ``[x]``.
    """
    return real_array(value, field, (-1 if size is None else size,), **options)


def scalar(
    value,
    field: str,
    *,
    low: float = -np.inf,
    high: float = np.inf,
    error: type[InputError] = InputError,
) -> float:
    """A finite real number in ``[low, high]``."""
    if not _is_real(value) or not np.isfinite(float(value)):
        raise error(f"{field}: give a finite number, got {_describe(value)}")
    x = float(value)
    if not low <= x <= high:
        raise error(f"{field}: give a number in [{low:g}, {high:g}], got {x:g}")
    return x


def frozen_array(x) -> np.ndarray | None:
    """A read-only float copy of ``x`` (``None`` stays ``None``).

    Args:
        x: an array-like, or ``None``.

    Returns:
        The copy, not writeable.
    """
    if x is None:
        return None
    x = np.array(x, dtype=float)
    x.flags.writeable = False
    return x


def integer(value, field: str, *, low: int, high: int, error: type[InputError] = InputError) -> int:
    """An integer in ``[low, high]``: ``2.0`` is accepted; ``2.5``, ``True``, ``"2"`` are not."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral | float):
        raise error(f"{field}: give an integer in [{low}, {high}], got {_describe(value)}")
    if isinstance(value, float) and not (np.isfinite(value) and value.is_integer()):
        raise error(f"{field}: give an integer in [{low}, {high}], got {_describe(value)}")
    n = int(value)
    if not low <= n <= high:
        raise error(f"{field}: give an integer in [{low}, {high}], got {n}")
    return n


def unit_vector(value, field: str, size: int) -> np.ndarray:
    """``u/|u|`` for a direction of ``size`` finite entries, not all zero."""
    u = vector(value, field, size)
    scale = np.abs(u).max(initial=0.0)
    if scale == 0:
        raise DimensionError(f"{field}: give a direction with a non-zero entry, got all zeros")
    u = u / scale  # no underflow for tiny directions such as [1e-200, 1e-200]
    return u / np.linalg.norm(u)


def rotation_matrix(value, field: str) -> np.ndarray:
    """A proper 3×3 rotation (orthonormal, determinant +1), or :class:`DimensionError`."""
    R = real_array(value, field, (3, 3))
    if np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOLERANCE:
        raise DimensionError(f"{field}: give an orthonormal 3×3 matrix (RᵀR = I); this one is not")
    if np.linalg.det(R) < 0:
        raise DimensionError(
            f"{field}: this matrix is a reflection (determinant −1), not a rotation: give a "
            "rotation (determinant +1), e.g. negate one column"
        )
    return R


def unit_norm(values: Sequence[float], field: str, what: str) -> None:
    """``values`` must have unit norm (a quaternion or a (cos, sin) pair)."""
    norm = float(np.linalg.norm(values))
    if abs(norm - 1.0) > UNIT_TOLERANCE:
        raise DimensionError(
            f"{field}: the {what} {np.round(np.asarray(values), 6).tolist()} has norm {norm:.6g};"
            " give a unit one (divide it by its norm)"
        )


def check_finite(values: dict, what: str) -> None:
    """Every array in ``values`` is finite, or :class:`NumericalError`.

    Naming the first that is not (an overflow: the inputs are out of scale).
    """
    from .exceptions import NumericalError

    for name, x in values.items():
        if not np.all(np.isfinite(np.asarray(x, dtype=float))):
            raise NumericalError(
                f"{what}: {name} is not finite (an overflow): the robot's masses, limits or the "
                "velocity are out of scale"
            )


def cancel_flag(value, field: str = "cancel"):
    """``value`` when it is ``None`` or has an ``is_set()`` method (a :class:`threading.Event`).

    Args:
        value: the argument.
        field: the argument's name.

    Returns:
        ``value``.

    Raises:
        InputError: ``value`` is something else (``True``, a number, a string).
    """
    if value is not None and not callable(getattr(value, "is_set", None)):
        raise InputError(
            f"{field}: give a threading.Event (or None), got {type(value).__name__} "
            f"{_describe(value)}"
        )
    return value


def sequence(value, field: str, what: str, error: type[InputError] = InputError) -> tuple:
    """``value`` (a list or tuple) as a tuple, else ``error`` naming ``field``.

    Args:
        value: the argument.
        field: the argument's name.
        what: what its entries are, in words.
        error: the error type.

    Returns:
        The entries as a tuple.

    Raises:
        InputError: (or ``error``) ``value`` is not a list or tuple.
    """
    if not isinstance(value, list | tuple):
        raise error(f"{field}: give a list of {what}, got {type(value).__name__} "
                    f"{_describe(value)}")  # fmt: skip
    return tuple(value)


def _kind_words(kind) -> str:
    if kind is None:
        return "None"
    if kind is float:
        return "a real number"
    if kind is int:
        return "a whole number"
    return f"a {kind.__name__}"


def _fits_kind(value, kind) -> bool:
    if kind is None:
        return value is None
    if isinstance(value, bool | np.bool_):
        return kind is bool
    if kind is float:
        return isinstance(value, numbers.Real)
    if kind is int:
        return isinstance(value, numbers.Integral)
    return isinstance(value, kind)


def _is_check(kind) -> bool:
    return callable(kind) and not isinstance(kind, type)


def accepts(**kinds):
    """A decorator: each named argument is checked against its kind at the function's entry.

    A kind is a type, ``float`` (any real number, not a boolean), ``int`` (a whole number) or a
    tuple of them (``None`` in it allows ``None``), or a checking function of this module called
    as ``check(value, name)`` (e.g. :func:`cancel_flag`). A mismatch is an :class:`InputError`
    naming the argument, what to give and what was given, before the function runs. Values are
    passed on unchanged; the function still checks their sizes and ranges.

    Args:
        **kinds: each argument's name and its kind.

    Returns:
        The decorator.

    Raises:
        InputError: (at call time) an argument of another kind.
    """
    options = {name: kind if isinstance(kind, tuple) else (kind,) for name, kind in kinds.items()}

    def decorate(function):
        signature = inspect.signature(function)
        unknown = set(options) - set(signature.parameters)
        if unknown:  # a typo in a decorator is a bug, caught at import
            raise TypeError(f"accepts: {function.__qualname__} has no argument {sorted(unknown)}")

        @functools.wraps(function)
        def checked(*args, **kwargs):
            try:
                bound = signature.bind(*args, **kwargs)
            except TypeError as error:
                raise InputError(f"{function.__name__}: {error}") from None
            for name, value in bound.arguments.items():
                allowed = options.get(name)
                if allowed is not None and _is_check(allowed[0]):
                    allowed[0](value, name)
                elif allowed is not None and not any(_fits_kind(value, k) for k in allowed):
                    words = " or ".join(_kind_words(k) for k in allowed)
                    raise InputError(
                        f"{name}: give {words}, got {type(value).__name__} {_describe(value)}"
                    )
            return function(*args, **kwargs)

        return checked

    return decorate
