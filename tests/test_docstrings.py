"""Every public function documents its arguments and what it returns, Google style (issue 32).

The public functions are those of ``optimizer.__all__`` and of each subpackage's ``__all__``. A
function with parameters has an ``Args:`` section (ruff's D417, on through the google convention,
checks that it names every one), and one that returns something a ``Returns:`` section.
"""

import importlib
import inspect

SUBPACKAGES = ["design", "dynamics", "io", "model", "objectives", "optimize", "realtime", "sweep",
               "viz"]  # fmt: skip


def _public_functions() -> dict:
    found = {}
    for name in ["optimizer", *(f"optimizer.{p}" for p in SUBPACKAGES)]:
        module = importlib.import_module(name)
        for attribute in module.__all__:
            value = inspect.unwrap(getattr(module, attribute))
            if inspect.isfunction(value):
                found[f"{value.__module__}.{value.__qualname__}"] = value
    return found


def test_every_public_function_has_args_and_returns_sections():
    missing = []
    for name, function in sorted(_public_functions().items()):
        doc = inspect.getdoc(function) or ""
        signature = inspect.signature(function)
        if [p for p in signature.parameters if p not in ("self", "cls")] and "Args:" not in doc:
            missing.append(f"{name}: no Args:")
        if signature.return_annotation not in (None, "None") and "Returns:" not in doc:
            missing.append(f"{name}: no Returns:")
    assert missing == []


def test_the_walk_sees_the_package_s_functions():
    functions = _public_functions()
    assert "optimizer.optimize.drivers.multistart.optimize_configuration" in functions
    assert len(functions) >= 30
