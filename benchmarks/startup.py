"""Start-up times as ratios against importing casadi and pinocchio, measured in the same run.

    python benchmarks/startup.py [--repeat 7]

Each command runs in a fresh interpreter; the median of ``--repeat`` runs is reported.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "import casadi, pinocchio (the baseline)": [sys.executable, "-c", "import casadi, pinocchio"],
    "import optimizer": [sys.executable, "-c", "import optimizer"],
    "from optimizer import Problem, optimize_configuration": [
        sys.executable, "-c", "from optimizer import Problem, optimize_configuration"],
    "dynmanip --help": [shutil.which("dynmanip") or "dynmanip", "--help"],
    "dynmanip optimize --steps (an argument error)": [
        shutil.which("dynmanip") or "dynmanip", "optimize", "--steps"],
}  # fmt: skip


def median_time(command: list[str], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, capture_output=True, check=False)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    times = {name: median_time(command, args.repeat) for name, command in COMMANDS.items()}
    base = next(iter(times.values()))
    for name, t in times.items():
        print(f"{name:<55} {t * 1e3:8.0f} ms  {t / base:5.2f}x the baseline")


if __name__ == "__main__":
    main()
