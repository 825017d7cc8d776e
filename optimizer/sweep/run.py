"""Design-space sweeps.

A robot factory × a grid (or random sample) of its parameters × what to compute at each point
(metrics over a configuration sample, or a full optimisation).

Runs on a local process pool by default, or on a Dask cluster (a scheduler address or a
``distributed.Client``) — the same spec gives the same results. Each finished point is written at
once to ``<out>.parts/``, so an interrupted sweep rerun with the same output computes only the
missing points. The result is an xarray Dataset (dimensions = swept parameters) saved as NetCDF
(``.nc``) or Zarr (``.zarr``), plus a tidy pandas table as Parquet beside it.
"""

from __future__ import annotations

import json
import os
import pathlib

import numpy as np

from ..exceptions import DynmanipError, SweepError
from ..io.schema import GridDoc
from ..model.bounds import bounded
from ..validate import integer
from .spec import SweepSpec

__all__ = ["SweepError", "SweepSpec", "assemble", "compute_point", "plot_sweep", "run_sweep"]


def _configurations(robot, spec, seed: int) -> np.ndarray:
    """``n`` random configurations, or ``{"grid": n}``.

    N values per joint between its limits (fixed-base robots with bounded joints).
    """
    if isinstance(spec, dict | GridDoc):
        n = spec.grid if isinstance(spec, GridDoc) else spec.get("grid", 0)
        finite = (bounded(robot.lower) & bounded(robot.upper)).all()
        if not isinstance(n, int) or n < 2 or robot.nq != robot.nv or not finite:
            raise SweepError("a configuration grid needs grid ≥ 2 and bounded joints (nq = nv)")
        axes = [np.linspace(lo, hi, n) for lo, hi in zip(robot.lower, robot.upper, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, robot.nq)
    return robot.random_configurations(np.random.default_rng(seed), int(spec))


def _compute(spec: SweepSpec, point: dict) -> dict:
    robot = spec.robot(point)
    compute = spec.doc.compute
    if compute.kind == "metrics":
        from ..dynamics.batch import BatchMetric
        from ..dynamics.weighting import AccelerationBounds, TorqueBounds

        weighting = AccelerationBounds() if compute.weighting == "acceleration" else TorqueBounds()
        p = robot.point(compute.point, compute.axes)
        Q = _configurations(robot, compute.configurations, compute.seed)
        u = np.asarray(compute.direction, dtype=float)
        out = {}
        for metric in ("length", "projection", "volume"):
            values = BatchMetric(robot, p, metric, weighting)(Q, u)
            values = values[np.isfinite(values)]
            if values.size == 0:
                raise SweepError(f"{metric}: no configuration gave a finite value")
            out.update(
                {
                    f"{metric}_max": float(values.max()),
                    f"{metric}_mean": float(values.mean()),
                    f"{metric}_min": float(values.min()),
                }
            )
        return out
    from ..optimize.drivers.multistart import optimize_configuration
    from ..optimize.problem import Problem

    problem = Problem.from_document(compute.problem, robot)
    result = optimize_configuration(problem, starts=compute.starts, seed=compute.seed)
    metrics = result.metrics if result.success else {}
    return {  # infeasible: NaN values, not 0
        "value": result.value if result.success else float("nan"),
        "success": float(result.success),
        "d1": metrics.get("d1"),
        "d2": metrics.get("d2"),
        "status": str(result.status),
        "q": np.asarray(result.q).tolist() if result.success else None,
    }


def compute_point(spec_data: dict, point: dict) -> dict:
    """The outputs at one design point (runs in a worker process).

    A point that fails gives ``{"error": message}`` instead, so the other points go on.
    """
    try:
        spec = SweepSpec(**spec_data)
        return _compute(spec, point)
    except DynmanipError as error:
        return {"error": str(error)}
    except Exception as error:  # a bug at this point: recorded, the sweep goes on
        return {"error": f"internal error {type(error).__name__}: {error}"}


def _part_path(parts: pathlib.Path, index: int) -> pathlib.Path:
    return parts / f"point_{index:06d}.json"


def run_sweep(
    spec: SweepSpec, out, scheduler=None, workers: int | None = None, progress: bool = True
):
    """Run (or resume) the sweep, write ``out`` and return the xarray Dataset.

    Run (or resume) the sweep, write ``out`` (.nc or .zarr) and ``out``.parquet, and return the
    xarray Dataset. ``scheduler``: a Dask scheduler address or ``distributed.Client``.

    Every finished point is stored at once in ``<out>.parts/``; a point that fails is stored with
    its error (``error`` in the Dataset, NaN values) and the others go on. Ctrl-C (or SIGTERM)
    stops the pool within seconds, keeps the stored points and raises :class:`SweepError`; a
    rerun computes only the missing points.

    Args:
        spec: the :class:`SweepSpec`.
        out: the output path (``.nc`` or ``.zarr``).
        scheduler: a Dask scheduler address or ``distributed.Client``, or ``None`` for a local pool.
        workers: local worker processes, or ``None`` for the CPUs.
        progress: report progress on stderr.

    Returns:
        The xarray Dataset.

    Raises:
        SweepError: a bad spec or output, or the sweep was interrupted.
    """
    from tqdm import tqdm

    from .executors import run_on_dask, run_on_pool

    if not isinstance(spec, SweepSpec):
        raise SweepError(f"spec: give a SweepSpec, got {type(spec).__name__}")
    if not isinstance(out, str | os.PathLike):
        raise SweepError(f"out: give a path ending in .nc or .zarr, got {type(out).__name__}")
    if workers is not None:
        workers = integer(workers, "workers", low=1, high=256, error=SweepError)
    out = pathlib.Path(out)
    if out.suffix not in (".nc", ".zarr"):
        raise SweepError(f"out: the output must end in .nc or .zarr, not {out.suffix!r}")
    spec.check()
    parts = out.with_name(out.name + ".parts")
    data = {**spec.to_dict(), "allow": list(spec.allow)}
    stored = {k: v for k, v in data.items() if k != "allow"}
    try:
        parts.mkdir(parents=True, exist_ok=True)
        spec_file = parts / "spec.json"
        if spec_file.exists() and json.loads(spec_file.read_text()) != json.loads(
            json.dumps(stored)
        ):
            raise SweepError(f"out: {out} holds a different sweep: choose another output path")
        spec_file.write_text(json.dumps(stored))
    except OSError as error:
        raise SweepError(f"out: cannot write {str(parts)!r}: {error.strerror}") from None
    points = spec.points
    todo = [i for i in range(len(points)) if not _part_path(parts, i).exists()]
    bar = tqdm(
        total=len(points),
        initial=len(points) - len(todo),
        disable=not progress,
        desc="sweep",
        unit="point",
    )

    def store(index: int, values: dict) -> None:
        path = _part_path(parts, index)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"point": points[index], "values": values}))
        tmp.replace(path)  # atomic: a killed sweep never leaves half a point
        bar.update(1)

    try:
        if todo and scheduler is None:
            run_on_pool(compute_point, data, points, todo, store, workers)
        elif todo:
            run_on_dask(compute_point, data, points, todo, store, scheduler)
    except KeyboardInterrupt:
        done = sum(1 for i in range(len(points)) if _part_path(parts, i).exists())
        raise SweepError(
            f"interrupted: {done} of {len(points)} points are stored in {parts}; run the same "
            "command again to compute the rest"
        ) from None
    finally:
        bar.close()
    dataset = assemble(spec, parts)
    try:
        if out.suffix == ".nc":
            dataset.to_netcdf(out, engine="scipy")
        else:
            dataset.to_zarr(out, mode="w", consolidated=False)
        dataset.to_dataframe().reset_index().to_parquet(out.with_suffix(".parquet"))
    except OSError as error:
        raise SweepError(f"out: cannot write {str(out)!r}: {error.strerror}") from None
    return dataset


def assemble(spec: SweepSpec, parts: pathlib.Path):
    """The Dataset from the finished points in ``parts``.

    One variable per output (NaN where a point failed or is missing) and ``error`` (the failure's
    message, empty where it ran).
    """
    import xarray as xr

    shape = [len(v) for v in spec.axes.values()]
    arrays = {name: np.full(shape, np.nan) for name in spec.outputs}
    errors = np.full(shape, "", dtype=object)
    statuses = np.full(shape, "", dtype=object)
    configurations: dict[tuple, list] = {}
    for index in range(len(spec.points)):
        path = _part_path(parts, index)
        if not path.exists():
            continue
        values = json.loads(path.read_text())["values"]
        position = np.unravel_index(index, shape)
        if "error" in values:
            errors[position] = values["error"]
            continue
        for name in spec.outputs:
            arrays[name][position] = np.nan if values.get(name) is None else values[name]
        statuses[position] = values.get("status", "")
        if values.get("q") is not None:
            configurations[position] = values["q"]
    dims = list(spec.axes)
    variables = {name: (dims, a) for name, a in arrays.items()}
    variables["error"] = (dims, _text(errors))
    if spec.doc.compute.kind != "metrics":  # an optimisation: its status and optimum q too
        variables["status"] = (dims, _text(statuses))
        width = max((len(q) for q in configurations.values()), default=0)
        q = np.full([*shape, width], np.nan)
        for position, values in configurations.items():
            q[position][: len(values)] = values
        variables["q"] = ([*dims, "coordinate"], q)
    return xr.Dataset(
        variables,
        coords={name: list(values) for name, values in spec.axes.items()},
        attrs={
            "factory": spec.factory,
            "compute": json.dumps(spec.compute),
            "fixed": json.dumps(spec.fixed),
        },
    )


def _text(array: np.ndarray) -> np.ndarray:
    """An object array of strings as a fixed-width unicode array (NetCDF stores those)."""
    width = max(1, max((len(e) for e in array.ravel()), default=1))
    return array.astype(f"U{width}")


#: Units of the stored variables, by name or by the metric before ``_max``/``_mean``/``_min``.
UNITS = {
    "length": "m/s²",
    "projection": "m/s²",
    "volume": "(m/s²)^m",
    "value": "the objective's metric",
    "d1": "m/s²",
    "d2": "m/s²",
    "success": "1: optimal, 0: not",
}


def plotted(spec_or_dataset) -> list[str]:
    """The variables ``plot_sweep`` can draw: one number per design point."""
    names = spec_or_dataset.outputs if hasattr(spec_or_dataset, "outputs") else [
        v for v in spec_or_dataset.data_vars if v not in ("error", "status", "q")
    ]  # fmt: skip
    return list(names)


def plot_sweep(dataset, path, var: str | None = None) -> None:
    """``var`` (default the first output) over the sweep's first one or two parameters.

    The axes are named after the parameters and the colour bar or ordinate after ``var`` with its
    unit; further parameters are reduced by their maximum (the title says so).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = plotted(dataset)
    name = names[0] if var is None else var
    if name not in names:
        raise SweepError(f"--var: give one of {names}, got {name!r}")
    array = dataset[name]
    reduced = []
    while array.ndim > 2:
        reduced.append(array.dims[-1])
        array = array.max(dim=array.dims[-1])
    unit = UNITS.get(name, UNITS.get(name.rsplit("_", 1)[0], ""))
    label = f"{name} ({unit})" if unit else name
    fig, ax = plt.subplots(figsize=(6, 4.5))
    if array.ndim == 2:
        array.plot(ax=ax, cbar_kwargs={"label": label})
    else:
        array.plot(ax=ax, marker="o")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    note = f", max over {', '.join(reduced)}" if reduced else ""
    ax.set_title(f"{name} over {', '.join(array.dims)} ({dataset.attrs.get('factory', '')}{note})",
                 fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=200)
    plt.close(fig)
