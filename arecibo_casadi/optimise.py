"""Optimal cable-platform attachment radius (section 7.6's open "compromise") by IPOPT with exact derivatives.

The nonlinear programme carries the equilibrium equations as constraints (no
nested rootfinder: casadi-notes found the exact Hessian fragile that way):

    variables   r (attachment radius, m), q_0 (zero-wind equilibrium),
                q_d (equilibrium under the design wind from each direction d)
    subject to  static_residual(q_0; 0, p(r)) = 0,  static_residual(q_d; w_d, p(r)) = 0,
                T_e(q_d) * share <= T_break / safety factor   (every element, every d),
                |delta_c(q_d) - delta_c(q_0)| <= 50.8 mm       (every tower, every d; s. 6.7.1),
                r_min <= r <= r_max
    minimise    worst case (or mean) over d of  e_in,d / e_ref + w_tilt * beta_d / beta_ref

with e_in the error in the focal plane (eq. 6.2, relative to q_0), beta the tilt
(eq. 6.6), and e_ref, beta_ref their values at the thesis's radius (38.01 m) at
the same wind, so that both terms are 1 there. The worst case is written with an
epigraph variable s >= every direction's term. Only the ``attach_radius_m``
entry of the parameter vector depends on r: the unstretched cable length is
computed from it inside the graph, and the platform's own size (drag, inertia)
stays, as in the thesis's section 7.6.

The three-fold symmetry makes directions 0 to 60 deg enough (120 deg is 0 deg
rotated; 60 deg is mirror-symmetric about a tower axis), hence the default
(0, 30, 60).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import model_parameters, solve_equilibrium
from arecibo_casadi.errors import ConfigError, ConvergenceError
from arecibo_casadi.model import kinematics
from arecibo_casadi.model.assemble import Structure, build_system, structure_of
from arecibo_casadi.model.loads import chain_shares
from arecibo_casadi.model.wind import SteadyWind

#: section 6.7.1: permissible tower-top deflection, 2 in
TOWER_DEFLECTION_LIMIT_M = 0.0508
#: the thesis's attachment radius, where the objective's reference values are taken
REFERENCE_RADIUS_M = 38.01


@dataclass(frozen=True, slots=True, kw_only=True)
class AttachmentProblem:
    """Settings of the attachment-radius optimisation (SI units)."""

    wind_speed_m_s: float = 10.0
    directions_deg: tuple[float, ...] = (0.0, 30.0, 60.0)
    weight_tilt: float = 1.0
    safety_factor: float = 1.4  #: the original design carries 3.11 MN per 4.64 MN cable at rest: 1.49
    aggregate: str = "worst"
    radius_bounds_m: tuple[float, float] = (15.0, 55.0)
    tilt_cap_rad: float | None = None  #: epsilon constraint (Pareto front): worst tilt <= cap; objective error only

    def __post_init__(self):
        if not (math.isfinite(self.wind_speed_m_s) and 0 < self.wind_speed_m_s <= 60):
            raise ConfigError("wind_speed_m_s", self.wind_speed_m_s, "a number in (0, 60] m/s")
        if not self.directions_deg or not all(math.isfinite(d) and -360 <= d <= 360 for d in self.directions_deg):
            raise ConfigError("directions_deg", self.directions_deg, "one or more angles in [-360, 360] deg")
        if not (math.isfinite(self.weight_tilt) and self.weight_tilt >= 0):
            raise ConfigError("weight_tilt", self.weight_tilt, "a finite number >= 0")
        if not (math.isfinite(self.safety_factor) and self.safety_factor >= 1):
            raise ConfigError("safety_factor", self.safety_factor, "a finite number >= 1")
        if self.aggregate not in ("worst", "mean"):
            raise ConfigError("aggregate", self.aggregate, "worst or mean")
        lo, hi = self.radius_bounds_m
        if not (0 < lo < hi):
            raise ConfigError("radius_bounds_m", self.radius_bounds_m, "0 < lower < upper (m)")
        if self.tilt_cap_rad is not None and not (self.tilt_cap_rad > 0):
            raise ConfigError("tilt_cap_rad", self.tilt_cap_rad, "a number > 0")


@dataclass(frozen=True)
class AttachmentOptimum:
    """The optimum and its figures (worst case over the directions unless stated)."""

    problem: AttachmentProblem
    attach_radius_m: float
    objective: float
    error_in_fp_m: float
    tilt_rad: float
    max_tension_per_cable_n: float
    max_tower_deflection_m: float
    per_direction: list  #: dicts: direction_deg, error_in_fp_m, tilt_rad, max_tension_per_cable_n
    iterations: int
    solve_time_s: float
    status: str
    reference_error_m: float
    reference_tilt_rad: float
    extras: dict = field(default_factory=dict)
    #: the configuration at the optimum (the given one with the optimal attachment radius)
    config: AreciboConfig | None = None

    @property
    def warnings(self) -> list[str]:
        """An optimum on a bound of the radius: the problem's own optimum may lie beyond it."""
        lo, hi = self.problem.radius_bounds_m
        for bound, name in ((lo, "lower"), (hi, "upper")):
            if abs(self.attach_radius_m - bound) <= 1e-6 * (hi - lo):
                return [
                    f"the optimum {self.attach_radius_m:.6g} m is on the {name} bound of the radius ({bound:g} m): "
                    "the unbounded optimum may lie beyond it (widen --min-radius/--max-radius)"
                ]
        return []

    def summary(self) -> dict:
        from dataclasses import asdict

        from arecibo_casadi.infra.provenance import provenance

        return {
            "attach_radius_m": self.attach_radius_m,
            "objective": self.objective,
            "error_in_fp_m": self.error_in_fp_m,
            "tilt_rad": self.tilt_rad,
            "max_tension_per_cable_n": self.max_tension_per_cable_n,
            "max_tower_deflection_m": self.max_tower_deflection_m,
            "per_direction": self.per_direction,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "status": self.status,
            "reference_error_in_fp_m": self.reference_error_m,
            "reference_tilt_rad": self.reference_tilt_rad,
            "wind_speed_m_s": self.problem.wind_speed_m_s,
            "directions_deg": list(self.problem.directions_deg),
            "weight_tilt": self.problem.weight_tilt,
            "safety_factor": self.problem.safety_factor,
            "aggregate": self.problem.aggregate,
            "warnings": self.warnings,
            "provenance": None if self.config is None else provenance(self.config, problem=asdict(self.problem)),
        }


@functools.lru_cache(maxsize=16)
def _design_functions(structure: Structure) -> ca.Function:
    """(q, q0, w, p) -> (residual, error_in, tilt, tensions, deflection change) for one direction."""
    system = build_system(structure)
    lay = system.layout
    q = ca.SX.sym("q", lay.nq)
    q0 = ca.SX.sym("q0", lay.nq)
    w = ca.SX.sym("w", 3)
    p = ca.SX.sym("p", structure.parameter_layout.size)
    zero = ca.SX.zeros(lay.nq)
    res = system.static_residual(q, ca.vertcat(w, p))
    out = system.outputs(ca.vertcat(q, zero), w, p)
    out0 = system.outputs(ca.vertcat(q0, zero), ca.SX.zeros(3), p)
    d = q[lay.cm] - q0[lay.cm]
    error_in = ca.sqrt(d[0] ** 2 + d[1] ** 2 + 1e-18)  # smooth at zero; 1e-9 m floor
    euler = q[lay.euler]
    tilt = kinematics.tilt_angle(euler[0], euler[1])
    return ca.Function(
        "design",
        [q, q0, w, p],
        [res, error_in, tilt, out[2], out[0] - out0[0]],
        ["q", "q0", "w", "p"],
        ["residual", "error_in", "tilt", "tensions", "deflection_change"],
    )


def _figures_at(config: AreciboConfig, problem: AttachmentProblem, radius: float, reference=None):
    """Rootfinder figures at one radius: per-direction error, tilt, tensions, deflections; and the equilibria."""
    cfg = config.replace(**{"platform.attach_radius_m": radius})
    eq0 = solve_equilibrium(cfg)
    rows, eqs = [], []
    shares, _ = chain_shares(cfg)
    for dgr in problem.directions_deg:
        eq = solve_equilibrium(cfg, SteadyWind(speed_m_s=problem.wind_speed_m_s, direction_deg=dgr), reference=eq0)
        eqs.append(eq)
        rows.append(
            {
                "direction_deg": dgr,
                "error_in_fp_m": eq.error_in_fp_m,
                "tilt_rad": eq.tilt_rad,
                "max_tension_per_cable_n": float(np.max(eq.tensions_n.max(axis=1) * shares)),
                "max_tower_deflection_m": float(np.max(np.abs(eq.tower_top_deflection_m - eq0.tower_top_deflection_m))),
            }
        )
    return eq0, eqs, rows


def evaluate(config: AreciboConfig, problem: AttachmentProblem, radius: float, references=None) -> dict:
    """Objective and figures at ``radius`` from the rootfinder (the brute-force path)."""
    if references is None:
        references = reference_values(config, problem)
    e_ref, t_ref = references
    _, _, rows = _figures_at(config, problem, radius)
    terms = [r["error_in_fp_m"] / e_ref + problem.weight_tilt * r["tilt_rad"] / t_ref for r in rows]
    agg = max if problem.aggregate == "worst" else (lambda v: sum(v) / len(v))
    return {
        "attach_radius_m": radius,
        "objective": agg(terms),
        "error_in_fp_m": max(r["error_in_fp_m"] for r in rows),
        "tilt_rad": max(r["tilt_rad"] for r in rows),
        "max_tension_per_cable_n": max(r["max_tension_per_cable_n"] for r in rows),
        "max_tower_deflection_m": max(r["max_tower_deflection_m"] for r in rows),
        "per_direction": rows,
    }


def reference_values(config: AreciboConfig, problem: AttachmentProblem) -> tuple[float, float]:
    """Worst-case error and tilt at the thesis's radius: the objective's scales."""
    _, _, rows = _figures_at(config, problem, REFERENCE_RADIUS_M)
    return max(r["error_in_fp_m"] for r in rows), max(r["tilt_rad"] for r in rows)


@functools.lru_cache(maxsize=16)
def _attachment_solver(structure: Structure, nd: int, aggregate: str, ipopt_items: tuple):
    """The IPOPT solver of the programme, built once per (structure, number of directions, aggregate).

    Every number is a parameter of the NLP: [wind speed, directions (rad, nd), tilt weight, e_ref,
    beta_ref, tilt cap (rad), allowed tension of every element (N; its chain's real cables at their allowed
    force), model parameters]; the radius replaces the ``attach_radius_m`` entry of the model parameters.
    Constraints per direction: residual (= 0),
    tensions - allowed (<= 0), deflection change (within +-50.8 mm), tilt - cap (<= 0), s - term (>= 0).
    """
    fn = _design_functions(structure)
    nq = build_system(structure).nq
    n_p = structure.parameter_layout.size
    n_el = len(structure.chain_towers) * structure.n_elements
    par = ca.MX.sym("par", 1 + nd + 4 + n_el + n_p)
    speed, dirs = par[0], par[1 : 1 + nd]
    weight, e_ref, t_ref, cap = (par[1 + nd + i] for i in range(4))
    t_allow = par[1 + nd + 4 : 1 + nd + 4 + n_el]
    p_model = par[1 + nd + 4 + n_el :]
    r = ca.MX.sym("r")
    s = ca.MX.sym("s")
    q0 = ca.MX.sym("q0", nq)
    qs = [ca.MX.sym(f"q{d}", nq) for d in range(nd)]
    k = structure.parameter_layout.index["attach_radius_m"]
    p = ca.vertcat(p_model[:k], r, p_model[k + 1 :])
    res0, *_ = fn(q0, q0, ca.DM.zeros(3), p)
    g = [res0]
    terms = []
    n_tensions = 0
    for d in range(nd):
        w = ca.vertcat(speed * ca.cos(dirs[d]), speed * ca.sin(dirs[d]), 0)
        res, err, tilt, tens, ddef = fn(qs[d], q0, w, p)
        n_tensions = tens.numel()
        term = err / e_ref + weight * tilt / t_ref
        terms.append(term)
        # tensions in units of the allowed one, tilt in units of tilt_ref: constraints of order 1 for IPOPT
        g += [res, tens / t_allow - 1.0, ddef, (tilt - cap) / t_ref, s - term]
    objective = s if aggregate == "worst" else sum(terms) / nd
    nlp = {"x": ca.vertcat(r, s, q0, *qs), "p": par, "f": objective, "g": ca.vertcat(*g)}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-10, "ipopt.max_iter": 200, "ipopt.sb": "yes"}
    opts.update(dict(ipopt_items))
    return ca.nlpsol("attachment", "ipopt", nlp, opts), n_tensions


def _constraint_bounds(nq: int, nd: int, n_tensions: int) -> tuple[list, list]:
    """The programme's constraint bounds: the zero-wind balance, then per direction its balance, the tensions, the
    tower-top motion, the tilt cap and the epigraph."""
    per_direction = nq + n_tensions + 3 + 1 + 1  # residual, tensions, deflection change, tilt cap, epigraph
    lbg = [0.0] * nq
    ubg = [0.0] * nq
    for _ in range(nd):
        lbg += [0.0] * nq + [-math.inf] * n_tensions + [-TOWER_DEFLECTION_LIMIT_M] * 3 + [-math.inf, 0.0]
        ubg += [0.0] * nq + [0.0] * n_tensions + [TOWER_DEFLECTION_LIMIT_M] * 3 + [0.0, math.inf]
    assert len(lbg) == nq + nd * per_direction
    return lbg, ubg


def _check_bounds_stand(config: AreciboConfig, problem: AttachmentProblem) -> None:
    """ConfigError if the platform has no static equilibrium at a radius bound (issue 38 item 5: an upper bound at
    the tower radius made IPOPT meet NaN and end in a broken sentence): checked by the rootfinder, before IPOPT."""
    for bound in problem.radius_bounds_m:
        try:
            solve_equilibrium(config.replace(**{"platform.attach_radius_m": bound}))
        except (ConvergenceError, ConfigError) as exc:
            raise ConfigError(
                "radius_bounds_m",
                problem.radius_bounds_m,
                f"radii at which the platform stands (no static equilibrium at {bound:g} m: {exc})",
            ) from None


#: radii sampled across the bounds to say that a tension limit cannot be met
FEASIBILITY_SAMPLES = 9


def _check_feasible_tension(config: AreciboConfig, problem: AttachmentProblem, strengths) -> None:
    """After IPOPT failed: ConfigError "infeasible" with the numbers if every radius sampled across the bounds
    carries more than the allowed tension per real cable already at rest (wind only adds drag)."""
    allowed = float(np.min(strengths)) / problem.safety_factor
    least, where = math.inf, math.nan
    for r in np.linspace(*problem.radius_bounds_m, FEASIBILITY_SAMPLES):
        try:
            worst = solve_equilibrium(config.replace(**{"platform.attach_radius_m": float(r)})).max_tension_per_cable_n
        except ConvergenceError:
            return
        if worst < least:
            least, where = worst, float(r)
        if worst <= allowed:
            return
    lo, hi = problem.radius_bounds_m
    raise ConfigError(
        "safety_factor",
        problem.safety_factor,
        "a tension limit some radius meets",
        message=f"infeasible: safety factor {problem.safety_factor:g} allows {allowed:.4g} N per real cable (breaking "
        f"strength {float(np.min(strengths)):.4g} N), but at rest the least largest tension over {FEASIBILITY_SAMPLES} "
        f"radii in [{lo:g}, {hi:g}] m is {least:.4g} N (at {where:g} m)",
    )


def _failure(sol, stats, lbg, ubg, nq: int, nd: int, n_tensions: int, rows, problem, strengths, initial_radius_m):
    """The ConvergenceError of an attachment programme IPOPT did not solve, naming the constraints violated at its
    last iterate (or, where none is finite there, what the start breaks)."""
    lo, hi = problem.radius_bounds_m
    per_direction = nq + n_tensions + 3 + 1 + 1
    status = stats.get("return_status", "")
    g = np.asarray(sol["g"]).ravel()
    over = np.maximum(np.asarray(lbg) - g, 0.0) + np.maximum(g - np.asarray(ubg), 0.0)
    groups = {"static balance": [], "tension limit": [], "tower-top motion limit": [], "tilt cap": []}
    for k in range(nd):
        at = nq + k * per_direction
        groups["static balance"].append(over[at : at + nq].max(initial=0.0))
        groups["tension limit"].append(over[at + nq : at + nq + n_tensions].max(initial=0.0))
        groups["tower-top motion limit"].append(over[at + nq + n_tensions : at + nq + n_tensions + 3].max())
        groups["tilt cap"].append(over[at + nq + n_tensions + 3])
    violated = [f"{name} by {max(v):.3g}" for name, v in groups.items() if max(v) > 1e-6]
    if not violated or not np.all(np.isfinite(g)):
        # no violation to name at the last iterate: say what the start breaks, from the rootfinder's figures
        allowed = float(np.min(strengths)) / problem.safety_factor
        worst = max(rw["max_tension_per_cable_n"] for rw in rows)
        violated = [
            f"tension limit (no finite violation there; at the start, {initial_radius_m:g} m, the largest "
            f"tension per real cable is {worst:.4g} N against the allowed {allowed:.4g} N)"
        ]
    what = (
        "; at the last iterate the " + ", the ".join(violated) + " (tension in N per element, motion in m; "
        f"allowed tension: breaking strength / safety factor {problem.safety_factor:g}; motion limit "
        f"{TOWER_DEFLECTION_LIMIT_M:g} m; radius in [{lo:g}, {hi:g}] m)"
        if violated
        else ""
    )
    return ConvergenceError(
        "IPOPT did not solve the attachment problem" + what,
        residual_norm=float(np.max(np.abs(g[:nq]))),
        iterations=int(stats.get("iter_count", -1)),
        detail=status,
    )


def optimise_attachment(
    config: AreciboConfig,
    problem: AttachmentProblem = AttachmentProblem(),
    *,
    initial_radius_m: float = REFERENCE_RADIUS_M,
    references: tuple[float, float] | None = None,
    ipopt_options: dict | None = None,
) -> AttachmentOptimum:
    """Solve the programme of the module docstring with IPOPT (exact Hessian) and return the optimum."""
    lo, hi = problem.radius_bounds_m
    if lo <= 0 or hi >= config.tower_radius_m:
        raise ConfigError(
            "radius_bounds_m", problem.radius_bounds_m, f"inside (0, tower_radius_m={config.tower_radius_m})"
        )
    if not (lo <= initial_radius_m <= hi):
        raise ConfigError("initial_radius_m", initial_radius_m, f"within radius_bounds_m {problem.radius_bounds_m}")
    _check_bounds_stand(config, problem)
    t_start = time.perf_counter()
    if references is None:
        references = reference_values(config, problem)
    e_ref, t_ref = references
    structure = structure_of(config)
    nd = len(problem.directions_deg)
    solver, n_tensions = _attachment_solver(
        structure, nd, problem.aggregate, tuple(sorted((ipopt_options or {}).items()))
    )
    nq = build_system(structure).nq
    shares, strengths = chain_shares(config)
    # the allowed element tension of each chain: its real cables at breaking strength / safety factor
    t_allow = np.repeat(strengths / problem.safety_factor / shares, structure.n_elements)
    cap = problem.tilt_cap_rad if problem.tilt_cap_rad is not None else 1e3
    weight = problem.weight_tilt if problem.tilt_cap_rad is None else 0.0
    nlp_p = np.concatenate(
        [
            [problem.wind_speed_m_s],
            np.radians(problem.directions_deg),
            [weight, e_ref, t_ref, cap],
            t_allow,
            model_parameters(config),
        ]
    )
    lbg, ubg = _constraint_bounds(nq, nd, n_tensions)
    # start from rootfinder equilibria at the initial radius
    eq0, eqs, rows = _figures_at(config, problem, initial_radius_m)
    start_terms = [rw["error_in_fp_m"] / e_ref + problem.weight_tilt * rw["tilt_rad"] / t_ref for rw in rows]
    x0 = np.concatenate([[initial_radius_m, max(start_terms)], eq0.q, *[e.q for e in eqs]])
    lbx = np.full(len(x0), -np.inf)
    ubx = np.full(len(x0), np.inf)
    lbx[0], ubx[0] = lo, hi
    t_nlp = time.perf_counter()
    sol = solver(x0=x0, p=nlp_p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    nlp_time = time.perf_counter() - t_nlp
    stats = solver.stats()
    status = stats.get("return_status", "")
    if not stats.get("success", False):
        _check_feasible_tension(config, problem, strengths)
        raise _failure(sol, stats, lbg, ubg, nq, nd, n_tensions, rows, problem, strengths, initial_radius_m)
    radius = float(sol["x"][0])
    # every figure of the optimum is recomputed by the rootfinder: an independent check of the NLP's equilibria
    fig = evaluate(config, problem, radius, references)
    return AttachmentOptimum(
        problem=problem,
        attach_radius_m=radius,
        objective=float(sol["f"]),
        error_in_fp_m=fig["error_in_fp_m"],
        tilt_rad=fig["tilt_rad"],
        max_tension_per_cable_n=fig["max_tension_per_cable_n"],
        max_tower_deflection_m=fig["max_tower_deflection_m"],
        per_direction=fig["per_direction"],
        iterations=int(stats.get("iter_count", -1)),
        solve_time_s=nlp_time,
        status=status,
        reference_error_m=e_ref,
        reference_tilt_rad=t_ref,
        extras={"objective_rootfinder": fig["objective"], "total_time_s": time.perf_counter() - t_start},
        config=config.replace(**{"platform.attach_radius_m": radius}),
    )


def objective_gradient(config: AreciboConfig, problem: AttachmentProblem, radius: float, references=None) -> float:
    """d(objective)/d(radius) by the implicit function theorem through the rootfinder (CasADi AD).

    Used to check the derivatives against a finite difference of :func:`evaluate`.
    For the worst case, the derivative of the active direction's term.
    """
    from arecibo_casadi.equilibrium import effective_tolerance, rootfinder

    if references is None:
        references = reference_values(config, problem)
    e_ref, t_ref = references
    structure = structure_of(config)
    tol = effective_tolerance(config, 1e-10)
    rf = rootfinder(structure, tol, 60)
    fn = _design_functions(structure)
    eq0, eqs, rows = _figures_at(config, problem, radius)
    r = ca.MX.sym("r")
    k = structure.parameter_layout.index["attach_radius_m"]
    p = ca.MX(ca.DM(model_parameters(config)))
    p = ca.vertcat(p[:k], r, p[k + 1 :])
    q0 = rf(ca.DM(eq0.q), ca.vertcat(ca.DM.zeros(3), p))
    terms = []
    for d, dgr in enumerate(problem.directions_deg):
        w = ca.DM(SteadyWind(speed_m_s=problem.wind_speed_m_s, direction_deg=dgr).vector())
        q = rf(ca.DM(eqs[d].q), ca.vertcat(w, p))
        _, err, tilt, _, _ = fn(q, q0, w, p)
        terms.append(err / e_ref + problem.weight_tilt * tilt / t_ref)
    values = [rw["error_in_fp_m"] / e_ref + problem.weight_tilt * rw["tilt_rad"] / t_ref for rw in rows]
    if problem.aggregate == "worst":
        target = terms[int(np.argmax(values))]
    else:
        target = sum(terms) / len(terms)
    grad = ca.Function("grad", [r], [ca.jacobian(target, r)])
    return float(grad(radius))


def turbulent_error(config: AreciboConfig, radius: float, wind: SteadyWind, turbulence) -> dict:
    """The rms response of ``config`` at attachment radius ``radius`` (m) to ``turbulence`` about the steady
    ``wind``, from :func:`~arecibo_casadi.spectral.spectral_response` (issue 27 item 5): the in-plane error rms
    sqrt(s_along^2 + s_across^2) (m) and the tilt rms sqrt(s_phi^2 + s_theta^2) (rad), the fluctuations' rms of
    the vectors whose steady lengths are the static objective's e_in and beta (linear, so no rectification)."""
    from arecibo_casadi.spectral import spectral_response

    res = spectral_response(config.replace(**{"platform.attach_radius_m": float(radius)}), wind, turbulence)
    rms = dict(zip(res.outputs, res.rms, strict=True))
    return {
        "attach_radius_m": float(radius),
        "rms_error_in_fp_m": math.hypot(rms["cm_along_m"], rms["cm_across_m"]),
        "rms_tilt_rad": math.hypot(rms["phi_rad"], rms["theta_rad"]),
        "rms_error_out_fp_m": rms["cm_z_m"],
        "linearity_warnings": len(res.warnings),
    }


def optimise_attachment_turbulent(
    config: AreciboConfig,
    wind: SteadyWind,
    turbulence,
    *,
    weight_tilt: float = 1.0,
    radius_bounds_m: tuple[float, float] = (15.0, 55.0),
    tolerance_m: float = 0.01,
) -> dict:
    """The attachment radius that minimises rms_e / rms_e,ref + ``weight_tilt`` rms_beta / rms_beta,ref in
    turbulent wind (:func:`turbulent_error`; the references at the thesis's 38.01 m), by a bounded scalar search
    (scipy's ``minimize_scalar``, Brent's method within ``radius_bounds_m``, to ``tolerance_m``): the spectral
    response comes from an eigendecomposition outside the CasADi graph, so it has no derivative here. Returns the
    radius, its figures, the objective and the number of evaluations."""
    from scipy.optimize import minimize_scalar

    lo, hi = radius_bounds_m
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ConfigError("radius_bounds_m", radius_bounds_m, "two radii 0 < min < max (m)")
    ref = turbulent_error(config, REFERENCE_RADIUS_M, wind, turbulence)

    def objective(r: float) -> float:
        f = turbulent_error(config, r, wind, turbulence)
        return f["rms_error_in_fp_m"] / ref["rms_error_in_fp_m"] + weight_tilt * f["rms_tilt_rad"] / ref["rms_tilt_rad"]

    t0 = time.perf_counter()
    found = minimize_scalar(objective, bounds=(lo, hi), method="bounded", options={"xatol": tolerance_m})
    if not found.success:
        raise ConvergenceError(f"the turbulent attachment search failed: {found.message}")
    best = turbulent_error(config, float(found.x), wind, turbulence)
    return {
        **best,
        "objective": float(found.fun),
        "evaluations": int(found.nfev),
        "reference_rms_error_in_fp_m": ref["rms_error_in_fp_m"],
        "reference_rms_tilt_rad": ref["rms_tilt_rad"],
        "solve_time_s": time.perf_counter() - t0,
        # the bounded search never evaluates the bound itself: it stops within a few tolerances of it
        "at_bound": bool(min(found.x - lo, hi - found.x) < max(5 * tolerance_m, 1e-3 * (hi - lo))),
    }


__all__ = [
    "AttachmentOptimum",
    "AttachmentProblem",
    "TOWER_DEFLECTION_LIMIT_M",
    "evaluate",
    "objective_gradient",
    "optimise_attachment",
    "optimise_attachment_turbulent",
    "reference_values",
    "turbulent_error",
]
