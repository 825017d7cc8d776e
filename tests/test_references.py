"""Every dotted ``optimizer.…`` reference in the code, the README and the benchmarks resolves.

A reference names a module, or an attribute of one, that exists: ``optimizer.model._bridge``,
``optimizer.dynamics.ellipsoid.state``. Stale names (``optimizer.schema``, ``optimizer._bridge``,
``optimizer.nlp`` after the move to subpackages) fail here, with where they are (issue 32).
"""

import importlib
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCES = [ROOT / "README.md", ROOT / "benchmarks" / "README.md",
           *sorted((ROOT / "optimizer").rglob("*.py")), *sorted((ROOT / "problems").rglob("*.py")),
           *sorted((ROOT / "benchmarks").glob("*.py"))]  # fmt: skip
REFERENCE = re.compile(r"\boptimizer(?:\.[A-Za-z_][A-Za-z0-9_]*)+")


def _resolves(reference: str) -> bool:
    parts = reference.split(".")
    for i in range(len(parts), 0, -1):
        try:
            target = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            if not hasattr(target, name):
                return False
            target = getattr(target, name)
        return True
    return False


def test_every_dotted_reference_names_something_that_exists():
    stale = []
    for path in SOURCES:
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            for reference in REFERENCE.findall(line):
                if not _resolves(reference.rstrip(".")):
                    stale.append(f"{path.relative_to(ROOT)}:{number}: {reference}")
    assert stale == []


def test_a_stale_reference_is_caught():
    assert not _resolves("optimizer.schema")
    assert not _resolves("optimizer.ellipsoid.state")
    assert _resolves("optimizer.dynamics.ellipsoid.state")
