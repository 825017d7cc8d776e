"""``dynmanip view``.

A 3-D scene in the browser (viser), for a problem's reference, a result or a tracked path.

The scene holds the robot (its meshes when the robot comes with a visual model, else its
skeleton) under ``/dynmanip-robot``, the ellipsoid (``/dynmanip-ellipsoid``), the exact polytope
(``/dynmanip-polytope``) and the direction arrow (``/dynmanip-direction``), from
:func:`~optimizer.viz.scene.build_scene`, over a ground grid (``/dynmanip-grid``) with the world
frame (``/dynmanip-world``) and the point of interest's frame (``/dynmanip-point``). The camera
frames the robot and the ellipsoid; a planar robot is seen face-on in its plane. An arrow shorter
than :data:`MIN_ARROW` of the largest radius is drawn at that length and labelled with d. The side
panel gives the scale and the metrics, a toggle hides the robot (an ellipsoid inside a torso), and
a slider steps through a path (step 1 … n, as the panel says). viser is an optional extra:
``pip install 'dynmanip[view]'``.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Sequence

import numpy as np

from ..exceptions import DynmanipError
from ..viz.scene import Scene, build_scene

ROBOT, ELLIPSOID, POLYTOPE, DIRECTION = (
    "/dynmanip-robot",
    "/dynmanip-ellipsoid",
    "/dynmanip-polytope",
    "/dynmanip-direction",
)
GRID, WORLD, POINT = "/dynmanip-grid", "/dynmanip-world", "/dynmanip-point"
#: The family the view shows first (the paper's); the others are a scene's ``families``.
ACCELERATION = "acceleration"
#: The arrow is drawn at least this fraction of the ellipsoid's largest drawn radius long (with a
#: label giving its true length), so a small d next to a large radius stays visible.
MIN_ARROW = 0.25


def _viser():
    try:
        import viser
    except ImportError:
        raise DynmanipError(
            "view: the browser view needs viser: pip install 'dynmanip[view]'"
        ) from None
    return viser


def _cone(start: np.ndarray, end: np.ndarray, radius: float, sides: int = 16):
    """A cone mesh from a base circle at ``start`` to its apex at ``end``."""
    axis = end - start
    length = np.linalg.norm(axis)
    w = axis / length
    helper = np.eye(3)[np.argmin(np.abs(w))]
    a = np.cross(w, helper)
    a /= np.linalg.norm(a)
    b = np.cross(w, a)
    angles = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = start + radius * (np.outer(np.cos(angles), a) + np.outer(np.sin(angles), b))
    vertices = np.vstack([ring, end, start])
    faces = [(i, (i + 1) % sides, sides) for i in range(sides)]
    faces += [((i + 1) % sides, i, sides + 1) for i in range(sides)]
    return vertices, np.array(faces)


class View:
    """A viser server showing a sequence of :class:`Scene` s (one per path step)."""

    def __init__(self, robot, frames: Sequence[Scene], visual_model=None, host="127.0.0.1",
                 port: int = 8080, title: str = "dynmanip") -> None:  # fmt: skip
        viser = _viser()
        self.robot, self.frames = robot, list(frames)
        with contextlib.redirect_stdout(sys.stderr):  # viser's banner: standard output stays clean
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.gui.configure_theme(titlebar_content=None, control_layout="fixed")
        self._handles: list = []
        self._visualizer = None
        if visual_model is not None:
            import pinocchio as pin
            from pinocchio.visualize import ViserVisualizer

            self._visualizer = ViserVisualizer(robot.model, pin.GeometryModel(), visual_model)
            self._visualizer.initViewer(viewer=self.server)
            self._visualizer.loadViewerModel(rootNodeName=ROBOT)
        points = np.vstack(
            [np.vstack([f.segments.reshape(-1, 3), f.ellipsoid_vertices]) for f in frames]
        )
        low, high = points.min(axis=0), points.max(axis=0)
        middle, size = (low + high) / 2, max(np.linalg.norm(high - low), 0.2)
        camera = self.server.initial_camera
        camera.look_at = tuple(middle)
        flat = np.flatnonzero(high - low < 1e-9)  # a planar robot: seen face-on in its plane
        if flat.size:
            normal = np.eye(3)[flat[0]]
            camera.up = (0.0, 1.0, 0.0) if flat[0] == 2 else (0.0, 0.0, 1.0)
            camera.position = tuple(middle + 1.6 * size * normal)
        else:
            camera.position = tuple(middle + size * np.array([0.9, -1.3, 0.6]))
        extent = float(max(high[:2].max() - low[:2].min(), 1.0))
        ground = (0.0, 0.0, float(min(low[2], 0.0)) - 0.02 * extent)  # under the robot, or behind
        # a planar one
        self.grid = self.server.scene.add_grid(
            GRID, width=2 * extent, height=2 * extent, cell_size=0.1, position=ground
        )
        self.world = self.server.scene.add_frame(
            WORLD, axes_length=0.2 * extent, axes_radius=0.005 * extent
        )
        self._text = self.server.gui.add_markdown(title)
        shown = self.server.gui.add_checkbox("show the robot", initial_value=True)
        shown.on_update(lambda event: self._show_robot(bool(event.target.value)))
        if len(self.frames) > 1:
            slider = self.server.gui.add_slider(
                "step", min=1, max=len(self.frames), step=1, initial_value=1
            )
            slider.on_update(lambda event: self.show(int(event.target.value) - 1))
        self.family, self._index = ACCELERATION, 0
        names = sorted({name for f in self.frames for name in f.families})
        if names:
            choice = self.server.gui.add_dropdown("family", (ACCELERATION, *names),
                                                  initial_value=ACCELERATION)  # fmt: skip
            choice.on_update(lambda event: self.show_family(str(event.target.value)))
        self._robot_shown = True
        self.show(0)

    def show_family(self, family: str) -> None:
        """Draw the ellipsoid and polytope of ``family`` (accelerations, velocities or forces)."""
        self.family = family
        self.show(self._index)

    def _show_robot(self, visible: bool) -> None:
        """Show or hide the robot (its meshes or skeleton), to see an ellipsoid inside it."""
        self._robot_shown = visible
        if self._visualizer is not None:  # its meshes hang under one root frame
            self._visualizer.visualRootFrame.visible = visible
        for handle in self._handles:
            if handle.name.startswith(ROBOT):
                handle.visible = visible

    @property
    def port(self) -> int:
        """The port the viser server listens on."""
        return self.server.get_port()

    def show(self, index: int) -> None:
        """Draw step ``index`` of the path."""
        scene = self.frames[index]
        for handle in self._handles:
            handle.remove()
        add = self.server.scene
        handles = []
        if self._visualizer is not None:
            self._visualizer.display(scene.q)
        else:
            handles.append(
                add.add_line_segments(
                    f"{ROBOT}/skeleton", scene.segments, (40, 40, 40), thickness=0.02
                )
            )
            joints = np.unique(scene.segments.reshape(-1, 3), axis=0)
            handles.append(
                add.add_point_cloud(
                    f"{ROBOT}/joints",
                    joints,
                    (250, 250, 250),
                    point_size=0.04,
                    point_shape="circle",
                )
            )
        shown = scene if self.family == ACCELERATION else scene.families.get(self.family)
        if shown is not None:
            handles += self._sets(shown)
        largest = float(np.max(scene.radii)) * scene.scale if len(scene.radii) else 0.0
        handles.append(
            add.add_frame(
                POINT,
                axes_length=0.6 * largest if largest else 0.1,
                axes_radius=0.02 * largest if largest else 0.003,
                position=tuple(scene.point),
            )
        )
        if (self.family == ACCELERATION and scene.arrow is not None
                and np.linalg.norm(scene.arrow[1] - scene.arrow[0]) > 1e-9):  # fmt: skip
            start, end = scene.arrow
            size = np.linalg.norm(end - start)
            if size < MIN_ARROW * largest:  # drawn longer, and labelled with its true length
                end = start + (end - start) * (MIN_ARROW * largest / size)
                size = MIN_ARROW * largest
                label = f"d = {scene.length:.3g} m/s² (not to scale)"
                handles.append(add.add_label(f"{DIRECTION}/label", label, position=tuple(end)))
            head = end - 0.2 * (end - start)
            handles.append(
                add.add_line_segments(
                    f"{DIRECTION}/shaft",
                    np.stack([[start, head]]),
                    (220, 30, 30),
                    thickness=max(0.08 * size, 0.004),
                )
            )
            vertices, faces = _cone(head, end, max(0.12 * size, 0.006))
            handles.append(
                add.add_mesh_simple(f"{DIRECTION}/head", vertices, faces, color=(220, 30, 30))
            )
        self._handles, self._index = handles, index
        self._show_robot(self._robot_shown)
        step = f"**{self.robot.name}**, step {index + 1} of {len(self.frames)}  \n"
        self._text.content = step + _caption(scene, shown, self.family)

    def _sets(self, shown) -> list:
        """The ellipsoid's mesh and the polytope's wireframe of a scene or one of its families."""
        add = self.server.scene
        handles = [add.add_mesh_simple(ELLIPSOID, shown.ellipsoid_vertices,
                                       shown.ellipsoid_faces, color=(255, 140, 0), opacity=0.45,
                                       side="double")]  # fmt: skip
        if shown.polytope_vertices is not None:
            handles.append(add.add_mesh_simple(POLYTOPE, shown.polytope_vertices,
                                               shown.polytope_faces, color=(40, 90, 220),
                                               wireframe=True))  # fmt: skip
        return handles


def _caption(scene: Scene, shown, family: str) -> str:
    """What the view shows of ``family`` (its radii, units and scale), in markdown."""
    if shown is None:
        return f"the {family} family is not defined at this step"
    unit = "m/s²" if family == ACCELERATION else shown.unit
    radii = ", ".join(f"{r:.4g}" for r in shown.radii)
    along = ""
    if family == ACCELERATION and scene.length is not None:
        along = f"d along the arrow: **{scene.length:.4g} m/s²**  \n"
    bounds = "" if family == ACCELERATION else f"bounded by {shown.bounds}  \n"
    return (f"{family}s: {along}{bounds}radii: {radii} {unit}  \nscale: 1 m drawn = "
            f"{1 / shown.scale:.4g} {unit}  \norange: ellipsoid, blue: polytope"
            + (", red: direction" if family == ACCELERATION else ""))


def frames_of(robot, point, configurations, weighting=None, direction=None) -> list[Scene]:
    """One :class:`Scene` per configuration, all drawn at the first one's scale."""
    first = build_scene(robot, point, configurations[0], weighting, direction)
    rest = [build_scene(robot, point, q, weighting, direction, scale=first.scale)
            for q in configurations[1:]]  # fmt: skip
    return [first, *rest]


def _configurations(problem, path: str | None) -> list[np.ndarray]:
    """The configurations to show.

    ``--result``'s (the JSON of ``dynmanip optimize``, or the list ``dynmanip track`` prints), else
    the problem's reference.
    """
    import json

    from ..io.documents import read_text
    from ..validate import MAX_DOCUMENT_BYTES, MAX_TRACK_STEPS

    if path is None:
        return [problem.reference]
    try:
        data = json.loads(read_text(path, "--result", MAX_DOCUMENT_BYTES))
    except json.JSONDecodeError as error:
        raise DynmanipError(f"--result: {path!r} is not JSON: {error}") from None
    rows = data if isinstance(data, list) else [data]
    if (
        not rows
        or len(rows) > MAX_TRACK_STEPS
        or not all(isinstance(r, dict) and "q" in r for r in rows)
    ):
        raise DynmanipError(
            "--result: give the JSON dynmanip optimize or track printed (objects with 'q')"
        )
    if any(r["q"] is None for r in rows):
        raise DynmanipError("--result: a step has no configuration (q is null): it failed")
    return [problem.robot.check_configuration(r["q"], field="--result q")[0] for r in rows]


def cmd_view(args) -> int:
    """``dynmanip view``: serve the scene until interrupted, or write it with ``--png``."""
    from ..validate import integer
    from ..viz.pictures import plot_path, plot_result
    from .commands import PICTURES, _output_path
    from .flags import problem_from_flags as _problem
    from .robots import is_loopback

    png = _output_path(args.png, "--png", PICTURES)
    port = integer(args.port, "--port", low=1, high=65535)
    if not is_loopback(args.host):
        raise DynmanipError(
            f"--host: the view has no authentication, so it listens on loopback only (got "
            f"{args.host!r}); reach it from elsewhere through an SSH tunnel (ssh -L)"
        )
    shown = None
    if args.problem is not None and args.q is not None:  # --q shows the problem at q
        shown, args.q = args.q, None
        if args.result is not None:
            raise DynmanipError("--q and --result: give one configuration source, not both")
    problem = _problem(args, direction_required=False)
    configurations = _configurations(problem, args.result)
    if shown is not None:
        configurations = [problem.robot.check_configuration(shown, field="--q")[0]]
    if png is not None:
        try:
            if len(configurations) > 1:  # a tracked path: the path, not one optimum
                plot_path(problem, configurations, png)
            else:
                plot_result(problem, configurations[0], png)
        except OSError as error:
            raise DynmanipError(f"--png: cannot write {str(png)!r}: {error.strerror}") from None
        return 0
    from ..model.loader import visual_model_of

    u = problem.objective.directions[0] if problem.objective.directions else None
    frames = frames_of(problem.robot, problem.point, configurations, problem.weighting, u)
    view = View(problem.robot, frames, visual_model_of(problem.robot), args.host, port)
    print(
        f"dynmanip view: http://{args.host}:{view.port} (Ctrl-C stops)", file=sys.stderr, flush=True
    )
    view.server.sleep_forever()
    return 0
