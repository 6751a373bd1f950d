"""Benchmark: how long a whole ``arecibo`` process takes, cold and warm function cache, side by side in one run.

Each round runs, interleaved (so the machine's load falls on all of them alike), as separate processes:

- ``python -c pass``: the interpreter alone;
- ``python -c "import casadi"``: the floor any CasADi command pays;
- ``arecibo equilibrium`` with a fresh, empty function cache (every graph built);
- ``arecibo equilibrium`` with a warm function cache (graphs read back, :mod:`arecibo_casadi.infra.fncache`);
- ``arecibo equilibrium`` with the cache off (``ARECIBO_FUNCTION_CACHE=off``);
- ``arecibo simulate --wind-speed 10`` (the base case with the default integrator, its compiled loop in the
  cache) with the warm function cache;
- the warm ``arecibo equilibrium`` and the warm run again with Python's bytecode cached (in a temporary
  ``PYTHONPYCACHEPREFIX``, never the working tree): where ``PYTHONDONTWRITEBYTECODE`` is set, as on the machines
  these reports were made on, a process reads the bytecode it finds but writes none, so in a fresh clone every
  process compiles the package's sources (0.05-0.1 s for ``equilibrium``, 0.1-0.3 s for a run, by the load); pip
  writes an installed package's bytecode.

It prints the median and the fastest wall time of each over the rounds, and each one's ratio to the warm run.
The goals of issue 24, on the 2-core machine: the warm ``arecibo equilibrium`` under 0.35 s and the warm base case
under 0.5 s as whole processes (issue 17's goal for the equilibrium was 0.4 s); issue 34's: the equilibrium under
0.3 s and the base case under 0.5 s where every process compiles its sources (the rows without bytecode).

    python benchmarks/bench_startup.py
    python benchmarks/bench_startup.py --rounds 5 --command "equilibrium --elements 40"
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from arecibo_casadi.report.folders import write_report


def _time(cmd: list[str], env: dict) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--command", default="equilibrium", help="the arecibo command line to time (one string)")
    ap.add_argument(
        "--run", default="simulate --wind-speed 10", help="the run timed with the warm cache too (one string)"
    )
    ap.add_argument("--out", default=None, help="also write the table as markdown to this file")
    args = ap.parse_args(argv)
    if args.out is None:
        return _run(args)
    out = Path(args.out)
    # through a ReportFolder: the folder's lock and a manifest for `arecibo study status`
    return write_report(out.parent, out.stem, "benchmarks/bench_startup.py", argv, lambda: _run(args))


def _run(args) -> int:
    """The timings, printed, and with --out the report."""
    command = [sys.executable, "-m", "arecibo_casadi", *shlex.split(args.command)]
    root = Path(tempfile.mkdtemp(prefix="arecibo-startup-"))
    try:
        warm_dir = root / "warm"
        base = dict(os.environ)
        warm = dict(base, ARECIBO_FUNCTION_CACHE_DIR=str(warm_dir), ARECIBO_FUNCTION_CACHE="on")
        off = dict(base, ARECIBO_FUNCTION_CACHE="off")
        run_command = [sys.executable, "-m", "arecibo_casadi", *shlex.split(args.run)]
        bytecode = {k: v for k, v in warm.items() if k != "PYTHONDONTWRITEBYTECODE"}
        bytecode["PYTHONPYCACHEPREFIX"] = str(root / "pycache")
        _time(command, warm)  # fill the warm cache
        _time(run_command, warm)  # and the compiled loop of the run (kept in the user's jit cache)
        _time(command, bytecode)  # and the bytecode
        _time(run_command, bytecode)
        cases = {
            "python -c pass": ([sys.executable, "-c", "pass"], lambda i: base),
            "import casadi": ([sys.executable, "-c", "import casadi"], lambda i: base),
            "cold cache": (
                command,
                lambda i: dict(base, ARECIBO_FUNCTION_CACHE_DIR=str(root / f"cold{i}"), ARECIBO_FUNCTION_CACHE="on"),
            ),
            "warm cache": (command, lambda i: warm),
            "cache off": (command, lambda i: off),
            "warm run": (run_command, lambda i: warm),
            "warm cache, bytecode": (command, lambda i: bytecode),
            "warm run, bytecode": (run_command, lambda i: bytecode),
        }
        times = {name: [] for name in cases}
        for i in range(args.rounds):
            for name, (cmd, env) in cases.items():
                times[name].append(_time(cmd, env(i)))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    warm_median = statistics.median(times["warm cache"])
    no_bytecode = "set" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "unset"
    head = (
        f"command: arecibo {' '.join(command[3:])}; run: arecibo {args.run}; {args.rounds} rounds, interleaved; "
        f"{os.cpu_count()} cores; PYTHONDONTWRITEBYTECODE {no_bytecode}"
    )
    print(head)
    print(f"{'process':<22}{'median_s':>10}{'fastest_s':>10}{'/ warm':>8}")
    rows = []
    for name, t in times.items():
        med = statistics.median(t)
        rows.append((name, med, min(t), med / warm_median))
        print(f"{name:<22}{med:>10.3f}{min(t):>10.3f}{med / warm_median:>8.2f}")
    python_median = statistics.median(times["python -c pass"])
    med = {name: statistics.median(t) for name, t in times.items()}
    goals = [
        (f"arecibo {args.command}", med["warm cache"], 0.35),
        (f"arecibo {args.command} (issue 34)", med["warm cache"], 0.3),
        (f"arecibo {args.run}", med["warm run"], 0.5),
        (f"arecibo {args.command}, bytecode cached,", med["warm cache, bytecode"], 0.35),
        (f"arecibo {args.run}, bytecode cached,", med["warm run, bytecode"], 0.5),
    ]
    line = "; ".join(
        f"goal: warm {what} under {goal} s: {'met' if t < goal else 'missed'} ({t:.3f} s, {t / python_median:.1f} "
        "times `python -c pass`)"
        for what, t, goal in goals
    )
    print(line)
    if args.out:
        command_flag = f" --command {args.command!r}" if args.command != "equilibrium" else ""
        if args.run != "simulate --wind-speed 10":
            command_flag += f" --run {args.run!r}"
        md = [
            "# Benchmark: start-up of a whole `arecibo` process",
            "",
            f"Generated by `python benchmarks/bench_startup.py{command_flag} --rounds {args.rounds} --out {args.out}`. "
            f"{head}. Each process is timed from outside "
            f"(`subprocess.run`), the {len(rows)} kinds interleaved in every round; the bytecode rows with Python's "
            "bytecode cached in a temporary `PYTHONPYCACHEPREFIX` (without it, where `PYTHONDONTWRITEBYTECODE` is "
            "set, every process compiles the package's sources).",
            "",
            "| process | median_s | fastest_s | median / warm |",
            "|---|---|---|---|",
            *[f"| {n} | {m:.3f} | {f:.3f} | {r:.2f} |" for n, m, f, r in rows],
            "",
            f"{line.capitalize()}.",
            "",
        ]
        Path(args.out).write_text("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
