"""The telescope in operation (issue 26): loads and pointing over the sky, and a night under two jack controllers.

    arecibo study operations --out docs/results   # regenerate the committed report
    arecibo study operations --quick --out /tmp/o

The telescope as the record describes it (``as_observed_2020``) with its tiedowns locked where they were set
(the dome at the zenith; docs/model.md N28, N40). Its instruments' masses are not in the stored material: the dome's
is fitted here to the one thing the record says about it, that a tiedown at its pretension loses tension when the
dome at high zenith angle passes in front of it (a calibration, never counted as agreement); the carriage house
and the arm are left massless. Computing (:func:`compute`, DataFrames out) is kept apart from presenting
(:func:`present`); every goal states its criterion and computes its verdict.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi.config.presets import get_preset
from arecibo_casadi.control.estimator import Sensors
from arecibo_casadi.control.jacks import KIP_N, SLACK_N, Jacks
from arecibo_casadi.control.mpc import NIGHT_KNOTS, Mpc
from arecibo_casadi.control.tietrk import Tietrk
from arecibo_casadi.control.track import LATITUDE_DEG, TemperatureRamp, source_track
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.model.wind import SteadyWind, Turbulence, WindField
from arecibo_casadi.report.tables import at_least, at_most, markdown_table
from arecibo_casadi.studies import Steps, single_study_arguments, study_command

ARCSEC = math.pi / (180 * 3600)
PRESET = "as_observed_2020"
#: the observing range's upper end, deg (NAIC's basic telescope figures: zenith angle 1.06-19.69 deg)
HIGH_ZENITH_DEG = 19.69
SKY_AZIMUTHS_DEG = tuple(range(0, 360, 30))
SKY_ZENITHS_DEG = (0.0, 4.0, 8.0, 12.0, 16.0, HIGH_ZENITH_DEG)
#: the night: a source 2 deg from the zenith at transit, tracked 2.67 h (the record's "2.6 hour time that the
#: telescope can track"), 19 -> 2 -> 19 deg in zenith angle; north at +y of the model's frame (a choice: the thesis
#: gives no bearing)
NIGHT_S = 9600.0
DECLINATION_DEG = LATITUDE_DEG + 2.0
#: the evening's cooling: 10 F (issue 26's scenario)
COOLING_K = -10.0 * 5.0 / 9.0
WIND_M_S, INTENSITY = 10.0, 0.1
CONTROLLERS = ("none", "tietrk", "mpc")
#: the jacks' speed is an assumption (docs/model.md N41): the MPC again with jacks this many times faster (calm)
FASTER_JACKS = 4.0
FASTER = f"mpc, jacks {FASTER_JACKS:g}x faster"
#: the MPC reading the observatory's sensors (distomats, load cells) through a Kalman filter (control.estimator),
#: in every wind: the perfect-state "mpc" is its reference
ESTIMATED = "mpc, observatory's sensors"
#: the study's MPC recomputes its sensitivity every this many decisions (issue 36 item 2; 5 min at 60 s); the calm
#: night's run linearised once at the start and one looking only 10 decisions ahead test what the gap to the bound
#: comes from
RELINEARISE_EVERY = 5
ONCE = "mpc, linearised once"
#: the study's MPC looks over the whole night (160 decisions of 60 s = 9600 s) on 15 knots: every decision for the
#: first 5 minutes, sparser beyond (control.mpc.Mpc.knots; docs/model.md N47): a full stroke of the jacks takes hours
LOOKAHEAD_KNOTS = NIGHT_KNOTS
SHORT_HORIZON = 10
SHORT = f"mpc, {SHORT_HORIZON} decisions ahead"
#: the study's QP solver: qpOASES gives OSQP's strokes (benchmark_mpc.md) several times faster
MPC_SOLVER = "qpoases"
#: the optimal controller's goals (issue 26)
GOAL_FOCUS_RMS_M = 0.5e-3
GOAL_TILT_ARCSEC = 10.0
GOAL_SOLVE_S = 0.020
OUTPUT_STEP_S = 1.0


@dataclass
class OperationsResults:
    calibration: pd.DataFrame
    sky: pd.DataFrame
    night: pd.DataFrame  #: one row per run: goals' metrics and verdicts
    bound: pd.DataFrame  #: the physical bound of jack control per objective (control.bound), calm
    gaps: pd.DataFrame  #: every controlled run against the bound
    series: pd.DataFrame  #: every run's history, every 10 s
    solves: pd.DataFrame  #: the MPC's solve times
    setpoint: dict
    timings: dict = field(default_factory=dict)


def scenario(dome_mass_kg: float = 0.0):
    """The study's configuration: as observed, tiedowns locked, the dome of ``dome_mass_kg``."""
    return get_preset(PRESET).replace(**{"network.tiedowns": "locked", "instruments.dome_mass_kg": float(dome_mass_kg)})


def _front_corner_kips(mass_kg: float) -> float:
    """The tension of the corner the dome at the high zenith angle stands in front of (T1's: the arm turned toward
    +x), the sum of its cables as the record reads it, kips."""
    from arecibo_casadi.studies.record import corner_kips

    return float(corner_kips(scenario(mass_kg), HIGH_ZENITH_DEG)[0])


def calibrate_dome() -> pd.DataFrame:
    """The dome mass at which the corner in front of the dome at 19.69 deg comes down to 5 kips (the record: it
    loses tension there; naic.edu/~phil/td/adjustTdNuts_dec07.html; its tensions are per corner, the sum of the
    corner's two cables: issue 35 item 4). The fit is the record study's (:func:`~.record.fit_dome_mass`)."""
    from arecibo_casadi.studies.record import fit_dome_mass

    mass = fit_dome_mass(scenario(0.0))
    return pd.DataFrame(
        [
            {
                "fitted": "instruments.dome_mass_kg",
                "value_kg": mass,
                "to": "the front corner at 5 kips (both its cables), dome at 19.69 deg toward it",
                "corner_kips_massless": _front_corner_kips(0.0),
                "corner_kips_fitted": _front_corner_kips(mass),
            }
        ]
    )


def sky_rows(cfg, azimuths, zeniths, steps) -> list[dict]:
    """Every pointing's static state: tiedown tensions, slack, the largest utilisation, tilt, focus and pointing."""
    zenith = solve_equilibrium(cfg)
    rows = []
    for za in zeniths:
        for az in azimuths:
            pose = {"instruments.azimuth_deg": float(az), "instruments.dome_zenith_deg": float(za)}
            eq = solve_equilibrium(cfg.replace(**pose))
            bare = solve_equilibrium(cfg.replace(**pose, **{"instruments.dome_mass_kg": 0.0}))
            # each corner's tension, the sum of its cables, as the record reads its 5 kips (issue 35 item 4)
            per_corner = eq.tiedown_tension_n / KIP_N
            row = {"azimuth_deg": az, "zenith_deg": za}
            row.update({f"tiedown_t{k + 1}_kips": float(v) for k, v in enumerate(per_corner)})
            row.update(
                {
                    "min_tiedown_kips": float(per_corner.min()),
                    "slack": bool(per_corner.min() < SLACK_N / KIP_N),
                    "max_utilisation": eq.max_utilisation["utilisation"],
                    "most_utilised": eq.max_utilisation["cable"],
                    "tilt_arcsec": eq.tilt_rad / ARCSEC,
                    "focus_change_mm": 1e3 * (eq.focus_error_m - zenith.focus_error_m),
                    "pointing_arcsec": eq.pointing_error_arcsec,
                    "pointing_massless_arcsec": bare.pointing_error_arcsec,
                    "cm_z_m": float(eq.cm_position_m[2]),
                }
            )
            rows.append(row)
            steps.done(f"az {az:g}, za {za:g}")
    return rows


def night_runs(cfg, duration_s, winds, steps) -> tuple[list[dict], list[pd.DataFrame], list[dict], dict]:
    """The night under each controller and wind: the goals' metrics, the histories, the MPC's solve times."""
    from arecibo_casadi.simulate import simulate

    track = source_track(DECLINATION_DEG, duration_s)
    ramp = TemperatureRamp(COOLING_K, 0.0, duration_s)
    # the set point: the still-air static state with the dome at the zenith at the night's start temperature
    set_eq = solve_equilibrium(cfg)
    setpoint = {"focus_error_m": set_eq.focus_error_m, "height_cm_z_m": float(set_eq.cm_position_m[2])}
    rows, series, solves = [], [], []
    base = Jacks()
    for w, (wind_name, wind) in enumerate(winds):
        for name in _runs(w == 0):
            clock = time.perf_counter()
            faster = name == FASTER
            run = simulate(
                cfg,
                wind,
                duration_s,
                output_step_s=OUTPUT_STEP_S,
                track=track,
                temperature_ramp=ramp,
                controller=_controller(name),
                jacks=Jacks(rate_m_s=FASTER_JACKS * base.rate_m_s) if faster else None,
                sensors="observatory" if name == ESTIMATED else None,
            )
            row, hist = _night_row(run, setpoint, time.perf_counter() - clock)
            rows.append({"wind": wind_name, "controller": name, **row})
            hist.insert(0, "controller", name)
            hist.insert(0, "wind", wind_name)
            series.append(hist)
            if _is_mpc(run):
                solves += [
                    {
                        "wind": wind_name,
                        "run": name,
                        "time_s": d["time_s"],
                        "qp_solve_s": d["qp_solve_s"],
                        "qp_solve_cpu_s": d["qp_solve_cpu_s"],
                        "decide_s": d["decide_s"],
                    }
                    for d in run.extras["decisions"]
                ]
            steps.done(f"{wind_name}, {name}")
    return rows, series, solves, setpoint


def _runs(calm: bool) -> tuple[str, ...]:
    """The runs of a wind: every controller, the MPC on the observatory's sensors, and (calm) on faster jacks,
    linearised once and looking only 10 decisions ahead."""
    return CONTROLLERS + (ESTIMATED,) + ((FASTER, ONCE, SHORT) if calm else ())


def _controller(name: str):
    """A fresh controller of the run ``name`` (None: no controller)."""
    if name == "none":
        return None
    if name == "tietrk":
        return name
    if name == ONCE:
        return Mpc(knots=LOOKAHEAD_KNOTS, solver=MPC_SOLVER)
    if name == SHORT:
        return Mpc(horizon=SHORT_HORIZON, relinearise_every=RELINEARISE_EVERY, solver=MPC_SOLVER)
    return Mpc(knots=LOOKAHEAD_KNOTS, relinearise_every=RELINEARISE_EVERY, solver=MPC_SOLVER)


#: the bound's grid, s: the MPC decides every 60 s (control.mpc.Mpc.period_s)
BOUND_STEP_S = 60.0
#: the goal of issue 36: the optimal controller within this fraction of the bound (with the estimator: the second)
BOUND_TOLERANCE = 0.20
ESTIMATOR_TOLERANCE = 0.30


def bound_rows(cfg, duration_s: float) -> pd.DataFrame:
    """The best any jack controller can do on the calm night (issue 36 item 1, :mod:`arecibo_casadi.control.bound`):
    one row per objective (the MPC's own, the focus alone, the tilt alone) with its focus rms, tilt rms, lowest
    tiedown, largest stroke and the MPC's objective it reaches."""
    from arecibo_casadi.control.bound import OBJECTIVES, jack_bound, night_schedule

    track = source_track(DECLINATION_DEG, duration_s)
    ramp = TemperatureRamp(COOLING_K, 0.0, duration_s)
    sched = night_schedule(cfg, track, ramp, duration_s, BOUND_STEP_S)
    rows = []
    base = Jacks()
    cases = [(objective, "as assumed", base) for objective in OBJECTIVES]
    cases.append(("mpc", f"{FASTER_JACKS:g}x faster", Jacks(rate_m_s=FASTER_JACKS * base.rate_m_s)))
    for objective, speed, jacks in cases:
        b = jack_bound(sched, jacks, objective)
        rows.append(
            {
                "objective": objective,
                "jacks": speed,
                # the MPC's objective as the bound states it: the time mean of its interpolated outputs' square
                "objective_value": (b.focus_rms_m / 0.5e-3) ** 2 + (b.tilt_rms_rad / ARCSEC / 10.0) ** 2,
                "focus_rms_mm": 1e3 * b.focus_rms_m,
                "tilt_rms_arcsec": b.tilt_rms_rad / ARCSEC,
                "min_tiedown_kips": float(b.tiedown_per_corner_n.min() / KIP_N),
                "max_stroke_mm": 1e3 * float(np.max(np.abs(b.strokes_m))),
            }
        )
    return pd.DataFrame(rows)


def gap_rows(night: pd.DataFrame, bound: pd.DataFrame) -> pd.DataFrame:
    """Every run against the bound of the MPC's objective: the calm bound, in wind plus what the wind adds to the
    uncontrolled night (its focus and tilt variance less the calm night's, and what the wind takes from its lowest
    tiedown: the platform's modes are far faster than any jack, so no jack removes them). The gaps (run - bound)
    and the goal's verdict (the run within :data:`BOUND_TOLERANCE` of the bound on focus rms, and its lowest
    tiedown's margin above the floor no lower than the bound's less that fraction of its magnitude: in calm the
    bound holds the floor exactly, so the run must keep it)."""
    mpc_bounds = bound[bound.objective == "mpc"].set_index("jacks")
    none = night[night.controller == "none"].set_index("wind")
    calm = none.loc["calm"]
    floor = SLACK_N / KIP_N
    rows = []
    for _, r in night.iterrows():
        # the bound with the run's own jacks (the faster jacks' run against the faster jacks' bound)
        b = mpc_bounds.loc[f"{FASTER_JACKS:g}x faster" if r.controller == FASTER else "as assumed"]
        extra_focus = max(none.loc[r.wind, "focus_rms_mm"] ** 2 - calm.focus_rms_mm**2, 0.0)
        extra_tilt = max(none.loc[r.wind, "tilt_rms_arcsec"] ** 2 - calm.tilt_rms_arcsec**2, 0.0)
        focus_bound = math.sqrt(b.focus_rms_mm**2 + extra_focus)
        tilt_bound = math.sqrt(b.tilt_rms_arcsec**2 + extra_tilt)
        # the lowest corner the wind takes away from the uncontrolled night: the bound's lowest corner in wind less
        # that much (taken at the uncontrolled night's lowest instant, not the bound's: an approximation)
        wind_drop = max(calm.min_tiedown_kips - none.loc[r.wind, "min_tiedown_kips"], 0.0)
        margin, margin_bound = r.min_tiedown_kips - floor, b.min_tiedown_kips - floor - wind_drop
        tol = ESTIMATOR_TOLERANCE if r.controller == ESTIMATED else BOUND_TOLERANCE
        within = r.focus_rms_mm <= (1 + tol) * focus_bound and margin >= margin_bound - tol * abs(margin_bound)
        rows.append(
            {
                "wind": r.wind,
                "controller": r.controller,
                "focus_rms_mm": r.focus_rms_mm,
                "focus_bound_mm": focus_bound,
                "focus_gap_mm": r.focus_rms_mm - focus_bound,
                "tilt_rms_arcsec": r.tilt_rms_arcsec,
                "tilt_bound_arcsec": tilt_bound,
                "tilt_gap_arcsec": r.tilt_rms_arcsec - tilt_bound,
                "tiedown_margin_kips": margin,
                "tiedown_margin_bound_kips": margin_bound,
                "stroke_used_mm": r.max_stroke_mm,
                "stroke_bound_mm": b.max_stroke_mm,
                "tolerance": tol,
                "within_tolerance_of_the_bound": "yes" if within else "no",
            }
        )
    return pd.DataFrame(rows)


def _night_row(run, setpoint: dict, wall_s: float) -> tuple[dict, pd.DataFrame]:
    """One night run's metrics and goals' verdicts, and its history every 10 s."""
    f = run.frame
    focus = f["focus_error_m"].to_numpy() - setpoint["focus_error_m"]
    tilt = f["tilt_rad"].to_numpy() / ARCSEC
    # each corner's tension (its cables' count times the per-cable tension), as the record reads its 5 kips
    per_corner = run.config.network.tiedowns_per_corner
    td = f[[c for c in f.columns if c.startswith("tension_per_real_cable_") and "tiedown" in c]].to_numpy()
    td = td * per_corner / KIP_N
    stroke_cols = [c for c in f.columns if c.startswith("stroke")]
    strokes = f[stroke_cols].to_numpy()
    decisions = run.extras.get("decisions", [])
    solve = [d["qp_solve_cpu_s"] for d in decisions] if _is_mpc(run) else []
    wall = [d["qp_solve_s"] for d in decisions] if _is_mpc(run) else []
    decide = [d["decide_s"] for d in decisions]
    # the filter's focus estimate against the quasi-static truth (the period's mean brought to the decision's time)
    # and against the instant's; its own sigma; the distomats' extra sigma its covariance matching found
    logged = [e for e in run.extras.get("estimates", []) if "focus_error_of_estimate_m" in e]
    est = [e["focus_error_of_estimate_m"] for e in logged]
    instant = [e["focus_error_of_estimate_instant_m"] for e in logged]
    sig = [e["focus_sigma_m"] for e in run.extras.get("estimates", [])]
    extra = [e["distomat_extra_sigma_m"] for e in run.extras.get("estimates", [])]
    focus_rms = float(np.sqrt(np.mean(focus**2)))
    row = {
        # the MPC's objective per sample (an error of 0.5 mm of focus or 10 arcsec of tilt costs 1), time-averaged:
        # what the bound minimises (control.bound)
        "objective": float(np.mean((focus / 0.5e-3) ** 2 + (tilt / 10.0) ** 2)),
        "focus_rms_mm": 1e3 * focus_rms,
        "focus_peak_mm": 1e3 * float(focus[np.argmax(np.abs(focus))]),
        "tilt_rms_arcsec": float(np.sqrt(np.mean(tilt**2))),
        "tilt_max_arcsec": float(tilt.max()),
        "pointing_rms_arcsec": float(np.sqrt(np.mean(f["pointing_error_arcsec"].to_numpy() ** 2))),
        "min_tiedown_kips": float(td.min()),
        "time_below_5_kips_s": float(np.sum(td.min(axis=1) < SLACK_N / KIP_N) * OUTPUT_STEP_S),
        "height_range_mm": 1e3 * float(np.ptp(f["platform_height_m"].to_numpy())),
        "max_stroke_mm": 1e3 * float(np.max(np.abs(strokes))) if stroke_cols else 0.0,
        "moves": int(sum(1 for d in decisions if d.get("moved"))),
        "max_solve_cpu_ms": 1e3 * max(solve) if solve else math.nan,
        "median_solve_cpu_ms": 1e3 * float(np.median(solve)) if solve else math.nan,
        "max_solve_wall_ms": 1e3 * max(wall) if wall else math.nan,
        "max_decision_ms": 1e3 * max(decide) if decide else math.nan,
        "estimate_focus_error_rms_mm": 1e3 * float(np.sqrt(np.mean(np.square(est)))) if est else math.nan,
        "estimate_focus_sigma_mm": 1e3 * float(np.sqrt(np.mean(np.square(sig)))) if sig else math.nan,
        "estimate_focus_error_instant_rms_mm": 1e3 * float(np.sqrt(np.mean(np.square(instant))))
        if instant
        else math.nan,
        "distomat_extra_sigma_mm": 1e3 * float(np.sqrt(np.mean(np.square(extra)))) if extra else math.nan,
        "wall_s": wall_s,
        "focus_goal": at_most(1e3 * focus_rms, 1e3 * GOAL_FOCUS_RMS_M, "focus error rms, mm"),
        "tilt_goal": at_most(float(tilt.max()), GOAL_TILT_ARCSEC, "tilt, arcsec, at every sample"),
        "tiedown_goal": at_least(float(td.min()), SLACK_N / KIP_N, "lowest tiedown, kips per corner"),
        "solve_goal": at_most(1e3 * max(solve), 1e3 * GOAL_SOLVE_S, "each QP solve, CPU ms") if solve else "",
    }
    keep = slice(None, None, int(round(10.0 / OUTPUT_STEP_S)))
    hist = pd.DataFrame(
        {
            "time_s": f["time_s"].to_numpy()[keep],
            "zenith_deg": f["zenith_deg"].to_numpy()[keep],
            "azimuth_deg": f["azimuth_deg"].to_numpy()[keep],
            "focus_mm": 1e3 * focus[keep],
            "tilt_arcsec": tilt[keep],
            "min_tiedown_kips": td.min(axis=1)[keep],
        }
    )
    for k in range(len(stroke_cols)):
        hist[f"stroke_t{k + 1}_mm"] = 1e3 * strokes[keep, k]
    return row, hist


def _is_mpc(run) -> bool:
    controller = (run.extras.get("operation") or {}).get("controller") or {}
    return controller.get("kind") == "Mpc"


def compute(quick: bool = False) -> OperationsResults:
    t0 = time.perf_counter()
    calibration = calibrate_dome()
    mass = float(calibration["value_kg"].iloc[0])
    cfg = scenario(mass)
    azimuths = SKY_AZIMUTHS_DEG[::3] if quick else SKY_AZIMUTHS_DEG
    zeniths = SKY_ZENITHS_DEG[::2] if quick else SKY_ZENITHS_DEG
    duration = 600.0 if quick else NIGHT_S
    gusts = WindField(mean=SteadyWind(speed_m_s=WIND_M_S), turbulence=Turbulence(intensity=INTENSITY, seed=0))
    winds = [("calm", SteadyWind(speed_m_s=0.0))] + ([] if quick else [(f"{WIND_M_S:g} m/s turbulent", gusts)])
    with Steps(
        "operations", total=len(azimuths) * len(zeniths) + sum(len(_runs(w == 0)) for w in range(len(winds))) + 1
    ) as steps:
        sky = pd.DataFrame(sky_rows(cfg, azimuths, zeniths, steps))
        rows, series, solves, setpoint = night_runs(cfg, duration, winds, steps)
    from arecibo_casadi.modal import modal_analysis

    table = modal_analysis(cfg, SteadyWind(speed_m_s=WIND_M_S)).table
    setpoint["heave_hz"] = float(table.loc[table["label"] == "heave", "frequency_hz"].iloc[0])
    setpoint["dome_mass_kg"] = mass
    # the temperature's own share of the night's drift: the static rise per kelvin with the jacks still (N43)
    from arecibo_casadi.control.jacks import static_jack_response

    setpoint["thermal_drift_mm"] = 1e3 * static_jack_response(cfg).height_per_kelvin_m * COOLING_K
    setpoint["duration_s"] = duration
    night = pd.DataFrame(rows)
    bound = bound_rows(cfg, duration)
    return OperationsResults(
        calibration=calibration,
        sky=sky,
        night=night,
        bound=bound,
        gaps=gap_rows(night, bound),
        series=pd.concat(series, ignore_index=True),
        solves=pd.DataFrame(solves),
        setpoint=setpoint,
        timings={"compute_s": time.perf_counter() - t0},
    )


def _sky_figure(res: OperationsResults, out: Path, plt) -> None:
    sky = res.sky
    az = sorted(sky["azimuth_deg"].unique())
    za = sorted(sky["zenith_deg"].unique())
    panels = (
        ("min_tiedown_kips", "lowest tiedown, kips per corner"),
        ("tilt_arcsec", "tilt, arcsec"),
        ("focus_change_mm", "focus change from the zenith, mm"),
        ("pointing_arcsec", "pointing error, arcsec"),
    )
    fig, axes = plt.subplots(2, 2, figsize=(10, 9), subplot_kw={"projection": "polar"})
    for ax, (col, title) in zip(axes.ravel(), panels, strict=True):
        grid = sky.pivot(index="zenith_deg", columns="azimuth_deg", values=col).loc[za, az].to_numpy()
        theta = np.radians(np.append(az, az[0] + 360.0))
        values = np.column_stack([grid, grid[:, :1]])
        mesh = ax.contourf(theta, za, values, levels=14, cmap="viridis")
        fig.colorbar(mesh, ax=ax, shrink=0.8)
        if col == "min_tiedown_kips":
            ax.contour(theta, za, values, levels=[SLACK_N / KIP_N], colors="red", linewidths=1.5)
        ax.set_title(title, fontsize=10)
        ax.set_rlabel_position(135)
    fig.suptitle(
        f"the dome over the sky ({res.setpoint['dome_mass_kg'] / 1e3:.1f} t, tiedowns locked at the zenith); "
        "angle: the arm's azimuth (model frame), radius: zenith angle, deg; red: 5 kips",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(out / "operations_sky.png", dpi=110)
    plt.close(fig)


def _night_figure(res: OperationsResults, out: Path, plt) -> None:
    s = res.series
    fig, axes = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    styles = {
        "none": "tab:gray",
        "tietrk": "tab:blue",
        "mpc": "tab:red",
        FASTER: "tab:orange",
        ESTIMATED: "tab:purple",
        ONCE: "tab:pink",
        SHORT: "tab:brown",
    }
    for (wind, name), g in s.groupby(["wind", "controller"], sort=False):
        ls = "-" if wind == "calm" else ":"
        t = g["time_s"] / 3600.0
        label = f"{name}, {wind}"
        axes[0].plot(t, g["focus_mm"], ls, color=styles[name], label=label, lw=1)
        axes[1].plot(t, g["tilt_arcsec"], ls, color=styles[name], lw=1)
        axes[3].plot(t, g["min_tiedown_kips"], ls, color=styles[name], lw=1)
        for k, c in enumerate(col for col in g.columns if col.startswith("stroke_t")):
            axes[2].plot(t, g[c], ls, color=styles[name], lw=1, alpha=1.0 - 0.25 * k)
    calm = s[s["wind"] == "calm"]
    first = calm[calm["controller"] == CONTROLLERS[0]]
    axes[4].plot(first["time_s"] / 3600.0, first["zenith_deg"], color="k", label="zenith angle")
    ax2 = axes[4].twinx()
    ax2.plot(first["time_s"] / 3600.0, first["azimuth_deg"] % 360.0, color="tab:green", label="azimuth")
    ax2.set_ylabel("arm azimuth, deg")
    axes[0].set_ylabel("focus error, mm")
    axes[1].set_ylabel("tilt, arcsec")
    axes[1].set_yscale("log")
    axes[2].set_ylabel("jack strokes, mm")
    axes[3].set_ylabel("lowest tiedown, kips")
    axes[3].axhline(SLACK_N / KIP_N, color="k", lw=0.8, ls="--")
    axes[4].set_ylabel("dome zenith angle, deg")
    axes[4].set_xlabel("time, h")
    axes[0].legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(out / "operations_night.png", dpi=110)
    plt.close(fig)


def _reading_lines(res: OperationsResults, jacks: Jacks) -> list[str]:
    """What the runs say, every number read from them (no explanation is typed that the numbers do not show)."""
    night, series = res.night, res.series
    calm = night[night["wind"] == "calm"].set_index("controller")
    lines = [
        f"Calm: without a controller the platform's height (the attachment plane's centre, what `tietrk` holds) "
        f"moves {calm.loc['none', 'height_range_mm']:.2f} mm over the night against the loop's dead band of "
        f"{1e3 * Tietrk.dead_band_m:.2f} mm; `tietrk` moved the jacks {calm.loc['tietrk', 'moves']} times and left a focus "
        f"error rms of {calm.loc['tietrk', 'focus_rms_mm']:.3g} mm ({calm.loc['none', 'focus_rms_mm']:.3g} mm "
        "without it), with the platform tilting by up to "
        f"{calm.loc['tietrk', 'tilt_max_arcsec']:.0f} arcsec, which `tietrk` does not control: the focus at the "
        "feed is not the height `tietrk` reads.",
        "",
    ]
    drift = res.setpoint["thermal_drift_mm"]
    implied = abs(drift) / (1e3 * Tietrk.dead_band_m)
    lines += [
        f"The evening's {-COOLING_K * 9 / 5:g} F of cooling alone raises the platform by {drift:.1f} mm with the "
        f"jacks still ({drift / 25.4 / (-COOLING_K * 9 / 5):.3f} in/F: docs/results/record.md compares it with the "
        f"observatory's 1 inch per 5 F): {implied:.0f} dead bands, so a loop that followed only the temperature "
        f"would move about {implied:.0f} times; `tietrk` moved {calm.loc['tietrk', 'moves']} times in its "
        f"{int(res.setpoint['duration_s'] // Tietrk.period_s)} decisions (one every {Tietrk.period_s:g} s).",
        "",
    ]
    lines += _exceedance_lines(series, "mpc", jacks)
    if FASTER in calm.index:
        lines += _exceedance_lines(series, FASTER, Jacks(rate_m_s=FASTER_JACKS * jacks.rate_m_s))
        lines += [
            f"With jacks {FASTER_JACKS:g} times faster the MPC's focus error rms is "
            f"{calm.loc[FASTER, 'focus_rms_mm']:.3g} mm and its tilt at most {calm.loc[FASTER, 'tilt_max_arcsec']:.0f} "
            f"arcsec (against {calm.loc['mpc', 'focus_rms_mm']:.3g} mm and {calm.loc['mpc', 'tilt_max_arcsec']:.0f} "
            f"arcsec): {FASTER_JACKS:g} times the assumed speed changes the focus error rms by "
            f"{100 * (calm.loc[FASTER, 'focus_rms_mm'] / calm.loc['mpc', 'focus_rms_mm'] - 1):+.0f} % and the "
            f"largest tilt by {100 * (calm.loc[FASTER, 'tilt_max_arcsec'] / calm.loc['mpc', 'tilt_max_arcsec'] - 1):+.0f} %.",
            "",
        ]
    windy = series[series["wind"] != "calm"]
    if len(windy):
        rows = []
        for name in CONTROLLERS:
            a = series[(series["wind"] == "calm") & (series["controller"] == name)]["focus_mm"].to_numpy()
            b = windy[windy["controller"] == name]["focus_mm"].to_numpy()
            rows.append((name, float(np.sqrt(np.mean((b - a) ** 2)))))
        parts = ", ".join(f"{name} {value:.3g} mm" for name, value in rows)
        heave_hz = res.setpoint["heave_hz"]
        part = rows[-1][1]
        lines += [
            f"Under {WIND_M_S:g} m/s turbulent wind the focus error's part from the wind (the rms of the windy "
            f"history less the calm one, every 10 s): {parts}. Following {part:.3g} mm at the platform's heave "
            f"({heave_hz:.3g} Hz, `modal_analysis` of this configuration at {WIND_M_S:g} m/s) would take jack "
            f"speeds of order 2 pi f x = {2 * math.pi * heave_hz * part:.3g} mm/s against the jacks' "
            f"{1e3 * jacks.rate_m_s:.3g} mm/s.",
            "",
        ]
    lines.append(
        "The masses, the jacks' travel and rate are assumptions or fits (N40, N41): another dome mass, a "
        "counterweighting carriage house or other jacks change these numbers."
    )
    return lines


def _exceedance_lines(series: pd.DataFrame, name: str, jacks: Jacks) -> list[str]:
    """Where a calm MPC run misses the tilt goal, and what binds there: the tiedowns' floor or the jacks' speed."""
    run = series[(series["controller"] == name) & (series["wind"] == "calm")]
    if not len(run):
        return []
    over = (run["tilt_arcsec"] > GOAL_TILT_ARCSEC).to_numpy()
    if not over.any():
        return [f"The run '{name}' keeps the tilt within {GOAL_TILT_ARCSEC:g} arcsec at every sample.", ""]
    floor = (jacks.min_tension_n + Mpc().tension_margin_n) / KIP_N  # the MPC's floor with its margin
    at_floor = (run["min_tiedown_kips"] < floor + 1.0).to_numpy()
    strokes = run[[c for c in run.columns if c.startswith("stroke_t")]].to_numpy() / 1e3
    speed = np.zeros(len(run))
    speed[1:] = np.max(np.abs(np.diff(strokes, axis=0)), axis=1) / np.diff(run["time_s"].to_numpy())
    at_rate = speed >= 0.9 * jacks.rate_m_s
    n = int(over.sum())
    return [
        f"The run '{name}' (calm) exceeds {GOAL_TILT_ARCSEC:g} arcsec at {n} of {len(run)} samples (every 10 s). "
        f"At {int((over & at_floor).sum())} of them the lowest tiedown is within 1 kip of the MPC's floor "
        f"({floor:g} kips with the margin: levelling would need that corner pushed up, and a cable cannot push); "
        f"at {int((over & at_rate & ~at_floor).sum())} others a jack moves at 90 % or more of its speed; "
        f"{int((over & ~at_rate & ~at_floor).sum())} are neither.",
        "",
    ]


def _sky_lines(res: OperationsResults) -> list[str]:
    sky = res.sky
    slack = sky[sky["slack"]]
    worst = sky.loc[sky["min_tiedown_kips"].idxmin()]
    return [
        "## Loads and pointing over the sky",
        "",
        "![sky maps](operations_sky.png)",
        "",
        f"{len(sky)} static states (`solve_equilibrium` at each arm azimuth and dome zenith angle). Slack (below 5 "
        f"kips per corner, the sum of its cables) at {len(slack)} of them; the lowest tiedown {worst['min_tiedown_kips']:.2f} kips at "
        f"azimuth {worst['azimuth_deg']:g}, zenith {worst['zenith_deg']:g} deg. The largest cable utilisation over "
        f"the sky: {sky['max_utilisation'].max():.4f} ({sky.loc[sky['max_utilisation'].idxmax(), 'most_utilised']}); "
        f"at the zenith {sky[sky['zenith_deg'] == 0]['max_utilisation'].max():.4f}. `pointing_massless_arcsec` is "
        "the same pose with a massless dome: the pointing error of the static height alone (the model hangs the "
        "platform a little off the design sphere); the difference is the dome's weight.",
        "",
        markdown_table(
            sky[
                [
                    "azimuth_deg",
                    "zenith_deg",
                    "tiedown_t1_kips",
                    "tiedown_t2_kips",
                    "tiedown_t3_kips",
                    "slack",
                    "max_utilisation",
                    "tilt_arcsec",
                    "focus_change_mm",
                    "pointing_arcsec",
                    "pointing_massless_arcsec",
                ]
            ],
            ".4g",
        ),
        "",
        "**Beside the record.** The issue describes the observatory's logged tiedown tensions changing by tens "
        "of kips as the dome swept in zenith angle; the logs themselves were not found in the stored material, "
        "so no number of ours is set beside one. What the maps show against the record's words: the tiedowns' "
        f"swing over the sky here is {sky['min_tiedown_kips'].max() - sky['min_tiedown_kips'].min():.1f} kips per "
        "corner (lowest tiedown), and the slack states lie where the record puts them, with the dome "
        "at high zenith angle in front of a corner. Both follow from the fit above, so neither is an agreement.",
        "",
    ]


def _night_lines(res: OperationsResults, jacks: Jacks) -> list[str]:
    night = res.night
    goals = night[["wind", "controller", "focus_goal", "tilt_goal", "tiedown_goal", "solve_goal"]]
    metrics = night.drop(columns=["focus_goal", "tilt_goal", "tiedown_goal", "solve_goal"])
    s_calm = res.series[(res.series["wind"] == "calm") & (res.series["controller"] == "none")]
    za0 = float(s_calm["zenith_deg"].iloc[0])
    return [
        f"## A night: tracking {res.setpoint['duration_s'] / 3600:.2f} h under a cooling of 10 F",
        "",
        "![the night](operations_night.png)",
        "",
        f"The dome follows a source of declination {DECLINATION_DEG:.3f} deg through its transit "
        f"(`control.track.source_track`: {res.setpoint['duration_s']:g} s, zenith angle {za0:.1f} -> "
        f"{s_calm['zenith_deg'].min():.1f} -> {s_calm['zenith_deg'].iloc[-1]:.1f} deg, the arm turning through "
        f"{np.ptp(s_calm['azimuth_deg']):.0f} deg, north taken at +y), within the observatory's slew rates (0.4 "
        f"deg/s azimuth, 0.04 deg/s zenith); the cables cool by {-COOLING_K:.3f} K over the night. Jacks: travel "
        f"{1e3 * jacks.travel_m:.0f} mm, {jacks.max_force_n / 1e3:.0f} kN per jack, "
        f"{1e6 * jacks.rate_m_s:.1f} um/s (N40: the travel and the rate are assumptions). Controllers:",
        "",
        "- none: the jacks stay locked where they were set at the zenith;",
        "- `tietrk`: the observatory's loop (every 120 s; outside a 0.05 in dead band all three jacks move together "
        "to bring the platform's height back, a move of at least 45 s);",
        "- `mpc`: `control.mpc.Mpc`, a QP on the quasi-static model linearised in the strokes (relinearised at "
        f"the decision's pose every {RELINEARISE_EVERY} decisions), preview of the schedule, every "
        f"{Mpc.period_s:g} s over {LOOKAHEAD_KNOTS[-1]} decisions ahead on {len(LOOKAHEAD_KNOTS)} knots "
        f"({', '.join(map(str, LOOKAHEAD_KNOTS))}), solved by CasADi's conic interface ({MPC_SOLVER}), tiedowns' "
        f"floor soft ({SLACK_N / KIP_N:g} kips a corner + {Mpc.tension_margin_n / KIP_N:g} kips margin); "
        f"`{ONCE}` and `{SHORT}` (every decision a knot; calm) change one of these; `{FASTER}` (calm) the jacks; `{ESTIMATED}` what the "
        "MPC reads (below).",
        "",
        "Both controllers set the jacks for the start before the run (the observatory set up before a source "
        "rose); without a controller they stay as set at the zenith. Focus error: from the set point (the still-air "
        "static state with the dome at the zenith at the night's start temperature; its own focus error against the "
        f"design sphere, {1e3 * res.setpoint['focus_error_m']:.1f} mm, is the model's static height offset and "
        "is taken out).",
        "",
        markdown_table(metrics, ".4g"),
        "",
        "Goals of the optimal controller (issue 26), each verdict computed. The solve times are measured inside the "
        "run on a shared machine: a QP solve's CPU time (the goal's), its wall time beside it (other processes "
        "ran during the regeneration), and `max_decision_ms` the whole decision with the model's predictions of "
        "the schedule (static solves a controller on site would compute before the night): measurements, not a "
        "benchmark. The controllers read the mean of their measurements since their last decision (an averaged sensor).",
        "",
        markdown_table(goals, ".4g"),
        "",
    ]


def _bound_lines(res: OperationsResults) -> list[str]:
    """The controllers against the physical bound (issue 36 item 1): every number from the two tables."""
    b = res.bound[res.bound.jacks == "as assumed"].set_index("objective")
    g = res.gaps
    mpc = g[g.controller == "mpc"]
    within = int((mpc.within_tolerance_of_the_bound == "yes").sum())
    est = g[g.controller == ESTIMATED]
    within_est = int((est.within_tolerance_of_the_bound == "yes").sum())
    night = res.night[res.night.controller == ESTIMATED]
    return [
        "## Against the physical bound",
        "",
        f"The best any jack controller can do on the calm night (`control.bound`: the whole night's strokes chosen "
        f"at once with full knowledge of the track and the temperature, every {BOUND_STEP_S:g} s, on the still-air "
        "static model relinearised in the strokes at every grid time, within the jacks' travel, rate, force and "
        "tiedown floor, the floor hard), for the MPC's own objective (0.5 mm of focus or 10 arcsec of tilt cost 1) and for each "
        "metric alone:",
        "",
        markdown_table(res.bound, ".4g"),
        "",
        f"Focus alone can be held to {b.loc['focus', 'focus_rms_mm']:.3g} mm rms only by tilting the platform "
        f"{b.loc['focus', 'tilt_rms_arcsec']:.0f} arcsec rms; the tilt alone to {b.loc['tilt', 'tilt_rms_arcsec']:.3g} "
        f"arcsec at {b.loc['tilt', 'focus_rms_mm']:.3g} mm of focus. Issue 26's goals against these floors: 0.5 mm "
        f"of focus rms is {'beyond' if b.loc['focus', 'focus_rms_mm'] > 0.5 else 'within'} what any jack "
        f"controller can reach on this night, 10 arcsec of tilt rms "
        f"{'beyond' if b.loc['tilt', 'tilt_rms_arcsec'] > 10 else 'within'} it. In wind the bound adds what the "
        "wind adds to the uncontrolled night (no jack follows the platform's modes): the focus and tilt variance, "
        "and the kips the wind takes from its lowest corner (taken at the uncontrolled night's lowest instant: an "
        "approximation). Every run against the bound of the MPC's objective with its own jacks:",
        "",
        markdown_table(g, ".4g"),
        "",
        f"Goal (issue 36): the optimal controller within {100 * BOUND_TOLERANCE:g} % of the bound on focus rms and "
        f"on the lowest tiedown's margin above {SLACK_N / KIP_N:g} kips (no lower than the bound's less "
        f"{100 * BOUND_TOLERANCE:g} % of its magnitude): met in {within} of {len(mpc)} MPC runs.",
        "",
        *_gap_cause_lines(g, res.night),
        "### Reading what the observatory read",
        "",
        f"`{ESTIMATED}`: the MPC reads the distomats (the corners' heights every "
        f"{Sensors().distomat_period_s:g} s, {1e3 * Sensors().distomat_sigma_m:g} mm) and the load cells "
        f"(every second, {Sensors().load_cell_sigma_n / KIP_N:g} kips, an assumption) through a Kalman filter on "
        "the quasi-static model (`control.estimator`, docs/model.md N46), instead of the true outputs. The filter's "
        "focus estimate at each decision against the quasi-static truth (the true state's mean over the period, "
        "brought to the decision's time by half the model's change; rms), the error the filter itself expects (its "
        "sigma, rms), the estimate against the instant's truth (which carries the platform's vibration in wind, "
        "which no estimate of jacks that move over minutes follows), the extra sigma its covariance matching found "
        "in the distomats' readings (an instant of the vibrating platform; N50; rms over the decisions) and the "
        "run's focus error rms:",
        "",
        markdown_table(
            night[
                [
                    "wind",
                    "estimate_focus_error_rms_mm",
                    "estimate_focus_sigma_mm",
                    "estimate_focus_error_instant_rms_mm",
                    "distomat_extra_sigma_mm",
                    "focus_rms_mm",
                ]
            ],
            ".4g",
        ),
        "",
        f"Goal (issue 36): with the estimator within {100 * ESTIMATOR_TOLERANCE:g} % of the bound on focus rms and "
        f"on the lowest tiedown's margin: met in {within_est} of {len(est)} runs.",
        "",
    ]


def _gap_cause_lines(g: pd.DataFrame, night: pd.DataFrame) -> list[str]:
    """What the calm MPC's gap to the bound comes from, tested by the runs that change one thing: its model
    relinearised along the track or linearised once, its look-ahead the night's or 10 decisions (every number from
    the gaps table)."""
    calm = g[g.wind == "calm"].set_index("controller")
    if not {"mpc", ONCE, SHORT} <= set(calm.index):
        return []
    gap = calm["focus_gap_mm"]
    solve = night[night.wind == "calm"].set_index("controller")["median_solve_cpu_ms"]
    base = Mpc(knots=LOOKAHEAD_KNOTS)
    relin, horizon = gap[ONCE] - gap["mpc"], gap[SHORT] - gap["mpc"]
    # a change explains a part of the gap where it moves it by more than this share of it
    said = 0.05
    reading = [
        f"{name} narrows the gap by {part:.3g} mm, {100 * part / ref:.0f} % of the gap without it "
        f"({'a part of it' if abs(part) > said * abs(ref) else 'no part of it'})"
        for name, part, ref in (
            ("relinearising", relin, gap[ONCE]),
            ("looking over the night", horizon, gap[SHORT]),
        )
    ]
    return [
        f"What the calm MPC's focus gap of {gap['mpc']:.3g} mm comes from, one change at a time: linearised once at "
        f"the start instead of every {RELINEARISE_EVERY} decisions its gap is {gap[ONCE]:.3g} mm; looking "
        f"{SHORT_HORIZON} decisions ({SHORT_HORIZON * base.period_s / 60:g} min) ahead instead of "
        f"{LOOKAHEAD_KNOTS[-1]} ({LOOKAHEAD_KNOTS[-1] * base.period_s / 60:g} min on {base.horizon} knots) it is "
        f"{gap[SHORT]:.3g} mm. By the criterion (a change explains a part where it moves the gap by more than "
        f"{100 * said:g} % of it): {reading[0]}; {reading[1]}. "
        f"The jacks need {Jacks().travel_m / Jacks().rate_m_s / 3600:.3g} h to cross their travel at the assumed "
        "speed; the bound knows the whole night. The QP solves in "
        f"{solve['mpc']:.3g} ms (median CPU; {solve[SHORT]:.3g} ms {SHORT_HORIZON} decisions ahead).",
        "",
    ]


def present(res: OperationsResults, out: Path, command: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in ("calibration", "sky", "night", "series", "solves", "bound", "gaps"):
        getattr(res, name).to_csv(out / f"operations_{name}.csv", index=False)
    _sky_figure(res, out, plt)
    _night_figure(res, out, plt)
    jacks = Jacks()
    lines = [
        "# The telescope in operation: the dome over the sky, and a night under two jack controllers",
        "",
        f"Generated by `{command}` in {res.timings['compute_s']:.0f} s by `arecibo_casadi.studies.operations."
        f"compute`. The telescope as the record describes it (`{PRESET}`, docs/model.md N34), tiedowns locked "
        "where they were set with the dome at the zenith (N28, N40). The instruments are parameters of the one "
        "graph (`instruments.*`, N40): the feed is the dome's point on the arm's rail (radius 133.21 m, its centre "
        "116.42 m above the attachment plane), the beam runs from it through the dish's centre of curvature.",
        "",
        "## The dome's mass: fitted, not found",
        "",
        "No mass of the dome, the carriage house or the arm was found in the stored material (docs/model.md N40). "
        "The one thing the record says about their weight: a tiedown loses tension 'when the dome (at high za) "
        "passes in front of' it (naic.edu/~phil/td/adjustTdNuts_dec07.html). Read as: the tiedowns in front of "
        f"the dome at {HIGH_ZENITH_DEG:g} deg (NAIC's upper zenith angle) come down to the observatory's 5 kips, "
        "read per corner as the observatory's tensions are (the sum of a corner's two cables: "
        "naic.edu/~phil/optics/cables/cablecatenary_mar06.html; issue 35 item 4: before, per cable), "
        "the dome's mass is fitted to it, the carriage house and the arm left massless (their moments, about the "
        "arm's axis, would add to or offset the dome's: the fitted mass is the dome's unbalanced share). "
        "It is a calibration, not an agreement.",
        "",
        markdown_table(res.calibration, ".4g"),
        "",
        *_sky_lines(res),
        *_night_lines(res, jacks),
        *_bound_lines(res),
        "## What this does and does not say",
        "",
        *_reading_lines(res, jacks),
        "",
    ]
    path = out / "operations.md"
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    args = single_study_arguments(__doc__, argv)
    path = present(compute(quick=args.quick), args.out, study_command("operations", args))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
