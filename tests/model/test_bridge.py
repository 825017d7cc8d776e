"""The Pinocchio-on-casadi::SX bridge against numeric pinocchio to 1e-9, and its caches.

Module under test: ``optimizer.model.bridge``.
"""

import os
import pathlib
import subprocess
import sys
import textwrap

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from helpers import ready_robot

ROBOTS = ["planar_rrr", "planar_quadruped", "panda", "talos"]


def close(a, b, rtol=1e-9):
    """Equal to ``rtol`` relative to the largest entry of the reference."""
    a = a.full() if isinstance(a, ca.DM) else np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float).reshape(a.shape)
    scale = max(1.0, np.abs(b).max())
    assert np.abs(a - b).max() <= rtol * scale, np.abs(a - b).max() / scale


def frames_of(robot):
    names = [c.frame for c in robot.contacts]
    return [*names, robot.frames[-1]]


@pytest.mark.parametrize("name", ROBOTS)
def test_dynamics_equal_pinocchio(name, rng):
    robot = ready_robot(name)
    model, data, s = robot.model, robot.model.createData(), robot.symbolic
    for _ in range(3):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        close(s.M(q), M)
        close(s.Minv(q), np.linalg.inv(M))
        close(s.h(q, v), pin.nonLinearEffects(model, data, q, v))


@pytest.mark.parametrize("name", ROBOTS)
def test_kinematics_equal_pinocchio(name, rng):
    robot = ready_robot(name)
    model, data, s = robot.model, robot.model.createData(), robot.symbolic
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(3):
        q = robot.random_configuration(rng)
        v = rng.normal(size=robot.nv)
        pin.forwardKinematics(model, data, q, v, np.zeros(robot.nv))
        pin.updateFramePlacements(model, data)
        for frame in frames_of(robot):
            fid = model.getFrameId(frame)
            position, rotation, jacobian, bias = s.frame(frame)(q, v)
            close(position, data.oMf[fid].translation)
            close(rotation, data.oMf[fid].rotation)
            a = pin.getFrameClassicalAcceleration(model, data, fid, lwa)
            close(bias, np.concatenate([a.linear, a.angular]))
            close(jacobian, pin.computeFrameJacobian(model, model.createData(), q, fid, lwa))
        com, com_jacobian, com_bias = s.com(q, v)
        pin.centerOfMass(model, data, q, v, np.zeros(robot.nv))
        close(com, data.com[0])
        close(com_bias, data.acom[0])
        close(com_jacobian, pin.jacobianCenterOfMass(model, model.createData(), q))
        dq = rng.normal(size=robot.nv)
        q1 = pin.integrate(model, q, dq)
        close(s.integrate(q, dq), q1)
        close(s.difference(q, q1), pin.difference(model, q, q1))


@pytest.mark.parametrize("name", ROBOTS)
def test_derivatives_equal_finite_differences(name, rng):
    """Casadi's Jacobians in the tangent space against central differences.

    Casadi's Jacobian of M, h and the last frame's Jacobian, in the tangent space (through
    ``integrate``), against central differences of numeric pinocchio.
    """
    robot = ready_robot(name)
    model, data, s = robot.model, robot.model.createData(), robot.symbolic
    frame = frames_of(robot)[-1]
    fid = model.getFrameId(frame)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    q0 = robot.random_configuration(rng)
    v0 = rng.normal(size=robot.nv)
    dq = ca.SX.sym("dq", robot.nv)
    q = s.integrate(q0, dq)
    outputs = ca.vertcat(ca.vec(s.M(q)), s.h(q, v0), ca.vec(s.frame(frame)(q, v0)[2]))
    jac = ca.Function("tangent_jacobian", [dq], [ca.jacobian(outputs, dq)])(np.zeros(robot.nv))

    def numeric(qq):
        M = pin.crba(model, data, qq)
        M = np.triu(M) + np.triu(M, 1).T
        J = pin.computeFrameJacobian(model, data, qq, fid, lwa)
        h = pin.nonLinearEffects(model, data, qq, v0)
        return np.concatenate([M.ravel(order="F"), h, J.ravel(order="F")])

    eps = 1e-6
    fd = np.column_stack(
        [
            (
                numeric(pin.integrate(model, q0, eps * e))
                - numeric(pin.integrate(model, q0, -eps * e))
            )
            / (2 * eps)
            for e in np.eye(robot.nv)
        ]
    )
    close(jac, fd, rtol=1e-6)


def test_second_process_loads_the_cache_without_building(tmp_path):
    script = textwrap.dedent(
        """
        import numpy as np, optimizer, problems
        robot = problems.planar_quadruped()
        s = robot.symbolic
        s.frame("foot_left")
        print(optimizer.build_count(), float(s.M(np.arange(8.0))[0, 0]))
        """
    )
    env = dict(os.environ, DYNMANIP_CACHE_DIR=str(tmp_path))
    runs = [
        subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
        ).stdout.split()
        for _ in range(2)
    ]
    assert int(runs[0][0]) >= 1  # the first process built the functions
    assert int(runs[1][0]) == 0  # the second only loaded them
    assert runs[0][1] == runs[1][1]
    assert any(pathlib.Path(tmp_path).rglob("M.casadi"))
