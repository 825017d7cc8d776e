"""Friction contacts on the command line: --mu, --contact FRAME:AXES:mu=..., --objective."""

import numpy as np
import pytest
from helpers import run, strict_json

SOLO = ["--robot", "solo12", "--point", "com", "--q", 0, 0, 0.24, 0, 0, 0, 1,
        *[0.0, 0.8, -1.6] * 4]  # fmt: skip


def test_mu_gives_the_named_robot_friction_feet(capsys):
    code, out, _ = run(capsys, "metrics", *SOLO, "--direction", 1, 0, 0, "--mu", 0.5, "--polytope")
    assert code == 0
    friction = strict_json(out)
    assert friction["capability"]["value"] == pytest.approx(0.5 * 9.81, rel=1e-6)
    code, out, _ = run(capsys, "metrics", *SOLO, "--direction", 1, 0, 0, "--polytope")
    bilateral = strict_json(out)
    normals = np.array(bilateral["polytope"]["normals"])
    inside = np.array(friction["polytope"]["vertices"]) @ normals.T
    assert np.all(inside <= np.array(bilateral["polytope"]["offsets"]) + 1e-7)


def test_contact_flags_take_friction_keys(capsys):
    feet = [f"{f}:xyz:mu=0.4,fmin=0.5" for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]
    contacts = [x for f in feet for x in ("--contact", f)]
    code, out, _ = run(capsys, "metrics", *SOLO, *contacts, "--direction", 1, 0, 0)
    assert code == 0
    data = strict_json(out)
    assert data["capability"]["value"] <= 0.4 * 9.81 + 1e-9
    assert min(np.array(data["capability"]["reactions"])[2::3]) >= 0.5 - 1e-7


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("FL_FOOT:xyz:mu=0", "mu"),
        ("FL_FOOT:xyz:friction=1", "KEY=VALUE"),
        ("FL_FOOT:xyz:mu=x", "not a number"),
        ("FL_FOOT:xyz:normal=0/0/1", "bilateral"),
        ("FL_FOOT:x:mu=0.5", "mu"),
    ],
)
def test_bad_friction_flags_name_the_flag(capsys, spec, words):
    code, _, err = run(capsys, "metrics", *SOLO, "--contact", spec)
    assert code == 1 and "--contact" in err and words in err


def test_optimize_the_capability_from_flags(capsys):
    code, out, _ = run(capsys, "optimize", "--robot", "planar_quadruped", "--mu", 0.6, "--point",
                       "middle", "--axes", "xy", "--direction", 0, 1, "--objective", "capability",
                       "--starts", 3, "--quiet")  # fmt: skip
    assert code == 0
    result = strict_json(out)
    assert result["status"] == "optimal"
    assert result["value"] == pytest.approx(result["metrics"]["capability_lp"][0], rel=1e-6)


def test_schema_documents_the_friction_model(capsys):
    code, out, _ = run(capsys, "schema", "problem")
    assert code == 0
    schema = strict_json(out)
    contact = schema["$defs"]["ContactDoc"]["properties"]
    assert {"mu", "normal", "fmin", "sole", "edges"} <= set(contact)
    assert "capability" in str(schema["$defs"]["ObjectiveDoc"])


def test_surface_contacts_take_their_sole_from_the_flags(capsys):
    from problems.robots import _load

    q = _load("talos").q0
    talos = ["--robot", "talos", "--point", "com", "--q", *q, "--direction", 1, 0, 0]
    code, _, err = run(capsys, "metrics", *talos, "--mu", 0.5)
    assert code == 1 and "--sole LX LY" in err
    code, out, _ = run(capsys, "metrics", *talos, "--mu", 0.5, "--sole", 0.2, 0.1)
    assert code == 0
    assert strict_json(out)["capability"]["value"] <= 0.5 * 9.81 * (1 + 1e-5)
