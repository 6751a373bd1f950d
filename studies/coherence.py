"""Coherent gusts: what a gust per point, instead of one for the whole structure, does to the platform's response
(issue 37 item 4; docs/model.md N51).

    python studies/coherence.py [--out docs/results] [--seeds 8] [--workers 1]   # about 6 minutes; writes
        coherence.md, coherence_spectral.csv, coherence_seeds.csv, coherence_paired.csv

Both paths of the toolkit take the option: the frequency-domain response (the cross-spectral matrix of the points'
gusts through its Cholesky factor) and the nonlinear runs (a correlated gust series per point, Veers's method).
Coherence is Davenport's, coh(d, f) = exp(-C f d / U) between points d apart, C = 12 (IEC 61400-1's along-wind
constant, used for all three components); the points are the platform's centre and ``points_per_cable`` points on
each cable's chord (each a run of elements).

1. **The spectral effect**: every metric of a run (the thesis's focal-plane errors, tilt and pointing accuracy, the
   feed's errors, the platform's motion, the forces and utilisations) for the original and the as-built upgraded
   telescope at 10 m/s, intensity 0.1, over 600 s: full coherence against Davenport's with 1, 2 and 5 points per
   cable (the model's 5 elements: 5 is one point per element), rms and expected maximum.
2. **Convergence in the points**: the original with 10 elements per cable, 1, 2, 5 and 10 points per cable: where
   the rms still moves from 5 to 10 points the 5-element model's answer is not converged.
3. **The nonlinear model with coherent gusts**: seeds of 600 s of the original at 10 m/s (Davenport, 5 points per
   cable), each started stationary and carrying its linear twin (the same point series through the linearisation),
   the rms estimated by the control variate (the coherent spectral value plus the seeds' nonlinear-minus-twin
   difference, its 95 % interval the difference's) and judged against the coherent spectral value by the Monte Carlo
   study's rule (within 5 %); the twin's own rms against the spectral one checks the two linear paths of the option.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import pandas as pd

#: the cases: mean wind (m/s), intensity, the statistics' duration (s)
SPEED_M_S = 10.0
INTENSITY = 0.1
DURATION_S = 600.0
PRESETS = ("original", "upgraded_as_built")
POINTS = (1, 2, 5)
#: the convergence check: elements per cable and points per cable
CONVERGENCE_ELEMENTS = 10
CONVERGENCE_POINTS = (1, 2, 5, 10)
#: the nonlinear check: points per cable and seeds
SEED_POINTS = 5
SEEDS = 8
#: the smoke run's duration (``--quick``), s
QUICK_DURATION_S = 60.0
#: the metrics of the report's tables (every metric is in the CSV)
HEADLINE = (
    "error_in_fp_m",
    "error_out_fp_m",
    "tilt_rad",
    "pointing_accuracy_m",
    "focus_error_m",
    "pointing_error_arcsec",
    "cm_x_m",
    "cm_y_m",
    "cm_z_m",
    "psi_rad",
    "tower_top_tension_t1_n",
    "max_utilisation",
)
#: a change the convergence table calls unconverged: the rms moving by more than this from 5 to 10 points
CONVERGED = 0.05


def _turbulence(points: int | None):
    from arecibo_casadi.model.wind import Turbulence

    if points is None:
        return Turbulence(intensity=INTENSITY)
    return Turbulence(intensity=INTENSITY, coherence="davenport", points_per_cable=points)


def spectral_table(quick: bool = False, duration_s: float = DURATION_S) -> pd.DataFrame:
    """Every metric's spectral rms and expected maximum over ``duration_s`` per (preset, elements, coherence, points
    per cable)."""
    from arecibo_casadi.config.presets import get_preset
    from arecibo_casadi.model.wind import SteadyWind
    from arecibo_casadi.spectral import spectral_response

    wind = SteadyWind(speed_m_s=SPEED_M_S)
    cases = [(p, None, pts) for p in (PRESETS[:1] if quick else PRESETS) for pts in (None, *POINTS)]
    cases += [("original", CONVERGENCE_ELEMENTS, pts) for pts in (None, *CONVERGENCE_POINTS)]
    rows = []
    for preset, elements, points in cases:
        cfg = get_preset(preset)
        if elements is not None:
            cfg = cfg.replace(n_elements=elements)
        t0 = time.perf_counter()
        res = spectral_response(cfg, wind, _turbulence(points), duration_s=duration_s)
        table = res.metrics()
        wall = time.perf_counter() - t0
        for metric, row in table.iterrows():
            rows.append(
                {
                    "preset": preset,
                    "n_elements": cfg.n_elements,
                    "coherence": "full" if points is None else "davenport",
                    "points_per_cable": 0 if points is None else points,
                    "gust_points": res.turbulence.n_points,
                    "metric": metric,
                    "treatment": row.treatment,
                    "mean": float(row["mean"]),
                    "rms": float(row.rms),
                    "rms_windowed": float(row.rms_windowed),
                    "expected_max": float(row.expected_max),
                    "wall_s": wall,
                }
            )
    return pd.DataFrame(rows)


def seed_cases(seeds: int, duration_s: float = DURATION_S) -> pd.DataFrame:
    """The nonlinear check's case table: the Monte Carlo study's rows of the case (its run settings: stationary
    start, series gusts, the compiled radau5-adaptive, the linear twin), with the gusts coherent."""
    from arecibo_casadi.studies.monte_carlo import cases_monte_carlo

    cases = cases_monte_carlo(seeds=seeds, duration_s=duration_s)
    case = (
        (cases.preset == "original") & (cases.wind_speed_m_s == SPEED_M_S) & (cases.turbulence_intensity == INTENSITY)
    )
    return cases[case].assign(coherence="davenport", gust_points_per_cable=SEED_POINTS).reset_index(drop=True)


def paired_table(seeds: pd.DataFrame, spectral: pd.DataFrame) -> pd.DataFrame:
    """Per metric: the coherent spectral rms (as a run of the seeds' length reports it), the seeds' own rms, the
    twin's and the paired estimate, each with its 95 % interval, and the verdicts."""
    from arecibo_casadi.studies.monte_carlo import RMS_TOLERANCE, _mean_interval, _paired, _verdict

    ok = seeds[seeds["error"].fillna("").astype(str) == ""]
    spec = spectral[
        (spectral.preset == "original")
        & (spectral.n_elements == 5)
        & (spectral.coherence == "davenport")
        & (spectral.points_per_cable == SEED_POINTS)
    ].set_index("metric")
    full = spectral[
        (spectral.preset == "original") & (spectral.n_elements == 5) & (spectral.coherence == "full")
    ].set_index("metric")
    rows = []
    for metric, s in spec.iterrows():
        if f"{metric}_rms" not in ok or f"twin_{metric}_rms" not in ok:
            continue
        var = ok[f"{metric}_rms"].to_numpy(float) ** 2
        maxima = ok[f"{metric}_max"].to_numpy(float)
        v_mean, v_half = _mean_interval(var)
        windowed = float(s.rms_windowed)
        p = _paired(ok, metric, var, maxima, windowed, float(s.expected_max - s["mean"]), 0.0)
        rows.append(
            {
                "metric": metric,
                "treatment": s.treatment,
                "seeds": len(ok),
                "spectral_full_rms_windowed": float(full.loc[metric, "rms_windowed"]),
                "spectral_rms_windowed": windowed,
                "mc_rms": math.sqrt(v_mean),
                "mc_rms_lo": math.sqrt(max(v_mean - v_half, 0.0)),
                "mc_rms_hi": math.sqrt(v_mean + v_half),
                **{k: p[k] for k in ("twin_rms", "twin_rms_lo", "twin_rms_hi")},
                **{k: p[k] for k in ("paired_rms", "paired_rms_lo", "paired_rms_hi")},
                "paired_verdict": _verdict(
                    windowed, p["paired_rms"], p["paired_rms_lo"], p["paired_rms_hi"], RMS_TOLERANCE
                ),
                "twin_verdict": _verdict(windowed, p["twin_rms"], p["twin_rms_lo"], p["twin_rms_hi"], RMS_TOLERANCE),
                # full coherence's spectral value against the coherent runs: does the option matter here?
                "full_verdict": _verdict(
                    float(full.loc[metric, "rms_windowed"]),
                    p["paired_rms"],
                    p["paired_rms_lo"],
                    p["paired_rms_hi"],
                    RMS_TOLERANCE,
                ),
            }
        )
    return pd.DataFrame(rows)


def compute(args) -> dict:
    from arecibo_casadi.sweep import run_sweep

    t0 = time.perf_counter()
    duration = QUICK_DURATION_S if args.quick else DURATION_S
    spectral = spectral_table(args.quick, duration)
    spectral["duration_s"] = duration
    t1 = time.perf_counter()
    cases = seed_cases(2 if args.quick else args.seeds, duration)
    seeds = run_sweep(cases, workers=args.workers, cache_dir=args.cache_dir, description="coherent seeds")
    t2 = time.perf_counter()
    return {
        "spectral": spectral,
        "seeds": seeds,
        "paired": paired_table(seeds, spectral),
        "spectral_s": t1 - t0,
        "seeds_s": t2 - t1,
    }


def _ratios(spectral: pd.DataFrame, preset: str, elements: int, points: tuple, column: str) -> pd.DataFrame:
    """Davenport's over full coherence's ``column`` per headline metric and points per cable."""
    sel = spectral[(spectral.preset == preset) & (spectral.n_elements == elements)]
    full = sel[sel.coherence == "full"].set_index("metric")[column]
    out = pd.DataFrame(index=[m for m in HEADLINE if m in full.index])
    out.index.name = "metric"
    out["full"] = full.reindex(out.index)
    for pts in points:
        d = sel[(sel.coherence == "davenport") & (sel.points_per_cable == pts)].set_index("metric")[column]
        out[f"{pts} per cable"] = (d / full).reindex(out.index)
    return out


def present(res: dict, out: Path) -> Path:
    from arecibo_casadi.model.wind import DAVENPORT_DECAY
    from arecibo_casadi.report.tables import markdown_table
    from arecibo_casadi.studies.monte_carlo import RMS_TOLERANCE

    spectral, paired = res["spectral"], res["paired"]
    spectral.to_csv(out / "coherence_spectral.csv", index=False)
    res["seeds"].drop(columns=[c for c in ("cached",) if c in res["seeds"]]).to_csv(
        out / "coherence_seeds.csv", index=False
    )
    paired.to_csv(out / "coherence_paired.csv", index=False)
    presets = sorted(set(spectral.preset), key=PRESETS.index)
    spectral = spectral.assign(excursion=spectral.expected_max - spectral["mean"])  # the tables' own column
    lines = [
        "# Coherent gusts: a gust per point against one for the whole structure (issue 37 item 4)",
        "",
        f"Method: the script's docstring (`studies/coherence.py`; docs/model.md N51). {SPEED_M_S:g} m/s, intensity "
        f"{INTENSITY:g}, von Karman, {float(spectral.duration_s.iloc[0]):g} s; Davenport's coherence exp(-C f d / U) with C = "
        f"{DAVENPORT_DECAY:g}. Each table gives full coherence's value and, per number of gust points per cable, "
        "Davenport's value over it.",
        "",
    ]
    for preset in presets:
        # the expected maximum as its excursion above the mean: what the gusts add
        for column, what in (("rms", "rms"), ("excursion", "expected maximum's excursion above the mean")):
            t = _ratios(spectral, preset, 5, POINTS, column)
            lines += [f"## {preset}: the {what}", "", markdown_table(t.reset_index(), floatfmt=".4g"), ""]
        sel = spectral[(spectral.preset == preset) & (spectral.n_elements == 5)]
        r = _ratios(spectral, preset, 5, POINTS, "rms")
        finest = r[f"{POINTS[-1]} per cable"]
        lines += [
            f"At {POINTS[-1]} points per cable the rms is {finest.min():.3f} to {finest.max():.3f} times full "
            f"coherence's over these metrics (the centre of mass's heave {finest.get('cm_z_m', math.nan):.3f}, yaw "
            f"{finest.get('psi_rad', math.nan):.3f}); the spectral response took "
            f"{sel[sel.coherence == 'full'].wall_s.iloc[0]:.2f} s with full coherence and "
            f"{sel[sel.points_per_cable == POINTS[-1]].wall_s.iloc[0]:.2f} s at {POINTS[-1]} points per cable "
            "(linearisation, transfer functions and the metric table).",
            "",
        ]
    conv = _ratios(spectral, "original", CONVERGENCE_ELEMENTS, CONVERGENCE_POINTS, "rms")
    if len(conv):
        a, b = conv[f"{CONVERGENCE_POINTS[-2]} per cable"], conv[f"{CONVERGENCE_POINTS[-1]} per cable"]
        moved = (b / a - 1.0).abs()
        unconverged = [m for m, v in moved.items() if v > CONVERGED]
        lines += [
            f"## Convergence in the points: the original with {CONVERGENCE_ELEMENTS} elements per cable, rms",
            "",
            markdown_table(conv.reset_index(), floatfmt=".4g"),
            "",
            f"Criterion: converged where the rms moves by at most {100 * CONVERGED:g} % from "
            f"{CONVERGENCE_POINTS[-2]} to {CONVERGENCE_POINTS[-1]} points per cable. Largest move "
            f"{100 * moved.max():.1f} % ({moved.idxmax()}); unconverged: {', '.join(unconverged) or 'none'}.",
            "",
        ]
    if len(paired):
        head = paired[paired.metric.isin(HEADLINE)]
        n = len(paired)

        def count(col, frame=paired):
            return ", ".join(f"{k} {v}" for k, v in frame[col].value_counts().sort_index().items())

        lines += [
            f"## The nonlinear model with coherent gusts: {int(paired.seeds.iloc[0])} seeds of "
            f"{float(res['seeds'].duration_s.iloc[0]):g} s ({SEED_POINTS} points per cable)",
            "",
            f"Criterion: the Monte Carlo study's, {100 * RMS_TOLERANCE:g} % (agrees where the estimate's 95 % interval "
            "lies within the tolerance of the spectral value, differs where the spectral value is outside the "
            "tolerance around the whole interval, else undecided). Over every metric of the table "
            f"({n}): the coherent spectral value against the paired estimate {count('paired_verdict')}; against "
            f"the linear twins' own rms (the option's two linear paths) {count('twin_verdict')}; full coherence's "
            f"spectral value against the same paired estimate {count('full_verdict')}. The headline metrics:",
            "",
            markdown_table(
                head[
                    [
                        "metric",
                        "spectral_full_rms_windowed",
                        "spectral_rms_windowed",
                        "twin_rms",
                        "paired_rms",
                        "paired_rms_lo",
                        "paired_rms_hi",
                        "paired_verdict",
                        "full_verdict",
                    ]
                ],
                floatfmt=".4g",
            ),
            "",
            f"The spectral part took {res['spectral_s']:.0f} s, the seeds {res['seeds_s']:.0f} s (read from the "
            "sweep's store where they were run before by the same code).",
        ]
    path = out / "coherence.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv=None) -> int:
    from arecibo_casadi.report.folders import write_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("docs") / "results")
    ap.add_argument("--seeds", type=int, default=SEEDS, help=f"seeds of the nonlinear check (default {SEEDS})")
    ap.add_argument("--workers", type=int, default=1, help="sweep workers (default 1)")
    ap.add_argument("--cache-dir", default=None, help="the sweep's store (default its own)")
    ap.add_argument("--quick", action="store_true", help="the original only, 2 seeds of 60 s (a smoke run)")
    args = ap.parse_args(argv)
    if args.seeds < 2:
        ap.error("--seeds: at least 2 (an interval needs two)")

    def run() -> int:
        print(present(compute(args), args.out))
        return 0

    return write_report(args.out, "coherence", "studies/coherence.py", argv, run)


if __name__ == "__main__":
    raise SystemExit(main())
