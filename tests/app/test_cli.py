"""The dynmanip command line.

Every command's output and exit codes, strict JSON, and flags that must be refused rather than
ignored (optimizer.app.cli, optimizer.app.commands).
"""

import json
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest
from helpers import rrr_problem, run, strict_json

from optimizer import (
    DimensionError,
    LimitError,
)
from optimizer.app.cli import EXIT_ERROR, EXIT_NO_SOLUTION, main
from problems.optimization import example2

RRR_TIP = ["metrics", "--robot", "planar_rrr", "--point", "tip", "--axes", "xy"]


SCHEMA_KEYS = [
    ("problem", {"robot", "point", "objective"}),
    ("sweep", {"factory", "parameters", "compute"}),
    ("design", {"robot", "parameters", "tasks"}),
]


def test_robots(capsys):
    code, out, _ = run(capsys, "robots", "planar_rrr")
    assert code == 0
    (robot,) = json.loads(out)
    assert robot["name"] == "planar_rrr" and "tip" in robot["frames"]
    assert robot["torque_limits"] == [0.5, 0.5, 0.5]


def test_metrics(capsys):
    code, out, _ = run(
        capsys,
        *RRR_TIP,
        "--q",
        "2.325626",
        "-0.963109",
        "-1.5707963",
        "--direction",
        "0.5",
        "0.8660254",
        "--polytope",
    )
    assert code == 0
    data = json.loads(out)
    assert data["length"] == pytest.approx(3.1755, abs=5e-4)
    assert data["minimum_torques"]["norm"] == pytest.approx(0.2727, abs=5e-4)
    assert len(data["polytope"]["vertices"]) >= 4
    code, out, _ = run(
        capsys,
        *RRR_TIP,
        "--weighting",
        "acceleration",
        "--q",
        "0.027659",
        "1.190008",
        "1.360542",
        "--direction",
        "0.5",
        "0.8660254",
    )
    assert json.loads(out)["length"] == pytest.approx(1.7778, abs=5e-4)


def test_metrics_bad_input_exit_code(capsys):
    code, _, err = run(capsys, "metrics", "--robot", "planar_rrr", "--point", "hand")
    assert code == EXIT_ERROR and "unknown frame 'hand'" in err
    code, _, err = run(capsys, "metrics", "--robot", "r2d2", "--point", "tip")
    assert code == EXIT_ERROR and "unknown robot" in err
    with pytest.raises(SystemExit) as usage:
        main(["metrics"])
    assert usage.value.code == 2


def test_optimize_ready_problem_and_file(capsys, tmp_path):
    png = tmp_path / "opt.png"
    code, out, _ = run(capsys, "optimize", "example2_d2", "--png", str(png))
    assert code == 0
    result = json.loads(out)
    assert result["status"] == "optimal"
    assert result["value"] == pytest.approx(1.7778, abs=1e-3)
    assert png.read_bytes()[:4] == b"\x89PNG"
    from problems.optimization import example2

    path = example2("d1").reach([3.5, 0.0]).save(tmp_path / "far.toml")
    code, out, _ = run(capsys, "optimize", str(path), "--starts", "3")
    assert code == EXIT_NO_SOLUTION
    assert json.loads(out)["status"] == "infeasible"


def test_track(capsys):
    code, out, _ = run(capsys, "track", "example2_d1", "--end", "0.7", "1.4", "--steps", "5")
    assert code == 0
    path = json.loads(out)
    assert len(path) == 5 and all(step["status"].startswith("optimal") for step in path)
    np.testing.assert_allclose(path[-1]["target"], [0.7, 1.4])
    np.testing.assert_allclose(path[-1]["metrics"]["position"], [0.7, 1.4], atol=1e-8)


def test_sweep(capsys, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'factory = "problems:planar_rrr_design"\n'
        "[parameters]\nl1 = [0.8, 1.2]\n"
        '[compute]\nkind = "metrics"\npoint = "tip"\naxes = "xy"\n'
        "direction = [1.0, 0.0]\nconfigurations = 200\n"
    )
    code, out, _ = run(
        capsys,
        "sweep",
        str(spec),
        "--out",
        str(tmp_path / "s.nc"),
        "--png",
        str(tmp_path / "s.png"),
        "--quiet",
        "--workers",
        "1",
    )
    assert code == 0
    summary = json.loads(out)
    assert summary["points"] == 2 and "length_max" in summary["variables"]
    assert (tmp_path / "s.png").exists() and (tmp_path / "s.parquet").exists()


@pytest.mark.slow  # figures at 200 dpi, a subprocess or a large robot
def test_reproduce(capsys, tmp_path):
    code, out, _ = run(capsys, "reproduce", "--out", str(tmp_path))
    assert code == 0
    lines = out.splitlines()
    assert sum(1 for line in lines if line.startswith("plot ")) == 18  # Tables 1-2 rows
    top = next(line for line in lines if line.startswith("top "))
    assert "d1 1.80 | 1.7976" in top and "‖τ‖_M⁻¹ 0.32 | 0.5625" in top and "(!)" in top
    report = json.loads((tmp_path / "report.json").read_text())
    assert len(report["cells"]) == 18 * 4 + 2 * 7
    flagged = {(c["row"], c["column"]) for c in report["cells"] if c["contradiction"]}
    assert flagged == {("top", "tau_Minv"), ("bottom", "tau_Minv"), ("top", "qdd[0]")}
    bottom = {c["column"]: c["dynmanip"] for c in report["cells"] if c["row"] == "bottom"}
    assert bottom["d1"] == pytest.approx(3.1755, abs=1e-4)
    assert abs(report["worst"]["relative"]) <= 0.02
    assert "| paper | dynmanip |" in (tmp_path / "report.md").read_text()
    for name in ("fig1", "fig2", "fig3", "fig5", "fig6"):
        assert (tmp_path / f"{name}.png").stat().st_size > 20_000


@pytest.mark.slow  # figures at 200 dpi, a subprocess or a large robot
def test_console_script_help():
    beside = pathlib.Path(sys.executable).parent / "dynmanip"  # the venv running the tests
    exe = str(beside) if beside.exists() else shutil.which("dynmanip")
    assert exe is not None, "the dynmanip console script is not installed"
    for argv in ([], ["optimize"], ["sweep"], ["reproduce"], ["metrics"], ["track"], ["robots"]):
        done = subprocess.run([exe, *argv, "--help"], capture_output=True, text=True)
        assert done.returncode == 0 and "usage: dynmanip" in done.stdout


def test_optimize_from_flags(capsys):
    code, out, _ = run(
        capsys,
        "optimize",
        "--robot",
        "planar_rrr",
        "--point",
        "tip",
        "--axes",
        "xy",
        "--direction",
        "0.5",
        "0.8660254",
        "--target",
        "0.5",
        "1.5",
        "--weighting",
        "acceleration",
        "--q",
        "1.5707963",
        "0",
        "0",
    )
    assert code == 0
    assert json.loads(out)["value"] == pytest.approx(1.7778, abs=1e-3)
    code, _, err = run(capsys, "optimize", "--robot", "planar_rrr")
    assert code == EXIT_ERROR and "--direction" in err


def test_plots_of_planar_and_spatial_points(tmp_path):
    """A planar task is drawn in its plane (4 panels), a spatial point in 3-D (one 3-D axis).

    The planar panels: accelerations, velocities, forces and the robot.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from optimizer.viz.pictures import plot_result
    from problems.optimization import PANDA_READY, example2, panda_problem

    made = []
    original = plt.Figure.savefig

    def keep(fig, *args, **kwargs):
        made.append([ax.name for ax in fig.axes])
        return original(fig, *args, **kwargs)

    plt.Figure.savefig = keep
    try:
        plot_result(example2("d1"), [2.3, -0.9, -1.5], tmp_path / "rrr.png")
        plot_result(panda_problem(), PANDA_READY, tmp_path / "panda.png")
    finally:
        plt.Figure.savefig = original
    assert made == [["rectilinear"] * 4, ["3d"]]
    for name in ("rrr.png", "panda.png"):
        path = tmp_path / name
        assert path.read_bytes()[:4] == b"\x89PNG" and path.stat().st_size > 10_000


@pytest.mark.parametrize("name, keys", SCHEMA_KEYS)
def test_schema_command_prints_the_json_schema(capsys, name, keys):
    code, out, _ = run(capsys, "schema", name)
    assert code == 0
    schema = json.loads(out)
    assert keys <= set(schema["required"]) and schema["additionalProperties"] is False
    assert keys <= set(schema["properties"])
    with pytest.raises(SystemExit):
        main(["schema", "robot"])


def test_the_readme_problem_document_solves_example_2(tmp_path, capsys):
    readme = (pathlib.Path(__file__).parents[2] / "README.md").read_text()
    block = readme.split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "readme.toml"
    path.write_text(block)
    code, out, _ = run(capsys, "optimize", str(path))
    assert code == 0
    assert json.loads(out)["value"] == pytest.approx(3.1755, abs=1e-3)  # Table 3, d1


@pytest.mark.slow
def test_any_robot_on_the_command_line(tmp_path, capsys):
    import example_robot_data

    urdf = pathlib.Path(example_robot_data.ROBOTS["ur5"]().df_path)
    base = [
        "--point",
        "tool0",
        "--q",
        "0",
        "-1",
        "1",
        "-1.5",
        "-1.5",
        "0",
        "--direction",
        "0",
        "0",
        "1",
    ]
    code, out, _ = run(capsys, "metrics", "--urdf", str(urdf), *base)
    by_file = json.loads(out)
    code2, out2, _ = run(capsys, "metrics", "--robot", "ur5", *base)
    assert code == code2 == 0
    assert by_file["length"] == pytest.approx(json.loads(out2)["length"], rel=1e-12)
    code, _, err = run(capsys, "metrics", "--urdf", str(urdf), "--robot", "ur5", *base)
    assert code == EXIT_ERROR and "give one of them" in err
    code, _, err = run(capsys, "metrics", "--urdf", str(tmp_path), *base)
    assert code == EXIT_ERROR and "--urdf" in err
    code, _, err = run(capsys, "optimize", "example2_d1", "--floating")
    assert code == EXIT_ERROR and "--floating" in err
    code, out, _ = run(capsys, "robots", "--all")
    listed = {r["name"]: r for r in json.loads(out)}
    assert {"go1", "ur5", "planar_rrr"} <= set(listed) and listed["go1"]["floating_base"]
    unusable = listed["double_pendulum"]
    assert not unusable["usable_limits"] and "torque_limits" in unusable["error"]


# 19 -----------------------------------------------------------------------------------------
def test_19_picture_paths_are_checked_before_solving(tmp_path, capsys):
    for png, words in (
        (tmp_path / "out.txt", ".png"),
        (tmp_path / "missing" / "out.png", "does not exist"),
    ):
        code, out, err = run(capsys, "optimize", "example2_d1", "--png", png)
        assert code == EXIT_ERROR and words in err and out == ""
    code, out, err = run(
        capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--axes", "rz",
        "--direction", 1, "--png", tmp_path / "o.png",
    )  # fmt: skip
    assert code == EXIT_ERROR and "--png" in err and out == ""


# 20 -----------------------------------------------------------------------------------------
def test_20_track_flags(capsys):
    code, _, err = run(capsys, "track", "example2_d1", "--end", 0.6, 1.5, "--steps", -1)
    assert code == EXIT_ERROR and "--steps" in err
    code, _, err = run(capsys, "track", "example2_d1", "--end", 0.6, 1.5, "--steps", 1)
    assert code == EXIT_ERROR and "--steps" in err
    with pytest.raises(SystemExit) as usage:
        main(["track", "example2_d1", "--end", "nan", "1.5"])
    assert usage.value.code == 2
    code, out, _ = run(capsys, "track", "example2_d1", "--end", 0.6, 1.5, "--steps", 2)
    path = strict_json(out)
    assert code == 0 and path[-1]["target"] == [0.6, 1.5]
    np.testing.assert_allclose(path[-1]["metrics"]["position"], [0.6, 1.5], atol=1e-8)


# 22 -----------------------------------------------------------------------------------------
def test_22_bad_cli_outputs_and_workers(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(
        'factory = "problems:planar_rrr_design"\n[parameters]\nl1 = [1.0]\n'
        '[compute]\nkind = "metrics"\npoint = "tip"\naxes = "xy"\ndirection = [1.0, 0.0]\n'
    )
    for extra, words in (
        (("--workers", 0), "--workers"),
        (("--scheduler", "bogus"), "scheduler"),
    ):
        code, _, err = run(capsys, "sweep", spec, "--out", tmp_path / "o.nc", "--quiet", *extra)
        assert code == EXIT_ERROR and words in err, err
    code, _, err = run(capsys, "sweep", spec, "--out", "/proc/x.nc", "--quiet")
    assert code == EXIT_ERROR and "out" in err
    afile = tmp_path / "afile"
    afile.write_text("")
    code, _, err = run(capsys, "reproduce", "--out", afile)
    assert code == EXIT_ERROR and "is a file" in err


# 25 -----------------------------------------------------------------------------------------
def test_25_nothing_is_silently_ignored(capsys):
    code, _, err = run(capsys, "optimize", "example2_d1", "--robot", "panda")
    assert code == EXIT_ERROR and "--robot" in err
    code, _, err = run(
        capsys, "metrics", "--robot", "planar_rrr", "--point", "tip", "--axes", "xy",
        "--q", 0.3, 0.4, 0.5, "--norm", 2,
    )  # fmt: skip
    assert code == EXIT_ERROR and "--norm" in err
    with pytest.raises(DimensionError, match=r"position.axes"):
        rrr_problem().reach([0.5, 1.5], axes="xx")
    with pytest.raises(LimitError, match=r"reference: .*outside the joint limits"):
        example2("d1").start_from([-0.5, 0.0, 0.0])
