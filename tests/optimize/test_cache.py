"""The compiled-problem cache the library owns.

Parameters passed, results that say what they were solved for, a bounded cache, and concurrent
callers (optimizer.optimize.solvers.cache).
"""

import threading

import numpy as np
import pinocchio as pin
import pytest

from optimizer import Resolver, optimize_configuration, track
from optimizer.caching import LRU
from optimizer.dynamics.ellipsoid import ellipsoid, state
from optimizer.optimize.solvers.cache import compiled_problem, problem_cache
from problems.optimization import example2


def tip(problem, q):
    model, data = problem.robot.model, problem.robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("tip")].translation[:2]


def d_along(problem, q, u):
    """D (eq 33) recomputed by the numeric core for the direction ``u``."""
    return ellipsoid(state(problem.robot, problem.point, q), problem.weighting).length(u)


def in_threads(work, count: int = 4) -> None:
    """``work(k)`` for k = 0 … count − 1, each in its own thread, all at once."""
    threads = [threading.Thread(target=work, args=(k,)) for k in range(count)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()


def test_problems_of_one_structure_share_one_compiled_problem():
    first, second = example2("d1"), example2("d1").reach([0.6, 1.4])
    assert compiled_problem(first) is compiled_problem(second)
    assert compiled_problem(example2("d2")) is not compiled_problem(first)


def test_a_result_says_what_it_was_solved_for():
    problem = example2("d1").maximize_length([1.0, 0.0])
    result = optimize_configuration(problem, starts=4, target=[0.6, 1.4], directions=[0, 2])
    np.testing.assert_array_equal(result.parameters.target, [0.6, 1.4])
    np.testing.assert_array_equal(result.parameters.directions, [[0.0], [1.0]])  # normalised
    data = result.to_dict()["parameters"]
    assert data == {"target": [0.6, 1.4], "directions": [[0.0, 1.0]]}
    np.testing.assert_allclose(tip(problem, result.q), [0.6, 1.4], atol=1e-8)
    assert result.value == pytest.approx(d_along(problem, result.q, [0.0, 1.0]), rel=1e-9)
    path = track(problem, [[0.6, 1.4], [0.62, 1.38]])
    np.testing.assert_array_equal(path[1].parameters.target, [0.62, 1.38])


def test_interleaved_problems_of_one_structure_from_four_threads():
    """Two problems of one structure, solved interleaved from 4 threads.

    Two problems of one structure with different targets and directions, solved interleaved from 4
    threads (100 solves): each result meets its own target (numeric pinocchio), and its value is d
    recomputed for its own direction.
    """
    a = example2("d1")
    b = example2("d1").reach([0.8, 1.2]).maximize_length([1.0, 0.0])
    assert a.structure_key() == b.structure_key()
    expected = {}
    for p in (a, b):
        expected[id(p)] = optimize_configuration(p, starts=4).value
    failures: list[str] = []

    def solve(k: int) -> None:
        for i in range(25):
            p = (a, b)[(i + k) % 2]
            r = optimize_configuration(p, starts=4)
            u = np.array(p.objective.directions[0])
            if not r.success:
                failures.append(f"{k}/{i}: {r.status}")
            elif np.abs(tip(p, r.q) - p.target).max() > 1e-8:
                failures.append(f"{k}/{i}: the tip misses its target")
            elif abs(r.value - d_along(p, r.q, u)) > 1e-9 * r.value:
                failures.append(f"{k}/{i}: the value is not d along its own direction")
            elif r.value != pytest.approx(expected[id(p)], rel=1e-9):
                failures.append(f"{k}/{i}: {r.value} differs from the serial {expected[id(p)]}")

    in_threads(solve)
    assert not failures, failures[:5]


def test_four_structures_of_one_robot_from_four_threads_equal_the_serial_answers():
    """Four structures of one robot (four references) share one compiled library file.

    4 threads × 250 solves each, interleaved, give exactly the serial answers and no crash (the
    shared library's generated solver keeps static memory: before, this crashed with SIGSEGV).
    """
    references = ([1.6, 0.0, 0.0], [1.2, 0.3, -0.4], [2.0, -0.5, 0.2], [0.9, 0.6, 0.6])
    problems = [example2("d1").start_from(r) for r in references]
    assert len({p.structure_key() for p in problems}) == 4
    serial = [optimize_configuration(p, starts=8, screen=2) for p in problems]
    failures: list[str] = []

    def solve(k: int) -> None:
        for i in range(250):
            j = (i + k) % 4
            r = optimize_configuration(problems[j], starts=8, screen=2)
            if r.value != serial[j].value or not np.array_equal(r.q, serial[j].q):
                failures.append(f"thread {k}, solve {i}: {r.value} != {serial[j].value}")

    in_threads(solve)
    assert not failures, failures[:5]


def test_resolvers_of_one_structure_from_four_threads():
    """Four resolvers of one structure, ticking at once, each reach their own target.

    Four resolvers (four control loops) of one structure, ticking at once, each reach their own
    target: the compiled tick is shared and thread-safe.
    """
    targets = ([0.5, 1.5], [0.7, 1.3], [0.3, 1.6], [0.9, 1.0])
    errors: dict[int, float] = {}

    def loop(k: int) -> None:
        problem = example2("d1").reach(targets[k])
        resolver = Resolver(problem)
        for _ in range(150):
            tick = resolver.step()
        errors[k] = float(np.abs(tip(problem, tick.q) - targets[k]).max())

    in_threads(loop)
    assert len(errors) == 4 and max(errors.values()) < 1e-8, errors


@pytest.mark.slow  # 100 structures compiled: a load test
def test_the_cache_stays_within_its_bound(monkeypatch):
    """100 distinct structures solved.

    The cache never holds more than its bound, and the problems solved last are the ones kept.
    """
    import optimizer.optimize.solvers.cache as cache

    monkeypatch.setattr(cache, "_cache", LRU(8))
    base = example2("d1")
    sizes = []
    for i in range(100):
        problem = base.start_from([1.0 + 0.01 * i, 0.0, 0.0])
        result = optimize_configuration(problem, starts=1, screen=1)
        assert result.success
        sizes.append(len(problem_cache()))
    assert max(sizes) == 8 and sizes[-1] == 8
    assert problem_cache().misses == 100
    last = base.start_from([1.99, 0.0, 0.0])
    before = problem_cache().hits
    compiled_problem(last)
    assert problem_cache().hits == before + 1


def test_lru_builds_each_value_once_for_concurrent_callers():
    cache: LRU[int] = LRU(4)
    built = []
    gate = threading.Event()

    def build():
        gate.wait(5)
        built.append(1)
        return 42

    out = []
    threads = [threading.Thread(target=lambda: out.append(cache.get("k", build))) for _ in range(4)]
    for t in threads:
        t.start()
    gate.set()
    for t in threads:
        t.join()
    assert out == [42] * 4 and len(built) == 1
    with pytest.raises(ZeroDivisionError):
        cache.get("bad", lambda: 1 / 0)
    assert cache.get("bad", lambda: 7) == 7  # a failed build leaves nothing behind


@pytest.mark.slow  # 100 structures compiled: a load test
def test_the_cache_is_bounded_in_memory_and_gives_it_back(monkeypatch):
    """Issue 16: the problem cache is bounded in memory, not only in count.

    Issue 16: an LRU of 32 problems did not bound memory (a worker grew 197 MiB → 2.5 GiB over 260
    structures; a Talos problem holds about 2 GiB). With a 48 MiB bound, 100 distinct structures
    (about 4 MiB each) leave the process at most the bound (plus slack) larger, and the entries kept
    weigh about the bound.
    """
    import optimizer.optimize.solvers.cache as cache
    from optimizer.caching import resident_bytes

    bound = 48 * 2**20
    monkeypatch.setattr(cache, "_cache", LRU(32, max_bytes=bound, weigh=lambda e: e.nbytes))
    base = example2("d1")
    optimize_configuration(base, starts=1, screen=1)  # the compiled libraries, loaded once
    before = resident_bytes()
    for i in range(100):
        result = optimize_configuration(base.start_from([1.0 + 0.01 * i, 0.0, 0.0]), starts=1,
                                        screen=1)  # fmt: skip
        assert result.success
    grown = resident_bytes() - before
    kept = problem_cache()
    assert len(kept) < 32  # the memory bound, not the count, decided
    assert kept.bytes() <= bound + max(e.nbytes for e in kept._items.values())
    assert grown <= bound + 32 * 2**20, f"{grown / 2**20:.0f} MiB"


def test_parts_build_side_by_side_and_once(monkeypatch):
    """``prepare`` builds a part in the background while another builds in the foreground.

    Per-part locks: the screening and the SQP engine (two C compilers on a first call) overlap in
    time, each is built once, and a background failure reaches the part's first user.
    """
    import time

    import optimizer.optimize.solvers.cache as cache
    import optimizer.optimize.solvers.screening as screening

    spans: dict[str, list[float]] = {"sqp": [], "screen": []}

    def slow(name):
        def build(nlp):
            start = time.perf_counter()
            time.sleep(0.5)
            spans[name].append((start, time.perf_counter()))
            return name

        return build

    monkeypatch.setattr(cache, "SQPEngine", slow("sqp"))
    monkeypatch.setattr(screening, "Screen", slow("screen"))
    compiled = cache.CompiledProblem(example2("d1"))
    compiled.prepare("sqp")
    assert compiled.screen == "screen" and compiled.sqp == "sqp"
    compiled.prepare("sqp")  # built: nothing starts again
    assert compiled.sqp == "sqp"
    (a0, a1), (b0, b1) = spans["sqp"][0], spans["screen"][0]
    assert len(spans["sqp"]) == len(spans["screen"]) == 1
    assert a0 < b1 and b0 < a1, "the two builds did not overlap"

    def broken(nlp):
        raise RuntimeError("the compiler failed")

    monkeypatch.setattr(cache, "SQPEngine", broken)
    fresh = cache.CompiledProblem(example2("d1"))
    fresh.prepare("sqp")
    with pytest.raises(RuntimeError, match="the compiler failed"):
        _ = fresh.sqp


def test_lookups_are_counted_for_the_service():
    """The service's caches are this LRU: each lookup reports a hit, or a miss when it builds."""
    seen = []
    cache = LRU(2, on_lookup=seen.append)
    assert cache.get("a", lambda: 1) == 1 and cache.get("a", lambda: 2) == 1
    cache.get("b", lambda: 3)
    cache.get("c", lambda: 4)  # "a" is dropped: the least recently used
    assert cache.get("a", lambda: 5) == 5
    assert seen == [False, True, False, False, False]
