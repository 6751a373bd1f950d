"""Benchmark: the frequency-domain analysis of one wind case against the time-domain runs it stands for, and the
Monte Carlo's throughput on the sweep engine, side by side in one run (issue 27's goals).

- ``spectral_response`` of the base case (original, 10 m/s, intensity 0.1, 600 s extremes) after its graph is
  built (the first call, not timed), the median of ``--rounds`` calls, its steady-wind equilibrium included;
- one 600 s turbulent run of the same case (radau5-adaptive compiled, series gusts, from the steady-wind
  equilibrium), at the library's default tolerance and at the Monte Carlo's (``studies.monte_carlo.RTOL``,
  ``ATOL``), the medians of the same rounds, interleaved with the spectral calls;
- what the Monte Carlo's tolerance costs: seed 0's 600 s run of each preset at both tolerances against the same run
  at rtol 1e-9, over every metric (rms, maximum, history);
- ``--seeds`` Monte Carlo seeds of 600 s on the sweep engine with ``--workers`` processes and a fresh store, for the
  original and the as-built network, and first one seed per worker alone on a fresh store: 1000 seeds are projected
  as that sweep (what a sweep pays once: the pool, its imports, each worker's first builds) plus 1000 - workers
  further seeds at the difference of the two sweeps per seed (the goals: under 10 minutes on 2 workers at 5
  elements, issue 27; under 8, and as built under 30, issue 37); with ``--direct-seeds N`` the original's N-seed
  sweep is also run as a whole on a fresh store and its wall measured, and the original's 1000-seed goals are judged
  on that measurement scaled by 1000 / N (N = 1000: the goal's own run) in place of the projection. Each seed's run
  carries its linear twin (issue 37 item 3) and starts stationary; what every seed of a case shares (the gust
  spectrum's bins, the linearisation's modes) is computed once per worker.

The goals: the spectral analysis under 50 ms (issue 27; under 25 ms, issue 37) and at least 10,000 times faster than
the 600 s it describes.

    python benchmarks/bench_wind_statistics.py
    python benchmarks/bench_wind_statistics.py --rounds 5 --seeds 40 --out docs/results/benchmark_wind_statistics.md
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from arecibo_casadi.report.folders import write_report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=10, help="spectral calls and 600 s runs timed (default 10)")
    ap.add_argument("--seeds", type=int, default=20, help="Monte Carlo seeds timed (default 20)")
    ap.add_argument("--workers", type=int, default=2, help="sweep workers of the Monte Carlo (default 2)")
    ap.add_argument(
        "--direct-seeds",
        type=int,
        default=0,
        help="also run this many seeds of the original as one sweep and judge the 1000-seed goals on its measured "
        "wall scaled to 1000 (default 0: projected only; 1000 runs the goal itself, about 8-10 minutes)",
    )
    ap.add_argument("--out", default=None, help="also write the table as markdown to this file")
    args = ap.parse_args(argv)
    for name in ("rounds", "seeds", "workers"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be at least 1")
    if args.direct_seeds < 0 or 0 < args.direct_seeds <= args.workers:
        ap.error("--direct-seeds must be 0 (not run) or more than --workers")
    if args.seeds <= args.workers:
        ap.error("--seeds must be more than --workers (each further seed's cost is the difference of the sweeps)")
    if args.out is None:
        return _run(args)
    out = Path(args.out)
    return write_report(out.parent, out.stem, "benchmarks/bench_wind_statistics.py", argv, lambda: _run(args))


def _run(args) -> int:
    import pandas as pd

    import arecibo_casadi as ac
    from arecibo_casadi.model.wind import SteadyWind, Turbulence, WindField
    from arecibo_casadi.spectral import spectral_response
    from arecibo_casadi.sweep import run_sweep

    cfg, wind, duration = ac.original(), SteadyWind(speed_m_s=10.0), 600.0
    eq0 = ac.solve_equilibrium(cfg)
    static = ac.solve_equilibrium(cfg, wind, reference=eq0)
    turbulence = Turbulence(intensity=0.1)
    spectral_response(cfg, wind, turbulence, duration_s=duration)  # the build, not timed
    ac.simulate(cfg, WindField(mean=wind, ramp=None, turbulence=turbulence), 20.0, reference=eq0, x0=static.state)
    from arecibo_casadi.studies.monte_carlo import ATOL, RTOL

    spectral_s, run_s, loose_s = [], [], []
    for seed in range(args.rounds):
        t = time.perf_counter()
        spectral_response(cfg, wind, turbulence, duration_s=duration)
        spectral_s.append(time.perf_counter() - t)
        field = WindField(mean=wind, ramp=None, turbulence=Turbulence(intensity=0.1, seed=seed, synthesis="series"))
        t = time.perf_counter()
        ac.simulate(cfg, field, duration, reference=eq0, x0=static.state)
        run_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        ac.simulate(cfg, field, duration, reference=eq0, x0=static.state, rtol=RTOL, atol=ATOL)
        loose_s.append(time.perf_counter() - t)
    spec, run, loose = (statistics.median(x) for x in (spectral_s, run_s, loose_s))
    accuracy = _tolerance_rows(ac, WindField, Turbulence, wind, duration, RTOL, ATOL)

    from arecibo_casadi.studies.monte_carlo import cases_monte_carlo

    all_cases = cases_monte_carlo(False, seeds=args.seeds, spin_up_s=0.0)
    mc_wall, first_wall, failed = {}, {}, {}

    def sweep_wall(cases) -> tuple[float, int]:
        store = Path(tempfile.mkdtemp(prefix="arecibo-bench-mc-"))
        try:
            t = time.perf_counter()
            res = run_sweep(pd.DataFrame(cases), workers=args.workers, cache_dir=store, progress=False)
            return time.perf_counter() - t, int((res.error != "").sum())
        finally:
            shutil.rmtree(store, ignore_errors=True)

    for preset in ("original", "upgraded_as_built"):
        cases = all_cases[
            (all_cases.preset == preset) & (all_cases.wind_speed_m_s == 10.0) & (all_cases.turbulence_intensity == 0.1)
        ]
        # one seed per worker alone: what a sweep pays once (the pool, its imports, each worker's first builds)
        first_wall[preset], _ = sweep_wall(cases.iloc[: args.workers])
        mc_wall[preset], failed[preset] = sweep_wall(cases)
    # a 1000-seed sweep pays the fixed part once and each further seed its marginal cost, measured as the difference
    # of the two sweeps (scaling the whole wall by 1000 / seeds would count the fixed part 1000 / seeds times)
    marginal = {k: (mc_wall[k] - first_wall[k]) / (args.seeds - args.workers) for k in mc_wall}
    per_1000 = {k: first_wall[k] + (1000 - args.workers) * marginal[k] for k in mc_wall}
    scaled_1000 = {k: v * 1000.0 / args.seeds for k, v in mc_wall.items()}
    direct_wall = direct_failed = None
    if args.direct_seeds:
        # the sweep itself, not a projection: the fixed part paid once, each seed's cost as the sweep meets it
        direct = cases_monte_carlo(False, seeds=args.direct_seeds, spin_up_s=0.0)
        direct = direct[
            (direct.preset == "original") & (direct.wind_speed_m_s == 10.0) & (direct.turbulence_intensity == 0.1)
        ]
        direct_wall, direct_failed = sweep_wall(direct)
    # the original's 1000-seed figure the goals judge: measured where the direct sweep ran, else projected
    judged = per_1000["original"] if direct_wall is None else direct_wall * 1000.0 / args.direct_seeds
    rows = [
        ("spectral_response (one case, after the build)", spec, duration / spec),
        ("one 600 s turbulent run (radau5-adaptive, rtol 1e-6, atol 1e-8)", run, duration / run),
        (f"the same at the Monte Carlo's rtol {RTOL:g}, atol {ATOL:g}", loose, duration / loose),
        *[
            row
            for preset, w in mc_wall.items()
            for row in (
                (
                    f"Monte Carlo, {args.workers} seeds on {args.workers} workers ({preset})",
                    first_wall[preset],
                    args.workers * duration / first_wall[preset],
                ),
                (f"Monte Carlo, {args.seeds} seeds on {args.workers} workers ({preset})", w, args.seeds * duration / w),
                (
                    f"each further seed ({preset}; the difference of the two)",
                    marginal[preset],
                    duration / marginal[preset],
                ),
            )
        ],
        *(
            []
            if direct_wall is None
            else [
                (
                    f"Monte Carlo, {args.direct_seeds} seeds on {args.workers} workers (original; measured whole)",
                    direct_wall,
                    args.direct_seeds * duration / direct_wall,
                )
            ]
        ),
    ]
    head = (
        f"original (the Monte Carlo also as built), 10 m/s, intensity 0.1, 5 elements; {args.rounds} rounds, "
        f"interleaved; {os.cpu_count()} cores"
    )
    print(head)
    print(f"{'what':<52}{'wall_s':>10}{'sim_s/wall_s':>14}")
    for name, wall, rate in rows:
        print(f"{name:<52}{wall:>10.4f}{rate:>14.1f}")
    how = (
        f"{per_1000['original'] / 60:.1f} min projected: the {args.workers}-seed sweep plus "
        f"{1000 - args.workers} further seeds; {scaled_1000['original'] / 60:.1f} min by scaling the "
        f"{args.seeds}-seed sweep; {failed['original']} failed"
        if direct_wall is None
        else f"{judged / 60:.1f} min, the {args.direct_seeds}-seed sweep measured whole"
        + ("" if args.direct_seeds == 1000 else " and scaled to 1000")
        + f" ({direct_failed} failed); {per_1000['original'] / 60:.1f} min projected from {args.seeds} seeds"
    )
    goals = [
        ("spectral analysis under 50 ms (issue 27)", spec < 0.05, f"{1e3 * spec:.1f} ms"),
        ("spectral analysis under 25 ms (issue 37)", spec < 0.025, f"{1e3 * spec:.1f} ms"),
        ("spectral analysis 10,000 times faster than its 600 s", duration / spec >= 1e4, f"{duration / spec:.0f}"),
        (
            f"1000 seeds x 600 s on {args.workers} workers under 10 minutes (issue 27)",
            judged < 600.0,
            how,
        ),
        (
            "the same under 8 minutes (issue 37)",
            judged < 480.0,
            f"{judged / 60:.1f} min",
        ),
        (
            "the same as built under 30 minutes (issue 37)",
            per_1000["upgraded_as_built"] < 1800.0,
            f"{per_1000['upgraded_as_built'] / 60:.1f} min projected, {scaled_1000['upgraded_as_built'] / 60:.1f} "
            f"by scaling, {failed['upgraded_as_built']} failed",
        ),
    ]
    line = "; ".join(f"goal: {what}: {'met' if ok else 'missed'} ({shown})" for what, ok, shown in goals)
    print(line)
    print(f"the spectral analysis against one run: {run / spec:.0f} times faster")
    print("the tolerance's cost against rtol 1e-9 (seed 0): preset intensity rtol atol steps newton rejected rms max x")
    for r in accuracy:
        print(" ".join(f"{v:.3g}" if isinstance(v, float) else str(v) for v in r.values()))
    if args.out:
        md = [
            "# Benchmark: wind statistics, frequency domain against time domain",
            "",
            f"Generated by `python benchmarks/bench_wind_statistics.py --rounds {args.rounds} --seeds {args.seeds} "
            f"--workers {args.workers}"
            + (f" --direct-seeds {args.direct_seeds}" if args.direct_seeds else "")
            + f" --out {args.out}`. {head}. The spectral analysis includes its steady-wind "
            "equilibrium; the runs start from it (no spin-up) with series gusts; the Monte Carlo runs on a fresh "
            "store.",
            "",
            "| what | wall_s | simulated s per wall s |",
            "|---|---|---|",
            *[f"| {n} | {w:.4f} | {r:.1f} |" for n, w, r in rows],
            "",
            f"The spectral analysis is {run / spec:.0f} times faster than one 600 s run of the case. The Monte "
            f"Carlo runs at rtol {RTOL:g}, atol {ATOL:g} (studies/monte_carlo.py's RTOL, ATOL): {run / loose:.2f} "
            "times faster than the default. What the looser tolerance costs, against a run of the same seed (0) "
            "at rtol 1e-9, atol 1e-11 (10 m/s, both intensities), over every metric of the run (its standard "
            "deviation the scale):",
            "",
            "| preset | intensity | rtol | atol | steps | Newton iterations | rejected | max abs(rms / rms_ref - 1) | "
            "max abs(max - max_ref) / std | max abs(x - x_ref) / std |",
            "|---|---|---|---|---|---|---|---|---|---|",
            *[
                f"| {r['preset']} | {r['intensity']:g} | {r['rtol']:g} | {r['atol']:g} | {r['steps']} | {r['newton']} "
                f"| {r['rejected']} "
                f"| {r['rms']:.2e} | {r['max']:.2e} | {r['x']:.2e} |"
                for r in accuracy
            ],
            "",
            f"{line[0].upper() + line[1:]}.",
            "",
        ]
        Path(args.out).write_text("\n".join(md))
    return 0


def _tolerance_rows(ac, WindField, Turbulence, wind, duration, rtol, atol) -> list[dict]:
    """For each preset and intensity of the Monte Carlo at 10 m/s: a 600 s run of seed 0 at the default tolerance
    and at (rtol, atol), each against the same run at 1e-9: the rms, the maxima and the histories over every
    metric, relative to the reference's standard deviation (the rms relative to itself)."""
    import itertools

    import numpy as np

    out = []
    for preset, intensity in itertools.product(("original", "upgraded_as_built"), (0.1, 0.2)):
        field = WindField(mean=wind, ramp=None, turbulence=Turbulence(intensity=intensity, seed=0, synthesis="series"))
        cfg = ac.get_preset(preset)
        eq0 = ac.solve_equilibrium(cfg)
        x0 = ac.solve_equilibrium(cfg, wind, reference=eq0).state
        ref = ac.simulate(cfg, field, duration, reference=eq0, x0=x0, rtol=1e-9, atol=1e-11).frame
        names = [c for c in ref.columns if c != "time_s" and float(ref[c].std()) > 0]
        for tols in ((None, None), (rtol, atol)):
            sim = ac.simulate(cfg, field, duration, reference=eq0, x0=x0, rtol=tols[0], atol=tols[1])
            df, std = sim.frame, ref[names].std()
            out.append(
                {
                    "preset": preset,
                    "intensity": intensity,
                    "rtol": sim.stats["rtol"],
                    "atol": sim.stats["atol"],
                    "steps": sim.stats["n_steps"],
                    "newton": sim.stats["newton_iterations"],
                    "rejected": sim.stats["n_error_test_failures"],
                    "rms": float(np.max(np.abs(df[names].std() / std - 1.0))),
                    "max": float(np.max(np.abs(df[names].max() - ref[names].max()) / std)),
                    "x": float(((df[names] - ref[names]).abs().max() / std).max()),
                }
            )
    return out


if __name__ == "__main__":
    sys.exit(main())
