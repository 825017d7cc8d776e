"""The paper's figures and the reproduction report, and the recovered Fig-5 configurations."""

import numpy as np
import pytest

import problems.paper as paper


@pytest.mark.slow  # an IPOPT fit from a grid of starts for each of six plots
def test_fig5_configurations_are_recovered_from_the_tables():
    """The fit over each plot's 12 published numbers finds the stored configuration again.

    Within the tables' rounding (rms ≤ 1 %, every cell within 2 %); the identities of Tables 1–2
    hold: d1 ‖τ‖ = √3 τmax and d2 ‖τ‖_M⁻¹ = 1; and the paper's contrast (§5.1) holds: in each row
    the odd plot is longer along the row's direction than the even one, for both ellipses.
    """
    from problems.example1 import RECOVERED, fit

    for plot, (q, rms) in enumerate(RECOVERED, start=1):
        best, found = fit(plot, grid=6)[0]
        np.testing.assert_allclose(best, q, atol=1e-5)
        assert found == pytest.approx(rms, abs=1e-5) and found <= 0.01
    rows = paper.tables12()
    assert len(rows) == 18
    from problems.report import cells, worst

    table12 = [c for c in cells() if c["table"] in "12"]
    assert max(abs(c["relative"]) for c in table12) <= 0.02
    assert worst(cells())["table"] in "12"
    by = {(r["plot"], r["direction_deg"]): r for r in rows}
    for row, deg in enumerate(paper.FIG5_DIRECTIONS_DEG):
        odd, even = by[(2 * row + 1, deg)], by[(2 * row + 2, deg)]
        assert odd["d1"] > even["d1"] and odd["d2"] > even["d2"]
        assert odd["tau"] < even["tau"] and odd["tau_Minv"] < even["tau_Minv"]
    for r in rows:
        assert r["d1"] * r["tau"] == pytest.approx(np.sqrt(3) * 0.5, rel=1e-9)
        assert r["d2"] * r["tau_Minv"] == pytest.approx(1.0, rel=1e-9)


def test_table3_function():
    table = paper.table3()
    assert table["bottom"]["d1"] == pytest.approx(3.1755, abs=5e-4)
    assert table["top"]["d2"] == pytest.approx(1.7778, abs=5e-4)
    assert table["bottom"]["d1"] > table["top"]["d1"]
    assert table["top"]["d2"] > table["bottom"]["d2"]


@pytest.mark.slow  # figures at 200 dpi, a subprocess or a large robot
def test_figures_are_written(tmp_path):
    paths = paper.reproduce_figures(tmp_path)
    names = ["fig1.png", "fig2.png", "fig3.png", "fig5.png", "fig6.png", "fig1_friction.png"]
    assert [p.name for p in paths] == names
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size > 20_000


def test_friction_figure_nests_its_polytopes_and_is_drawn(tmp_path):
    """The extension of Fig 1: μ = 1.0 ⊃ 0.6 ⊃ 0.3 inside the bilateral region, for each panel."""
    from optimizer import Contact, acceleration_polytope, feasible_accelerations, state
    from problems import FIG1_CONFIGURATIONS, planar_quadruped, quadruped_configuration
    from problems.friction_figure import FRICTION_COEFFICIENTS, figure_friction

    robot = planar_quadruped()
    for hip, knee, knees in FIG1_CONFIGURATIONS:
        q = quadruped_configuration(hip, knee, knees)
        s = state(robot, robot.point("middle", "xy"), q)
        outer = acceleration_polytope(s.mapping.Jp.full(), robot.torque_limits)
        for mu in FRICTION_COEFFICIENTS:
            feet = [Contact.planar(f"foot_{side}", mu=mu) for side in ("left", "right")]
            r = robot.with_contacts(feet)
            P = feasible_accelerations(state(r, r.point("middle", "xy"), q))
            assert P.status == "exact" and outer.contains(P.vertices).all()
            outer = P
    path = figure_friction(tmp_path / "fig1_friction.svg")
    text = path.read_text()
    assert "μ = 0.3" in text or "0.3" in text
