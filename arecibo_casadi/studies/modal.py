"""Modal report: the linearised modes of the Arecibo platform at equilibrium (the thesis did not compute them).

Writes ``modal.md`` into its output folder (``--out``), CSV tables and PNG figures:
the lowest modes of ``original`` and ``upgraded``; how the platform modes move
with platform mass, attachment radius, k_eff and mainstay cables; aerodynamic
damping under steady wind; and, as the elements per cable grow 5, 10, 20, 40,
the highest frequency, the stiffness ratio and the RK4 step limit they imply.

    arecibo study modal --out docs/results   # regenerate the committed report
    arecibo study modal --quick --out /tmp/modal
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

from arecibo_casadi import SteadyWind, original, solve_equilibrium, upgraded  # noqa: E402
from arecibo_casadi.modal import modal_analysis  # noqa: E402
from arecibo_casadi.report.plotting import plot_mode_shapes  # noqa: E402
from arecibo_casadi.report.tables import markdown_table  # noqa: E402
from arecibo_casadi.simulate.integrators import RK4_IMAG_LIMIT  # noqa: E402
from arecibo_casadi.studies import single_study_arguments  # noqa: E402

TABLE_COLUMNS = [
    "mode",
    "label",
    "frequency_hz",
    "period_s",
    "damping_ratio",
    "ke_platform_translation",
    "ke_platform_rotation",
    "ke_cables",
    "ke_cables_lateral",
    "pe_towers",
    "pe_cables_axial",
    "pe_geometric_and_gravity",
]


def platform_frequencies(modal) -> dict:
    """Heave, yaw and the two coupled x-type (surge and pitch) modes, tracked by their energy, Hz."""
    t = modal.table
    platform = t.ke_platform_translation + t.ke_platform_rotation
    x_type = (t.ke_surge + t.ke_pitch) / platform.where(platform > 0, 1.0)
    coupled = t[(platform >= 0.5) & (x_type > 0.5)]
    return {
        "heave_hz": float(t.frequency_hz[modal.platform_mode("heave")]),
        "yaw_hz": float(t.frequency_hz[modal.platform_mode("yaw")]),
        "rocking_lower_hz": float(coupled.frequency_hz.iloc[0]),
        "rocking_upper_hz": float(coupled.frequency_hz.iloc[1]),
    }


def sweep(base, key: str, values, label: str) -> pd.DataFrame:
    rows = []
    for v in values:
        m = modal_analysis(base.replace(**{key: v}))
        rows.append({label: v, **platform_frequencies(m)})
    return pd.DataFrame(rows)


MODES = ("heave_hz", "rocking_lower_hz", "yaw_hz", "rocking_upper_hz")


@dataclass
class ModalResults:
    """What the modal study computes (no figures, no markdown)."""

    quick: bool
    original: object  #: ModalAnalysis of original
    upgraded: object  #: ModalAnalysis of upgraded
    sweeps: dict  #: title -> DataFrame of the platform frequencies against one parameter
    keff_equilibria: pd.DataFrame  #: tension and height at the softest and the rigid tower tops of the k_eff sweep
    damping: pd.DataFrame  #: damping ratios of the platform modes against steady wind speed
    discretisation: pd.DataFrame  #: highest frequency, stiffness ratio, RK4 limit against the elements
    convergence: pd.DataFrame  #: platform frequencies against the elements, both tower-top models
    compute_s: float = 0.0


def compute(quick: bool = False) -> ModalResults:
    """The modes of original and upgraded, their sweeps, their damping under wind and their convergence."""
    t0 = time.perf_counter()
    o, u = original(), upgraded()
    m_o, m_u = modal_analysis(o), modal_analysis(u)
    keff = [5e6, math.inf] if quick else [5e6, 1.3356e7, 5e7, math.inf]
    sweeps = {
        "platform mass": sweep(
            o, "platform.mass_kg", [4e5, 8.15e5] if quick else [4e5, 5.5e5, 7e5, 8.15e5, 1e6], "mass_kg"
        ),
        "attachment radius": sweep(
            o, "platform.attach_radius_m", [20.0, 50.0] if quick else [20.0, 30.0, 38.01, 50.0], "attach_radius_m"
        ),
        "k_eff": sweep(o, "towers.k_eff_n_per_m", keff, "k_eff_n_per_m"),
        "mainstay cables": sweep(o, "cables.n_per_tower", [2, 8] if quick else [2, 4, 6, 8], "mainstay_cables"),
    }
    ends = []
    for k in (keff[0], keff[-1]):
        e = solve_equilibrium(o.replace(**{"towers.k_eff_n_per_m": k}))
        ends.append(
            {
                "k_eff_n_per_m": k,
                "tower_top_tension_n": float(e.tower_top_tension_n[0]),
                "cm_z_m": float(e.cm_position_m[2]),
            }
        )
    rows = []
    for speed in (0.0, 10.0) if quick else (0.0, 5.0, 10.0, 20.0, 30.0):
        m = modal_analysis(o, SteadyWind(speed_m_s=speed))
        freqs = platform_frequencies(m)
        t = m.table.set_index("frequency_hz")
        rows.append(
            {
                "wind_speed_m_s": speed,
                **{f"zeta_{k[:-3]}": float(t.damping_ratio[v]) for k, v in freqs.items()},
                "stiffness_asymmetry": m.stiffness_asymmetry,
            }
        )
    damping = pd.DataFrame(rows)
    disc, conv = [], []
    for n in (5, 10) if quick else (5, 10, 20, 40):
        for model in ("closed_form", "exact"):
            t1 = time.perf_counter()
            m = modal_analysis(o.replace(n_elements=n, tower_top_model=model))
            elapsed = time.perf_counter() - t1
            conv.append({"n_elements": n, "tower_top_model": model, **platform_frequencies(m)})
            if model == "closed_form":
                lam_max = m.max_eigenvalue_magnitude
                disc.append(
                    {
                        "n_elements": n,
                        "n_states": 2 * m.layout.nq,
                        "lowest_hz": float(m.frequencies_hz.min()),
                        "highest_hz": float(m.frequencies_hz.max()),
                        "max_abs_eigenvalue_per_s": lam_max,
                        "stiffness_ratio": m.stiffness_ratio,
                        "rk4_step_limit_s": RK4_IMAG_LIMIT / lam_max,
                        "rk4_steps_for_70_s": math.ceil(70.0 * lam_max / RK4_IMAG_LIMIT),
                        "modal_analysis_s": elapsed,
                    }
                )
    return ModalResults(
        quick,
        m_o,
        m_u,
        sweeps,
        pd.DataFrame(ends),
        damping,
        pd.DataFrame(disc),
        pd.DataFrame(conv),
        time.perf_counter() - t0,
    )


def _direction(values) -> str:
    d = np.diff(np.asarray(values, dtype=float))
    if (d > 0).all():
        return "rises"
    if (d < 0).all():
        return "falls"
    return "is not monotonic"


def _monotone(conv: pd.DataFrame, mode: str) -> bool:
    """True when the mode's frequency moves one way only as the elements grow, for both tower-top models."""
    for model in ("closed_form", "exact"):
        d = np.diff(conv[conv.tower_top_model == model][mode].to_numpy())
        if not ((d >= 0).all() or (d <= 0).all()):
            return False
    return True


def _orders(conv: pd.DataFrame, model: str, mode: str) -> np.ndarray:
    """log2 of the ratio of successive changes of one mode's frequency as the elements double."""
    f = conv[conv.tower_top_model == model][mode].to_numpy()
    d = np.abs(np.diff(f))
    return np.log2(d[:-1] / d[1:]) if len(d) > 1 else np.array([])


def _introduction(command_quick: bool) -> list[str]:
    return [
        "# Modal analysis at equilibrium",
        "",
        "Generated by `arecibo study modal" + (" --quick" if command_quick else "") + "`. "
        "Linearisation of the full model at its rootfinder equilibrium: the Jacobian from CasADi, "
        "M y'' + C y' + K y = 0 with small body-axis rotations as the platform's rotation coordinates "
        "(see `arecibo_casadi/modal.py`). 5 elements per cable and closed-form tower tops unless stated. "
        "The thesis computed no modes, so there is no thesis number to compare with; the checks are the tests "
        "in `tests/test_modal.py` (conjugate pairs, finite-difference Jacobian, hand estimate of heave, "
        "FFT of a nonlinear free decay within 1 %, symmetric pairs, convergence) and the free decays run by "
        "MoorDyn (docs/results/peers.md).",
        "",
        "Energy shares: `ke_platform_translation` + `ke_platform_rotation` + `ke_cables` = 1 are the shares of the "
        "mode's kinetic energy in platform translation, platform rotation and cable motion; `ke_cables_lateral` is "
        "the part of `ke_cables` out of each cable's vertical plane. `pe_towers` + `pe_cables_axial` + "
        "`pe_geometric_and_gravity` = 1 are the shares of its strain energy in the tower-top springs, in cable "
        "stretching, and the rest: the geometric stiffness of the tension (pendulum and string action) and "
        "gravity, which can be negative.",
        "",
    ]


def _lowest_modes(res: ModalResults, out) -> list[str]:
    """The lowest modes of both presets (modes_*.csv, mode_shapes_original.png)."""
    m_o, m_u = res.original, res.upgraded
    md: list[str] = []
    for name, m in (("original", m_o), ("upgraded", m_u)):
        m.table.to_csv(out / f"modes_{name}.csv", index=False)
        md += [
            f"## Lowest modes, `{name}`",
            "",
            f"{len(m.table)} modes; largest |lambda| {m.max_eigenvalue_magnitude:.4g} 1/s "
            f"({m.max_eigenvalue_magnitude / (2 * math.pi):.4g} Hz), stiffness ratio {m.stiffness_ratio:.4g}, "
            f"stiffness asymmetry ||K - K^T|| / ||K|| = {m.stiffness_asymmetry:.2e} (closed-form tower tops "
            "are not derived from a potential).",
            "",
            markdown_table(m.table[TABLE_COLUMNS].head(14), ".4g"),
            "",
        ]
    plot_mode_shapes(m_o, list(range(6)), out / "mode_shapes_original.png")
    t = m_o.table
    six = ", ".join(f"{r.label} ({r.frequency_hz:.3g} Hz)" for r in t.head(6).itertuples())
    first_cable = t[~t.label.str.split("+").str[0].isin(["surge", "sway", "heave", "roll", "pitch", "yaw"])]
    md += [
        f"The six lowest modes of `original`, in order: {six}. The first mode that is not a platform mode is "
        + (
            f"mode {int(first_cable['mode'].iloc[0])}, {first_cable.label.iloc[0]} at "
            f"{first_cable.frequency_hz.iloc[0]:.3g} Hz"
            if len(first_cable)
            else "beyond the table"
        )
        + ": above the platform modes lie the cable string modes.",
        "",
        "![lowest mode shapes](mode_shapes_original.png)",
        "",
    ]
    return md


def _sweeps(res: ModalResults, out) -> list[str]:
    """The platform modes against the chapter 7 parameters (modal_vs_*.csv, modal_sweeps.png)."""
    md: list[str] = []
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    md += ["## Platform modes against the chapter 7 parameters", ""]
    trends = []
    for ax, (title, df) in zip(axes.ravel(), res.sweeps.items(), strict=True):
        xcol = df.columns[0]
        df.to_csv(out / f"modal_vs_{xcol}.csv", index=False)
        xs = df[xcol].replace(math.inf, 2e8) if xcol == "k_eff_n_per_m" else df[xcol]
        for col in MODES:
            ax.plot(xs, df[col], marker="o", label=col.replace("_hz", ""))
        if xcol == "k_eff_n_per_m":
            ax.set_xscale("log")
            ax.set_xlabel("k_eff [N/m] (rigid plotted at 2e8)")
        else:
            ax.set_xlabel(xcol)
        ax.set_ylabel("frequency [Hz]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        md += [f"### {title}", "", markdown_table(df, ".4g"), ""]
        trends.append(
            f"as the {title} grows, " + ", ".join(f"{c.replace('_hz', '')} {_direction(df[c])}" for c in MODES)
        )
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "modal_sweeps.png", dpi=110)
    plt.close(fig)
    soft, rigid = res.keff_equilibria.iloc[0], res.keff_equilibria.iloc[-1]
    md += [
        "![platform modes against parameters](modal_sweeps.png)",
        "",
        "Reading the sweeps (each trend computed over the table's values): " + "; ".join(trends) + ". "
        "A heavier platform is heavier but also tightens the cables, which stiffen with tension; a larger "
        "attachment radius lengthens the lever arm of rocking and yaw; stiffer towers stiffen the modes that put "
        "strain energy in the tower-top springs (`pe_towers`), and change the equilibrium: from "
        f"{soft.k_eff_n_per_m:.3g} N/m to rigid towers the tower-top tension goes from "
        f"{soft.tower_top_tension_n / 1e6:.3g} to {rigid.tower_top_tension_n / 1e6:.3g} MN and the platform from "
        f"{soft.cm_z_m:.2f} to {rigid.cm_z_m:.2f} m (the rootfinder), which moves yaw, set by the tension, too.",
        "",
    ]
    return md


def _damping(res: ModalResults, out) -> list[str]:
    """The platform modes' damping under steady wind (modal_damping_vs_wind.csv)."""
    damping = res.damping
    damping.to_csv(out / "modal_damping_vs_wind.csv", index=False)
    rest = damping[damping.wind_speed_m_s == 0.0].iloc[0]
    rising = all(_direction(damping[c]) == "rises" for c in damping.columns if c.startswith("zeta_"))
    return [
        "## Damping ratios of the platform modes under steady wind (0 deg)",
        "",
        markdown_table(damping, ".3g"),
        "",
        "At rest the only damping is the cables' internal damping (critical-form, xi = 0.015 per element, "
        f"errata 3): heave is damped at {rest.zeta_heave:.2g} of critical, yaw at {rest.zeta_yaw:.2g}. "
        "These are the rates of small motions about the equilibrium; the settle's large release decays faster than "
        "this linear rate (measured in docs/results/settle_decay.md, which sets the two side by side), and still does "
        "not finish in the thesis's 1500 s (docs/results/settle_chapter6.md). The wind's drag is linear in "
        "the relative velocity about the mean, so it adds damping; "
        + (
            "every platform mode's damping rises with the wind speed"
            if rising
            else "not every platform mode's damping rises with the wind speed (see the table)"
        )
        + "; the platform's drag also makes K non-symmetric (the asymmetry column).",
        "",
    ]


def _refinement(res: ModalResults, out) -> list[str]:
    """Stiffness and convergence as the cables are refined (modal_discretisation.csv, modal_convergence.csv)."""
    m_o = res.original
    disc, conv = res.discretisation, res.convergence
    disc.to_csv(out / "modal_discretisation.csv", index=False)
    conv.to_csv(out / "modal_convergence.csv", index=False)
    growth = disc.max_abs_eigenvalue_per_s.to_numpy()
    growth_ratio = growth[1:] / growth[:-1]
    orders = {
        (model, mode): _orders(conv, model, mode)
        for model in ("closed_form", "exact")
        for mode in ("heave_hz", "yaw_hz", "rocking_lower_hz")
    }
    order_text = "; ".join(
        f"{mode.replace('_hz', '')} ({model}) {', '.join(f'{o:.2f}' for o in v)}"
        for (model, mode), v in orders.items()
        if len(v)
    )
    finest = conv[conv.n_elements == conv.n_elements.max()].set_index("tower_top_model")
    limit_gap = max(abs(finest.loc["exact", c] / finest.loc["closed_form", c] - 1.0) for c in MODES)
    last_two = sorted(conv.n_elements.unique())[-2:]
    settle = max(
        abs(
            conv[(conv.n_elements == last_two[1]) & (conv.tower_top_model == model)][c].iloc[0]
            / conv[(conv.n_elements == last_two[0]) & (conv.tower_top_model == model)][c].iloc[0]
            - 1.0
        )
        for model in ("closed_form", "exact")
        for c in MODES
    )
    return [
        "## Stiffness as the cables are refined",
        "",
        markdown_table(disc, ".4g"),
        "",
        "The highest frequency is the axial mode of one element, sqrt(EA / (l_e m_e)) ~ N: it grows by a factor "
        f"{', '.join(f'{r:.3g}' for r in growth_ratio)} at each doubling of the elements, and so does the "
        "stiffness ratio, while the platform modes stay put. An explicit method must resolve that top eigenvalue: "
        "RK4 is stable only for h <= 2 sqrt(2) / |lambda|max (the bound on the imaginary axis, where these lightly "
        "damped modes sit), so the number of RK4 steps for a 70 s run grows linearly with N. Implicit methods "
        "(BDF) are not bound by it. `modal_analysis_s` includes the first build of the linearisation Function for "
        "the structure.",
        "",
        "### Convergence of the platform modes",
        "",
        markdown_table(conv, ".6g"),
        "",
        "Observed orders (log2 of the ratio of successive changes as the elements double; 2 is second order): "
        f"{order_text or 'needs three element counts'}. At {int(conv.n_elements.max())} elements the two tower-top "
        f"models' frequencies differ by up to {100 * limit_gap:.2g} %: the closed form is a different model (not "
        "derived from a potential, errata 2 in docs/model.md), not a coarser one. From "
        f"{last_two[0]} to {last_two[1]} elements no platform frequency changes by more than {settle:.1g}. The "
        f"upper rocking (surge) pair, with {m_o.table.pe_towers[m_o.platform_mode('surge')]:.2f} of its strain "
        "energy in the towers and the first cable modes close above it, approaches its limit "
        + ("monotonically" if _monotone(conv, "rocking_upper_hz") else "non-monotonically")
        + " over the element counts of the table.",
        "",
    ]


def present(res: ModalResults, out, command_quick: bool) -> int:
    """The CSV tables, figures and ``modal.md`` of a :class:`ModalResults`; every claim computed from it."""
    md = [
        *_introduction(command_quick),
        *_lowest_modes(res, out),
        *_sweeps(res, out),
        *_damping(res, out),
        *_refinement(res, out),
        f"Total run time of this study: {res.compute_s:.1f} s.",
        "",
    ]
    (out / "modal.md").write_text("\n".join(md))
    print(f"wrote {out / 'modal.md'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = single_study_arguments(__doc__, argv)
    out = args.out
    return present(compute(quick=args.quick), out, args.quick)


if __name__ == "__main__":
    sys.exit(main())
