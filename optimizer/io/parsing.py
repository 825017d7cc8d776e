"""Documents checked against their schema: every problem found, each naming its field.

:func:`parse` validates a mapping against a document model of :mod:`optimizer.io.schema` and
raises one :class:`~optimizer.exceptions.SchemaError` listing what is wrong, as
``field: what is wrong`` with the field as a dotted path.
"""

from __future__ import annotations

from typing import TypeVar

from pydantic import BaseModel, ValidationError

from ..exceptions import SchemaError
from .schema import Document

__all__ = ["parse"]

T = TypeVar("T", bound=Document)


#: Tags of the discriminated unions: pydantic puts them in error paths, the document has none.
_TAGS = {"metrics", "optimize", "torque_bounds", "acceleration_bounds", "SampleDoc", "GridDoc"}


def _location(loc: tuple) -> str:
    parts = [
        str(p)
        for p in loc
        if not str(p).startswith(("function-", "constrained-")) and str(p) not in _TAGS
    ]
    # Union members show up as extra path entries (e.g. 'list[...]'); keep the field names.
    kept = [p for p in parts if "[" not in p and p not in ("str", "int", "float", "bool")]
    return ".".join(kept) or "(document)"


def parse(model: type[T], data, what: str, error: type[SchemaError] = SchemaError) -> T:
    """``data`` validated against ``model``, or :class:`SchemaError` listing every problem.

    As ``field: what is wrong`` (the field as a dotted path).

    Args:
        model: the document's pydantic model.
        data: the document (a mapping).
        what: what the document is, for the message.
        error: the error type to raise.

    Returns:
        The validated document.

    Raises:
        SchemaError: every problem found, as ``field: what is wrong``.
    """
    if not (isinstance(error, type) and issubclass(error, SchemaError)):
        raise SchemaError(f"error: give a SchemaError subclass, got {error!r}")
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        raise SchemaError(f"model: give a document model (e.g. ProblemDoc), got {model!r}")
    if not isinstance(what, str):
        raise SchemaError(f"what: give a name for the document (a string), got {what!r}")
    try:
        return model.model_validate(data)
    except ValidationError as invalid:
        problems: list[tuple[str, str]] = []
        for item in invalid.errors(include_url=False):
            field = _location(item["loc"])
            if item["type"] == "extra_forbidden":
                message = "unknown key: check its spelling (`dynmanip schema` lists the keys)"
            else:
                message = item["msg"].removeprefix("Value error, ")
            if (field, message) not in problems:
                problems.append((field, message))
        lines = "; ".join(f"{f}: {m}" for f, m in problems[:8])
        more = f" (and {len(problems) - 8} more)" if len(problems) > 8 else ""
        raise error(f"invalid {what}: {lines}{more}", problems) from None
    except RecursionError:
        raise error(f"invalid {what}: nested too deeply") from None
