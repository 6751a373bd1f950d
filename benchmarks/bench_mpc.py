"""Benchmark: each decision of the jacks' MPC timed alone, apart from the simulation (issue 36 item 5).

One night of the operations study's scenario (as observed, tiedowns locked, the fitted dome, the source track and the
night's cooling) is run once under the MPC, ``--duration`` long, to collect every decision's inputs (time, what the
controller read, the strokes then). The prepared controller is then replayed: every decision in order (so that each
warm start is the previous decision's, as in the run), ``--rounds`` times, with each QP solver given, side by side
in one process, interleaved round by round:

* ``qpoases``: the MPC as the study runs it (its 15 knots over the night, `operations.LOOKAHEAD_KNOTS`; qpOASES,
  an active-set solver, through CasADi's conic interface);
* ``osqp``: the same QP on OSQP (eps 1e-9, polished), warm-started;
* ``osqp (eps 1e-5)``: the same at the tolerance MPC practice uses (the QP's answer is a stroke in micrometres);
* ``qpoases, 10 decisions ahead``: the shorter uniform horizon (10 knots) on qpOASES.

The replayed controllers are linearised once (the study's relinearises every 5 decisions: static solves, not the QP).

Each decision is timed twice: the QP solve alone (wall), and the whole decision (``decide``: the right-hand side
from the preview, the bounds, the solve; the preview's quasi-static states are cached per time, built on the first
round and not timed again). Median, 99th percentile and maximum over every decision of every round.

The anchors of the field, as issue 36 states them (not measured here): a QP of this size solves in 0.5-1 ms with
OSQP in production MPC code (osqp.org; Stellato et al., Math. Prog. Comp. 2020), and acados' SQP-RTI takes about
3 ms per iteration on nonlinear MPC (Verschueren et al., Math. Prog. Comp. 2022). The goals: median under 1 ms,
99th percentile under 5 ms, maximum under 10 ms.

    python benchmarks/bench_mpc.py
    python benchmarks/bench_mpc.py --duration 3600 --rounds 20 --out docs/results/benchmark_mpc.md
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from arecibo_casadi.report.folders import write_report

#: (label, solver, its options' changes, knots: None the uniform 10 decisions): the study's MPC first
SOLVERS = (
    ("qpoases", "qpoases", None, "study"),
    ("osqp", "osqp", None, "study"),
    ("osqp (eps 1e-5)", "osqp", {"eps_abs": 1e-5, "eps_rel": 1e-5, "polish": False}, "study"),
    ("qpoases, 10 decisions ahead", "qpoases", None, None),
)
#: the goals of issue 36 item 5, s
GOALS = {"median": 1e-3, "p99": 5e-3, "max": 10e-3}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=3600.0, help="the night's run collecting decisions, s")
    ap.add_argument("--rounds", type=int, default=20, help="replays of every decision per solver (default 20)")
    ap.add_argument("--out", default=None, help="also write the report as markdown to this file")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    if not args.duration >= 120.0:
        ap.error("--duration must be at least 120 s (two decisions)")
    if args.out is None:
        return _run(args)
    out = Path(args.out)
    return write_report(out.parent, out.stem, "benchmarks/bench_mpc.py", argv, lambda: _run(args))


class _Probe:
    """Keeps what the controller was prepared with and every decision's inputs."""

    def __init__(self):
        from arecibo_casadi.control.mpc import Mpc
        from arecibo_casadi.studies.operations import LOOKAHEAD_KNOTS, MPC_SOLVER

        self.mpc = Mpc(knots=LOOKAHEAD_KNOTS, solver=MPC_SOLVER)
        self.period_s = self.mpc.period_s
        self.calls = []

    def prepare(self, inputs, config, q0, setpoint_p):
        self.inputs, self.config, self.q0, self.setpoint_p = inputs, config, q0, setpoint_p
        self.mpc = self.mpc.prepare(inputs, config, q0, setpoint_p)
        return self

    def initial_strokes(self, inputs):
        return self.mpc.initial_strokes(inputs)

    def decide(self, t, seen, strokes, inputs):
        self.calls.append((t, dict(seen), np.array(strokes, dtype=float)))
        return self.mpc.decide(t, seen, strokes, inputs)


def _controller(probe: _Probe, solver: str, options, knots):
    """An MPC like the probe's (``knots`` "study": its knots; None: 10 decisions), on ``solver``, prepared for the
    same run."""
    from arecibo_casadi.control import mpc as mpc_module

    qp_options = {"osqp": options} if options else None
    knots = probe.mpc.knots if knots == "study" else None
    return mpc_module.Mpc(solver=solver, qp_options=qp_options, knots=knots).prepare(
        probe.inputs, probe.config, probe.q0, probe.setpoint_p
    )


def _um(gap_m: float) -> str:
    """A stroke difference in um, n/a where the rows solve different QPs."""
    return "n/a" if np.isnan(gap_m) else f"{1e6 * gap_m:.3g}"


def _quantiles(values) -> dict:
    v = np.asarray(values, dtype=float)
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)), "max": float(v.max())}


def _run(args) -> int:
    from arecibo_casadi.control.track import TemperatureRamp, source_track
    from arecibo_casadi.simulate import simulate
    from arecibo_casadi.studies.operations import COOLING_K, DECLINATION_DEG, scenario
    from arecibo_casadi.studies.record import fit_dome_mass

    mass = fit_dome_mass(scenario(0.0))
    cfg = scenario(mass)
    probe = _Probe()
    clock = time.perf_counter()
    run = simulate(
        cfg,
        duration_s=args.duration,
        output_step_s=10.0,
        track=source_track(DECLINATION_DEG, args.duration),
        temperature_ramp=TemperatureRamp(COOLING_K, 0.0, args.duration),
        controller=probe,
    )
    run_s = time.perf_counter() - clock
    decisions = run.extras["decisions"]
    controllers = {label: _controller(probe, *rest) for label, *rest in SOLVERS}
    same_qp = {label for label, *_, knots in SOLVERS if knots == "study"}
    qp = {label: [] for label in controllers}
    whole = {label: [] for label in controllers}
    moves = {label: [] for label in controllers}
    for r in range(args.rounds):
        for label, c in controllers.items():
            c._last = None  # each round from a cold start, then warm decision by decision as in the run
            for t, seen, strokes in probe.calls:
                clock = time.perf_counter()
                target = c.decide(t, seen, strokes, probe.inputs)
                elapsed = time.perf_counter() - clock
                if r > 0:  # the first round builds the preview's cache; it is not timed
                    qp[label].append(c.last_solve_s)
                    whole[label].append(elapsed)
                if r == args.rounds - 1:
                    moves[label].append(np.asarray(target, dtype=float))
    reference = np.array(moves[SOLVERS[0][0]])
    # the QPs' sizes, read from the controllers (strokes and slacks)
    sizes = {label: c._H.shape[0] for label, c in controllers.items()}
    study_knots = controllers[SOLVERS[0][0]].horizon
    rows = []
    for label in controllers:
        q, w = _quantiles(qp[label]), _quantiles(whole[label])
        # the strokes' difference is a check of one QP solved twice: n/a for another horizon
        gap = float(np.max(np.abs(np.array(moves[label]) - reference))) if label in same_qp else float("nan")
        rows.append((label, q, w, gap))
    head = (
        f"{len(probe.calls)} decisions of a {args.duration:g} s night (as_observed_2020, tiedowns locked, dome "
        f"{mass / 1e3:.1f} t, source track, {COOLING_K:.2f} K), replayed {args.rounds - 1} timed rounds each, "
        f"interleaved by round; the run itself took {run_s:.1f} s with {len(decisions)} decisions"
    )
    print(head)
    print(
        f"{'solver':<30}{'QP median ms':>13}{'p99':>8}{'max':>8}{'decide median':>15}{'p99':>8}{'max':>8}"
        f"{'strokes vs the study, um':>26}"
    )
    for label, q, w, gap in rows:
        print(
            f"{label:<30}{1e3 * q['median']:>13.3f}{1e3 * q['p99']:>8.3f}{1e3 * q['max']:>8.3f}"
            f"{1e3 * w['median']:>15.3f}{1e3 * w['p99']:>8.3f}{1e3 * w['max']:>8.3f}{1e6 * gap:>26.3g}"
        )
    base = rows[0][1]["median"]
    ratios = "; ".join(f"{label}: {q['median'] / base:.3g}" for label, q, _, _ in rows)
    goal_lines = []
    for label, _q, w, _ in rows:
        verdicts = ", ".join(
            f"{k} {1e3 * w[k]:.3g} ms against {1e3 * g:g} ({'met' if w[k] < g else 'missed'})" for k, g in GOALS.items()
        )
        goal_lines.append(f"- {label}, each whole decision: {verdicts}")
    print("median QP time / the study's qpoases, side by side: " + ratios)
    print("\n".join(goal_lines))
    if args.out:
        md = [
            "# Benchmark: the jacks' MPC, each decision timed alone",
            "",
            f"Generated by `python benchmarks/bench_mpc.py --duration {args.duration:g} --rounds {args.rounds} "
            f"--out {args.out}`. {head}. Machine: 2 shared cores; the times are wall clock of one process, the "
            "ratios between the solvers measured side by side in the same rounds.",
            "",
            "| solver | QP median ms | QP p99 ms | QP max ms | decision median ms | decision p99 ms | decision max ms "
            "| largest stroke difference from the study's, um |",
            "|---|---|---|---|---|---|---|---|",
            *[
                f"| {label} | {1e3 * q['median']:.3f} | {1e3 * q['p99']:.3f} | {1e3 * q['max']:.3f} | "
                f"{1e3 * w['median']:.3f} | {1e3 * w['p99']:.3f} | {1e3 * w['max']:.3f} | {_um(gap)} |"
                for label, q, w, gap in rows
            ],
            "",
            f"Median QP time against the study's solver (qpoases, its knots), side by side: {ratios}.",
            "",
            "The goals of issue 36 item 5 on each whole decision (median under 1 ms, 99th percentile under 5 ms, "
            "maximum under 10 ms):",
            "",
            *goal_lines,
            "",
            "The anchors of the field, as issue 36 states them and not measured here: OSQP solves a QP of this size "
            "in 0.5-1 ms in production MPC code (osqp.org; Stellato et al., Math. Prog. Comp. 2020); acados' SQP-RTI "
            "takes about 3 ms per iteration on nonlinear MPC (Verschueren et al., Math. Prog. Comp. 2022). The "
            f"decision here is the linear MPC of `arecibo_casadi/control/mpc.py` (3 strokes on {study_knots} knots "
            f"with a soft tiedown floor, one slack per corner: {sizes[SOLVERS[0][0]]} variables; 10 decisions ahead: "
            f"{sizes[SOLVERS[-1][0]]}); its preview of the schedule "
            "(quasi-static states along the track) is computed once per time and cached, outside these times.",
            "",
        ]
        Path(args.out).write_text("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
