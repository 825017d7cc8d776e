"""The paper's examples.

Example I (Fig 5, Tables 1–2) and Example II (Fig 6, Table 3) on the planar RRR robot, and Figs 1–3
on the planar quadruped.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from optimizer import (
    AccelerationBounds,
    TorqueBounds,
    acceleration_polytope,
    ellipsoid,
    identity_weighting,
    minimum_torques,
    state,
    torque_and_acceleration_region,
)
from optimizer.viz.plotting import (
    convex_intersection,
    draw_direction,
    draw_ellipse,
    draw_region,
    draw_robot,
)

from .example1 import RECOVERED
from .friction_figure import figure_friction
from .robots import FIG1_CONFIGURATIONS, planar_quadruped, planar_rrr, quadruped_configuration

#: Example II: the task (tip position, direction 60°) and the optima of Table 3.
EXAMPLE2_POSITION = (0.5, 1.5)
EXAMPLE2_DIRECTION = (np.cos(np.pi / 3), np.sin(np.pi / 3))
TABLE3_CONFIGURATIONS = {
    "top": (0.027659, 1.190008, 1.360542),  # maximises d2 (bounded joint accelerations)
    "bottom": (2.325626, -0.963109, -np.pi / 2),  # maximises d1 (bounded joint torques)
}

#: Example I (Fig 5, Tables 1–2): the six configurations recovered from the published tables
#: (see :mod:`problems.example1`).
FIG5_CONFIGURATIONS = tuple(q for q, _ in RECOVERED)
FIG5_DIRECTIONS_DEG = (0.0, 45.0, 90.0)


def _unit(deg: float) -> np.ndarray:
    return np.array([np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))])


def configuration_metrics(q, direction) -> dict[str, float]:
    """d1, d2, ‖τ‖, ‖τ‖_M⁻¹ and q̈ of the minimum torques at a planar-RRR configuration."""
    robot = planar_rrr()
    s = state(robot, robot.point("tip", "xy"), q)
    plain = minimum_torques(s, direction, identity_weighting(robot))
    gauss = minimum_torques(s, direction, AccelerationBounds())
    return {
        "d1": ellipsoid(s, TorqueBounds()).length(direction),
        "d2": ellipsoid(s, AccelerationBounds()).length(direction),
        "tau": plain.norm,
        "tau_Minv": gauss.norm,
        "qdd": plain.joint_accelerations,
    }


def table3() -> dict[str, dict[str, float]]:
    """Table 3 at the two configurations of Fig 6."""
    return {
        k: configuration_metrics(q, EXAMPLE2_DIRECTION) for k, q in TABLE3_CONFIGURATIONS.items()
    }


def tables12() -> list[dict[str, float]]:
    """Tables 1 and 2 for the six Fig-5 configurations and the three directions."""
    rows = []
    for plot, q in enumerate(FIG5_CONFIGURATIONS, start=1):
        for deg in FIG5_DIRECTIONS_DEG:
            m = configuration_metrics(q, _unit(deg))
            rows.append({"plot": plot, "direction_deg": deg, **m})
    return rows


def _quadruped_panel(ax, robot, q, colored: bool, intersect: bool) -> None:
    point = robot.point("middle", "xy")
    s = state(robot, point, q)
    black = ellipsoid(s, TorqueBounds())
    Jp = s.mapping.Jp.full()
    poly = acceleration_polytope(Jp, robot.torque_limits, black.center)
    draw_region(ax, poly.vertices, color="0.8", zorder=0)
    draw_ellipse(ax, black, color="k", lw=1.2)
    if colored:
        for c, color in zip((3, 2, 1), ("red", "gold", "royalblue"), strict=True):
            weighting = AccelerationBounds(norm=c)
            e = ellipsoid(s, weighting)
            region = torque_and_acceleration_region(
                Jp,
                robot.torque_limits,
                s.mapping.Jq.full(),
                s.quantities.M.full(),
                norm=c,
                directions=120,
            )
            if intersect:  # Fig 3: the approximation (filled) against the exact region (dashed)
                inside = convex_intersection(e.boundary(120)[:-1], black.boundary(120)[:-1])
                if inside.size:
                    draw_region(ax, inside, color=color, alpha=0.35, zorder=1)
                    ax.plot(*np.vstack([inside, inside[:1]]).T, color=color, lw=1.0, zorder=2)
                ax.plot(*np.vstack([region, region[:1]]).T, color=color, lw=1.1, ls="--", zorder=3)
            else:  # Fig 2: the exact region (filled) and the whole colored ellipse
                draw_region(ax, region, color=color, alpha=0.45, zorder=1)
                draw_ellipse(ax, e, color=color, lw=1.0)
    inset = ax.inset_axes([0.0, 0.0, 0.36, 0.36])
    draw_robot(inset, robot, q, marker="middle")
    inset.margins(0.25)
    inset.axis("off")


ACCELERATION_AXES = ("p̈x (m/s²)", "p̈y (m/s²)")
BLACK = "bounded torques, eq 18"
GRAY = "bounded accelerations, Wq = M (eq 27)"


def _legend(fig, entries) -> None:
    """A figure legend of ``(label, color, kind)`` entries (kind ``"line"`` or ``"patch"``)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Line2D([], [], color=color, lw=1.5, ls="--" if kind == "dashed" else "-", label=label)
        if kind in ("line", "dashed")
        else Patch(color=color, alpha=0.6, label=label)
        for label, color, kind in entries
    ]
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)


def _acceleration_axes(axes) -> None:
    for ax in np.atleast_1d(axes).ravel():
        ax.set_xlabel(ACCELERATION_AXES[0], fontsize=8)
        ax.set_ylabel(ACCELERATION_AXES[1], fontsize=8)
        ax.label_outer()


def figure_quadruped(path, colored: bool = False, intersect: bool = False) -> pathlib.Path:
    """Fig 1 (``colored=False``), Fig 2 (``colored=True``) or Fig 3 (``intersect=True``)."""
    robot = planar_quadruped()
    fig, axes = plt.subplots(3, 2, figsize=(7, 9.6), sharex=True, sharey=True)
    for ax, (hip, knee, knees) in zip(axes.ravel(), FIG1_CONFIGURATIONS, strict=True):
        _quadruped_panel(ax, robot, quadruped_configuration(hip, knee, knees), colored, intersect)
        ax.set_title(f"hip {hip:.0f}°, knee {knee:.0f}°", fontsize=9)
        ax.set_aspect("equal")
    _acceleration_axes(axes)
    entries = [(BLACK, "k", "line"), ("feasible under the torque limits", "0.8", "patch")]
    if colored:
        for c, color in zip((1, 2, 3), ("royalblue", "gold", "red"), strict=True):
            entries.append((f"Wq = M/c², c = {c}", color, "patch"))
        if intersect:  # what Fig 3 shows against Fig 2
            entries.append(("filled: colored ellipse ∩ black ellipse", "0.45", "patch"))
            entries.append(("dashed: the exact feasible region", "0.2", "dashed"))
        else:
            entries.append(("filled: the exact feasible region", "0.45", "patch"))
    _legend(fig, entries)
    fig.subplots_adjust(bottom=0.12)
    return _save(fig, path, legend=True)


def figure5(path) -> pathlib.Path:
    """Fig 5: black (eq 18) and gray (Wq = M) ellipses of the RRR tip in six configurations."""
    robot = planar_rrr()
    fig, axes = plt.subplots(3, 2, figsize=(7, 9), sharex=True, sharey=True)
    for i, (ax, q) in enumerate(zip(axes.ravel(), FIG5_CONFIGURATIONS, strict=True)):
        s = state(robot, robot.point("tip", "xy"), q)
        draw_ellipse(ax, ellipsoid(s, TorqueBounds()), color="k", lw=1.5)
        draw_ellipse(ax, ellipsoid(s, AccelerationBounds()), color="0.55", lw=1.5)
        for deg in FIG5_DIRECTIONS_DEG:
            draw_direction(ax, (0, 0), _unit(deg), 2.5, color="tab:blue")
        ax.set_title(f"plot #{i + 1}", fontsize=9)
        ax.set_xlim(-5, 5)
        ax.set_ylim(-5, 5)
        ax.set_aspect("equal")
        inset = ax.inset_axes([0.0, 0.0, 0.36, 0.36])
        draw_robot(inset, robot, q, marker="tip")
        inset.margins(0.25)
        inset.axis("off")
    _acceleration_axes(axes)
    _legend(fig, [(BLACK, "k", "line"), (GRAY, "0.55", "line"),
                  ("desired directions 0°, 45°, 90°", "tab:blue", "line")])  # fmt: skip
    return _save(fig, path, legend=True)


def figure6(path) -> pathlib.Path:
    """Fig 6: the two optimal configurations of Example II and their ellipses."""
    robot = planar_rrr()
    fig, axes = plt.subplots(2, 2, figsize=(7, 7))
    for row, key in enumerate(("top", "bottom")):
        q = TABLE3_CONFIGURATIONS[key]
        s = state(robot, robot.point("tip", "xy"), q)
        ax = axes[row, 0]
        draw_ellipse(ax, ellipsoid(s, TorqueBounds()), color="k", lw=1.5)
        draw_ellipse(ax, ellipsoid(s, AccelerationBounds()), color="0.55", lw=1.5)
        draw_direction(ax, (0, 0), EXAMPLE2_DIRECTION, 2.0, color="tab:blue")
        ax.set_xlim(-3.5, 3.5)
        ax.set_ylim(-3.5, 3.5)
        ax.set_aspect("equal")
        ax.set_title(f"{key}: maximises d{1 if key == 'bottom' else 2}", fontsize=9)
        ax.set_xlabel(ACCELERATION_AXES[0], fontsize=8)
        ax.set_ylabel(ACCELERATION_AXES[1], fontsize=8)
        arm = axes[row, 1]
        draw_robot(arm, robot, q, marker="tip")
        arm.plot(*EXAMPLE2_POSITION, "r+", ms=10)
        arm.set_aspect("equal")
        arm.set_xlabel("x (m)", fontsize=8)
        arm.set_ylabel("y (m)", fontsize=8)
        arm.set_title("configuration (tip held at (0.5, 1.5))", fontsize=9)
    _legend(fig, [(BLACK, "k", "line"), (GRAY, "0.55", "line"),
                  ("desired direction 60°", "tab:blue", "line")])  # fmt: skip
    return _save(fig, path, legend=True)


def _save(fig, path, legend: bool = False) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0, 0.05, 1, 1) if legend else None)
    fig.savefig(path, dpi=200)
    plt.close(fig)
    return path


def reproduce_figures(folder, suffix: str = "png") -> list[pathlib.Path]:
    """Figs 1, 2, 3, 5 and 6 in ``folder``, and Fig 1 with friction cones (an extension).

    As PNG (200 dpi) or ``suffix`` ``"svg"``.
    """
    folder = pathlib.Path(folder)
    return [
        figure_quadruped(folder / f"fig1.{suffix}"),
        figure_quadruped(folder / f"fig2.{suffix}", colored=True),
        figure_quadruped(folder / f"fig3.{suffix}", colored=True, intersect=True),
        figure5(folder / f"fig5.{suffix}"),
        figure6(folder / f"fig6.{suffix}"),
        figure_friction(folder / f"fig1_friction.{suffix}"),
    ]
