"""Flags that must be refused, not read as something else (issue 16, item 4's smaller gaps)."""

import numpy as np
import pytest
from helpers import run

from optimizer import DimensionError, InputError, torque_and_acceleration_region
from optimizer.app.cli import EXIT_ERROR


def test_empty_axes_are_not_xyz(capsys):
    code, out, err = run(capsys, "metrics", "--robot", "planar_rrr", "--point", "tip", "--axes",
                         "", "--q", 0.1, 0.2, 0.3)  # fmt: skip
    assert code == EXIT_ERROR and "axes" in err and not out


def test_an_empty_robot_name_is_not_every_robot(capsys):
    code, out, err = run(capsys, "robots", "")
    assert code == EXIT_ERROR and "unknown robot ''" in err and not out


def test_a_port_out_of_range_is_refused_before_anything_starts(capsys):
    code, _, err = run(capsys, "view", "example2_d1", "--port", 70000)
    assert code == EXIT_ERROR and "--port" in err and "65535" in err


def test_the_region_of_figs_2_and_3_checks_its_inputs():
    Jp, Jq, Wq = np.ones((2, 3)), np.eye(3), np.eye(3)
    with pytest.raises(DimensionError, match="torque_limits"):
        torque_and_acceleration_region(Jp, [1.0, 1.0], Jq, Wq)  # a raw numpy error before
    with pytest.raises(InputError, match="norm"):
        torque_and_acceleration_region(Jp, [1.0] * 3, Jq, Wq, norm=float("nan"))  # zeros before
    with pytest.raises(DimensionError, match="Jq"):
        torque_and_acceleration_region(Jp, [1.0] * 3, np.eye(2), Wq)
