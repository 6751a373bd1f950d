"""The gust syntheses against the spectral integral: the numbers of docs/model.md N39, reproducible.

    python studies/synthesis_check.py [--out docs/results] [--seeds 6]     # about a minute; writes synthesis_check.md

The original network at 10 m/s, intensity 0.15 (von Karman, L = 150 m), runs of 610 s from rest with the thesis's
ramp (radau5-adaptive):

* the expected rms of the centre's height (cm_z) over the lines of the FFT series, sum_jk |H_zk(f_j)|^2 var_kj, on
  the series' grid (df = 1 / (8 record), the package's) and on a grid of one record (df = 1 / record), against the
  spectral integral: a grid of one record misses the heave resonance;
* per seed, each synthesis' rms of the error out of the focal plane over the run, its steps and its wall time.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

SPEED, INTENSITY, DURATION = 10.0, 0.15, 610.0


def _grid_rms(res, turb, wind, frequencies_hz, edges) -> float:
    """The expected rms of cm_z over series lines at ``frequencies_hz`` whose bins have ``edges``."""
    from arecibo_casadi.spectral import output_names, transfer

    var = turb.bin_variances(wind, edges)  # (3, m), in the wind's axes
    H = transfer(*res.modal_form, frequencies_hz)  # (m, y, 3) per m/s along the wind's axes
    z = output_names(res.config).index("cm_z_m")
    return float(np.sqrt(np.einsum("fk,kf->", np.abs(H[:, z, :]) ** 2, var)))


def _one_record_grid(turb):
    """The series' grid as :meth:`~arecibo_casadi.model.wind.Turbulence.series_frequencies` builds it, but over one
    record (df = 1 / record) instead of the package's SERIES_OVERSAMPLING records: the grid that misses the heave."""
    from arecibo_casadi.model.wind import SERIES_PAD

    h = turb.sample_step_s
    n = int(math.ceil(turb.record_s / h - 1e-9)) + 2 * SERIES_PAD
    n += n % 2
    df = 1.0 / (n * h)
    k = np.arange(1, min(n // 2, int(math.floor(turb.max_frequency_hz / df + 1e-9)) + 1))
    return k * df, np.concatenate([[0.0], np.minimum((k + 0.5) * df, turb.max_frequency_hz)])


def compute(seeds: int) -> dict:
    from arecibo_casadi import original, simulate
    from arecibo_casadi.model.wind import SERIES_OVERSAMPLING, Ramp, SteadyWind, Turbulence, WindField
    from arecibo_casadi.spectral import output_names, spectral_response

    t0 = time.perf_counter()
    cfg = original()
    wind = SteadyWind(speed_m_s=SPEED)
    series = Turbulence(intensity=INTENSITY, synthesis="series").resolved(DURATION)
    res = spectral_response(cfg, wind, series, duration_s=DURATION)
    z = output_names(cfg).index("cm_z_m")
    grid = {
        "spectral integral": float(res.rms[z]),
        # the package's own grid (Turbulence.series_frequencies), and the same grid over one record
        f"series grid, {SERIES_OVERSAMPLING} records (the package's)": _grid_rms(
            res, series, wind, *series.series_frequencies()[:2]
        ),
        "series grid, 1 record": _grid_rms(res, series, wind, *_one_record_grid(series)),
    }
    rows = []
    for seed in range(seeds):
        for synthesis in ("harmonics", "series"):
            turb = Turbulence(intensity=INTENSITY, seed=seed, synthesis=synthesis)
            run = simulate(
                cfg, WindField(mean=wind, ramp=Ramp(), turbulence=turb), DURATION, integrator="radau5-adaptive"
            )
            rows.append(
                {
                    "seed": seed,
                    "synthesis": synthesis,
                    "error_out_fp_rms_mm": 1e3 * float(run.indicator_values["error_out_fp_m"]["rms"]),
                    "n_steps": int(run.stats["n_steps"]),
                    "wall_s": float(run.stats["wall_time_s"]),
                }
            )
    return {"grid": grid, "runs": pd.DataFrame(rows), "wall_s": time.perf_counter() - t0}


def present(res: dict, out: Path) -> Path:
    from arecibo_casadi.report.tables import markdown_table

    runs = res["runs"]
    runs.to_csv(out / "synthesis_check.csv", index=False)
    by = runs.groupby("synthesis").agg(
        error_out_fp_rms_mm_mean=("error_out_fp_rms_mm", "mean"),
        error_out_fp_rms_mm_std=("error_out_fp_rms_mm", "std"),
        steps_mean=("n_steps", "mean"),
        wall_s_mean=("wall_s", "mean"),
    )
    grid = pd.DataFrame({"cm_z rms, mm": {k: 1e3 * v for k, v in res["grid"].items()}})
    steps = by.loc["series", "steps_mean"] / by.loc["harmonics", "steps_mean"]
    lines = [
        "# The gust syntheses against the spectral integral (docs/model.md N39)",
        "",
        "Method: the script's docstring (`studies/synthesis_check.py`). The original network, "
        f"{SPEED:g} m/s, intensity {INTENSITY:g}, {DURATION:g} s from rest with the thesis's ramp.",
        "",
        "## The series' grid",
        "",
        markdown_table(grid.reset_index().rename(columns={"index": "grid"}), ".4g"),
        "",
        "## The runs, per seed",
        "",
        markdown_table(runs, ".4g"),
        "",
        markdown_table(by.reset_index(), ".4g"),
        "",
        f"The series' runs take {steps:.3g} times the harmonics' steps (mean over the seeds; the wall times are "
        "this shared machine's, the runs one after another in one process).",
        "",
        *_verdicts(by, len(runs) // 2, 1e3 * res["grid"]["spectral integral"]),
        "The reproducible comparison of the statistics with the spectral response is `arecibo study monte_carlo` "
        "(docs/results/wind_statistics.md: stationary starts, many seeds, paired estimates).",
        "",
        f"Wall time {res['wall_s']:.0f} s.",
        "",
    ]
    path = out / "synthesis_check.md"
    path.write_text("\n".join(lines))
    return path


def _verdicts(by: pd.DataFrame, n: int, spectral_mm: float) -> list[str]:
    """Each synthesis' seed mean against the spectral integral, and the two means against each other, by the
    criterion of twice the standard error of the mean (a 610 s record's rms is one sample)."""
    out = []
    for name, r in by.iterrows():
        se = r.error_out_fp_rms_mm_std / math.sqrt(n)
        apart = abs(r.error_out_fp_rms_mm_mean - spectral_mm)
        out.append(
            f"- {name}: mean {r.error_out_fp_rms_mm_mean:.3g} mm over {n} seeds (standard error {se:.3g} mm) against "
            f"the spectral integral's {spectral_mm:.3g} mm: {'within' if apart <= 2 * se else 'beyond'} twice the "
            "standard error."
        )
    h, s = by.loc["harmonics"], by.loc["series"]
    se = math.sqrt((h.error_out_fp_rms_mm_std**2 + s.error_out_fp_rms_mm_std**2) / n)
    diff = h.error_out_fp_rms_mm_mean - s.error_out_fp_rms_mm_mean
    out.append(
        f"- the two syntheses' means differ by {diff:.3g} mm, {'within' if abs(diff) <= 2 * se else 'beyond'} twice "
        f"the standard error of the difference ({se:.3g} mm)."
    )
    return out + [""]


def main(argv=None) -> int:
    import sys

    from arecibo_casadi.report.folders import write_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("docs") / "results")
    ap.add_argument("--seeds", type=int, default=6)
    args = ap.parse_args(argv)
    if args.seeds < 2:
        print("synthesis_check.py: --seeds must be at least 2 (a standard deviation)", file=sys.stderr)
        return 2

    def run() -> int:
        res = compute(args.seeds)
        print(present(res, args.out))
        return 0

    return write_report(args.out, "synthesis_check", "studies/synthesis_check.py", argv, run)


if __name__ == "__main__":
    raise SystemExit(main())
