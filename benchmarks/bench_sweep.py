"""Benchmark: the whole chapter 6 and 7 case matrix on the sweep engine, one worker against all cores.

Builds the case tables of the studies (wind speed, direction, turbulence,
upgraded, sensitivity; the time histories of section 6.9 and the settle are
single runs and not part of the matrix), removes duplicates (the nominal case
appears in several tables), and runs them with an empty store once on one
worker and once on every core, in one process, printing both wall times and
the speed-up. Writes ``docs/results/benchmark_sweep.md``.

    python benchmarks/bench_sweep.py
    python benchmarks/bench_sweep.py --quick
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi.report.folders import write_report
from arecibo_casadi.studies.chapter6 import (
    TURBULENCE_HARMONICS,
    cases_turbulence,
    cases_upgraded,
    cases_wind_direction,
    cases_wind_speed,
)
from arecibo_casadi.studies.chapter7 import cases_sensitivity
from arecibo_casadi.sweep import case_key, case_spec, preset_where_missing, run_sweep

ROOT = Path(__file__).resolve().parents[1]
#: (label, integrator, jit): the studies' solver and the compiled adaptive Radau
SOLVERS = [("rk4", "rk4", False), ("radau5-adaptive jit", "radau5-adaptive", True)]
#: goals of issue 15 for the matrix on two workers, s; and the agreement asked of the two solvers, m
GOAL_WARM_S, GOAL_COLD_S, AGREEMENT_M = 15.0, 30.0, 1e-6


def matrix(quick: bool) -> pd.DataFrame:
    tables = [
        cases_wind_speed(quick),
        cases_wind_direction(quick),
        cases_turbulence(quick),
        cases_upgraded(quick),
        cases_sensitivity(quick),
    ]
    # the tables set different configuration columns: a missing entry is the preset's value (None), not a NaN
    cases = preset_where_missing(pd.concat(tables, ignore_index=True))
    cases["key"] = [case_key(case_spec(r)) for r in cases.to_dict(orient="records")]
    return cases.drop_duplicates("key").drop(columns="key").reset_index(drop=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results")
    args = ap.parse_args(argv)
    return write_report(args.out, "benchmark_sweep", "benchmarks/bench_sweep.py", argv, lambda: _run(args))


def _run(args) -> int:
    """The run and its report (inside main's ReportFolder)."""
    cases = matrix(args.quick)
    cores = os.cpu_count() or 1
    print(f"{len(cases)} distinct cases (70 s runs plus steady equilibria); {cores} cores")
    times, results, peaks, n_procs = {}, {}, {}, {}
    jit_dir = tempfile.TemporaryDirectory(prefix="bench-sweep-jit-")
    # the compiled solver's kernels go to an empty cache first (cold), then the same again (warm); workers inherit it
    os.environ["ARECIBO_JIT_DIR"] = jit_dir.name
    plan = [
        (SOLVERS[0], 1, ""),
        (SOLVERS[0], cores, ""),
        (SOLVERS[1], cores, "cold"),
        (SOLVERS[1], 1, "warm"),
        (SOLVERS[1], cores, "warm"),
    ]
    for (label, integrator, jit), workers, cache_state in plan:
        run = cases.assign(integrator=integrator, jit=jit)
        with tempfile.TemporaryDirectory() as cache:
            t0 = time.perf_counter()
            res = run_sweep(run, workers=workers, cache_dir=cache, progress=False)
            key = (label, workers, cache_state)
            times[key] = time.perf_counter() - t0
            results[label] = res
            failed = int((res.error != "").sum())
            case_s = res.case_wall_time_s.sum()
            # each worker's peak resident memory (VmHWM at its last case), the largest over the workers, MB
            peaks[key] = float(res.groupby("worker_pid").worker_peak_rss_mb.max().max())
            n_procs[key] = int(res.worker_pid.nunique())
        print(
            f"{label}, {workers} workers {cache_state}: {times[key]:.1f} s ({case_s:.1f} s in cases), {failed} failed, "
            f"peak memory of a worker {peaks[key]:.0f} MB"
        )
    jit_dir.cleanup()
    # the two solvers on every case: the largest difference of the position indicators, m
    a, b = (results[label].set_index(results[label].index) for label, _, _ in SOLVERS)
    metric_cols = [c for c in a.columns if c.endswith(("_m_avg", "_m_rms", "_m_peak")) and not c.startswith("static")]
    agreement = float(np.nanmax(np.abs(a[metric_cols].to_numpy(float) - b[metric_cols].to_numpy(float))))
    rk4_label, fast_label = SOLVERS[0][0], SOLVERS[1][0]
    t_rk4 = {w: times[(rk4_label, w, "")] for w in (1, cores)}
    speedup = t_rk4[1] / t_rk4[cores]
    warm2, cold2 = times[(fast_label, cores, "warm")], times[(fast_label, cores, "cold")]
    # the turbulent cases with the study's gust harmonics against the generator's defaults, side by side
    turbulent = cases_turbulence(args.quick)
    turbulent = turbulent[turbulent.turbulence_intensity.notna()].reset_index(drop=True)
    harmonics = {}
    for label, setting in (
        (
            "{n_harmonics} up to {max_frequency_hz:g} Hz (the study's)".format(**TURBULENCE_HARMONICS),
            TURBULENCE_HARMONICS,
        ),
        ("200 up to 2 Hz (the generator's defaults)", {"n_harmonics": 200, "max_frequency_hz": 2.0}),
    ):
        run = turbulent.assign(**setting)
        with tempfile.TemporaryDirectory() as cache:
            t0 = time.perf_counter()
            run_sweep(run, workers=1, cache_dir=cache, progress=False)
            harmonics[label] = time.perf_counter() - t0
        print(f"turbulent cases, {label}: {harmonics[label]:.1f} s on one worker")
    (_, t_study), (_, t_default) = harmonics.items()
    print(f"RK4 speed-up {speedup:.2f} on {cores} workers; radau5-adaptive jit {warm2:.1f} s warm, {cold2:.1f} s cold")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmark_sweep.md").write_text(
        "\n".join(
            [
                "# Benchmark: the chapter 6 and 7 matrix on the sweep engine",
                "",
                f"Generated by `python benchmarks/bench_sweep.py{' --quick' if args.quick else ''}`: "
                f"{len(cases)} distinct "
                "cases (wind speed, direction, turbulence over seeds, upgraded, every test of table 7.1; each a 70 s "
                "wind run and a steady-wind equilibrium), an empty result store each time, run with RK4 (the studies' "
                "integrator, at its default step) and with the compiled radau5-adaptive at its default tolerances "
                "(`jit`: its kernels compiled into an empty cache, then loaded from it).",
                "",
                "| solver | workers | compiled cache | wall time [s] | peak memory of a worker [MB] | processes |",
                "|---|---|---|---|---|---|",
                *[
                    f"| {label} | {w} | {c or '-'} | {t:.1f} | {peaks[label, w, c]:.0f} | {n_procs[label, w, c]} |"
                    for (label, w, c), t in times.items()
                ],
                "",
                "Peak memory of a worker: for each process that ran cases, the largest resident set it reached (Linux "
                "VmHWM, read by the sweep at the end of each case: `worker_peak_rss_mb`); the column gives the "
                "largest over the processes. With "
                "one worker the sweep runs the cases in the benchmark's own process, so that row's peak also holds "
                "what the benchmark ran before it; the rows on more workers are fresh worker processes.",
                "",
                f"RK4 speed-up {speedup:.2f} on {cores} workers. The two solvers agree on every case's position "
                f"indicators (avg, rms, peak of each *_m metric) to {agreement:.2g} m "
                f"(criterion {AGREEMENT_M:g} m: {'met' if agreement <= AGREEMENT_M else 'missed'}).",
                "",
                "Goals of issue 15 on two workers with the compiled radau5-adaptive:",
                "",
                "| goal | measured [s] | met |",
                "|---|---|---|",
                f"| under {GOAL_WARM_S:g} s with a warm compiled cache | {warm2:.1f} | {warm2 < GOAL_WARM_S} |",
                f"| under {GOAL_COLD_S:g} s with an empty compiled cache | {cold2:.1f} | {cold2 < GOAL_COLD_S} |",
                "",
                f"The {len(turbulent)} turbulent cases on one worker, side by side in the same run:",
                "",
                "| gust harmonics | wall time [s] |",
                "|---|---|",
                *[f"| {label} | {t:.1f} |" for label, t in harmonics.items()],
                "",
                f"The study's setting costs {t_study / t_default:.2f} of the defaults'.",
                "",
            ]
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
