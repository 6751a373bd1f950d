"""No measured number typed into a report's prose (issue 38 item 10): a template scan of the studies' text.

Every decimal number in the prose the studies write (their string literals, docstrings left out) is either a
reference (a section, figure, table, equation, errata entry), a claim of the thesis from the claims table, or one
of the numbers below, each with why it may be written as text: an input or a setting the study states, a
criterion, a figure of the public record with its source, an analytic value. A number measured by the code is
formatted from the data where it is printed; a new literal fails here until it is formatted or, if it is one of
the kinds above, listed with its reason.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from arecibo_casadi.studies.claims import CLAIMS

STUDIES = Path(__file__).resolve().parents[1] / "arecibo_casadi" / "studies"
NUMBER = re.compile(r"(?<![\w.{:%/-])(\d+\.\d+(?:e[-+]?\d+)?|\d+e[-+]?\d+)(?![\w}])")
REFERENCE = re.compile(
    r"(s\.|section|sections|figure|figures|figs?\.?|like|table|tables|eq\.|eqs\.|errata|tests?|chapter|ch\.|and|,)\s*$",
    re.I,
)
#: the thesis's words as the claims table holds them (a claim's number is the thesis's)
CLAIMED = " ".join(f"{c.says} {c.reading} {c.quantity}" for c in CLAIMS.values())

INPUT, SETTING, CRITERION, RECORD, THESIS, ANALYTIC = (
    "an input the study states",
    "a solver or plot setting",
    "a criterion",
    "a figure of the public record, with its source",
    "the thesis's number",
    "an analytic value, or an order-of-magnitude bound from inputs",
)
#: module -> number -> why it is text
ALLOWED = {
    "chapter6.py": {"0.1": INPUT, "1.1": INPUT, "0.0125": SETTING},
    "equilibrium.py": {"35.07": THESIS, "1.8": THESIS, "1.579": INPUT, "0.015": INPUT, "37.4": INPUT},
    "failure_2020.py": {"2.0": ANALYTIC, "1.1": ANALYTIC, "1e-4": ANALYTIC},
    "gaps.py": {"1.2": THESIS, "0.31": INPUT, "6.7": "a section label", "6.8": "a section label"},
    "integrators.py": {
        "1e-6": CRITERION,
        "0.1": INPUT,
        "0.0125": SETTING,
        "1e-10": SETTING,
        "1e-9": SETTING,
        "1e-8": SETTING,
    },
    "modal.py": {"2e8": SETTING, "0.015": INPUT},
    "network.py": {"0.1": INPUT},
    "operations.py": {"0.05": RECORD, "0.4": RECORD, "133.21": INPUT, "116.42": INPUT, "19.69": RECORD},
    "optimise_attachment.py": {"38.01": THESIS, "50.8": CRITERION, "0.05": CRITERION},
    "peers.py": {"1e-4": SETTING, "1e-8": CRITERION, "1e-3": ANALYTIC, "0.1": ANALYTIC, "6e6": ANALYTIC},
    "record.py": {"0.3512": RECORD, "1.73": RECORD, "19.69": RECORD, "733.5": INPUT, "70.9": RECORD, "47.5": RECORD},
}


def _docstrings(tree) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and ast.get_docstring(node, clean=False):
            out.add(id(node.body[0].value))
    return out


def literal_numbers(source: str) -> list[tuple[int, str, str]]:
    """(line, number, context) of every number typed into the prose of ``source`` that is not a reference or a
    claim of the thesis."""
    tree = ast.parse(source)
    docs = _docstrings(tree)
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Constant) and isinstance(node.value, str)) or id(node) in docs:
            continue
        text = node.value
        if len(text) <= 25 or text in CLAIMS:
            continue
        for m in NUMBER.finditer(text):
            before = text[: m.start()]
            if REFERENCE.search(before[-14:]) or m.group(1) in CLAIMED:
                continue
            found.append((node.lineno, m.group(1), text[max(0, m.start() - 40) : m.end() + 20]))
    return found


@pytest.mark.parametrize("module", sorted(p.name for p in STUDIES.glob("*.py") if p.name != "claims.py"))
def test_no_measured_number_is_typed_into_a_report(module):
    allowed = ALLOWED.get(module, {})
    typed = [(line, n, ctx) for line, n, ctx in literal_numbers((STUDIES / module).read_text()) if n not in allowed]
    assert not typed, f"{module}: numbers typed into the prose (format them from the data, or list them): {typed}"


def test_the_scan_finds_a_typed_measurement():
    """The scan fails on what issue 38 found (a rootfinder time typed as prose), and passes a reference."""
    typed = 'x = ["The rootfinder takes 8.4 ms here, against the settle of section 6.6 and figure 6.3."]'
    assert [n for _, n, _ in literal_numbers(typed)] == ["8.4"]


def test_every_allowed_number_is_still_there():
    """An entry whose number left its module is stale: the list stays the list of what is written."""
    for module, numbers in ALLOWED.items():
        present = {n for _, n, _ in literal_numbers((STUDIES / module).read_text())}
        assert set(numbers) <= present, (module, set(numbers) - present)
