"""Chapter 7 of the thesis: the sensitivity analysis (tests 46-79 of table 7.1) and table 7.7 regenerated."""

from __future__ import annotations

import math
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from arecibo_casadi.report.tables import markdown_table  # noqa: E402
from arecibo_casadi.studies import finish_study, start_study, sweep_cases  # noqa: E402
from arecibo_casadi.studies.chapter6 import chapter_header  # noqa: E402
from arecibo_casadi.studies.claims import CLAIMS, judge  # noqa: E402
from arecibo_casadi.sweep import preset_where_missing  # noqa: E402

#: (variable, column, values, tests) of table 7.1; 10 m/s toward 0 deg unless the variable is the speed
VARIABLES = [
    ("Increase No. of Main Cables", "cables.n_per_tower", [3, 4, 5, 6, 7], range(46, 51)),
    ("Increase Tower Radius (cable length)", "tower_radius_m", [150.0, 180.0, 213.36, 240.0, 270.0], range(51, 56)),
    ("Increase Platform Mass", "platform.mass_kg", [4.0e5, 5.5e5, 7.0e5, 8.5e5, 1.0e6], range(64, 69)),
    ("Increase Tower Stiffness (No. of backstay cables)", "towers.n_backstay", [0, 1, 3, 5, 7, 9, 11], range(56, 63)),
    ("Increase Cable-Platform Attachment Radius", "platform.attach_radius_m", [20.0, 30.0, 38.01, 50.0], range(69, 73)),
]
PLASMA_SPEEDS = [2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0]

#: table 7.7 as printed
THESIS_7_7 = {
    "Increase No. of Main Cables": ("Decreases", "Constant", "Decreases", "Decreases (per cable)", "Constant"),
    "Increase Tower Radius (cable length)": ("Increases", "Constant", "Constant", "Increases", "Constant"),
    "Increase Platform Mass": ("Constant", "Constant", "Decreases", "Increases", "Constant"),
    "Increase Tower Stiffness (No. of backstay cables)": (
        "Decreases significantly",
        "Constant",
        "Decreases significantly",
        "Increases",
        "Decreases",
    ),
    "Increase Cable-Platform Attachment Radius": ("Increases", "Constant", "Decreases", "Decreases", "Constant"),
    "Using Plasma Rope": ("Increases", "Increases", "Increases", "Decreases", "Constant"),
}
COLUMNS_7_7 = ("error_in_fp", "error_out_fp", "tilt", "tension_per_cable", "tower_deflection")
#: the panels' axis labels, with units (table 7.7's quantities, 70 s averages)
PANEL_LABELS = {
    "error_in_fp": "error in FP [m]",
    "error_out_fp": "error out of FP [m]",
    "tilt": "tilt [rad]",
    "tension_per_cable": "tension per cable [N]",
    "tower_deflection": "tower-top motion [m]",
}
#: the swept columns as the panels' x labels, with units
X_LABELS = {
    "cables.n_per_tower": "main cables per tower",
    "tower_radius_m": "tower radius [m]",
    "platform.mass_kg": "platform mass [kg]",
    "towers.n_backstay": "backstay cables",
    "platform.attach_radius_m": "attachment radius [m]",
}
#: changes the thesis's text quotes (section, from-to): error in the focal plane, m
THESIS_CHANGES = {
    "cables.n_per_tower": ("7.2/error-change", (3, 7)),
    "tower_radius_m": ("7.3/error-change", (150, 270)),
}
#: relative change (last minus first, over the mean magnitude) below which a trend is called constant
CONSTANT_BAND = 0.05


def cases_sensitivity(quick: bool = False) -> pd.DataFrame:
    rows = []
    for variable, column, values, tests in VARIABLES:
        vals = [values[0], values[-1]] if quick else values
        tst = [tests[0], tests[-1]] if quick else list(tests)
        for v, t in zip(vals, tst, strict=True):
            rows.append({"test": t, "variable": variable, column: v, "wind_speed_m_s": 10.0})
    rows.append(
        {
            "test": 63,
            "variable": "Increase Tower Stiffness (No. of backstay cables)",
            "towers.k_eff_n_per_m": math.inf,
            "wind_speed_m_s": 10.0,
        }
    )
    speeds = [PLASMA_SPEEDS[0], PLASMA_SPEEDS[-1]] if quick else PLASMA_SPEEDS
    for k, s in enumerate(speeds):
        rows.append({"test": 73 + k, "variable": "Using Plasma Rope", "preset": "plasma_rope", "wind_speed_m_s": s})
        rows.append({"test": None, "variable": "Plasma baseline (original)", "preset": "original", "wind_speed_m_s": s})
    return preset_where_missing(pd.DataFrame(rows))


def _figures(res: pd.DataFrame) -> pd.DataFrame:
    """The five quantities of table 7.7 per case: 70 s averages, tension per real cable, T1 tower motion."""
    return pd.DataFrame(
        {
            "error_in_fp": res.error_in_fp_m_avg,
            "error_out_fp": res.error_out_fp_m_avg,
            "tilt": res.tilt_rad_avg,
            "tension_per_cable": res.tower_top_tension_t1_n_avg * res.tension_share_per_cable,
            "tower_deflection": res[[f"tower_deflection_t{c}_m_avg" for c in (1, 2, 3)]].abs().max(axis=1),
        }
    )


def _trend(values: np.ndarray) -> str:
    scale = np.mean(np.abs(values))
    change = (values[-1] - values[0]) / scale if scale > 0 else 0.0
    if abs(change) < CONSTANT_BAND:
        return "Constant"
    return ("Increases" if change > 0 else "Decreases") + (" significantly" if abs(change) > 1.0 else "")


def main(argv=None) -> int:
    """Chapter 7: every test of table 7.1 (46-79) and table 7.7 regenerated from our numbers."""
    args, out, t0 = start_study(argv, main.__doc__)
    res = sweep_cases(args, cases_sensitivity(args.quick), "sensitivity")  # computing: a case table in, a DataFrame out
    return present(res, out, args, t0)


def _variable_section(res: pd.DataFrame, figs: pd.DataFrame, variable: str, column: str, axes) -> tuple:
    """(trend of each table 7.7 column, markdown lines) of one swept variable; its panels drawn on ``axes``."""
    sel = (res.variable == variable) & res[column].notna()
    x = res.loc[sel, column].to_numpy(dtype=float)
    f = figs[sel]
    trend = tuple(_trend(f[c].to_numpy()) for c in COLUMNS_7_7)
    for col, name in enumerate(COLUMNS_7_7):
        ax = axes[col]
        ax.plot(x, f[name], "o-")
        ax.set_xlabel(X_LABELS.get(column, column), fontsize=8)
        ax.set_ylabel(PANEL_LABELS[name], fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(variable, fontsize=9, loc="left")
    table = res.loc[sel, ["test", column]].reset_index(drop=True).join(f.reset_index(drop=True))
    table["static_error_in_fp"] = res.loc[sel, "static_error_in_fp_m"].to_numpy()
    table["static_tilt"] = res.loc[sel, "static_tilt_rad"].to_numpy()
    sections = [
        f"### {variable} (tests {int(table.test.min())}-{int(table.test.max())})",
        "",
        markdown_table(table, ".4g"),
        "",
    ]
    if column in THESIS_CHANGES:
        key, (lo, hi) = THESIS_CHANGES[column]
        quoted, where = CLAIMS[key].value, CLAIMS[key].section
        change = float(f.error_in_fp.iloc[-1] - f.error_in_fp.iloc[0])
        sections += [
            f"Thesis ({where}): from {lo:g} to {hi:g} the error in the focal plane changes by {1e3 * quoted:+.2g} mm. "
            f"Ours: {1e3 * change:+.3g} mm; {judge(key, change)}.",
            "",
        ]
    if column == "towers.n_backstay":
        rigid = res[(res.variable == variable) & res["towers.k_eff_n_per_m"].notna()]
        rf = _figures(rigid)
        sections += [
            f"Test 63 (k_eff infinite, no tower motion): error in FP {rf.error_in_fp.iloc[0]:.4g} m, tilt "
            f"{rf.tilt.iloc[0]:.4g} rad, tension per cable {rf.tension_per_cable.iloc[0]:.4g} N.",
            "",
        ]
    if column == "platform.mass_kg":
        sections += [
            "Table 7.5: minimum breaking strength 4.6439e6 N per mainstay; the thesis reaches it at 1000 t "
            f"(about 4.5e6 N per cable). Ours at 1000 t: {f.tension_per_cable.iloc[-1]:.4g} N per cable (70 s average "
            f"of the first element), {res.loc[sel, 'static_max_tension_per_cable_n'].iloc[-1]:.4g} N the largest "
            "element in the steady state.",
            "",
        ]
    return trend, sections


def _plasma_section(res: pd.DataFrame, axes) -> tuple:
    """(trend of each table 7.7 column, markdown lines) of the plasma rope against steel; panels on ``axes``."""
    plasma = res[res.variable == "Using Plasma Rope"].reset_index(drop=True)
    base = res[res.variable == "Plasma baseline (original)"].reset_index(drop=True)
    fp, fb = _figures(plasma), _figures(base)
    # the plasma trend is plasma against steel at the same speeds (averaged over the speeds)
    trend = tuple(_trend(np.array([float(np.mean(fb[c])), float(np.mean(fp[c]))])) for c in COLUMNS_7_7)
    for col, name in enumerate(COLUMNS_7_7):
        ax = axes[col]
        ax.plot(plasma.wind_speed_m_s, fp[name], "o-", label="plasma rope")
        ax.plot(base.wind_speed_m_s, fb[name], "s--", label="steel (original)")
        ax.set_xlabel("wind speed [m/s]", fontsize=8)
        ax.set_ylabel(PANEL_LABELS[name], fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    axes[0].set_title("Using plasma rope, against steel", fontsize=9, loc="left")
    axes[0].legend(fontsize=7)
    ptable = pd.DataFrame({"test": plasma.test, "wind_speed_m_s": plasma.wind_speed_m_s})
    for c in COLUMNS_7_7:
        ptable[f"plasma_{c}"] = fp[c]
        ptable[f"steel_{c}"] = fb[c]
    sections = [
        "### Using plasma rope (tests 73-79), against steel at the same speeds",
        "",
        markdown_table(ptable, ".4g"),
        "",
    ]

    return trend, sections


def _table_7_7(ours: dict) -> pd.DataFrame:
    """Table 7.7: the thesis's trends against ours, entry by entry."""
    rows = []
    for variable, thesis in THESIS_7_7.items():
        mine = ours.get(variable, ("",) * 5)
        for c, t, m in zip(COLUMNS_7_7, thesis, mine, strict=True):
            agree = t.split()[0] == m.split()[0]
            rows.append(
                {"variable": variable, "quantity": c, "thesis": t, "ours": m, "agree": "yes" if agree else "no"}
            )
    return pd.DataFrame(rows)


def present(res: pd.DataFrame, out, args, t0: float) -> int:
    """Presenting: the CSV, figures and markdown of ``sensitivity`` from the swept results ``res``."""
    res.to_csv(out / "sensitivity.csv", index=False)
    figs = _figures(res)
    ours, sections = {}, []
    fig, axes = plt.subplots(len(VARIABLES) + 1, 5, figsize=(16, 3 * (len(VARIABLES) + 1)))
    for row, (variable, column, _, _) in enumerate(VARIABLES):
        ours[variable], lines = _variable_section(res, figs, variable, column, axes[row])
        sections += lines
    ours["Using Plasma Rope"], lines = _plasma_section(res, axes[-1])
    sections += lines
    fig.tight_layout()
    fig.savefig(out / "sensitivity.png", dpi=100)
    plt.close(fig)
    cmp = _table_7_7(ours)
    peak_defl = res[[f"tower_deflection_t{c}_m_peak" for c in (1, 2, 3)]].abs().max(axis=1)
    peak_row = res.loc[peak_defl.idxmax()]
    peak_test = "?" if pd.isna(peak_row.test) else int(peak_row.test)
    cmp.to_csv(out / "table_7_7.csv", index=False)
    n_agree = int((cmp.agree == "yes").sum())
    md = chapter_header(
        "Chapter 7: sensitivity analysis",
        "sensitivity",
        args,
        "Every test of table 7.1 at 10 m/s toward 0 deg (the plasma rope over 2-14 m/s). A trend is called "
        f"constant when the change from the first to the last value is below {100 * CONSTANT_BAND:g} % of the mean "
        "magnitude, 'significantly' above 100 %. Tension is per real cable (N8), tower deflection the largest "
        "wind-induced motion of the three tower tops.",
    ) + [
        "## Table 7.7 regenerated",
        "",
        f"{n_agree} of {len(cmp)} entries agree in direction with the thesis (the `agree` column: the trend's first "
        "word, increases, decreases or constant, is the thesis's; 'significantly' is not compared).",
        "",
        markdown_table(cmp, ".4g"),
        "",
        "Where we disagree, the numbers are in the sections below. The error out of the focal plane is at most "
        f"{1e3 * figs.error_out_fp.abs().max():.3g} mm in every case: the thesis called its trends constant "
        "(insignificant); by our relative rule they are not constant; its size against the thesis's 'insignificant': "
        f"{judge('6.7.1/error-out-insignificant', float(figs.error_out_fp.abs().max()))}. The wind-induced tower-top motion, "
        f"averaged over the 70 s, is at most {1e3 * figs.tower_deflection.max():.3g} mm in every case; its peak (the largest "
        f"sample of the three towers) is {1e3 * peak_defl.max():.3g} mm, in test {peak_test}, against the {CLAIMS['7.6/tower-limit'].value:g} mm "
        f"limit of the optimisation ({judge('7.6/tower-limit', 1e3 * peak_defl.max())}).",
        "",
        "![sensitivity](sensitivity.png)",
        "",
        *sections,
        f"Run time: {time.perf_counter() - t0:.1f} s ({int(res.cached.sum())} of {len(res)} cases from the cache).",
        "",
    ]
    return finish_study(out, "sensitivity.md", md, args)


main_sensitivity = main
