"""Every metric of a run, spectral against the Monte Carlo's seeds (issue 37 item 6 in part; issue 34 item 4).

    python studies/metric_statistics.py [--out docs/results]     # about a minute; writes metric_statistics.md

The committed Monte Carlo (`arecibo study monte_carlo --seeds 10 --workers 1 --out docs/results`: 12 wind cases x 10
seeds of 600 s, each started stationary, every metric of the run reported, docs/results/monte_carlo_seeds.csv) set
beside the frequency-domain response's metric table (:meth:`arecibo_casadi.spectral.SpectralResponse.metrics`,
docs/model.md N48) of each case, metric by metric, under the run's names: the thesis's focal-plane errors, tilt and
pointing accuracy, the feed's errors, the forces per chain, per real cable and their utilisations. The seeds' rms is
the square root of the mean of their variances with its 95 % interval, their maxima's mean with its interval (the
seeds' scatter; 10 seeds), and the verdicts by the Monte Carlo study's own rule
(:func:`arecibo_casadi.studies.monte_carlo._verdict`: agrees within 5 % on the rms and 10 % on the maximum's
excursion above the spectral mean where the interval is narrower than the tolerance, differs where the spectral
value is outside the tolerance around the whole interval, else undecided). No paired estimate here: the linear twin
the seeds carry covers the centre, the angles and the chains' forces only (`wind_statistics.md` uses it there).
The file reads the committed seeds; the spectral side is computed by the committed code.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

SEEDS_CSV = Path("docs") / "results" / "monte_carlo_seeds.csv"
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


def windowed_magnitude_rms(res, output_step_s: float, records: int = 16, windows: int = 4, seed: int = 0) -> dict:
    """The magnitudes' rms as a run defines it (eq. 6.9: about the run's own mean over its duration): the same joint
    Gaussian synthesis of the raw rows as :meth:`~arecibo_casadi.spectral.SpectralResponse.metrics` (its records,
    windows and seed), each window's variance about its own mean, the square root of their mean. A restatement of
    that method's synthesis (it reports the rms about the stationary mean): a change there must be carried here."""
    import math

    from arecibo_casadi.equilibrium import solve_equilibrium
    from arecibo_casadi.model.assemble import structure_of
    from arecibo_casadi.spectral import (
        MAGNITUDE_METRICS,
        _linear_metrics,
        _magnitudes,
        _row_slices,
        metric_linearisation,
        transfer,
    )

    cfg = res.config
    state, w, p, V = res.linear_point
    y0, C, D = (np.asarray(m) for m in metric_linearisation(structure_of(cfg))(state, w, p))
    y0 = y0.ravel()
    lam, _, right, _ = res.modal_form
    left, Dg = C @ V, D @ res.wind.axes().T
    reference = solve_equilibrium(cfg)
    _, L, c, util = _linear_metrics(cfg, reference, y0.size)
    per = int(round(res.duration_s / output_step_s))
    n = windows * per
    k = np.arange(n // 2 + 1)
    f = res.frequencies_hz
    edges = np.clip((k[:, None] + np.array([-0.5, 0.5])[None, :]) / (n * output_step_s), 0.0, None)
    var = np.empty((3, k.size))
    for j in range(3):
        spectrum = res.gust_spectra[j]
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (spectrum[1:] + spectrum[:-1]) * np.diff(f))])
        var[j] = np.diff(np.interp(edges, f, cumulative, left=0.0, right=cumulative[-1]), axis=1)[:, 0]
    var[:, 0] = 0.0
    live = np.flatnonzero(var.max(axis=0) > 0)
    H = transfer(lam, left, right, Dg, k[live] / (n * output_step_s))
    amplitude = np.sqrt(2.0 * var[:, live]) * (n / 2.0)
    rng = np.random.default_rng(seed)
    rows = _row_slices(cfg)
    variances = {m: [] for m in MAGNITUDE_METRICS}
    for _ in range(records):
        phases = np.exp(2j * math.pi * rng.random((3, live.size)))
        lines = np.zeros((y0.size, k.size), dtype=complex)
        lines[:, live] = np.einsum("fyk,kf->yf", H, amplitude * phases)
        raw = y0[:, None] + np.fft.irfft(lines, n=n, axis=1)
        for m, series in _magnitudes(raw, rows, reference, L[util] @ raw + c[util][:, None]).items():
            variances[m].extend(series.reshape(windows, per).var(axis=1))
    return {m: float(np.sqrt(np.mean(v))) for m, v in variances.items()}


def compute(seeds_csv: Path) -> dict:
    from arecibo_casadi.config.presets import get_preset
    from arecibo_casadi.model.wind import SteadyWind, Turbulence
    from arecibo_casadi.spectral import spectral_response
    from arecibo_casadi.studies.monte_carlo import MAX_TOLERANCE, RMS_TOLERANCE, _mean_interval, _verdict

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
        windowed = windowed_magnitude_rms(res, step)
        for metric, spec in table.iterrows():
            if f"{metric}_rms" not in grp:
                continue
            v_mean, v_half = _mean_interval(grp[f"{metric}_rms"].to_numpy(float) ** 2)
            mc_rms = float(np.sqrt(v_mean))
            lo, hi = float(np.sqrt(max(v_mean - v_half, 0.0))), float(np.sqrt(v_mean + v_half))
            m_mean, m_half = _mean_interval(grp[f"{metric}_max"].to_numpy(float))
            spec_exc, mc_exc = float(spec.expected_max - spec["mean"]), m_mean - float(spec["mean"])
            rows.append(
                {
                    "preset": preset,
                    "wind_speed_m_s": float(speed),
                    "turbulence_intensity": float(intensity),
                    "metric": metric,
                    "treatment": spec.treatment,
                    "seeds": len(grp),
                    "spectral_rms": float(spec.rms),
                    "mc_rms": mc_rms,
                    "mc_rms_lo": lo,
                    "mc_rms_hi": hi,
                    "rms_verdict": _verdict(float(spec.rms), mc_rms, lo, hi, RMS_TOLERANCE),
                    # a magnitude's rms about each window's own mean, as a run's (the candidate tested)
                    "spectral_rms_windowed": windowed.get(metric, np.nan),
                    "rms_verdict_windowed": _verdict(windowed[metric], mc_rms, lo, hi, RMS_TOLERANCE)
                    if metric in windowed
                    else "",
                    "spectral_max_excursion": spec_exc,
                    "mc_max_excursion": mc_exc,
                    "max_verdict": _verdict(spec_exc, mc_exc, mc_exc - m_half, mc_exc + m_half, MAX_TOLERANCE),
                }
            )
    return {"table": pd.DataFrame(rows), "wall_s": time.perf_counter() - t0}


def _counts(t: pd.DataFrame, column: str) -> str:
    c = t[column].value_counts()
    return ", ".join(f"{k} {int(c.get(k, 0))}" for k in ("agrees", "differs", "undecided"))


def _spread(mag: pd.DataFrame) -> str:
    drop = 1.0 - mag.spectral_rms_windowed / mag.spectral_rms
    return f"{100 * drop.min():.1f} to {100 * drop.max():.1f} %"


def present(res: dict, out: Path) -> Path:
    from arecibo_casadi.report.tables import markdown_table
    from arecibo_casadi.studies.monte_carlo import MAX_TOLERANCE, RMS_TOLERANCE

    t = res["table"]
    t.to_csv(out / "metric_statistics.csv", index=False)
    head = t[t.metric.isin(HEADLINE)]
    mag = t[t.treatment.str.startswith("magnitude")]
    lines = [
        "# Every metric of a run: spectral against the Monte Carlo's seeds (issue 37 item 6 in part)",
        "",
        "Method: the script's docstring (`studies/metric_statistics.py`). Criteria: the rms within "
        f"{100 * RMS_TOLERANCE:g} %, the maximum's excursion within {100 * MAX_TOLERANCE:g} % (the Monte Carlo study's "
        "own rule and tolerances).",
        "",
        f"All {len(t)} (case, metric) pairs: rms {_counts(t, 'rms_verdict')}; maxima {_counts(t, 'max_verdict')}. "
        f"Of them, the thesis's and the feed's metrics ({len(head)} pairs): rms {_counts(head, 'rms_verdict')}; maxima "
        f"{_counts(head, 'max_verdict')}. By treatment:",
        "",
        markdown_table(
            t.groupby("treatment")
            .agg(
                pairs=("metric", "size"),
                rms_agrees=("rms_verdict", lambda v: int((v == "agrees").sum())),
                rms_differs=("rms_verdict", lambda v: int((v == "differs").sum())),
                max_agrees=("max_verdict", lambda v: int((v == "agrees").sum())),
                max_differs=("max_verdict", lambda v: int((v == "differs").sum())),
            )
            .reset_index(),
            ".4g",
        ),
        "",
        "With 10 seeds most pairs stay undecided (the seeds' interval is wider than the tolerance); a 'differs' has no "
        "tested cause here but one: the spectral table's rms of a magnitude is about its stationary mean (pooled over "
        "its synthesised records), a run's about its own mean over the run (eq. 6.9), and a magnitude's envelope "
        "varies over times comparable to the run (issue 37). The same synthesis taken window by window about each "
        "window's mean (`spectral_rms_windowed`, as a run defines its rms) lowers the magnitudes' rms by "
        f"{_spread(mag)}; the magnitudes' rms verdicts become: {_counts(mag, 'rms_verdict_windowed')} (against "
        f"{_counts(mag, 'rms_verdict')}). The thesis's and the feed's metrics:",
        "",
        markdown_table(head, ".4g"),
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
