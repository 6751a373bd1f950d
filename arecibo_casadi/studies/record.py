"""The telescope against the public record (issue 35): every figure of the record that the model can compute.

    arecibo study record --out docs/results   # regenerate the committed report
    arecibo study record --quick --out /tmp/record

Each figure has its source, the condition it was measured under (fixed jacks or held height; per cable or per
corner), the model's value under that condition, a criterion and a computed verdict. Two figures are fitted, and
are marked so (a fit is never agreement): the tiedowns' effective modulus to the 2002 fit's jack ratio
(:func:`fit_tiedown_modulus`, in the preset ``as_observed_2020``) and the dome's mass to the tiedown in front of
the dome at its highest zenith angle losing its tension, 5 kips per corner (:func:`fit_dome_mass`, used by the
operations study). Every other figure is a prediction.
A disagreement is investigated by computing its candidate causes, one change at a time, not by a new fit.

Computing (:func:`compute`, DataFrames out) is kept apart from presenting (:func:`present`).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from arecibo_casadi.config.presets import STRAND_MODULUS_PA, get_preset
from arecibo_casadi.control.jacks import INCH_M, KIP_N, SLACK_N, static_jack_response
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.report.tables import markdown_table
from arecibo_casadi.studies import Steps, single_study_arguments, study_command

PRESET = "as_observed_2020"
#: kelvin per degree Fahrenheit
K_PER_F = 5.0 / 9.0
#: the sources, as docs/model.md N43 cites them
FIT_2002 = "naic.nrao.edu/arecibo/phil/optics/2002KipsPosTemp/2002posTemp.html (the 2002 fit)"
TD_DEC07 = "naic.edu/~phil/td/adjustTdNuts_dec07.html (Dec 2007)"
TD_2009 = "naic.edu/~phil/td (2009 tiedown tensions, as issue 35 quotes them)"
PERILLAT_MAR06 = "naic.edu/~phil/optics/cables/cablecatenary_mar06.html: tensions are the sum of a corner's two cables"
PRESS_NOV = "press accounts of the 6 Nov 2020 break, docs/model.md N30 (624,000 lb)"
PRESS_SF = "press accounts: the cables' safety factor above two, docs/model.md N34"

#: the 2002 fit: tiedown inches per platform inch (its sign: the jack's take-up; here the magnitude, a payout)
JACK_RATIO_2002 = 1.73
JACK_RATIO_DEC07 = 1.66
#: the 2002 fit: tiedown inches per F at constant height (a payout as it warms)
STROKE_PER_F_2002_IN = 0.3512
#: the GALFACTS sweeps (dome 2 -> 19 deg on the meridian): Tower 12's corner (T1, its mains M12) swung 55 kips
DOME_SWEEP_SWING_KIPS = 55.0
DOME_SWEEP_ZENITHS_DEG = (2.0, 19.0)
#: NAIC's upper zenith angle, deg; the record: the tiedown in front of the dome there loses its tension (Dec 2007)
HIGH_ZENITH_DEG = 19.69
NOV_FORCE_KIPS = 624.0
#: the criteria: the issue's 15 % for the 2002 fit's numbers, 10 % for a reported load
RATE_TOLERANCE = 0.15
LOAD_TOLERANCE = 0.10
#: the maker's thermal expansion of zinc-coated strand (docs/model.md N34), 1/K: the largest a steel strand gives
STRAND_EXPANSION_PER_K = 12.5e-6


def in_per_f(m_per_k: float) -> float:
    """m/K -> in/F."""
    return m_per_k * K_PER_F / INCH_M


def record_config():
    """The preset with its tiedowns locked: the record's jacks were still while it measured."""
    return get_preset(PRESET).replace(**{"network.tiedowns": "locked"})


def fit_tiedown_modulus(config, jack_ratio: float = JACK_RATIO_2002) -> float:
    """The tiedowns' effective modulus (Pa) at which ``config``'s locked jacks have ``jack_ratio`` (stroke per
    platform rise): bisection on the logarithm of the modulus (the ratio falls monotonically toward 1 as the
    tiedowns stiffen). ValueError when no modulus in [2, 1000] GPa gives it."""

    def gap(log_e):
        cfg = config.replace(**{"network.tiedown_modulus_pa": math.exp(log_e)})
        return static_jack_response(cfg).jack_ratio - jack_ratio

    return math.exp(brentq(gap, math.log(2.0e9), math.log(1.0e12), xtol=1e-13, rtol=1e-15))


def corner_kips(config, zenith_deg: float, azimuth_deg: float = 0.0) -> np.ndarray:
    """Each corner's tiedown tension at its top, the sum of its cables (the record's reading), kips, with the dome at
    ``zenith_deg`` on the arm at ``azimuth_deg`` (0: toward T1, Tower 12)."""
    pose = {"instruments.azimuth_deg": azimuth_deg, "instruments.dome_zenith_deg": zenith_deg}
    return solve_equilibrium(config.replace(**pose)).tiedown_tension_n / KIP_N


def dome_swing_kips(config) -> float:
    """How much Tower 12's corner (T1) loses as the dome sweeps from 2 to 19 deg toward it, kips per corner."""
    low, high = (corner_kips(config, za)[0] for za in DOME_SWEEP_ZENITHS_DEG)
    return float(low - high)


def fit_dome_mass(config, floor_kips: float = SLACK_N / KIP_N) -> float:
    """The dome mass (kg) at which the corner in front of the dome at 19.69 deg (T1's, the arm toward it) comes down
    to ``floor_kips`` per corner (the record: that tiedown loses its tension there, Dec 2007; the observatory's
    5 kips, read per corner as its tensions are: issue 35 item 4), by bisection on the equilibrium."""

    def gap(mass):
        return corner_kips(config.replace(**{"instruments.dome_mass_kg": float(mass)}), HIGH_ZENITH_DEG)[0] - floor_kips

    return float(brentq(gap, 1.0e3, 4.0e5, xtol=1.0))


def largest_swing_kips(config, masses_kg=(2e4, 4e4, 6e4, 8e4, 1e5, 1.2e5, 1.5e5, 2e5, 3e5)) -> tuple[float, float]:
    """(the largest sweep swing of Tower 12's corner over ``masses_kg``, kips per corner; the mass giving it, kg):
    the swing is bounded by the corner's tension at the low zenith angle, less what a slack tiedown keeps."""
    swings = [dome_swing_kips(config.replace(**{"instruments.dome_mass_kg": m})) for m in masses_kg]
    i = int(np.argmax(swings))
    return float(swings[i]), float(masses_kg[i])


def _verdict(model: float, record: float, tolerance: float) -> tuple[str, float]:
    ratio = model / record
    return ("agrees" if abs(ratio - 1.0) <= tolerance else "disagrees"), ratio


def _figure(name, source, condition, record, model, unit, status, tolerance=None, criterion=None) -> dict:
    """One row: ``status`` 'fitted', 'predicted', 'identity' (follows from other rows by a linear model's algebra)
    or 'remeasured' (a second measurement of a fitted figure: its verdict tests the record's repeatability, not the
    model, and is not counted among the predictions)."""
    row = {
        "figure": name,
        "source": source,
        "condition": condition,
        "record": record,
        "model": model,
        "unit": unit,
        "status": status,
        "model_over_record": model / record if record else math.nan,
    }
    if status == "fitted":
        row.update(criterion="reproduced by the fit", verdict="fitted (not agreement)")
    elif tolerance is not None:
        verdict, _ = _verdict(model, record, tolerance)
        row.update(criterion=criterion or f"|model / record - 1| <= {tolerance:g}", verdict=verdict)
    else:  # a bound: the caller computes the verdict
        row.update(criterion=criterion)
    return row


def _t3_main_kips(config) -> float:
    """T3's (Tower 4's) main, per real cable, after M4N left its socket (locked jacks, still air), kips."""
    eq = solve_equilibrium(config.replace(**{"network.removed": ("M4N",)}))
    return next(g["tension_per_real_cable_n"] for g in eq.cables if g["cable"] == "T3:main") / KIP_N


def _intact_main_utilisation(config) -> float:
    eq = solve_equilibrium(config)
    return max(g["utilisation"] for g in eq.cables if g["kind"] == "main")


def _thermal_figures(cfg, response) -> list[dict]:
    rate = in_per_f(response.height_per_kelvin_m)
    stroke = in_per_f(response.stroke_per_kelvin_m)
    fixed = STROKE_PER_F_2002_IN / JACK_RATIO_2002
    return [
        _figure(
            "jack ratio, tiedown inches per platform inch",
            FIT_2002,
            "every corner's jacks together, temperature held",
            JACK_RATIO_2002,
            response.jack_ratio,
            "in/in",
            "fitted",
        ),
        _figure(
            "jack ratio, tiedown inches per platform inch (a second measurement of the fitted figure)",
            TD_DEC07,
            "as above",
            JACK_RATIO_DEC07,
            response.jack_ratio,
            "in/in",
            "remeasured",
            RATE_TOLERANCE,
        ),
        _figure(
            "platform height per F, jacks still (the fit's 0.3512 / 1.73; 'about 1 inch per 5 F')",
            FIT_2002,
            "jacks still, a uniform change of the air's temperature",
            -fixed,
            rate,
            "in/F",
            "predicted",
            RATE_TOLERANCE,
        ),
        _figure(
            "tiedown payout per F that holds the height",
            FIT_2002,
            "height held, a uniform change of the air's temperature",
            STROKE_PER_F_2002_IN,
            stroke,
            "in/F",
            "identity",
            RATE_TOLERANCE,
            f"|model / record - 1| <= {RATE_TOLERANCE:g}; = jack ratio x height per F in any linear model",
        ),
    ]


def _dome_figures(cfg, dome_kg) -> list[dict]:
    domed = cfg.replace(**{"instruments.dome_mass_kg": dome_kg})
    front = float(corner_kips(domed, HIGH_ZENITH_DEG)[0])
    return [
        _figure(
            "the tiedown in front of the dome at 19.69 deg loses its tension",
            TD_DEC07 + "; " + PERILLAT_MAR06,
            "per corner, jacks still; read as the observatory's 5 kips slack threshold",
            SLACK_N / KIP_N,
            front,
            "kips",
            "fitted",
        ),
        _figure(
            "GALFACTS sweep 2 -> 19 deg: Tower 12's corner swing",
            TD_2009,
            "per corner, jacks still, the dome toward Tower 12",
            DOME_SWEEP_SWING_KIPS,
            dome_swing_kips(domed),
            "kips",
            "predicted",
            LOAD_TOLERANCE,
        ),
    ]


def _load_figures(cfg) -> list[dict]:
    util = _intact_main_utilisation(cfg)
    return [
        _figure(
            "Tower 4's main before it broke (6 Nov 2020)",
            PRESS_NOV,
            "per cable, M4N out, jacks still, still air",
            NOV_FORCE_KIPS,
            _t3_main_kips(cfg),
            "kips",
            "predicted",
            LOAD_TOLERANCE,
        ),
        _figure(
            "the intact mains' safety factor above two",
            PRESS_SF,
            "the most used main, intact, still air",
            0.5,
            util,
            "utilisation",
            "predicted",
            criterion="model utilisation <= 0.5",
        )
        | {"verdict": "agrees" if util <= 0.5 else "disagrees"},
    ]


def thermal_causes(cfg) -> pd.DataFrame:
    """The fixed-jack height change per F under each candidate cause of its disagreement, one change at a time."""
    variants = (
        ("the preset (every steel member expands, towers not)", {}),
        ("backstays do not expand", {"network.backstay_expansion": False}),
        ("the truss does not expand", {"network.platform_expansion": False}),
        ("the tiedowns do not expand", {"network.tiedown_expansion": False}),
        ("the towers expand too (concrete, 1e-5 /K)", {"network.tower_expansion": True}),
        (
            f"the strand's {STRAND_EXPANSION_PER_K:g} /K (its maker's sheet)",
            {"network.thermal_expansion_per_k": STRAND_EXPANSION_PER_K},
        ),
    )
    record = -STROKE_PER_F_2002_IN / JACK_RATIO_2002
    rows = []
    for label, change in variants:
        rate = in_per_f(static_jack_response(cfg.replace(**change)).height_per_kelvin_m)
        rows.append({"variant": label, "height_in_per_f": rate, "model_over_record": rate / record})
    return pd.DataFrame(rows)


def _offset_for_height(cfg, cm_z_m: float) -> float:
    """The mains' length offset at which the constant-jack preset hangs its centre of mass at ``cm_z_m``: the
    calibration's (its continuation follows the equilibrium there, where a bracket's far end has none)."""
    from arecibo_casadi.calibrate import FitField, Observation, calibrate

    c = cfg.replace(**{"network.tiedowns": "constant"})
    obs = (Observation("cm_z_m", cm_z_m, 0.1, "the candidate height"),)
    return float(calibrate(c, (FitField("network.main_length_offset_m", -20.0, 20.0),), obs).values[0])


def load_causes(cfg, quick: bool) -> pd.DataFrame:
    """Tower 4's main after August under each candidate cause of its disagreement (the auxiliaries' share, the
    weight, the height), one change at a time."""
    variants = [
        ("the preset (auxiliaries at the mains' strain, 815 t, 150 m)", {}),
        ("the jacks held at their tension (constant)", {"network.tiedowns": "constant"}),
        ("every chain cut at its plan distance (another auxiliaries' share)", {"network.length_rule": "plan_distance"}),
        ("the auxiliaries 0.5 m longer (less of the share)", {"network.aux_length_offset_m": 0.5}),
        ("the platform 10 % lighter (733.5 t)", {"platform.mass_kg": 0.9 * cfg.platform.mass_kg}),
    ]
    if not quick:
        offset = _offset_for_height(cfg, 137.0)
        variants.append(("the platform at 137 m (the other public height)", {"network.main_length_offset_m": offset}))
    rows = []
    for label, change in variants:
        kips = _t3_main_kips(cfg.replace(**change))
        rows.append({"variant": label, "t4_main_kips": kips, "model_over_record": kips / NOV_FORCE_KIPS})
    return pd.DataFrame(rows)


def inputs_table(cfg) -> pd.DataFrame:
    """Figures of the record the model takes as input, or cannot compute, and why (so none is counted)."""
    set_kips = cfg.network.tiedown_tension_n * 2 * 3 / KIP_N
    return pd.DataFrame(
        [
            {
                "figure": "the six tiedowns' total at 70 F: 156 kips (2007)",
                "source": TD_DEC07,
                "how the model holds it": f"input: the set tension, {set_kips:.1f} kips in all",
            },
            {
                "figure": "per-corner totals at the jacks, 2009: td12 70.9, td4 47.5, td8 47.5 kips (166 in all)",
                "source": TD_2009,
                "how the model holds it": "not computable: the corners' shares follow the platform's balance (the "
                "lead removed in 2007, the instruments' parking), which the preset does not carry; it sets every "
                "tiedown equal",
            },
            {
                "figure": "'about 100 kips' vertical on M4N (the observatory's estimate)",
                "source": "issue 35 (no primary copy found)",
                "how the model holds it": "computed above, not judged: the estimate's method is not stated",
            },
        ]
    )


def _m4n_vertical_kips(cfg) -> float:
    """The vertical pull of M4N (T3:aux:a) on the platform, intact: the last element's tension along it, kips."""
    eq = solve_equilibrium(cfg)
    from arecibo_casadi.model.geometry import derive

    j = [ch.name for ch in derive(cfg).chains].index("T3:aux:a")
    last = eq.node_positions_m[j, -1] - eq.attachment_points_m[j]
    return float(eq.tensions_n[j, -1] * last[2] / np.linalg.norm(last) / KIP_N)


@dataclass
class RecordResults:
    figures: pd.DataFrame
    thermal_causes: pd.DataFrame
    load_causes: pd.DataFrame
    inputs: pd.DataFrame
    fits: pd.DataFrame
    sequence: dict | None
    m4n_vertical_kips: float
    largest_swing: tuple[float, float, float]  #: (kips, at the mass kg, Tower 12's corner at 2 deg with it, kips)
    timings: dict = field(default_factory=dict)


def compute(quick: bool = False) -> RecordResults:
    """Every figure (quick: without the 2020 sequence's runs and the 137 m variant)."""
    t0 = time.perf_counter()
    cfg = record_config()
    with Steps("record", 7) as steps:
        modulus = fit_tiedown_modulus(cfg.replace(**{"network.tiedown_modulus_pa": None}))
        steps.done("the tiedowns' modulus")
        response = static_jack_response(cfg)
        dome_kg = fit_dome_mass(cfg)
        steps.done("the dome")
        figures = _thermal_figures(cfg, response) + _dome_figures(cfg, dome_kg) + _load_figures(cfg)
        steps.done("figures")
        thermal = thermal_causes(cfg)
        steps.done("thermal causes")
        loads = load_causes(cfg, quick)
        steps.done("load causes")
        sequence = None
        if not quick:
            from arecibo_casadi.studies.failure_2020 import record_sequence

            sequence = record_sequence(cfg)
        steps.done("the 2020 sequence")
        m4n = _m4n_vertical_kips(cfg)
        swing, swing_kg = largest_swing_kips(cfg)
        low = float(corner_kips(cfg.replace(**{"instruments.dome_mass_kg": swing_kg}), DOME_SWEEP_ZENITHS_DEG[0])[0])
        steps.done("M4N, the swing's bound")
    fits = pd.DataFrame(
        [
            {
                "fitted": "network.tiedown_modulus_pa",
                "value": modulus,
                "preset": cfg.network.tiedown_modulus_pa,
                "to": f"the 2002 fit's jack ratio {JACK_RATIO_2002:g}",
            },
            {
                "fitted": "instruments.dome_mass_kg",
                "value": dome_kg,
                "preset": math.nan,
                "to": f"the corner in front of the dome at {HIGH_ZENITH_DEG:g} deg at {SLACK_N / KIP_N:g} kips",
            },
        ]
    )
    return RecordResults(
        figures=pd.DataFrame(figures),
        thermal_causes=thermal,
        load_causes=loads,
        inputs=inputs_table(cfg),
        fits=fits,
        sequence=sequence,
        m4n_vertical_kips=m4n,
        largest_swing=(swing, swing_kg, low),
        timings={"compute_s": time.perf_counter() - t0},
    )


def _count(figures: pd.DataFrame, verdict: str) -> int:
    return int((figures.verdict == verdict).sum())


def present(res: RecordResults, out: Path, command: str) -> Path:
    """Write ``record.md`` and its CSV tables into ``out``."""
    f = res.figures
    for name in ("figures", "thermal_causes", "load_causes", "fits"):
        getattr(res, name).to_csv(out / f"record_{name}.csv", index=False)
    predicted = f[f.status == "predicted"]
    identities = f[f.status == "identity"]
    remeasured = f[f.status == "remeasured"]
    thermal = res.thermal_causes
    record_rate = -STROKE_PER_F_2002_IN / JACK_RATIO_2002
    base_rate = float(thermal.height_in_per_f.iloc[0])
    needed_alpha = get_preset(PRESET).network.thermal_expansion_per_k * record_rate / base_rate
    best = thermal.iloc[(thermal.model_over_record - 1.0).abs().idxmin()]
    loads = res.load_causes
    closest = loads.iloc[(loads.model_over_record - 1.0).abs().idxmin()]
    base_kips = float(loads.t4_main_kips.iloc[0])
    largest = loads.iloc[(loads.t4_main_kips - base_kips).abs().idxmax()]
    within_load = list(loads.variant[(loads.model_over_record - 1.0).abs() <= LOAD_TOLERANCE])
    md = [
        "# The telescope against the public record",
        "",
        f"Generated by `{command}` in {res.timings['compute_s']:.0f} s. Every number comes from "
        "`arecibo_casadi.studies.record.compute` on the preset `as_observed_2020` with its jacks locked (the "
        "record's jacks were still while it measured); docs/model.md N43 states the readings and sources.",
        "",
        "## The figures",
        "",
        f"{len(predicted)} predicted figures: {_count(predicted, 'agrees')} agree, {_count(predicted, 'disagrees')} "
        f"disagree by their criteria; {len(identities)} identity ({_count(identities, 'agrees')} agrees): a figure "
        "that follows from two others by the algebra of any linear model (the 2002 fit's own three numbers hold "
        f"only two); {int((f.status == 'fitted').sum())} fitted figures (reproduced by construction, never counted "
        f"as agreement); {len(remeasured)} remeasured ({_count(remeasured, 'agrees')} agrees): a second measurement of "
        "a fitted figure, which tests the record's repeatability rather than the model.",
        "",
        markdown_table(
            f[
                [
                    "figure",
                    "condition",
                    "record",
                    "model",
                    "unit",
                    "status",
                    "model_over_record",
                    "criterion",
                    "verdict",
                ]
            ],
            ".4g",
        ),
        "",
        "Sources:",
        "",
    ]
    md += [f"* {name}: {src}" for name, src in zip(f.figure, f.source, strict=True)] + [""]
    md += [
        "## The fits",
        "",
        markdown_table(res.fits, ".6g"),
        "",
        "The preset's modulus is the first row's, fitted by the committed code (tests/test_record.py reproduces "
        "it). It stands for the wire rope and whatever it runs over and is anchored to, in series: a tiedown of "
        f"{res.fits.value.iloc[0] / 1e9:.1f} GPa effective against the strand's {STRAND_MODULUS_PA / 1e9:.1f} GPa.",
        "",
        "## The height per F with the jacks still: candidate causes",
        "",
        f"The fit of the jack ratio fixes how the suspension and the tiedowns share the stiffness; what is left is "
        f"the free thermal motion. The model gives {base_rate:.4f} in/F against the record's {record_rate:.4f} "
        f"(ratio {base_rate / record_rate:.3f}). Each candidate, one change at a time:",
        "",
        markdown_table(thermal, ".4g"),
        "",
        f"The closest is '{best.variant}' at {best.model_over_record:.3f} of the record. The rate is linear in the "
        f"expansion coefficient: matching it with the preset's members would need {needed_alpha:.3g} /K, "
        f"{'above' if needed_alpha > STRAND_EXPANSION_PER_K else 'within'} the {STRAND_EXPANSION_PER_K:g} /K of "
        "the strand's maker (docs/model.md N34); "
        + (
            "no steel gives it, so it is not tuned: the disagreement stands as the model's, its cause not found."
            if needed_alpha > STRAND_EXPANSION_PER_K
            else "a steel could give it."
        ),
        "",
        "## Tower 4's main after August: candidate causes",
        "",
        markdown_table(loads, ".4g"),
        "",
        f"The closest to the record's {NOV_FORCE_KIPS:g} kips is '{closest.variant}' at "
        f"{closest.model_over_record:.3f}; within the {100 * LOAD_TOLERANCE:g} % criterion: "
        + (", ".join(f"'{v}'" for v in within_load) if within_load else "none")
        + f"; the largest move from the preset is '{largest.variant}' ({largest.t4_main_kips - base_kips:+.1f} "
        "kips). No variant is adopted: each is a reading the record does not settle.",
        "",
        f"M4N's vertical pull on the intact platform: {res.m4n_vertical_kips:.1f} kips (the observatory's estimate "
        "'about 100 kips'; not judged, its method unknown).",
        "",
    ]
    if res.sequence is not None:
        s = res.sequence
        md += [
            "## The 2020 sequence at the rated strength",
            "",
            f"Stands through 10 August: {s['stands_10_aug']}; through 6 November: {s['stands_6_nov']}; falls at "
            f"the next main: {s['falls_at_the_next_main']} (peaks of T3's cables {s['T3_peak_10_aug']:.3f} and "
            f"{s['T3_peak_6_nov']:.3f} of their strength; the method: docs/results/failure_2020.md). The record's "
            f"sequence: {'reproduced' if s['the_records_sequence'] else 'not reproduced'}.",
            "",
        ]
    swing, swing_kg, low = res.largest_swing
    md += [
        "## The dome's sweep: what bounds the swing",
        "",
        f"A swing of Tower 12's corner cannot exceed that corner's tension at the low zenith angle less what a slack "
        f"tiedown still pulls (its own weight). Over dome masses of 20-300 t the largest swing the preset shows is "
        f"{swing:.1f} kips (at {swing_kg / 1e3:.0f} t, the corner then at {low:.1f} kips at 2 deg), "
        f"{'below' if swing < DOME_SWEEP_SWING_KIPS else 'above'} the record's {DOME_SWEEP_SWING_KIPS:g}: the "
        "preset sets every tiedown alike, while in 2009 Tower 12's corner carried 70.9 kips against 47.5 at the "
        "others (its corner set higher, so that the dome passing in front does not slacken it so soon: the Dec 2007 "
        "page). With equal corners the figure is "
        + ("out of the model's reach: not tuned." if swing < DOME_SWEEP_SWING_KIPS else "within reach."),
        "",
        "## Figures the model takes as input or cannot compute",
        "",
        markdown_table(res.inputs),
        "",
    ]
    path = out / "record.md"
    path.write_text("\n".join(md))
    return path


def main(argv=None) -> int:
    args = single_study_arguments(__doc__, argv)
    path = present(compute(quick=args.quick), args.out, study_command("record", args))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
