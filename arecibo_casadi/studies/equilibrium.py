"""Equilibrium report: our static equilibrium beside every number the thesis gives for it.

Writes ``equilibrium.md`` into its output folder (``--out``), CSV tables and PNG
figures. ``--quick`` shortens the undamped settle (the full 1500 s run takes a
few minutes of wall time) and is what the test suite runs.

    arecibo study equilibrium --out docs/results   # regenerate the committed report
    arecibo study equilibrium --quick --out /tmp/report
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from arecibo_casadi import SteadyWind, original, plasma_rope, solve_equilibrium, upgraded  # noqa: E402
from arecibo_casadi.model.geometry import derive, tower_stiffness  # noqa: E402
from arecibo_casadi.report.tables import markdown_table as _md_table  # noqa: E402
from arecibo_casadi.simulate.settle import settle  # noqa: E402
from arecibo_casadi.studies import single_study_arguments  # noqa: E402
from arecibo_casadi.studies.claims import CLAIMS, judge  # noqa: E402


def depth_35(config, ea_n: float) -> dict | None:
    """What a 35 m depth below the tower tops would need: the cables' E A (alone), its tension and deflection
    (None when no modulus between 1 GPa and ours gives it)."""
    e_lo, e_hi = 1e9, config.cables.youngs_modulus_pa

    def depth(e):
        return solve_equilibrium(config.replace(**{"cables.youngs_modulus_pa": e})).depth_below_tower_tops_m

    if (depth(e_lo) - 35.0) * (depth(e_hi) - 35.0) > 0:
        return None
    for _ in range(50):
        mid = math.sqrt(e_lo * e_hi)
        if depth(mid) > 35.0:
            e_lo = mid
        else:
            e_hi = mid
    soft = solve_equilibrium(config.replace(**{"cables.youngs_modulus_pa": math.sqrt(e_lo * e_hi)}))
    return {
        "ea_n": ea_n * math.sqrt(e_lo * e_hi) / config.cables.youngs_modulus_pa,
        "tension_n": float(soft.first_element_tension_n[0]),
        "deflection_m": float(soft.tower_top_deflection_m[0]),
    }


def _depth_35_text(d: dict | None, ea_n: float) -> str:
    if d is None:
        return " No cable modulus between 1 GPa and ours gives a 35 m depth."
    return (
        f" A 35 m depth would need cables {ea_n / d['ea_n']:.2g} times softer (E A = {d['ea_n']:.2g} N, the rootfinder "
        f"with the modulus alone changed), at a tension of {d['tension_n'] / 1e6:.3g} MN, which would move the towers "
        f"{100 * d['deflection_m']:.0f} cm."
    )


def _ea(config) -> float:
    """E A of one tower's mainstays together, N."""
    return derive(config).cable_area_m2 * config.cables.youngs_modulus_pa


def _orders_text(values) -> str:
    v = np.asarray(values, dtype=float)
    d = np.abs(np.diff(v))
    orders = np.log2(d[:-1] / d[1:])
    return ", ".join(f"{o:.2f}" for o in orders)


def _richardson(values) -> float:
    """The limit from the two finest values at the order observed on the three finest."""
    v = np.asarray(values, dtype=float)
    p = math.log2(abs(v[-2] - v[-3]) / abs(v[-1] - v[-2]))
    return float(v[-1] + (v[-1] - v[-2]) / (2**p - 1))


def _trend(values, direction: str) -> str:
    """A computed verdict on a thesis trend: 'rises' or 'falls' at every step."""
    d = np.diff(np.asarray(values, dtype=float))
    ok = bool((d > 0).all()) if direction == "rises" else bool((d < 0).all())
    return f"{direction} at every step" if ok else f"does not {direction[:-1]} at every step (steps {np.round(d, 4)})"


def drag_area_curve(config) -> pd.DataFrame:
    """The truss's C_D A against the angle of attack (deg): from the model's drag function (the force on a platform
    tilted so that its vertical sides meet the wind at alpha, over the dynamic pressure) and from eq. 5.22."""
    import casadi as ca

    from arecibo_casadi.model.aero import platform_drag

    a = config.aero
    cda_side, cda_top = a.cd_side * a.area_side_m2, a.cd_top * a.area_top_m2
    alpha = np.linspace(0.0, 90.0, 91)
    speed, rho = 10.0, a.air_density_kg_m3
    # the model: the drag force on a platform whose vertical sides meet the wind at alpha (the body z axis tilted
    # toward the wind), divided by the dynamic pressure
    model = np.array(
        [
            float(
                ca.norm_2(
                    platform_drag(
                        ca.DM([speed, 0.0, 0.0]),
                        ca.DM([math.cos(math.radians(al)), 0.0, math.sin(math.radians(al))]),
                        rho,
                        cda_side,
                        cda_top,
                        a.speed_regularisation_m_s,
                    )
                )
            )
            / (0.5 * rho * speed**2)
            for al in alpha
        ]
    )
    eq_5_22 = cda_side * np.sin(np.radians(alpha)) ** 2 + cda_top * np.cos(np.radians(alpha)) ** 2
    return pd.DataFrame({"alpha_deg": alpha, "model_cda_m2": model, "eq_5_22_cda_m2": eq_5_22})


def _figures_5_11_and_7(config, curve, cables, masses, out) -> list[str]:
    """Figure 5.11 (the truss's C_D A against the angle of attack, model beside eq. 5.22) and figures 7.1, 7.2 and
    7.5 (equilibrium height and tension against mainstays and mass) as plots."""
    a = config.aero
    cda_side, cda_top = a.cd_side * a.area_side_m2, a.cd_top * a.area_top_m2
    alpha, model, eq_5_22 = curve.alpha_deg, curve.model_cda_m2, curve.eq_5_22_cda_m2
    gap = float(np.max(np.abs(model - eq_5_22)) / cda_side)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    axes[0, 0].plot(alpha, model, lw=2, label="model (aero.platform_drag / dynamic pressure)")
    axes[0, 0].plot(alpha, eq_5_22, "k--", lw=1, label="eq. 5.22")
    axes[0, 0].set_xlabel("angle of attack [deg] (90: wind normal to the vertical sides)")
    axes[0, 0].set_ylabel("C_D A [m^2]")
    axes[0, 0].set_title("figure 5.11", fontsize=9)
    axes[0, 0].legend(fontsize=7)
    axes[0, 1].plot(cables.cables_per_tower, cables.cm_z_m, "o-")
    axes[0, 1].set_xlabel("mainstay cables per tower")
    axes[0, 1].set_ylabel("equilibrium CM height [m]")
    axes[0, 1].set_title("figure 7.1", fontsize=9)
    axes[1, 0].plot(cables.cables_per_tower, cables.tension_per_cable_n / 1e6, "o-")
    axes[1, 0].set_xlabel("mainstay cables per tower")
    axes[1, 0].set_ylabel("tension per cable [MN]")
    axes[1, 0].set_title("figure 7.2", fontsize=9)
    axes[1, 1].plot(masses.mass_t, masses.cm_z_m, "o-")
    axes[1, 1].set_xlabel("platform mass [t]")
    axes[1, 1].set_ylabel("equilibrium CM height [m]")
    axes[1, 1].set_title("figure 7.5", fontsize=9)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "equilibrium_figures.png", dpi=110)
    plt.close(fig)
    return [
        "## Figures 5.11, 7.1, 7.2 and 7.5",
        "",
        "![figures 5.11, 7.1, 7.2, 7.5](equilibrium_figures.png)",
        "",
        f"Figure 5.11: the truss's C_D A runs from {cda_top:.4g} m^2 (wind along the body's z axis, 0 deg) to "
        f"{cda_side:.4g} m^2 (normal to the vertical sides, 90 deg). The model's drag function, evaluated on a "
        "tilted platform, and eq. 5.22 written out here differ by at most "
        f"{gap:.1g} of the side value: "
        + judge("5.22/truss-drag", gap)
        + " (the 1 mm/s speed regularisation is what is left).",
        "",
    ]


@dataclass
class EquilibriumResults:
    """Every solve the equilibrium report needs (rootfinder, settles, the model's drag function); no markdown."""

    quick: bool
    eq: object  #: original, closed-form tower tops
    ex: object  #: original, exact tower tops
    upgraded: object
    plasma_rope: object
    masses: list  #: (mass t, Equilibrium)
    cables: list  #: (mainstays per tower, Equilibrium)
    discretisation: list  #: (elements, first call, repeat, exact tower tops)
    wind: list  #: (speed m/s, Equilibrium)
    depth_35: dict | None
    drag_curve: pd.DataFrame
    settle_damped: object
    settle_thesis: object
    settle_long_s: float
    t_start: float


def compute(quick: bool = False) -> EquilibriumResults:
    """The solves of the report: original both ways, the presets, the mass and mainstay sweeps, the refinement,
    steady wind, what a 35 m depth needs, the drag-area curve and the two settles."""
    t_start = time.perf_counter()
    o = original()
    eq = solve_equilibrium(o)
    ex = solve_equilibrium(o.replace(tower_top_model="exact"))
    masses = [(m, solve_equilibrium(o.replace(**{"platform.mass_kg": m * 1000.0}))) for m in (400, 550, 700, 850, 1000)]
    cables = [(n, solve_equilibrium(o.replace(**{"cables.n_per_tower": n}))) for n in range(3, 8)]
    disc = []
    for n in (5, 10, 20, 40):
        first = solve_equilibrium(o.replace(n_elements=n))  # includes building the graph of this structure
        disc.append(
            (
                n,
                first,
                solve_equilibrium(o.replace(n_elements=n)),
                solve_equilibrium(o.replace(n_elements=n, tower_top_model="exact")),
            )
        )
    wind = [
        (s_, solve_equilibrium(o, SteadyWind(speed_m_s=float(s_)), reference=eq)) for s_ in (0, 5, 10, 15, 20, 25, 30)
    ]
    ea = derive(o).cable_area_m2 * o.cables.youngs_modulus_pa
    long_s = 20.0 if quick else 1500.0
    return EquilibriumResults(
        quick,
        eq,
        ex,
        solve_equilibrium(upgraded()),
        solve_equilibrium(plasma_rope()),
        masses,
        cables,
        disc,
        wind,
        depth_35(o, ea),
        drag_area_curve(o),
        settle(o, duration_s=300.0, extra_damping_per_s=0.5),
        settle(o, duration_s=long_s),
        long_s,
        t_start,
    )


def main(argv: list[str] | None = None) -> int:
    args = single_study_arguments(__doc__, argv)
    out = args.out
    return present(compute(quick=args.quick), out)


def _depth_section(res: EquilibriumResults, out) -> list[str]:
    """Depth, tower-top deflection and the tension: its tables and figures written into ``out``, its markdown returned."""
    o = original()
    eq, ex = res.eq, res.ex
    md: list[str] = []
    rows = [
        (
            "depth of CM below tower tops [m]",
            "about 35 (s. 3.4.1)",
            eq.depth_below_tower_tops_m,
            ex.depth_below_tower_tops_m,
        ),
        (
            "tower-top deflection from zero tension [m]",
            "about 0.94 (s. 4.3.4)",
            eq.tower_top_deflection_m[0],
            ex.tower_top_deflection_m[0],
        ),
        (
            "closed-form minus exact deflection [m]",
            "about 0.018 (eq. 4.19)",
            eq.tower_top_deflection_m[0] - ex.tower_top_deflection_m[0],
            float("nan"),
        ),
        (
            "first-element tension, lumped cable [N]",
            "not stated",
            eq.first_element_tension_n[0],
            ex.first_element_tension_n[0],
        ),
        ("tension per real cable [N]", "not stated at 550 t", eq.tension_per_cable_n[0], ex.tension_per_cable_n[0]),
        ("CM height above dish bottom [m]", "about 150 (s. 1.3)", eq.cm_position_m[2], ex.cm_position_m[2]),
    ]
    df = pd.DataFrame(rows, columns=["quantity", "thesis", "ours (closed form)", "ours (exact tower top)"])
    df.to_csv(out / "equilibrium_original.csv", index=False)
    h = eq.depth_below_tower_tops_m
    d0 = derive(o)
    ea = d0.cable_area_m2 * o.cables.youngs_modulus_pa
    t1 = eq.first_element_tension_n[0]
    strain = t1 / ea
    lh = o.tower_radius_m - eq.tower_top_deflection_m[0] - o.platform.attach_radius_m
    drop = math.sqrt((d0.unstretched_length_m * (1 + strain)) ** 2 - lh**2)
    md += [
        "## Depth, tower-top deflection, tension",
        "",
        _md_table(df),
        "",
        f"The tower-top elevation is not in the thesis (errata 13); we set {o.tower_top_z_m} m so that the centre"
        " of mass sits at 150 m (section 1.3). The depth below the tower tops is then fixed by the physics, not by"
        f" that choice: {h:.2f} m, not the thesis's \"approximately 35 m\". The thesis's 94 cm tower deflection"
        f" needs T = k_eff x 0.94 m = {d0.towers.k_used_n_per_m[0] * 0.94:.3e} N,"
        f" and we find T = {t1:.3e} N with {eq.tower_top_deflection_m[0] * 100:.1f} cm: "
        + judge("4.3/deflection-94cm", t1, value=d0.towers.k_used_n_per_m[0] * 0.94)
        + f". With E A = {ea:.3e} N"
        f" (table 3.1, eq. 3.1) that tension is a strain of {strain:.4f}, and straight cables of"
        f" {d0.unstretched_length_m:.2f} m stretched that much over a span of {lh:.2f} m drop"
        f" sqrt(L^2 - span^2) = {drop:.1f} m."
        + _depth_35_text(res.depth_35, ea)
        + " We read the 35 m as a rounded figure, perhaps"
        " confused with the 35.07 m element length of eq. 3.7, which the text gives in the same paragraph.",
        "",
        f"The closed form neglects the mainstay angle at the tower top; the exact balance (errata 2) moves the tower"
        f" {100 * (eq.tower_top_deflection_m[0] - ex.tower_top_deflection_m[0]):.2f} cm less"
        f" ({100 * (1 - ex.tower_top_deflection_m[0] / eq.tower_top_deflection_m[0]):.2f} %), against the thesis's 1.8 cm (1.9 %)."
        " The cosine of our first element's angle is"
        f" {np.cos(np.arcsin((eq.tower_top_positions_m[0, 2] - eq.node_positions_m[0, 0, 2]) / np.linalg.norm(eq.tower_top_positions_m[0] - eq.node_positions_m[0, 0]))):.4f},"
        " which is the ratio of the two deflections; the thesis's 1.9 % corresponds to a steeper cable, consistent with"
        " its deeper platform.",
        "",
    ]
    return md


#: table 7.2: the mainstays' effective areas for 3-7 cables per tower, m^2
TABLE_7_2_AREAS_M2 = (0.014, 0.018, 0.023, 0.027, 0.032)


def _k_eff_section(res: EquilibriumResults, out) -> list[str]:
    """The towers' effective stiffness (section 4.3): its tables and figures written into ``out``, its markdown returned."""
    o = original()
    _eq, _ex = res.eq, res.ex
    md: list[str] = []
    st = tower_stiffness(o.towers)
    names = [t.name for t in o.towers.geometry]
    i4 = names.index("T4")
    # (quantity, thesis, ours, claim): each row judged by its claim (the table 7.3 rows by their relative gap)
    k_rows = [
        ("T4 k_bc [N/m]", CLAIMS["4.3/T4-k_bc"].value, st.k_backstay_n_per_m[i4], "4.3/T4-k_bc"),
        ("T4 k_tower [N/m]", CLAIMS["4.3/T4-k_tower"].value, st.k_tower_n_per_m[i4], "4.3/T4-k_tower"),
        ("T4 k_eff [N/m]", CLAIMS["4.3/T4-k_eff"].value, st.k_eff_n_per_m[i4], "4.3/T4-k_eff"),
    ]
    thesis_73 = {0: 3.458e5, 1: 2.946e6, 3: 8.146e6, 5: 1.335e7, 7: 1.855e7, 9: 2.375e7}
    for n, v in thesis_73.items():
        k = tower_stiffness(o.replace(**{"towers.n_backstay": n}).towers).k_used_n_per_m[0]
        k_rows.append((f"average k_eff, {n} backstays [N/m] (table 7.3)", v, k, "7.3/k_eff-backstays"))
    ku = tower_stiffness(upgraded().towers).k_used_n_per_m[0]
    k_rows.append(
        ("upgraded average k_eff [N/m] (eq. 6.11)", CLAIMS["6.11/k_eff-upgraded"].value, ku, "6.11/k_eff-upgraded")
    )
    kdf = pd.DataFrame([r[:3] for r in k_rows], columns=["quantity", "thesis", "ours"])
    kdf["difference_%"] = 100 * (kdf["ours"] / kdf["thesis"] - 1)
    kdf["verdict"] = [
        judge(key, abs(ours / thesis - 1)) if CLAIMS[key].rule == "at_most" else judge(key, ours)
        for _q, thesis, ours, key in k_rows
    ]
    kdf.to_csv(out / "k_eff.csv", index=False)
    stiff = tower_stiffness(o.towers)
    t4 = o.towers.geometry[i4]
    i_t4 = 4.57e5 * t4.height_m**3 / (3.0 * o.towers.concrete_modulus_pa)
    b_, h_ = o.towers.section_b_m, o.towers.section_h_m
    i_bh = (b_ * h_**3 + (h_ - b_) * b_**3) / 12.0  # eq. 4.1
    k_bh = tower_stiffness(o.replace(**{"towers.second_moment_m4": i_bh}).towers).k_used_n_per_m[0]
    keff_shift = abs(k_bh / stiff.k_used_n_per_m[0] - 1.0)
    ratios = np.array(stiff.k_backstay_n_per_m) / np.array(stiff.k_tower_n_per_m)
    ratio_lo, ratio_hi = float(ratios.min()), float(ratios.max())
    md += [
        "## Effective tower stiffness (section 4.3, table 7.3)",
        "",
        _md_table(kdf),
        "",
        "The table 7.3 row for 5 backstays is printed 1.335E+03; we read 1.335E+07 (errata 9): ours "
        + judge(
            "7.3/k_eff-backstays", abs(float(kdf.ours[kdf.quantity.str.contains("5 backstays")].iloc[0]) / 1.335e7 - 1)
        )
        + ". Table 7.3's"
        f" 0-backstay row (the tower alone) is matched by table 4.2's I = {o.towers.second_moment_m4:g} m^4 ("
        + judge(
            "7.3/k_eff-backstays", abs(float(kdf.ours[kdf.quantity.str.contains(" 0 backstays")].iloc[0]) / 3.458e5 - 1)
        )
        + "), which is why the code keeps it; the T4 example's 4.57e5 N/m implies I = k H^3 / (3 E) = "
        f"{i_t4:.3g} m^4 ({100 * (i_t4 / o.towers.second_moment_m4 - 1):+.1f} %), and eq. 4.1 with the table's H and B, "
        f"(B H^3 + (H - B) B^3) / 12, gives {i_bh:.3g} m^4 (errata 17). The backstays are {ratio_lo:.0f} to {ratio_hi:.0f} times "
        "stiffer than the towers (the thesis: two orders of magnitude, read as at least 100 times: "
        f"{int((ratios >= 100).sum())} of {len(ratios)} towers reach it: {judge('4.3/two-orders', ratio_lo)}), so the choice of I moves k_eff by "
        f"{100 * keff_shift:.2g} % (I = {i_bh:.3g} against {o.towers.second_moment_m4:g} m^4)."
        f" The upgraded value differs by {100 * (ku / 1.977e7 - 1):+.2g} %: with the auxiliary backstays on the main "
        f"backstays' geometry we get {ku:.4e} N/m; the thesis does not say what geometry it gave them.",
        "",
    ]
    return md


def _presets_section(res: EquilibriumResults, out) -> list[str]:
    """Upgraded against original, and plasma rope: its tables and figures written into ``out``, its markdown returned."""
    o = original()
    eq, _ex = res.eq, res.ex
    md: list[str] = []
    u, pr = res.upgraded, res.plasma_rope
    md += [
        "## Upgraded against original, plasma rope",
        "",
        _md_table(
            pd.DataFrame(
                [
                    ("original", eq.cm_position_m[2], eq.tower_top_deflection_m[0], eq.tension_per_cable_n[0]),
                    ("upgraded", u.cm_position_m[2], u.tower_top_deflection_m[0], u.tension_per_cable_n[0]),
                    ("plasma_rope", pr.cm_position_m[2], pr.tower_top_deflection_m[0], pr.tension_per_cable_n[0]),
                ],
                columns=["preset", "cm_z_m", "tower_top_deflection_m", "tension_per_cable_n"],
            )
        ),
        "",
        f"Upgraded and original heights differ by {abs(u.cm_position_m[2] - eq.cm_position_m[2]):.3f} m; the thesis says"
        " within 0.6 m (section 6.8): "
        + judge("6.8/heights-0.6", abs(u.cm_position_m[2] - eq.cm_position_m[2]))
        + ". The plasma rope as run (six 2 in ropes, E = 37.4 GPa: "
        f"{_ea(o) / _ea(plasma_rope()):.2g} times less stiff"
        f" than the steel set, errata 11) carries {pr.tension_per_cable_n[0] / 1e6:.3f} MN per rope; eq. 7.2's rough"
        " estimate is 1.441 (printed kN, read MN, errata 10): ours "
        + judge("7.2/plasma-rope", pr.tension_per_cable_n[0])
        + "; the 2 in strand's strength is 1.579 MN. The"
        f" platform hangs {eq.cm_position_m[2] - pr.cm_position_m[2]:.2f} m lower.",
        "",
    ]
    return md


def _mass_and_cables_section(res: EquilibriumResults, out) -> list[str]:
    """Tension against mass (table 7.5), height against the mainstay cables (figure 7.1), figures 5.11 and 7: its tables and figures written into ``out``, its markdown returned."""
    o = original()
    _eq, _ex = res.eq, res.ex
    md: list[str] = []
    mrows = []
    for m, e in res.masses:
        mrows.append(
            (m, e.cm_position_m[2], e.depth_below_tower_tops_m, e.tension_per_cable_n[0], e.max_tension_per_cable_n)
        )
    mdf = pd.DataFrame(
        mrows, columns=["mass_t", "cm_z_m", "depth_m", "first_element_tension_per_cable_n", "max_tension_per_cable_n"]
    )
    mdf.to_csv(out / "tension_vs_mass.csv", index=False)
    md += [
        "## Tension per cable against platform mass (section 7.5, table 7.5)",
        "",
        _md_table(mdf),
        "",
        f"At 1000 t we find {mrows[-1][4] / 1e6:.3f} MN per cable at most; the thesis: approximately 4.5 MN ("
        + judge("7.5/tension-1000t", mrows[-1][4])
        + f"), with the minimum breaking strength {o.cables.breaking_strength_n / 1e6:.5g} MN (table 7.5) reached there ("
        + judge("7.5/strength-reached", mrows[-1][4] / o.cables.breaking_strength_n)
        + "). Figure 7.5: the height falls as the mass grows; "
        f"ours {_trend(mdf.cm_z_m, 'falls')}.",
        "",
    ]

    # 5. heights against number of mainstay cables (figure 7.1)
    crow = []
    for n, e in res.cables:
        crow.append((n, derive(e.config).cable_area_m2, e.cm_position_m[2], e.tension_per_cable_n[0]))
    cdf = pd.DataFrame(crow, columns=["cables_per_tower", "area_m2", "cm_z_m", "tension_per_cable_n"])
    cdf.to_csv(out / "height_vs_cables.csv", index=False)
    md += [
        "## Height against the number of mainstay cables (figure 7.1, 7.2, table 7.2)",
        "",
        _md_table(cdf),
        "",
        "Figures 7.1 and 7.2: the platform rises and the tension per cable falls as cables are added; ours: the "
        f"height {_trend(cdf.cm_z_m, 'rises')}, the tension per cable {_trend(cdf.tension_per_cable_n, 'falls')}. "
        "The areas against table 7.2's (0.014 ... 0.032 m^2): "
        + judge("7.2/areas", float(np.max(np.abs(cdf.area_m2.to_numpy() - np.array(TABLE_7_2_AREAS_M2)))))
        + ".",
        "",
    ]
    md += _figures_5_11_and_7(o, res.drag_curve, cdf, mdf, out)
    return md


def _discretisation_section(res: EquilibriumResults, out) -> list[str]:
    """Refining the cables: its tables and figures written into ``out``, its markdown returned."""
    original()
    _eq, _ex = res.eq, res.ex
    md: list[str] = []
    drow = []
    for n, first, a, b in res.discretisation:
        drow.append(
            (n, a.cm_position_m[2], b.cm_position_m[2], a.tower_top_deflection_m[0], first.solve_time_s, a.solve_time_s)
        )
    ddf = pd.DataFrame(
        drow,
        columns=[
            "elements",
            "cm_z_closed_form_m",
            "cm_z_exact_m",
            "deflection_closed_form_m",
            "first_call_s",
            "solve_time_s",
        ],
    )
    ddf.to_csv(out / "discretisation.csv", index=False)
    md += [
        "## Refining the cables",
        "",
        _md_table(ddf, ".9g"),
        "",
        "Observed orders of the height (log2 of the ratio of successive changes as the elements double): exact "
        f"tower-top balance {_orders_text(ddf.cm_z_exact_m)}, the thesis's closed form "
        f"{_orders_text(ddf.cm_z_closed_form_m)}. The closed form loads the tower with the first element's tension "
        "T1 = H / cos(beta1), and the chord angle beta1 of that element lies half an element from the tower top: "
        "an error of its own, which over 5-40 elements does not yet fall at a steady order. At 5 elements the "
        "heights are "
        f"{1e3 * abs(ddf.cm_z_exact_m.iloc[0] - _richardson(ddf.cm_z_exact_m)):.2g} mm (exact) and "
        f"{1e3 * abs(ddf.cm_z_closed_form_m.iloc[0] - _richardson(ddf.cm_z_closed_form_m)):.2g} mm (closed form) "
        "from their limits (Richardson from the two finest, at the observed order).",
        "",
    ]
    return md


def _inertia_section(res: EquilibriumResults, out) -> list[str]:
    """The platform's inertia (eq. 5.3): its tables and figures written into ``out``, its markdown returned."""
    o = original()
    _eq, _ex = res.eq, res.ex
    md: list[str] = []
    inertia = derive(o).platform_inertia_kg_m2
    # the slab's volume: its triangle (side b, height h = b sqrt(3) / 2) times its thickness w
    slab_m3 = 0.5 * o.platform.side_m * (o.platform.side_m * math.sqrt(3.0) / 2.0) * o.platform.depth_m
    md += [
        "## Platform inertia (eq. 5.3, tables 6.4, 7.4)",
        "",
        f"A uniform equilateral slab of side {o.platform.side_m:g} m and thickness {o.platform.depth_m:g} m gives Ixx = Iyy = {inertia[0]:.4e} and"
        f" Izz = {inertia[2]:.4e} kg m^2 at 550 t, against the CAD values 1.0316e8 and 1.9866e8 ("
        + judge("5.3/inertia-xx", inertia[0])
        + "; "
        + judge("5.3/inertia-zz", inertia[2])
        + "). It scales with"
        " mass, as tables 6.4 and 7.4 do except for their Iz entries at 815, 850 and 1000 t, which are a decade low"
        f" (errata 8). Table 5.1's gross volume 34313 m^3 is {34313.0 / slab_m3:.3g} times the slab's b h w / 2 = "
        f"{slab_m3:.0f} m^3; the inertia does not depend on it.",
        "",
    ]
    return md


def _wind_section(res: EquilibriumResults, out) -> list[str]:
    """The steady-wind mean response: its tables and figures written into ``out``, its markdown returned."""
    original()
    eq, _ex = res.eq, res.ex
    md: list[str] = []
    wrow = []
    for speed, e in res.wind:
        wrow.append(
            (
                speed,
                e.error_in_fp_m,
                e.error_out_fp_m,
                e.tilt_rad,
                e.tower_top_deflection_m[0] - eq.tower_top_deflection_m[0],
            )
        )
    wdf = pd.DataFrame(
        wrow, columns=["wind_m_s", "error_in_fp_m", "error_out_fp_m", "tilt_rad", "t1_deflection_change_m"]
    )
    wdf.to_csv(out / "steady_wind.csv", index=False)
    md += [
        "## Steady-wind mean response (static, 0 deg)",
        "",
        _md_table(wdf),
        "",
        f"The thesis's 70 s runs found a tilt of about 3.5e-4 rad at 20 m/s (section 6.7.1); the static tilt here is"
        f" {wrow[4][3]:.2e} rad. Errors grow with the square of the speed. The thesis's peak tower deflection of 6.2 mm"
        f" at 30 m/s is a dynamic peak relative to the equilibrium; the static change of T1's deflection is"
        f" {1e3 * wrow[6][4]:.2f} mm (the wind pushes the platform toward T1, whose cable unloads). The dynamic comparison belongs to the wind-run study.",
        "",
    ]
    return md


def _settle_section(res: EquilibriumResults, out) -> list[str]:
    """The settle against the rootfinder (section 6.6): its tables and figures written into ``out``, its markdown returned."""
    o = original()
    eq, _ex = res.eq, res.ex
    md: list[str] = []
    long_s = res.settle_long_s
    dd = derive(o)
    xi = o.cables.damping_ratio
    c_ours = 2 * xi * dd.cable_area_m2 * math.sqrt(o.cables.density_kg_m3 * o.cables.youngs_modulus_pa)
    c_literal = 2 * xi * eq.first_element_tension_n[0] / math.sqrt(o.gravity_m_s2)
    damped, thesis_damping = res.settle_damped, res.settle_thesis
    sd = pd.DataFrame(
        [
            (
                "damped (alpha = 0.5 1/s)",
                300.0,
                np.linalg.norm(damped.final_cm_m - eq.cm_position_m),
                damped.late_amplitude_m(),
                damped.wall_time_s,
                damped.n_steps,
            ),
            (
                "cable damping only (xi = 0.015)",
                long_s,
                np.linalg.norm(thesis_damping.final_cm_m - eq.cm_position_m),
                thesis_damping.late_amplitude_m(),
                thesis_damping.wall_time_s,
                thesis_damping.n_steps,
            ),
        ],
        columns=[
            "settle",
            "duration_s",
            "final_cm_minus_rootfinder_m",
            "late_peak_to_peak_z_m",
            "wall_time_s",
            "cvodes_steps",
        ],
    )
    sd.to_csv(out / "settle.csv", index=False)
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=False)
    ax[0].plot(thesis_damping.history.time_s, thesis_damping.history.cm_z_m, lw=0.6, label="cable damping only")
    ax[0].plot(damped.history.time_s, damped.history.cm_z_m, lw=1.2, label="added damping 0.5 1/s")
    ax[0].axhline(eq.cm_position_m[2], color="k", ls="--", lw=0.8, label="rootfinder")
    ax[0].set_ylabel("CM height [m]")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Release from the unstretched configuration (cf. figure 6.3)")
    ax[1].plot(thesis_damping.history.time_s, o.tower_radius_m - thesis_damping.history.deflection_t1_m, lw=0.6)
    ax[1].plot(damped.history.time_s, o.tower_radius_m - damped.history.deflection_t1_m, lw=1.2)
    ax[1].set_ylabel("T1 top radius [m]")
    ax[1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(out / "settle.png", dpi=120)
    plt.close(fig)
    md += [
        "## Settle against the rootfinder (section 6.6, figures 6.3, 6.4)",
        "",
        _md_table(sd),
        "",
        "![settle](settle.png)",
        "",
        f"With the element damping of errata 3 alone, {long_s:.0f} s is "
        f"{'not ' if thesis_damping.late_amplitude_m() > 1e-3 else ''}enough (criterion: below 1 mm peak to peak): the "
        f"platform moves {thesis_damping.late_amplitude_m():.2f} m peak to peak in the last tenth of the run. The heave "
        "mode's damping"
        " ratio from the cables (docs/results/modal.md) is small: the element dashpots act in series along the cable"
        " and only their vertical share works on heave. Eq. 3.11 read literally,"
        f" 2 xi sqrt(T A E eps / g) = 2 xi T / sqrt(g), would give {c_literal:.3g} N s/m per element at the equilibrium"
        f" tension against our {c_ours:.3g} (critical form, errata 3): {c_literal / c_ours:.1f} times more. With an added mass-proportional damping that vanishes at rest the settle"
        " reaches the rootfinder's point to round-off, which is the independent check of the rootfinder.",
        "",
    ]
    return md


def present(res: EquilibriumResults, out) -> int:
    """The CSV tables, figures and ``equilibrium.md`` of an :class:`EquilibriumResults` (no solves here)."""
    original()
    md: list[str] = [
        "# Static equilibrium against the thesis",
        "",
        "Generated by `arecibo study equilibrium"
        + (" --quick" if res.quick else "")
        + "`. Configuration `original` (table 6.1), 5 elements per cable, closed-form tower tops, unless stated.",
        "",
    ]
    for section in (
        _depth_section,
        _k_eff_section,
        _presets_section,
        _mass_and_cables_section,
        _discretisation_section,
        _inertia_section,
        _wind_section,
        _settle_section,
    ):
        md += section(res, out)
    md += [
        f"Report generated in {time.perf_counter() - res.t_start:.1f} s.",
        "",
    ]
    (out / "equilibrium.md").write_text("\n".join(md))
    print(f"wrote {out / 'equilibrium.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
