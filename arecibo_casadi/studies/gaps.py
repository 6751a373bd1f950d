"""What the thesis's tilt and out-of-plane numbers would need (issue 12): each input solved for, alone.

The thesis gives a tilt of about 3.5e-4 rad at 20 m/s (section 6.7.1) and an error out of the focal plane "of the
order of 0.01 mm" (section 6.8; read at 10 m/s); ours are larger. For each input the text leaves open, :func:`compute` finds the value
that alone would give the thesis's number, with the static (rootfinder) response at the thesis's speed, and
:func:`present` says which values are plausible against stated ranges:

- the air density (all drag scales with it);
- the truss's side drag coefficient (the truss drag dominates the tilt; wind normal to the vertical sides);
- the cables' drag coefficient (the cable drag dominates the error out of the plane);
- a moment arm of the truss drag: eq. 5.23 puts the drag through the centre of mass; a point of action d above it
  adds the moment d D. The moment the gap needs comes from the platform's condensed 6x6 stiffness at the wind's
  equilibrium (linear in the moment), d from the truss drag D.

Computing (a DataFrame out) is apart from presenting (markdown rows).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.model.wind import SteadyWind
from arecibo_casadi.report.tables import markdown_table
from arecibo_casadi.studies.claims import CLAIMS, judge

#: the thesis's numbers: (metric, thesis value, wind speed m/s, section)
TILT = ("tilt_rad", CLAIMS["6.7.1/tilt-20"].value, 20.0, "6.7.1: tilt about 3.5e-4 rad at 20 m/s")
#: the claims table's "of the order of 0.01 mm" (s. 6.8: both presets; read at 10 m/s, the chapter's base speed)
OUT_OF_PLANE = (
    "error_out_fp_m",
    CLAIMS["6.8/error-out-0.01mm"].value,
    10.0,
    "6.8: error out of the focal plane of the order of 0.01 mm",
)
#: plausible ranges, each with its source
ISA_SEA_LEVEL_DENSITY = 1.225  # kg/m^3, the ISA at sea level and 15 C
TRUSS_CD_REFERENCE = 1.6  # EN 1991-1-4 fig. 7.33 at solidity 0.31 (Dlubal's worked example), flat-sided lattice
#: a coefficient the thesis states itself is read as its input when within this share of the stated value
STATED_SHARE = 0.25
#: the single truss frame's drag coefficient (eq. 5.5 and 5.15: 1.18; the 1.9 of eq. 5.9 is 1.7 x 1.18 with shielding)
SINGLE_FRAME_CD = 1.18
#: the hypothesis that the thesis's runs used the unshielded frame value: eq. 5.10's aspect-ratio factor 0.96 x 1.18
UNSHIELDED_FRAME_CD = 0.96 * SINGLE_FRAME_CD
#: the claims the truss's side drag bears on, and how each is measured on the steady-wind equilibrium (the mean of
#: a run: wind_speed.md sets the two side by side); the chapter 7 changes at the test matrix's 10 m/s
#: (row name, claim, what is measured, counted in the joint verdict): the tower claim is a peak, so it is read on a
#: 70 s run as wind_speed.md reads it (the thesis's own definition counted; the largest magnitude and the steady
#: value shown beside it)
DRAG_CLAIMS = (
    ("tilt-20", "6.7.1/tilt-20", "tilt at 20 m/s, steady, rad", True),
    (
        "tower-30 (run, signed max)",
        "6.7.1/tower-30",
        "tower-top motion at 30 m/s, 70 s run: the signed maximum toward the centre (the thesis's peak), m",
        True,
    ),
    (
        "tower-30 (run, magnitude)",
        "6.7.1/tower-30",
        "tower-top motion at 30 m/s, 70 s run: the largest magnitude of the three towers, m",
        False,
    ),
    ("tower-30 (steady)", "6.7.1/tower-30", "tower-top motion at 30 m/s, steady (the run's mean), m", False),
    (
        "error-change 3-7 cables",
        "7.2/error-change",
        "error in the FP at 7 minus 3 cables per tower, 10 m/s, steady, m",
        True,
    ),
    (
        "error-change 150-270 m",
        "7.3/error-change",
        "error in the FP at 270 minus 150 m tower radius, 10 m/s, steady, m",
        True,
    ),
)
#: the 70 s run of the tower claim: as the wind_speed sweep runs it (the wind ramped over 0.1-1.1 s, RK4)
RUN_DURATION_S = 70.0


def warm_site_density(altitude_m: float = 500.0, temperature_k: float = 303.15) -> float:
    """Air density of the ideal gas at the ISA pressure of ``altitude_m`` and ``temperature_k``, kg/m^3 (the
    platform is about 500 m above sea level; 30 C a warm day)."""
    pressure = 101325.0 * (1.0 - 2.25577e-5 * altitude_m) ** 5.25588
    return pressure / (287.05 * temperature_k)


def _metric(config: AreciboConfig, metric: str, speed: float) -> float:
    return float(solve_equilibrium(config, SteadyWind(speed_m_s=speed)).summary()[metric])


def _solve_scale(config, field: str, metric: str, speed: float, target: float, lo: float, hi: float) -> float | None:
    """The value of ``field`` in [lo, hi] at which ``metric`` equals ``target`` (bisection), None if outside."""

    def f(v):
        return _metric(config.replace(**{field: v}), metric, speed) - target

    f_lo, f_hi = f(lo), f(hi)
    if f_lo * f_hi > 0:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        if f_mid * f_lo > 0:
            lo, f_lo = mid, f_mid
        else:
            hi = mid
        if hi - lo < 1e-9 * max(abs(hi), 1e-12):
            break
    return 0.5 * (lo + hi)


def _moment_arm(config: AreciboConfig, speed: float, target_tilt: float) -> dict:
    """The height above the centre of mass at which the truss drag would have to act to give ``target_tilt``."""
    import casadi as ca

    from arecibo_casadi.modal import modal_analysis
    from arecibo_casadi.model.aero import platform_drag
    from arecibo_casadi.peers.moorpy import platform_stiffness

    wind = SteadyWind(speed_m_s=speed)
    eq = solve_equilibrium(config, wind)
    modal = modal_analysis(config, wind, equilibrium=eq, damped=False)
    k = platform_stiffness(modal)
    # the platform's response to a unit moment about y (the wind blows toward +x): rotations in rad per N m
    response = np.linalg.solve(0.5 * (k + k.T), np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0]))
    pitch = float(eq.summary()["euler_rad"][1])
    tilt = float(eq.summary()["tilt_rad"])
    a = config.aero
    drag = float(
        ca.norm_2(
            platform_drag(
                ca.DM([speed, 0.0, 0.0]),
                ca.DM([0.0, 0.0, 1.0]),
                a.air_density_kg_m3,
                a.cd_side * a.area_side_m2,
                a.cd_top * a.area_top_m2,
                a.speed_regularisation_m_s,
            )
        )
    )
    # the pitch that gives the target tilt, with the sign of ours; the moment that moves the pitch there
    moment = (math.copysign(target_tilt, pitch) - pitch) / response[4]
    return {
        "tilt_per_moment_rad_per_n_m": float(response[4]),
        "truss_drag_n": drag,
        "moment_needed_n_m": float(moment),
        "moment_arm_m": float(moment / drag),
        "ours_tilt_rad": tilt,
    }


def _drag_claim_values(config: AreciboConfig) -> dict[str, float]:
    """Our values of the :data:`DRAG_CLAIMS`, each from steady-wind equilibria of ``config``."""

    def summary(c, speed):
        return solve_equilibrium(c, SteadyWind(speed_m_s=speed)).summary()

    def error_change(field, lo, hi):
        return float(
            summary(config.replace(**{field: hi}), 10.0)["error_in_fp_m"]
            - summary(config.replace(**{field: lo}), 10.0)["error_in_fp_m"]
        )

    from arecibo_casadi.model.wind import Ramp, WindField
    from arecibo_casadi.simulate import simulate

    eq = solve_equilibrium(config)  # the calm state: the towers' rest and the run's reference
    calm = np.asarray(eq.summary()["tower_top_deflection_m"])
    at30 = np.asarray(summary(config, 30.0)["tower_top_deflection_m"])
    run = simulate(
        config, WindField(mean=SteadyWind(speed_m_s=30.0), ramp=Ramp()), RUN_DURATION_S, integrator="rk4", reference=eq
    )
    towers = [c for c in run.indicators.index if c.startswith("tower_deflection_")]
    return {
        "tilt-20": float(summary(config, 20.0)["tilt_rad"]),
        "tower-30 (run, signed max)": float(run.frame[towers].to_numpy().max()),
        "tower-30 (run, magnitude)": float(np.abs(run.frame[towers].to_numpy()).max()),
        "tower-30 (steady)": float(np.max(np.abs(at30 - calm))),
        "error-change 3-7 cables": error_change("cables.n_per_tower", 3, 7),
        "error-change 150-270 m": error_change("tower_radius_m", 150.0, 270.0),
    }


def drag_hypothesis(config: AreciboConfig, cd_side: float = UNSHIELDED_FRAME_CD) -> pd.DataFrame:
    """Issue 38 item 13: does one truss side drag coefficient ``cd_side`` (by default the unshielded frame's
    0.96 x 1.18) bring the claims it bears on into agreement **jointly**? One row per claim: ours with the
    configuration's coefficient and with ``cd_side``, each judged by the claims table."""
    base = _drag_claim_values(config)
    hyp = _drag_claim_values(config.replace(**{"aero.cd_side": cd_side}))
    rows = []
    for name, key, measured, counted in DRAG_CLAIMS:
        rows.append(
            {
                "claim": key,
                "reading": name,
                "measured": measured,
                "counted": counted,
                "thesis": CLAIMS[key].value,
                "ours": base[name],
                "ours_verdict": judge(key, base[name]),
                "cd_side": cd_side,
                "hypothesis": hyp[name],
                "hypothesis_verdict": judge(key, hyp[name]),
            }
        )
    return pd.DataFrame(rows)


def compute(config: AreciboConfig) -> pd.DataFrame:
    """One row per (thesis number, input): ours, the input's value in ours, and the value it would need alone."""
    rows = []
    for metric, thesis, speed, claim in (TILT, OUT_OF_PLANE):
        ours = _metric(config, metric, speed)
        inputs = [
            ("air density [kg/m^3]", "aero.air_density_kg_m3", config.aero.air_density_kg_m3, 0.01, 5.0),
            ("truss side drag coefficient [-]", "aero.cd_side", config.aero.cd_side, 0.0, 10.0),
            ("cable drag coefficient [-]", "cables.drag_coefficient", config.cables.drag_coefficient, 0.0, 10.0),
        ]
        for label, field, value, lo, hi in inputs:
            needed = _solve_scale(config, field, metric, speed, thesis, lo, hi)
            rows.append(
                {
                    "thesis_claim": claim,
                    "metric": metric,
                    "thesis": thesis,
                    "ours": ours,
                    "input": label,
                    "ours_input": value,
                    "needed_input": math.nan if needed is None else needed,
                    "needed_over_ours": math.nan if needed is None else needed / value,
                    "at_range_end": math.nan
                    if needed is not None
                    else _metric(config.replace(**{field: lo}), metric, speed),
                }
            )
        if metric == "tilt_rad":
            arm = _moment_arm(config, speed, thesis)
            rows.append(
                {
                    "thesis_claim": claim,
                    "metric": metric,
                    "thesis": thesis,
                    "ours": ours,
                    "input": "moment arm of the truss drag above the CM [m]",
                    "ours_input": 0.0,
                    "needed_input": arm["moment_arm_m"],
                    "needed_over_ours": math.nan,
                    "at_range_end": math.nan,
                    **{k: v for k, v in arm.items() if k != "ours_tilt_rad"},
                }
            )
    return pd.DataFrame(rows)


def _plausible(row, config: AreciboConfig) -> str:
    v = row.needed_input
    if not np.isfinite(v):
        return f"not reachable by this input alone (at its lower end, {row.at_range_end:.3g})"
    if row.input.startswith("air density"):
        lo, hi = warm_site_density(), ISA_SEA_LEVEL_DENSITY
        ok = lo <= v <= hi
        return f"{'plausible' if ok else 'implausible'} (criterion: within {lo:.3g}-{hi:.4g} kg/m^3)"
    if row.input.startswith("truss") or row.input.startswith("cable"):
        # the truss: both values the thesis prints in the chain, the shielded 1.9 (eq. 5.9) and the single frame's
        # 1.18 (eq. 5.5, 5.15); the cables: the one it states
        stated = (row.ours_input, SINGLE_FRAME_CD) if row.input.startswith("truss") else (row.ours_input,)
        ok = any(abs(v / c - 1.0) <= STATED_SHARE for c in stated)
        extra = (
            f"; a lattice frame's force coefficient: {TRUSS_CD_REFERENCE:g}" if row.input.startswith("truss") else ""
        )
        return (
            f"{'plausible' if ok else 'implausible'} as a reading of the thesis (criterion: within "
            f"{100 * STATED_SHARE:g} % of {' or '.join(f'{c:g}' for c in stated)}, which it states{extra})"
        )
    # the arm keeps its sign: the hanging carriages put the centre of mass below the truss's mid-height, so a
    # physical arm acts above it (0 < d <= half the depth); the thesis itself puts the drag through the centre
    # (s. 5.5.4 and s. 5.7), so no arm is a reading of its runs
    half_depth = 0.5 * config.platform.depth_m
    ok = 0.0 < v <= half_depth
    return (
        f"{'plausible' if ok else 'implausible'} as physics (criterion 0 < d <= {half_depth:g} m, above the centre "
        f"of mass within half the truss depth; measured {v:.3g} m); not a reading of the thesis, whose drag acts "
        "through the centre of mass (s. 5.5.4, s. 5.7)"
    )


def present(frame: pd.DataFrame, config: AreciboConfig) -> list[str]:
    """Markdown rows: the table, and per row whether the value needed is plausible."""

    shown = frame[["thesis_claim", "thesis", "ours", "input", "ours_input", "needed_input", "needed_over_ours"]]
    lines = [
        "## What the thesis's tilt and out-of-plane numbers would need",
        "",
        "Each input changed alone until our static response (the rootfinder, at the thesis's wind speed) equals "
        "the thesis's number (`arecibo_casadi/studies/gaps.py`). The moment arm is the height above the centre "
        "of mass at which the truss drag would have to act (eq. 5.23 puts it through the centre of mass), from "
        "the platform's condensed 6x6 stiffness at that wind's equilibrium.",
        "",
        markdown_table(shown, ".4g", missing="none"),
        "",
        "_none: no value of that input alone, in its range, gives the thesis's number (needed_input); no ratio "
        "where there is no value or ours is 0 (needed_over_ours)._",
        "",
    ]
    for row in frame.itertuples():
        lines.append(f"* {row.thesis_claim}; {row.input}: {_plausible(row, config)}.")
    arm = frame[frame.input.str.startswith("moment arm")]
    if len(arm):
        r = arm.iloc[0]
        lines.append(
            f"* The moment arm: the truss drag is {r.truss_drag_n:.4g} N at {TILT[2]:g} m/s; the tilt moves "
            f"{r.tilt_per_moment_rad_per_n_m:.3g} rad per N m, so the gap is a moment of {r.moment_needed_n_m:.4g} "
            f"N m, the drag acting {abs(r.needed_input):.3g} m {'above' if r.needed_input > 0 else 'below'} the "
            "centre of mass. The platform's azimuth arm and feed carriages hang below the triangular truss, which "
            "puts the centre of mass below the truss's mid-height and its drag above it; the thesis puts the drag "
            "through the centre of mass."
        )
    lines += [
        "",
        f"Ranges: air {ISA_SEA_LEVEL_DENSITY:g} kg/m^3 at sea level (ISA) to {warm_site_density():.3g} kg/m^3 for "
        "the ideal gas at the ISA pressure of 500 m (the platform's height above the sea) and 30 C; the drag "
        f"coefficients the thesis states (1.9 for the truss side, shielded, and {SINGLE_FRAME_CD:g} for one frame; 1.2 "
        "for the cables), with a flat-sided lattice "
        f"frame's force coefficient, {TRUSS_CD_REFERENCE:g} at solidity 0.31 (EN 1991-1-4 fig. 7.33, as read in "
        "Dlubal's worked example, https://www.dlubal.com/en-US/support-and-learning/support/knowledge-base/001491), "
        "for scale.",
        "",
    ]
    return lines


def joint_verdict(hypothesis: pd.DataFrame) -> str:
    """The hypothesis holds jointly when every claim it bears on agrees under it (each by the claims table)."""
    counted = hypothesis[hypothesis.counted.astype(bool)]
    agree = counted.hypothesis_verdict.str.startswith("agrees")
    base = counted.ours_verdict.str.startswith("agrees")
    holds = bool(agree.all())
    failing = ", ".join(counted.reading[~agree.to_numpy()])
    return (
        f"{'holds' if holds else 'does not hold'} jointly (criterion: the {len(counted)} counted readings, one per "
        f"claim, all agree under it; {int(agree.sum())} of {len(counted)} do with C_D = "
        f"{hypothesis.cd_side.iloc[0]:.4g}, {int(base.sum())} with the configuration's"
        + (f"; not: {failing}" if failing else "")
        + ")"
    )


def present_hypothesis(hypothesis: pd.DataFrame, config: AreciboConfig) -> list[str]:
    """Markdown: the unshielded-frame hypothesis (issue 38 item 13), its table and its joint verdict."""
    cd = float(hypothesis.cd_side.iloc[0])
    return [
        f"### One truss drag for every claim: the unshielded frame, C_D = 0.96 x {SINGLE_FRAME_CD:g} = {cd:.4g}",
        "",
        f"The thesis prints {SINGLE_FRAME_CD:g} for a single frame (eq. 5.5, 5.15) and {config.aero.cd_side:g} for "
        "the shielded side (eq. 5.9); the hypothesis is that its runs used the unshielded value with the aspect "
        "ratio factor of eq. 5.10. Each claim the side drag bears on (the `measured` column says how), with ours "
        f"(C_D = {config.aero.cd_side:g}) and with the hypothesis:",
        "",
        markdown_table(hypothesis.drop(columns=["cd_side"]), ".4g"),
        "",
        f"The hypothesis {joint_verdict(hypothesis)}.",
        "",
    ]


__all__ = ["compute", "drag_hypothesis", "joint_verdict", "present", "present_hypothesis"]
