"""Every README snippet runs as written (issue 17, item 2), and says what it computes."""

import json
import pathlib
import re
import tomllib

import numpy as np
import pytest

from optimizer import Problem, optimize_configuration
from problems import ROBOTS
from problems.optimization import example2

README = (pathlib.Path(__file__).parent.parent / "README.md").read_text()


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def test_the_python_snippet_runs_and_gives_the_numbers_it_states():
    (snippet,) = [b for b in _blocks("python") if "dynamic_manipulability(" in b]
    namespace: dict = {}
    exec(compile(snippet, "README.md", "exec"), namespace)
    e, result = namespace["e"], namespace["result"]
    assert e.length([0.5, np.sqrt(3) / 2]) == pytest.approx(3.1755, abs=1e-4)  # "d = 3.1755"
    assert result.success and result.value == pytest.approx(1.7778, abs=1e-4)


def test_the_friction_snippet_runs_and_gives_the_numbers_it_states():
    (snippet,) = [b for b in _blocks("python") if "feasible_accelerations(" in b]
    namespace: dict = {}
    exec(compile(snippet, "README.md", "exec"), namespace)
    c, P, result = namespace["c"], namespace["P"], namespace["result"]
    assert c.value == pytest.approx(0.6 * 9.81, rel=1e-9)  # "μ g here (c.value = 5.886)"
    assert f"{c.value:.3f}" == "5.886"
    assert P.status == "exact" and P.contains(c.acceleration[None, :], 1e-7).all()
    assert result.success
    assert result.value == pytest.approx(result.metrics["capability_lp"][0], rel=1e-6)


def test_the_design_snippet_runs_and_gives_the_numbers_it_states():
    (snippet,) = [b for b in _blocks("python") if "optimize_design(" in b]
    namespace: dict = {}
    exec(compile(snippet, "README.md", "exec"), namespace)
    result = namespace["result"]
    assert result.success
    assert result.value == pytest.approx(1.3958, abs=5e-5)  # "worst 1.3958"
    np.testing.assert_allclose(result.p, [0.700, 0.800, 1.5], atol=5e-4)
    assert result.sensitivities.shape == (3, 3) and result.gradient.shape == (3,)


def test_the_family_snippet_runs_and_gives_the_numbers_it_states():
    import pycapacity.robot as pyc

    (snippet,) = [b for b in _blocks("python") if "velocity_polytope(" in b]
    namespace: dict = {}
    exec(compile(snippet, "README.md", "exec"), namespace)
    J, result = namespace["J"], namespace["result"]
    radii = namespace["velocity_ellipsoid"](J, velocity_limits=np.ones(7)).radii
    np.testing.assert_allclose(radii, pyc.velocity_ellipsoid(J, np.ones(7)).radii, rtol=1e-12)
    assert result.success and f"{result.value:.4f}" == "0.5518"  # "σmin/σmax = 0.5518"


def test_the_toml_document_is_example_ii():
    (document,) = [b for b in _blocks("toml") if "[objective]" in b]
    problem = Problem.from_dict(tomllib.loads(document), ROBOTS)
    reference = example2("d1")  # the document writes its angles to 8 digits
    assert problem.structure_key()[:9] == reference.structure_key()[:9]
    for mine, theirs in ((problem.lower, reference.lower), (problem.upper, reference.upper),
                         (problem.reference, reference.reference)):  # fmt: skip
        np.testing.assert_allclose(mine, theirs, atol=1e-7)
    np.testing.assert_allclose(problem.parameters().target, reference.parameters().target)
    np.testing.assert_allclose(problem.parameters().directions, reference.parameters().directions)
    assert optimize_configuration(problem, starts=8).value == pytest.approx(
        optimize_configuration(reference, starts=8).value, rel=1e-6
    )


@pytest.mark.slow
def test_the_client_snippet_runs_against_a_server():
    """The snippet called ``resolver.step(target)`` with ``target`` undefined (a NameError)."""
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).parent / "app"))
    from service_helpers import free_port, start, stop, wait_healthy

    (snippet,) = [b for b in _blocks("python") if "Client(" in b]
    assert "http://127.0.0.1:8750" in snippet
    port = free_port()
    process = start("--port", str(port))
    try:
        wait_healthy(f"http://127.0.0.1:{port}", process)
        namespace: dict = {}
        code = snippet.replace("http://127.0.0.1:8750", f"http://127.0.0.1:{port}")
        exec(compile(code, "README.md", "exec"), namespace)
    finally:
        stop(process)
    assert namespace["result"].value == pytest.approx(1.7778, abs=1e-4)  # "value 1.7778"
    assert [r.success for r in namespace["path"]] == [True, True]
    ticks = namespace["ticks"]
    assert ticks[-1].task_error < 1e-6 < ticks[0].task_error  # the hand reached the new target


@pytest.mark.slow
def test_the_sweep_spec_runs_as_the_readme_says(tmp_path, capsys):
    from helpers import run

    (spec,) = [b for b in _blocks("toml") if "factory" in b]
    path = tmp_path / "sweep.toml"
    path.write_text(spec)
    code, out, err = run(capsys, "sweep", path, "--out", tmp_path / "sweep.nc", "--png",
                         tmp_path / "sweep.png", "--var", "length_max", "--quiet")  # fmt: skip
    assert code == 0, err
    summary = json.loads(out)
    assert summary["points"] == 25 and summary["failed"] == 0
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "sweep.parquet").exists()


@pytest.mark.slow
def test_the_export_commands_run_as_the_readme_says(tmp_path):
    """The README's three lines: export, the two CMake commands, the 1 kHz example (issue 31)."""
    import os
    import subprocess
    import sys

    (block,) = [b for b in _blocks("bash") if "dynmanip export resolver" in b]
    env = {**os.environ, "PATH": f"{pathlib.Path(sys.executable).parent}:{os.environ['PATH']}"}
    for line in block.strip().splitlines():
        done = subprocess.run(line, shell=True, cwd=tmp_path, env=env, capture_output=True,
                              text=True, timeout=900)  # fmt: skip
        assert done.returncode == 0, (line, done.stdout[-2000:], done.stderr[-2000:])
    assert "ticks at 1 kHz" in done.stdout and "failed 0" in done.stdout
