"""The pictures (issue 17, item 4).

A path's picture shows the path, the planar picture its polytope and d, at 200 dpi, and the 3-D
polytope's edges come without facet diagonals.
"""

import json

import numpy as np
import pytest
from helpers import run
from matplotlib.image import imread
from scipy.spatial import ConvexHull

from optimizer.viz.pictures import DPI
from optimizer.viz.plotting import facet_edges


def test_a_cube_has_twelve_edges_not_its_facet_diagonals():
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    triangles = ConvexHull(cube).simplices  # 12 triangles, 6 of their edges facet diagonals
    edges = facet_edges(cube, triangles)
    assert len(edges) == 12
    assert all(np.sum(np.abs(cube[i] - cube[j])) == 1 for i, j in edges)  # one coordinate apart


def test_a_path_picture_shows_the_path_and_d_along_it(capsys, tmp_path):
    """``view --result track.json --png`` was byte-identical to the optimize picture."""
    _, path, _ = run(capsys, "track", "example2_d1", "--end", 0.9, 1.2, "--steps", 10, "--quiet")
    _, best, _ = run(capsys, "optimize", "example2_d1", "--quiet")
    (tmp_path / "track.json").write_text(path)
    (tmp_path / "best.json").write_text(best)
    pictures = {}
    for name in ("track", "best"):
        out = tmp_path / f"{name}.png"
        code, _, err = run(capsys, "view", "example2_d1", "--result", tmp_path / f"{name}.json",
                           "--png", out, "--quiet")  # fmt: skip
        assert code == 0, err
        pictures[name] = imread(out)[:, :, :3]
    assert pictures["track"].shape != pictures["best"].shape  # a different picture
    assert pictures["track"].shape[:2] == (4.5 * DPI, 10 * DPI)
    image = pictures["track"]
    red = (image[..., 0] > 0.75) & (image[..., 1] < 0.3) & (image[..., 2] < 0.3)  # the path
    assert red[:, : image.shape[1] // 2].mean() > 1e-4
    blue = (image[..., 2] > 0.6) & (image[..., 0] < 0.3)  # d along the path, on the right
    assert blue[:, image.shape[1] // 2 :].mean() > 1e-4
    assert len(json.loads(path)) == 10


def test_the_planar_picture_draws_the_exact_polytope_at_200_dpi(capsys, tmp_path):
    out = tmp_path / "best.png"
    code, _, err = run(capsys, "optimize", "example2_d1", "--png", out, "--quiet")
    assert code == 0, err
    image = imread(out)[:, :, :3]
    assert image.shape[:2] == (9 * DPI, 9 * DPI)
    left = image[: image.shape[0] // 2, : image.shape[1] // 2]  # the acceleration panel
    edge = (np.abs(left - [0.122, 0.467, 0.706]) < 0.08).all(axis=2)  # the polytope's outline
    orange = (left[..., 0] > 0.9) & (np.abs(left[..., 1] - 0.5) < 0.1) & (left[..., 2] < 0.2)
    assert edge.mean() > 1e-4 and orange.mean() > 1e-4


@pytest.mark.slow  # figures at 200 dpi, a subprocess or a large robot
def test_fig_3_shows_something_else_than_fig_2(tmp_path):
    """Fig 3 was nearly indistinguishable from Fig 2 (0.6 % of the pixels differed).

    Fig 3 fills each colored ellipse's intersection with the black one and draws the exact region
    dashed; Fig 2 fills the exact region and draws the whole ellipse.
    """
    import problems.paper as paper

    fig2 = imread(paper.figure_quadruped(tmp_path / "fig2.png", colored=True))[..., :3]
    fig3 = imread(paper.figure_quadruped(tmp_path / "fig3.png", colored=True, intersect=True))
    differing = (np.abs(fig2 - fig3[..., :3]).max(axis=2) > 0.1).mean()
    assert differing > 0.03


def test_the_command_line_s_defaults_are_the_library_s():
    import inspect

    from optimizer import optimize_configuration, track
    from optimizer.app.cli import parser

    commands = parser()._subparsers._group_actions[0].choices
    for name, function in (("optimize", optimize_configuration), ("track", track)):
        default = inspect.signature(function).parameters["starts"].default
        assert commands[name].get_default("starts") == default, name
