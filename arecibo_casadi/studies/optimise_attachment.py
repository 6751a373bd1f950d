"""Optimising the cable-platform attachment radius (section 7.6) with IPOPT, checked by brute force and wind runs.

Writes ``optimise_attachment.md`` into its output folder (``--out``), CSV tables and
``pareto_attachment.png``:

* the optimum of the default problem (10 m/s, worst case over 0, 30, 60 deg,
  equal weights on error/e_ref and tilt/beta_ref, safety factor 1.4 on table
  7.5's breaking strength, tower-top motion <= 50.8 mm);
* the objective over a brute-force sweep of the radius (rootfinder only);
* the Pareto front of error against tilt by epsilon constraints (IPOPT), with
  the thesis's radii 20, 30, 38, 50 m marked;
* the weighted-sum optimum as the tilt weight varies;
* the gradient d(objective)/d(radius) by the implicit function theorem against
  a central difference;
* the optimum and front points rerun as 70 s wind runs (RK4), their averages
  against the steady-equilibrium figures the optimiser used;
* the radius against the rms error in turbulent wind (issue 27 item 5): the objective with the frequency-domain
  rms in place of the static figures, its optimum beside the static one, and both checked by Monte Carlo over
  gust seeds on the sweep engine.

    arecibo study optimise_attachment
    arecibo study optimise_attachment --quick --out /tmp/opt
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from arecibo_casadi import SteadyWind, original, solve_equilibrium  # noqa: E402
from arecibo_casadi.optimise import (  # noqa: E402
    AttachmentProblem,
    evaluate,
    objective_gradient,
    optimise_attachment,
    reference_values,
)
from arecibo_casadi.report.tables import markdown_table  # noqa: E402
from arecibo_casadi.simulate import simulate  # noqa: E402
from arecibo_casadi.studies import single_study_arguments  # noqa: E402

THESIS_RADII = (20.0, 30.0, 38.01, 50.0)


@dataclass
class AttachmentResults:
    """What the attachment study computes: the optimum, the sweep, the Pareto front, the weighted sums, the
    derivative check and the dynamic validation (no figures, no markdown)."""

    config: object  #: the AreciboConfig optimised (original)
    problem: AttachmentProblem
    refs: object  #: the reference error and tilt at 38.01 m
    opt: object  #: the optimiser's result at equal weights
    radii: np.ndarray  #: the brute-force grid, m
    brute: pd.DataFrame  #: the objective and its parts over the grid and the thesis's radii
    best: pd.Series  #: the grid's best row
    front: pd.DataFrame  #: the Pareto front (epsilon constraint on the tilt)
    ws: pd.DataFrame  #: the optimum against the tilt weight
    grads: pd.DataFrame  #: implicit-function derivative against central differences
    checks: pd.DataFrame  #: wind runs at the optimum and front points against the steady values
    duration: float  #: the wind runs' length, s
    t_start: float  #: perf_counter at the start of compute
    turbulent: dict  #: the turbulent objective: curve, optima per weight, the Monte Carlo check (compute_turbulent)


def compute(quick: bool = False) -> AttachmentResults:
    """The attachment-radius optimisation of section 7.6 and its checks."""
    t_start = time.perf_counter()
    config = original()
    problem = AttachmentProblem()
    refs = reference_values(config, problem)
    opt = optimise_attachment(config, problem, references=refs)

    # brute force over the radius
    radii = np.linspace(15.0, 55.0, 9 if quick else 81)
    brute = pd.DataFrame(
        [
            {k: v for k, v in evaluate(config, problem, float(r), refs).items() if k != "per_direction"}
            for r in sorted(set(radii.tolist()) | set(THESIS_RADII))
        ]
    )
    best = brute.loc[brute.objective.idxmin()]
    front = _pareto_front(config, refs, brute, quick)
    ws = _weighted_sums(config, refs, quick)
    grads = _derivative_check(config, problem, refs)
    duration = 10.0 if quick else 70.0
    checks = _dynamic_validation(config, problem, refs, opt, front, duration)
    turbulent = compute_turbulent(config, opt.attach_radius_m, quick)
    return AttachmentResults(
        config, problem, refs, opt, radii, brute, best, front, ws, grads, checks, duration, t_start, turbulent
    )


def _rest_factor(config) -> float:
    """The factor of safety of the design at rest: the breaking strength over the largest tension per real cable."""
    from arecibo_casadi.equilibrium import solve_equilibrium

    return 1.0 / float(solve_equilibrium(config).max_utilisation["utilisation"])


def _pareto_front(config, refs, brute: pd.DataFrame, quick: bool) -> pd.DataFrame:
    """The worst error minimised subject to the worst tilt at most each cap (epsilon constraint)."""
    # Pareto front: minimise the worst error subject to worst tilt <= cap
    lo_tilt = float(brute.tilt_rad.min())
    hi_tilt = float(brute.tilt_rad.max())
    caps = np.linspace(lo_tilt * 1.0005, hi_tilt, 6 if quick else 24)
    front = []
    for cap in caps:
        pr = AttachmentProblem(tilt_cap_rad=float(cap))
        o = optimise_attachment(config, pr, references=refs, initial_radius_m=55.0)
        front.append(
            {
                "tilt_cap_rad": cap,
                "attach_radius_m": o.attach_radius_m,
                "error_in_fp_m": o.error_in_fp_m,
                "tilt_rad": o.tilt_rad,
                "iterations": o.iterations,
                "solve_time_s": o.solve_time_s,
            }
        )
    return pd.DataFrame(front)


def _weighted_sums(config, refs, quick: bool) -> pd.DataFrame:
    # weighted sums
    weights = [0.5, 0.7, 0.75, 0.8, 0.9, 1.0, 1.5] if not quick else [0.5, 1.0]
    ws = []
    for w in weights:
        o = optimise_attachment(config, AttachmentProblem(weight_tilt=w), references=refs)
        ws.append({"weight_tilt": w, "attach_radius_m": o.attach_radius_m, "objective": o.objective})
    return pd.DataFrame(ws)


def _derivative_check(config, problem, refs) -> pd.DataFrame:
    """The implicit-function gradient of the objective against a central difference."""
    # derivative check
    grads = []
    for r in (25.0, 42.0):
        h = 1e-3
        fd = (
            evaluate(config, problem, r + h, refs)["objective"] - evaluate(config, problem, r - h, refs)["objective"]
        ) / (2 * h)
        ift = objective_gradient(config, problem, r, refs)
        grads.append(
            {
                "attach_radius_m": r,
                "ift_per_m": ift,
                "central_difference_per_m": fd,
                "relative_gap": abs(ift - fd) / abs(fd),
            }
        )
    return pd.DataFrame(grads)


def _dynamic_validation(config, problem, refs, opt, front: pd.DataFrame, duration: float) -> pd.DataFrame:
    """Wind runs at the optimum and three front points, in the direction of the worst case, against the steady
    equilibrium the optimiser used; and the same damped to rest."""
    # dynamic validation: 70 s wind runs at the optimum and front points, direction of the worst case
    checks = []
    picks = [opt.attach_radius_m] + [float(front.attach_radius_m.iloc[i]) for i in (0, len(front) // 2, len(front) - 1)]
    for r in picks:
        cfg = config.replace(**{"platform.attach_radius_m": r})
        eq0 = solve_equilibrium(cfg)
        fig = evaluate(config, problem, r, refs)
        worst = max(fig["per_direction"], key=lambda d: d["error_in_fp_m"])
        wind = SteadyWind(speed_m_s=problem.wind_speed_m_s, direction_deg=worst["direction_deg"])
        run = simulate(cfg, wind, duration, integrator="rk4", reference=eq0)
        damped = simulate(cfg, wind, 40.0, integrator="rk4", reference=eq0, extra_damping_per_s=0.5)
        late = damped.frame[damped.frame.time_s > 30.0]
        checks.append(
            {
                "attach_radius_m": r,
                "direction_deg": worst["direction_deg"],
                "steady_error_in_fp_m": worst["error_in_fp_m"],
                "run_avg_error_in_fp_m": run.indicators.loc["error_in_fp_m", "avg"],
                "run_vs_steady": run.indicators.loc["error_in_fp_m", "avg"] / worst["error_in_fp_m"] - 1,
                "damped_late_error_in_fp_m": float(late.error_in_fp_m.mean()),
                "damped_vs_steady": float(late.error_in_fp_m.mean()) / worst["error_in_fp_m"] - 1,
                "steady_tilt_rad": worst["tilt_rad"],
                "damped_late_tilt_rad": float(late.tilt_rad.mean()),
            }
        )
    return pd.DataFrame(checks)


#: the turbulent case of the comparison: the static problem's 10 m/s along x, intensity 0.1 (von Karman, 150 m)
TURBULENT_WIND = SteadyWind(speed_m_s=10.0)
TURBULENT_INTENSITY = 0.1


def compute_turbulent(config, static_radius_m: float, quick: bool = False) -> dict:
    """The attachment radius against the rms error in turbulent wind: the spectral objective over the radius, its
    optimum per tilt weight, and a Monte Carlo check at the thesis's radius, the static and the turbulent optimum
    (the objective of each from the seeds, with a bootstrap interval of its difference to the thesis's radius)."""
    from arecibo_casadi.model.wind import Turbulence
    from arecibo_casadi.optimise import optimise_attachment_turbulent, turbulent_error
    from arecibo_casadi.sweep import run_sweep

    turbulence = Turbulence(intensity=TURBULENT_INTENSITY)
    curve = pd.DataFrame(
        [
            turbulent_error(config, float(r), TURBULENT_WIND, turbulence)
            for r in np.linspace(15.0, 55.0, 9 if quick else 41)
        ]
    )
    optima = pd.DataFrame(
        [
            {"weight_tilt": w, **optimise_attachment_turbulent(config, TURBULENT_WIND, turbulence, weight_tilt=w)}
            for w in ((1.0,) if quick else (0.25, 0.5, 1.0, 1.5))
        ]
    )
    ref = optima.iloc[0]
    curve["objective"] = curve.rms_error_in_fp_m / ref.reference_rms_error_in_fp_m + (
        curve.rms_tilt_rad / ref.reference_rms_tilt_rad
    )
    turbulent_radius = float(optima[optima.weight_tilt == 1.0].attach_radius_m.iloc[0])
    radii = [38.01, float(static_radius_m)]
    if abs(turbulent_radius - static_radius_m) > 0.05:  # one Monte Carlo where the two optima coincide
        radii.append(turbulent_radius)
    seeds, spin_up, duration = (3, 10.0, 30.0) if quick else (16, 600.0, 600.0)
    cases = pd.DataFrame(
        [
            {
                "preset": config.name,
                "platform.attach_radius_m": r,
                "wind_speed_m_s": TURBULENT_WIND.speed_m_s,
                "turbulence_intensity": TURBULENT_INTENSITY,
                "seed": s,
                "gust_synthesis": "series",
                "duration_s": spin_up + duration,
                "statistics_from_s": spin_up,
                "integrator": "radau5-adaptive",
                "jit": True,
                "start": "mean_wind",
                "outputs": "all",
            }
            for r in radii
            for s in range(seeds)
        ]
    )
    runs = run_sweep(cases, progress=False, description="attachment Monte Carlo")
    check = _monte_carlo_objective(runs, ref, radii, config)
    return {
        "curve": curve,
        "optima": optima,
        "check": check,
        "runs": runs,
        "seeds": seeds,
        "duration_s": duration,
        "spin_up_s": spin_up,
        "static_radius_m": static_radius_m,
        "turbulent_radius_m": turbulent_radius,
    }


def _objective_of_seeds(grp: pd.DataFrame, ref) -> tuple[float, float, float]:
    """(rms in-plane error, rms tilt, objective) from a radius's seeds: the mean of the seeds' variances."""
    e = math.sqrt(float(np.mean(grp.cm_x_m_rms**2 + grp.cm_y_m_rms**2)))
    b = math.sqrt(float(np.mean(grp.phi_rad_rms**2 + grp.theta_rad_rms**2)))
    return e, b, e / ref.reference_rms_error_in_fp_m + b / ref.reference_rms_tilt_rad


def _monte_carlo_objective(runs: pd.DataFrame, ref, radii, config) -> pd.DataFrame:
    from arecibo_casadi.model.wind import Turbulence
    from arecibo_casadi.optimise import turbulent_error

    ok = runs[runs.error == ""]
    groups = {r: ok[np.isclose(ok["platform.attach_radius_m"], r)] for r in radii}
    base = groups[38.01]
    rng = np.random.default_rng(0)
    rows = []
    for r, grp in groups.items():
        e, b, obj = _objective_of_seeds(grp, ref)
        spec = turbulent_error(config, r, TURBULENT_WIND, Turbulence(intensity=TURBULENT_INTENSITY))
        diffs = []
        for _ in range(1000):  # bootstrap over the seeds (each radius ran the same seeds: resample them together)
            pick = rng.integers(0, len(grp), len(grp))
            diffs.append(_objective_of_seeds(base.iloc[pick], ref)[2] - _objective_of_seeds(grp.iloc[pick], ref)[2])
        lo, hi = np.percentile(diffs, [2.5, 97.5])
        rows.append(
            {
                "attach_radius_m": r,
                "seeds": len(grp),
                "mc_rms_error_in_fp_m": e,
                "spectral_rms_error_in_fp_m": spec["rms_error_in_fp_m"],
                "mc_rms_tilt_rad": b,
                "spectral_rms_tilt_rad": spec["rms_tilt_rad"],
                "mc_objective": obj,
                "spectral_objective": spec["rms_error_in_fp_m"] / ref.reference_rms_error_in_fp_m
                + spec["rms_tilt_rad"] / ref.reference_rms_tilt_rad,
                "gain_over_38m_lo": float(lo),
                "gain_over_38m_hi": float(hi),
                "monte_carlo_says": "no change (the thesis's radius)"
                if np.isclose(r, 38.01)
                else "better than 38.01 m"
                if lo > 0
                else "worse than 38.01 m"
                if hi < 0
                else "cannot tell from 38.01 m",
            }
        )
    return pd.DataFrame(rows)


def present(res: AttachmentResults, out, quick: bool) -> int:
    """The CSV tables, the Pareto figure and ``optimise_attachment.md`` of a :class:`AttachmentResults`."""
    res.brute.to_csv(out / "attachment_sweep.csv", index=False)
    res.front.to_csv(out / "attachment_pareto.csv", index=False)
    res.checks.to_csv(out / "attachment_validation.csv", index=False)
    _pareto_figure(res, out / "pareto_attachment.png")
    md = [
        *_head_lines(res, quick),
        *_optimum_lines(res),
        *_pareto_lines(res),
        *_validation_lines(res),
        *_turbulent_section(res.turbulent, res.opt.attach_radius_m, out),
        f"Total run time of this script: {time.perf_counter() - res.t_start:.1f} s.",
        "",
    ]
    (out / "optimise_attachment.md").write_text("\n".join(md))
    print(f"wrote {out / 'optimise_attachment.md'}")
    return 0


def _pareto_figure(res: AttachmentResults, path) -> None:
    """Error against tilt: the brute-force sweep, the Pareto front, the thesis's radii and the optimum."""
    brute, front, opt = res.brute, res.front, res.opt
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(brute.error_in_fp_m * 1e3, brute.tilt_rad * 1e6, color="0.7", lw=1, label="brute-force sweep 15-55 m")
    ax.plot(
        front.error_in_fp_m * 1e3, front.tilt_rad * 1e6, "o", ms=4, label="Pareto front (IPOPT, epsilon constraint)"
    )
    for r in THESIS_RADII:
        row = brute.loc[(brute.attach_radius_m - r).abs().idxmin()]
        ax.plot(row.error_in_fp_m * 1e3, row.tilt_rad * 1e6, "s", color="C3")
        ax.annotate(
            f"{r:g} m", (row.error_in_fp_m * 1e3, row.tilt_rad * 1e6), textcoords="offset points", xytext=(6, 4)
        )
    ax.plot(
        opt.error_in_fp_m * 1e3,
        opt.tilt_rad * 1e6,
        "*",
        ms=14,
        color="C2",
        label=f"optimum, equal weights ({opt.attach_radius_m:.1f} m)",
    )
    ax.set_xlabel("worst error in the focal plane [mm]")
    ax.set_ylabel("worst tilt [micro-rad]")
    ax.set_title("attachment radius: error against tilt, 10 m/s, directions 0/30/60 deg", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _head_lines(res: AttachmentResults, quick: bool) -> list[str]:
    refs = res.refs
    return [
        "# Optimising the attachment radius (section 7.6)",
        "",
        "Generated by `arecibo study optimise_attachment" + (" --quick" if quick else "") + "`. "
        "Original, 5 elements per cable. The programme (see `arecibo_casadi/optimise.py`) has the equilibrium "
        "equations of the zero-wind state and of each design-wind direction as constraints, the radius as the design "
        "variable, and IPOPT with exact derivatives from CasADi. Objective: worst case over the directions 0, 30 and "
        "60 deg (three-fold symmetry makes 0-60 deg cover every direction) of error/e_ref + w tilt/tilt_ref at 10 m/s, "
        f"with e_ref = {refs[0]:.4e} m and tilt_ref = {refs[1]:.4e} rad the worst values at 38.01 m. Constraints: "
        f"tension per real cable at most {res.config.cables.breaking_strength_n / 1e6:.5g} MN (table 7.5) / 1.4 (the "
        f"original design runs at {_rest_factor(res.config):.3g} at rest, so a factor of 2 is infeasible for every "
        "radius), wind-induced tower-top motion at most 50.8 mm.",
        "",
    ]


def _optimum_lines(res: AttachmentResults) -> list[str]:
    """The optimum, the brute-force sweep's verdict on it, the weighted sums."""
    opt, brute, best, ws, radii = res.opt, res.brute, res.best, res.ws, res.radii
    grid_step = float(radii[1] - radii[0])
    brute_agrees = abs(float(best.attach_radius_m) - opt.attach_radius_m) <= grid_step
    return [
        "## The optimum",
        "",
        markdown_table(
            pd.DataFrame(
                [
                    {
                        "attach_radius_m": opt.attach_radius_m,
                        "objective": opt.objective,
                        "error_in_fp_m": opt.error_in_fp_m,
                        "tilt_rad": opt.tilt_rad,
                        "max_tension_per_cable_n": opt.max_tension_per_cable_n,
                        "max_tower_deflection_m": opt.max_tower_deflection_m,
                        "iterations": opt.iterations,
                        "solve_time_s": opt.solve_time_s,
                        "brute_force_best_m": float(best.attach_radius_m),
                    }
                ]
            ),
            ".5g",
        ),
        "",
        "With equal weights the optimum sits on the upper bound (55 m): over 15-55 m the tilt falls by "
        f"{(1 - brute.tilt_rad.iloc[-1] / brute.tilt_rad.iloc[0]) * 100:.1f} % while the error rises by "
        f"{(brute.error_in_fp_m.iloc[-1] / brute.error_in_fp_m.iloc[0] - 1) * 100:.1f} %, and the error is concave in "
        "the radius, so any weighted sum is minimised at one end of the range. The brute-force sweep "
        + (
            f"agrees (criterion: its best radius, {float(best.attach_radius_m):.4g} m, within one grid step, "
            f"{grid_step:g} m, of the optimiser's)"
            if brute_agrees
            else f"disagrees (its best radius {float(best.attach_radius_m):.4g} m, more than {grid_step:g} m away)"
        )
        + ". "
        "The thesis left the compromise open; the honest answer is that there is no interior optimum for a "
        "weighted sum, and the choice is a point on the Pareto front below.",
        "",
        "### Weighted sums",
        "",
        markdown_table(ws, ".4g"),
        "",
        "The optimum jumps from 15 m to 55 m at the weight where the objective is equal at the two ends.",
        "",
    ]


def _pareto_lines(res: AttachmentResults) -> list[str]:
    """The Pareto front and the thesis's radii on it, with the thesis's trends checked."""
    brute, front = res.brute, res.front
    thesis_rows = brute[brute.attach_radius_m.isin(THESIS_RADII)][
        ["attach_radius_m", "error_in_fp_m", "tilt_rad", "max_tension_per_cable_n", "objective"]
    ]
    error_rises = bool((np.diff(thesis_rows.error_in_fp_m) > 0).all())
    tilt_falls = bool((np.diff(thesis_rows.tilt_rad) < 0).all())
    return [
        "## Pareto front",
        "",
        "![Pareto front](pareto_attachment.png)",
        "",
        markdown_table(front, ".5g"),
        "",
        "### The thesis's radii on it (rootfinder; the thesis ran them as 70 s averages, tests 69-72)",
        "",
        markdown_table(thesis_rows, ".5g"),
        "",
        "Thesis (figures 7.8, 7.9): the error in the focal plane rises and the tilt falls as the radius grows. "
        f"Ours: the error {'rises' if error_rises else 'does not rise'} and the tilt "
        f"{'falls' if tilt_falls else 'does not fall'} at every step of the thesis's radii. The thesis's figures are "
        "lost from the text we have, so only the trends can be compared.",
        "",
    ]


def _validation_lines(res: AttachmentResults) -> list[str]:
    """The derivatives and the dynamic validation of each radius."""
    grads, checks, duration = res.grads, res.checks, res.duration
    worst_run = float(checks.run_vs_steady.abs().max())
    worst_damped = float(checks.damped_vs_steady.abs().max())
    return [
        "## Derivatives",
        "",
        markdown_table(grads, ".6g"),
        "",
        "## Dynamic validation",
        "",
        f"Each radius rerun as a {duration:g} s wind run (RK4, ramped wind, from the zero-wind equilibrium) in the "
        "worst direction. `run_vs_steady` compares the run's average (eq. 6.8) with the steady equilibrium the "
        "optimiser used: the lightly damped platform still oscillates, so the averages differ by up to "
        f"{100 * worst_run:.2g} %. With the settle's mass-proportional damping (0.5 1/s, zero at rest) the run comes "
        f"to rest at the steady equilibrium itself (`damped_vs_steady`, at most {worst_damped:.4g}: "
        + ("within" if worst_damped <= 1e-4 else "outside")
        + " the 1e-4 we ask of it).",
        "",
        markdown_table(checks, ".4g"),
        "",
    ]


def _turbulent_section(tb: dict, static_radius_m: float, out) -> list[str]:
    """The markdown of the turbulent comparison (and its CSVs and figure)."""
    curve, optima, check = tb["curve"], tb["optima"], tb["check"]
    curve.to_csv(out / "attachment_turbulent.csv", index=False)
    optima.to_csv(out / "attachment_turbulent_optima.csv", index=False)
    check.to_csv(out / "attachment_turbulent_monte_carlo.csv", index=False)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(curve.attach_radius_m, curve.objective, "-", label="spectral rms objective")
    ax.errorbar(
        check.attach_radius_m,
        check.mc_objective,
        fmt="o",
        color="C3",
        label=f"Monte Carlo ({tb['seeds']} seeds of {tb['duration_s']:g} s)",
    )
    ax.axvline(static_radius_m, color="0.5", ls="--", label=f"static optimum {static_radius_m:.4g} m")
    ax.set_xlabel("attachment radius [m]")
    ax.set_ylabel("rms_e / rms_e(38.01 m) + rms_tilt / rms_tilt(38.01 m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "attachment_turbulent.png", dpi=110)
    plt.close(fig)
    r_t = tb["turbulent_radius_m"]
    same = abs(r_t - static_radius_m) <= 0.05
    w1 = optima[optima.weight_tilt == 1.0].iloc[0]
    return [
        "## Against the rms error in turbulent wind (issue 27 item 5)",
        "",
        f"The same objective with the frequency-domain rms in place of the static figures: rms_e / rms_e,ref + w "
        f"rms_tilt / rms_tilt,ref at {TURBULENT_WIND.speed_m_s:g} m/s along x, turbulence intensity "
        f"{TURBULENT_INTENSITY:g} (von Karman, 150 m, to 2 Hz), rms_e = sqrt(s_along^2 + s_across^2) and rms_tilt = "
        "sqrt(s_phi^2 + s_theta^2) (`optimise.turbulent_error`), the references at 38.01 m; minimised over 15-55 m by "
        "a bounded scalar search (the spectral response is an eigendecomposition outside the CasADi graph, so no "
        "exact derivative: a derivative-free search on one variable).",
        "",
        markdown_table(optima, ".5g"),
        "",
        f"With equal weights the turbulent optimum is {r_t:.4g} m"
        + (" (at the upper bound)" if bool(w1.at_bound) else "")
        + f"; the static one {static_radius_m:.4g} m: "
        + ("the two coincide (within 0.05 m)." if same else f"they differ by {abs(r_t - static_radius_m):.3g} m."),
        "",
        "![turbulent objective](attachment_turbulent.png)",
        "",
        f"Checked by Monte Carlo ({tb['seeds']} seeds of {tb['duration_s']:g} s after a {tb['spin_up_s']:g} s "
        "spin-up, from the steady-wind equilibrium, series gusts; the objective from the mean of the seeds' "
        "variances; the gain over 38.01 m with a 95 % bootstrap interval over the seeds):",
        "",
        markdown_table(check, ".4g"),
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    args = single_study_arguments(__doc__, argv)
    out = args.out
    return present(compute(quick=args.quick), out, args.quick)


if __name__ == "__main__":
    sys.exit(main())
