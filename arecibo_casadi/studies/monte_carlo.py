"""Wind statistics: Monte Carlo over gust seeds on the sweep engine, against the frequency-domain response
(issue 27 items 3 and 4; issue 37 items 1-3).

Per wind case (preset, mean speed, turbulence intensity) the study runs N seeds of ``duration_s`` each on the sweep
engine (resumable, fingerprinted, local processes or a Dask cluster). Every run starts stationary: in the
steady-wind equilibrium plus the linearised model's periodic response to its own gusts at t = 0
(``start='stationary'``, docs/model.md N42), so the lightly damped modes need no spin-up (yaw's damping ratio of
2e-4 would need 2000-3000 s to fill from the steady state); the gusts a series that does not repeat within the run
(N39), radau5-adaptive compiled. Each run also reports its linear twin: the same gusts through the linearised model
(:func:`~arecibo_casadi.spectral.linear_twin`).

From the seeds, per output: the rms (the square root of the mean of the seeds' variances) and the Gumbel mean of
the maxima, each with its 95 % interval; and, where the twin exists, the paired estimates: the spectral value plus
the mean of the seeds' nonlinear-minus-twin differences (a control variate: the twin carries the seeds' scatter,
so the difference's interval is the nonlinear effect's own). Beside them, :func:`~arecibo_casadi.spectral_response`
of the same case: the rms by integration, the expected maximum over the same duration from Gaussian records
synthesised from its spectrum at the runs' output step (the response is narrow-band: its envelope stays correlated
over the duration, so Davenport's independent up-crossings overstate the maximum, issue 37; Davenport's value and
whether its assumption holds are reported beside).

The comparison states its criteria (:data:`RMS_TOLERANCE`, :data:`MAX_TOLERANCE`, on the excursion of the maximum
above the steady-wind mean) and computes each verdict from the paired interval where there is one, else from the
seeds' own; where that interval is wider than the tolerance, the verdict says the seeds cannot decide.
"""

from __future__ import annotations

import functools
import math
import time
from itertools import product

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from arecibo_casadi.report.tables import markdown_table  # noqa: E402
from arecibo_casadi.studies import finish_study, start_study, study_command, sweep_cases  # noqa: E402

#: the issue's matrix: presets, mean speeds (m/s), turbulence intensities
PRESETS = ("original", "upgraded_as_built")
SPEEDS_M_S = (5.0, 10.0, 20.0)
INTENSITIES = (0.1, 0.2)
#: seeds per case, the statistics' length of each run and a spin-up before it (s): none is needed from a stationary
#: start (the linear part starts in its periodic state; the option stays, for the nonlinear part's own)
SEEDS = 200
DURATION_S = 600.0
SPIN_UP_S = 0.0
#: the runs' tolerances (radau5-adaptive, on the displacement from the start): a statistic needs its run to a small
#: fraction of its sampling interval (about 2 % at 20 seeds), not the library's default 1e-6. At 1e-4 and 1e-6 a
#: 600 s run at 10 m/s (both presets, intensities 0.1 and 0.2) has every metric's rms within 6e-5 of itself, its
#: maxima within 2e-4 and its histories within 7e-4 of their standard deviation of a run at 1e-9, for 0.29-0.46
#: times the Newton iterations of the default (measured: `python benchmarks/bench_wind_statistics.py`, its
#: tolerance table; tests/test_wind_statistics.py checks a short case)
RTOL, ATOL = 1e-4, 1e-6
#: the Gaussian records of the spectral maxima: records, durations per record (issue 37 item 2)
SYNTHESIS_RECORDS = 64
#: the limit of the exceedance fractions (m): 5 arcsec at the feed is about 3 mm (issue 26)
EXCEEDANCE_LIMIT_M = 0.003
#: the criteria: frequency-domain rms within 5 % of the Monte Carlo's, expected maxima within 10 %
RMS_TOLERANCE = 0.05
MAX_TOLERANCE = 0.10
#: the S-N curve of the fatigue check (arecibo_casadi.fatigue) and its criterion: wind fatigue matters where a year
#: of the case's wind, blowing without pause, uses more than this fraction of a cable's life
FATIGUE_CURVE = "paton_2001"
FATIGUE_MATTERS_PER_YEAR = 0.01
#: Euler's constant: the mean of a Gumbel distribution is loc + EULER_GAMMA scale
EULER_GAMMA = 0.5772156649015329
#: outputs compared (the run's metric, the spectral output; the tower tops are added per chain)
COMPARED = (
    ("cm_x_m", "cm_along_m"),
    ("cm_y_m", "cm_across_m"),
    ("cm_z_m", "cm_z_m"),
    ("phi_rad", "phi_rad"),
    ("theta_rad", "theta_rad"),
    ("psi_rad", "psi_rad"),
)


def cases_monte_carlo(
    quick: bool = False, seeds: int = SEEDS, duration_s: float = DURATION_S, spin_up_s: float = SPIN_UP_S
) -> pd.DataFrame:
    """The case table: one row per (preset, speed, intensity, seed), each run ``spin_up_s + duration_s`` long with
    its statistics over the last ``duration_s``; ``quick``: one case of 6 seeds of 60 s after 20 s."""
    presets, speeds, intensities = (PRESETS, SPEEDS_M_S, INTENSITIES) if not quick else (("original",), (10.0,), (0.1,))
    if quick:
        seeds, duration_s, spin_up_s = 6, 60.0, 20.0
    rows = [
        {
            "preset": preset,
            "wind_speed_m_s": speed,
            "turbulence_intensity": intensity,
            "seed": seed,
            "gust_synthesis": "series",
            "duration_s": spin_up_s + duration_s,
            "statistics_from_s": spin_up_s,
            "output_step_s": 0.1,
            "integrator": "radau5-adaptive",
            "rtol": RTOL,
            "atol": ATOL,
            "jit": True,
            "start": "stationary",
            "linear_twin": True,
            "outputs": "all",
            "exceedance_limit_m": EXCEEDANCE_LIMIT_M,
            "fatigue_curve": FATIGUE_CURVE,
        }
        for preset, speed, intensity, seed in product(presets, speeds, intensities, range(seeds))
    ]
    return pd.DataFrame(rows)


def gumbel_fit(maxima: np.ndarray) -> tuple[float, float]:
    """(location, scale) of the Gumbel distribution of ``maxima`` by maximum likelihood (scipy's ``gumbel_r``)."""
    from scipy.stats import gumbel_r

    x = np.asarray(maxima, dtype=float)
    if np.ptp(x) == 0.0:
        return float(x[0]), 0.0
    loc, scale = gumbel_r.fit(x)
    return float(loc), float(scale)


@functools.lru_cache(maxsize=64)
def _synthesised(preset: str, speed: float, intensity: float, duration_s: float, output_step_s: float):
    """The spectral maxima of a case by Gaussian synthesis at the runs' output step (cached)."""
    return _spectral(preset, speed, intensity, duration_s).synthesised_maxima(output_step_s, records=SYNTHESIS_RECORDS)


@functools.lru_cache(maxsize=64)
def _spectral(preset: str, speed: float, intensity: float, duration_s: float):
    """The spectral response of a case (cached: :func:`compare` and :func:`fatigue` ask for the same ones)."""
    from arecibo_casadi.config.presets import get_preset
    from arecibo_casadi.model.wind import SteadyWind, Turbulence
    from arecibo_casadi.spectral import spectral_response

    return spectral_response(
        get_preset(preset), SteadyWind(speed_m_s=speed), Turbulence(intensity=intensity), duration_s=duration_s
    )


def _pairs(res: pd.DataFrame, spectral_outputs: tuple[str, ...]) -> list[tuple[str, str]]:
    towers = [
        (f"tower_top_tension_{name[len('tower_top_force_') :]}", name)
        for name in spectral_outputs
        if name.startswith("tower_top_force_")
    ]
    return [(m, s) for m, s in (*COMPARED, *towers) if f"{m}_rms" in res.columns]


def _mean_interval(x: np.ndarray) -> tuple[float, float]:
    """(mean, half-width of its 95 % interval) of the seeds' values ``x``."""
    n = len(x)
    return float(np.mean(x)), (1.96 * float(np.std(x, ddof=1)) / math.sqrt(n) if n > 1 else math.nan)


def compare(res: pd.DataFrame) -> pd.DataFrame:
    """Computing: the seeds' results ``res`` (one row per seed, from the sweep) against the frequency-domain
    response of each case; one row per (case, output)."""
    rows = []
    ok = res[res.error == ""]
    for (preset, speed, intensity), grp in ok.groupby(["preset", "wind_speed_m_s", "turbulence_intensity"]):
        duration = float(grp.duration_s.iloc[0] - grp.statistics_from_s.iloc[0])  # the statistics' length
        step = float(grp.output_step_s.iloc[0])
        spec = _spectral(preset, float(speed), float(intensity), duration)
        st = spec.statistics
        synth = _synthesised(preset, float(speed), float(intensity), duration, step)
        n = len(grp)
        from arecibo_casadi.model.wind import Turbulence

        # what the seeds have in expectation on their own gusts: each seed's series puts its variance on one grid of
        # lines that every seed shares (only the phases are the seed's), seen through a window of the statistics
        lines = Turbulence(intensity=float(intensity), synthesis="series").resolved(float(grp.duration_s.iloc[0]))
        lines_rms = spec.harmonic_rms(lines, phases=False, window_s=duration, step_s=step)
        for metric, output in _pairs(grp, spec.outputs):
            var = grp[f"{metric}_rms"].to_numpy() ** 2
            # the process's variance: the mean of the seeds' variances; its interval from their scatter
            v_mean, v_half = _mean_interval(var)
            mc_rms = math.sqrt(v_mean)
            lo, hi = math.sqrt(max(v_mean - v_half, 0.0)), math.sqrt(v_mean + v_half)
            maxima = grp[f"{metric}_max"].to_numpy()
            loc, scale = gumbel_fit(maxima)
            e_max = loc + EULER_GAMMA * scale
            e_half = 1.96 * math.pi * scale / math.sqrt(6.0 * n)  # the standard error of a Gumbel's mean
            # the steady-wind equilibrium the runs start in (the wind blows along x: along = x, across = y)
            mean0 = float(st.loc[output, "mean"])
            spec_rms = float(st.loc[output, "rms"])
            spec_exc = float(synth.loc[output, "expected_max_excursion"])
            mc_exc = e_max - mean0
            row = {
                "preset": preset,
                "wind_speed_m_s": float(speed),
                "turbulence_intensity": float(intensity),
                "output": metric,
                "seeds": n,
                "duration_s": duration,
                "spectral_rms": spec_rms,
                "lines_rms": float(lines_rms[spec.outputs.index(output)]),
                "mc_rms": mc_rms,
                "mc_rms_lo": lo,
                "mc_rms_hi": hi,
                "spectral_max_excursion": spec_exc,
                "spectral_max_excursion_se": float(synth.loc[output, "standard_error"]),
                "davenport_max_excursion": float(st.loc[output, "expected_max"]) - mean0,
                "davenport_holds": bool(st.loc[output, "davenport_holds"]),
                "mc_max_excursion": mc_exc,
                "mc_max_excursion_lo": mc_exc - e_half,
                "mc_max_excursion_hi": mc_exc + e_half,
                "gumbel_loc": loc,
                "gumbel_scale": scale,
                "linearity_warnings": len(spec.warnings),
            }
            row.update(_paired(grp, metric, var, maxima, spec_rms, spec_exc, row["spectral_max_excursion_se"]))
            est_rms, r_lo, r_hi = (row["paired_rms"], row["paired_rms_lo"], row["paired_rms_hi"])
            if not math.isfinite(est_rms):
                est_rms, r_lo, r_hi = mc_rms, lo, hi
            est_exc, m_lo, m_hi = (row["paired_max_excursion"], row["paired_max_lo"], row["paired_max_hi"])
            if not math.isfinite(est_exc):
                est_exc, m_lo, m_hi = mc_exc, mc_exc - e_half, mc_exc + e_half
            row["rms_ratio"] = spec_rms / est_rms if est_rms > 0 else math.nan
            row["rms_verdict"] = _verdict(spec_rms, est_rms, r_lo, r_hi, RMS_TOLERANCE)
            row["max_ratio"] = spec_exc / est_exc if est_exc > 0 else math.nan
            row["max_verdict"] = _verdict(spec_exc, est_exc, m_lo, m_hi, MAX_TOLERANCE)
            rows.append(row)
    return pd.DataFrame(rows)


def _paired(grp, metric: str, var, maxima, spec_rms: float, spec_exc: float, spec_exc_se: float) -> dict:
    """The control-variate estimates of a case output (issue 37 item 3): the nonlinear statistic as the spectral
    value plus the seeds' mean nonlinear-minus-twin difference, with the difference's 95 % interval (the
    synthesis's own standard error added in quadrature for the maxima); and the twin's own rms against the
    spectral one, a check of both paths. NaN where the runs carry no twin."""
    nan = {
        k: math.nan
        for k in (
            "twin_rms",
            "twin_rms_lo",
            "twin_rms_hi",
            "paired_rms",
            "paired_rms_lo",
            "paired_rms_hi",
            "paired_max_excursion",
            "paired_max_lo",
            "paired_max_hi",
        )
    }
    if f"twin_{metric}_rms" not in grp or grp[f"twin_{metric}_rms"].isna().any():
        return nan
    twin_var = grp[f"twin_{metric}_rms"].to_numpy() ** 2
    t_mean, t_half = _mean_interval(twin_var)
    d_var, d_half = _mean_interval(var - twin_var)
    paired_var = spec_rms**2 + d_var
    d_max, m_half = _mean_interval(maxima - grp[f"twin_{metric}_max"].to_numpy())
    m_half = math.hypot(m_half, 1.96 * spec_exc_se)
    return {
        "twin_rms": math.sqrt(t_mean),
        "twin_rms_lo": math.sqrt(max(t_mean - t_half, 0.0)),
        "twin_rms_hi": math.sqrt(t_mean + t_half),
        "paired_rms": math.sqrt(max(paired_var, 0.0)),
        "paired_rms_lo": math.sqrt(max(paired_var - d_half, 0.0)),
        "paired_rms_hi": math.sqrt(max(paired_var + d_half, 0.0)),
        "paired_max_excursion": spec_exc + d_max,
        "paired_max_lo": spec_exc + d_max - m_half,
        "paired_max_hi": spec_exc + d_max + m_half,
    }


def _verdict(spectral: float, mc: float, lo: float, hi: float, tolerance: float) -> str:
    """'agrees' when the spectral value is within ``tolerance`` of the Monte Carlo's estimate, 'differs' when it is
    outside the tolerance band around the whole interval, else 'undecided' (the seeds' interval is too wide)."""
    if not (math.isfinite(mc) and mc > 0 and math.isfinite(lo) and math.isfinite(hi)):
        return "undecided"
    if abs(spectral / mc - 1.0) <= tolerance and (hi - lo) / 2.0 <= tolerance * mc:
        return "agrees"
    if spectral < lo * (1.0 - tolerance) or spectral > hi * (1.0 + tolerance):
        return "differs"
    return "undecided"


def exceedance(res: pd.DataFrame) -> pd.DataFrame:
    """Per case: the mean fraction of time each focal-plane error exceeds the limit, with its 95 % interval."""
    rows = []
    ok = res[res.error == ""]
    cols = [c for c in ok.columns if c.endswith("_exceedance")]
    for (preset, speed, intensity), grp in ok.groupby(["preset", "wind_speed_m_s", "turbulence_intensity"]):
        row = {"preset": preset, "wind_speed_m_s": speed, "turbulence_intensity": intensity, "seeds": len(grp)}
        for c in cols:
            x = grp[c].to_numpy()
            row[c] = float(np.mean(x))
            row[f"{c}_half_width"] = 1.96 * float(np.std(x, ddof=1)) / math.sqrt(len(x)) if len(x) > 1 else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def fatigue(res: pd.DataFrame) -> pd.DataFrame:
    """Per case and cable group: Miner's damage per year of the case's wind blowing without pause, from the seeds'
    rainflow counts (mean, 95 % interval) and from the spectra (narrow-band, Dirlik), and the verdict."""
    from arecibo_casadi.fatigue import SECONDS_PER_YEAR, sn_curve, spectral_cable_damage
    from arecibo_casadi.simulate.metrics import chain_label

    rows = []
    ok = res[res.error == ""]
    for (preset, speed, intensity), grp in ok.groupby(["preset", "wind_speed_m_s", "turbulence_intensity"]):
        curve = sn_curve(str(grp.fatigue_curve.iloc[0]))
        duration = float(grp.duration_s.iloc[0] - grp.statistics_from_s.iloc[0])
        spec = _spectral(preset, float(speed), float(intensity), duration)
        for row in spectral_cable_damage(spec, curve):
            col = f"fatigue_{chain_label(row['cable'])}_per_s"
            x = grp[col].to_numpy() * SECONDS_PER_YEAR
            half = 1.96 * float(np.std(x, ddof=1)) / math.sqrt(len(x)) if len(x) > 1 else math.nan
            mc = float(np.mean(x))
            worst = max(mc + half if math.isfinite(half) else mc, row["dirlik_per_s"] * SECONDS_PER_YEAR)
            rows.append(
                {
                    "preset": preset,
                    "wind_speed_m_s": speed,
                    "turbulence_intensity": intensity,
                    "cable": row["cable"],
                    "curve": curve.name,
                    "mc_damage_per_year": mc,
                    "mc_damage_per_year_half_width": half,
                    "dirlik_damage_per_year": row["dirlik_per_s"] * SECONDS_PER_YEAR,
                    "narrow_band_damage_per_year": row["narrow_band_per_s"] * SECONDS_PER_YEAR,
                    "life_years_mc": 1.0 / mc if mc > 0 else math.inf,
                    "wind_fatigue": "matters" if worst > FATIGUE_MATTERS_PER_YEAR else "does not matter",
                }
            )
    return pd.DataFrame(rows)


def throughput(res: pd.DataFrame) -> dict:
    """Simulated seconds per wall second per worker (the cases' own wall times, build included), the peak memory
    of a worker (MB), and how many cases came from the store."""
    ran = res[(res.error == "") & ~res.cached.astype(bool)] if "cached" in res else res[res.error == ""]
    wall = float(ran.case_wall_time_s.sum()) if len(ran) else math.nan
    return {
        "cases": len(res),
        "ran": len(ran),
        "cached": int(res.cached.sum()) if "cached" in res else 0,
        "failed": int((res.error != "").sum()),
        "simulated_s_per_wall_s_per_worker": float(ran.duration_s.sum()) / wall if len(ran) else math.nan,
        "worker_peak_rss_mb": float(res.worker_peak_rss_mb.max()),
    }


def _options(parser) -> None:
    parser.add_argument("--seeds", type=_positive_int, default=SEEDS, help=f"seeds per case (default {SEEDS})")
    parser.add_argument(
        "--spin-up",
        type=_non_negative,
        default=SPIN_UP_S,
        metavar="S",
        help=f"left out of the statistics (default {SPIN_UP_S:g})",
    )


def _positive_int(text: str) -> int:
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 2:
        raise argparse.ArgumentTypeError(f"an integer >= 2, not {text!r}")
    return value


def _non_negative(text: str) -> float:
    import argparse

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"a time >= 0 s, not {text!r}")
    return value


def main(argv=None) -> int:
    """Wind statistics: Monte Carlo over gust seeds on the sweep engine against the frequency-domain response."""
    args, out, t0 = start_study(argv, main.__doc__, extra=_options)
    if args.quick and (args.seeds != SEEDS or args.spin_up != SPIN_UP_S):
        from arecibo_casadi.errors import ConfigError

        raise ConfigError("--quick", True, "given without --seeds and --spin-up (it has its own: 6 seeds, 20 s)")
    cases = cases_monte_carlo(args.quick, seeds=args.seeds, spin_up_s=args.spin_up)
    res = sweep_cases(args, cases, "monte_carlo")  # computing: a case table in
    table = compare(res)  # ... a DataFrame out
    return present(res, table, out, args, t0)


def present(res: pd.DataFrame, table: pd.DataFrame, out, args, t0: float) -> int:
    """Presenting: the CSVs, figures and markdown (``wind_statistics.md``) of the comparison ``table``."""
    res.to_csv(out / "monte_carlo_seeds.csv", index=False)
    table.to_csv(out / "wind_statistics.csv", index=False)
    exc = exceedance(res)
    exc.to_csv(out / "wind_statistics_exceedance.csv", index=False)
    tp = throughput(res)
    fat = fatigue(res)
    fat.to_csv(out / "wind_statistics_fatigue.csv", index=False)
    _figure(table, out)
    md = [
        *_comparison_lines(res, table, args),
        *_exceedance_fatigue_throughput_lines(exc, fat, tp),
        f"Run time: {time.perf_counter() - t0:.1f} s.",
        "",
    ]
    return finish_study(out, "wind_statistics.md", md, args)


#: the twin's rms agrees with the spectral one where the spectral value lies in the twin's interval widened by
#: this much (the runs' series is interpolated linearly, 97 % of a line's power at 2 Hz, and a window's variance
#: about its own mean is a little below the process's)
TWIN_SLACK = 0.02


def _twin_check(table: pd.DataFrame, column: str = "spectral_rms") -> tuple[int, int]:
    """(outputs whose twin agrees with ``column``'s rms, outputs with a twin)."""
    t = table[np.isfinite(table.twin_rms)] if "twin_rms" in table else table.iloc[0:0]
    ok = (t[column] >= t.twin_rms_lo * (1 - TWIN_SLACK)) & (t[column] <= t.twin_rms_hi * (1 + TWIN_SLACK))
    return int(ok.sum()), len(t)


def _comparison_lines(res: pd.DataFrame, table: pd.DataFrame, args) -> list[str]:
    """The head of the report: what ran, the criteria, the verdicts' counts and the comparison table."""
    counts = {v: int((table.rms_verdict == v).sum()) for v in ("agrees", "differs", "undecided")}
    max_counts = {v: int((table.max_verdict == v).sum()) for v in ("agrees", "differs", "undecided")}
    twin_ok, twins = _twin_check(table)
    lines_ok, _ = _twin_check(table, "lines_rms")
    holds = int(table.davenport_holds.sum()) if len(table) else 0
    dav = table.davenport_max_excursion / table.mc_max_excursion
    shown = table[
        [
            "preset",
            "wind_speed_m_s",
            "turbulence_intensity",
            "output",
            "spectral_rms",
            "mc_rms",
            "twin_rms",
            "paired_rms",
            "paired_rms_lo",
            "paired_rms_hi",
            "rms_verdict",
            "spectral_max_excursion",
            "davenport_max_excursion",
            "mc_max_excursion",
            "paired_max_excursion",
            "paired_max_lo",
            "paired_max_hi",
            "max_verdict",
        ]
    ]
    seeds = sorted(set(table.seeds)) if len(table) else []
    spin = float(res.statistics_from_s.max()) if len(res) else 0.0
    return [
        "# Wind statistics: Monte Carlo against the frequency-domain response",
        "",
        f"Regenerate: `{study_command('monte_carlo', args, _given_options(args))}`"
        + (" (quick: not the issue's matrix)" if args.quick else ""),
        "",
        f"Each case ran {', '.join(map(str, seeds))} seeds of {table.duration_s.max() if len(table) else 0:g} s"
        + (f" after a spin-up of {spin:g} s (left out of the statistics)" if spin > 0 else "")
        + " on the sweep engine, each started stationary (the steady-wind equilibrium plus the linearised model's "
        "periodic response to the run's own gusts at t = 0, docs/model.md N42: no spin-up is needed for the linear "
        "part), gusts a von Karman series (length scale 150 m, up to 2 Hz) that does not repeat within the run "
        "(N39), radau5-adaptive compiled, and each with its linear twin (the same gusts through the linearised "
        "model at the same output times). The frequency-domain side is `spectral_response` of the same case (N32): "
        "its rms by integration, its expected maximum from "
        f"{SYNTHESIS_RECORDS} x 8 Gaussian records synthesised from each output's spectrum at the runs' output step "
        "(`SpectralResponse.synthesised_maxima`).",
        "",
        f"Criteria: the spectral rms within {100 * RMS_TOLERANCE:g} % of the nonlinear model's, the expected "
        f"maximum's excursion above the steady-wind mean within {100 * MAX_TOLERANCE:g} %. The nonlinear value is "
        "the paired estimate (the spectral value plus the seeds' mean nonlinear-minus-twin difference, its 95 % "
        "interval the difference's: a control variate) where the run has a twin, else the seeds' own (the mean of "
        "their variances; the Gumbel mean of their maxima). 'agrees' needs that interval inside the tolerance too, "
        "'differs' a spectral value outside the tolerance around the whole interval, else 'undecided'.",
        "",
        f"rms: {counts['agrees']} agree, {counts['differs']} differ, {counts['undecided']} undecided; maxima: "
        f"{max_counts['agrees']} agree, {max_counts['differs']} differ, {max_counts['undecided']} undecided "
        f"(of {len(table)} case outputs).",
        "",
        f"Checks of the two paths: the twin's rms agrees with the spectral rms for {twin_ok} of {twins} outputs "
        f"(the spectral value inside the twin's 95 % interval widened by {100 * TWIN_SLACK:g} %); with the sum over "
        f"the lines of the runs' own gust series (`lines_rms`: a grid every seed shares, only the phases are the "
        f"seed's, so where a resonance is narrower than the lines' spacing the seeds' expected variance is that sum, "
        f"not the spectral integral; `SpectralResponse.harmonic_rms`) for {lines_ok} of {twins}. Davenport's "
        f"independent up-crossings hold (Vanmarcke's clump fraction >= 0.9) for {holds} of {len(table)} outputs; "
        f"his expected maxima stand at {np.nanmin(dav) if len(table) else math.nan:.3g} to "
        f"{np.nanmax(dav) if len(table) else math.nan:.3g} of the Monte Carlo's (the table's davenport column), "
        "where the synthesis is compared.",
        "",
        markdown_table(shown, ".4g"),
        "",
        "![spectral against Monte Carlo](wind_statistics.png)",
        "",
    ]


def _exceedance_fatigue_throughput_lines(exc: pd.DataFrame, fat: pd.DataFrame, tp: dict) -> list[str]:
    return [
        f"## Time beyond {1e3 * EXCEEDANCE_LIMIT_M:g} mm",
        "",
        "The fraction of the run's samples with |error| above the limit (the error from the zero-wind equilibrium, "
        "so the steady-wind offset counts), mean over the seeds with its 95 % half-width:",
        "",
        markdown_table(exc, ".4g"),
        "",
        "## Fatigue, as a check",
        "",
        f"Miner's damage of one real cable of each group per year of the case's wind blowing without pause, from the "
        f"rainflow counts of the seeds' force histories (the `rainflow` library) and from the force spectra "
        f"(narrow-band; Dirlik 1985), on the S-N curve {FATIGUE_CURVE} (`arecibo_casadi/fatigue.py`: wire-rope "
        "curves quoted in ASCE/SEI 19-16 appendix D; the cables were structural strand, so an order of magnitude). "
        f"Criterion: wind fatigue matters where that damage (the larger of the Monte Carlo's upper bound and Dirlik's) "
        f"exceeds {FATIGUE_MATTERS_PER_YEAR:g} per year.",
        "",
        markdown_table(fat, ".3g"),
        "",
        f"Verdict: wind fatigue {'matters for ' + str(int((fat.wind_fatigue == 'matters').sum())) + ' of ' if (fat.wind_fatigue == 'matters').any() else 'does not matter for any of '}"
        f"the {len(fat)} case cable groups.",
        "",
        "## Throughput",
        "",
        f"{tp['ran']} runs here ({tp['cached']} from the store, {tp['failed']} failed): "
        f"{tp['simulated_s_per_wall_s_per_worker']:.4g} simulated seconds per wall second per worker (each case's "
        f"own wall time, its graph and equilibria included); a worker's peak memory {tp['worker_peak_rss_mb']:.4g} MB.",
        "",
    ]


def _given_options(args) -> str:
    given = []
    if args.seeds != SEEDS:
        given.append(f"--seeds {args.seeds}")
    if args.spin_up != SPIN_UP_S:
        given.append(f"--spin-up {args.spin_up:g}")
    return " ".join(given)


def _figure(table: pd.DataFrame, out) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    for ax, (mc, spec, name) in zip(
        axes,
        [("mc_rms", "spectral_rms", "rms"), ("mc_max_excursion", "spectral_max_excursion", "max excursion")],
        strict=True,
    ):
        x, y = table[mc].to_numpy(), table[spec].to_numpy()
        keep = (x > 0) & (y > 0)
        ratio = y[keep] / x[keep]
        ax.semilogx(x[keep], ratio, "o", ms=4)
        tol = RMS_TOLERANCE if name == "rms" else MAX_TOLERANCE
        ax.axhspan(1 - tol, 1 + tol, color="g", alpha=0.15, label=f"+-{100 * tol:g} %")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel(f"Monte Carlo {name} (SI units of each output)")
        ax.set_ylabel(f"spectral / Monte Carlo {name}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("frequency-domain against Monte Carlo, every case and output")
    fig.tight_layout()
    fig.savefig(out / "wind_statistics.png", dpi=110)
    plt.close(fig)
