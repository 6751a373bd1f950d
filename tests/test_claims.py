"""The claims table (issue 38 items 11 and 12): every thesis claim once, every verdict on it computed from its entry.

The reports' verdicts are checked where they are written: each "(claim KEY: CRITERION; ...)" in a committed report
names a claim of the table with the table's criterion, so one claim cannot carry two criteria in two reports.
"""

import ast
import math
import re
from pathlib import Path

import pytest

from arecibo_casadi.studies import claims
from arecibo_casadi.studies.claims import CLAIMS, RULES, Claim, judge

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
#: the studies that set our results beside the thesis's claims
THESIS_STUDIES = ("chapter6", "chapter7", "equilibrium", "gaps")
#: the verdict helpers a thesis study may not call directly (their criteria would be outside the table)
DIRECT_HELPERS = {"within", "at_most", "at_least", "within_factor"}


def test_each_claim_is_one_entry_with_a_known_rule():
    says = [c.says for c in CLAIMS.values()]
    assert len(set(says)) == len(says), "a claim's words appear twice: one claim, one entry"
    for c in CLAIMS.values():
        assert c.rule in RULES, c
        assert c.section and c.quantity, c
        if c.rule in ("within", "factor", "printed"):
            assert c.tolerance > 0, c


@pytest.mark.parametrize(
    ("rule", "value", "tol", "inside", "outside"),
    [
        ("within", 2.0, 0.1, 2.19, 2.21),
        ("within", -1.0, 0.2, -1.19, -0.79),
        ("at_most", 1.0, 0.0, 1.0, 1.0001),
        ("at_least", 1.0, 0.0, 1.0, 0.9999),
        ("factor", 1.0, 3.0, 2.99, 3.01),
        ("printed", 0.014, 5e-4, 0.01368, 0.0134),
    ],
)
def test_each_rule_decides_at_its_bound(rule, value, tol, inside, outside):
    c = Claim("x", "s", "words", "q", rule, value, tol)
    assert c.holds(inside) is True
    assert c.holds(outside) is False
    assert c.holds(math.nan) is None


def test_a_verdict_names_its_claim_and_criterion():
    v = judge("6.7.1/tilt-20", 3.5e-4 * 1.1)
    assert v.startswith("agrees (claim 6.7.1/tilt-20: ")
    assert CLAIMS["6.7.1/tilt-20"].criterion() in v
    assert judge("6.7.1/tilt-20", 3.5e-4 * 1.3).startswith("disagrees")
    assert judge("6.7.1/tilt-20", math.nan).startswith("not compared")
    with pytest.raises(KeyError, match="no claim"):
        judge("no/such", 1.0)
    # only a claim whose number is computed takes one
    with pytest.raises(ValueError, match="states its own number"):
        judge("6.7.1/tilt-20", 1.0, value=2.0)
    with pytest.raises(ValueError, match="needs its computed value"):
        judge("4.3/deflection-94cm", 1.0)
    assert judge("4.3/deflection-94cm", 1.01, value=1.0).startswith("agrees")


def _source(module: str) -> str:
    return (ROOT / "arecibo_casadi" / "studies" / f"{module}.py").read_text()


@pytest.mark.parametrize("module", THESIS_STUDIES)
def test_a_thesis_study_takes_its_verdicts_from_the_table(module):
    tree = ast.parse(_source(module))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "arecibo_casadi.report.tables":
            assert not DIRECT_HELPERS & {a.name for a in node.names}, f"{module} imports a verdict helper directly"
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "judge" and node.args:
            key = node.args[0]
            if isinstance(key, ast.Constant):
                assert key.value in CLAIMS, f"{module} judges an unknown claim {key.value!r}"


def test_every_claim_is_judged_somewhere():
    text = "".join(_source(m) for m in THESIS_STUDIES)
    unused = [k for k in CLAIMS if k not in text]
    assert not unused, unused


VERDICT = re.compile(r"\(claim ([^:]+): (.+?); (?:ours / thesis|measured) ")


def test_the_reports_verdicts_are_the_tables():
    """Every verdict in a committed report names a claim and carries that claim's criterion; the claim the thesis
    makes about the error out of the focal plane has one verdict wherever it is judged (issue 38 item 12)."""
    seen: dict[str, set[str]] = {}
    for report in sorted(RESULTS.glob("*.md")):
        for key, criterion in VERDICT.findall(report.read_text()):
            assert key in CLAIMS, f"{report.name}: unknown claim {key}"
            expected = CLAIMS[key].criterion()
            if math.isnan(CLAIMS[key].value):  # a computed number (judge's value=): the rest of the rule is the table's
                pattern = re.escape(expected).replace("nan", r"[-+0-9.e]+")
                assert re.fullmatch(pattern, criterion), f"{report.name}: {key} judged by another criterion"
                continue
            assert criterion == expected, f"{report.name}: {key} judged by another criterion"
            seen.setdefault(key, set()).add(report.name)
    assert {"wind_speed.md", "upgraded.md"} <= seen.get("6.7.1/error-out-insignificant", set())


def test_the_module_documents_every_rule():
    for rule in RULES:
        assert f"``{rule}``" in claims.__doc__, rule
