"""Benchmark: the thesis's base case (original, 10 m/s at 0 deg, 70 s) with every integrator, in one process.

For each discretisation (elements per cable) it computes a reference (RK4 at
half its default step; its own error is estimated from the default-step run
by Richardson, RK4 being fourth order), then runs each integrator on a small
ladder of tolerances (adaptive) or steps (fixed) and keeps the cheapest
setting whose error in the platform position is at most ``--target`` (1e-6 m).
It prints, side by side: wall time, the ratio to real time (70 s), the ratio to
the best scipy method at the same accuracy, steps and RHS evaluations.

    python benchmarks/bench_simulate.py                   # 5, 10, 20, 40 elements
    python benchmarks/bench_simulate.py --elements 5 --out /tmp/bench

A compiled candidate (``jit``) is compiled, or loaded from the on-disk cache, by a one-second warm-up run before
it is timed: ``compile_s`` is that warm-up's build time (the graph, and the compile or the cache load), apart from
``wall_time_s``. The setting that meets the target is timed ``--repeat`` times (when one run takes under 5 s) and
the median kept. The goals of issue 15 are checked on ``radau5-adaptive jit=True`` and their verdicts computed;
the peak resident memory of a 70 s run at the largest discretisation is measured in a fresh process.

Writes ``docs/results/benchmark_simulate.md`` and ``.csv`` (or into ``--out``).
Timings on a shared machine are noisy: compare ratios measured in one run.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi import SteadyWind, original, solve_equilibrium
from arecibo_casadi.errors import IntegrationError
from arecibo_casadi.report.folders import write_report
from arecibo_casadi.report.tables import markdown_table
from arecibo_casadi.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
POSITION = ["cm_x_m", "cm_y_m", "cm_z_m"]
WIND = SteadyWind(speed_m_s=10.0, direction_deg=0.0)
DURATION = 70.0

#: (integrator, extra options, ladder of settings from cheap to expensive)
ADAPTIVE_LADDER = [(1e-4, 1e-7), (1e-5, 1e-8), (1e-6, 1e-9), (1e-7, 1e-10), (1e-8, 1e-11)]
CANDIDATES = [
    ("radau5-adaptive", {"jit": True}, "adaptive"),
    ("rk4", {"jit": True}, "fixed"),
    ("rk4", {}, "fixed"),
    ("radau5", {}, "fixed"),
    ("radau5", {"jit": True}, "fixed"),
    ("radau5-adaptive", {"jit": False}, "adaptive"),  # the Python loop (the default compiles)
    ("cvodes-bdf", {}, "adaptive"),
    ("cvodes-bdf", {"max_order": 2}, "adaptive"),
    ("cvodes-adams", {}, "adaptive"),
    ("idas", {}, "adaptive"),
    ("collocation", {}, "fixed"),
    ("assimulo-radau5", {}, "adaptive"),  # Hairer's RADAU5 (the assimulo extra; skipped without it)
    ("scipy-radau", {}, "adaptive"),
    ("scipy-bdf", {}, "adaptive"),
    ("scipy-lsoda", {}, "adaptive"),
    ("scipy-rk45", {}, "adaptive"),
    ("scipy-dop853", {}, "adaptive"),
]


def position_error(sim, ref) -> float:
    return float(np.abs(sim.frame[POSITION].to_numpy() - ref.frame[POSITION].to_numpy()).max())


def label(name, extra) -> str:
    parts = [name] + [f"{k}={v}" for k, v in extra.items()]
    return " ".join(parts)


#: only runs shorter than this are repeated (a slow run's noise is small against its time), s
REPEAT_UNDER_S = 5.0
#: the goals of issue 15 for the compiled radau5-adaptive (wall time, s, at 5 and 40 elements; speed-up on the best
#: scipy method at every discretisation; cost growing no faster than the elements)
GOAL_WALL_S = {5: 0.05, 40: 0.4}
GOAL_SPEEDUP = 10.0
GOAL_CANDIDATE = "radau5-adaptive jit=True"

# the peak is read as VmHWM of /proc/self/status: ru_maxrss after exec keeps the forking parent's peak (the first
# run of this benchmark reported the parent's 4.5 GB for both)
_PEAK_RSS = """
import json, sys
from arecibo_casadi import SteadyWind, original, simulate
from arecibo_casadi.infra.process import peak_rss_mb
cfg = original().replace(n_elements=int(sys.argv[1]))
before = peak_rss_mb()
sim = simulate(cfg, SteadyWind(speed_m_s=10.0), 70.0, integrator=sys.argv[2], jit=sys.argv[3] == "1")
print(json.dumps({"before_mb": before, "peak_mb": peak_rss_mb()}))
"""


def peak_memory(n: int, integrator: str, jit: bool) -> dict:
    """Peak resident memory (MB) of a fresh process running the 70 s base case, and before the run (its imports,
    the equilibrium and the built graph not yet: Linux VmHWM, outputs.peak_rss_mb)."""
    out = subprocess.run(
        [sys.executable, "-c", _PEAK_RSS, str(n), integrator, "1" if jit else "0"],
        capture_output=True,
        text=True,
        check=True,
    )
    mb = json.loads(out.stdout.strip().splitlines()[-1])
    return {"peak_mb": mb["peak_mb"], "imports_mb": mb["before_mb"]}


def run_candidate(config, eq, ref, name, extra, kind, target, budget_s, default_step, repeat=1):
    """Cheapest setting meeting ``target``; returns a row (or one saying why there is none)."""
    compile_s = np.nan
    if extra.get("jit"):
        warm = simulate(config, WIND, 1.0, integrator=name, reference=eq, **extra)
        compile_s = warm.stats["build_time_s"]
    if kind == "fixed":
        # the default step (RK4: 0.9 of its stability limit; collocation: 1/5 of the output step), then halvings
        base = {"rk4": default_step, "radau5": 0.1}.get(name, 0.02)
        ladder = [{"step_s": base / 2**i} for i in range(4)]
    else:
        ladder = [{"rtol": r, "atol": a} for r, a in ADAPTIVE_LADDER]
    last = None
    for setting in ladder:
        t0 = time.perf_counter()
        try:
            sim = simulate(config, WIND, DURATION, integrator=name, reference=eq, **extra, **setting)
        except IntegrationError as exc:
            last = {"note": f"failed: {str(exc)[:80]}"}
            continue
        total = time.perf_counter() - t0
        err = position_error(sim, ref)
        s = sim.stats
        last = {
            "setting": ", ".join(f"{k}={v:g}" for k, v in setting.items()),
            "error_m": err,
            "wall_time_s": s["wall_time_s"],
            "build_time_s": s["build_time_s"],
            "n_steps": s["n_steps"],
            "n_rhs_evals": s["n_rhs_evals"],
            "n_jac_evals": s["n_jac_evals"],
            "n_lin_setups": s["n_lin_setups"],
            "compile_s": compile_s,
            "note": "",
        }
        if err <= target:
            walls = [s["wall_time_s"]]
            for _ in range(repeat - 1 if s["wall_time_s"] < REPEAT_UNDER_S else 0):
                again = simulate(config, WIND, DURATION, integrator=name, reference=eq, **extra, **setting)
                walls.append(again.stats["wall_time_s"])
            last["wall_time_s"] = statistics.median(walls)
            last["wall_spread"] = (max(walls) - min(walls)) / statistics.median(walls) if repeat > 1 else 0.0
            return last
        if total > budget_s:
            last["note"] = f"stopped: {total:.0f} s per run, over the budget {budget_s:g} s, before reaching the target"
            return last
    last = last or {}
    last["note"] = last.get("note") or "target not reached on the ladder"
    return last


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elements", type=int, nargs="+", default=[5, 10, 20, 40])
    ap.add_argument("--target", type=float, default=1e-6, help="error bound in the platform position, m")
    ap.add_argument("--budget", type=float, default=60.0, help="stop climbing a ladder once a run takes this long, s")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results")
    ap.add_argument("--only", metavar="A,B", help="only these integrators (comma-separated names; own report file)")
    ap.add_argument("--repeat", type=int, default=3, help="timings of the setting that meets the target (median)")
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory runs")
    args = ap.parse_args(argv)
    return write_report(args.out, _stem(args), "benchmarks/bench_simulate.py", argv, lambda: _run(args))


def _only(args) -> set[str] | None:
    return None if args.only is None else set(args.only.split(","))


def _stem(args) -> str:
    """The report's file stem (and its name for `arecibo study status`): its own with --only."""
    only = _only(args)
    return "benchmark_simulate" + ("" if only is None else "_" + "_".join(sorted(only)))


def _run(args) -> int:
    """The run and its report (inside main's ReportFolder)."""
    only = _only(args)
    candidates = [c for c in CANDIDATES if only is None or c[0] in only]
    if importlib.util.find_spec("assimulo") is None:
        candidates = [c for c in candidates if c[0] != "assimulo-radau5"]
    stem = _stem(args)
    rows = []
    too_slow: dict[str, float] = {}  # integrator -> seconds of its best run at a coarser discretisation
    rhs_us: dict[int, float] = {}  # elements -> microseconds of one compiled right-hand side
    for n in args.elements:
        config = original().replace(n_elements=n)
        eq = solve_equilibrium(config)
        t0 = time.perf_counter()
        coarse = simulate(config, WIND, DURATION, integrator="rk4", jit=True, reference=eq)
        h = coarse.stats["step_s"]
        ref = simulate(config, WIND, DURATION, integrator="rk4", jit=True, step_s=h / 2, reference=eq)
        ref_error = position_error(coarse, ref) / 15.0  # Richardson for a fourth-order method
        elapsed = time.perf_counter() - t0
        print(f"N={n}: reference RK4 h={h / 2:.3g} s (estimated error {ref_error:.1e} m) in {elapsed:.1f} s")
        for name, extra, kind in candidates:
            if name == "collocation" and n > 5:
                continue  # 30 s per run already at 5 elements (see the report)
            row = {"n_elements": n, "integrator": label(name, extra)}
            if label(name, extra) in too_slow:
                # its cost grows with the elements: it would take minutes here
                row["note"] = f"skipped: {too_slow[label(name, extra)]:.0f} s at a coarser discretisation"
                rows.append(row)
                print(f"  {row['integrator']:<28} {row['note']}")
                continue
            row.update(run_candidate(config, eq, ref, name, extra, kind, args.target, args.budget, h, args.repeat))
            if label(name, extra) == GOAL_CANDIDATE:
                # the floor: one right-hand side's instructions (CasADi's count), the time per evaluation seen
                row["rhs_instructions"] = build_rhs_instructions(config)
                row["us_per_rhs_eval"] = 1e6 * row.get("wall_time_s", np.nan) / max(row.get("n_rhs_evals", 1), 1)
                rhs_us[n] = compiled_rhs_us(config, eq)
            if row.get("wall_time_s", 0) > args.budget:
                too_slow[label(name, extra)] = row["wall_time_s"]
            row["reference_error_m"] = ref_error
            rows.append(row)
            print(
                f"  {row['integrator']:<28} {row.get('setting', ''):<24} err {row.get('error_m', np.nan):.2e} "
                f"wall {row.get('wall_time_s', np.nan):8.3f} s  steps {row.get('n_steps', 0):>8}  "
                f"rhs {row.get('n_rhs_evals', 0):>9}  {row.get('note', '')}",
                flush=True,
            )
    df = pd.DataFrame(rows)
    df["realtime_ratio"] = df["wall_time_s"] / DURATION
    ok = df["error_m"] <= args.target
    scipy_best = df[ok & df.integrator.str.startswith("scipy")].groupby("n_elements")["wall_time_s"].min()
    df["speedup_vs_best_scipy"] = df.apply(
        lambda r: scipy_best.get(r.n_elements, np.nan) / r.wall_time_s if r.error_m <= args.target else np.nan, axis=1
    )
    goals = goal_rows(df, args.target)
    memory = []
    if not args.no_memory and (only is None or "radau5-adaptive" in only):
        n_max = max(args.elements)
        for name, jit in (("radau5-adaptive", True), ("scipy-radau", False)):
            memory.append({"n_elements": n_max, "integrator": label(name, {"jit": True} if jit else {})})
            memory[-1].update(peak_memory(n_max, name, jit))
            print(f"  memory {memory[-1]}")
    args.out.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out / f"{stem}.csv", index=False)
    cols = [
        "n_elements",
        "integrator",
        "setting",
        "error_m",
        "wall_time_s",
        "realtime_ratio",
        "speedup_vs_best_scipy",
        "n_steps",
        "n_rhs_evals",
        "n_lin_setups",
        "build_time_s",
        "compile_s",
        "note",
    ]
    cols = [c for c in cols if c in df.columns]
    text = [
        "# Benchmark: the base case with every integrator",
        "",
        "Generated by `python benchmarks/bench_simulate.py"
        + (f" --elements {' '.join(map(str, args.elements))}" if args.elements != [5, 10, 20, 40] else "")
        + (f" --only {args.only}" if args.only else "")
        + "`. Original, 10 m/s toward 0 deg (ramped 0.1-1.1 s), 70 s, outputs every 0.1 s, from the zero-wind "
        f"equilibrium. For each integrator the cheapest setting on its ladder whose error in the platform position "
        f"(max over the run and over x, y, z) is at most {args.target:g} m; `wall_time_s` is the integration alone, "
        "`build_time_s` the one-off graph/integrator build (and the C compilation with jit). The reference is RK4 at "
        "half its default step; `reference_error_m` in the CSV is its Richardson estimate. "
        f"`wall_time_s` of the setting that met the target is the median of {args.repeat} runs (one above "
        f"{REPEAT_UNDER_S:g} s); `compile_s` is the "
        "build time of a jit candidate's one-second warm-up (the graph, and the compile or the load from the on-disk "
        "cache), kept out of `wall_time_s`.",
        "",
        markdown_table(df[cols].astype(object).where(df[cols].notna(), ""), ".3g"),
        "",
    ]
    if not goals.empty:
        text += [
            f"## Goals of issue 15, checked on `{GOAL_CANDIDATE}`",
            "",
            "Each verdict is computed from the table above (this run, this machine).",
            "",
            markdown_table(goals, ".3g"),
            "",
        ]
    floor = floor_rows(df, args.target, rhs_us) if "rhs_instructions" in df.columns else pd.DataFrame()
    if not floor.empty:
        text += [
            "## The floor",
            "",
            "What the right-hand sides alone would cost. `rhs_instructions`: one right-hand side's CasADi "
            "instruction count (about its floating-point operations). `us_per_compiled_rhs`: one evaluation "
            f"compiled at the kernel's -O1, the fastest of 7 calls of {FLOOR_BATCH} evaluations each. "
            "`fewest_steps`: the fewest steps any integrator of the table took within the target (`taken_by`). "
            "`floor_s` = fewest_steps x the candidate's right-hand sides per step x us_per_compiled_rhs: the time "
            f"of those evaluations alone, without Newton's solves, factorisations and Jacobians. "
            f"`candidate_over_floor`: `{GOAL_CANDIDATE}`'s wall time over that floor; "
            "`candidate_us_per_rhs_eval`: its wall time per right-hand side, everything included.",
            "",
            markdown_table(floor, ".3g"),
            "",
        ]
    if memory:
        text += [
            "## Peak memory",
            "",
            "Peak resident set (Linux VmHWM) of a fresh process running the 70 s base case, and of the same "
            "process before the run (Python, CasADi, numpy, scipy imported).",
            "",
            markdown_table(pd.DataFrame(memory), ".3g"),
            "",
        ]
    (args.out / f"{stem}.md").write_text("\n".join(text))
    print(f"wrote {args.out / f'{stem}.md'}")
    return 0


def build_rhs_instructions(config) -> int:
    from arecibo_casadi.model.assemble import structure_of
    from arecibo_casadi.simulate.problem import ProblemShape, build_problem

    return int(build_problem(ProblemShape(structure_of(config), 0)).ode.n_instructions())


#: one compiled right-hand side is timed over this many evaluations in one call (no Python between them)
FLOOR_BATCH = 2000


def compiled_rhs_us(config, eq) -> float:
    """Microseconds of one right-hand side compiled at the kernel's -O1, at the equilibrium under the benchmark's
    wind: the fastest of 7 calls of a serial map over FLOOR_BATCH copies. The kernel hides the generated helpers
    (-fvisibility=hidden) so that they are called directly; that would hide this library's entry points from
    casadi.external too, so here -fno-semantic-interposition lets the compiler call them directly instead."""
    import casadi as ca

    from arecibo_casadi.equilibrium import model_parameters
    from arecibo_casadi.infra.jit import compiled_function
    from arecibo_casadi.model.assemble import structure_of
    from arecibo_casadi.model.wind import Ramp, WindField
    from arecibo_casadi.simulate.problem import ProblemShape, build_problem

    prob = build_problem(ProblemShape(structure_of(config), 0))
    field = WindField(mean=WIND, ramp=Ramp())
    P = prob.parameters(eq.state, 0.0, field.parameters(), model_parameters(config))
    rhs = ca.Function("rhs_floor", [prob.z, prob.t, prob.P], [prob.ode_expr])
    f = compiled_function(rhs, "-O1", "-fno-semantic-interposition")
    batch = f.map(FLOOR_BATCH, "serial")
    # inputs converted to DM once, so the timed calls hold the evaluations only
    z = ca.DM(np.zeros((prob.nx, FLOOR_BATCH)))
    t = ca.DM(np.linspace(0.0, 5.0, FLOOR_BATCH)[None, :])  # through the ramp and after it
    Pm = ca.DM(np.repeat(np.asarray(P, float).reshape(-1, 1), FLOOR_BATCH, axis=1))
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        batch(z, t, Pm)
        times.append(time.perf_counter() - t0)
    return 1e6 * min(times) / FLOOR_BATCH  # a floor: the fastest of the calls


def floor_rows(df: pd.DataFrame, target: float, rhs_us: dict) -> pd.DataFrame:
    """Per discretisation: the fewest steps any integrator took within ``target``, the candidate's right-hand sides
    per step, and the time those evaluations alone would take with one compiled evaluation's cost."""
    rows = []
    ok = df[(df.error_m <= target) & df.n_steps.notna()]
    for n, us in rhs_us.items():
        at_n = ok[ok.n_elements == n]
        cand = at_n[at_n.integrator == GOAL_CANDIDATE]
        if at_n.empty or cand.empty:
            continue
        fewest = at_n.loc[at_n.n_steps.idxmin()]
        c = cand.iloc[0]
        per_step = c.n_rhs_evals / c.n_steps
        floor_s = fewest.n_steps * per_step * us * 1e-6
        rows.append(
            {
                "n_elements": n,
                "rhs_instructions": c.rhs_instructions,
                "us_per_compiled_rhs": us,
                "fewest_steps": int(fewest.n_steps),
                "taken_by": f"{fewest.integrator} {fewest.setting}",
                "candidate_rhs_per_step": per_step,
                "floor_s": floor_s,
                "candidate_wall_s": c.wall_time_s,
                "candidate_over_floor": c.wall_time_s / floor_s,
                "candidate_us_per_rhs_eval": c.us_per_rhs_eval,
            }
        )
    return pd.DataFrame(rows)


def goal_rows(df: pd.DataFrame, target: float) -> pd.DataFrame:
    """The goals of issue 15 with a computed verdict each (criterion stated in the row)."""
    ours = df[df.integrator == GOAL_CANDIDATE].set_index("n_elements")
    if ours.empty:
        return pd.DataFrame()
    rows = []
    for n, limit in GOAL_WALL_S.items():
        if n in ours.index:
            wall = float(ours.loc[n, "wall_time_s"])
            ok = bool(ours.loc[n, "error_m"] <= target and wall < limit)
            rows.append({"goal": f"{n} elements under {limit:g} s", "measured": f"{wall:.3g} s", "met": ok})
    for n, r in ours.iterrows():
        sp = r.get("speedup_vs_best_scipy", np.nan)
        rows.append(
            {
                "goal": f"{GOAL_SPEEDUP:g}x the best scipy method at {n} elements",
                "measured": f"{sp:.3g}x",
                "met": bool(np.isfinite(sp) and sp >= GOAL_SPEEDUP),
            }
        )
    if len(ours) >= 2:
        n_lo, n_hi = min(ours.index), max(ours.index)
        growth = float(ours.loc[n_hi, "wall_time_s"] / ours.loc[n_lo, "wall_time_s"])
        rows.append(
            {
                "goal": f"cost from {n_lo} to {n_hi} elements growing no faster than the elements ({n_hi / n_lo:g}x)",
                "measured": f"{growth:.3g}x",
                "met": bool(growth <= n_hi / n_lo),
            }
        )
    return pd.DataFrame(rows)


if __name__ == "__main__":
    sys.exit(main())
