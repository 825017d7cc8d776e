"""The package's architecture, checked.

Import-linter's contracts (pyproject.toml) hold, and each subpackage says what it owns and lists its
names.
"""

import importlib
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SUBPACKAGES = ["model", "io", "dynamics", "objectives", "optimize", "optimize.problem",
               "optimize.checks", "optimize.solvers", "optimize.drivers", "realtime", "sweep",
               "viz", "app", "design"]  # fmt: skip


def test_the_layer_contracts_hold():
    """``lint-imports``.

    The layers, nothing below ``app`` importing ``problems``, and the optimiser's own modules in
    layers (no import circle).
    """
    lint = pathlib.Path(sys.executable).with_name("lint-imports")
    done = subprocess.run([str(lint)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-3000:]
    assert "6 kept, 0 broken" in done.stdout


def test_type_checking_imports_count_in_the_contracts():
    """No circle hides behind ``if TYPE_CHECKING`` (cache ↔ local, parameters ↔ problem did)."""
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    assert config["exclude_type_checking_imports"] is False


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_each_subpackage_says_what_it_owns(name):
    module = importlib.import_module(f"optimizer.{name}")
    assert module.__doc__ and len(module.__doc__.split()) >= 10
    for public in getattr(module, "__all__", []):
        assert hasattr(module, public), public


def test_no_module_is_over_400_lines():
    long = {
        str(path.relative_to(ROOT)): n
        for path in (ROOT / "optimizer").rglob("*.py")
        if (n := len(path.read_text().splitlines())) > 400
    }
    assert not long, long
