"""Which pointings and sweeps the jacks can hold, and which jacks would hold them (issue 36 item 4).

    python studies/feasibility.py [--out docs/results] [--quick]     # about 30 s; writes feasibility.md

The design question the observatory met ("tilt control was designed but never used"), asked of the model on the
operations study's telescope (as observed in 2020, tiedowns locked, the dome of the study's fit), quasi-static and
at the reference temperature, from the same static model the controllers and the bound use
(:func:`arecibo_casadi.control.bound.night_schedule`: along a zenith sweep at each azimuth, the still-air static
outputs y = (focus error, roll, pitch, each corner's tiedown tension) with the jacks held, and their sensitivity G
to each corner's stroke, relinearised at every pose):

* **Pointings.** At each pose, the smallest multiple e of a tolerance (focus and tilt) that some strokes within the
  jacks' travel hold, with every corner between its floor (5 kips) and its jacks' ceiling: a linear programme on
  y + G s (scipy's HiGHS), its answer checked by a static solve at the strokes it chose. The tilt tolerance is kept
  as roll and pitch each within tol / sqrt(2) (then the tilt is within tol: a sufficient condition). A pose is
  holdable at the tolerance where e <= 1.
* **Sweeps.** A sweep in zenith from the schedule's first pose to its last at a slew rate r: holding the focus and
  the tilt exactly needs the strokes s*(za) = G_t^-1 (target - y_t) at every pose, so a jack speed of
  max |ds*/dza| r and a travel of max |s*|. Within a tolerance the strokes may stay within a box of half-width b
  about s* (b = min_i tol_i / sum_k |G_t[i, k]|, the box whose every point keeps each tracked output within its
  tolerance: sufficient), and the jacks, set up before the sweep, hold it where a path of speed <= v stays in that
  tube: the reachable strokes propagated pose by pose ([lo - v dt, hi + v dt] within the tube) never empty, exact
  for a box tube. The smallest such v (bisection) is the speed the sweep needs at the tolerance.

Tolerances: issue 26's goals (0.5 mm of focus, 10 arcsec of tilt) and the observatory's dead band of tietrk for the
focus (0.05 in = 1.27 mm; docs/model.md N41) with 30 arcsec of tilt (the loose case: an assumption, three times the
goal). The jacks' speed and travel are the model's assumptions (N41), the quantities asked here.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

ARCSEC = math.pi / (180 * 3600)
#: (name, focus tolerance m, tilt tolerance rad)
TOLERANCES = (("goal", 0.5e-3, 10 * ARCSEC), ("loose", 0.05 * 0.0254, 30 * ARCSEC))
AZIMUTHS_DEG = tuple(range(0, 360, 30))
#: the sweep: zenith 2 -> 19.69 deg (a GALFACTS-like sweep to the observing range's end), a pose every 1 deg
ZENITH_START_DEG, ZENITH_END_DEG, POSE_STEP_DEG = 2.0, 19.69, 1.0
#: slew rates of the sweeps, deg/s (0.04: the observatory's zenith slew limit and the issue's GALFACTS sweep)
RATES_DEG_S = (0.0025, 0.005, 0.01, 0.02, 0.04)


def _schedule(cfg, azimuth_deg: float):
    """The static model along the sweep at ``azimuth_deg`` (a pose every POSE_STEP_DEG of zenith)."""
    from arecibo_casadi.control.bound import night_schedule
    from arecibo_casadi.control.track import ZENITH_RATE_DEG_S, Track

    span = ZENITH_END_DEG - ZENITH_START_DEG
    duration = span / ZENITH_RATE_DEG_S
    track = Track(
        times_s=(0.0, duration), azimuth_deg=(azimuth_deg, azimuth_deg), zenith_deg=(ZENITH_START_DEG, ZENITH_END_DEG)
    )
    step = POSE_STEP_DEG / ZENITH_RATE_DEG_S
    sched = night_schedule(cfg, track, None, duration, step)
    zenith = np.array([track.at(t)[1] for t in sched.times_s])
    return sched, zenith, track


def _holdable(y, G, setpoint, counts, jacks, tol_focus, tol_tilt):
    """(e, strokes): the smallest tolerance multiple some strokes hold at one pose (the LP of the docstring)."""
    from scipy.optimize import linprog

    n = G.shape[1]
    tol = np.array([tol_focus, tol_tilt / math.sqrt(2), tol_tilt / math.sqrt(2)])
    target = np.array([setpoint[0], 0.0, 0.0])
    # variables: s (n, in mm), e; minimise e
    mm = 1e-3
    Gt, Gd = G[:3] * mm, G[3:] * mm
    r = y[:3] - target
    A, b = [], []
    for i in range(3):  # |r_i + Gt_i s| <= e tol_i
        A.append(np.concatenate([Gt[i], [-tol[i]]]))
        b.append(-r[i])
        A.append(np.concatenate([-Gt[i], [-tol[i]]]))
        b.append(r[i])
    lo = jacks.min_tension_n
    hi = jacks.max_force_n * counts
    for k in range(n):  # the corner's tension between its floor and its ceiling
        A.append(np.concatenate([-Gd[k], [0.0]]))
        b.append(y[3 + k] - lo)
        A.append(np.concatenate([Gd[k], [0.0]]))
        b.append(hi[k] - y[3 + k])
    bounds = [(-jacks.travel_m / mm, jacks.travel_m / mm)] * n + [(0.0, None)]
    c = np.zeros(n + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=np.array(A), b_ub=np.array(b), bounds=bounds, method="highs")
    if res.status == 2:  # no strokes keep every corner within its limits
        return math.inf, np.full(n, math.nan)
    if not res.success:
        raise RuntimeError(f"the holdability LP failed: {res.message}")
    return float(res.x[-1]), res.x[:n] * mm


def _static_checker(cfg, track, azimuth_deg):
    """A function (times, strokes) -> the static outputs there (the LP's linear answer checked by a static solve),
    its reference and operation inputs built once per sweep."""
    from arecibo_casadi.control.inputs import operation_inputs, ramped_parameters
    from arecibo_casadi.control.jacks import output_vector, quasi_static_outputs
    from arecibo_casadi.equilibrium import solve_equilibrium
    from arecibo_casadi.model.assemble import structure_of
    from arecibo_casadi.simulate.run import run_parameters

    start = cfg.replace(
        **{
            "instruments.azimuth_deg": float(((azimuth_deg + 360.0) % 720.0) - 360.0),
            "instruments.dome_zenith_deg": ZENITH_START_DEG,
        }
    )
    ref = solve_equilibrium(start)
    p = run_parameters(ref)
    ramped = ramped_parameters(structure_of(start).parameter_layout, True, (), True)
    inputs = operation_inputs(start, ref, p, ramped, track, None, None, None)

    def check(sched_t, strokes):
        out = []
        for t, s in zip(sched_t, strokes, strict=True):
            pp = inputs.parameters_at(float(t))
            pp[inputs.stroke_index] += s
            seen, _ = quasi_static_outputs(start, inputs.system, pp, ref.q)
            out.append(output_vector(seen))
        return np.array(out)

    return check


def _tube_speed(s_star, b, za, rate_deg_s, v_hi):
    """The smallest jack speed (m/s) that keeps every corner's stroke within b of s* along the sweep at
    ``rate_deg_s`` (the reachable interval propagated pose by pose); v_hi an upper bracket (the exact-hold speed)."""
    dt = np.diff(za) / rate_deg_s

    def feasible(v):
        lo, hi = s_star[0] - b, s_star[0] + b
        for k in range(1, len(za)):
            lo = np.maximum(lo - v * dt[k - 1], s_star[k] - b)
            hi = np.minimum(hi + v * dt[k - 1], s_star[k] + b)
            if np.any(lo > hi):
                return False
        return True

    if feasible(0.0):
        return 0.0
    a, c = 0.0, max(v_hi, 1e-12)
    while not feasible(c):
        c *= 2
    for _ in range(60):
        m = 0.5 * (a + c)
        a, c = (a, m) if feasible(m) else (m, c)
    return c


def compute(quick: bool) -> dict:
    from arecibo_casadi.control.jacks import KIP_N, Jacks
    from arecibo_casadi.studies import operations as op

    t0 = time.perf_counter()
    calibration = op.calibrate_dome()
    mass = float(calibration["value_kg"].iloc[0])
    cfg = op.scenario(mass)
    jacks = Jacks()
    azimuths = AZIMUTHS_DEG[::3] if quick else AZIMUTHS_DEG
    sky, sweeps = [], []
    worst_check = 0.0
    for az in azimuths:
        sched, za, track = _schedule(cfg, float(az))
        K = len(za)
        # pointings: the LP at every pose, at each tolerance; its strokes checked by a static solve, whose outputs
        # give the verdict (the strokes the LP chose achieve them: a sufficient condition)
        rows = [
            {
                "azimuth_deg": float(az),
                "zenith_deg": float(za[k]),
                "uncontrolled_focus_mm": 1e3 * float(sched.y_ff[k][0] - sched.setpoint[0]),
                "uncontrolled_tilt_arcsec": float(np.hypot(sched.y_ff[k][1], sched.y_ff[k][2]) / ARCSEC),
                "lowest_corner_kips_uncontrolled": float(sched.y_ff[k][3:].min() / KIP_N),
            }
            for k in range(K)
        ]
        target = np.array([sched.setpoint[0], 0.0, 0.0])
        check = _static_checker(cfg, track, float(az))
        for name, tf, tt in TOLERANCES:
            tol = np.array([tf, tt / math.sqrt(2), tt / math.sqrt(2)])
            chosen = []
            for k in range(K):
                e, st = _holdable(sched.y_ff[k], sched.G[k], sched.setpoint, sched.counts, jacks, tf, tt)
                rows[k][f"e_linear_{name}"] = e
                rows[k][f"e_{name}"] = math.inf
                rows[k][f"holdable_{name}"] = False
                chosen.append(st)
                if name == "goal":
                    rows[k].update({f"stroke_t{c + 1}_mm": 1e3 * float(st[c]) for c in range(len(st))})
            finite = [k for k in range(K) if np.all(np.isfinite(chosen[k]))]
            if not finite:
                continue
            checked = check(sched.times_s[finite], [chosen[k] for k in finite])
            for j, k in enumerate(finite):
                y = checked[j]
                lin = sched.y_ff[k][:3] + sched.G[k][:3] @ chosen[k]
                worst_check = max(worst_check, float(np.max(np.abs(y[:3] - lin) / tol)))
                e = float(np.max(np.abs(y[:3] - target) / tol))
                rows[k][f"e_{name}"] = e
                rows[k][f"holdable_{name}"] = bool(e <= 1.0 and np.all(y[3:] >= jacks.min_tension_n * (1 - 1e-9)))
        sky += rows
        # sweeps: the exact hold, and the tube at each tolerance, at each rate
        Gt = sched.G[:, :3, :]
        s_star = np.array([np.linalg.solve(Gt[k], target - sched.y_ff[k][:3]) for k in range(K)])
        per_deg = np.max(np.abs(np.diff(s_star, axis=0)) / np.diff(za)[:, None])
        tensions = np.array([sched.y_ff[k][3:] + sched.G[k][3:] @ s_star[k] for k in range(K)])
        floor_ok = tensions.min(axis=1) >= jacks.min_tension_n
        for rate in RATES_DEG_S:
            exact = per_deg * rate
            row = {
                "azimuth_deg": float(az),
                "rate_deg_s": rate,
                "speed_exact_um_s": 1e6 * exact,
                "speed_exact_per_assumed": exact / jacks.rate_m_s,
                "travel_exact_mm": 1e3 * float(np.max(np.abs(s_star))),
                "lowest_corner_kips_exact": float(tensions.min() / KIP_N),
                # no jacks of any speed or travel hold it where a corner would have to go below its floor
                "holdable_by_any_jacks": bool(floor_ok.all()),
            }
            for name, tf, tt in TOLERANCES:
                tol = np.array([tf, tt / math.sqrt(2), tt / math.sqrt(2)])
                b = float(np.min(tol[None, :] / np.sum(np.abs(Gt), axis=2)))
                v = _tube_speed(s_star, b, za, rate, exact)
                row[f"speed_{name}_um_s"] = 1e6 * v
                row[f"speed_{name}_per_assumed"] = v / jacks.rate_m_s
                row[f"travel_{name}_mm"] = 1e3 * max(float(np.max(np.abs(s_star))) - b, 0.0)
                row[f"holdable_{name}"] = bool(
                    v <= jacks.rate_m_s and np.max(np.abs(s_star)) - b <= jacks.travel_m and floor_ok.all()
                )
                # the farthest zenith a sweep from the first pose reaches within the tolerance with the assumed
                # jacks (travel, speed and floor on every pose up to it)
                reach = float(za[0])
                for end in range(1, K):
                    part = slice(0, end + 1)
                    ok = (
                        _tube_speed(s_star[part], b, za[part], rate, exact) <= jacks.rate_m_s
                        and np.max(np.abs(s_star[part])) - b <= jacks.travel_m
                        and floor_ok[part].all()
                    )
                    if not ok:
                        break
                    reach = float(za[end])
                row[f"reach_{name}_deg"] = reach
            sweeps.append(row)
    return {
        "sky": pd.DataFrame(sky),
        "sweeps": pd.DataFrame(sweeps),
        "calibration": calibration,
        "mass_kg": mass,
        "worst_check": worst_check,
        "jacks": jacks,
        "wall_s": time.perf_counter() - t0,
    }


def present(res: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from arecibo_casadi.report.tables import markdown_table

    sky, sweeps, jacks = res["sky"], res["sweeps"], res["jacks"]
    sky.to_csv(out / "feasibility_sky.csv", index=False)
    sweeps.to_csv(out / "feasibility_sweeps.csv", index=False)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    pivot = sky.pivot(index="zenith_deg", columns="azimuth_deg", values="e_goal")
    im = axes[0].imshow(
        np.log10(np.clip(pivot.to_numpy(), 1e-3, 1e6)),
        origin="lower",
        aspect="auto",
        extent=[pivot.columns.min(), pivot.columns.max(), pivot.index.min(), pivot.index.max()],
    )
    fig.colorbar(im, ax=axes[0], label="log10 e (the goal's tolerance multiple held)")
    axes[0].set_xlabel("arm azimuth, deg")
    axes[0].set_ylabel("dome zenith angle, deg")
    axes[0].set_title("pointings: e <= 1 holdable at the goal")
    for az, g in sweeps.groupby("azimuth_deg"):
        axes[1].loglog(g["rate_deg_s"], g["speed_goal_per_assumed"], marker="o", lw=1, label=f"az {az:g}")
    axes[1].axhline(1.0, color="k", ls="--", lw=0.8)
    axes[1].set_xlabel("zenith slew rate, deg/s")
    axes[1].set_ylabel("jack speed needed / assumed (goal tolerance)")
    axes[1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "feasibility.png", dpi=110)
    plt.close(fig)

    n_pose = len(sky)
    lines = [
        "# Feasibility maps: which pointings and sweeps the jacks can hold (issue 36 item 4)",
        "",
        "The operations study's telescope (as observed in 2020, tiedowns locked, the dome of "
        f"its fit: {res['mass_kg'] / 1e3:.1f} t, a calibration), quasi-static, at the reference temperature, from "
        "the static model the controllers and the bound use (`control.bound.night_schedule`). Method and its "
        "assumptions: the script's docstring (`studies/feasibility.py`). Jacks (assumptions, docs/model.md N41): "
        f"travel {1e3 * jacks.travel_m:.0f} mm, speed {1e6 * jacks.rate_m_s:.1f} um/s, each corner between "
        f"{jacks.min_tension_n / 4448.2216:g} kips and its jacks' ceiling.",
        "",
        "## Pointings",
        "",
    ]
    for name, tf, tt in TOLERANCES:
        held = int(sky[f"holdable_{name}"].sum())
        lines.append(
            f"- at the {name} tolerance ({1e3 * tf:.3g} mm of focus, {tt / ARCSEC:.3g} arcsec of tilt): {held} of "
            f"{n_pose} poses holdable (e <= 1 at the static solve of the LP's strokes, every corner above its floor); "
            "the largest e "
            f"{sky[f'e_{name}'].replace(np.inf, np.nan).max():.3g}"
            + (
                f", and {int(np.isinf(sky[f'e_{name}']).sum())} poses where no strokes keep every corner in its limits"
                if np.isinf(sky[f"e_{name}"]).any()
                else ""
            )
            + "."
        )
    lines += [
        "",
        f"The LP is linear in the strokes at each pose's held state; its strokes are checked by a static solve, whose "
        f"outputs give e and the verdict: the linear prediction of focus, roll and pitch differs from the solved "
        f"state by up to {res['worst_check']:.3g} tolerances (worst pose and tolerance), so the verdicts are "
        "sufficient, not necessary (strokes the LP did not find may hold a pose it misses).",
        "",
        "Per azimuth, the zeniths holdable at the goal and the largest e:",
        "",
    ]
    held_za = sky["zenith_deg"].where(sky["holdable_goal"])
    per_az = (
        sky.assign(held_zenith=held_za)
        .groupby("azimuth_deg")
        .agg(
            holdable_goal=("holdable_goal", "sum"),
            holdable_loose=("holdable_loose", "sum"),
            poses=("zenith_deg", "size"),
            largest_e_goal=("e_goal", "max"),
            highest_zenith_held_goal=("held_zenith", "max"),
        )
    )
    lines += [markdown_table(per_az.reset_index(), ".4g"), "", "## Sweeps", ""]
    lines += [
        f"A sweep {ZENITH_START_DEG:g} -> {ZENITH_END_DEG:g} deg in zenith at each azimuth and slew rate: the jack "
        "speed needed to hold the focus and the tilt exactly and within each tolerance (per the assumed speed), the "
        "travel, the lowest corner on the exact-hold strokes, and whether the assumed jacks hold it:",
        "",
        markdown_table(sweeps, ".4g"),
        "",
    ]
    fast = sweeps[sweeps.rate_deg_s == max(RATES_DEG_S)]
    lines += [
        f"At the observatory's zenith slew limit ({max(RATES_DEG_S):g} deg/s) holding the sweep exactly needs "
        f"{fast.speed_exact_per_assumed.min():.3g} to {fast.speed_exact_per_assumed.max():.3g} times the assumed "
        f"jack speed over the azimuths, and within the goal's tolerance {fast.speed_goal_per_assumed.min():.3g} to "
        f"{fast.speed_goal_per_assumed.max():.3g} times; issue 36's independent estimate for holding the tilt over "
        "a GALFACTS sweep (2 -> 19 deg at 0.04 deg/s) was 11-16 times (set beside, not judged: its method is not "
        "this one's). "
        f"Sweeps the assumed jacks hold at the goal: {int(sweeps.holdable_goal.sum())} of {len(sweeps)}; at the "
        f"loose tolerance: {int(sweeps.holdable_loose.sum())} of {len(sweeps)}; sweeps no jacks of any speed or "
        f"travel hold (a corner would have to go below its floor on the exact-hold strokes): "
        f"{int((~sweeps.holdable_by_any_jacks).sum())} of {len(sweeps)}. From {ZENITH_START_DEG:g} deg the assumed "
        f"jacks hold the goal up to a zenith of {sweeps.reach_goal_deg.min():g} to {sweeps.reach_goal_deg.max():g} "
        f"deg over the azimuths and rates (the loose tolerance: {sweeps.reach_loose_deg.min():g} to "
        f"{sweeps.reach_loose_deg.max():g} deg).",
        "",
        "![feasibility](feasibility.png)",
        "",
        f"Wall time {res['wall_s']:.0f} s.",
        "",
    ]
    path = out / "feasibility.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    from arecibo_casadi.report.folders import write_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("docs") / "results")
    ap.add_argument("--quick", action="store_true", help="every third azimuth")
    args = ap.parse_args(argv)

    def run() -> int:
        res = compute(args.quick)
        print(present(res, args.out))
        return 0

    return write_report(args.out, "feasibility", "studies/feasibility.py", argv, run)


if __name__ == "__main__":
    raise SystemExit(main())
