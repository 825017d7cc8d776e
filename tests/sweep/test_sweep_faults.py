"""Sweeps under faults: Ctrl-C, SIGTERM and SIGKILL, dead workers, bad clusters, resumption."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import psutil
import pytest

from optimizer.app.cli import EXIT_ERROR, main
from optimizer.sweep.run import SweepError, SweepSpec, run_sweep

#: Sweep subprocesses, signals and Dask clusters: the slow lane.
pytestmark = pytest.mark.slow

METRICS = {"kind": "metrics", "point": "tip", "axes": "xy", "direction": [1.0, 0.0]}


def slow_spec(tmp_path, points=40, configurations=40000):
    spec = {
        "factory": "problems:planar_rrr_design",
        "parameters": {"l1": list(np.linspace(0.5, 1.5, points))},
        "compute": dict(METRICS, configurations=configurations),
    }
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def stored(parts):
    return sorted(p.name for p in parts.glob("point_*.json"))


def wait_for(condition, timeout=120.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


def _sweep_process(tmp_path, spec_file, out):
    script = textwrap.dedent(f"""
        import sys
        from optimizer.app.cli import main
        sys.exit(main(["sweep", {str(spec_file)!r}, "--out", {str(out)!r}, "--workers", "2",
                       "--quiet"]))
    """)
    return subprocess.Popen(
        [sys.executable, "-c", script],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _running_sweep(tmp_path, out, points: int):
    """A CLI pool sweep in a subprocess once it has stored ``points`` points, and its workers."""
    parts = out.with_name(out.name + ".parts")
    process = _sweep_process(tmp_path, slow_spec(tmp_path), out)
    assert wait_for(lambda: len(stored(parts)) >= points)
    children = psutil.Process(process.pid).children(recursive=True)
    assert children
    return process, children, parts


def _gone(children) -> bool:
    return not any(c.is_running() and c.status() != "zombie" for c in children)


def test_invalid_points_are_recorded_and_the_rest_stored(tmp_path):
    spec = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"m3": [1.0, 0.0, 2.0], "l2": [-1.0, 1.0]},
        compute=dict(METRICS, configurations=200),
    )
    ds = run_sweep(spec, tmp_path / "s.nc", workers=2, progress=False)
    errors = ds["error"].values
    # l2 = -1 is a negative length; m3 = 0 leaves joint3 moving no mass (M singular).
    assert all("lengths[1]" in e for e in errors[:, 0])
    assert "singular" in errors[1, 1] and "joint3" in errors[1, 1]
    assert errors[0, 1] == "" and errors[2, 1] == ""
    failed = errors != ""
    assert np.all(np.isnan(ds["length_max"].values[failed]))
    assert np.all(np.isfinite(ds["length_max"].values[~failed]))
    # The valid points equal a sweep of them alone.
    alone = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"m3": [1.0, 2.0], "l2": [1.0]},
        compute=dict(METRICS, configurations=200),
    )
    ref = run_sweep(alone, tmp_path / "ref.nc", workers=1, progress=False)
    np.testing.assert_array_equal(
        ds["length_max"].values[[0, 2], 1], ref["length_max"].values[:, 0]
    )
    assert json.loads(ds.attrs["fixed"]) == {}


def test_infeasible_points_are_nan_not_zero(tmp_path):
    spec = SweepSpec(
        factory="problems:planar_rrr_design",
        parameters={"l1": [1.0, 0.1]},
        fixed={"l2": 0.1, "l3": 0.1},
        compute={
            "kind": "optimize",
            "starts": 2,
            "problem": {
                "point": {"frame": "tip", "axes": "xy"},
                "objective": {"type": "length", "directions": [[0.0, 1.0]]},
                "position": {"target": [1.1, 0.0]},
            },
        },
    )
    ds = run_sweep(spec, tmp_path / "o.nc", workers=1, progress=False)
    value, success = ds["value"].values, ds["success"].values
    assert success[0] == 1.0 and np.isfinite(value[0]) and value[0] > 0
    assert success[1] == 0.0 and np.isnan(value[1])  # (1.1, 0) is out of a 0.3 m reach
    assert json.loads(ds.attrs["fixed"]) == {"l2": 0.1, "l3": 0.1}


@pytest.mark.parametrize(
    "change, words",
    [
        ({"parameters": {"speed": [1.0]}}, "takes no parameter ['speed']"),
        ({"fixed": {"l1": 1.0}}, "both 'parameters' and 'fixed'"),
        ({"compute": dict(METRICS, configurations=0)}, "compute.configurations"),
        ({"compute": {k: v for k, v in METRICS.items() if k != "point"}}, "compute.point"),
        ({"compute": dict(METRICS, point="hand")}, "unknown frame 'hand'"),
        ({"compute": dict(METRICS, direction=[1.0, 0.0, 0.0])}, "compute.direction"),
    ],
)
def test_spec_errors_are_caught_before_anything_runs(tmp_path, change, words):
    spec = {
        "factory": "problems:planar_rrr_design",
        "parameters": {"l1": [1.0, 2.0]},
        "compute": dict(METRICS, configurations=10),
        **change,
    }
    with pytest.raises(SweepError) as error:
        run_sweep(SweepSpec.from_dict(spec), tmp_path / "s.nc", progress=False)
    assert words in str(error.value)
    assert not (tmp_path / "s.nc.parts").exists()


def test_malicious_factory_does_nothing(tmp_path, capsys):
    marker = tmp_path / "pwned"
    spec = tmp_path / "evil.toml"
    spec.write_text(
        'factory = "os:system"\n'
        f'[parameters]\ncommand = ["touch {marker}"]\n'
        '[compute]\nkind = "metrics"\npoint = "tip"\ndirection = [1.0, 0.0]\n'
    )
    code = main(["sweep", str(spec), "--out", str(tmp_path / "o.nc"), "--quiet"])
    err = capsys.readouterr().err
    assert code == EXIT_ERROR and "not allowed" in err
    assert not marker.exists() and not (tmp_path / "o.nc.parts").exists()
    # Allowing the module is the user's explicit choice, and a factory must still build robots.
    helper = tmp_path / "my_robots.py"
    helper.write_text("from problems import planar_rrr_design as rrr\n")
    sys.path.insert(0, str(tmp_path))
    try:
        good = tmp_path / "good.toml"
        good.write_text(
            'factory = "my_robots:rrr"\n[parameters]\nl1 = [1.0]\n'
            '[compute]\nkind = "metrics"\npoint = "tip"\naxes = "xy"\ndirection = [1.0, 0.0]\n'
            "configurations = 10\n"
        )
        argv = ["sweep", str(good), "--out", str(tmp_path / "g.nc"), "--quiet"]
        assert main(argv) == EXIT_ERROR
        assert main([*argv, "--allow-module", "my_robots"]) == 0
    finally:
        sys.path.remove(str(tmp_path))


def test_sigint_ends_a_pool_sweep_and_keeps_its_points(tmp_path):
    out = tmp_path / "s.nc"
    process, children, parts = _running_sweep(tmp_path, out, 2)
    os.killpg(process.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    t0 = time.time()
    _, err = process.communicate(timeout=30)
    assert time.time() - t0 < 10
    assert process.returncode == EXIT_ERROR and "interrupted" in err and "Traceback" not in err
    kept = stored(parts)
    assert 2 <= len(kept) < 40
    assert wait_for(lambda: _gone(children), 10)
    assert not out.exists()
    for name in kept:  # every stored point is whole
        assert "length_max" in json.loads((parts / name).read_text())["values"]


def test_sigterm_to_the_parent_leaves_no_worker(tmp_path):
    process, children, _ = _running_sweep(tmp_path, tmp_path / "s.nc", 1)
    process.send_signal(signal.SIGTERM)  # the parent alone
    process.communicate(timeout=30)
    assert wait_for(lambda: _gone(children), 10)
    # Even SIGKILL of the parent takes its workers along (PR_SET_PDEATHSIG).
    process, children, _ = _running_sweep(tmp_path, tmp_path / "t.nc", 1)
    process.kill()
    process.communicate(timeout=30)
    assert wait_for(lambda: _gone(children), 10)


def test_dask_worker_killed_mid_sweep(tmp_path):
    from distributed import Client, LocalCluster

    spec = SweepSpec.from_dict(json.loads(slow_spec(tmp_path, points=16).read_text()))
    out = tmp_path / "d.nc"
    parts = tmp_path / "d.nc.parts"
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        as cluster,
        Client(cluster) as client,
    ):  # fmt: skip
        import threading

        mtimes: dict = {}
        killed: list = []

        def killer():
            wait_for(lambda: len(stored(parts)) >= 3)
            mtimes.update({n: (parts / n).stat().st_mtime_ns for n in stored(parts)})
            pids = sorted(client.run(os.getpid).values())  # worker address → its process id
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

        thread = threading.Thread(target=killer)
        thread.start()
        ds = run_sweep(spec, out, scheduler=client, progress=False)
        thread.join()
    assert killed and not psutil.pid_exists(killed[0])  # a worker did die mid-sweep
    assert len(stored(parts)) == 16 and (ds["error"] == "").all()
    assert np.all(np.isfinite(ds["length_max"].values))
    assert mtimes and all((parts / n).stat().st_mtime_ns == t for n, t in mtimes.items())


def test_bad_or_empty_clusters_fail_fast(tmp_path):
    from distributed import LocalCluster

    spec = SweepSpec.from_dict(
        json.loads(slow_spec(tmp_path, points=2, configurations=10).read_text())
    )
    t0 = time.time()
    with pytest.raises(SweepError, match="cannot reach the Dask scheduler"):
        run_sweep(spec, tmp_path / "a.nc", scheduler="tcp://127.0.0.1:9", progress=False)
    assert time.time() - t0 < 15
    with pytest.raises(SweepError, match="scheduler: give a Dask scheduler address"):
        run_sweep(spec, tmp_path / "b.nc", scheduler="bogus", progress=False)
    with LocalCluster(n_workers=0, dashboard_address=None) as empty:
        t0 = time.time()
        with pytest.raises(SweepError, match="no workers"):
            run_sweep(spec, tmp_path / "c.nc", scheduler=empty.scheduler_address, progress=False)
        assert time.time() - t0 < 15


def test_a_sweep_whose_every_point_fails_exits_with_an_error(tmp_path, capsys, monkeypatch):
    """Issue 16: a sweep in which every point failed exited 0.

    The dry run passes (the first point's robot builds and the compute part fits it); then the
    compute fails at every point, in the pool's forked workers, which inherit the patch.
    """
    import optimizer.sweep.run as run

    def failing(spec, point):
        raise run.SweepError(f"no configuration gave a finite value at {point}")

    monkeypatch.setattr(run, "_compute", failing)
    out = tmp_path / "all_failed.nc"
    code = main(["sweep", str(slow_spec(tmp_path, points=3, configurations=50)), "--out",
                 str(out), "--workers", "2", "--quiet"])  # fmt: skip
    captured = capsys.readouterr()
    assert code == EXIT_ERROR
    assert "every one of the 3 points failed" in captured.err
    assert "no configuration gave a finite value" in captured.err
    summary = json.loads(captured.out)
    assert summary["points"] == 3 and summary["failed"] == 3 and out.exists()
