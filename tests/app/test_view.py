"""dynmanip view.

The scene's geometry, and the page in headless Chromium (optimizer.app.view, optimizer.viz.scene).
"""

import json
import subprocess
import sys
import time

import numpy as np
import pytest
from browser import Browser, free_port
from matplotlib.image import imread

from optimizer.viz.scene import build_scene
from problems.optimization import PANDA_READY, example2, panda_problem

NODES = ("dynmanip-robot", "dynmanip-ellipsoid", "dynmanip-polytope", "dynmanip-direction",
         "dynmanip-grid", "dynmanip-world", "dynmanip-point")  # fmt: skip


DYNMANIP = [sys.executable, "-m", "optimizer.app.cli"]


def _start_view(*args):
    """``dynmanip view ARGS`` on a free loopback port, once it says where it listens."""
    port = free_port()
    process = subprocess.Popen(
        [*DYNMANIP, "view", *args, "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 120
    for line in process.stderr:
        if "dynmanip view: http://" in line:
            return process, f"http://127.0.0.1:{port}"
        if time.time() > deadline:
            break
    process.kill()
    raise AssertionError(f"the view did not start (exit {process.wait()})")


def _pixels(path):
    """The 3-D canvas part of a screenshot (right of the browser's notice, left of the panel)."""
    image = imread(path)[:, :, :3]
    return image[:, 320:840]


def _drawn(pixels):
    """The fraction of the canvas drawn (not the white background), and its orange pixels."""
    drawn = np.any(pixels < 0.92, axis=2).mean()
    orange = (pixels[..., 0] > 0.8) & (pixels[..., 1] > 0.45) & (pixels[..., 1] < 0.8)
    return drawn, orange & (pixels[..., 2] < 0.6)


@pytest.mark.slow
def test_the_view_in_a_real_browser(tmp_path):
    process, url = _start_view("panda")
    try:
        with Browser() as browser:
            browser.open(url)
            text = browser.wait_for_text(NODES)
            for node in NODES:
                assert node in text, f"the browser's scene tree has no {node}"
            assert "d along the arrow" in text and "m/s²" in text and "scale: 1 m drawn" in text
            # Software WebGL draws the meshes in its own time (slower on a loaded machine): take
            # screenshots until the ellipsoid shows, for up to 30 s.
            shot = tmp_path / "view.png"
            deadline = time.time() + 30
            while True:
                time.sleep(1)
                browser.screenshot(shot)
                drawn, orange = _drawn(_pixels(shot))
                if orange.mean() > 0.002 or time.time() > deadline:
                    break
    finally:
        process.terminate()
        process.wait(10)
    print(f"screenshot: {shot}")
    assert drawn > 0.01, f"the scene looks blank ({drawn:.2%} of the canvas drawn)"
    assert orange.mean() > 0.002, "no ellipsoid (orange) in the screenshot"


@pytest.mark.slow
def test_a_tracked_path_steps_with_the_slider(tmp_path):
    path = tmp_path / "path.json"
    track = subprocess.run(
        [*DYNMANIP, "track", "example2_d1", "--end", "0.6", "1.3", "--steps", "4"],
        capture_output=True,
        text=True,
        check=True,
    )
    path.write_text(track.stdout)
    steps = json.loads(track.stdout)
    process, url = _start_view("example2_d1", "--result", str(path))
    try:
        with Browser() as browser:
            browser.open(url)
            text = browser.wait_for_text([*NODES, "step 1 of 4"])
            assert all(node in text for node in NODES) and "step 1 of 4" in text
            assert browser.evaluate("document.querySelectorAll('[role=slider]').length") >= 1
            browser.evaluate("document.querySelector('[role=slider]').focus()")
            for kind in ("keyDown", "keyUp"):
                browser.call(
                    "Input.dispatchKeyEvent",
                    type=kind,
                    key="ArrowRight",
                    code="ArrowRight",
                    windowsVirtualKeyCode=39,
                )
            text = browser.wait_for_text(["step 2 of 4"], timeout=20)
            assert "step 2 of 4" in text  # the server redrew the scene at the path's next step
    finally:
        process.terminate()
        process.wait(10)
    assert len(steps) == 4 and all(s["q"] is not None for s in steps)


def test_the_scene_geometry():
    """The drawn ellipsoid is eq 31's at the point, scaled; the arrow ends on it (length d)."""
    problem = panda_problem()
    u = np.array([0.0, 0.0, 1.0])
    scene = build_scene(problem.robot, problem.point, PANDA_READY, problem.weighting, u)
    from optimizer import dynamic_manipulability

    e = dynamic_manipulability(problem.robot, problem.point, PANDA_READY)
    local = (scene.ellipsoid_vertices - scene.point) / scene.scale - e.center
    quadric = np.einsum("ij,jk,ik->i", local, np.linalg.inv(e.A), local)
    np.testing.assert_allclose(quadric, 1.0, rtol=1e-9)
    tip = (scene.arrow[1] - scene.point) / scene.scale - e.center
    np.testing.assert_allclose(tip, e.length(u) * u, atol=1e-9 * e.length(u))
    assert scene.length == pytest.approx(e.length(u), rel=1e-12)
    assert np.max(np.abs(scene.ellipsoid_vertices - scene.point)) < 1.0  # a visible size
    polytope = (scene.polytope_vertices - scene.point) / scene.scale
    assert e.contains(polytope, tolerance=1e-9).all()  # eq 18's ellipsoid holds the polytope
    planar = example2("d1")
    flat = build_scene(planar.robot, planar.point, [2.3, -0.9, -1.5], planar.weighting, [1, 0])
    assert np.all(flat.ellipsoid_vertices[:, 2] == 0) and flat.segments.shape == (3, 2, 3)


@pytest.mark.slow
def test_a_configuration_from_flags_without_a_direction(tmp_path):
    """--robot/--point/--q: the robot at q with its ellipsoid, no arrow (no direction given)."""
    out = tmp_path / "ur5.png"
    q = ["0.3", "-1.2", "1.4", "-0.4", "1.2", "0.0"]
    done = subprocess.run(
        [*DYNMANIP, "view", "--robot", "ur5", "--point", "tool0", "--q", *q, "--png", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:4] == b"\x89PNG"
    from problems import ur5

    robot = ur5()
    scene = build_scene(robot, robot.point("tool0"), [float(x) for x in q])
    assert scene.arrow is None and scene.length is None


def test_spatial_png_is_a_3d_picture(tmp_path):
    out = tmp_path / "panda.png"
    done = subprocess.run([*DYNMANIP, "view", "panda", "--png", str(out)], capture_output=True)
    assert done.returncode == 0, done.stderr
    image = imread(out)[:, :, :3]
    orange = (image[..., 0] > 0.8) & (image[..., 1] > 0.5) & (image[..., 2] < 0.6)
    assert orange.mean() > 0.005  # the ellipsoid's surface is drawn


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["panda", "--host", "0.0.0.0"], "--host"),
        (["panda", "--result", "missing.json"], "--result"),
        (["panda", "--png", "out.txt"], "--png"),
        (["panda", "--q", *["0"] * 7, "--result", "r.json"], "--q and --result"),
        (["panda", "--q", "0", "0"], "--q"),
    ],
)
def test_bad_view_input(args, message, tmp_path):
    done = subprocess.run(
        [*DYNMANIP, "view", *args], capture_output=True, text=True, cwd=tmp_path, timeout=120
    )
    assert done.returncode == 1 and message in done.stderr, done.stderr


@pytest.mark.slow
def test_a_result_that_is_not_a_result(tmp_path):
    bad = tmp_path / "bad.json"
    for content in ('{"value": 1}', "[]", "not json", '{"q": [1, 2]}'):
        bad.write_text(content)
        done = subprocess.run(
            [*DYNMANIP, "view", "panda", "--result", str(bad)], capture_output=True, text=True
        )
        assert done.returncode == 1 and "--result" in done.stderr, (content, done.stderr)


def test_meshes_only_for_example_robot_data_models():
    """The view shows example-robot-data's meshes only for that very model.

    A URDF that merely shares its name (here Panda with one mass changed) gets the skeleton.
    """
    from optimizer import Robot
    from optimizer.model.loader import visual_model_of
    from problems import load_robot, planar_rrr

    panda = load_robot("panda")
    visual = visual_model_of(panda)
    assert visual is not None and visual.ngeoms > 0
    changed = panda.model.copy()
    changed.inertias[3].mass += 1.0
    assert visual_model_of(Robot(changed, name="panda")) is None
    assert visual_model_of(planar_rrr()) is None


def test_the_view_s_grid_frames_camera_arrow_and_robot_toggle():
    """Issue 17: the scene's ground, frames, face-on camera, short arrow and robot toggle.

    There was no ground and no frame, a planar robot was seen obliquely, a short arrow was
    invisible and an ellipsoid inside the robot hidden.
    """
    from optimizer.app.view import GRID, MIN_ARROW, POINT, ROBOT, WORLD, View, frames_of

    problem = example2("d1")
    q = [2.3, -0.9, -1.5]
    e = __import__("optimizer").dynamic_manipulability(problem.robot, problem.point, q)
    short = e.axes[:, -1]  # the minor axis: d there is the smallest radius
    frames = frames_of(problem.robot, problem.point, [q, q], problem.weighting, short)
    view = View(problem.robot, frames, port=free_port())
    try:
        assert view.grid.name == GRID and view.world.name == WORLD
        assert view.grid.position[2] < 0  # under (behind) the robot's plane
        names = {h.name: h for h in view._handles}
        assert POINT in names and np.allclose(names[POINT].position, frames[0].point)
        camera = view.server.initial_camera
        assert np.allclose(np.asarray(camera.position)[:2], np.asarray(camera.look_at)[:2])
        assert tuple(camera.up) == (0.0, 1.0, 0.0)  # face-on, y up: the robot's own plane
        scene = frames[0]
        largest = scene.radii.max() * scene.scale
        drawn = np.linalg.norm(scene.arrow[1] - scene.arrow[0])
        assert drawn < MIN_ARROW * largest  # too short to see: drawn longer, and labelled
        assert "d = " in names["/dynmanip-direction/label"].text
        view._show_robot(False)
        assert all(not h.visible for h in view._handles if h.name.startswith(ROBOT))
        view._show_robot(True)
        assert all(h.visible for h in view._handles if h.name.startswith(ROBOT))
    finally:
        view.server.stop()


def test_the_view_switches_between_the_families():
    """Issue 30: a dropdown shows the velocity or the force ellipsoid and polytope instead."""
    from optimizer import velocity_ellipsoid
    from optimizer.app.view import ELLIPSOID, POLYTOPE, View, frames_of
    from optimizer.objectives.oracle import numeric_quantities

    problem = example2("d1")
    q = np.array([2.3, -0.9, -1.5])
    frames = frames_of(problem.robot, problem.point, [q], problem.weighting, [0.5, 0.8660254])
    scene = frames[0]
    assert set(scene.families) == {"velocity", "force"}
    velocity = scene.families["velocity"]
    J = numeric_quantities(problem, q)[0].J.full()
    expected = velocity_ellipsoid(J, np.ones(3))  # the RRR's model gives no velocity limits
    np.testing.assert_allclose(velocity.radii, expected.radii, rtol=1e-12)
    drawn = (velocity.ellipsoid_vertices - scene.point)[:, :2] / velocity.scale
    assert np.all(expected.contains(drawn, 1e-9))  # on the ellipse, at its own scale
    assert velocity.unit == "m/s" and scene.families["force"].unit == "N"
    view = View(problem.robot, frames, port=free_port())
    try:
        meshes = {h.name: h for h in view._handles}
        assert np.allclose(meshes[ELLIPSOID].vertices, scene.ellipsoid_vertices)
        for family in ("velocity", "force"):
            view.show_family(family)
            meshes = {h.name: h for h in view._handles}
            shown = scene.families[family]
            assert np.allclose(meshes[ELLIPSOID].vertices, shown.ellipsoid_vertices)
            assert np.allclose(meshes[POLYTOPE].vertices, shown.polytope_vertices)
            assert f"{family}s:" in view._text.content and shown.unit in view._text.content
            assert "/dynmanip-direction/shaft" not in meshes  # the arrow is the acceleration's
    finally:
        view.server.stop()
