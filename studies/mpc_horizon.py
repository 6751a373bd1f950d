"""Does the MPC's gap to the bound close with its horizon? (issue 36 item 2: what the gap comes from)

    python studies/mpc_horizon.py [--out docs/results] [--horizons 10 40 80 160]   # minutes; writes mpc_horizon.md

The operations study's calm night (`arecibo_casadi.studies.operations`: as observed in 2020, tiedowns locked, the
dome of its fit, the source track and the evening's cooling) under the study's MPC (relinearised every 5 decisions)
at several horizons, each against the bound of the MPC's own objective (`control.bound`: every stroke of the night
chosen at once with the whole night known, its tiedown floor hard). The horizons' QPs are solved by qpOASES, as the
operations study's are (OSQP gives the same strokes, docs/results/benchmark_mpc.md; at 160 decisions its solves take
seconds each). Beside the uniform horizons (a knot at every decision), the study's own MPC: 160 decisions ahead on
15 knots (`control.mpc.NIGHT_KNOTS`), the same look-ahead in a QP a tenth the size. The criterion is issue 36's: the MPC within 20 % of the bound's focus rms.
A horizon of the whole night (160 decisions of 60 s) knows what the bound knows; what is left then is the MPC's
receding use of it (only the first move is applied) and its linearisation between relinearisations.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

TOLERANCE = 0.20


class Replay:
    """A controller (the registry's contract) that plays a schedule of strokes: at the decision at grid time k it
    sends the jacks to the strokes of time k + 1 (they get there within the step: the bound keeps the jacks' rate),
    set up at the strokes of time 0."""

    def __init__(self, strokes_m: np.ndarray, period_s: float):
        self.strokes, self.period_s = np.asarray(strokes_m), period_s

    def prepare(self, inputs, config, q0, setpoint_p):
        return self

    def initial_strokes(self, inputs):
        return self.strokes[0]

    def decide(self, t, seen, strokes, inputs):
        k = min(int(round(t / self.period_s)) + 1, len(self.strokes) - 1)
        return self.strokes[k]


def compute(horizons: list[int]) -> dict:
    from arecibo_casadi.control.mpc import Mpc
    from arecibo_casadi.control.track import TemperatureRamp, source_track
    from arecibo_casadi.equilibrium import solve_equilibrium
    from arecibo_casadi.model.wind import SteadyWind
    from arecibo_casadi.simulate import simulate
    from arecibo_casadi.studies import operations as op

    t0 = time.perf_counter()
    calibration = op.calibrate_dome()
    cfg = op.scenario(float(calibration["value_kg"].iloc[0]))
    track = source_track(op.DECLINATION_DEG, op.NIGHT_S)
    ramp = TemperatureRamp(op.COOLING_K, 0.0, op.NIGHT_S)
    set_eq = solve_equilibrium(cfg)
    setpoint = {"focus_error_m": set_eq.focus_error_m, "height_cm_z_m": float(set_eq.cm_position_m[2])}
    bound = op.bound_rows(cfg, op.NIGHT_S)
    b = bound[(bound.objective == "mpc") & (bound.jacks == "as assumed")].iloc[0]
    from arecibo_casadi.control.bound import jack_bound, night_schedule
    from arecibo_casadi.control.jacks import Jacks

    sched = night_schedule(cfg, track, ramp, op.NIGHT_S, op.BOUND_STEP_S)
    replay = Replay(jack_bound(sched, Jacks(), "mpc").strokes_m, op.BOUND_STEP_S)
    rows = []
    from arecibo_casadi.control.mpc import NIGHT_KNOTS

    for n in [*horizons, "knots", "replay"]:
        if n == "replay":
            ctl = replay
        elif n == "knots":
            ctl = Mpc(knots=NIGHT_KNOTS, relinearise_every=op.RELINEARISE_EVERY, solver="qpoases")
        else:
            ctl = Mpc(horizon=n, relinearise_every=op.RELINEARISE_EVERY, solver="qpoases")
        label = {"replay": "the bound's strokes replayed", "knots": f"MPC, {len(NIGHT_KNOTS)} knots (the study's)"}
        clock = time.perf_counter()
        run = simulate(
            cfg,
            SteadyWind(speed_m_s=0.0),
            op.NIGHT_S,
            output_step_s=op.OUTPUT_STEP_S,
            track=track,
            temperature_ramp=ramp,
            controller=ctl,
        )
        row, _ = op._night_row(run, setpoint, time.perf_counter() - clock)
        rows.append(
            {
                "controller": label.get(n, f"MPC, horizon {n}"),
                "horizon_min": op.NIGHT_S / 60.0 if n == "replay" else ctl.offsets[-1] * ctl.period_s / 60.0,
                "objective": row["objective"],
                "objective_bound": float(b.objective_value),
                "focus_rms_mm": row["focus_rms_mm"],
                "focus_bound_mm": float(b.focus_rms_mm),
                "focus_gap_mm": row["focus_rms_mm"] - float(b.focus_rms_mm),
                "tilt_rms_arcsec": row["tilt_rms_arcsec"],
                "tilt_bound_arcsec": float(b.tilt_rms_arcsec),
                "min_tiedown_kips": row["min_tiedown_kips"],
                "median_solve_cpu_ms": row["median_solve_cpu_ms"] if n != "replay" else np.nan,
                "max_solve_cpu_ms": row["max_solve_cpu_ms"] if n != "replay" else np.nan,
                "within_20pct_of_the_bound": "yes"
                if row["focus_rms_mm"] <= (1 + TOLERANCE) * float(b.focus_rms_mm)
                else "no",
                "wall_s": row["wall_s"],
            }
        )
    return {
        "table": pd.DataFrame(rows),
        "mass_kg": float(calibration["value_kg"].iloc[0]),
        "wall_s": time.perf_counter() - t0,
    }


def _floor_words(lowest_kips: float, floor_kips: float) -> str:
    if lowest_kips >= floor_kips:
        return "above it"
    return (
        f"below it by {floor_kips - lowest_kips:.2g} kips: the bound holds its floor on its static model linear in the "
        "strokes; the run's dynamics and the linearisation's error take it below"
    )


def present(res: dict, out: Path) -> Path:
    from arecibo_casadi.control.jacks import KIP_N, Jacks
    from arecibo_casadi.report.tables import markdown_table

    floor_kips = Jacks().min_tension_n / KIP_N  # a corner's floor, the bound's and the MPC's
    t = res["table"]
    t.to_csv(out / "mpc_horizon.csv", index=False)
    mpc = t[t.controller.str.startswith("MPC, horizon")]
    first, last = mpc.iloc[0], mpc.iloc[-1]
    replay = t[t.controller == "the bound's strokes replayed"].iloc[0]
    knots = t[t.controller.str.contains("knots")].iloc[0]
    closed = (first.focus_gap_mm - last.focus_gap_mm) / first.focus_gap_mm if first.focus_gap_mm else np.nan
    lines = [
        "# The MPC's gap to the bound against its horizon (issue 36 item 2)",
        "",
        "Method: the script's docstring (`studies/mpc_horizon.py`). The dome of the operations "
        f"study's fit ({res['mass_kg'] / 1e3:.1f} t, a calibration); the calm night.",
        "",
        markdown_table(t, ".4g"),
        "",
        f"From a horizon of {first.horizon_min:g} to {last.horizon_min:g} min the focus gap goes from "
        f"{first.focus_gap_mm:.3g} to {last.focus_gap_mm:.3g} mm ({100 * closed:.0f} % of it closed); the MPC is "
        f"within {100 * TOLERANCE:g} % of the bound's focus rms at "
        f"{int((mpc.within_20pct_of_the_bound == 'yes').sum())} of {len(mpc)} horizons. The median QP solve at the "
        f"longest horizon: {last.median_solve_cpu_ms:.3g} ms (CPU, qpOASES).",
        "",
        f"The study's MPC, {knots.horizon_min:g} min ahead on knots: {knots.focus_rms_mm:.3g} mm of focus rms "
        f"against the longest uniform horizon's {last.focus_rms_mm:.3g} mm and the bound's "
        f"{knots.focus_bound_mm:.3g} mm (within {100 * TOLERANCE:g} %: {knots.within_20pct_of_the_bound}), its median "
        f"QP solve {knots.median_solve_cpu_ms:.3g} ms against {last.median_solve_cpu_ms:.3g} ms.",
        "",
        "The bound's own strokes replayed in the run (the dynamic model, sampled every second, as every controller "
        f"is measured) give a focus rms of {replay.focus_rms_mm:.3g} mm against the {replay.focus_bound_mm:.3g} mm "
        "the bound states on its static model linear in the strokes: "
        + (
            "the bound's strokes do no better in the run than the MPC's, so the remaining gap is the bound's "
            "model's, not the controller's"
            if replay.focus_rms_mm >= last.focus_rms_mm
            else f"{last.focus_rms_mm - replay.focus_rms_mm:.3g} mm better than the longest horizon's MPC, so that "
            "much of the remaining gap is the controller's"
        )
        + f" (the bound's statement against its replay: {replay.focus_rms_mm - replay.focus_bound_mm:+.3g} mm). "
        f"The replay's lowest corner is {replay.min_tiedown_kips:.3g} kips against the floor of "
        f"{floor_kips:g} ({_floor_words(replay.min_tiedown_kips, floor_kips)}); "
        f"the MPC's at the longest horizon {last.min_tiedown_kips:.3g} kips.",
        "",
        f"Wall time {res['wall_s']:.0f} s.",
        "",
    ]
    path = out / "mpc_horizon.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    from arecibo_casadi.report.folders import write_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("docs") / "results")
    ap.add_argument("--horizons", type=int, nargs="+", default=[10, 40, 80, 160])
    args = ap.parse_args(argv)
    if any(n < 1 or n > 400 for n in args.horizons):
        print("mpc_horizon.py: --horizons must be in [1, 400] decisions", file=sys.stderr)
        return 2

    def run() -> int:
        res = compute(sorted(args.horizons))
        print(present(res, args.out))
        return 0

    return write_report(args.out, "mpc_horizon", "studies/mpc_horizon.py", argv, run)


if __name__ == "__main__":
    raise SystemExit(main())
