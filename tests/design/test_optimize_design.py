"""optimize_design against a closed form, the grid sweep, finite differences and re-solves."""

import threading

import numpy as np
import pinocchio as pin
import pytest

from optimizer import CancelledError, DesignError, Problem, Robot, optimize_configuration
from optimizer.design import Budget, Design, optimize_design
from optimizer.design.optimize import best_task
from optimizer.design.solvers import compiled_design
from problems.design import RRR_LENGTHS, rrr_design
from problems.robots import planar_rrr

TAU = (1.0, 1.0)
MASS = 1.0
TOTAL = 2.0
TARGET = np.array([1.0, 0.8])
U = np.array([1.0, 0.0])


def _rr(l1: float = 1.0, l2: float = 1.0) -> Robot:
    """A planar RR arm: a massless first link, a point mass at the tip of the second.

    Joint 2's frame is turned 90° about z, so the neutral configuration has the elbow bent (a
    straight arm's M = m JᵀJ is singular).
    """
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "joint1")
    model.appendBodyToJoint(j1, pin.Inertia.Zero(), pin.SE3.Identity())
    x = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 2), np.array([l1, 0.0, 0.0]))
    j2 = model.addJoint(j1, pin.JointModelRZ(), x, "joint2")
    model.appendBodyToJoint(j2, pin.Inertia(MASS, np.array([l2, 0, 0]), np.zeros((3, 3))),
                            pin.SE3.Identity())  # fmt: skip
    model.addFrame(pin.Frame("tip", j2, 0, pin.SE3(np.eye(3), np.array([l2, 0, 0])),
                             pin.FrameType.OP_FRAME))  # fmt: skip
    return Robot(model, torque_limits=TAU, position_limits=([-np.pi, -np.pi], [np.pi, np.pi]),
                 gravity=False)  # fmt: skip


def test_planar_rr_finds_the_closed_form_maximiser_over_its_lengths():
    r"""The RR arm's design optimum under l1 + l2 = L at a tip target T, along u.

    With the mass m at the tip only, M = m Jᵀ J, so the torques that give the tip a unit
    acceleration along u are τ = M J⁻¹ u = m Jᵀ u: τ₁ = m (T × u) (the moment of u about the
    base) and τ₂ = m l₂ (e × u), e the direction of link 2. Eq 18 gives
    uᵀ A⁻¹ u = τᵀ Wτ τ = ½ Σ (τᵢ / τᵢ,max)², so (eq 33)

        d(l₁, l₂) = √2 / ( m √((T×u)²/τ₁² + l₂² (e×u)²/τ₂²) ).

    T × u does not depend on the design: d is largest, d* = √2 τ₁ / (m |T × u|), where link 2
    lies along u (e × u = 0), i.e. the elbow E = T + s u on the line through T along u. With
    |E| = l₁ = L − |s|: s = (L² − |T|²) / (2 (L + T·u)) for s > 0 (and another root for s < 0,
    which the bounds here exclude). For L = 2, T = (1, 0.8), u = x: l₂ = 0.39333…, d* = √2/0.8.
    """
    robot = _rr(1.5, 0.5)
    names = ["length(joint2)", "length(tip, stretch)"]
    design = Design(robot, {names[0]: (1.2, 1.8), names[1]: (0.2, 0.8)},
                    budgets=[Budget(tuple(names), equal=TOTAL)])  # fmt: skip
    task = Problem(robot, robot.point("tip", "xy")).maximize_length(U).reach(TARGET)
    result = optimize_design(design, [task])
    s = (TOTAL**2 - TARGET @ TARGET) / (2 * (TOTAL + TARGET @ U))
    cross = TARGET[0] * U[1] - TARGET[1] * U[0]
    assert result.success, result.rejections
    assert result.value == pytest.approx(np.sqrt(2) * TAU[0] / (MASS * abs(cross)), rel=1e-8)
    np.testing.assert_allclose(result.p, [TOTAL - s, s], atol=1e-6)


@pytest.fixture(scope="module")
def rrr():
    design, tasks = rrr_design()
    return design, tasks, optimize_design(design, tasks)


def test_rrr_example_is_verified_and_beats_the_nominal_design(rrr):
    design, _, result = rrr
    assert result.success, result.rejections
    assert result.nominal_value is not None and result.value > 1.5 * result.nominal_value
    assert result.p.sum() == pytest.approx(3.0, abs=1e-9)
    assert np.all(result.p >= design.lower - 1e-12) and np.all(result.p <= design.upper + 1e-12)
    assert result.value == pytest.approx(min(result.values))


def test_an_optimal_design_survives_an_independent_re_solve(rrr):
    """Rebuilt by the robot's own factory, solved by the compiled SQP (not IPOPT, not the NLP)."""
    _, tasks, result = rrr
    robot = planar_rrr(tuple(result.p))
    for task, value in zip(tasks, result.values, strict=True):
        again = optimize_configuration(
            Problem(robot, robot.point("tip", "xy")).maximize_length(task.objective.directions[0])
            .reach(task.target), starts=16, method="sqp",
        )  # fmt: skip
        assert again.success
        assert again.value == pytest.approx(value, rel=1e-6)


def test_sensitivities_match_finite_differences_of_the_re_solved_tasks(rrr):
    """The envelope theorem: ∂d_i*/∂p from the multipliers = central differences of d_i*(p)."""
    design, tasks, result = rrr
    compiled = compiled_design(design, tasks, "worst")
    h = 1e-5
    for j in range(len(design.names)):
        step = np.zeros(len(design.names))
        step[j] = h
        for i, q in enumerate(result.q):
            up = best_task(compiled, i, result.p + step, [q])[0]
            down = best_task(compiled, i, result.p - step, [q])[0]
            fd = (up - down) / (2 * h)
            assert result.sensitivities[i, j] == pytest.approx(fd, rel=1e-4, abs=1e-6)


def test_the_mean_objective_is_verified_too():
    design, tasks = rrr_design()
    result = optimize_design(design, tasks, objective="mean")
    assert result.success, result.rejections
    assert result.value == pytest.approx(np.mean(result.values))
    worst = optimize_design(design, tasks, objective="worst")
    assert result.value >= np.mean(worst.values) - 1e-9  # the mean's optimum is the best mean


@pytest.mark.slow
def test_rrr_agrees_with_a_15_by_15_sweep(rrr):
    """The design optimum is at least the grid's best, and within one grid cell of it."""
    from optimizer.sweep.design import design_sweep

    design, tasks, result = rrr
    grid = np.linspace(0.5, 1.5, 15)
    points = np.array([(a, b, 3 - a - b) for a in grid for b in grid if 0.5 <= 3 - a - b <= 1.5])
    sweep = design_sweep(design, tasks, points, workers=2)
    best_p, best_value = sweep.best()
    assert sweep.solved.mean() > 0.9
    assert result.value >= best_value - 1e-9
    cell = grid[1] - grid[0]
    assert np.abs(result.p[:2] - best_p[:2]).max() <= cell + 1e-9


def test_bad_designs_are_typed_errors_naming_the_field():
    robot = planar_rrr()
    cases = {
        "length(joint9)": (0.5, 1.5),
        "mass(joint1)": (-1.0, 2.0),
        "length(joint2)": (1.2, 1.5),
        "colour(joint2)": (0.0, 1.0),
        "com(joint1)": (0.0, 1.0),
        "length(joint1)": (0.5, 1.5),
    }
    for name, bounds in cases.items():
        with pytest.raises(DesignError, match=r"parameters"):
            Design(robot, {name: bounds})
    with pytest.raises(DesignError, match="budgets"):
        Design(robot, {"length(joint2)": (0.5, 1.5)}, budgets=[Budget(("mass(joint1)",), upper=2)])
    with pytest.raises(DesignError, match=r"budgets.*nominal"):
        Design(robot, {"mass(joint1)": (0.5, 1.5)}, budgets=[Budget(("mass(joint1)",), upper=0.7)])
    design, tasks = rrr_design()
    with pytest.raises(DesignError, match="objective"):
        optimize_design(design, tasks, objective="best")
    # (a volume task is a design's now; an objective a design does not take is refused in
    # test_design_objectives.py)
    with pytest.raises(DesignError, match="1 to 16 problems"):
        optimize_design(design, [tasks[0]] * 17)
    with pytest.raises(DesignError, match=r"tasks\[0\]"):
        other = planar_rrr((1.0, 1.0, 1.2))
        optimize_design(design, [Problem(other, other.point("tip", "xy")).maximize_length([1, 0])])


def test_cancelled_work_stops():
    design, tasks = rrr_design()
    cancel = threading.Event()
    cancel.set()
    with pytest.raises(CancelledError):
        optimize_design(design, tasks, cancel=cancel)


def test_concurrent_calls_give_the_same_design(rrr):
    design, tasks, result = rrr
    out = [None] * 3

    def run(i):
        out[i] = optimize_design(design, tasks)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in out:
        assert r.success
        np.testing.assert_allclose(r.p, result.p, atol=1e-9)


def test_lengths_budget_names_are_the_parsed_fields():
    design, _ = rrr_design()
    assert design.names == RRR_LENGTHS
    assert design.budgets[0].parameters == RRR_LENGTHS


def test_a_design_too_large_to_build_is_refused_before_any_build():
    from problems.robots import solo12

    robot = solo12()
    design = Design(robot, {"length(FL_KFE, z)": (0.12, 0.2)})
    task = Problem(robot, robot.point("com", "xyz")).hold_contacts().maximize_length([1, 0, 0])
    with pytest.raises(DesignError, match="at most 256"):
        optimize_design(design, [task] * 15)  # 15 × 18 configuration coordinates


@pytest.mark.slow
def test_panda_design_is_verified_and_beats_its_nominal_design():
    from problems.design import panda_design

    design, tasks = panda_design()
    result = optimize_design(design, tasks)
    assert result.success, result.rejections
    assert result.value > 1.3 * result.nominal_value
    gears = result.p[2:]
    assert np.prod(gears) <= 1.0 + 1e-9  # the product budget
    assert len(result.checks) == 4 and all(c.success for c in result.checks)
    for check, value in zip(result.checks, result.values, strict=True):
        assert check.value == pytest.approx(value, rel=1e-6)


def test_a_merged_body_names_the_joint_that_holds_its_inertia():
    from problems.robots import panda

    with pytest.raises(DesignError, match=r"mass\(panda_joint7\)"):
        Design(panda(), {"mass(panda_hand)": (0.5, 1.5)})
    with pytest.raises(DesignError, match="length"):
        Design(panda(), {"length(panda_joint6)": (0.5, 1.5)})  # its placement has no length


def test_gears_alone_scale_d_with_the_torque_limits():
    """A design of gear factors only (no armature: no slot in the model).

    Scaling every torque limit by g scales A (eq 31, Wτ⁻¹ = k diag(τ²)) by g² and so d by g: the
    optimum takes every gear to its upper bound 2, where each task's d is twice the nominal one.
    """
    design, tasks = rrr_design()
    gears = Design(design.robot, {f"gear(joint{j})": (0.5, 2.0) for j in (1, 2, 3)})
    result = optimize_design(gears, tasks)
    assert result.success, result.rejections
    np.testing.assert_allclose(result.p, [2.0, 2.0, 2.0], atol=1e-8)
    assert result.value == pytest.approx(2 * result.nominal_value, rel=1e-6)


def test_a_task_out_of_reach_gives_a_failed_result_with_no_numbers():
    """Strict JSON, no value, no sensitivity: not zeros standing for numbers that do not exist."""
    import json

    robot = planar_rrr()
    design = Design(robot, {"gear(joint1)": (0.5, 2.0)})
    task = Problem(robot, robot.point("tip", "xy")).maximize_length([1, 0]).reach([9.0, 9.0])
    result = optimize_design(design, [task], starts=2)
    assert result.status == "infeasible" and result.value is None
    assert result.sensitivities is None and result.gradient is None
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["tasks"][0]["value"] is None and data["gradient"] is None
