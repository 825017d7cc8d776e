"""Reading the project's description files (problems, sweep specs): TOML or JSON."""

from __future__ import annotations

import json
import pathlib
import tomllib

from .exceptions import DynmanipError


def read_document(path: str | pathlib.Path, error: type[DynmanipError], what: str) -> dict:
    """The mapping in a ``.toml`` file (any other suffix is read as JSON), or ``error`` saying
    what is missing or cannot be parsed."""
    path = pathlib.Path(path)
    if not path.exists():
        raise error(f"no {what} {path}")
    text = path.read_text()
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as parse_error:
        raise error(f"cannot parse the {what} {path}: {parse_error}") from parse_error
    if not isinstance(data, dict):
        raise error(f"the {what} {path} must hold a table/object at its top level")
    return data
