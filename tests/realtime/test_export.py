"""The resolver exported as C for a controller (issue 31).

Each export is built with CMake and the system's compiler; its C tests, its replay and its
example run as subprocesses. The Python Resolver and the exported ``dm_resolver_step`` give the
same configurations, statuses, values and task errors, bit for bit, over 1000 ticks of a moving
target with measured configurations among them.
"""

import pathlib
import re
import shutil
import subprocess

import numpy as np
import pytest

from optimizer import ProblemError, Resolver
from optimizer.realtime import export
from problems.optimization import example2, panda_problem, solo12_problem

TICKS = 1000
CMAKE = shutil.which("cmake")  # the test extra installs it (PyPI's cmake)


def build(folder: pathlib.Path) -> pathlib.Path:
    """``cmake -S folder -B folder/build && cmake --build folder/build``: the build folder."""
    assert CMAKE is not None, "cmake: install the test extra (pip install -e '.[test]')"
    out = folder / "build"
    for command in ([CMAKE, "-S", str(folder), "-B", str(out)],
                    [CMAKE, "--build", str(out), "-j2"]):  # fmt: skip
        done = subprocess.run(command, capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return out


def schedule(problem, seed: int):
    """TICKS ticks: a target moving on a 2 cm circle, a measured configuration every 250th.

    The measured ones are the last tick's configuration with its joints (not a free-flyer's
    base) moved by up to 1 mrad.
    """
    rng = np.random.default_rng(seed)
    centre = np.asarray(problem.target, dtype=float)
    nq = problem.robot.nq
    first = 7 if problem.robot.model.joints[1].shortname() == "JointModelFreeFlyer" else 0
    ticks = []
    for k in range(TICKS):
        phase = 2 * np.pi * k / 500
        target = centre.copy()
        target[0] += 0.02 * (np.cos(phase) - 1)
        target[1] += 0.02 * np.sin(phase)
        nudge = None
        if k % 250 == 249:
            nudge = np.zeros(nq)
            nudge[first:] = rng.uniform(-1e-3, 1e-3, nq - first)
        ticks.append((target, nudge))
    return ticks


def run_python(resolver, ticks):
    rows = []
    for target, nudge in ticks:
        measured = None if nudge is None else resolver.q + nudge
        tick = resolver.step(target, q=measured)
        rows.append((tick, measured))
    return rows


def run_c(out: pathlib.Path, rows, ticks, nq: int, scratch: pathlib.Path) -> np.ndarray:
    data = [float(len(ticks))]
    for (target, _), (_, measured) in zip(ticks, rows, strict=True):
        data += [*list(target), 0.0 if measured is None else 1.0]
        data += list(np.zeros(nq) if measured is None else measured)
    (scratch / "in.bin").write_bytes(np.asarray(data, dtype=np.float64).tobytes())
    command = [str(out / "dm_replay"), str(scratch / "in.bin"), str(scratch / "out.bin")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return np.frombuffer((scratch / "out.bin").read_bytes(), dtype=np.float64).reshape(
        len(ticks), nq + 4
    )


STATUS = {"sqp": 0, "relaxed": 1, "failed": 2}


@pytest.mark.parametrize(
    "make, options",
    [
        (panda_problem, {"velocity_limits": np.full(7, 2.0), "dt": 1e-3}),
        (solo12_problem, {}),
        (lambda: example2("d1"), {"trust_region": 0.05}),
        (lambda: panda_problem().maximize("asada"), {}),  # its own variables, started in C
        (lambda: example2("d1").maximize("invcondition"), {"trust_region": 0.05}),
    ],
    ids=["panda", "solo12", "planar_rrr", "panda_asada", "planar_rrr_invcondition"],
)
def test_the_exported_tick_is_the_python_resolvers_bit_for_bit(make, options, tmp_path):
    problem = make()
    folder = export(Resolver(problem, **options), tmp_path / "export")
    out = build(folder)
    ticks = schedule(problem, seed=1)
    rows = run_python(Resolver(problem, **options), ticks)
    c = run_c(out, rows, ticks, problem.robot.nq, tmp_path)
    nq = problem.robot.nq
    statuses = [STATUS[tick.status] for tick, _ in rows]
    np.testing.assert_array_equal(c[:, 0], statuses)
    assert statuses.count(0) >= TICKS // 2  # the task met most of the way
    python_q = np.array([tick.q for tick, _ in rows])
    assert python_q.tobytes() == np.ascontiguousarray(c[:, 1 : 1 + nq]).tobytes()
    defined = c[:, nq + 1] == 1
    assert defined.sum() >= TICKS // 2
    values = np.array([tick.value for (tick, _), d in zip(rows, defined, strict=True) if d])
    assert values.tobytes() == np.ascontiguousarray(c[defined, nq + 2]).tobytes()
    errors = np.array([tick.task_error for tick, _ in rows])
    assert errors.tobytes() == np.ascontiguousarray(c[:, nq + 3]).tobytes()
    assert np.ptp(python_q, axis=0).max() > 1e-3  # the configurations did follow the target


@pytest.fixture(scope="module")
def panda_build(tmp_path_factory):
    folder = tmp_path_factory.mktemp("panda") / "panda_resolver"
    return build(export(Resolver(panda_problem()), folder))


def test_the_c_tests_pass_bad_input_threads_and_the_arena(panda_build):
    done = subprocess.run([str(panda_build / "dm_test")], capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stdout
    assert "0 failed" in done.stdout and "FAILED" not in done.stdout
    assert "two resolvers in two threads give each one's serial answers, bit for bit" in done.stdout
    peak, size = map(int, re.search(r"arena: peak (\d+) of (\d+)", done.stdout).groups())
    assert 0 < peak <= size / 2


def test_ten_thousand_ticks_allocate_nothing(panda_build):
    counter = panda_build / "libdm_count_alloc.so"
    done = subprocess.run([str(panda_build / "dm_test"), "allocations"], capture_output=True,
                          text=True, timeout=600, env={"LD_PRELOAD": str(counter)})  # fmt: skip
    assert done.returncode == 0, done.stdout
    assert "the counter sees an allocation (the control)" in done.stdout
    assert re.search(r"allocator calls 0\b", done.stdout), done.stdout
    # Without the interposed allocator the test cannot count, and says so.
    bare = subprocess.run([str(panda_build / "dm_test"), "allocations"], capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert bare.returncode != 0 and "no interposed allocator" in bare.stdout


def test_the_example_runs_a_fixed_rate_loop(panda_build):
    done = subprocess.run([str(panda_build / "dm_example"), "400"], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr
    counts = re.search(r"sqp (\d+)  relaxed (\d+)  failed (\d+)", done.stdout)
    assert counts is not None and sum(map(int, counts.groups())) == 400
    assert int(counts.group(3)) == 0
    median = float(re.search(r"median ([\d.]+)", done.stdout).group(1))
    assert 0 < median < 1000  # microseconds: a tick, not a stall
    assert "histogram (us):" in done.stdout


def test_the_package_is_found_by_another_cmake_project(panda_build, tmp_path):
    user = tmp_path / "user"
    user.mkdir()
    (user / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.16)\nproject(user CXX)\n"
        "find_package(dynmanip_panda REQUIRED)\nadd_executable(user main.cpp)\n"
        "target_link_libraries(user PRIVATE dynmanip_panda::dynmanip_panda_static)\n"
    )
    (user / "main.cpp").write_text(
        '#include <cstdio>\n#include "dm_resolver.hpp"\n'
        "int main() { dynmanip::Resolver r; double q[DM_NQ];\n"
        "  int s = r.step(DM_TARGET, nullptr, q); std::printf(\"%d %d\\n\", r.status(), s);\n"
        "  return s < 0; }\n"
    )
    command = [CMAKE, "-S", str(user), "-B", str(user / "build"),
               f"-Ddynmanip_panda_DIR={panda_build}"]  # fmt: skip
    assert subprocess.run(command, capture_output=True, timeout=300).returncode == 0
    done = subprocess.run([CMAKE, "--build", str(user / "build")], capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:]
    ran = subprocess.run([str(user / "build" / "user")], capture_output=True, text=True)
    assert ran.returncode == 0 and ran.stdout.split()[0] == "0"


def test_an_export_the_resolver_refuses_is_refused_with_its_message(tmp_path, capsys):
    from optimizer.app.cli import main

    two = panda_problem().maximize_length([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])  # a max-min
    with pytest.raises(ProblemError) as refused:
        Resolver(two)
    path = two.save(tmp_path / "two.json")
    code = main(["export", "resolver", str(path), "--out", str(tmp_path / "x"), "--quiet"])
    assert code == 1 and not (tmp_path / "x").exists()
    assert capsys.readouterr().err.strip() == f"dynmanip: error: {refused.value}"


def test_an_objective_whose_tick_needs_python_is_refused(tmp_path):
    resolver = Resolver(panda_problem().maximize_capability([0.0, 0.0, 1.0]))  # its LP: Python's
    with pytest.raises(ProblemError, match="LP solved in Python"):
        export(resolver, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_the_folder_must_be_a_folder(tmp_path):
    resolver = Resolver(example2("d1"))
    for bad in (None, 3, ""):
        with pytest.raises(ProblemError, match="directory: give a folder's path"):
            export(resolver, bad)
    (tmp_path / "file").write_text("")
    with pytest.raises(ProblemError, match="is a file"):
        export(resolver, tmp_path / "file")
