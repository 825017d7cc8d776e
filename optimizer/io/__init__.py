"""Documents in and data out.

The strict pydantic schema of problem files, sweep specs and robot tables, reading document files
within their limits, and numbers as strict JSON.
"""

from .parsing import parse
from .plain import plain
from .schema import ProblemDoc, RobotDoc, SweepDoc, json_schema

__all__ = ["ProblemDoc", "RobotDoc", "SweepDoc", "json_schema", "parse", "plain"]
