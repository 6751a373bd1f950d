"""Network study (issue 13): the lumped ``upgraded`` against ``upgraded_as_built``, and temperature.

    arecibo study network --out docs/results   # regenerate the committed report
    arecibo study network --quick --out /tmp/network

Computing (a case table in, DataFrames out: :func:`compute`) is kept apart from presenting (markdown and
figures: :func:`present`). Every number in the report comes from :func:`compute`; every comparison states its
criterion and computes its verdict.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi.config.presets import get_preset
from arecibo_casadi.equilibrium import model_parameters, solve_equilibrium
from arecibo_casadi.modal import modal_analysis
from arecibo_casadi.model.wind import Ramp, SteadyWind, WindField
from arecibo_casadi.report.tables import markdown_table
from arecibo_casadi.studies import Steps, single_study_arguments, study_command

#: the configurations compared: (label, preset, changes)
NETWORKS = (
    ("upgraded (lumped, thesis)", "upgraded", {}),
    ("as built, no tiedowns", "upgraded_as_built", {"network.tiedowns": "none"}),
    ("as built (constant-tension tiedowns)", "upgraded_as_built", {}),
)
#: temperature cases: (label, preset, changes)
TEMPERATURE_CASES = (
    ("original", "original", {}),
    ("upgraded", "upgraded", {}),
    ("as built, no tiedowns", "upgraded_as_built", {"network.tiedowns": "none"}),
    ("as built, constant jacks", "upgraded_as_built", {}),
    ("as built, locked jacks", "upgraded_as_built", {"network.tiedowns": "locked"}),
    ("as built, height-holding jacks", "upgraded_as_built", {"network.tiedowns": "height"}),
    ("as built, constant jacks + backstays", "upgraded_as_built", {"network.backstay_expansion": True}),
    ("as built, constant jacks + towers", "upgraded_as_built", {"network.tower_expansion": True}),
)
#: the temperature step of the finite differences, K (the response is linear to 1e-3 over it: tests/test_network.py)
DT_K = 5.0
WIND_SPEED_M_S = 10.0
N_MODES = 8


@dataclass
class NetworkResults:
    """Every table of the report (SI units in the column names)."""

    equilibria: pd.DataFrame
    cables: pd.DataFrame
    modes: pd.DataFrame
    wind: pd.DataFrame
    temperature: pd.DataFrame
    figures: dict = field(default_factory=dict)  #: name -> Equilibrium to draw
    timings: dict = field(default_factory=dict)


def _config(preset: str, changes: dict):
    base = get_preset(preset)
    return base.replace(**changes) if changes else base


def compute(quick: bool = False) -> NetworkResults:
    """All cases of the report (``quick``: a 10 s wind run, fewer temperature cases)."""
    t0 = time.perf_counter()
    with Steps("network", total=len(NETWORKS), unit="network") as steps:
        return _compute(quick, t0, steps)


def _compute(quick: bool, t0: float, steps) -> NetworkResults:
    eq_rows, cable_rows, mode_rows, wind_rows = [], [], [], []
    figures = {}
    for label, preset, changes in NETWORKS:
        steps.done(label)
        cfg = _config(preset, changes)
        eq = solve_equilibrium(cfg)
        figures[label] = eq
        worst = eq.max_utilisation
        eq_rows.append(
            {
                "network": label,
                "chains": len(eq.tower_top_tension_n),
                "cm_z_m": float(eq.cm_position_m[2]),
                "tower_top_deflection_m": float(np.mean(eq.tower_top_deflection_m)),
                "tiedown_pull_n": float(np.sum(eq.tiedown_tension_n)) if eq.tiedown_tension_n.size else 0.0,
                "max_utilisation": worst["utilisation"],
                "most_utilised": worst["cable"],
            }
        )
        for g in eq.cables:
            if g["tower"] == "T1":  # three-fold symmetry: one tower speaks for all (tests/test_network.py)
                cable_rows.append(
                    {
                        "network": label,
                        **{k: g[k] for k in ("cable", "kind", "count")},
                        "tension_per_real_cable_n": g["tension_per_real_cable_n"],
                        "utilisation": g["utilisation"],
                    }
                )
        modes = modal_analysis(cfg, equilibrium=eq)
        eq_rows[-1]["yaw_hz"] = float(modes.table.frequency_hz[modes.platform_mode("yaw")])
        eq_rows[-1]["heave_hz"] = float(modes.table.frequency_hz[modes.platform_mode("heave")])
        for _, r in modes.table.head(N_MODES).iterrows():
            mode_rows.append(
                {
                    "network": label,
                    "mode": int(r["mode"]),
                    "label": r["label"],
                    "frequency_hz": float(r["frequency_hz"]),
                    "damping_ratio": float(r["damping_ratio"]),
                }
            )
        from arecibo_casadi.simulate import simulate

        duration = 10.0 if quick else 70.0
        wind = WindField(mean=SteadyWind(speed_m_s=WIND_SPEED_M_S), ramp=Ramp())
        run = simulate(cfg, wind, duration, integrator="cvodes-bdf", reference=eq)
        ind = run.indicators
        peaks = run.cable_peaks()
        top = max(peaks, key=lambda g: g["utilisation"])
        wind_rows.append(
            {
                "network": label,
                "error_in_fp_peak_m": float(ind.loc["error_in_fp_m", "peak"]),
                "error_out_fp_peak_m": float(ind.loc["error_out_fp_m", "peak"]),
                "tilt_peak_rad": float(ind.loc["tilt_rad", "peak"]),
                "max_utilisation_peak": top["utilisation"],
                "at_cable": top["cable"],
                "wall_time_s": run.stats["wall_time_s"],
            }
        )
    temperature = compute_temperature(TEMPERATURE_CASES[:4] + TEMPERATURE_CASES[5:6] if quick else TEMPERATURE_CASES)
    return NetworkResults(
        equilibria=pd.DataFrame(eq_rows),
        cables=pd.DataFrame(cable_rows),
        modes=pd.DataFrame(mode_rows),
        wind=pd.DataFrame(wind_rows),
        temperature=temperature,
        figures=figures,
        timings={"compute_s": time.perf_counter() - t0, "wind_duration_s": 10.0 if quick else 70.0},
    )


def compute_temperature(cases) -> pd.DataFrame:
    """Per case: the platform's height change per kelvin by central differences (+-DT_K) and by the implicit
    function theorem on the graph, and the jack tension change per kelvin (the 'height' mode's unknown)."""
    from arecibo_casadi.equilibrium import sensitivity

    rows = []
    for label, preset, changes in cases:
        cfg = _config(preset, changes)
        eqs = {dt: solve_equilibrium(cfg.replace(**{"network.temperature_change_k": dt})) for dt in (-DT_K, 0.0, DT_K)}
        fd = (eqs[DT_K].cm_position_m[2] - eqs[-DT_K].cm_position_m[2]) / (2 * DT_K)
        # the parameter vector is linear in the temperature change: its change per kelvin is exact
        dp = model_parameters(cfg.replace(**{"network.temperature_change_k": 1.0})) - model_parameters(cfg)
        dq, djack = sensitivity(eqs[0.0], dp)
        lay_cm_z = eqs[0.0].q.size - 4
        jack_fd = None
        if eqs[0.0].jack_tension_n is not None and cfg.network.tiedowns == "height":
            jack_fd = (eqs[DT_K].jack_tension_n - eqs[-DT_K].jack_tension_n) / (2 * DT_K)
        rows.append(
            {
                "case": label,
                "dz_dT_mm_per_K": 1e3 * fd,
                "dz_dT_ift_mm_per_K": 1e3 * dq[lay_cm_z],
                "d_jack_dT_N_per_K": jack_fd if jack_fd is not None else math.nan,
                "d_jack_dT_ift_n_per_K": djack if djack is not None else math.nan,
                "max_utilisation": eqs[0.0].max_utilisation["utilisation"],
            }
        )
    return pd.DataFrame(rows)


def _verdict_close(difference: float, bound: float, unit: str) -> str:
    ok = difference <= bound
    return (
        f"{'agree' if ok else 'disagree'} (criterion: within {bound:g} {unit} in every case; largest {difference:.2g})"
    )


def _chain_length(name_end: str) -> float:
    from arecibo_casadi.model.geometry import cable_chains

    return next(
        c.unstretched_length_m for c in cable_chains(get_preset("upgraded_as_built")) if c.name.endswith(name_end)
    )


def _aux_length(res) -> float:
    return _chain_length(":aux:a")


def _main_length(res) -> float:
    return _chain_length(":main")


def _by_network(modes: pd.DataFrame, value: str) -> pd.DataFrame:
    """Mode number down, the networks across in the order of :data:`NETWORKS`."""
    table = modes.pivot(index="mode", columns="network", values=value)
    return table[[label for label, _, _ in NETWORKS if label in table.columns]].reset_index()


def present(res: NetworkResults, out: Path, command: str) -> Path:
    """Write ``network.md``, its CSV tables and figures into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in ("equilibria", "cables", "modes", "wind", "temperature"):
        getattr(res, name).to_csv(out / f"network_{name}.csv", index=False)
    for i, eq in enumerate(res.figures.values()):
        fig = eq.plot()
        fig.savefig(out / f"network_{i}.png", dpi=100)
        plt.close(fig)
    t = res.temperature
    worst_ift = float(np.nanmax(np.abs(t.dz_dT_ift_mm_per_K - t.dz_dT_mm_per_K)))
    lumped, built = res.equilibria.iloc[0], res.equilibria.iloc[-1]
    md = [
        "# The cable network as built",
        "",
        f"Generated by `{command}` in {res.timings['compute_s']:.0f} s (every number below is computed by "
        "`arecibo_casadi.studies.network.compute`; docs/model.md N26-N29 state the model's readings).",
        "",
        "## Equilibrium: the thesis's lumped bundle against every real cable",
        "",
        markdown_table(res.equilibria, ".5g"),
        "",
        f"The lumped bundle shares its force at equal strain, so its mains and auxiliaries are equally strained. "
        f"The as-built auxiliaries run to the far platform sides, {_aux_length(res):.1f} m against the mains' "
        f"{_main_length(res):.1f} m unstretched, cut to the mains' strain in the reference state (N26); the same "
        "motion of their ends (the tower tops moving in, the platform settling) changes a longer cable's strain "
        "less, so from the common reference the mains relax more than the auxiliaries. With the tiedowns' pull the "
        f"largest utilisation is {built.max_utilisation:.3f} ({built.most_utilised}) against "
        f"{lumped.max_utilisation:.3f} ({lumped.most_utilised}) in the lumped model.",
        "",
        "### Every cable of T1 (T2 and T3 are equal by symmetry, tests/test_network.py)",
        "",
        markdown_table(res.cables, ".4g"),
        "",
    ]
    md += [f"![{label}](network_{i}.png)" for i, label in enumerate(res.figures)] + [""]
    md += [
        "## Lowest modes",
        "",
        markdown_table(_by_network(res.modes, "frequency_hz"), ".4g"),
        "",
        "Labels (from the energy shares, `arecibo modal`):",
        "",
        markdown_table(_by_network(res.modes, "label")),
        "",
        f"Yaw moves from {lumped.yaw_hz:.3f} Hz (lumped) to {built.yaw_hz:.3f} Hz (as built): the auxiliaries meet "
        "the platform far from the towers' radial lines, so a twist of the platform stretches them with a lever "
        "arm the lumped bundle (attached at the corner, on the radial line) does not have.",
        "",
        f"## Response to {WIND_SPEED_M_S:g} m/s (ramped over 0.1-1.1 s, {res.timings['wind_duration_s']:g} s, "
        "cvodes-bdf)",
        "",
        markdown_table(res.wind, ".4g"),
        "",
        "## Temperature",
        "",
        f"A uniform change of the mainstays' and tiedowns' temperature (alpha = {get_preset('upgraded_as_built').network.thermal_expansion_per_k:g} /K); the backstays' and "
        f"the towers' expansion are options, reported apart. Central differences over +-{DT_K:g} K beside the "
        "implicit-function derivative of the graph's static residual: they "
        f"{_verdict_close(worst_ift, 1e-3, 'mm/K')}.",
        "",
        markdown_table(t, ".4g"),
        "",
        "Warmer cables are longer and the platform drops; the tiedowns (vertical, about 150 m long) expand too, "
        "which a locked jack turns into less downward pull. The 'height' jacks hold the platform by easing their "
        "tension as it warms. The observatory tabulated the tiedowns' degrees Fahrenheit per platform inch and "
        "kips per platform inch (http://www.naic.edu/~phil/td/adjustTdNuts_dec07.html); the record's figures "
        "(the 2002 fit's jack ratio and height per F) are compared with the telescope as observed, whose tiedowns "
        "and members are fitted and expanded as docs/model.md N43 says, in docs/results/record.md.",
        "",
    ]
    path = out / "network.md"
    path.write_text("\n".join(md))
    return path


def main(argv=None) -> int:
    args = single_study_arguments(__doc__, argv)
    path = present(compute(quick=args.quick), args.out, study_command("network", args))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
