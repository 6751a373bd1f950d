"""Every metric of a run, spectral against the Monte Carlo's seeds (issue 37 item 6 in part; issue 34 item 4).

    python studies/metric_statistics.py [--out docs/results]     # about a minute; writes metric_statistics.md

The committed Monte Carlo (`arecibo study monte_carlo --seeds 200 --workers 1 --out docs/results`: 12 wind cases x 200
seeds of 600 s, each started stationary, every metric of the run reported, docs/results/monte_carlo_seeds.csv) set
beside the frequency-domain response's metric table (:meth:`arecibo_casadi.spectral.SpectralResponse.metrics`,
docs/model.md N48) of each case, metric by metric, under the run's names: the thesis's focal-plane errors, tilt and
pointing accuracy, the feed's errors, the forces per chain, per real cable and their utilisations. The seeds' rms is
the square root of the mean of their variances with its 95 % interval, their maxima's mean with its interval (the
seeds' scatter), and the verdicts by the Monte Carlo study's own rule
(:func:`arecibo_casadi.studies.monte_carlo._verdict`: agrees within 5 % on the rms and 10 % on the maximum's
excursion above the spectral mean where the interval is narrower than the tolerance, differs where the spectral
value is outside the tolerance around the whole interval, else undecided), from the seeds alone and paired: each
seed carries the linear twin of every metric (the same gusts through the linearised model), and the nonlinear
statistic is estimated as the spectral value (windowed as a run reports it) plus the seeds' mean
nonlinear-minus-twin difference (the Monte Carlo study's control variate, `monte_carlo._paired`). The extremes are
also judged at issue 37's 5 %: the spectral maximum against the twins' (the method alone, by the method chosen) and
the nonlinear effect paired over the twins (the model's own part, which no linear method removes).
The file reads the committed seeds; the spectral side is computed by the committed code.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

SEEDS_CSV = Path("docs") / "results" / "monte_carlo_seeds.csv"
#: issue 37's goal for the spectral extremes: within 5 % of the nonlinear model's expected maxima (a tighter
#: tolerance than the Monte Carlo study's 10 %, judged by the same rule)
EXTREME_GOAL = 0.05
#: the thesis's metrics (s. 6.2) and the feed's, reported first
HEADLINE = (
    "error_in_fp_m",
    "error_out_fp_m",
    "tilt_rad",
    "pointing_accuracy_m",
    "focus_error_m",
    "pointing_error_arcsec",
    "feed_position_error_m",
    "max_utilisation",
)


def line_grid_rms(res, record_s: float, window_s: float, step_s: float) -> dict:
    """The rms that runs on the Monte Carlo's own gusts have in expectation over their seeds (metric name -> rms):
    :meth:`~arecibo_casadi.spectral.SpectralResponse.harmonic_rms` of the runs' gust series of ``record_s``
    (its lines on a grid every seed shares, the phases averaged), as a window of ``window_s`` sampled every
    ``step_s`` reports it; for the outputs of the spectral response, under the runs' names (the tiedowns' too,
    which the Monte Carlo study's own pairs leave out)."""
    from arecibo_casadi.model.wind import Turbulence

    turb = Turbulence(intensity=res.turbulence.intensity, synthesis="series").resolved(record_s)
    rms = res.harmonic_rms(turb, phases=False, window_s=window_s, step_s=step_s)
    names = {"cm_along_m": "cm_x_m", "cm_across_m": "cm_y_m"}
    out = {}
    for i, name in enumerate(res.outputs):
        metric = names.get(name, name)
        if metric.startswith("tower_top_force_"):
            metric = "tower_top_tension_" + metric[len("tower_top_force_") :]
        out[metric] = float(rms[i])
    return out


def twin_maxima(grp: pd.DataFrame, metric: str, spec_mean: float, spec_exc_se: float) -> dict:
    """The extreme-value method alone (issue 37 item 2): the linear twins' maxima of ``metric`` over the seeds (the
    same gusts through the linearised model, sampled at the runs' output step as the synthesis is), as an excursion
    above the spectral mean, with the 95 % interval of their mean (the seeds' scatter and the synthesis's own
    standard error ``spec_exc_se`` in quadrature). The spectral synthesis against this has no nonlinear term in it:
    what is left is the method's error and the sampling. NaN where the runs carry no twin."""
    from arecibo_casadi.studies.monte_carlo import _mean_interval

    column = f"twin_{metric}_max"
    if column not in grp or grp[column].isna().any():
        return {"twin_max_excursion": np.nan, "twin_max_lo": np.nan, "twin_max_hi": np.nan}
    m_mean, m_half = _mean_interval(grp[column].to_numpy(float))
    half = float(np.hypot(m_half, 1.96 * spec_exc_se))
    exc = m_mean - spec_mean
    return {"twin_max_excursion": exc, "twin_max_lo": exc - half, "twin_max_hi": exc + half}


def nonlinear_max_effect(spec_exc: float, paired_exc: float, paired_lo: float, paired_hi: float) -> dict:
    """The nonlinear model's expected maximum excursion over its linearisation's, paired seed by seed
    (``paired / spectral - 1``, with the paired interval's ends), and whether it lies beyond ``EXTREME_GOAL`` over its
    whole interval: where it does, no linear answer, however exact, is within the goal's tolerance of the nonlinear
    model (the paired estimate is the spectral value plus the seeds' nonlinear-minus-twin difference)."""
    if not (np.isfinite(paired_exc) and spec_exc > 0):
        return {
            "nonlinear_max_effect": np.nan,
            "nonlinear_max_effect_lo": np.nan,
            "nonlinear_max_effect_hi": np.nan,
            "nonlinear_beyond_goal": False,
        }
    lo, hi = paired_lo / spec_exc - 1.0, paired_hi / spec_exc - 1.0
    return {
        "nonlinear_max_effect": paired_exc / spec_exc - 1.0,
        "nonlinear_max_effect_lo": lo,
        "nonlinear_max_effect_hi": hi,
        "nonlinear_beyond_goal": bool(lo > EXTREME_GOAL or hi < -EXTREME_GOAL),
    }


def compute(seeds_csv: Path) -> dict:
    from arecibo_casadi.config.presets import get_preset
    from arecibo_casadi.model.wind import SteadyWind, Turbulence
    from arecibo_casadi.spectral import spectral_response
    from arecibo_casadi.studies.monte_carlo import MAX_TOLERANCE, RMS_TOLERANCE, _mean_interval, _paired, _verdict

    t0 = time.perf_counter()
    seeds = pd.read_csv(seeds_csv, keep_default_na=False, na_values=[""])
    ok = seeds[seeds["error"].isna() | (seeds["error"].astype(str) == "")]
    rows = []
    for (preset, speed, intensity), grp in ok.groupby(["preset", "wind_speed_m_s", "turbulence_intensity"]):
        duration = float(grp.duration_s.iloc[0] - grp.statistics_from_s.iloc[0])
        step = float(grp.output_step_s.iloc[0])
        res = spectral_response(
            get_preset(preset),
            SteadyWind(speed_m_s=float(speed)),
            Turbulence(intensity=float(intensity)),
            duration_s=duration,
        )
        table = res.metrics(step)
        grid = line_grid_rms(res, float(grp.duration_s.iloc[0]), duration, step)
        for metric, spec in table.iterrows():
            if f"{metric}_rms" not in grp:
                continue
            var = grp[f"{metric}_rms"].to_numpy(float) ** 2
            maxima = grp[f"{metric}_max"].to_numpy(float)
            v_mean, v_half = _mean_interval(var)
            mc_rms = float(np.sqrt(v_mean))
            lo, hi = float(np.sqrt(max(v_mean - v_half, 0.0))), float(np.sqrt(v_mean + v_half))
            m_mean, m_half = _mean_interval(maxima)
            spec_exc, mc_exc = float(spec.expected_max - spec["mean"]), m_mean - float(spec["mean"])
            windowed = float(spec.rms_windowed)
            se = float(spec.max_standard_error) if np.isfinite(spec.max_standard_error) else 0.0
            # the control variate (the Monte Carlo study's): the spectral value, as a run of this length reports it,
            # plus the seeds' mean nonlinear-minus-twin difference, its interval the difference's
            paired = _paired(grp, metric, var, maxima, windowed, spec_exc, se)
            twin_max = twin_maxima(grp, metric, float(spec["mean"]), se)
            rows.append(
                {
                    "preset": preset,
                    "wind_speed_m_s": float(speed),
                    "turbulence_intensity": float(intensity),
                    "metric": metric,
                    "treatment": spec.treatment,
                    "max_method": spec.max_method,
                    "seeds": len(grp),
                    "spectral_rms": float(spec.rms),
                    "spectral_rms_windowed": windowed,
                    "mc_rms": mc_rms,
                    "mc_rms_lo": lo,
                    "mc_rms_hi": hi,
                    "rms_verdict": _verdict(float(spec.rms), mc_rms, lo, hi, RMS_TOLERANCE),
                    "rms_verdict_windowed": _verdict(windowed, mc_rms, lo, hi, RMS_TOLERANCE),
                    **paired,
                    "rms_verdict_paired": _verdict(
                        windowed, paired["paired_rms"], paired["paired_rms_lo"], paired["paired_rms_hi"], RMS_TOLERANCE
                    ),
                    # the linear paths against each other: the twin's rms (seed mean) and the spectral one
                    "twin_rms_verdict": _verdict(
                        windowed, paired["twin_rms"], paired["twin_rms_lo"], paired["twin_rms_hi"], RMS_TOLERANCE
                    ),
                    # the runs' own line grid's expectation (the cause the twin check tests), where computed
                    "grid_rms": grid.get(metric, np.nan),
                    "twin_grid_verdict": _verdict(
                        grid[metric], paired["twin_rms"], paired["twin_rms_lo"], paired["twin_rms_hi"], RMS_TOLERANCE
                    )
                    if metric in grid
                    else "",
                    "spectral_max_excursion": spec_exc,
                    "mc_max_excursion": mc_exc,
                    "max_verdict": _verdict(spec_exc, mc_exc, mc_exc - m_half, mc_exc + m_half, MAX_TOLERANCE),
                    "max_verdict_paired": _verdict(
                        spec_exc,
                        paired["paired_max_excursion"],
                        paired["paired_max_lo"],
                        paired["paired_max_hi"],
                        MAX_TOLERANCE,
                    ),
                    # issue 37's goal for the spectral extremes: within 5 % of the nonlinear model's
                    "max_verdict_paired_5": _verdict(
                        spec_exc,
                        paired["paired_max_excursion"],
                        paired["paired_max_lo"],
                        paired["paired_max_hi"],
                        EXTREME_GOAL,
                    ),
                    # the extreme-value method alone, at the goal's tolerance: the synthesis against the twins
                    **twin_max,
                    "twin_max_verdict_5": _verdict(
                        spec_exc,
                        twin_max["twin_max_excursion"],
                        twin_max["twin_max_lo"],
                        twin_max["twin_max_hi"],
                        EXTREME_GOAL,
                    )
                    if np.isfinite(twin_max["twin_max_excursion"])
                    else "",
                    **nonlinear_max_effect(
                        spec_exc, paired["paired_max_excursion"], paired["paired_max_lo"], paired["paired_max_hi"]
                    ),
                }
            )
    return {"table": pd.DataFrame(rows), "wall_s": time.perf_counter() - t0}


def _counts(t: pd.DataFrame, column: str) -> str:
    c = t[column].value_counts()
    return ", ".join(f"{k} {int(c.get(k, 0))}" for k in ("agrees", "differs", "undecided"))


def _decided(t: pd.DataFrame, column: str) -> tuple[int, int]:
    """(pairs decided: agrees or differs, pairs)."""
    return int(t[column].isin(["agrees", "differs"]).sum()), len(t)


def _intensity_scaling(t: pd.DataFrame, differs: pd.DataFrame) -> str:
    """The differing rms pairs' nonlinear effect at every turbulence intensity of their case (the seeds' rms over
    their linear twins'): a departure from the linearisation that grows with the gusts is the model's nonlinearity,
    which the twin (linear by construction) cannot have."""
    if not len(differs):
        return ""
    parts, grows = [], 0
    for (preset, speed, metric), _ in differs.groupby(["preset", "wind_speed_m_s", "metric"]):
        same = t[(t.preset == preset) & (t.wind_speed_m_s == speed) & (t.metric == metric)]
        same = same.sort_values("turbulence_intensity")
        ratio = same.mc_rms / same.twin_rms
        departure = (ratio - 1.0).abs().to_numpy()
        grows += int(len(departure) > 1 and bool(np.all(np.diff(departure) > 0)))
        parts.append(
            f"{metric}, {preset} at {speed:g} m/s: "
            + ", ".join(f"{r:.3f} at {i:g}" for i, r in zip(same.turbulence_intensity, ratio, strict=True))
        )
    verdict = (
        "the model's amplitude-dependent terms, which the linear twin lacks by construction"
        if grows == len(parts)
        else "not all of them, so intensity alone does not explain the rest"
    )
    return (
        " The seeds' rms over their twins' at each intensity of the differing pairs' cases: "
        + "; ".join(parts)
        + f". The departure grows with the intensity in {grows} of {len(parts)}: {verdict}."
    )


def _extreme_method_lines(t: pd.DataFrame) -> list[str]:
    """The extremes at the goal's tolerance split into the method and the model: the spectral maximum against the
    twins' maxima (the method's error alone), by the method the spectral response chose (the Gaussian synthesis
    since Davenport's rule was dropped, docs/model.md N44), with the tested causes of the synthesis's differing
    pairs; and the paired nonlinear effect, which no linear method can remove."""
    tol = 100 * EXTREME_GOAL
    twin = t[t.twin_max_verdict_5 != ""].copy()
    twin["ratio"] = twin.spectral_max_excursion / twin.twin_max_excursion
    lines = [
        "**The extreme-value method alone**: the spectral expected maximum against the linear twins' maxima (the "
        "same gusts through the linearisation, sampled as the runs are; the seeds' mean with its 95 % interval, the "
        f"synthesis's standard error added), at {tol:g} %: {_counts(twin, 'twin_max_verdict_5')} of {len(twin)} "
        "pairs. By the method the spectral response chose:"
    ]
    for method, grp in twin.groupby("max_method"):
        lines[0] += (
            f" {method} ({len(grp)} pairs) {_counts(grp, 'twin_max_verdict_5')}, spectral over twins "
            f"{grp.ratio.min():.3f} to {grp.ratio.max():.3f};"
        )
    syn_diff = twin[(twin.max_method == "synthesis") & (twin.twin_max_verdict_5 == "differs")]
    if len(syn_diff):
        # the cause tested: the runs' gusts are lines on the record's grid; where the twins' rms agrees with the rms
        # of that grid and not with the continuous spectrum's, the maximum carries the same gap
        grid = syn_diff[(syn_diff.twin_grid_verdict == "agrees") & (syn_diff.twin_rms_verdict != "agrees")]
        rest = syn_diff.drop(grid.index)
        lines[0] += (
            f" Of the synthesis's {len(syn_diff)} differing pairs, {len(grid)} are outputs whose twins' rms agrees "
            "with the rms of the runs' own gust lines and not with the continuous spectrum's (the runs' record "
            "resolves a lightly damped peak coarsely; spectral over line-grid rms "
            + (
                f"{(grid.spectral_rms / grid.grid_rms).min():.3f} to {(grid.spectral_rms / grid.grid_rms).max():.3f}"
                if len(grid)
                else "none"
            )
            + "): the gusts' grid, not the extreme method"
        )
        if len(rest):
            gap = rest.spectral_rms_windowed / rest.twin_rms
            lines[0] += (
                f"; the other {len(rest)} ({', '.join(sorted(set(rest.metric)))}) carry a windowed rms "
                f"{100 * (gap.min() - 1):+.1f} to {100 * (gap.max() - 1):+.1f} % from the twins' into the maximum"
            )
        lines[0] += "."
    effect = 100.0 * t.nonlinear_max_effect
    by_intensity = ", ".join(
        f"{k:g}: {100 * v.min():+.1f} to {100 * v.max():+.1f} %"
        for k, v in t.groupby("turbulence_intensity").nonlinear_max_effect
    )
    beyond = t[t.nonlinear_beyond_goal.astype(bool)]
    undecided = t[t.max_verdict_paired_5 == "undecided"]
    method_agrees = undecided[undecided.twin_max_verdict_5 == "agrees"]
    half = 50.0 * (method_agrees.nonlinear_max_effect_hi - method_agrees.nonlinear_max_effect_lo)
    lines.append("")
    lines.append(
        "**The model's own part**: the nonlinear effect on the expected maximum (paired over its linear twin, seed "
        f"by seed) spans {effect.min():+.1f} to {effect.max():+.1f} % (by turbulence intensity {by_intensity}); it "
        f"lies beyond {tol:g} % over its whole interval for {len(beyond)} pairs, where no linear answer, however "
        f"exact, is within the goal of the nonlinear model. Of the {len(undecided)} pairs undecided at {tol:g} % "
        f"(spectral against the paired nonlinear estimate), the method alone agrees on {len(method_agrees)}"
        + (
            f": there the verdict waits on the nonlinear effect's interval (half-width {half.min():.1f} to "
            f"{half.max():.1f} %), not on the extreme method."
            if len(method_agrees)
            else "."
        )
    )
    return lines


def present(res: dict, out: Path) -> Path:
    from arecibo_casadi.report.tables import markdown_table
    from arecibo_casadi.studies.monte_carlo import MAX_TOLERANCE, RMS_TOLERANCE

    t = res["table"]
    t.to_csv(out / "metric_statistics.csv", index=False)
    head = t[t.metric.isin(HEADLINE)]
    rms_done, n = _decided(t, "rms_verdict_paired")
    max_done, _ = _decided(t, "max_verdict_paired")
    twin_ok = int((t.twin_rms_verdict == "agrees").sum())
    grid = t[t.twin_grid_verdict != ""]
    differs = t[t.rms_verdict_paired == "differs"]
    undecided = t[t.rms_verdict_paired == "undecided"]
    half = 100.0 * (undecided.paired_rms_hi - undecided.paired_rms_lo) / 2.0 / undecided.paired_rms
    by_intensity = ", ".join(f"{k:g}: {v}" for k, v in undecided.groupby("turbulence_intensity").size().items())
    effect = (t.paired_rms / t.spectral_rms_windowed - 1.0) * 100.0
    goal_rms, goal_max = 0.95, 0.90
    lines = [
        "# Every metric of a run: spectral against the Monte Carlo's seeds (issue 37 item 6)",
        "",
        "Method: the script's docstring (`studies/metric_statistics.py`). Criteria: the rms within "
        f"{100 * RMS_TOLERANCE:g} %, the maximum's excursion within {100 * MAX_TOLERANCE:g} % (the Monte Carlo study's "
        "own rule and tolerances: agrees where the estimate's interval is inside the tolerance, differs where the "
        "spectral value is outside the tolerance around the whole interval, else undecided).",
        "",
        f"**Paired (the control variate)**, all {n} (case, metric) pairs: rms {_counts(t, 'rms_verdict_paired')} "
        f"({rms_done} of {n} decided, {100 * rms_done / n:.1f} %; issue 37's goal {100 * goal_rms:g} %: "
        f"{'met' if rms_done >= goal_rms * n else 'missed'}); maxima {_counts(t, 'max_verdict_paired')} ({max_done} "
        f"of {n} decided, {100 * max_done / n:.1f} %; goal {100 * goal_max:g} %: "
        f"{'met' if max_done >= goal_max * n else 'missed'}). The thesis's and the feed's metrics ({len(head)} "
        f"pairs): rms {_counts(head, 'rms_verdict_paired')}; maxima {_counts(head, 'max_verdict_paired')}.",
        "",
        "The paired estimate of a statistic is the spectral value as a run of this length reports it "
        "(`spectral_rms_windowed`: about the window's own mean, eq. 6.9; for a linear metric the variance less the "
        "window mean's through the Fejer kernel, for a magnitude the synthesis window by window) plus the seeds' "
        "mean difference between the nonlinear run and its linear twin (the same gusts through the linearisation, "
        "every metric of the table: `spectral.linear_twin`), with the difference's 95 % interval. The twin shares the "
        "seeds' scatter, so the interval is the nonlinear terms' alone: a verdict here is whether the nonlinear model "
        f"departs from its linearisation by more than the tolerance. Where it does ({len(differs)} rms pairs), that "
        "is the cause, measured seed by seed, not inferred: the nonlinear effect on the rms, paired over the "
        f"seeds, spans {effect.min():+.1f} to {effect.max():+.1f} % over every pair."
        + _intensity_scaling(t, differs)
        + " The undecided rms pairs by "
        f"turbulence intensity: {by_intensity or 'none'}; their paired intervals' half-widths "
        + (
            f"{half.min():.1f} to {half.max():.1f} % (median {half.median():.1f} %) of the estimate, against the "
            f"tolerance's {100 * RMS_TOLERANCE:g} %."
            if len(undecided)
            else "none."
        ),
        "",
        f"Check of the two linear paths: the twin's own rms (the seeds' mean) agrees with the spectral windowed rms "
        f"for {twin_ok} of {n} pairs ({_counts(t, 'twin_rms_verdict')}; the twin's interval is the seeds' scatter). "
        "A cause tested: every seed's gust series puts its variance on the same grid of lines (df = 1 / (n h), only "
        "the phases are the seed's), so the runs' expected variance is the sum over those lines, not the spectral "
        "integral, where a resonance is narrower than their spacing (`line_grid_rms`, windowed as a run reports "
        f"it). Against that sum the twin's rms: {_counts(grid, 'twin_grid_verdict')} of the {len(grid)} pairs "
        "where it is computed (the spectral response's own outputs: the centre, the angles, the tower-top forces and, as built, the tiedowns), "
        "against the spectral windowed rms on the same pairs: "
        f"{_counts(grid, 'twin_rms_verdict')}. The paired estimate does not carry the grid: the twin and the "
        "nonlinear run share it, and their difference is added to the spectral value.",
        "",
        f"**The extremes at issue 37's {100 * EXTREME_GOAL:g} %** (the same rule, the paired estimate of the "
        f"expected maximum's excursion): {_counts(t, 'max_verdict_paired_5')}; the thesis's and the feed's metrics "
        f"{_counts(head, 'max_verdict_paired_5')}. The spectral excursion over the paired estimate spans "
        f"{(t.spectral_max_excursion / t.paired_max_excursion).min():.3f} to "
        f"{(t.spectral_max_excursion / t.paired_max_excursion).max():.3f}.",
        "",
        *_extreme_method_lines(t),
        "",
        f"**The seeds alone** (no pairing): rms against the stationary spectral rms {_counts(t, 'rms_verdict')}, "
        f"against the windowed {_counts(t, 'rms_verdict_windowed')}; maxima {_counts(t, 'max_verdict')}.",
        "",
        "By treatment (paired):",
        "",
        markdown_table(
            t.groupby("treatment")
            .agg(
                pairs=("metric", "size"),
                rms_agrees=("rms_verdict_paired", lambda v: int((v == "agrees").sum())),
                rms_differs=("rms_verdict_paired", lambda v: int((v == "differs").sum())),
                max_agrees=("max_verdict_paired", lambda v: int((v == "agrees").sum())),
                max_differs=("max_verdict_paired", lambda v: int((v == "differs").sum())),
            )
            .reset_index(),
            ".4g",
        ),
        "",
        "Where the paired rms differs:",
        "",
        markdown_table(
            differs[
                [
                    "preset",
                    "wind_speed_m_s",
                    "turbulence_intensity",
                    "metric",
                    "spectral_rms_windowed",
                    "paired_rms",
                    "paired_rms_lo",
                    "paired_rms_hi",
                    "mc_rms",
                ]
            ],
            ".4g",
        ),
        "",
        "The thesis's and the feed's metrics:",
        "",
        markdown_table(
            head[
                [
                    "preset",
                    "wind_speed_m_s",
                    "turbulence_intensity",
                    "metric",
                    "spectral_rms",
                    "spectral_rms_windowed",
                    "paired_rms",
                    "paired_rms_lo",
                    "paired_rms_hi",
                    "rms_verdict_paired",
                    "spectral_max_excursion",
                    "paired_max_excursion",
                    "max_verdict_paired",
                ]
            ],
            ".4g",
        ),
        "",
        f"Every pair: `metric_statistics.csv`. Wall time {res['wall_s']:.0f} s.",
        "",
    ]
    path = out / "metric_statistics.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    from arecibo_casadi.report.folders import write_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("docs") / "results")
    ap.add_argument("--seeds-csv", type=Path, default=SEEDS_CSV, help="the Monte Carlo's per-seed results")
    args = ap.parse_args(argv)

    def run() -> int:
        print(present(compute(args.seeds_csv), args.out))
        return 0

    return write_report(args.out, "metric_statistics", "studies/metric_statistics.py", argv, run)


if __name__ == "__main__":
    raise SystemExit(main())
