"""Design-space sweeps: a robot factory × a grid (or random sample) of its parameters × what to
compute at each point (metrics over a configuration sample, or a full optimisation).

Runs on a local process pool by default, or on a Dask cluster (a scheduler address or a
``distributed.Client``) — the same spec gives the same results. Each finished point is written at
once to ``<out>.parts/``, so an interrupted sweep rerun with the same output computes only the
missing points. The result is an xarray Dataset (dimensions = swept parameters) saved as NetCDF
(``.nc``) or Zarr (``.zarr``), plus a tidy pandas table as Parquet beside it."""

from __future__ import annotations

import concurrent.futures
import importlib
import itertools
import json
import multiprocessing
import pathlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .documents import read_document
from .exceptions import DynmanipError
from .robot import bounded

STATISTICS = ("max", "mean", "min")


class SweepError(DynmanipError):
    """A sweep spec that cannot be run."""


def _factory(name: str) -> Callable:
    """``"module:function"`` → the function (ready robots: ``"problems:planar_rrr"``)."""
    if ":" not in name:
        raise SweepError(f"factory must be 'module:function', got {name!r}")
    module, attr = name.split(":", 1)
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as error:
        raise SweepError(f"cannot import the factory {name!r}: {error}") from error


@dataclass
class SweepSpec:
    """What to sweep.

    Attributes:
        factory: ``"module:function"`` returning a :class:`Robot` from keyword parameters.
        parameters: name → list of values (a grid axis); ``{"sample": n, "low": a, "high": b,
            "seed": s}`` draws n sorted values uniformly instead.
        compute: ``{"kind": "metrics", "point": ..., "axes": ..., "direction": [...],
            "weighting": "torque"|"acceleration", "configurations": n | {"grid": n},
            "seed": s}`` — d, s and volume (max, mean, min) over n random configurations or a
            grid of n values per joint — or ``{"kind": "optimize",
            "problem": {...}}`` with a problem description as in :meth:`Problem.from_dict` but
            without ``robot`` (value, status and the optimal q).
        fixed: keyword arguments passed to the factory unchanged.
    """

    factory: str
    parameters: dict[str, list]
    compute: dict
    fixed: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        _factory(self.factory)
        if not self.parameters:
            raise SweepError("a sweep needs at least one parameter")
        kind = self.compute.get("kind")
        if kind not in ("metrics", "optimize"):
            raise SweepError(f"compute.kind must be 'metrics' or 'optimize', got {kind!r}")
        self.axes = {name: _values(name, spec) for name, spec in self.parameters.items()}

    @property
    def points(self) -> list[dict]:
        names = list(self.axes)
        return [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*self.axes.values())
        ]

    @property
    def outputs(self) -> list[str]:
        if self.compute["kind"] == "metrics":
            return [f"{m}_{s}" for m in ("length", "projection", "volume") for s in STATISTICS]
        return ["value", "success"]

    @classmethod
    def load(cls, path) -> SweepSpec:
        data = read_document(path, SweepError, "sweep spec")
        try:
            return cls(**data)
        except TypeError as error:
            raise SweepError(f"cannot read the sweep spec {path}: {error}") from error


def _values(name: str, spec) -> list:
    if isinstance(spec, dict):
        try:
            rng = np.random.default_rng(spec.get("seed", 0))
            return sorted(rng.uniform(spec["low"], spec["high"], int(spec["sample"])).tolist())
        except KeyError as error:
            raise SweepError(f"parameter {name!r}: a sample needs sample, low, high") from error
    values = list(spec)
    if not values:
        raise SweepError(f"parameter {name!r} has no values")
    return values


def _configurations(robot, spec, seed: int) -> np.ndarray:
    """``n`` random configurations, or ``{"grid": n}``: n values per joint between its limits
    (fixed-base robots with bounded joints)."""
    if isinstance(spec, dict):
        n = int(spec.get("grid", 0))
        if n < 2 or robot.nq != robot.nv or not (bounded(robot.lower) & bounded(robot.upper)).all():
            raise SweepError("a configuration grid needs grid ≥ 2 and bounded joints (nq = nv)")
        axes = [np.linspace(lo, hi, n) for lo, hi in zip(robot.lower, robot.upper, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, robot.nq)
    return robot.random_configurations(np.random.default_rng(seed), int(spec))


def compute_point(spec_data: dict, point: dict) -> dict:
    """The outputs at one design point (runs in a worker process)."""
    spec = SweepSpec(**spec_data)
    robot = _factory(spec.factory)(**spec.fixed, **point)
    compute = spec.compute
    if compute["kind"] == "metrics":
        from .batch import BatchMetric
        from .weighting import AccelerationBounds, TorqueBounds

        weighting = (
            AccelerationBounds() if compute.get("weighting") == "acceleration" else TorqueBounds()
        )
        p = robot.point(compute["point"], compute.get("axes", "xyz"))
        Q = _configurations(robot, compute.get("configurations", 1000), compute.get("seed", 0))
        u = np.asarray(compute["direction"], dtype=float)
        out = {}
        for metric in ("length", "projection", "volume"):
            values = BatchMetric(robot, p, metric, weighting)(Q, u)
            out.update(
                {
                    f"{metric}_max": float(values.max()),
                    f"{metric}_mean": float(values.mean()),
                    f"{metric}_min": float(values.min()),
                }
            )
        return out
    from .problem import Problem
    from .solver import optimize_configuration

    problem = Problem.from_dict(
        {"robot": "swept", **compute["problem"]}, robots={"swept": lambda: robot}
    )
    result = optimize_configuration(
        problem, starts=int(compute.get("starts", 8)), seed=int(compute.get("seed", 0))
    )
    return {"value": float(result.value), "success": float(result.success)}


def _spec_data(spec: SweepSpec) -> dict:
    return {
        "factory": spec.factory,
        "parameters": spec.parameters,
        "compute": spec.compute,
        "fixed": spec.fixed,
    }


def _part_path(parts: pathlib.Path, index: int) -> pathlib.Path:
    return parts / f"point_{index:06d}.json"


def run_sweep(
    spec: SweepSpec, out, scheduler=None, workers: int | None = None, progress: bool = True
):
    """Run (or resume) the sweep, write ``out`` (.nc or .zarr) and ``out``.parquet, and return the
    xarray Dataset. ``scheduler``: a Dask scheduler address or ``distributed.Client``."""
    from tqdm import tqdm

    out = pathlib.Path(out)
    if out.suffix not in (".nc", ".zarr"):
        raise SweepError(f"the output must end in .nc or .zarr, not {out.suffix!r}")
    parts = out.with_name(out.name + ".parts")
    parts.mkdir(parents=True, exist_ok=True)
    spec_file = parts / "spec.json"
    data = _spec_data(spec)
    if spec_file.exists() and json.loads(spec_file.read_text()) != json.loads(json.dumps(data)):
        raise SweepError(f"{out} holds a different sweep: choose another output path")
    spec_file.write_text(json.dumps(data))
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

    if todo:
        if scheduler is None:
            # fork (not spawn): user scripts need no __main__ guard; workers inherit the imports.
            context = multiprocessing.get_context("fork")
            with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
                futures = {pool.submit(compute_point, data, points[i]): i for i in todo}
                for future in concurrent.futures.as_completed(futures):
                    store(futures[future], future.result())
        else:
            from distributed import Client, as_completed

            client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
            futures = {client.submit(compute_point, data, points[i], pure=False): i for i in todo}
            for future in as_completed(list(futures)):
                store(futures[future], future.result())
    bar.close()
    dataset = assemble(spec, parts)
    if out.suffix == ".nc":
        dataset.to_netcdf(out, engine="scipy")
    else:
        dataset.to_zarr(out, mode="w", consolidated=False)
    dataset.to_dataframe().reset_index().to_parquet(out.with_suffix(".parquet"))
    return dataset


def assemble(spec: SweepSpec, parts: pathlib.Path):
    """The Dataset from the finished points in ``parts``."""
    import xarray as xr

    shape = [len(v) for v in spec.axes.values()]
    arrays = {name: np.full(shape, np.nan) for name in spec.outputs}
    for index in range(len(spec.points)):
        path = _part_path(parts, index)
        if not path.exists():
            continue
        values = json.loads(path.read_text())["values"]
        position = np.unravel_index(index, shape)
        for name in spec.outputs:
            arrays[name][position] = values[name]
    dims = list(spec.axes)
    return xr.Dataset(
        {name: (dims, a) for name, a in arrays.items()},
        coords={name: list(values) for name, values in spec.axes.items()},
        attrs={"factory": spec.factory, "compute": json.dumps(spec.compute)},
    )


def plot_sweep(dataset, path) -> None:
    """A summary plot of the sweep's first output over its first one or two parameters."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = next(iter(dataset.data_vars))
    array = dataset[name]
    while array.ndim > 2:
        array = array.max(dim=array.dims[-1])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    array.plot(ax=ax)
    ax.set_title(f"{name} ({dataset.attrs.get('factory', '')})")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
