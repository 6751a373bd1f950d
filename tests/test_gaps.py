"""The gap study: each input it solves for gives the thesis's number when put back (issue 12)."""

import math

import pytest

from arecibo_casadi import SteadyWind, original, solve_equilibrium
from arecibo_casadi.studies import gaps

FIELDS = {
    "air density [kg/m^3]": "aero.air_density_kg_m3",
    "truss side drag coefficient [-]": "aero.cd_side",
    "cable drag coefficient [-]": "cables.drag_coefficient",
}


def test_each_solved_input_reproduces_the_thesis_number():
    frame = gaps.compute(original())
    checked = 0
    for row in frame.itertuples():
        if row.input not in FIELDS or not math.isfinite(row.needed_input):
            continue
        speed = {"tilt_rad": gaps.TILT[2], "error_out_fp_m": gaps.OUT_OF_PLANE[2]}[row.metric]
        cfg = original().replace(**{FIELDS[row.input]: row.needed_input})
        value = solve_equilibrium(cfg, SteadyWind(speed_m_s=speed)).summary()[row.metric]
        assert value == pytest.approx(row.thesis, rel=1e-6)
        checked += 1
    assert checked >= 4
    # the tilt gap's moment arm is the needed moment over the truss drag, and the drag is eq. 5.23's at 90 deg
    arm = frame[frame.input.str.startswith("moment arm")].iloc[0]
    a = original().aero
    assert arm.truss_drag_n == pytest.approx(0.5 * a.air_density_kg_m3 * 20.0**2 * a.cd_side * a.area_side_m2, rel=1e-6)
    assert arm.moment_arm_m == pytest.approx(arm.moment_needed_n_m / arm.truss_drag_n)


def test_warm_site_density_is_below_sea_level_isa():
    assert 1.0 < gaps.warm_site_density() < gaps.ISA_SEA_LEVEL_DENSITY
    assert gaps.warm_site_density(0.0, 288.15) == pytest.approx(1.225, rel=1e-3)  # the ISA itself at sea level


def test_the_moment_arm_keeps_its_sign():
    """Issue 38 item 13: a needed arm below the centre of mass is implausible (its size alone is not the test)."""
    frame = gaps.compute(original())
    row = frame[frame.input.str.startswith("moment arm")].iloc[0]
    half = 0.5 * original().platform.depth_m
    below = row.copy()
    below["needed_input"] = -0.5 * half
    above = row.copy()
    above["needed_input"] = 0.5 * half
    assert gaps._plausible(below, original()).startswith("implausible")
    assert gaps._plausible(above, original()).startswith("plausible")


def test_the_truss_coefficient_is_judged_against_both_values_the_thesis_prints():
    """The single frame's 1.18 (eq. 5.15) counts as a stated value beside the shielded 1.9."""
    frame = gaps.compute(original())
    row = frame[frame.input.str.startswith("truss")].iloc[0].copy()
    row["needed_input"] = 1.1 * gaps.SINGLE_FRAME_CD
    assert gaps._plausible(row, original()).startswith("plausible")
    row["needed_input"] = 0.5 * gaps.SINGLE_FRAME_CD
    assert gaps._plausible(row, original()).startswith("implausible")


def test_the_drag_hypothesis_is_judged_jointly():
    """Issue 38 item 13: the unshielded frame's C_D = 0.96 x 1.18 against every claim it bears on, each by the
    claims table; the joint verdict counts one reading per claim. Our values scale with the drag: the hypothesis
    lowers each by about the ratio of the coefficients."""
    h = gaps.drag_hypothesis(original())
    assert gaps.UNSHIELDED_FRAME_CD == pytest.approx(1.1328)
    assert set(h.claim[h.counted]) == {"6.7.1/tilt-20", "6.7.1/tower-30", "7.2/error-change", "7.3/error-change"}
    assert h.counted.sum() == 4
    for row in h.itertuples():
        assert 0.5 < row.hypothesis / row.ours < 0.75, row  # 1.133 / 1.9 = 0.60 on the truss's share
    verdict = gaps.joint_verdict(h)
    agree = h[h.counted].hypothesis_verdict.str.startswith("agrees")
    assert verdict.startswith("holds") == bool(agree.all())
    forced = h.copy()
    forced["hypothesis_verdict"] = "agrees (forced)"
    assert gaps.joint_verdict(forced).startswith("holds jointly")
    forced.loc[0, "hypothesis_verdict"] = "disagrees (forced)"
    assert gaps.joint_verdict(forced).startswith("does not hold")
    # an uncounted reading does not decide
    forced = h.copy()
    forced["hypothesis_verdict"] = "agrees (forced)"
    forced.loc[~forced.counted, "hypothesis_verdict"] = "disagrees (forced)"
    assert gaps.joint_verdict(forced).startswith("holds jointly")
