"""Benchmark: a 10,000-run sweep on a local Dask cluster, its throughput, and what carrying many runs per task
buys (issue 37 item 5), side by side in one run.

The cases: ``--cases`` short wind runs of the thesis's network (original, 5 elements, a steady wind from 5 to
15 m/s, 2 s each, the compiled radau5-adaptive), each with its steady-wind equilibrium, on a local Dask cluster of
``--workers`` processes (one thread each) and an empty result store:

* every case, tasks of the sweep's default batch (:func:`arecibo_casadi.sweep.batch_size`: about 16 per worker);
* the first ``--subset`` of them again on a fresh store, one case per task (the engine before batching), and the
  same subset batched, so that the ratio is measured on the same cases side by side.

    python benchmarks/bench_scale.py
    python benchmarks/bench_scale.py --cases 10000 --subset 2000 --out docs/results/benchmark_scale.md
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from arecibo_casadi.report.folders import write_report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=10_000, help="runs in the sweep (default 10,000)")
    ap.add_argument("--subset", type=int, default=2_000, help="runs timed one per task and batched (default 2,000)")
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes (default 2)")
    ap.add_argument("--out", default=None, help="also write the report as markdown to this file")
    args = ap.parse_args(argv)
    for name in ("cases", "subset", "workers"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be at least 1")
    if args.subset > args.cases:
        ap.error("--subset must be at most --cases")
    if args.out is None:
        return _run(args)
    out = Path(args.out)
    return write_report(out.parent, out.stem, "benchmarks/bench_scale.py", argv, lambda: _run(args))


def _cases(n: int):
    import numpy as np
    import pandas as pd

    return pd.DataFrame(
        {
            "preset": ["original"] * n,
            "wind_speed_m_s": np.round(np.linspace(5.0, 15.0, n), 6),
            "duration_s": [2.0] * n,
            "integrator": ["radau5-adaptive"] * n,
            "jit": [True] * n,
        }
    )


def _timed(cases, address: str, batch, workers: int) -> tuple[float, int, int]:
    """(wall s, failed cases, tasks) of one sweep on a fresh store."""
    from arecibo_casadi.sweep import batch_size, run_sweep

    store = Path(tempfile.mkdtemp(prefix="arecibo-bench-scale-"))
    try:
        t = time.perf_counter()
        res = run_sweep(cases, scheduler=address, cache_dir=store, progress=False, batch=batch)
        wall = time.perf_counter() - t
    finally:
        shutil.rmtree(store, ignore_errors=True)
    size = batch if batch is not None else batch_size(len(cases), workers)
    return wall, int((res.error != "").sum()), -(-len(cases) // size)


def _run(args) -> int:
    import os

    from dask.distributed import LocalCluster

    from arecibo_casadi.sweep import batch_size

    cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        address = cluster.scheduler_address
        everything = _cases(args.cases)
        subset = everything.iloc[: args.subset].reset_index(drop=True)
        _timed(_cases(2 * args.workers), address, 1, args.workers)  # the workers' imports and kernels, not timed
        rows = []
        wall, failed, tasks = _timed(everything, address, None, args.workers)
        rows.append(("every case, default batch", args.cases, tasks, wall, failed))
        wall1, failed1, tasks1 = _timed(subset, address, 1, args.workers)
        walln, failedn, tasksn = _timed(subset, address, None, args.workers)
        rows.append(("the subset, one case per task", args.subset, tasks1, wall1, failed1))
        rows.append(("the subset, default batch", args.subset, tasksn, walln, failedn))
    finally:
        cluster.close()
    head = (
        f"original, 5 elements, steady wind 5-15 m/s, 2 s runs (radau5-adaptive compiled) with their steady-wind "
        f"equilibria; a local Dask cluster of {args.workers} worker processes, one thread each; {os.cpu_count()} "
        f"cores; default batch {batch_size(args.cases, args.workers)} cases per task for {args.cases} cases"
    )
    print(head)
    print(f"{'sweep':<34}{'cases':>8}{'tasks':>8}{'wall_s':>10}{'runs/s':>10}{'failed':>8}")
    for name, n, tasks, w, f in rows:
        print(f"{name:<34}{n:>8}{tasks:>8}{w:>10.1f}{n / w:>10.1f}{f:>8}")
    ratio = wall1 / walln
    print(f"batched against one case per task on the same {args.subset} cases: {ratio:.2f} times the throughput")
    if args.out:
        md = [
            "# Benchmark: a 10,000-run sweep on a local Dask cluster",
            "",
            f"Generated by `python benchmarks/bench_scale.py --cases {args.cases} --subset {args.subset} --workers "
            f"{args.workers} --out {args.out}`. {head}. Each sweep on an empty result store; the workers warmed "
            "before the clock (imports, compiled kernels loaded).",
            "",
            "| sweep | cases | tasks | wall_s | runs per s | failed |",
            "|---|---|---|---|---|---|",
            *[f"| {name} | {n} | {tasks} | {w:.1f} | {n / w:.1f} | {f} |" for name, n, tasks, w, f in rows],
            "",
            f"Throughput of the default batch against one case per task, on the same {args.subset} cases side by "
            f"side: {ratio:.2f}. Issue 37's goal: a 10,000-run sweep on a local Dask cluster runs with its "
            f"throughput reported: {'met' if rows[0][4] == 0 and args.cases >= 10_000 else 'missed'} "
            f"({rows[0][1]} runs, {rows[0][4]} failed, {rows[0][1] / rows[0][3]:.1f} runs/s).",
            "",
        ]
        Path(args.out).write_text("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
