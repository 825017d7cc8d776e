"""One gate for every robot source (issue 28, item 4).

A 200-joint MJCF chain (inside the MJCF text limits) grew past 20 GB in ``dynmanip metrics``; the
URDF gate's dof limit did not apply to MJCF, to example-robot-data names, to ready robots or to a
user's ``pinocchio.Model``. Every source now passes :func:`optimizer.model.gate.check_model`: the
same dof and depth limits, and a memory estimate checked before any symbolic build.
"""

import asyncio
import os
import resource
import subprocess
import sys

import httpx
import numpy as np
import pinocchio as pin
import pytest
from test_urdf import chain

from optimizer import ModelError, Robot
from optimizer.io.schema import RobotDoc
from optimizer.model import build_count, symbolic_model
from optimizer.model.gate import check_model, estimate, max_build_bytes
from optimizer.model.loader import load_robot
from optimizer.model.urdf import MAX_DOFS


def mjcf_chain(n: int) -> str:
    """An MJCF chain of ``n`` hinges, one body inside the other."""
    opening = "".join(
        f'<body name="b{i}" pos="0.1 0 0"><joint name="j{i}" type="hinge" axis="0 0 1" '
        f'range="-1 1"/><inertial pos="0.05 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/>'
        for i in range(n)
    )
    return f'<mujoco model="chain"><worldbody>{opening}{"</body>" * n}</worldbody></mujoco>'


def pin_chain(n: int) -> pin.Model:
    """A pinocchio chain of ``n`` revolute joints, built without any text."""
    model = pin.Model()
    parent = 0
    for i in range(n):
        placement = pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.0]))
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i}")
        body = pin.Inertia.FromBox(1.0, 0.1, 0.02, 0.02)
        model.appendBodyToJoint(parent, body, pin.SE3.Identity())
    return model


def test_a_200_joint_mjcf_chain_is_refused_at_once_from_the_command_line(tmp_path):
    """The audit's case: under a 3 GB cap the old code ran out of memory (or past 90 s)."""
    path = tmp_path / "chain.xml"
    path.write_text(mjcf_chain(200))
    assert len(path.read_text()) < 64_000

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    done = subprocess.run(
        [sys.executable, "-m", "optimizer.app.cli", "metrics", "--mjcf", str(path), "--point",
         "b199", "--quiet"], capture_output=True, text=True, timeout=120, preexec_fn=cap,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert f"at most {MAX_DOFS} moving joints" in done.stderr and "internal" not in done.stderr


@pytest.mark.parametrize(
    "source",
    [
        lambda: load_robot(RobotDoc(mjcf=mjcf_chain(MAX_DOFS))),
        lambda: load_robot(RobotDoc(urdf=chain(MAX_DOFS))),
        lambda: Robot(pin_chain(MAX_DOFS)),
        lambda: symbolic_model(pin_chain(MAX_DOFS)),
    ],
    ids=["mjcf", "urdf", "pinocchio model", "symbolic model"],
)
def test_a_chain_within_the_dof_limit_but_beyond_the_memory_estimate_is_refused_before_building(
    source,
):
    """A 128-joint chain: its analysis would peak near 6 GB (5.5 GB measured)."""
    before = build_count()
    with pytest.raises(ModelError, match=r"would need about \d+\.\d GB, over the limit of 4 GB"):
        source()
    assert build_count() == before


@pytest.mark.parametrize("n", [MAX_DOFS + 1, 150])
def test_every_source_has_the_dof_limit(n):
    with pytest.raises(ModelError, match=f"{n} moving joints; at most {MAX_DOFS}"):
        Robot(pin_chain(n))
    with pytest.raises(ModelError, match=f"at most {MAX_DOFS} moving joints"):
        load_robot(RobotDoc(mjcf=mjcf_chain(n)))


def test_the_memory_limit_is_a_setting(monkeypatch):
    model = pin_chain(48)
    assert check_model(model).analysis_bytes < max_build_bytes()
    monkeypatch.setenv("DYNMANIP_MAX_BUILD_GB", "0.3")
    with pytest.raises(ModelError, match=r"over the limit of 0\.3 GB"):
        Robot(model)
    for bad in ("abc", "-1", "inf", "nan"):
        monkeypatch.setenv("DYNMANIP_MAX_BUILD_GB", bad)
        with pytest.raises(ModelError, match="DYNMANIP_MAX_BUILD_GB"):
            Robot(model)


def test_every_example_robot_passes_the_gate():
    from optimizer.model.loader import _example_model, example_robot_names

    for name in ("talos", "solo12", "panda", "romeo", "tiago_dual", "human"):
        assert name in example_robot_names()
        model = _example_model(name)
        cost = check_model(model, nlp=True, name=name)
        assert cost.analysis_bytes + cost.nlp_bytes < max_build_bytes()


def test_the_estimate_bounds_a_measured_build(tmp_path):
    """A 48-joint chain's ``metrics`` (a fresh cache) peaks below the estimate, and above half."""
    (tmp_path / "chain.urdf").write_text(chain(48))
    command = [sys.executable, "-m", "optimizer.app.cli", "metrics", "--urdf",
               str(tmp_path / "chain.urdf"), "--point", "l48", "--quiet"]  # fmt: skip
    measure = (  # a fresh parent, so that the peak is this build's alone
        "import resource, subprocess, sys; done = subprocess.run(sys.argv[1:], "
        "capture_output=True); assert done.returncode == 0, done.stderr; "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024)"
    )
    done = subprocess.run(
        [sys.executable, "-c", measure, *command], capture_output=True, text=True, timeout=300,
        env={**os.environ, "DYNMANIP_CACHE_DIR": str(tmp_path / "cache")},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    peak = int(done.stdout)
    predicted = estimate(load_robot(RobotDoc(urdf=chain(48))).model).analysis_bytes
    assert 0.5 * predicted < peak < predicted


def test_the_service_refuses_a_first_build_longer_than_its_request_time():
    """A 40-joint chain's first optimisation would take minutes: 422 at once, not a 504."""
    from optimizer.app.service.app import create_app

    document = {
        "robot": {"urdf": chain(40)},
        "point": {"frame": "l40", "axes": ["x", "y"]},
        "objective": {"type": "length", "directions": [[1.0, 0.0]]},
    }

    async def ask():
        transport = httpx.ASGITransport(app=create_app(timeout=5.0))
        async with httpx.AsyncClient(transport=transport, base_url="http://test") as client:
            return await client.post("/v1/optimize", json={"problem": document, "starts": 1})

    answer = asyncio.run(asyncio.wait_for(ask(), 30))
    assert answer.status_code == 422, answer.text
    assert "over the time limit of 5 s" in answer.text
