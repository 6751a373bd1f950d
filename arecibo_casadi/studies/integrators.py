"""Integrator comparison: work-precision on the stiff cable system, explained by its eigenvalues.

For each case (the base case: 10 m/s at 0 deg; a turbulent case; a release from
a perturbed equilibrium) and discretisation, a reference from radau5 at a small
step (its own error estimated from the step before it, and checked against RK4,
an independent method), then every integrator over a ladder of tolerances
(adaptive) or steps (fixed): error in the platform position, in the error in
the focal plane and the tilt over the run, and in the full state at the end,
against wall time and right-hand-side evaluations. Then the stiffness: the
largest eigenvalue and the stiffness ratio from the modal analysis, the RK4
step limit they predict and the step at which RK4 is seen to blow up. Then the
cost of one right-hand-side evaluation (CasADi virtual machine on SX, the same
through MX calls, just-in-time compiled C). It ends with a recommendation table.

    arecibo study integrators                 # the full study (about 15 minutes on 2 cores)
    arecibo study integrators --quick --out /tmp/int
"""

from __future__ import annotations

import importlib.util
import math
import time
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import casadi as ca  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from arecibo_casadi.errors import IntegrationError  # noqa: E402
from arecibo_casadi.infra.jit import jit_options  # noqa: E402
from arecibo_casadi.report.tables import markdown_table  # noqa: E402
from arecibo_casadi.simulate.integrators import RK4_IMAG_LIMIT  # noqa: E402
from arecibo_casadi.studies import single_study_arguments  # noqa: E402

POSITION = ["cm_x_m", "cm_y_m", "cm_z_m"]


def _case(name: str, n: int, quick: bool):
    """(config, wind, duration, x0, reference equilibrium) of a study case."""
    from arecibo_casadi import SteadyWind, original, solve_equilibrium
    from arecibo_casadi.model.state import StateLayout
    from arecibo_casadi.model.wind import Ramp, Turbulence, WindField

    config = original().replace(n_elements=n)
    eq = solve_equilibrium(config)
    duration = 10.0 if quick else 70.0
    x0 = None
    if name == "base":
        wind = SteadyWind(speed_m_s=10.0)
    elif name == "turbulent":
        wind = WindField(mean=SteadyWind(speed_m_s=10.0), ramp=Ramp(), turbulence=Turbulence(intensity=0.15, seed=0))
    elif name == "release":
        wind = SteadyWind()
        lay = StateLayout(n)
        x0 = eq.state.copy()
        x0[lay.cm.start] += 0.05  # 5 cm surge
        x0[lay.cm.start + 2] += 0.10  # 10 cm heave
        x0[lay.euler.start + 1] += 2e-4  # pitch
    else:
        raise ValueError(name)
    return config, wind, duration, x0, eq


def ladders(n: int, quick: bool) -> list[tuple[str, dict, list[dict]]]:
    """(integrator, fixed options, settings from cheap to expensive)."""
    adaptive = [{"rtol": r, "atol": r * 1e-3} for r in ((1e-4, 1e-6) if quick else (1e-4, 1e-6, 1e-8))]
    rk4 = [{}] + ([{"halve": 1}] if quick or n >= 20 else [{"halve": 1}, {"halve": 2}])
    out = [
        ("rk4", {}, rk4),
        ("radau5", {}, [{"step_s": 0.1}, {"step_s": 0.05}, {"step_s": 0.025}][: 2 if quick else 3]),
        ("radau5-adaptive", {"jit": True}, adaptive),
        ("cvodes-bdf", {}, adaptive),
        ("cvodes-bdf", {"max_order": 2}, adaptive),
        ("cvodes-adams", {}, adaptive),
        ("idas", {}, adaptive),
    ]
    if n <= 10:
        # the Python loop, the reference of the compiled one (the same steps): named, since the default compiles
        out.append(("radau5-adaptive", {"jit": False}, adaptive))
    if importlib.util.find_spec("assimulo") is not None:
        # Hairer's RADAU5 itself (the assimulo extra): the reference implementation of the scheme; driven from
        # Python its rtol 1e-8 took 550 s on the 20-element release, so that rung runs at 5 elements only
        out.append(("assimulo-radau5", {}, adaptive if n <= 5 else adaptive[:2]))
    if n <= 20:
        out.append(
            ("scipy-radau", {}, [{"rtol": r, "atol": r * 1e-3} for r in (1e-3, 1e-4, 1e-6)][: 2 if quick else 3])
        )
    if n <= 10:
        out.append(("scipy-dop853", {}, [{"rtol": r, "atol": r * 1e-3} for r in (1e-4, 1e-6)]))
    if n <= 5:
        for name in ("scipy-bdf", "scipy-lsoda", "scipy-rk45"):
            out.append((name, {}, [{"rtol": 1e-5, "atol": 1e-8}]))
    return out


def _errors(sim, ref) -> dict:
    return {
        "error_position_m": float(np.abs(sim.frame[POSITION].to_numpy() - ref.frame[POSITION].to_numpy()).max()),
        "error_in_fp_err_m": float(np.abs(sim.frame.error_in_fp_m - ref.frame.error_in_fp_m).max()),
        "error_tilt_rad": float(np.abs(sim.frame.tilt_rad - ref.frame.tilt_rad).max()),
        "error_final_state": float(np.abs(sim.final_state - ref.final_state).max()),
    }


def run_case(name: str, n: int, quick: bool, log=print) -> tuple[pd.DataFrame, dict]:
    """Every integrator on its ladder for one case and discretisation; the reference's own error."""
    from arecibo_casadi.simulate import simulate

    config, wind, duration, x0, eq = _case(name, n, quick)
    common = {"reference": eq, "x0": x0}
    rk4 = simulate(config, wind, duration, integrator="rk4", **common)
    if name == "release":
        # a release excites the cable modes, which reach the platform: the reference must resolve them, and
        # radau5 at a large step damps them (it is off by microns here), so the reference is error-controlled
        ref = simulate(config, wind, duration, integrator="cvodes-bdf", rtol=1e-10, atol=1e-13, **common)
        coarse = simulate(config, wind, duration, integrator="cvodes-bdf", rtol=1e-9, atol=1e-12, **common)
        check = simulate(config, wind, duration, integrator="rk4", step_s=rk4.stats["step_s"] / 4, **common)
        ref_label, estimate = "cvodes-bdf rtol=1e-10", _errors(coarse, ref)["error_position_m"]
        check_label = "rk4 at a quarter of its default step"
    else:
        h_ref = 0.1 / 8
        ref = simulate(config, wind, duration, integrator="radau5", step_s=h_ref, **common)
        coarse = simulate(config, wind, duration, integrator="radau5", step_s=2 * h_ref, **common)
        check = rk4
        ref_label = f"radau5 h={h_ref:g} s"
        estimate = _errors(coarse, ref)["error_position_m"] / 31.0  # Richardson, order 5: 2^5 - 1
        check_label = "rk4 at its default step"
    ref_info = {
        "case": name,
        "n_elements": n,
        "reference": ref_label,
        "reference_error_estimate_m": estimate,
        "checked_against": check_label,
        "reference_vs_check_m": _errors(check, ref)["error_position_m"],
        "rk4_default_step_s": rk4.stats["step_s"],
        "reference_wall_time_s": ref.stats["wall_time_s"],
    }
    log(f"{name} N={n}: reference error ~{estimate:.1e} m, vs check {ref_info['reference_vs_check_m']:.1e} m")
    rows = []
    for integ, extra, settings in ladders(n, quick):
        for setting in settings:
            setting = dict(setting)
            if integ == "rk4":
                halve = setting.pop("halve", 0)
                setting["step_s"] = rk4.stats["step_s"] / 2**halve
            label = integ + ("" if not extra else " " + " ".join(f"{k}={v}" for k, v in extra.items()))
            row = {
                "case": name,
                "n_elements": n,
                "integrator": label,
                "setting": ", ".join(f"{k}={v:g}" for k, v in setting.items()),
            }
            try:
                sim = simulate(config, wind, duration, integrator=integ, **extra, **setting, **common)
            except IntegrationError as exc:
                row["note"] = f"failed: {str(exc)[:100]}"
                rows.append(row)
                continue
            row.update(_errors(sim, ref))
            row.update({k: sim.stats[k] for k in ("wall_time_s", "n_steps", "n_rhs_evals", "n_jac_evals")})
            row["note"] = ""
            rows.append(row)
            log(f"  {label:<26} {row['setting']:<24} err {row['error_position_m']:.2e} m  {row['wall_time_s']:.3f} s")
    return pd.DataFrame(rows), ref_info


def stiffness_table(ns, quick: bool) -> pd.DataFrame:
    """Largest eigenvalue, stiffness ratio, predicted and observed RK4 step limits."""
    from arecibo_casadi import SteadyWind, original, solve_equilibrium
    from arecibo_casadi.modal import modal_analysis
    from arecibo_casadi.simulate import simulate

    rows = []
    for n in ns:
        config = original().replace(n_elements=n)
        eq = solve_equilibrium(config)
        m = modal_analysis(config, equilibrium=eq)
        lam = m.max_eigenvalue_magnitude
        predicted = RK4_IMAG_LIMIT / lam
        # observed: the largest step 0.1/k that survives 5 s of the base case (k around the prediction)
        k0 = math.ceil(0.1 / predicted)
        observed = None
        for k in range(max(1, k0 - 3), k0 + 4):
            try:
                simulate(config, SteadyWind(speed_m_s=10.0), 5.0, integrator="rk4", step_s=0.1 / k, reference=eq)
            except IntegrationError:
                continue
            observed = 0.1 / k
            break
        rows.append(
            {
                "n_elements": n,
                "max_abs_eigenvalue_per_s": lam,
                "stiffness_ratio": m.stiffness_ratio,
                "rk4_limit_predicted_s": predicted,
                "rk4_largest_stable_step_observed_s": observed,
                "observed_over_predicted": observed / predicted if observed else math.nan,
            }
        )
    return pd.DataFrame(rows)


def evaluation_cost(ns) -> pd.DataFrame:
    """Cost of one right-hand-side evaluation: SX virtual machine, MX wrapper, jit-compiled C (-O1)."""
    from arecibo_casadi import original, solve_equilibrium
    from arecibo_casadi.equilibrium import model_parameters
    from arecibo_casadi.model.assemble import build_system, structure_of

    rows = []
    for n in ns:
        config = original().replace(n_elements=n)
        system = build_system(structure_of(config))
        x0 = solve_equilibrium(config).state
        p = model_parameters(config)
        w = np.array([10.0, 0.0, 0.0])
        batch = 200
        X = np.tile(x0[:, None], (1, batch))
        x = ca.MX.sym("x", system.nx)
        wm = ca.MX.sym("w", 3)
        pm = ca.MX.sym("p", len(p))
        variants = {
            "SX (virtual machine)": system.rhs,
            "MX graph calling it": ca.Function("rhs_mx", [x, wm, pm], [system.rhs(x, wm, pm)]),
        }
        t0 = time.perf_counter()
        xs = ca.SX.sym("x", system.nx)
        ws = ca.SX.sym("w", 3)
        ps = ca.SX.sym("p", len(p))
        jit = ca.Function(
            "rhs_jit",
            [xs, ws, ps],
            [system.rhs(xs, ws, ps)],
            jit_options("-O1"),
        )
        jit(x0, w, p)
        compile_s = time.perf_counter() - t0
        variants["jit C (-O1)"] = jit
        for label, f in variants.items():
            fm = f.map(batch)
            fm(X, w, p)
            t0 = time.perf_counter()
            for _ in range(5):
                fm(X, w, p)
            inside = (time.perf_counter() - t0) / (5 * batch)
            t0 = time.perf_counter()
            for _ in range(200):
                f(x0, w, p)
            python = (time.perf_counter() - t0) / 200
            rows.append(
                {
                    "n_elements": n,
                    "variant": label,
                    "per_evaluation_in_batch_us": inside * 1e6,
                    "per_call_from_python_us": python * 1e6,
                    "compile_s": compile_s if label.startswith("jit") else 0.0,
                }
            )
    return pd.DataFrame(rows)


def _plot(df: pd.DataFrame, path, x: str, xlabel: str) -> None:
    panels = sorted(set(zip(df.case, df.n_elements, strict=True)), key=lambda cn: (cn[0], cn[1]))
    cols = min(4, len(panels))
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, (case, n) in zip(axes.ravel(), panels, strict=False):
        sub = df[(df.case == case) & (df.n_elements == n) & df.error_position_m.notna()]
        for integ, g in sub.groupby("integrator"):
            g = g.sort_values(x)
            ax.loglog(g[x], g.error_position_m.clip(lower=1e-14), "o-", ms=3, label=integ)
        ax.axhline(1e-6, color="0.5", ls=":", lw=0.8)
        ax.set_title(f"{case}, {n} elements", fontsize=9)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel("max platform position error [m]", fontsize=8)
        ax.grid(True, which="both", alpha=0.2)
    for ax in axes.ravel()[len(panels) :]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _adaptive_steps(runs: pd.DataFrame, plan, stiffness: pd.DataFrame) -> list[str]:
    """Computed sentences: the adaptive Radau's steps and mean step against the fixed-step radau5's, and whether the
    adaptive one is as fast as the fixed-step one at equal accuracy (the best run of each within 1e-6 m)."""
    out = []
    for case, n in plan:
        sub = runs[(runs.case == case) & (runs.n_elements == n)]
        ada = sub[(sub.integrator == "radau5-adaptive jit=True") & (sub.error_position_m <= 1e-6)]
        fixed = sub[(sub.integrator == "radau5") & (sub.error_position_m <= 1e-6)]
        if ada.empty:
            out.append(f"- {case}, {n} elements: radau5-adaptive did not reach 1e-6 m.")
            continue
        a = ada.loc[ada.wall_time_s.idxmin()]
        text = (
            f"- {case}, {n} elements: radau5-adaptive at {a.setting} took {a.n_steps:.0f} steps "
            f"({a.n_rhs_evals / max(a.n_steps, 1):.1f} RHS evaluations per step) for {a.error_position_m:.2g} m"
        )
        if not fixed.empty:
            f = fixed.loc[fixed.wall_time_s.idxmin()]
            verdict = "as fast or faster" if a.wall_time_s <= f.wall_time_s else "slower"
            text += (
                f"; the fixed-step radau5 at {f.setting} took {f.n_steps:.0f} steps for {f.error_position_m:.2g} m. "
                f"Compiled, the adaptive one is {verdict} ({a.wall_time_s:.3g} s against {f.wall_time_s:.3g} s; "
                "criterion: not slower at equal accuracy, both within 1e-6 m)."
            )
        else:
            text += "; the fixed-step radau5 did not reach 1e-6 m."
        hairer = sub[(sub.integrator == "assimulo-radau5") & (sub.error_position_m <= 1e-6)]
        if not hairer.empty:
            h = hairer.loc[hairer.wall_time_s.idxmin()]
            text += (
                f" Hairer's RADAU5 (assimulo) at {h.setting}, which it maps to rtol 0.1 rtol^(2/3), took "
                f"{h.n_steps:.0f} steps for {h.error_position_m:.2g} m in {h.wall_time_s:.3g} s (driven from Python)."
            )
        out.append(text)
    base = runs[(runs.case == "base") & (runs.integrator == "radau5-adaptive jit=True")]
    base = base[base.setting == base.setting.iloc[0]] if len(base) else base  # one tolerance, every discretisation
    growth = ""
    if base.n_elements.nunique() >= 2:
        lo, hi = base.loc[base.n_elements.idxmin()], base.loc[base.n_elements.idxmax()]
        lam = stiffness.set_index("n_elements").max_abs_eigenvalue_per_s
        lam_ratio = lam.get(hi.n_elements, math.nan) / lam.get(lo.n_elements, math.nan)
        growth = (
            f" On the base case at {lo.setting} its steps went from {lo.n_steps:.0f} at {lo.n_elements} elements to "
            f"{hi.n_steps:.0f} at {hi.n_elements} ({hi.n_steps / lo.n_steps:.2g} times) while the largest eigenvalue "
            f"grew {lam_ratio:.2g} times."
        )
    out += [
        "",
        "Why: radau5.f's error estimate is the local error filtered by (gamma / h I - J)^-1, which damps the "
        "components of the stiff cable modes, so the step is set by the platform modes and the wind rather than by "
        "the elements." + growth + " The controller takes small steps only where the solution asks for them (the "
        "wind ramp at 0.1-1.1 s, the start of a release, where the cable modes are excited); a fixed step must be "
        "small everywhere.",
    ]
    return out


def _best(df: pd.DataFrame, case: str, n: int, target: float = 1e-6):
    sub = df[(df.case == case) & (df.n_elements == n) & (df.error_position_m <= target)]
    if sub.empty:
        return None
    return sub.loc[sub.wall_time_s.idxmin()]


@dataclass
class IntegratorResults:
    """What the integrator study computes: every run against its case's reference, the references, the stiffness
    table and the cost of one evaluation (no figures, no markdown)."""

    plan: list  #: (case, elements) in the order run
    runs: pd.DataFrame
    references: pd.DataFrame
    stiffness: pd.DataFrame
    cost: pd.DataFrame
    t_start: float


def compute(quick: bool = False) -> IntegratorResults:
    """Run every integrator's ladder on every case of the plan (one process, one at a time: timings)."""
    t_start = time.perf_counter()
    plan = [("base", n) for n in ((5,) if quick else (5, 10, 20, 40))]
    plan += [] if quick else [("turbulent", 5), ("turbulent", 20), ("release", 5), ("release", 20)]
    frames, refs = [], []
    for case, n in plan:
        try:
            df, info = run_case(case, n, quick)
        except IntegrationError as exc:  # a reference that fails is reported, the other cases still run
            print(f"{case} N={n}: reference failed: {exc}")
            refs.append({"case": case, "n_elements": n, "reference": f"failed: {exc}"})
            continue
        frames.append(df)
        refs.append(info)
    runs = pd.concat(frames, ignore_index=True)
    ns = (5, 10) if quick else (5, 10, 20, 40)
    stiff = stiffness_table(ns, quick)
    cost = evaluation_cost((5,) if quick else (5, 40))
    return IntegratorResults(plan, runs, pd.DataFrame(refs), stiff, cost, t_start)


def present(res: IntegratorResults, out, quick: bool) -> int:
    """The CSV tables, work-precision figures and ``integrators.md`` of an :class:`IntegratorResults`."""
    plan, runs, refs, stiff, cost, t_start = res.plan, res.runs, res.references, res.stiffness, res.cost, res.t_start
    runs.to_csv(out / "integrators_runs.csv", index=False)
    refs.to_csv(out / "integrators_references.csv", index=False)
    _plot(runs, out / "work_precision_time.png", "wall_time_s", "wall time [s]")
    _plot(runs, out / "work_precision_rhs.png", "n_rhs_evals", "RHS evaluations")
    stiff.to_csv(out / "integrators_stiffness.csv", index=False)
    cost.to_csv(out / "integrators_eval_cost.csv", index=False)
    claims = _claims(res)
    recommend = _recommendation(runs, plan, quick)
    md = [
        *_references_lines(refs, claims, quick),
        *_work_precision_lines(_best_table(runs, plan)),
        *_stiffness_lines(stiff, cost, claims),
        "## How many steps the adaptive Radau takes, and why",
        "",
        *_adaptive_steps(runs, plan, stiff),
        "",
        "## Recommendation",
        "",
        markdown_table(recommend),
        "",
        f"Total run time: {time.perf_counter() - t_start:.0f} s.",
        "",
    ]
    (out / "integrators.md").write_text("\n".join(md))
    print(f"wrote {out / 'integrators.md'}")
    return 0


def _best_table(runs: pd.DataFrame, plan) -> pd.DataFrame:
    """The fastest run within 1e-6 m of each case, and its speed-up on the best scipy run."""
    best = []
    for case, n in plan:
        b = _best(runs, case, n)
        scipy = runs[
            (runs.case == case)
            & (runs.n_elements == n)
            & runs.integrator.str.startswith("scipy")
            & (runs.error_position_m <= 1e-6)
        ]
        best.append(
            {
                "case": case,
                "n_elements": n,
                "fastest_at_1e-6_m": "" if b is None else f"{b.integrator} ({b.setting})",
                "wall_time_s": math.nan if b is None else b.wall_time_s,
                "best_scipy_s": scipy.wall_time_s.min() if len(scipy) else math.nan,
            }
        )
    best = pd.DataFrame(best)
    best["speedup_vs_scipy"] = best.best_scipy_s / best.wall_time_s

    return best


def _recommendation(runs: pd.DataFrame, plan, quick: bool) -> pd.DataFrame:
    """Which integrator for which job, with the measured evidence."""

    def fastest(integrator, case, n):
        sub = runs[
            (runs.integrator == integrator)
            & (runs.case == case)
            & (runs.n_elements == n)
            & (runs.error_position_m <= 1e-6)
        ]
        return f"{sub.wall_time_s.min():.3g} s" if len(sub) else "did not reach 1e-6 m"

    def winner(case, n):
        b = _best(runs, case, n)
        return "none reached 1e-6 m" if b is None else f"{b.integrator} ({b.setting}): {b.wall_time_s:.3g} s"

    n_hi = max(n for c, n in plan if c == "base")
    compiled = "radau5-adaptive jit=True"
    jobs = [("steady wind, 5 elements", "base", 5), (f"fine discretisation ({n_hi} elements)", "base", n_hi)]
    if not quick:
        jobs += [
            ("turbulence, 5 elements", "turbulent", 5),
            ("turbulence, 20 elements", "turbulent", 20),
            ("release, impulsive start (cable modes excited), 5 elements", "release", 5),
            ("release, 20 elements", "release", 20),
        ]
    rows = [
        {
            "job": "equilibrium cross-check (long settle)",
            "fastest within 1e-6 m (measured here)": "not measured here",
            "evidence": "the rootfinder instead, timed against the settle in benchmark_equilibrium.md; to integrate, "
            "radau5 from the "
            "unstretched state (tests/test_simulate.py::test_radau5_survives_large_motion)",
        }
    ]
    for job, case, n in jobs:
        rows.append(
            {
                "job": job,
                "fastest within 1e-6 m (measured here)": winner(case, n),
                "evidence": ", ".join(
                    f"{name} {fastest(name, case, n)}" for name in (compiled, "radau5", "rk4", "cvodes-bdf")
                ),
            }
        )
    rows.append(
        {
            "job": "error-controlled reference",
            "fastest within 1e-6 m (measured here)": "not a speed question",
            "evidence": "cvodes-bdf at rtol 1e-8 or below (orders above 2 beat order 2 at tight tolerances: the "
            "cvodes-bdf rows against the max_order=2 rows in the CSV), checked by radau5 at a small step",
        }
    )
    return pd.DataFrame(rows)


def _references_lines(refs: pd.DataFrame, claims: dict, quick: bool) -> list[str]:
    return [
        "# Integrator comparison: work-precision on the stiff cable system",
        "",
        "Generated by `arecibo study integrators" + (" --quick" if quick else "") + "`. Error: the largest "
        "deviation of the platform position from the case's reference over the run (also in the CSV: error in the "
        "focal plane, tilt, full state at the end). Wall time: the integration alone (graph and integrator builds "
        "excluded; they are one-off, see `build_time_s` in docs/results/benchmark_simulate.md). One process, "
        "2-core shared machine: timings are noisy to some tens of per cent, ratios measured side by side hold.",
        "",
        "## References",
        "",
        markdown_table(refs, ".3g"),
        "",
        "For the wind cases the reference is radau5 at 0.0125 s: its own error is estimated from the run at twice "
        "its step (Richardson, order 5) and it is checked against RK4 at its default step, an independent method. "
        "For the release the reference is CVODES BDF at rtol 1e-10 (its error estimated against rtol 1e-9), checked "
        "against RK4 at a quarter of its default step: a release excites the cable modes, they reach the platform, "
        "and an L-stable method at a large step damps them" + claims["release"] + ".",
        "",
    ]


def _work_precision_lines(best: pd.DataFrame) -> list[str]:
    return [
        "## Work-precision",
        "",
        "![error against wall time](work_precision_time.png)",
        "",
        "![error against RHS evaluations](work_precision_rhs.png)",
        "",
        "### Fastest run within 1e-6 m, per case",
        "",
        markdown_table(best, ".3g"),
        "",
    ]


def _stiffness_lines(stiff: pd.DataFrame, cost: pd.DataFrame, claims: dict) -> list[str]:
    return [
        "## Stiffness explained",
        "",
        markdown_table(stiff, ".4g"),
        "",
        "The largest eigenvalue is the axial mode of one cable element, |lambda| ~ 2 c / l_e with c = sqrt(E / rho) "
        f"= {claims['wave_speed_km_s']:.3g} km/s: it grows by {claims['growth']} as the elements double, and with it "
        "the stiffness ratio (the platform modes stay below 1 Hz, docs/results/modal.md). RK4's stability boundary "
        "on the imaginary axis, 2 sqrt(2) / |lambda|, predicts its largest step; the observed largest stable step "
        "(among the steps 0.1/k s that divide the output step) is "
        f"{claims['observed_over_predicted']} times the prediction, above it because the top modes are slightly "
        "damped. Every explicit method pays this limit: its cost grows linearly with the elements, then once more "
        "through the cost of one evaluation. CVODES BDF resolves the cable modes for its error test and, above order "
        f"2, is not stable near the imaginary axis where they sit: {claims['bdf_steps']}. Radau IIA is L-stable and "
        f"fifth order: it damps the unresolved cable modes; {claims['radau_steps']}.",
        "",
        "## Cost of one right-hand-side evaluation",
        "",
        markdown_table(cost, ".3g"),
        "",
        "Per evaluation inside a batch (`map`, no Python in between) against one call from Python: at 5 elements "
        "the Python call costs more than the physics (casadi-notes), which is why scipy's methods, calling CasADi "
        "once per evaluation, are slow here whatever their step counts; radau5 batches its three stages into one "
        "call. MX wrapping costs little once the SX body is built. Just-in-time compilation compiles RK4's whole "
        "loop into one call, radau5's stage function, and the whole loop of radau5-adaptive (stages, solves, error "
        "estimate, controller, dense output; radau_compiled.py), with the Jacobian left to CasADi's virtual machine "
        "(docs/results/benchmark_simulate.md measures them with their compile times); it costs seconds of "
        "compilation per structure, kept in an on-disk cache; for radau5-adaptive, whose whole loop it compiles, it "
        "is the default of a plain run (compiled on first use where a C compiler exists; `--no-jit` runs the Python "
        "loop, the rows `radau5-adaptive jit=False`).",
        "",
    ]


def _claims(res: IntegratorResults) -> dict:
    """The numbers the report's prose states, computed from the results."""
    from arecibo_casadi.config.presets import original

    runs, stiff = res.runs, res.stiffness
    cfg = original()
    out = {"wave_speed_km_s": math.sqrt(cfg.cables.youngs_modulus_pa / cfg.cables.density_kg_m3) / 1e3}
    lam = stiff.max_abs_eigenvalue_per_s.to_numpy()
    out["growth"] = ", ".join(f"{r:.3g}" for r in lam[1:] / lam[:-1]) or "(one element count)"
    ratio = stiff.observed_over_predicted
    out["observed_over_predicted"] = f"{ratio.min():.3g} to {ratio.max():.3g}"
    bdf = runs[(runs.integrator == "cvodes-bdf") & (runs.case == "base")]
    out["bdf_steps"] = (
        f"{int(bdf.n_steps.min())} to {int(bdf.n_steps.max())} steps over its ladder on the base case"
        if len(bdf)
        else "not run"
    )
    r5 = runs[(runs.integrator == "radau5") & (runs.case == "base") & (runs.error_position_m <= 1e-6)]
    out["radau_steps"] = (
        "the largest step within 1e-6 m on the base case is "
        + ", ".join(
            f"{g.setting.iloc[g.n_steps.argmin()].replace('step_s=', '')} s at {n} elements"
            for n, g in r5.groupby("n_elements")
        )
        if len(r5)
        else "no radau5 run reached 1e-6 m on the base case"
    )
    rel = runs[(runs.case == "release") & (runs.n_elements == runs[runs.case == "release"].n_elements.min())]
    if len(rel):
        r5_rel = rel[rel.integrator == "radau5"]
        ec = rel[rel.integrator.isin(["cvodes-bdf", "cvodes-adams", "idas"]) & (rel.error_position_m <= 1e-6)]
        out["release"] = (
            f" (at {int(rel.n_elements.iloc[0])} elements radau5's smallest step on the ladder was "
            f"{r5_rel.error_position_m.min():.2g} m off, while the error-controlled runs within 1e-6 m were "
            f"{ec.error_position_m.min():.2g} to {ec.error_position_m.max():.2g} m off)"
            if len(r5_rel) and len(ec)
            else ""
        )
    else:
        out["release"] = ""
    return out


def main(argv=None) -> int:
    args = single_study_arguments(__doc__, argv)
    out = args.out
    return present(compute(quick=args.quick), out, args.quick)
