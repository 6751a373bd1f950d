"""The thesis's claims, each once: its section, its words, the quantity we measure, and the criterion we read it by.

Every report that sets a result of ours beside a thesis claim takes its verdict from :func:`judge` on this table
(issue 38 items 11 and 12): a verdict is computed from a claim's entry or it is not written, and a claim judged in
two reports is judged by the same criterion in both (the thesis's "insignificant" error out of the focal plane was
"agrees" by 1 mm in one report and "disagrees" by 0.01 mm in another). Where the thesis gives a qualitative word,
the entry's ``reading`` says how we read it as a number; where it gives a number, the rule says how close counts.

Rules (``ours`` is the measured value, ``value`` the entry's):

* ``within``: ``abs(ours / value - 1) <= tolerance`` (a quoted number; "about" read as 20 %);
* ``at_most`` / ``at_least``: ``ours <= value`` / ``ours >= value`` (a qualitative word read as a bound);
* ``factor``: ``1 / tolerance <= ours / value <= tolerance`` ("of the order of");
* ``printed``: ``abs(ours - value) <= tolerance`` (a table's number, agreeing when it rounds to what is printed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: "about", "approximately": a number the thesis quotes agrees within 20 %
ABOUT = 0.20
#: "of the order of": within a factor 3
ORDER_OF = 3.0


@dataclass(frozen=True)
class Claim:
    """One claim of the thesis: where it is, what it says, what we measure and by which rule we judge it."""

    key: str  #: short stable name, quoted in every verdict ("6.7.1/tilt-20")
    section: str  #: the thesis's section, table or equation
    says: str  #: the thesis's words (shortened)
    quantity: str  #: what our measured value is, with its unit
    rule: str  #: within, at_most, at_least, factor, printed (see the module docstring)
    value: float  #: the thesis's number or the bound of the reading
    tolerance: float = 0.0  #: relative tolerance (within), factor (factor) or absolute half-unit (printed)
    reading: str = ""  #: how a qualitative word is read as a number

    def criterion(self) -> str:
        """The rule in words, with its numbers."""
        q = self.quantity
        if self.rule == "within":
            text = f"abs({q} / {self.value:g} - 1) <= {100 * self.tolerance:g} %"
        elif self.rule == "at_most":
            text = f"{q} <= {self.value:g}"
        elif self.rule == "at_least":
            text = f"{q} >= {self.value:g}"
        elif self.rule == "factor":
            text = f"{q} within a factor {self.tolerance:g} of {self.value:g}"
        else:
            text = f"abs({q} - {self.value:g}) <= {self.tolerance:g} (as printed)"
        return text + (f"; {self.reading}" if self.reading else "")

    def holds(self, ours: float) -> bool | None:
        """True or False by the rule; None when there is no value to compare."""
        if ours is None or not math.isfinite(ours):
            return None
        if self.rule == "within":
            return abs(ours / self.value - 1.0) <= self.tolerance
        if self.rule == "at_most":
            return ours <= self.value
        if self.rule == "at_least":
            return ours >= self.value
        if self.rule == "factor":
            return ours > 0 and 1.0 / self.tolerance <= ours / self.value <= self.tolerance
        return abs(ours - self.value) <= self.tolerance


RULES = ("within", "at_most", "at_least", "factor", "printed")

_CLAIMS = (
    # ---- chapter 4 and 5: the parts
    Claim(
        "4.3/deflection-94cm",
        "s. 4.3",
        "the tower tops deflect 94 cm at the static tension",
        "first-element tension in N",
        "within",
        math.nan,
        0.02,
        "the tension that deflects k_eff by 0.94 m, within 2 %",
    ),
    Claim(
        "4.3/T4-k_bc",
        "s. 4.3",
        "T4's backstays: k_bc = 1.03e7 N/m",
        "k_bc in N/m",
        "within",
        1.03e7,
        0.01,
        "a printed 3-digit number, within 1 %",
    ),
    Claim(
        "4.3/T4-k_tower",
        "s. 4.3",
        "T4's tower: k_tower = 4.57e5 N/m",
        "k_tower in N/m",
        "within",
        4.57e5,
        0.01,
        "a printed 3-digit number, within 1 %",
    ),
    Claim(
        "4.3/T4-k_eff",
        "s. 4.3",
        "T4: k_eff = 1.08e7 N/m",
        "k_eff in N/m",
        "within",
        1.08e7,
        0.01,
        "a printed 3-digit number, within 1 %",
    ),
    Claim(
        "4.3/two-orders",
        "s. 4.3",
        "the backstays are two orders of magnitude stiffer than the towers",
        "smallest k_bc / k_tower of the towers",
        "at_least",
        100.0,
        0.0,
        "two orders read as at least 100 times",
    ),
    Claim(
        "5.3/inertia-xx",
        "eq. 5.3, table 6.4",
        "CAD inertia Ixx = Iyy = 1.0316e8 kg m^2 at 550 t",
        "Ixx in kg m^2",
        "within",
        1.0316e8,
        1e-3,
    ),
    Claim(
        "5.3/inertia-zz",
        "eq. 5.3, table 6.4",
        "CAD inertia Izz = 1.9866e8 kg m^2 at 550 t",
        "Izz in kg m^2",
        "within",
        1.9866e8,
        1e-3,
    ),
    Claim(
        "5.22/truss-drag",
        "eq. 5.22, fig. 5.11",
        "the truss's C_D A against the angle of attack",
        "largest difference of the model's drag from eq. 5.22 / side C_D A",
        "at_most",
        1e-6,
        0.0,
        "the model's drag function is eq. 5.22 to round-off",
    ),
    # ---- chapter 6: the runs
    Claim(
        "6.6/settle-level",
        "s. 6.6",
        "the platform remains level and centered as it oscillates vertically",
        "largest error in the focal plane in m",
        "at_most",
        1e-6,
        0.0,
        "level and centred to round-off",
    ),
    Claim(
        "6.6/settle-mm",
        "s. 6.6",
        "the settle reaches the millimetre level before a wind run",
        "peak-to-peak heave at the end of the span in m",
        "at_most",
        1e-3,
    ),
    Claim(
        "6.7.1/quadratic",
        "s. 6.7.1",
        "error in the FP and tilt fit a quadratic in the wind speed",
        "largest relative deviation from a U^2 fit",
        "at_most",
        0.05,
        0.0,
        "'fit' read as every point within 5 %",
    ),
    Claim("6.7.1/tilt-20", "s. 6.7.1", "tilt about 3.5e-4 rad at 20 m/s", "tilt in rad", "within", 3.5e-4, ABOUT),
    Claim(
        "6.7.1/tower-30",
        "s. 6.7.1",
        "peak tower deflection 6.2 mm at 30 m/s",
        "tower deflection in m",
        "within",
        6.2e-3,
        ABOUT,
    ),
    Claim(
        "6.7.1/error-out-insignificant",
        "s. 6.7.1, s. 6.8",
        "the error out of the focal plane is insignificant",
        "largest abs(error out of the FP) in m",
        "at_most",
        1e-3,
        0.0,
        "insignificant read as below 1 mm",
    ),
    Claim(
        "6.8/error-out-0.01mm",
        "s. 6.8",
        "the errors out of the focal plane are of the order of 0.01 mm",
        "largest abs(error out of the FP) in m",
        "factor",
        1e-5,
        ORDER_OF,
    ),
    Claim(
        "6.7.2/direction-negligible",
        "s. 6.7.2",
        "wind direction has a negligible effect on the performance",
        "spread / mean of the error in the focal plane over 0-120 deg",
        "at_most",
        0.05,
        0.0,
        "negligible read as a spread of at most 5 % of the mean",
    ),
    Claim(
        "6.8/heights-0.6",
        "s. 6.8",
        "upgraded and original equilibrium heights within 0.6 m",
        "height difference in m",
        "at_most",
        0.6,
    ),
    Claim(
        "6.8/error-in-less",
        "s. 6.8",
        "the upgraded error in the focal plane is significantly less",
        "upgraded / original error in the FP, mean over the speeds",
        "at_most",
        0.9,
        0.0,
        "significantly less read as a ratio at most 0.9",
    ),
    Claim(
        "6.8/tilt-less",
        "s. 6.8",
        "the upgraded tilt is significantly less",
        "upgraded / original tilt, mean over the speeds",
        "at_most",
        0.9,
        0.0,
        "significantly less read as a ratio at most 0.9",
    ),
    Claim(
        "6.9/case-b-mm",
        "s. 6.9",
        "in case B the motion stays of the order of millimetres",
        "peak error in mm",
        "at_most",
        10.0,
        0.0,
        "of the order of millimetres read as below 10 mm",
    ),
    # ---- chapter 7: the parameters
    Claim(
        "7.2/areas",
        "table 7.2",
        "the mainstays' effective areas 0.014 ... 0.032 m^2",
        "largest abs(area - table 7.2) in m^2",
        "at_most",
        5e-4,
        0.0,
        "the areas round to the printed 3 decimals",
    ),
    Claim(
        "7.2/error-change",
        "s. 7.2, tests 46-50",
        "from 3 to 7 cables the error in the FP changes by -0.8 mm",
        "change of the error in the FP in m",
        "within",
        -0.8e-3,
        ABOUT,
    ),
    Claim(
        "7.3/error-change",
        "s. 7.3, tests 51-55",
        "from 150 to 270 m tower radius the error changes by +0.5 mm",
        "change of the error in the FP in m",
        "within",
        0.5e-3,
        ABOUT,
    ),
    Claim(
        "7.3/k_eff-backstays",
        "table 7.3",
        "the towers' average k_eff for 0-9 backstays",
        "largest abs(ours / table 7.3 - 1)",
        "at_most",
        0.01,
        0.0,
        "printed to 4 digits (the 5-backstay row read as 1.335E+07, errata 9), within 1 %",
    ),
    Claim(
        "6.11/k_eff-upgraded",
        "eq. 6.11",
        "the upgraded towers' average k_eff 1.977e7 N/m",
        "k_eff in N/m",
        "within",
        1.977e7,
        0.01,
    ),
    Claim(
        "7.2/plasma-rope",
        "eq. 7.2",
        "a plasma rope carries about 1.441 MN per rope (printed kN, errata 10)",
        "tension per rope in N",
        "within",
        1.441e6,
        0.05,
        "a rough estimate, within 5 %",
    ),
    Claim(
        "7.5/tension-1000t",
        "s. 7.5",
        "at 1000 t a tension of approximately 4.5e6 N per cable",
        "largest tension per cable in N",
        "within",
        4.5e6,
        ABOUT,
    ),
    Claim(
        "7.5/strength-reached",
        "s. 7.5, table 7.5",
        "the minimum breaking strength 4.6439 MN is reached at 1000 t",
        "largest tension per cable / 4.6439e6 N",
        "within",
        1.0,
        0.05,
        "'reached' read as within 5 % (the thesis's own 4.5 MN is 0.969 of it)",
    ),
    Claim(
        "7.6/tower-limit",
        "s. 7.6, [13]",
        "the tower-top motion stays within the permissible 2 inches",
        "peak tower-top motion in mm",
        "at_most",
        50.8,
    ),
)

#: key -> claim
CLAIMS: dict[str, Claim] = {c.key: c for c in _CLAIMS}


def claim(key: str) -> Claim:
    """The claim named ``key`` (a KeyError names the known keys)."""
    try:
        return CLAIMS[key]
    except KeyError:
        raise KeyError(f"no claim {key!r}; the claims are {', '.join(CLAIMS)}") from None


def judge(key: str, ours: float, value: float | None = None) -> str:
    """The verdict on claim ``key`` for our measured ``ours``: 'agrees' or 'disagrees', the claim's key, its
    criterion and the measured value. ``value`` replaces the entry's number only where the claim's number is
    itself computed (the tension that deflects the towers by 94 cm); every other claim's number is its entry's."""
    c = claim(key)
    if value is not None:
        if not math.isnan(c.value):
            raise ValueError(f"claim {key!r} states its own number {c.value:g}; a value is not given for it")
        c = Claim(c.key, c.section, c.says, c.quantity, c.rule, float(value), c.tolerance, c.reading)
    elif math.isnan(c.value):
        raise ValueError(f"claim {key!r} needs its computed value")
    ok = c.holds(ours)
    if ok is None:
        return f"not compared (no value; claim {key})"
    if c.rule in ("within", "factor"):
        measured = f"ours / thesis = {ours / c.value:.4g}"
    else:
        measured = f"measured {ours:.4g}"
    return f"{'agrees' if ok else 'disagrees'} (claim {key}: {c.criterion()}; {measured})"
