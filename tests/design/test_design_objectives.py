"""A design maximises any registered objective its kind allows (issue 29, item 5).

The planar RRR's lengths (each in [0.5, 1.5], summing to 3) over Example II's three targets, for
s (eq 35), the volume √det A and the capability c (its torques, α and the equations of motion
lifted into the joint NLP per task): the verified design optimum is at least the best of a
15 × 15 grid sweep of the same tasks, and beats the nominal design.
"""

import itertools

import numpy as np
import pytest

from optimizer import DesignError
from optimizer.design import optimize_design
from optimizer.sweep.design import design_sweep
from problems.design import rrr_design
from problems.paper import EXAMPLE2_DIRECTION


def _tasks(kind: str):
    design, tasks = rrr_design()
    if kind == "volume":
        return design, [t.maximize_volume() for t in tasks]
    if kind == "capability":
        return design, [t.maximize_capability(EXAMPLE2_DIRECTION) for t in tasks]
    if kind in ("yoshikawa", "invcondition", "minsingular", "asada"):
        return design, [t.maximize(kind) for t in tasks]
    return design, [t.maximize_projection(EXAMPLE2_DIRECTION) for t in tasks]


@pytest.mark.parametrize(
    "kind",
    ["projection", "volume", "capability", "yoshikawa", "minsingular", "invcondition", "asada"],
)
def test_a_design_of_another_objective_beats_a_grid_sweep(kind):
    design, tasks = _tasks(kind)
    result = optimize_design(design, tasks)
    assert result.success, result.rejections
    assert result.value > result.nominal_value
    grid = np.linspace(0.5, 1.5, 15)
    points = np.array([(a, b, 3 - a - b) for a in grid for b in grid if 0.5 <= 3 - a - b <= 1.5])
    sweep = design_sweep(design, tasks, points, workers=2)
    _, best_value = sweep.best()
    assert sweep.solved.mean() > 0.8  # the shortest arms cannot reach the farthest target
    assert result.value >= best_value - 1e-9


def test_a_capability_design_refuses_the_mean_gears_and_a_mix_of_units():
    from optimizer.design import Design

    design, tasks = _tasks("capability")
    with pytest.raises(DesignError, match="give 'worst' for 'capability'"):
        optimize_design(design, tasks, objective="mean")
    geared = Design(design.robot, {"gear(joint1)": (0.5, 2.0)})
    with pytest.raises(DesignError, match="drop the gears"):
        optimize_design(geared, tasks)
    _, lengths = rrr_design()
    with pytest.raises(DesignError, match="different units"):
        optimize_design(design, [tasks[0], lengths[1]])


def test_a_design_refuses_an_objective_it_does_not_take_naming_those_it_does(monkeypatch):
    from optimizer.design import Design
    from optimizer.objectives.capability import Capability
    from problems.optimization import solo12_friction_problem

    monkeypatch.setattr(Capability, "designs", False)
    problem = solo12_friction_problem()
    design = Design(problem.robot, {"mass(base_link)": (1.0, 2.0)})
    with pytest.raises(DesignError, match=r"takes the objectives \['length', 'projection', "):
        optimize_design(design, [problem])


@pytest.mark.slow
def test_solo12_legs_designed_for_the_com_capability_over_three_stances():
    """Issue 29's first new case: thigh and shank lengths, the four legs alike (tie budgets).

    The CoM's capability along z (μ = 0.5, the feet held where each stance puts them, the CoM
    kept there), worst over three stances; verified on a rebuilt model, better than the nominal
    legs and at least the best of a 4 × 4 grid sweep of the same tasks.
    """
    import pinocchio as pin

    from optimizer.design import Budget, Design
    from problems.optimization import SOLO12_STANDING, solo12_friction_problem

    legs = ("FL", "FR", "HL", "HR")
    thighs = [f"length({leg}_KFE, stretch)" for leg in legs]
    shanks = [f"length({leg}_FOOT, stretch)" for leg in legs]
    base = solo12_friction_problem(0.5, (0.0, 0.0, 1.0))
    model = base.robot.model

    def stance(hfe, kfe):
        q = SOLO12_STANDING.copy()
        q[7:] = np.tile([0.0, hfe, kfe], 4)
        data = model.createData()
        pin.centerOfMass(model, data, q)
        return base.start_from(q).hold_contacts().reach(data.com[0].copy())

    tasks = [stance(0.8, -1.6), stance(0.6, -1.2), stance(1.0, -2.0)]
    ties = [Budget((a, b), equal=0.0, weights=(1.0, -1.0))
            for group in (thighs, shanks) for a, b in itertools.pairwise(group)]  # fmt: skip
    design = Design(base.robot, {n: (0.12, 0.22) for n in thighs + shanks}, budgets=ties)
    result = optimize_design(design, tasks, starts=4, verify_starts=2)
    assert result.success, result.rejections
    assert result.value > result.nominal_value
    np.testing.assert_allclose(result.p[:4], result.p[0], atol=1e-9)  # the legs alike
    np.testing.assert_allclose(result.p[4:], result.p[4], atol=1e-9)
    grid = np.linspace(0.12, 0.22, 4)
    points = np.array([[a] * 4 + [b] * 4 for a in grid for b in grid])
    _, best_value = design_sweep(design, tasks, points, workers=2).best()
    assert result.value >= best_value - 1e-9
