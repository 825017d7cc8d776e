"""The paper-vs-dynmanip report.

Every cell of Tables 1, 2 and 3 with the paper's value, dynmanip's value and the difference, and a
flag where the paper contradicts its own equations. ``dynmanip reproduce --out DIR`` writes it as
``DIR/report.json`` and ``DIR/report.md``.
"""

from __future__ import annotations

import json
import pathlib

from .example1 import TABLE1, TABLE2
from .paper import FIG5_DIRECTIONS_DEG, table3, tables12

#: Table 3 as published.
TABLE3 = {"top": {"d1": 1.80, "d2": 1.78, "tau": 0.48, "tau_Minv": 0.32},
          "bottom": {"d1": 3.18, "d2": 1.56, "tau": 0.27, "tau_Minv": 0.63}}  # fmt: skip
QDD = {"top": (0.12, 0.23, -1.23), "bottom": (0.53, -1.14, 1.99)}
#: Cells where the paper contradicts its own equations, and why.
CONTRADICTIONS = {
    ("3", "top", "tau_Minv"): "d2 = 1/‖τ‖_M⁻¹ (Wτ = M⁻¹ here): 1/1.78 = 0.5618, not 0.32",
    ("3", "bottom", "tau_Minv"): "d2 = 1/‖τ‖_M⁻¹: 1/1.56 = 0.6410, not 0.63",
    ("3", "top", "qdd[0]"): "q̈ = Jq τ gives −0.119: the paper lost the sign",
}
NAMES = {"tau": "‖τ‖", "d1": "d1", "tau_Minv": "‖τ‖_M⁻¹", "d2": "d2"}


def cells() -> list[dict]:
    """Every cell: table, row, column, paper, dynmanip, difference, relative difference, flag."""
    out = []

    def add(table, row, column, paper, ours):
        flag = CONTRADICTIONS.get((table, row, column))
        out.append({
            "table": table, "row": row, "column": column, "paper": paper,
            "dynmanip": round(float(ours), 6), "difference": round(float(ours) - paper, 6),
            "relative": round((float(ours) - paper) / paper, 6) if paper else None,
            "contradiction": flag,
        })  # fmt: skip

    for r in tables12():
        plot, deg = r["plot"], r["direction_deg"]
        j = FIG5_DIRECTIONS_DEG.index(deg)
        row = f"plot {plot}, {deg:.0f}°"
        add("1", row, "tau", TABLE1[plot - 1][j][0], r["tau"])
        add("1", row, "d1", TABLE1[plot - 1][j][1], r["d1"])
        add("2", row, "tau_Minv", TABLE2[plot - 1][j][0], r["tau_Minv"])
        add("2", row, "d2", TABLE2[plot - 1][j][1], r["d2"])
    for row, values in table3().items():
        for column in ("d1", "d2", "tau", "tau_Minv"):
            add("3", row, column, TABLE3[row][column], values[column])
        for i, paper in enumerate(QDD[row]):
            add("3", row, f"qdd[{i}]", paper, values["qdd"][i])
    return out


def worst(rows: list[dict]) -> dict:
    """The cell with the largest relative difference among those the paper does not contradict."""
    return max((c for c in rows if not c["contradiction"]), key=lambda c: abs(c["relative"]))


def write(out: pathlib.Path) -> list[pathlib.Path]:
    """``report.json`` and ``report.md`` in ``out``."""
    rows = cells()
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / "report.json", out / "report.md"
    json_path.write_text(json.dumps({"cells": rows, "worst": worst(rows)}, indent=2))
    lines = ["# The paper's tables against dynmanip", "",
             "Tables 1–2 at the configurations recovered from the tables themselves "
             "(problems/example1.py); Table 3 at the optima of Example II.", "",
             "| table | row | column | paper | dynmanip | Δ | Δ/paper | note |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for c in rows:
        name = NAMES.get(c["column"], c["column"])
        note = f"**contradiction:** {c['contradiction']}" if c["contradiction"] else ""
        lines.append(f"| {c['table']} | {c['row']} | {name} | {c['paper']:.2f} | "
                     f"{c['dynmanip']:.4f} | {c['difference']:+.4f} | {c['relative']:+.1%} | "
                     f"{note} |")  # fmt: skip
    w = worst(rows)
    lines += ["", f"Worst cell the paper does not contradict: Table {w['table']}, {w['row']}, "
              f"{NAMES.get(w['column'], w['column'])}: {w['relative']:+.1%}."]  # fmt: skip
    md_path.write_text("\n".join(lines) + "\n")
    return [json_path, md_path]
