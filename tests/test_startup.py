"""Start-up: ``dynmanip --help``, argument errors and ``import optimizer`` import nothing heavy.

Issue 28, item 13. What each imports is the behaviour tested here; the times are measured as ratios
in ``benchmarks/startup.py``.
"""

import json
import subprocess
import sys

import pytest

HEAVY = ["casadi", "pinocchio", "scipy", "matplotlib", "fastapi", "dask", "viser", "pydantic",
         "xarray", "pandas", "numpy"]  # fmt: skip


def _imported(code: str) -> list[str]:
    probe = f"import sys\n{code}\nimport json\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def _heavy(modules):
    return [m for m in HEAVY if m in modules]


CLI = "from optimizer.app.cli import main\ntry:\n    main({})\nexcept SystemExit:\n    pass"


@pytest.mark.parametrize(
    "code",
    [
        "import optimizer",
        CLI.format(["--help"]),
        CLI.format(["optimize", "--steps"]),
        CLI.format(["bogus"]),
    ],
)
def test_help_argument_errors_and_the_package_import_nothing_heavy(code):
    assert _heavy(_imported(code)) == []


def test_the_library_imports_no_optional_module_it_does_not_use():
    modules = _imported("from optimizer import Problem, optimize_configuration, state, ellipsoid, "
                        "Resolver, optimize_design, track")  # fmt: skip
    assert {"casadi", "pinocchio"} <= set(modules)
    assert [m for m in ("scipy", "matplotlib", "fastapi", "dask", "viser", "xarray")
            if m in modules] == []  # fmt: skip


def test_public_names_resolve_lazily_and_unknown_ones_raise():
    import optimizer

    assert optimizer.Problem.__module__ == "optimizer.optimize.problem.definition"
    assert set(optimizer.__all__) <= set(dir(optimizer))
    with pytest.raises(AttributeError, match="no_such_name"):
        optimizer.no_such_name  # noqa: B018
