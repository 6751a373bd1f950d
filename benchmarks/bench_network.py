"""Benchmark: the as-built network (issue 13's speed goals), side by side with the lumped preset in one process.

Prints, for ``upgraded`` (3 lumped chains) and ``upgraded_as_built`` (9 chains and 3 tiedown groups) at 5
elements per chain: the one-off build, the equilibrium solve after the build (median of repeats), and the 70 s
base case (10 m/s, ramped) with each integrator given, with the as-built to lumped ratio of each time.

    python benchmarks/bench_network.py
    python benchmarks/bench_network.py --integrators cvodes-bdf radau5 --repeats 20
"""

from __future__ import annotations

import argparse
import statistics
import time

from arecibo_casadi.config.presets import get_preset
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.model.assemble import system_for
from arecibo_casadi.model.wind import Ramp, SteadyWind, WindField
from arecibo_casadi.simulate import simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--integrators", nargs="+", default=["cvodes-bdf", "radau5", "rk4"])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--duration", type=float, default=70.0)
    args = ap.parse_args()
    wind = WindField(mean=SteadyWind(speed_m_s=10.0), ramp=Ramp())
    rows = {}
    for preset in ("upgraded", "upgraded_as_built"):
        cfg = get_preset(preset)
        t = time.perf_counter()
        system_for(cfg)
        eq = solve_equilibrium(cfg)
        build = time.perf_counter() - t
        times = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            eq = solve_equilibrium(cfg)
            times.append(time.perf_counter() - t)
        row = {"states": 2 * eq.q.size, "build_s": build, "equilibrium_ms": 1e3 * statistics.median(times)}
        for name in args.integrators:
            run = simulate(cfg, wind, args.duration, integrator=name, reference=eq)
            row[f"{name}_s"] = run.stats["wall_time_s"]
        rows[preset] = row
    keys = list(rows["upgraded"])
    print(f"{'':<20}" + "".join(f"{k:>16}" for k in keys))
    for preset, row in rows.items():
        print(f"{preset:<20}" + "".join(f"{row[k]:>16.4g}" for k in keys))
    ratio = {k: rows["upgraded_as_built"][k] / rows["upgraded"][k] for k in keys}
    print(f"{'as built / lumped':<20}" + "".join(f"{ratio[k]:>16.3g}" for k in keys))


if __name__ == "__main__":
    main()
