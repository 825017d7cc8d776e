"""Reading the project's description files (problems, sweep specs).

TOML or JSON, checked for size, encoding and nesting before they are parsed, then validated by
:mod:`optimizer.io.schema`.
"""

from __future__ import annotations

import json
import pathlib
import tomllib

from ..exceptions import DynmanipError
from ..validate import MAX_DOCUMENT_BYTES


def parse_text(text: str, suffix: str, error: type[DynmanipError], what: str) -> dict:
    """The mapping in ``text`` (TOML when ``suffix`` is ``.toml``, else JSON), or ``error``."""
    try:
        data = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as parse_error:
        raise error(f"cannot parse the {what}: {parse_error}") from None
    except RecursionError:
        raise error(f"cannot parse the {what}: it is nested too deeply") from None
    if not isinstance(data, dict):
        raise error(f"the {what} must hold a table/object at its top level")
    return data


def read_text(path: str | pathlib.Path, field: str, limit: int) -> str:
    """The UTF-8 text of the file ``path`` (at most ``limit`` bytes), or :class:`InputError`."""
    from ..exceptions import InputError

    path = pathlib.Path(path)
    if not path.is_file():
        raise InputError(f"{field}: {str(path)!r} is not a file")
    try:
        if path.stat().st_size > limit:
            raise InputError(f"{field}: {str(path)!r} is larger than {limit} bytes")
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{field}: {str(path)!r} is not UTF-8 text") from None
    except OSError as error:
        raise InputError(f"{field}: cannot read {str(path)!r}: {error.strerror}") from None


def read_document(path: str | pathlib.Path, error: type[DynmanipError], what: str) -> dict:
    """The mapping in a ``.toml`` file (any other suffix is read as JSON), or ``error``.

    Saying what is missing or cannot be read: no such file, a folder, not UTF-8, over
    :data:`~optimizer.validate.MAX_DOCUMENT_BYTES`, not parseable, not a table.
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise error(f"no {what} {path}: give the path of a .json or .toml file")
    if not path.is_file():
        raise error(f"the {what} {path} is not a regular file: give a .json or .toml file")
    try:
        if path.stat().st_size > MAX_DOCUMENT_BYTES:
            raise error(f"the {what} {path} is larger than {MAX_DOCUMENT_BYTES} bytes")
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise error(f"the {what} {path} is not UTF-8 text: save it as UTF-8") from None
    except OSError as os_error:
        raise error(f"cannot read the {what} {path}: {os_error.strerror}") from None
    return parse_text(text, path.suffix, error, f"{what} {path}")
