"""Design-space sweeps.

The spec, per-point compute, pool and Dask alike, and the factories allowed (optimizer.sweep).
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from helpers import run

from optimizer.app.cli import EXIT_ERROR, main
from optimizer.sweep.run import SweepError, SweepSpec, run_sweep

SPEC = {
    "factory": "problems:planar_rrr_design",
    "parameters": {"l1": [0.8, 1.0, 1.2], "l2": [0.7, 1.3]},
    "compute": {
        "kind": "metrics",
        "point": "tip",
        "axes": "xy",
        "direction": [0.5, 0.866],
        "configurations": 500,
    },
}


@pytest.mark.slow
def test_local_pool_and_dask_give_the_same_dataset(tmp_path):
    from distributed import Client, LocalCluster

    spec = SweepSpec(**SPEC)
    local = run_sweep(spec, tmp_path / "local.nc", workers=2, progress=False)
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        dask = run_sweep(spec, tmp_path / "dask.zarr", scheduler=client, progress=False)
    xr.testing.assert_identical(local, dask)
    assert local["length_max"].shape == (3, 2)
    assert np.all(local["length_max"] >= local["length_mean"])
    assert np.all(np.isfinite(local.drop_vars("error").to_array()))
    assert (local["error"] == "").all()
    xr.testing.assert_identical(xr.load_dataset(tmp_path / "local.nc"), local)
    table = pd.read_parquet(tmp_path / "local.parquet")
    assert len(table) == 6 and {"l1", "l2", "length_max"} <= set(table.columns)
    # A physical trend: a longer second link (longer and heavier to move, same torques) gives a
    # smaller mean ellipse.
    assert float(local["volume_mean"].sel(l1=1.0, l2=1.3)) < float(
        local["volume_mean"].sel(l1=1.0, l2=0.7)
    )


def test_killed_sweep_resumes_without_recomputing(tmp_path):
    spec = dict(
        SPEC,
        parameters={"l1": list(np.linspace(0.6, 1.4, 6)), "l2": [0.8, 1.2]},
        compute=dict(SPEC["compute"], configurations=20000),
    )
    spec_file = tmp_path / "spec.json"
    spec_file.write_text(json.dumps(spec))
    out = tmp_path / "sweep.nc"
    script = textwrap.dedent(f"""
        from optimizer.sweep.run import SweepSpec, run_sweep
        run_sweep(SweepSpec.load({str(spec_file)!r}), {str(out)!r}, workers=1, progress=False)
    """)
    process = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    parts = tmp_path / "sweep.nc.parts"
    deadline = time.time() + 300
    while time.time() < deadline and len(list(parts.glob("point_*.json"))) < 3:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    finished = {p.name: p.stat().st_mtime_ns for p in parts.glob("point_*.json")}
    assert 3 <= len(finished) < 12, len(finished)
    assert not out.exists()
    resumed = run_sweep(SweepSpec.load(spec_file), out, workers=2, progress=False)
    after = {p.name: p.stat().st_mtime_ns for p in parts.glob("point_*.json")}
    assert len(after) == 12
    assert all(after[name] == mtime for name, mtime in finished.items())  # not recomputed
    fresh = run_sweep(SweepSpec.load(spec_file), tmp_path / "fresh.nc", workers=2, progress=False)
    xr.testing.assert_identical(resumed, fresh)


def test_optimize_sweep_over_torque_limits(tmp_path):
    spec = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"torque_limit": [0.5, 1.0]},
        compute={
            "kind": "optimize",
            "starts": 8,
            "problem": {
                "point": {"frame": "tip", "axes": "xy"},
                "objective": {"type": "length", "directions": [[0.5, 0.8660254037844386]]},
                "position": {"target": [0.5, 1.5]},
            },
        },
    )
    ds = run_sweep(spec, tmp_path / "opt.nc", workers=1, progress=False)
    values = ds["value"].values
    assert values[0] == pytest.approx(3.1755, abs=1e-3)  # Table 3, d1
    assert values[1] == pytest.approx(2 * values[0], rel=1e-6)  # d1 scales with τmax
    # issue 17: the optimum's q, d1, d2 and status are stored too, and they agree
    assert ds["q"].shape == (2, 3) and list(ds["status"].values) == ["optimal", "optimal"]
    from optimizer import AccelerationBounds, TorqueBounds, dynamic_manipulability
    from problems import planar_rrr_design

    u = [0.5, 0.8660254037844386]
    for i, tau in enumerate([0.5, 1.0]):
        robot = planar_rrr_design(torque_limit=tau)
        tip, q = robot.point("tip", "xy"), ds["q"].values[i]
        d1 = dynamic_manipulability(robot, tip, q, weighting=TorqueBounds()).length(u)
        d2 = dynamic_manipulability(robot, tip, q, weighting=AccelerationBounds()).length(u)
        assert ds["d1"].values[i] == pytest.approx(d1, rel=1e-9) == pytest.approx(values[i])
        assert ds["d2"].values[i] == pytest.approx(d2, rel=1e-9)


def test_bad_specs(tmp_path):
    with pytest.raises(SweepError, match="module:function"):
        SweepSpec(factory="planar_rrr", parameters={"l1": [1]}, compute={"kind": "metrics"})
    with pytest.raises(SweepError, match=r"compute: .*'dance'.*'metrics', 'optimize'"):
        SweepSpec(
            factory="problems:planar_rrr_design", parameters={"l1": [1]}, compute={"kind": "dance"}
        )
    with pytest.raises(SweepError, match=r"parameters\.l1: List should have at least 1 item"):
        SweepSpec(
            factory="problems:planar_rrr_design", parameters={"l1": []}, compute={"kind": "metrics"}
        )
    spec = SweepSpec(**SPEC)
    with pytest.raises(SweepError, match=r"\.nc or \.zarr"):
        run_sweep(spec, tmp_path / "out.csv", progress=False)


def test_configuration_grid(tmp_path):
    """Metrics over a configuration grid.

    The grid's best d along 60° at unit links is at most the optimum of Example II without the
    position constraint, and grows with τmax linearly.
    """
    spec = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"torque_limit": [0.5, 1.0]},
        compute={
            "kind": "metrics",
            "point": "tip",
            "axes": "xy",
            "direction": [0.5, 0.8660254037844386],
            "configurations": {"grid": 9},
        },
    )
    ds = run_sweep(spec, tmp_path / "grid.nc", workers=1, progress=False)
    best = ds["length_max"].values
    assert best[1] == pytest.approx(2 * best[0], rel=1e-12)
    assert best[0] > 3.1755  # the free optimum beats the one with the tip held at (0.5, 1.5)
    with pytest.raises(SweepError, match="grid"):
        from optimizer.sweep.run import _configurations
        from problems import planar_quadruped

        _configurations(planar_quadruped(), {"grid": 3}, 0)


# 14 -----------------------------------------------------------------------------------------
def test_14_sweep_factories_come_from_an_allow_list(tmp_path, capsys):
    marker = tmp_path / "ran"
    for factory in ("subprocess:getoutput", "runpy:run_path", "os:system", "problems:_load"):
        spec = tmp_path / "evil.json"
        spec.write_text(json.dumps({
            "factory": factory,
            "parameters": {"cmd": [f"touch {marker}"]},
            "compute": {"kind": "metrics", "point": "tip", "direction": [1, 0]},
        }))  # fmt: skip
        code, _, err = run(capsys, "sweep", spec, "--out", tmp_path / "o.nc", "--quiet")
        assert code == EXIT_ERROR and "not allowed" in err
        assert not marker.exists()


def test_the_sweep_picture_draws_the_variable_asked_for(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({
        "factory": "problems:planar_rrr_design",
        "parameters": {"l1": [0.8, 1.0, 1.2]},
        "compute": {"kind": "metrics", "point": "tip", "axes": "xy", "direction": [1, 0],
                    "configurations": 500},
    }))  # fmt: skip
    out, png = tmp_path / "s.nc", tmp_path / "s.png"
    code = main(["sweep", str(spec), "--out", str(out), "--png", str(png), "--var", "volume_mean",
                 "--quiet"])  # fmt: skip
    assert code == 0 and png.read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    code = main(["sweep", str(spec), "--out", str(tmp_path / "t.nc"), "--png", str(png),
                 "--var", "speed", "--quiet"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == EXIT_ERROR and "--var: give one of" in err and "length_max" in err
    assert not (tmp_path / "t.nc.parts").exists()  # refused before any point ran


def test_an_index_sweep_over_a_mass_gives_each_point_s_own_optimum(tmp_path):
    """Issue 30: a sweep takes the indices like any objective (Asada's depends on the masses)."""
    from optimizer import Problem, optimize_configuration
    from problems import planar_rrr_design

    masses = [0.5, 2.0]
    spec = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"m3": masses},
        compute={
            "kind": "optimize",
            "starts": 8,
            "problem": {
                "point": {"frame": "tip", "axes": "xy"},
                "objective": {"type": "asada"},
                "position": {"target": [0.5, 1.5]},
            },
        },
    )
    ds = run_sweep(spec, tmp_path / "asada.nc", workers=1, progress=False)
    assert list(ds["status"].values) == ["optimal", "optimal"]
    for i, m3 in enumerate(masses):
        robot = planar_rrr_design(m3=m3)
        problem = Problem(robot, robot.point("tip", "xy")).maximize("asada").reach([0.5, 1.5])
        assert ds["value"].values[i] == pytest.approx(optimize_configuration(problem, starts=8)
                                                      .value, rel=1e-9)  # fmt: skip
    assert ds["value"].values[0] != pytest.approx(ds["value"].values[1], rel=1e-3)
