"""Sweep throughput.

The same design-space sweep (planar RRR link lengths, d, s and volume over configurations) on the
local process pool and on a Dask LocalCluster with as many workers. Prints points per second and
their ratio, measured in this run.

    python benchmarks/sweep.py [--workers 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from optimizer.sweep.run import SweepSpec, run_sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--configurations", type=int, default=20_000)
    args = parser.parse_args()
    spec = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"l1": list(np.linspace(0.6, 1.4, 6)), "l2": list(np.linspace(0.6, 1.4, 4))},
        compute={
            "kind": "metrics",
            "point": "tip",
            "axes": "xy",
            "direction": [0.5, 0.866],
            "configurations": args.configurations,
        },
    )
    n = len(spec.points)
    with tempfile.TemporaryDirectory() as folder:
        run_sweep(spec, f"{folder}/warm.nc", workers=1, progress=False)  # compile metrics once
        t0 = time.perf_counter()
        local = run_sweep(spec, f"{folder}/pool.nc", workers=args.workers, progress=False)
        pool = n / (time.perf_counter() - t0)
        from distributed import Client, LocalCluster

        with (
            LocalCluster(
                n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            client.run(lambda: None)
            t0 = time.perf_counter()
            dask = run_sweep(spec, f"{folder}/dask.nc", scheduler=client, progress=False)
            distributed = n / (time.perf_counter() - t0)
    same = bool((local == dask).to_array().all())
    print(
        f"Sweep of {n} points × {args.configurations} configurations, {args.workers} workers "
        f"(same results: {same})"
    )
    print(f"  process pool : {pool:8.2f} points/s")
    print(
        f"  Dask cluster : {distributed:8.2f} points/s -> ratio pool/Dask = "
        f"{pool / distributed:.2f}"
    )


if __name__ == "__main__":
    main()
