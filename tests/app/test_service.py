"""The service end to end.

Real uvicorn servers on free loopback ports, round trips through the Python client and plain HTTP,
bad input, auth, solvers shared by structure, its OpenAPI document.
"""

import os
import pathlib

import httpx
import numpy as np
import pytest
from helpers import recheck
from service_helpers import TABLE3_BOTTOM, U60, free_port, start

from optimizer import Ellipsoid, Result, Tick
from optimizer.app.service import Client
from optimizer.app.service.client import ServiceError
from problems.optimization import example2

SOLO_STANDING = [0, 0, 0.24, 0, 0, 0, 1] + [0.0, 0.8, -1.6] * 4
SOLO_METRICS = {"robot": "solo12", "point": {"frame": "com", "axes": "xyz"}, "q": SOLO_STANDING}
#: Service subprocesses: the slow lane.
pytestmark = pytest.mark.slow


def test_client_round_trips(server):
    url, _ = server
    with Client(url) as client:
        assert client.health()["status"] == "ok"
        assert "planar_rrr" in client.robots() and "panda" in client.robots()
        assert client.robot("planar_rrr")["torque_limits"] == [0.5, 0.5, 0.5]
        e = client.dynamic_manipulability("planar_rrr", "tip", "xy", TABLE3_BOTTOM)
        assert isinstance(e, Ellipsoid)
        assert e.length(U60) == pytest.approx(3.1755, abs=5e-4)  # Table 3, d1
        for metric, value in (("d1", 3.1755), ("d2", 1.7778)):
            problem = example2(metric)
            result = client.optimize_configuration(problem)
            assert isinstance(result, Result)
            assert result.value == pytest.approx(value, abs=1e-3)
            recheck(problem, result)
        problem = example2("d1")
        targets = np.column_stack([np.linspace(0.5, 0.7, 5), np.linspace(1.5, 1.4, 5)])
        path = client.track(problem, targets)
        assert len(path) == 5 and all(r.success for r in path)
        for r, target in zip(path, targets, strict=True):
            recheck(problem, r, target)
        with client.resolver(problem) as resolver:
            ticks = [resolver.step() for _ in range(100)]
        assert isinstance(ticks[-1], Tick) and ticks[-1].status == "sqp"
        assert ticks[-1].value == pytest.approx(3.1755, abs=1e-3)


def test_plain_http(server):
    url, _ = server
    body = {
        "robot": "planar_rrr",
        "point": {"frame": "tip", "axes": "xy"},
        "q": TABLE3_BOTTOM,
        "direction": U60,
        "polytope": True,
    }
    r = httpx.post(url + "/v1/metrics", json=body, timeout=60)
    assert r.status_code == 200
    data = r.json()
    assert data["length"] == pytest.approx(3.1755, abs=5e-4)
    assert data["minimum_torques"]["norm"] == pytest.approx(0.2727, abs=5e-4)
    assert len(data["polytope"]["vertices"]) >= 4
    document = example2("d2").to_dict()
    r = httpx.post(url + "/v1/optimize", json={"problem": document, "starts": 16}, timeout=60)
    assert r.status_code == 200 and r.json()["value"] == pytest.approx(1.7778, abs=1e-3)
    openapi = httpx.get(url + "/openapi.json").json()
    assert {"/v1/optimize", "/v1/metrics", "/v1/track", "/v1/robots"} <= set(openapi["paths"])
    assert httpx.get(url + "/docs").status_code == 200
    assert "dynmanip_requests" in httpx.get(url + "/metrics").text


@pytest.mark.parametrize(
    "path, body, words",
    [
        ("/v1/optimize", {"problem": {"robot": "planar_rrr"}, "postion": 1}, "postion"),
        ("/v1/metrics", {"robot": "r2d2", "point": {"frame": "tip"}, "q": [0]}, "unknown robot"),
        ("/v1/metrics", {"robot": "planar_rrr", "point": {"frame": "hand"}, "q": [0, 0, 0]},
         "unknown frame"),
        ("/v1/metrics", {"robot": "planar_rrr", "point": {"frame": "tip"}, "q": [0, 0]}, "q"),
        ("/v1/optimize", {"problem": example2("d1").to_dict(), "starts": 10**9}, "starts"),
        ("/v1/metrics", {**SOLO_METRICS, "contacts": [{"frame": "FL_FOOT", "mu": -1}]}, "mu"),
        ("/v1/metrics", {**SOLO_METRICS, "contacts": [{"frame": "FL_FOOT", "normal": [0, 0, 1]}]},
         "bilateral"),
        ("/v1/metrics", {**SOLO_METRICS, "contacts": [{"frame": "FL_FOOT", "mu": 0.5,
                                                       "normal": [0, 0, 0]}]}, "normal"),
    ],
)  # fmt: skip
def test_bad_input_is_a_4xx_naming_the_field(server, path, body, words):
    url, _ = server
    r = httpx.post(url + path, json=body, timeout=60)
    assert r.status_code == 422, r.text
    assert words in r.text


def test_friction_contacts_capability_and_polytope(server):
    url, _ = server
    feet = [{"frame": f, "mu": 0.5} for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]
    body = {**SOLO_METRICS, "contacts": feet, "direction": [1, 0, 0], "polytope": True}
    r = httpx.post(url + "/v1/metrics", json=body, timeout=120)
    assert r.status_code == 200, r.text
    data = r.json()
    assert data["capability"]["value"] == pytest.approx(0.5 * 9.81, rel=1e-6)  # c = μ g
    reactions = np.array(data["capability"]["reactions"]).reshape(4, 3)
    assert np.all(reactions[:, 2] >= -1e-9)
    assert data["polytope"]["friction"] is True
    bilateral = httpx.post(url + "/v1/metrics", json={**body, "contacts": None}, timeout=120).json()
    assert bilateral["polytope"].get("friction") is None
    assert bilateral["capability"]["value"] > data["capability"]["value"] + 1.0
    from problems.optimization import solo12_friction_problem

    document = solo12_friction_problem(0.5, (0.0, 0.0, 1.0)).to_dict()
    r = httpx.post(url + "/v1/optimize", json={"problem": document, "starts": 2}, timeout=300)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["status"] == "optimal" and out["metrics"]["capability_lp"][0] == pytest.approx(
        out["value"], rel=1e-6
    )


def test_the_capability_over_track_and_the_websocket_resolver(server):
    """/v1/track and a resolver session take the capability; every tick's torques pass the LP."""
    from dataclasses import replace

    import problems
    from optimizer import Contact, Problem, track
    from optimizer.io.schema import RobotDoc
    from optimizer.objectives.capability import check_capability

    url, _ = server
    feet = [{"frame": f"foot_{s}", "axes": "xy", "mu": 0.6} for s in ("left", "right")]
    robot = problems.load_robot("planar_quadruped")
    robot = robot.with_contacts([Contact.planar(f["frame"], mu=0.6) for f in feet])
    problem = Problem(robot, robot.point("middle", "xy"))
    problem = replace(problem, robot_document=RobotDoc(name="planar_quadruped", contacts=feet))
    problem = problem.start_from(problems.quadruped_configuration(120.0, 150.0)).hold_contacts()
    problem = problem.maximize_capability([0.0, 1.0]).reach([0.0], "x")
    targets = [[0.0], [0.005], [0.01]]
    with Client(url) as client:
        path = client.track(problem, targets, starts=4)
        local = track(problem, targets=targets, starts=4)
        assert [r.status for r in path] == ["optimal"] * 3
        for remote, mine in zip(path, local, strict=True):
            assert remote.value == pytest.approx(mine.value, rel=1e-9)
        U = problem.parameters().columns
        with client.resolver(problem) as resolver:
            for i in range(10):
                tick = resolver.step(target=[0.01 * np.sin(i / 3)])
                assert tick.status == "sqp" and tick.torques.shape == (robot.k, 1)
                failures, _ = check_capability(problem, tick.q, tick.torques,
                                               np.array([tick.value]), U)  # fmt: skip
                assert failures == [], failures


@pytest.mark.parametrize("kind", ["yoshikawa", "minsingular", "invcondition", "asada"])
def test_the_manipulability_indices_over_optimize_track_and_the_resolver(server, kind):
    """Issue 30: each index through /v1/optimize, /v1/track and a WebSocket resolver session."""
    from optimizer import Resolver, optimize_configuration, track

    url, _ = server
    problem = example2("d1").maximize(kind).start_from(np.array([0.3, 0.8, 0.5]))
    local = optimize_configuration(problem, starts=8)
    targets = [[0.5, 1.5], [0.52, 1.48]]
    with Client(url) as client:
        remote = client.optimize_configuration(problem, starts=8)
        assert remote.status == "optimal" and remote.value == pytest.approx(local.value, rel=1e-9)
        path = client.track(problem, targets, starts=4)
        mine = track(problem, targets=targets, starts=4)
        assert [r.value for r in path] == pytest.approx([r.value for r in mine], rel=1e-9)
        here = Resolver(problem)
        with client.resolver(problem) as resolver:
            for _ in range(20):
                there, tick = resolver.step(), here.step()
                assert there.value == pytest.approx(tick.value, rel=1e-12, abs=1e-15)


def test_malformed_bodies(server):
    url, _ = server
    r = httpx.post(url + "/v1/metrics", content=b'{"robot": NaN}', timeout=10,
                   headers={"content-type": "application/json"})  # fmt: skip
    assert r.status_code == 422
    r = httpx.post(url + "/v1/metrics", content=b"x" * (2 * 1024 * 1024), timeout=10)
    assert r.status_code == 413


def test_auth(guarded, tmp_path):
    url, token, _, _ = guarded
    assert httpx.get(url + "/v1/health").status_code == 200
    assert httpx.get(url + "/v1/robots").status_code == 401
    wrong = {"Authorization": "Bearer nope"}
    assert httpx.get(url + "/v1/robots", headers=wrong).status_code == 401
    with Client(url, token=token) as client:
        assert "panda" in client.robots()
        with pytest.raises(ServiceError, match="401"):
            Client(url, token="nope").robots()
    # Beyond loopback without a token: refused at start-up (nothing is bound).
    process = start("--host", "0.0.0.0", "--port", str(free_port()))
    _, err = process.communicate(timeout=60)
    assert process.returncode == 1 and "--token-file" in err


def test_solvers_are_shared_by_structure(guarded):
    """Two requests that differ only in the target share one cached problem and its solvers."""
    url, token, _, _ = guarded
    headers = {"Authorization": f"Bearer {token}"}

    def hits() -> float:
        text = httpx.get(url + "/metrics", headers=headers).text
        lines = [line for line in text.splitlines() if 'cache="problems",outcome="hit"' in line]
        return float(lines[0].split()[-1]) if lines else 0.0

    document = example2("d1").to_dict()
    with Client(url, token=token) as client:
        first = client.optimize_configuration(document, starts=8)
        before = hits()
        second = client.optimize_configuration(document, starts=8, target=[0.6, 1.4])
    assert hits() == before + 1
    assert first.success and second.success
    problem = example2("d1")
    recheck(problem, second, [0.6, 1.4])


# -- schemathesis against the live OpenAPI document (bounded, CI-sized) --------------------------
def _pin_robot(body) -> None:
    """The robot of a generated body (``robot``, ``problem.robot``) set to ``planar_rrr``."""
    if not isinstance(body, dict):
        return
    if "robot" in body:
        body["robot"] = "planar_rrr"
    problem = body.get("problem")
    if isinstance(problem, dict) and "robot" in problem:
        problem["robot"] = "planar_rrr"


def test_the_api_against_its_openapi_document(server):
    """Every operation, with schemathesis-generated requests (valid and not).

    No 5xx, every status code and content type is documented, and every response matches its
    documented schema. A hook pins the robot of every generated body to ``planar_rrr``, so the
    requests get past the robot lookup into the solvers (where a ragged override once gave a 500).
    (A schema-valid request may still be refused with a 422 naming the field: an unknown frame, a
    wrong size; so schemathesis' positive-data-acceptance check does not apply.)
    """
    import schemathesis
    from hypothesis import HealthCheck, given, settings
    from schemathesis.checks import (
        content_type_conformance,
        not_a_server_error,
        response_schema_conformance,
        status_code_conformance,
    )

    checks = [
        not_a_server_error,
        status_code_conformance,
        content_type_conformance,
        response_schema_conformance,
    ]

    url, _ = server
    schema = schemathesis.openapi.from_url(url + "/openapi.json")
    examples = int(os.environ.get("DYNMANIP_SCHEMATHESIS_EXAMPLES", "25"))
    operations = [result.ok() for result in schema.get_all_operations()]
    assert len(operations) >= 6
    for operation in operations:

        @given(case=operation.as_strategy())
        @settings(max_examples=examples, deadline=None, suppress_health_check=list(HealthCheck))
        def check(case):
            _pin_robot(case.body)
            response = case.call(base_url=url, timeout=60)
            case.validate_response(response, checks=checks)

        check()


def test_any_robot_by_name_or_inline_urdf(server):
    import pathlib

    import example_robot_data

    url, _ = server
    urdf = pathlib.Path(example_robot_data.ROBOTS["ur5"]().df_path).read_text()
    document = {
        "robot": {"urdf": urdf},
        "point": {"frame": "tool0", "axes": "xyz"},
        "objective": {"type": "length", "directions": [[0.0, 0.0, 1.0]]},
        "reference": [0.0, -1.0, 1.0, -1.5, -1.5, 0.0],
    }
    with Client(url) as client:
        assert "go1" in client.robots()
        result = client.optimize_configuration(document, starts=4)
        assert result.success and result.value > 0
        go1 = client.metrics("go1", "base", "xyz", [0, 0, 0.3, 0, 0, 0, 1] + [0.0] * 12)
        assert all(np.isfinite(go1["radii"]))
        r = httpx.post(url + "/v1/optimize", json={"problem": {**document, "robot": {
            "urdf": "<robot name='x'><link"}}}, timeout=60)  # fmt: skip
        assert r.status_code == 422 and "urdf" in r.text


def test_documents_of_one_structure_keep_their_own_target_and_direction(server):
    """Two documents that differ only in the target share one solver, each solved for its own.

    Two documents that differ only in the target (or the direction) share one cached solver, and
    each is solved for its own: the tip ends at each document's target.
    """
    import pinocchio as pin

    url, _ = server
    model = example2("d1").robot.model
    data, tip = model.createData(), model.getFrameId("tip")
    targets = ([0.5, 1.5], [0.9, 1.1], [-0.6, 1.4])
    for _ in range(2):  # twice round: each worker meets every document after the first
        for target in targets:
            document = example2("d1").reach(target).to_dict()
            answer = httpx.post(url + "/v1/optimize", json={"problem": document, "starts": 4})
            assert answer.status_code == 200, answer.text
            q = np.array(answer.json()["q"])
            pin.framesForwardKinematics(model, data, q)
            np.testing.assert_allclose(data.oMf[tip].translation[:2], target, atol=1e-8)
    other = example2("d1").reach([0.9, 1.1]).to_dict()
    body = {"problem": other, "directions": [[1.0, 0.0], [0.0, 1.0]], "starts": 4}
    path = httpx.post(url + "/v1/track", json=body, timeout=60).json()
    for step in path:  # the document's target held while the direction turns
        pin.framesForwardKinematics(model, data, np.array(step["q"]))
        np.testing.assert_allclose(data.oMf[tip].translation[:2], [0.9, 1.1], atol=1e-8)
    turned = example2("d1").maximize_length([0.0, 1.0]).to_dict()
    best = httpx.post(url + "/v1/optimize", json={"problem": turned, "starts": 8}).json()
    local = example2("d1").maximize_length([0.0, 1.0])
    from optimizer import optimize_configuration

    assert best["value"] == pytest.approx(optimize_configuration(local, 8).value, rel=1e-9)


def test_design_endpoint_gives_the_library_s_design(server):
    import tomllib

    from optimizer.design import optimize_design
    from problems.design import rrr_design

    url, _ = server
    document = tomllib.loads(
        (pathlib.Path(__file__).parents[2] / "problems" / "designs" / "rrr.toml").read_text()
    )
    r = httpx.post(url + "/v1/design", json=document, timeout=120)
    assert r.status_code == 200, r.text
    data = r.json()
    design, tasks = rrr_design()
    expected = optimize_design(design, tasks)
    assert data["status"] == "optimal"
    assert data["value"] == pytest.approx(expected.value, rel=1e-9)
    np.testing.assert_allclose(list(data["parameters"].values()), expected.p, atol=1e-9)
    bad = {**document, "parameters": [{"field": "mass(link9)", "lower": 1, "upper": 2}]}
    r = httpx.post(url + "/v1/design", json=bad, timeout=60)
    assert r.status_code == 422 and "link9" in r.text
    r = httpx.post(url + "/v1/design", json={**document, "starts": 10**6}, timeout=60)
    assert r.status_code == 422 and "starts" in r.text
    assert "/v1/design" in httpx.get(url + "/openapi.json").json()["paths"]
