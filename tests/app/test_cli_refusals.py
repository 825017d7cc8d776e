"""Flags that would be ignored are refused, naming the flag (issue 28, items 7–9)."""

import pathlib

import pytest
from helpers import run

from optimizer.app.cli import EXIT_ERROR

DESIGNS = pathlib.Path(__file__).parents[2] / "problems" / "designs"


@pytest.mark.parametrize(
    ("extra", "flag"),
    [
        (["--objective", "capability"], "--objective"),
        (["--sole", "0.2", "0.1"], "--sole"),
        (["--mu", "0.5"], "--mu"),
        (["--contact", "tip:xy"], "--contact"),
        (["--point", "tip"], "--point"),
        (["--torque-limits", "5"], "--torque-limits"),
    ],
)
def test_problem_building_flags_with_a_problem_are_refused(capsys, extra, flag):
    code, out, err = run(capsys, "optimize", "example2_d1", "--starts", "1", *extra)
    assert code == EXIT_ERROR and out == ""
    assert err.split(":")[0].endswith(flag) or f"{flag}:" in err, err


def test_sole_without_mu_is_refused(capsys):
    code, _, err = run(capsys, "optimize", "--robot", "talos", "--point", "com",
                       "--direction", "0", "0", "1", "--sole", "0.2", "0.1")  # fmt: skip
    assert code == EXIT_ERROR and "--sole" in err and "--mu" in err


def test_sole_on_point_contacts_is_refused(capsys):
    code, _, err = run(capsys, "metrics", "--robot", "solo12", "--point", "com", "--mu", "0.5",
                       "--sole", "0.2", "0.1")  # fmt: skip
    assert code == EXIT_ERROR and "--sole" in err and "six axes" in err


def test_a_one_parameter_design_with_png_is_refused_before_solving(capsys, tmp_path):
    text = (DESIGNS / "rrr.toml").read_text()
    one = text.split("[[parameters]]")
    doc = one[0] + "[[parameters]]" + one[1] + "[[tasks]]" + text.split("[[tasks]]", 1)[1]
    spec = tmp_path / "one.toml"
    spec.write_text(doc)
    code, out, err = run(capsys, "design", str(spec), "--png", str(tmp_path / "d.png"))
    assert code == EXIT_ERROR and out == "" and "--png" in err and "two parameters" in err
    assert "verifying" not in err and "nominal" not in err  # nothing was solved
    code, out, err = run(capsys, "design", str(spec))  # the same document solves without --png
    assert code == 0, err
