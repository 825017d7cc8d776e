"""Regression tests for the bad-input audit (issue 8): one test per kind of defect, numbered as in
the issue. Each asserts the right behaviour: a typed error naming the field, a correct number, or
a result whose constraints an independent pinocchio computation confirms."""

import json

import numpy as np
import pinocchio as pin
import pytest
from conftest import ready_robot

from optimizer import (
    AccelerationBounds,
    Contact,
    DimensionError,
    DynmanipError,
    LimitError,
    ModelError,
    Problem,
    ProblemError,
    Robot,
    SchemaError,
    SingularError,
    TorqueBounds,
    WeightingError,
    acceleration_polytope,
    dynamic_manipulability,
    minimum_torques,
    optimize_configuration,
    state,
    track,
)
from optimizer.app.cli import EXIT_ERROR, main
from optimizer.dynamics.batch import BatchMetric
from optimizer.optimize.verification import VERIFY_TOLERANCE, residuals
from problems import ROBOTS, planar_quadruped, planar_rrr
from problems.optimization import SOLO12_STANDING, example2

U60 = [0.5, np.sqrt(3) / 2]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def strict_json(text: str):
    """The CLI's output parsed with NaN and Infinity refused."""

    def refuse(token):
        raise AssertionError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def independently_feasible(problem, result, target=None):
    """Numeric pinocchio confirms every constraint of an optimal result."""
    found = residuals(problem, result.q, target)
    assert max(found.values()) <= VERIFY_TOLERANCE, found
    assert result.constraint_violation == pytest.approx(max(found.values()), abs=1e-15)


def rrr_problem():
    robot = ready_robot("planar_rrr")
    return Problem(robot, robot.point("tip", "xy"))


# 1 ------------------------------------------------------------------------------------------
def test_01_one_sided_limits_are_bounds():
    problem = (
        rrr_problem()
        .limit_joints([-np.inf, -np.pi, -np.pi], [0.6, np.pi, np.pi])
        .start_from([0.5, 0.5, 0.5])
        .maximize_length([1, 0])
    )
    result = optimize_configuration(problem, starts=8)
    assert result.success, result.status
    assert result.q[0] <= 0.6 + 1e-12
    independently_feasible(problem, result)
    for o in result.optima:
        assert o.q[0] <= 0.6 + 1e-12


# 2 ------------------------------------------------------------------------------------------
def test_02_reflection_is_not_a_rotation():
    problem = Problem(ready_robot("panda"), ready_robot("panda").point("panda_hand"))
    with pytest.raises(DimensionError, match=r"orientation: .*reflection"):
        problem.orient(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(DimensionError, match="orientation"):
        problem.orient(np.diag([1.0, 1.0, 1.01]))


# 3 ------------------------------------------------------------------------------------------
def test_03_flat_ellipse_has_its_extent_along_its_span():
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.0, 0.0, 0.0])
    assert e.singular
    # Stretched along x, the tip accelerates only along y: Jp = [0; 3 2 1]·M⁻¹ … the ellipse is
    # the segment ±√(uᵀAu) along y, so d(y) = s(y) = √A_yy.
    assert e.length([0, 1]) == pytest.approx(np.sqrt(e.A[1, 1]), rel=1e-9)
    assert e.length([0, 1]) == pytest.approx(4.95, abs=5e-3)
    assert e.length([0, -2]) == pytest.approx(e.length([0, 1]), rel=1e-12)
    assert e.length([1, 0]) == 0.0
    assert e.length([1, 1]) == 0.0
    batch = BatchMetric(robot, robot.point("tip", "xy"), "length")
    assert batch(np.zeros((2, 3)), [0, 1]) == pytest.approx([e.length([0, 1])] * 2, rel=1e-9)


# 4 ------------------------------------------------------------------------------------------
def test_04_minimum_torques_at_a_singular_configuration(capsys):
    robot = ready_robot("planar_rrr")
    s = state(robot, robot.point("tip", "xy"), [0.0, 0.0, 0.0])
    along = minimum_torques(s, [0, 1], TorqueBounds())
    assert np.all(np.isfinite(along.torques))
    # The torques do accelerate the tip by one unit along y, and nothing along x.
    pdd = s.mapping.Jp.full() @ along.torques
    np.testing.assert_allclose(pdd, [0.0, 1.0], atol=1e-9)
    with pytest.raises(SingularError, match="direction"):
        minimum_torques(s, [1, 0], TorqueBounds())
    code, out, _ = run(
        capsys, "metrics", "--robot", "planar_rrr", "--point", "tip", "--axes", "xy",
        "--q", 0, 0, 0, "--direction", 1, 0, "--polytope",
    )  # fmt: skip
    assert code == 0
    data = strict_json(out)
    assert data["length"] == 0.0 and data["minimum_torques"] is None
    assert "not defined" in data["minimum_torques_status"] and data["polytope"] is None


# 5 ------------------------------------------------------------------------------------------
def test_05_bad_contacts_are_model_errors():
    model = ready_robot("planar_rrr").model
    robot = Robot(model, contacts=[Contact.point("tip")])  # z of a planar robot cannot move
    with pytest.raises(ModelError, match=r"'tip'.*rank deficient"):
        dynamic_manipulability(robot, robot.point("joint2", "xy"), [0.3, 0.4, 0.5])
    planar = Robot(model, contacts=[Contact.planar("tip")])
    with pytest.raises(ModelError, match=r"point: 'tip' is held by the contact at 'tip'"):
        dynamic_manipulability(planar, planar.point("tip", "xy"), [0.3, 0.4, 0.5])
    with pytest.raises(ModelError, match="held by the contact"):
        dynamic_manipulability(
            planar, planar.point("tip", "xy"), [0.3, 0.4, 0.5], weighting=AccelerationBounds()
        )
    with pytest.raises(ModelError, match="second time"):
        Robot(model, contacts=[Contact.planar("tip"), Contact.planar("tip", "xy")])


# 6 ------------------------------------------------------------------------------------------
def test_06_quaternions_and_cos_sin_pairs_must_be_unit():
    solo = ready_robot("solo12")
    q = SOLO12_STANDING.copy()
    q[3:7] = [0, 0, 1, 1]
    with pytest.raises(DimensionError, match=r"q: the quaternion .* norm 1\.41"):
        dynamic_manipulability(solo, solo.point("com"), q)
    q[3:7] = 0
    with pytest.raises(DimensionError, match="quaternion"):
        dynamic_manipulability(solo, solo.point("com"), q)
    quad = planar_quadruped()
    with pytest.raises(DimensionError, match="cos, sin"):
        state(quad, quad.point("middle", "xy"), [0, 0, 0, 0, -1, 1, -2, -1])


# 7 ------------------------------------------------------------------------------------------
def test_07_extreme_values_are_refused():
    robot = ready_robot("planar_rrr")
    tip = robot.point("tip", "xy")
    with pytest.raises(DimensionError, match="v: entries must lie within"):
        dynamic_manipulability(robot, tip, [0.3, 0.4, 0.5], v=[1e200, 0, 0])
    with pytest.raises(LimitError, match="torque_limits"):
        Robot(robot.model, torque_limits=[1e300] * 3)
    for norm in (1e-200, 1e200, float("nan"), "1"):
        with pytest.raises(WeightingError, match="norm"):
            AccelerationBounds(norm=norm)
    with pytest.raises(ModelError, match=r"singular.*'joint3'"):
        planar_rrr(masses=(1.0, 1.0, 0.0))
    with pytest.raises(ModelError, match="mass"):
        planar_rrr(masses=(1.0, -1.0, 1.0))
    model = pin.buildSampleModelManipulator()  # no effort limits: pinocchio's max-float
    model.effortLimit[:] = np.finfo(float).max
    with pytest.raises(LimitError, match="torque_limits="):
        Robot(model)


# 8 ------------------------------------------------------------------------------------------
def test_08_batch_refuses_bad_rows():
    robot = ready_robot("planar_rrr")
    d = BatchMetric(robot, robot.point("tip", "xy"), "length")
    Q = np.full((3, 3), 0.3)
    for bad in (np.nan, np.inf):
        Q[1, 1] = bad
        with pytest.raises(DimensionError, match=r"configurations: .*\[4\]"):
            d(Q, [1, 0])
    with pytest.raises(DimensionError, match="direction"):
        d(np.zeros((1, 3)) + 0.3, [np.inf, 0])
    with pytest.raises(DimensionError, match="configurations"):
        d(np.zeros((2, 3, 3)), [1, 0])
    with pytest.raises(DimensionError, match="real numbers"):
        d(np.zeros((2, 3)) + 1j, [1, 0])


# 9 ------------------------------------------------------------------------------------------
def test_09_misspelt_keys_are_errors(tmp_path):
    document = example2("d1").to_dict()
    document["postion"] = document.pop("position")
    with pytest.raises(SchemaError, match=r"postion: unknown key"):
        Problem.from_dict(document, ROBOTS)
    document = example2("d2").to_dict()
    document["weighting"]["nrom"] = 2.0
    with pytest.raises(SchemaError, match=r"weighting\.nrom: unknown key"):
        Problem.from_dict(document, ROBOTS)
    from optimizer.sweep.run import SweepError, SweepSpec

    with pytest.raises(SweepError, match=r"compute.weighting"):
        SweepSpec(
            factory="problems:planar_rrr_design",
            parameters={"l1": [1.0]},
            compute={"kind": "metrics", "point": "tip", "axes": "xy", "direction": [1, 0],
                     "weighting": "acceleratoin"},
        )  # fmt: skip


# 10 -----------------------------------------------------------------------------------------
def test_10_track_reports_true_residuals_and_recovers():
    problem = example2("d1")
    path = track(problem, [[5, 5], [0.5, 1.5], [0.6, 1.5]], starts=8)
    assert not path[0].success and path[0].status == "infeasible"
    assert path[0].value is None
    distance = residuals(problem, path[0].q, np.array([5.0, 5.0]))["position"]
    assert path[0].constraint_violation == pytest.approx(distance)
    assert path[0].constraint_violation > 1.0
    assert path[1].success and path[2].success  # recovered after the infeasible step
    assert path[1].value == pytest.approx(3.1755, abs=1e-3)
    for r, t in zip(path[1:], ([0.5, 1.5], [0.6, 1.5]), strict=True):
        independently_feasible(problem, r, np.array(t))


# 11 -----------------------------------------------------------------------------------------
def test_11_singular_objective_is_reported(capsys):
    code, _, err = run(
        capsys, "optimize", "--robot", "planar_rrr", "--point", "tip", "--direction", 1, 0, 0
    )
    assert code == EXIT_ERROR and "objective" in err and "singular" in err
    robot = ready_robot("planar_rrr")
    problem = Problem(robot, robot.point("tip", "xyz")).maximize_volume()
    with pytest.raises(ProblemError, match="flat"):
        optimize_configuration(problem)
    free = Problem(robot, robot.point("tip", "xy")).maximize_length([1, 0])
    result = optimize_configuration(free, starts=4)
    assert result.success and result.value > 0


# 12 -----------------------------------------------------------------------------------------
def test_12_targets_are_checked():
    with pytest.raises(DimensionError, match="target: give a list of 2 numbers"):
        optimize_configuration(example2("d1"), target=[0.5, 1.5, 0.0])
    with pytest.raises(ProblemError, match="target: the problem holds no position"):
        optimize_configuration(rrr_problem().maximize_length([1, 0]), target=[0.5, 1.5])


# 13 -----------------------------------------------------------------------------------------
def test_13_huge_start_counts_are_refused_at_once(capsys):
    code, _, err = run(capsys, "optimize", "example2_d1", "--starts", 1000000000)
    assert code == EXIT_ERROR and "starts" in err and "1000" in err
    with pytest.raises(DynmanipError, match="starts"):
        optimize_configuration(example2("d1"), starts=10**9)


# 14 -----------------------------------------------------------------------------------------
def test_14_sweep_factories_come_from_an_allow_list(tmp_path, capsys):
    marker = tmp_path / "ran"
    for factory in ("subprocess:getoutput", "runpy:run_path", "os:system", "problems:_load"):
        spec = tmp_path / "evil.json"
        spec.write_text(json.dumps({
            "factory": factory,
            "parameters": {"cmd": [f"touch {marker}"]},
            "compute": {"kind": "metrics", "point": "tip", "direction": [1, 0]},
        }))  # fmt: skip
        code, _, err = run(capsys, "sweep", spec, "--out", tmp_path / "o.nc", "--quiet")
        assert code == EXIT_ERROR and "not allowed" in err
        assert not marker.exists()


# 15 -----------------------------------------------------------------------------------------
def test_15_strings_where_numbers_go_are_typed_errors():
    robot = ready_robot("planar_rrr")
    tip = robot.point("tip", "xy")
    for call in (
        lambda: dynamic_manipulability(robot, tip, ["a", 0, 0]),
        lambda: dynamic_manipulability(robot, tip, [0.1, 0.2, 0.3]).length("xy"),
        lambda: Robot(robot.model, position_limits=("0", "1")),
        lambda: Robot(robot.model, position_limits=[0, 1, 2]),
        lambda: Robot(robot.model, gravity="down"),
        lambda: Robot(robot.model, torque_limits="big"),
        lambda: rrr_problem().reach(["x", 1]),
        lambda: rrr_problem().maximize_length(["1", "0"]),
        lambda: Problem(robot, "tip"),
        lambda: Problem(robot, tip, weighting="torque"),
        lambda: dynamic_manipulability(robot, tip, [0.1, 0.2, 0.3], weighting="torque"),
        lambda: dynamic_manipulability(robot, tip, None),
    ):
        with pytest.raises(DynmanipError):
            call()


# 16, 17 -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "content",
    [
        b'{"robot": "planar_rrr", "point": {"frame": "tip"}, "objective": {"directions": [[1, 0]]},'
        b' "reference": "abc"}',
        b"\xff\xfe\x00",
        b"[" * 200_000 + b"]" * 200_000,
        b'{"robot": "planar_rrr"}',
    ],
)
def test_16_17_malformed_files(tmp_path, capsys, content):
    path = tmp_path / "p.json"
    path.write_bytes(content)
    with pytest.raises(ProblemError):
        Problem.load(path, ROBOTS)
    code, _, err = run(capsys, "optimize", path)
    assert code == EXIT_ERROR and "Traceback" not in err and "internal error" not in err
    code, _, err = run(capsys, "optimize", tmp_path)  # a folder
    assert code == EXIT_ERROR and "not a regular file" in err


# 18 -----------------------------------------------------------------------------------------
def test_18_starts_and_seed_are_integers(capsys):
    problem = example2("d1")
    for starts, seed in ((2.5, 0), (4, -1), (4, "abc"), (True, 0)):
        with pytest.raises(DynmanipError, match=r"starts|seed"):
            optimize_configuration(problem, starts=starts, seed=seed)
    for argv in (("--starts", "2.5"), ("--seed", "abc")):
        with pytest.raises(SystemExit) as usage:
            main(["optimize", "example2_d1", *argv])
        assert usage.value.code == 2
    code, _, err = run(capsys, "optimize", "example2_d1", "--seed", -1)
    assert code == EXIT_ERROR and "seed" in err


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


# 23 -----------------------------------------------------------------------------------------
def test_23_polytope_inputs():
    Jp = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 1.0]])
    with pytest.raises(DimensionError, match="torque_limits"):
        acceleration_polytope(Jp, [np.nan, 1, 1])
    with pytest.raises(DimensionError, match="center"):
        acceleration_polytope(Jp, [1, 1, 1], center=[0, 0, 0])
    with pytest.raises(DimensionError, match="positive"):
        acceleration_polytope(Jp, [1, -1, 1])
    box = acceleration_polytope(Jp, [1, 1, 1])
    assert box.contains(Jp @ np.array([1.0, -1.0, 1.0])).all()


# 24 -----------------------------------------------------------------------------------------
def test_24_messages_say_what_is_wrong():
    robot = ready_robot("planar_rrr")
    e = dynamic_manipulability(robot, robot.point("tip", "xy"), [0.3, 0.4, 0.5])
    assert e.length([1e-200, 1e-200]) == pytest.approx(e.length([1, 1]), rel=1e-12)
    with pytest.raises(DimensionError, match="NaN or infinite"):
        e.length([np.nan, 1])
    with pytest.raises(DimensionError, match="q: give a list of 3 numbers, got None"):
        dynamic_manipulability(robot, robot.point("tip", "xy"), None)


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


# 26 -----------------------------------------------------------------------------------------
def test_26_a_solve_prints_nothing(capfd):
    robot = planar_quadruped()
    from problems import quadruped_configuration

    q0 = quadruped_configuration(120, 135)
    problem = (
        Problem(robot, robot.point("middle", "xy"), AccelerationBounds())
        .start_from(q0)
        .hold_contacts()
        .maximize_length([0.0, 1.0])
    )
    result = optimize_configuration(problem, starts=16)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == "", captured.err[:500]
    assert result.success
    independently_feasible(problem, result)
    assert len(result.warnings) == result.starts - result.converged
