"""``dynmanip view``.

A 3-D scene in the browser (viser), for a problem's reference, a result or a tracked path.

The scene holds the robot (its meshes when the robot comes with a visual model, else its
skeleton) under ``/dynmanip-robot``, the ellipsoid (``/dynmanip-ellipsoid``), the exact polytope
(``/dynmanip-polytope``) and the direction arrow (``/dynmanip-direction``), from
:func:`~optimizer.scene.build_scene`; the side panel gives the scale and the metrics, and a
slider steps through a path. viser is an optional extra: ``pip install 'dynmanip[view]'``.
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
        self.server.initial_camera.look_at = tuple(middle)
        planar = high[2] - low[2] < 1e-9  # a robot in the xy plane: seen from above
        view = [0.1, -0.5, 1.4] if planar else [0.9, -1.3, 0.6]
        self.server.initial_camera.position = tuple(middle + size * np.array(view))
        self._text = self.server.gui.add_markdown(title)
        if len(self.frames) > 1:
            slider = self.server.gui.add_slider(
                "step", min=0, max=len(self.frames) - 1, step=1, initial_value=0
            )
            slider.on_update(lambda event: self.show(int(event.target.value)))
        self.show(0)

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
        handles.append(
            add.add_mesh_simple(
                ELLIPSOID,
                scene.ellipsoid_vertices,
                scene.ellipsoid_faces,
                color=(255, 140, 0),
                opacity=0.45,
                side="double",
            )
        )
        if scene.polytope_vertices is not None:
            handles.append(
                add.add_mesh_simple(
                    POLYTOPE,
                    scene.polytope_vertices,
                    scene.polytope_faces,
                    color=(40, 90, 220),
                    wireframe=True,
                )
            )
        if scene.arrow is not None and np.linalg.norm(scene.arrow[1] - scene.arrow[0]) > 1e-9:
            start, end = scene.arrow
            size = np.linalg.norm(end - start)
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
        self._handles = handles
        radii = ", ".join(f"{r:.4g}" for r in scene.radii)
        along = (
            "" if scene.length is None else f"d along the arrow: **{scene.length:.4g} m/s²**  \n"
        )
        self._text.content = (
            f"**{self.robot.name}**, step {index + 1} of {len(self.frames)}  \n{along}"
            f"radii: {radii} m/s²  \nscale: 1 m drawn = {1 / scene.scale:.4g} m/s²  \n"
            "orange: ellipsoid, blue: polytope, red: direction"
        )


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
    from ..viz.pictures import plot_result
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
