"""Documents: misspelt keys and malformed files are typed errors naming the field.

Modules under test: ``optimizer.io.schema`` and ``optimizer.io.documents``.
"""

import pytest
from helpers import run

from optimizer import (
    Problem,
    ProblemError,
    SchemaError,
)
from optimizer.app.cli import EXIT_ERROR
from problems import ROBOTS
from problems.optimization import example2


# 9 ------------------------------------------------------------------------------------------
def test_09_misspelt_keys_are_errors(tmp_path):
    document = example2("d1").to_dict()
    document["postion"] = document.pop("position")
    with pytest.raises(SchemaError, match=r"postion: unknown key"):
        Problem.from_dict(document, ROBOTS)
    document = example2("d2").to_dict()
    document["weighting"]["nrom"] = 2.0
    with pytest.raises(SchemaError, match=r"weighting\.nrom: unknown key"):
        Problem.from_dict(document, ROBOTS)
    from optimizer.sweep.run import SweepError, SweepSpec

    with pytest.raises(SweepError, match=r"compute.weighting"):
        SweepSpec(
            factory="problems:planar_rrr_design",
            parameters={"l1": [1.0]},
            compute={"kind": "metrics", "point": "tip", "axes": "xy", "direction": [1, 0],
                     "weighting": "acceleratoin"},
        )  # fmt: skip


# 16, 17 -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "content",
    [
        b'{"robot": "planar_rrr", "point": {"frame": "tip"}, "objective": {"directions": [[1, 0]]},'
        b' "reference": "abc"}',
        b"\xff\xfe\x00",
        b"[" * 200_000 + b"]" * 200_000,
        b'{"robot": "planar_rrr"}',
    ],
)
def test_16_17_malformed_files(tmp_path, capsys, content):
    path = tmp_path / "p.json"
    path.write_bytes(content)
    with pytest.raises(ProblemError):
        Problem.load(path, ROBOTS)
    code, _, err = run(capsys, "optimize", path)
    assert code == EXIT_ERROR and "Traceback" not in err and "internal error" not in err
    code, _, err = run(capsys, "optimize", tmp_path)  # a folder
    assert code == EXIT_ERROR and "not a regular file" in err
