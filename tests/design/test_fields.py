"""Design fields parsed in linear time (issue 28, item 3), and what they parse to."""

import time

import pytest

from optimizer import DesignError
from optimizer.design import Field, parse_field


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("length(joint2)", Field("length", "joint2")),
        ("  length ( joint2 , y , stretch ) ", Field("length", "joint2", "y", True)),
        ("length(joint2, stretch)", Field("length", "joint2", None, True)),
        ("com(link3, x)", Field("com", "link3", "x")),
        ("gear(panda_joint1)", Field("gear", "panda_joint1")),
    ],
)
def test_fields_parse(text, field):
    assert parse_field(text) == field


@pytest.mark.parametrize(
    "text",
    ["length(", "length()", "length(a,)", "length(a, x, y, z)", "length((a))", "(a)",
     "length(a) x", "len gth(a)", "length(a, q)", "length(a, x, y)", ""],
)  # fmt: skip
def test_malformed_fields_are_refused(text):
    with pytest.raises(DesignError, match="parameters"):
        parse_field(text)


def _adversarial(n: int) -> list[str]:
    """Malformed fields that made the old regular expression backtrack (cubic in n)."""
    return [
        "length(" + " " * n + "x",
        "length(" + "a " * (n // 2) + ",",
        "length(x," + " " * n + "y," + " " * n + "z",
        "length(" + "a," * (n // 2),
        "(" * n,
        "length" + " " * n + "(",
    ]


def _time(texts) -> float:
    start = time.perf_counter()
    for text in texts:
        with pytest.raises(DesignError):
            parse_field(text)
    return time.perf_counter() - start


def test_malformed_fields_are_refused_in_linear_time():
    """10× longer adversarial strings cost well under 10²× (the old parser: 10³×, 28 s at 1 000).

    A ratio of two runs in this process, not a timed bound.
    """
    small = min(_time(_adversarial(200)) for _ in range(5))
    large = min(_time(_adversarial(2_000)) for _ in range(3))
    assert large < 40 * max(small, 2e-5)
