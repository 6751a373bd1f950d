"""Small helpers for the generated markdown reports under ``docs/results/``."""

from __future__ import annotations

import numpy as np
import pandas as pd


def markdown_table(df: pd.DataFrame, floatfmt: str = ".4g", missing: str = "n/a") -> str:
    """A GitHub markdown table of ``df``; floats formatted with ``floatfmt``, a missing value (NaN) as ``missing``
    (issue 38 item 7: a report's table printed `nan` where its text says what is missing)."""
    cols = list(df.columns)
    lines = ["| " + " | ".join(str(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            if isinstance(v, (float, np.floating)):
                cells.append(missing if np.isnan(v) else format(v, floatfmt))
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    if any(str(c) == "rms" or str(c).endswith("_rms") for c in cols):
        lines += ["", RMS_NOTE]
    return "\n".join(lines)


#: said under every table with an ``rms`` column: the thesis's rms is not taken about zero
RMS_NOTE = (
    "_rms: the standard deviation about the average (eq. 6.9), as the thesis defines it, not the root mean square._"
)


# --------------------------------------------------------------------------- verdicts
# A comparison with the thesis states its criterion and computes its verdict from the numbers; no verdict is typed
# into a report.


def within(ours: float, thesis: float, rel_tol: float, against: str = "thesis") -> str:
    """'agrees' when |ours / thesis - 1| <= rel_tol, with the criterion and the measured ratio; ``against`` names
    the source of the value compared with ('thesis', 'record')."""
    if not (np.isfinite(ours) and np.isfinite(thesis) and thesis != 0):
        return "not compared (no value)"
    ratio = ours / thesis
    ok = abs(ratio - 1) <= rel_tol
    side = "" if ok else (", ours larger" if ratio > 1 else ", ours smaller")
    return (
        f"{'agrees' if ok else 'disagrees'}{side} (criterion abs(ours/{against} - 1) <= {100 * rel_tol:g} %; "
        f"ours/{against} = {ratio:.3g})"
    )


def at_most(value: float, bound: float, what: str = "") -> str:
    """'agrees' when value <= bound (a stated reading of a qualitative claim)."""
    if not np.isfinite(value):
        return "not compared (no value)"
    ok = value <= bound
    return f"{'agrees' if ok else 'disagrees'} (criterion {what or 'value'} <= {bound:g}; measured {value:.3g})"


def at_least(value: float, bound: float, what: str = "") -> str:
    """'agrees' when value >= bound."""
    if not np.isfinite(value):
        return "not compared (no value)"
    ok = value >= bound
    return f"{'agrees' if ok else 'disagrees'} (criterion {what or 'value'} >= {bound:g}; measured {value:.3g})"


def within_factor(ours: float, thesis: float, factor: float) -> str:
    """'agrees' when ours is within a factor of the thesis ("of the order of")."""
    if not (np.isfinite(ours) and np.isfinite(thesis) and thesis > 0 and ours > 0):
        return "not compared (no value)"
    ratio = ours / thesis
    ok = 1 / factor <= ratio <= factor
    return f"{'agrees' if ok else 'disagrees'} (criterion within a factor {factor:g}; ours/thesis = {ratio:.3g})"
