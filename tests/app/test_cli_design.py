"""dynmanip design: a design document solved, verified and drawn; bad documents refused."""

import json
import pathlib

import pytest
from helpers import run

from optimizer.app.cli import EXIT_ERROR
from optimizer.design import optimize_design
from problems.design import rrr_design

DESIGNS = pathlib.Path(__file__).parents[2] / "problems" / "designs"


def test_the_rrr_document_gives_the_library_s_design_and_a_picture(capsys, tmp_path):
    png = tmp_path / "design.png"
    code, out, err = run(capsys, "design", str(DESIGNS / "rrr.toml"), "--png", str(png))
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "optimal"
    design, tasks = rrr_design()  # the same design as the ready problem, in Python
    expected = optimize_design(design, tasks)
    assert data["value"] == pytest.approx(expected.value, rel=1e-9)
    assert list(data["parameters"]) == list(design.names)
    assert png.stat().st_size > 10_000
    assert "verifying p* on a rebuilt model" in err  # progress on standard error


def test_bad_design_documents_name_the_field(capsys, tmp_path):
    text = (DESIGNS / "rrr.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('field = "length(joint2, stretch)"', 'field = "length(joint9)"', 1))
    code, _, err = run(capsys, "design", str(bad))
    assert code == EXIT_ERROR and "parameters" in err and "joint9" in err
    bad.write_text(text.replace("upper = 1.5", "upper = 0.8", 1))
    code, _, err = run(capsys, "design", str(bad))
    assert code == EXIT_ERROR and "exclude the nominal value" in err
    bad.write_text(text.replace('objective = "worst"', 'objective = "best"'))
    code, _, err = run(capsys, "design", str(bad))
    assert code == EXIT_ERROR and "objective" in err
    bad.write_text(text + '\n[[tasks]]\npoint = { frame = "hand", axes = "xy" }\n'
                   'objective = { type = "length", directions = [[1.0, 0.0]] }\n')
    code, _, err = run(capsys, "design", str(bad))
    assert code == EXIT_ERROR and "tasks[3]" in err and "hand" in err
