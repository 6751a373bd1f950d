"""What the MPC's gap to the bound came from: its set-up before the night (issue 36 item 2; docs/model.md N47).

    python studies/mpc_setup.py [--out docs/results]     # about a minute; writes mpc_setup.md

On the operations study's calm night (:func:`arecibo_casadi.control.bound.night_schedule`: as observed in 2020,
tiedowns locked, the dome of the study's fit, the source track, the evening's cooling) the receding-horizon MPC is
run in closed loop on the bound's own model: the still-air static outputs linear in the strokes at every grid time,
y_k = y_ff(t_k) + G_k s_k, so that nothing but the controller differs from the bound (no dynamics, no
linearisation error, every instant's own sensitivity). At each decision one QP of the MPC's form
(:mod:`arecibo_casadi.control.mpc`: its weights, its move penalty, its soft floor at 5 kips plus its margin with
one slack per corner, each knot weighted by the decisions it stands for) is solved and its first move applied. Two readings of the set-up
before the night (the strokes the jacks are set to at t = 0), each with two look-aheads (10 decisions; the night on
the 15 knots of ``control.mpc.NIGHT_KNOTS``):

* **every planned move free** (the MPC's set-up until this change): the set-up's QP bounds all its moves by the
  travel only, so it chooses the strokes for its first knot alone;
* **the first move free** (the MPC's set-up now): after the set-up every knot keeps the jacks' rate.

The focus rms over the grid times, set against the bound's on the same grid (``control.bound.jack_bound``, the
MPC's objective, its floor hard at 5 kips). The criterion is issue 36's: within 20 % of the bound's focus rms.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd

TOLERANCE = 0.20
SETUPS = ("every planned move free", "the first move free")


def _plan(sched, k0: int, s0: np.ndarray, offsets, setup: str | None, mpc, jacks) -> np.ndarray:
    """The MPC's QP at grid time ``k0`` from strokes ``s0`` on the bound's model (knots beyond the night held at
    its last time); ``setup`` the set-up's reading (None: a decision during the night). The planned strokes."""
    from arecibo_casadi.control.bound import OBJECTIVES
    from arecibo_casadi.control.jacks import KIP_N

    K, _, n = sched.G.shape
    w = np.array(OBJECTIVES["mpc"])
    target = np.array([sched.setpoint[0], 0.0, 0.0])
    offsets = np.asarray(offsets)
    idx = np.minimum(k0 + offsets, K - 1)
    span = np.diff(offsets, prepend=0).astype(float)
    N = len(idx)
    m = n * N
    H, g = np.zeros((m, m)), np.zeros(m)
    D, tens, ff = np.zeros((m, m)), np.zeros((m, m)), np.zeros(m)
    for j, k in enumerate(idx):
        sl = slice(n * j, n * (j + 1))
        WG = w[:, None] * sched.G[k][:3]
        H[sl, sl] += span[j] * WG.T @ WG
        g[sl] += 2 * span[j] * WG.T @ (w * (sched.y_ff[k][:3] - target))
        D[sl, sl] = np.eye(n)
        if j:
            D[sl, slice(n * (j - 1), n * j)] = -np.eye(n)
        tens[sl, sl] = sched.G[k][3:] / KIP_N
        ff[sl] = sched.y_ff[k][3:] / KIP_N
    rho = mpc.rho / mpc.stroke_scale_m**2
    H += rho * D.T @ D
    g[:n] -= 2 * rho * s0
    # one slack per corner, its largest shortfall over the horizon costed over the horizon's decisions (the MPC's)
    slack = mpc.slack_weight * float(offsets[-1]) * np.eye(n)
    H = 2 * np.block([[H, np.zeros((m, n))], [np.zeros((n, m)), slack]])
    g = np.concatenate([g, np.zeros(n)])
    A = np.vstack([np.hstack([D, np.zeros((m, n))]), np.hstack([tens, np.kron(np.ones((N, 1)), np.eye(n))])])
    step = np.repeat(span, n) * jacks.rate_m_s * mpc.period_s
    if setup == SETUPS[0]:
        step[:] = 2 * jacks.travel_m
    elif setup == SETUPS[1]:
        step[:n] = 2 * jacks.travel_m
    lower, upper = -step, step.copy()
    lower[:n] += s0
    upper[:n] += s0
    floor = (jacks.min_tension_n + mpc.tension_margin_n) / KIP_N
    inf = np.full(m, np.inf)
    lba = np.concatenate([lower, np.full(m, floor) - ff])
    uba = np.concatenate([upper, inf])
    lbx = np.concatenate([np.full(m, -jacks.travel_m), np.zeros(n)])
    ubx = np.concatenate([np.full(m, jacks.travel_m), np.full(n, np.inf)])
    opts = {"osqp": {"verbose": False, "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000, "polish": True}}
    qp = ca.conic("mpc_setup", "osqp", {"h": ca.DM(H).sparsity(), "a": ca.DM(A).sparsity()}, opts)
    x = np.asarray(qp(h=H, g=g, a=A, lba=lba, uba=uba, lbx=lbx, ubx=ubx)["x"]).ravel()
    if not qp.stats().get("success", False):
        raise RuntimeError(f"the QP at grid time {k0} failed: {qp.stats().get('return_status')}")
    return x[:m].reshape(N, n)


def closed_loop(sched, offsets, setup: str) -> dict:
    """The MPC on the bound's model over the night: focus and tilt rms on the grid, the lowest corner."""
    from arecibo_casadi.control.bound import time_mean_square
    from arecibo_casadi.control.jacks import KIP_N, Jacks
    from arecibo_casadi.control.mpc import ARCSEC, Mpc

    mpc, jacks = Mpc(), Jacks()
    K = sched.G.shape[0]
    # the set-up plans on the same knots as a decision (the package's Mpc.initial_strokes): its first knot's strokes
    s = _plan(sched, 0, np.zeros(sched.G.shape[2]), offsets, setup, mpc, jacks)[0]
    strokes = [s]
    for k in range(K - 1):
        s = _plan(sched, k, s, offsets, None, mpc, jacks)[0]
        strokes.append(s)
    y = sched.y_ff + np.einsum("kyn,kn->ky", sched.G, np.array(strokes))
    return {
        "focus_rms_mm": 1e3 * np.sqrt(time_mean_square(y[:, 0] - sched.setpoint[0])),
        "tilt_rms_arcsec": np.sqrt(time_mean_square(y[:, 1]) + time_mean_square(y[:, 2])) / ARCSEC,
        "min_tiedown_kips": float(y[:, 3:].min() / KIP_N),
    }


def compute() -> dict:
    from arecibo_casadi.control.bound import jack_bound, night_schedule
    from arecibo_casadi.control.jacks import Jacks
    from arecibo_casadi.control.mpc import NIGHT_KNOTS
    from arecibo_casadi.control.track import TemperatureRamp, source_track
    from arecibo_casadi.studies import operations as op

    t0 = time.perf_counter()
    calibration = op.calibrate_dome()
    mass = float(calibration["value_kg"].iloc[0])
    cfg = op.scenario(mass)
    track = source_track(op.DECLINATION_DEG, op.NIGHT_S)
    ramp = TemperatureRamp(op.COOLING_K, 0.0, op.NIGHT_S)
    sched = night_schedule(cfg, track, ramp, op.NIGHT_S, op.BOUND_STEP_S)
    bound = jack_bound(sched, Jacks(), "mpc")
    # the bound with the MPC's own floor (5 kips plus its margin): what the margin costs any controller
    from arecibo_casadi.control.mpc import Mpc

    raised = jack_bound(sched, Jacks(min_tension_n=Jacks().min_tension_n + Mpc().tension_margin_n), "mpc")
    rows = []
    for lookahead, offsets in (("10 decisions", tuple(range(1, 11))), (f"{len(NIGHT_KNOTS)} knots", NIGHT_KNOTS)):
        for setup in SETUPS:
            r = closed_loop(sched, offsets, setup)
            rows.append(
                {
                    "set_up": setup,
                    "look_ahead": lookahead,
                    **r,
                    "focus_bound_mm": 1e3 * bound.focus_rms_m,
                    "within_20pct_of_the_bound": "yes"
                    if r["focus_rms_mm"] <= (1 + TOLERANCE) * 1e3 * bound.focus_rms_m
                    else "no",
                }
            )
    return {
        "table": pd.DataFrame(rows),
        "raised_floor_bound_mm": 1e3 * raised.focus_rms_m,
        "mass_kg": mass,
        "wall_s": time.perf_counter() - t0,
    }


def present(res: dict, out: Path) -> Path:
    from arecibo_casadi.control.jacks import KIP_N, Jacks
    from arecibo_casadi.control.mpc import Mpc
    from arecibo_casadi.report.tables import markdown_table

    t = res["table"]
    t.to_csv(out / "mpc_setup.csv", index=False)
    at = t.set_index(["look_ahead", "set_up"])["focus_rms_mm"]
    knots = [k for k in at.index.get_level_values(0).unique() if "knots" in k][0]
    old, new = at[(knots, SETUPS[0])], at[(knots, SETUPS[1])]
    bound = float(t.focus_bound_mm.iloc[0])
    lines = [
        "# What the MPC's gap to the bound came from: its set-up (issue 36 item 2)",
        "",
        "Method: the script's docstring (`studies/mpc_setup.py`): the MPC in closed loop on the bound's own static "
        f"model, so that only the controller differs from the bound. The dome of the operations study's fit "
        f"({res['mass_kg'] / 1e3:.1f} t, a calibration); the calm night.",
        "",
        markdown_table(t, ".4g"),
        "",
        f"Looking over the night on knots, the set-up that planned every move free leaves {old:.3g} mm of focus rms "
        f"against the bound's {bound:.3g} mm; the set-up that keeps the jacks' rate after its first move "
        f"{new:.3g} mm ({'within' if new <= (1 + TOLERANCE) * bound else 'beyond'} {100 * TOLERANCE:g} % of the "
        f"bound; the old one {'within' if old <= (1 + TOLERANCE) * bound else 'beyond'}). Of what is left between the "
        f"second and the bound ({new - bound:.3g} mm), the MPC's floor raised by its margin (to "
        f"{(Jacks().min_tension_n + Mpc().tension_margin_n) / KIP_N:g} kips) costs any controller "
        f"{res['raised_floor_bound_mm'] - bound:.3g} mm (the bound with that floor: {res['raised_floor_bound_mm']:.3g} "
        f"mm); the remaining {new - res['raised_floor_bound_mm']:.3g} mm is the receding use of the plan and its sparse "
        "knots (not told apart here). With 10 decisions of look-ahead the set-up's reading changes little: the set-up "
        "sees 10 minutes either way.",
        "",
        f"Wall time {res['wall_s']:.0f} s.",
        "",
    ]
    path = out / "mpc_setup.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    from arecibo_casadi.report.folders import write_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("docs") / "results")
    args = ap.parse_args(argv)

    def run() -> int:
        print(present(compute(), args.out))
        return 0

    return write_report(args.out, "mpc_setup", "studies/mpc_setup.py", argv, run)


if __name__ == "__main__":
    raise SystemExit(main())
