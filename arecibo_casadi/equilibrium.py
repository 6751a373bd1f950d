"""Static equilibrium by a CasADi rootfinder, in place of the thesis's 1500 s settle (section 6.6).

The unknowns are the generalised coordinates q (node positions, centre of mass,
Euler angles) with all velocities zero; the residual is the static force and
moment balance of :func:`~arecibo_casadi.model.assemble.build_system`, scaled by
the platform weight. The same solve under a steady wind gives the mean
response to that wind (drag on platform and cables at rest).

Robustness: Newton with line search starts from a geometric guess (a 1-D force
balance of straight cables with parabolic sag, tower deflection included). If
it fails, a continuation in parameter space walks from the nominal ``original``
parameters (zero wind) to the requested ones, halving the step on failure.
Every returned point is checked (finite, residual below tolerance); otherwise
:class:`~arecibo_casadi.errors.ConvergenceError` is raised with diagnostics.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.errors import ConfigError, ConvergenceError
from arecibo_casadi.infra.provenance import provenance
from arecibo_casadi.model.assemble import Structure, System, build_system, structure_of
from arecibo_casadi.model.geometry import RIGID_K_EFF_N_PER_M, TOWER_ANGLES_RAD, attachment_body_m, derive
from arecibo_casadi.model.instruments import body_offset_m
from arecibo_casadi.model.kinematics import rotation_matrix
from arecibo_casadi.model.parameters import parameter_vector
from arecibo_casadi.model.wind import CALM, SteadyWind

#: default tolerance on the scaled residual (max norm): forces in units of the platform weight
DEFAULT_TOL = 1e-10


@dataclass(frozen=True)
class Equilibrium:
    """A static equilibrium and the quantities the thesis reports (SI units).

    Towers are ordered T1 (+X), T2 (120 deg), T3 (240 deg). Deflections are the
    inward radial motion of the tower tops from their zero-tension position.
    ``error_in_fp_m``/``error_out_fp_m`` are relative to the zero-wind equilibrium
    of the same configuration (section 6.2).
    """

    config: AreciboConfig
    wind: SteadyWind
    q: np.ndarray
    cm_position_m: np.ndarray
    euler_rad: np.ndarray
    tilt_rad: float
    node_positions_m: np.ndarray  #: (chains, N-1 nodes, xyz)
    attachment_points_m: np.ndarray  #: (chains, xyz)
    tower_top_positions_m: np.ndarray  #: (3 towers, xyz)
    tower_top_deflection_m: np.ndarray  #: (3 towers,)
    tensions_n: np.ndarray  #: (chains, N elements), tower end first
    k_eff_per_tower_n_per_m: np.ndarray
    residual_norm: float
    iterations: int
    solve_time_s: float
    reference_cm_m: np.ndarray
    method: str = "newton"
    continuation_steps: int = 0
    extras: dict = field(default_factory=dict)
    #: (chains,) force of each chain on its tower top: the first element's pull plus the half element lumped
    #: there (N). It converges at second order in the element length; the first element's tension, half an
    #: element below the top, at first order.
    tower_top_tension_n: np.ndarray | None = None
    #: (tiedown groups,) tension of each corner's tiedowns at the platform, all cables of the corner (N)
    tiedown_tension_n: np.ndarray | None = None
    #: the parameter vector the equilibrium holds at (the 'height' mode's jack tension solved into it)
    parameters: np.ndarray | None = None
    #: tension of one tiedown at its jack as set (N): the set value, or the 'height' mode's solution; locked jacks
    #: carry ``jack_load_n`` instead; None without tiedowns
    jack_tension_n: float | None = None
    #: (tiedown groups,) the tension one tiedown of each corner carries at its jack, N (:func:`jack_loads_n`)
    jack_load_n: np.ndarray | None = None
    #: the feed (the dome's point on the rail), inertial, m; its focus error (m, + too high), pointing error
    #: (rad) and offset from the commanded point (m, 3) (docs/model.md N40)
    feed_position_m: np.ndarray | None = None
    focus_error_m: float = math.nan
    pointing_error_rad: float = math.nan
    feed_offset_m: np.ndarray | None = None

    @property
    def state(self) -> np.ndarray:
        """Full state x = [q; 0]."""
        return np.concatenate([self.q, np.zeros_like(self.q)])

    @property
    def jack_set_mass_kg(self) -> float | None:
        """The platform mass at which the jacks were set (locked lengths, the held height), kg; None without
        tiedowns or for constant jacks. ``network.jack_set_mass_kg``, by default the configuration's own mass."""
        net = self.config.network
        if self.jack_tension_n is None or net.tiedowns not in ("locked", "height"):
            return None
        return self.config.platform.mass_kg if net.jack_set_mass_kg is None else net.jack_set_mass_kg

    @property
    def depth_below_tower_tops_m(self) -> float:
        return float(self.config.tower_top_z_m - self.cm_position_m[2])

    @property
    def first_element_tension_n(self) -> np.ndarray:
        """Tension of each chain's first element (the one at its tower top), N."""
        return self.tensions_n[:, 0]

    @property
    def cables(self) -> list[dict]:
        """Every cable group: tower, kind, count, force per real cable at the tower top, strength, utilisation.

        A chain's real cables share its force at equal strain (each carries its area share); a tiedown group's
        cables share equally, at the platform end (the top, which also carries the cable's weight).
        """
        from arecibo_casadi.model.loads import cable_groups

        return cable_groups(self.config, self.tower_top_tension_n, self.tiedown_tension_n)

    @property
    def max_utilisation(self) -> dict:
        """The most utilised cable group: ``{"cable": "T3:main", "utilisation": ...}``."""
        from arecibo_casadi.model.loads import most_utilised

        return most_utilised(self.cables)

    @property
    def tension_per_cable_n(self) -> np.ndarray:
        """Force at the tower top carried by one real cable of each chain (mains where it has them), N."""
        from arecibo_casadi.model.loads import chain_shares

        return self.tower_top_tension_n * chain_shares(self.config)[0]

    @property
    def max_tension_per_cable_n(self) -> float:
        """The largest per-real-cable force of a main or auxiliary, at a tower top, N."""
        return float(max(g["tension_per_real_cable_n"] for g in self.cables if g["kind"] != "tiedown"))

    @property
    def utilisation(self) -> np.ndarray:
        """Per-real-cable force at each chain's tower top over its breaking strength (1 = at breaking)."""
        from arecibo_casadi.model.loads import chain_shares

        shares, strengths = chain_shares(self.config)
        return self.tower_top_tension_n * shares / strengths

    @property
    def error_in_fp_m(self) -> float:
        d = self.cm_position_m[:2] - self.reference_cm_m[:2]
        return float(math.hypot(d[0], d[1]))

    @property
    def error_out_fp_m(self) -> float:
        return float(self.cm_position_m[2] - self.reference_cm_m[2])

    @property
    def pointing_accuracy_m(self) -> float:
        """Eq. 6.7: Z_cm tan(beta)."""
        return float(self.cm_position_m[2] * math.tan(self.tilt_rad))

    @property
    def pointing_error_arcsec(self) -> float:
        """The beam's pointing error (the feed's direction from the dish's centre against the commanded), arcsec."""
        return math.degrees(self.pointing_error_rad) * 3600.0

    @property
    def feed_position_error_m(self) -> float:
        """The feed's distance from its commanded point on the focal sphere, m."""
        return float(np.linalg.norm(self.feed_offset_m))

    @property
    def n_slack_elements(self) -> int:
        return int(np.sum(self.tensions_n <= 0.0))

    def plot(self):
        """Plan and elevation of the chains, tiedowns and platform, cables coloured by utilisation (a Figure)."""
        from arecibo_casadi.report.plotting import plot_network

        return plot_network(self)

    @property
    def warnings(self) -> list[str]:
        """Physically absurd but valid results (cable over its breaking strength, slack, below the dish)."""
        from arecibo_casadi.report.checks import equilibrium_warnings

        return equilibrium_warnings(self)

    def summary(self) -> dict:
        """The reported quantities as plain JSON-ready values (keys with units)."""
        return {
            "preset": self.config.name,
            "wind_speed_m_s": self.wind.speed_m_s,
            "wind_direction_deg": self.wind.direction_deg,
            "n_elements": self.config.n_elements,
            "cm_position_m": self.cm_position_m.tolist(),
            "depth_below_tower_tops_m": self.depth_below_tower_tops_m,
            "euler_rad": self.euler_rad.tolist(),
            "tilt_rad": self.tilt_rad,
            "pointing_accuracy_m": self.pointing_accuracy_m,
            "error_in_fp_m": self.error_in_fp_m,
            "error_out_fp_m": self.error_out_fp_m,
            "tower_top_deflection_m": self.tower_top_deflection_m.tolist(),
            "first_element_tension_n": self.first_element_tension_n.tolist(),
            "tower_top_tension_n": self.tower_top_tension_n.tolist(),
            "tension_per_cable_n": self.tension_per_cable_n.tolist(),
            "utilisation": self.utilisation.tolist(),
            "max_tension_per_cable_n": self.max_tension_per_cable_n,
            "cables": self.cables,
            "max_utilisation": self.max_utilisation,
            "tiedown_tension_n": None if self.tiedown_tension_n is None else self.tiedown_tension_n.tolist(),
            "jack_tension_n": self.jack_tension_n,
            "jack_load_n": None if self.jack_load_n is None else self.jack_load_n.tolist(),
            # the state the jacks were set in (locked lengths, the held height): its mass, resolved
            "jack_set_mass_kg": self.jack_set_mass_kg,
            "azimuth_deg": self.config.instruments.azimuth_deg,
            "zenith_deg": self.config.instruments.dome_zenith_deg,
            "feed_position_m": self.feed_position_m.tolist(),
            "focus_error_m": self.focus_error_m,
            "pointing_error_arcsec": self.pointing_error_arcsec,
            "feed_position_error_m": self.feed_position_error_m,
            # what the 'height' jacks hold (None in the other modes): see height_target_m
            "height_target_z_m": height_target_m(self.config) if self.config.network.tiedowns == "height" else None,
            "k_eff_n_per_m": float(np.mean(self.k_eff_per_tower_n_per_m)),
            "k_eff_per_tower_n_per_m": self.k_eff_per_tower_n_per_m.tolist(),
            "residual_norm": self.residual_norm,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "method": self.method,
            "continuation_steps": self.continuation_steps,
            "warnings": self.warnings,
            "provenance": provenance(self.config, tolerance=self.extras.get("tolerance")),
        }


# --------------------------------------------------------------------------- guess


def _tiedown_pull_n(config: AreciboConfig, depth_m: float) -> float:
    """The tiedowns' total downward pull on a level platform ``depth_m`` below the tower tops, N (for the guess:
    every mode at the jacks' set tension, which a locked or height-holding network stays near)."""
    z_cm = config.tower_top_z_m - depth_m
    return sum(
        td.count * config.network.tiedown_tension_n + td.weight_per_length_n_per_m * max(z_cm - td.anchor_m[2], 0.0)
        for td in derive(config).tiedowns
    )


def _bisect(f, a: float, b: float, xtol: float) -> float:
    """A root of f in [a, b], where f(a) and f(b) differ in sign, to ``xtol`` by bisection.

    Ours rather than scipy's brentq: this is only the initial guess (the rootfinder refines it), and importing
    scipy.optimize for it cost 0.4-0.8 s of every command's start-up.
    """
    fa = f(a)
    while b - a > xtol:
        m = 0.5 * (a + b)
        fm = f(m)
        if fm == 0.0:
            return m
        if (fm < 0.0) == (fa < 0.0):
            a, fa = m, fm
        else:
            b = m
    return 0.5 * (a + b)


def _chord_solution(config: AreciboConfig, k_eff: float) -> tuple[float, float, float]:
    """Depth h, tower deflection delta and tension T of straight cables holding a level platform.

    A 1-D force balance: three straight cables (each tower's chains lumped: their area summed, at the mains'
    unstretched length) of length L = sqrt(Lh^2 + h^2), Lh = rad_t - delta - rad_p, tension T = EA (L / l_u - 1),
    carry the platform, half their weight and the tiedowns' pull; the tower top balances k delta = T Lh / L.
    """
    d = derive(config)
    area = sum(ch.area_m2 for ch in d.chains) / 3.0
    ea = area * config.cables.youngs_modulus_pa
    thermal = d.thermal_factor
    # the chains' own unstretched lengths (overrides included), weighted by their areas: a guess from eq. 3.6's
    # length puts a platform hung on longer cables metres too high, where Newton starts with slack cables
    l_u = sum(ch.unstretched_length_m * ch.area_m2 for ch in d.chains) / sum(ch.area_m2 for ch in d.chains) * thermal
    span0 = config.tower_radius_m - config.platform.attach_radius_m
    g = config.gravity_m_s2
    weight = config.platform.mass_kg * g + 1.5 * config.cables.density_kg_m3 * area * l_u * g

    def tension(length):
        return max(ea * (length / l_u - 1.0), 0.0)

    def deflection(h):
        def bal(delta):
            lh = span0 - delta
            length = math.hypot(lh, h)
            return k_eff * delta - tension(length) * lh / length

        hi = span0 * (1 - 1e-9)
        if bal(hi) <= 0:
            return hi
        return _bisect(bal, 0.0, hi, xtol=1e-12) if bal(0.0) < 0 else 0.0

    def vertical(h):
        delta = deflection(h)
        lh = span0 - delta
        length = math.hypot(lh, h)
        load = weight + (_tiedown_pull_n(config, h) if d.tiedowns else 0.0)
        return 3.0 * tension(length) * h / length - load

    h_hi = l_u
    while vertical(h_hi) < 0 and h_hi < 1e6:
        h_hi *= 2.0
    h = _bisect(vertical, 1e-9 * l_u, h_hi, xtol=1e-10)
    delta = deflection(h)
    lh = span0 - delta
    return h, delta, tension(math.hypot(lh, h))


def initial_guess(config: AreciboConfig) -> np.ndarray:
    """Geometric initial guess of q for the zero-wind equilibrium (level, centred platform)."""
    d = derive(config)
    structure = structure_of(config)
    lay = structure.state_layout
    k_avg = float(np.mean(d.towers.k_used_n_per_m))
    h, delta, tension = _chord_solution(config, k_avg)
    n = config.n_elements
    z_top = config.tower_top_z_m
    q = np.zeros(lay.nq)
    z_cm = z_top - h
    r = config.platform.attach_radius_m
    for j, ch in enumerate(d.chains):
        a = TOWER_ANGLES_RAD[ch.tower]
        top = np.array(
            [(config.tower_radius_m - delta) * math.cos(a), (config.tower_radius_m - delta) * math.sin(a), z_top]
        )
        att = attachment_body_m(r, body_offset_m(config), ch.attach_unit) + np.array([0, 0, z_cm])
        lh = math.hypot(*(att[:2] - top[:2]))
        length = math.hypot(lh, h)
        t_h = max(tension * lh / length, 1.0) * ch.area_m2 / (sum(c.area_m2 for c in d.chains) / 3.0)
        w_line = config.cables.density_kg_m3 * ch.area_m2 * config.gravity_m_s2 * length / lh
        sag_mid = w_line * lh**2 / (8.0 * max(t_h, 1.0))
        for k in range(1, n):
            s_ = k / n
            pt = top + s_ * (att - top)
            pt[2] -= 4.0 * sag_mid * s_ * (1.0 - s_)
            q[lay.node(j, k)] = pt
    q[lay.cm] = [0.0, 0.0, z_cm]
    return q


# --------------------------------------------------------------------------- solver


@functools.lru_cache(maxsize=32)
def _height_residual(structure: Structure) -> ca.Function:
    """The static residual with the jack tension as an extra unknown: z = [q; T], wpt = [w; p; target z_cm].

    The extra equation holds the centre of mass at the target height (m); the unknown T (N, one tiedown at its
    jack) is scaled by 1e5 N so that the Newton matrix stays balanced.
    """
    system = build_system(structure)
    lay = structure.state_layout
    index = structure.parameter_layout.index
    z = ca.SX.sym("z", lay.nq + 1)
    wpt = ca.SX.sym("wpt", 3 + structure.parameter_layout.size + 1)
    q, jack = z[: lay.nq], z[lay.nq] * JACK_SCALE_N
    wp = wpt[:-1]
    wp = ca.vertcat(wp[: 3 + index["jack_tension_n"]], jack, wp[3 + index["jack_tension_n"] + 1 :])
    res = ca.vertcat(system.static_residual(q, wp), q[lay.cm][2] - wpt[-1])
    return ca.Function("height_residual", [z, wpt], [res], ["z", "wpt"], ["residual"])


#: the scale of the 'height' mode's jack-tension unknown, N
JACK_SCALE_N = 1.0e5


@functools.lru_cache(maxsize=32)
def rootfinder(structure: Structure, tol: float, max_iter: int, height: bool = False) -> ca.Function:
    system = build_system(structure)
    return ca.rootfinder(
        "equilibrium",
        "newton",
        _height_residual(structure) if height else system.static_residual,
        {
            "abstol": tol,
            "abstolStep": 1e-14,
            "max_iter": max_iter,
            "error_on_fail": False,
            "line_search": True,
            # a failed first attempt is handled by the continuation; do not flood logs with NaN warnings
            "show_eval_warnings": False,
        },
    )


def residual_floor(config: AreciboConfig) -> float:
    """Round-off floor of the scaled residual: about eps E A N / W (stiff cables, light platforms).

    The tension of an element is E A times a strain computed from lengths; its
    round-off is E A times a few machine epsilons, summed over the elements.
    The effective tolerance is the larger of the requested one and this floor,
    rounded up to a power of ten.
    """
    d = derive(config)
    ea = max(ch.area_m2 for ch in d.chains) * config.cables.youngs_modulus_pa
    weight = config.platform.mass_kg * config.gravity_m_s2
    return 1e-14 * ea * config.n_elements / weight


def effective_tolerance(config: AreciboConfig, tol: float) -> float:
    floor = residual_floor(config)
    if floor <= tol:
        return tol
    return 10.0 ** math.ceil(math.log10(floor))


def _residual_norm(system: System, q: np.ndarray, wp: np.ndarray) -> float:
    r = np.asarray(system.static_residual(q, wp)).ravel()
    return float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf


def _newton(structure, system, q0, wp, tol, max_iter):
    rf = rootfinder(structure, tol, max_iter)
    q = np.asarray(rf(q0, wp)).ravel()
    stats = rf.stats()
    iters = int(stats.get("iter_count", -1))
    res = _residual_norm(system, q, wp) if np.all(np.isfinite(q)) else math.inf
    return q, res, iters


def static_state(config: AreciboConfig, p: np.ndarray, guess: np.ndarray, tol: float = DEFAULT_TOL) -> np.ndarray:
    """The static state q of ``config``'s structure at the parameter vector ``p`` (still air), by Newton from
    ``guess`` (a nearby equilibrium's q): the quasi-static predictions of the controllers (:mod:`arecibo_casadi.
    control`), whose parameters (the jacks' strokes) are not configuration fields. ConvergenceError if it fails."""
    structure = structure_of(config)
    system = build_system(structure)
    tol = effective_tolerance(config, tol)
    q, res, iters = _newton(structure, system, np.asarray(guess, float), np.concatenate([np.zeros(3), p]), tol, 60)
    if not (np.all(np.isfinite(q)) and res <= tol * 10):
        raise ConvergenceError("quasi-static state not found", residual_norm=res, iterations=iters)
    return q


def _interpolate(p_a: np.ndarray, p_b: np.ndarray, lam: float) -> np.ndarray:
    """Parameters on the path a -> b: geometric where both are positive, linear otherwise."""
    out = (1.0 - lam) * p_a + lam * p_b
    pos = (p_a > 0) & (p_b > 0)
    out[pos] = np.exp((1.0 - lam) * np.log(p_a[pos]) + lam * np.log(p_b[pos]))
    return out


def _continuation(structure, system, q_start, wp_start, wp_target, tol, max_iter, min_step=1.0 / 256, max_solves=80):
    """Walk the solution from wp_start to wp_target; return (q, residual, iterations, steps).

    The step in the path parameter doubles after a success and halves after a
    failure; below ``min_step`` or after ``max_solves`` Newton solves the walk
    stops with a ConvergenceError that reports the best residual seen.
    """
    lam, step, q = 0.0, 0.25, q_start
    total_iter, steps, solves = 0, 0, 0
    best_failed = math.inf
    last = (q_start, math.inf)
    while lam < 1.0:
        trial = min(1.0, lam + step)
        wp = _interpolate(wp_start, wp_target, trial)
        wp[:3] = (1.0 - trial) * wp_start[:3] + trial * wp_target[:3]
        q_new, res, it = _newton(structure, system, q, wp, tol, max_iter)
        total_iter += max(it, 0)
        solves += 1
        if res <= tol * 10:
            q, lam, steps = q_new, trial, steps + 1
            step = min(step * 2.0, 0.5)
            last = (q, res)
            continue
        best_failed = min(best_failed, res)
        step /= 2.0
        if step < min_step or solves >= max_solves:
            raise ConvergenceError(
                "equilibrium continuation stalled",
                residual_norm=best_failed,
                iterations=total_iter,
                detail=f"reached {lam:.4f} of the path from the nominal parameters to the requested ones "
                f"after {solves} Newton solves",
            )
    return last[0], last[1], total_iter, steps


#: the element count of the coarse solution that starts a fine one when Newton from the chords fails
COARSE_ELEMENTS = 5


def prolong(coarse: Equilibrium, n_elements: int) -> np.ndarray:
    """q for ``n_elements`` per cable from a coarser equilibrium: each cable's polyline (tower top, nodes,
    attachment point) resampled at N equal steps of its node index; the platform as it is."""
    chains = derive(coarse.config).chains
    lay = structure_of(coarse.config.replace(n_elements=n_elements)).state_layout
    q = np.zeros(lay.nq)
    nc = coarse.config.n_elements
    s_coarse = np.linspace(0.0, 1.0, nc + 1)
    s_fine = np.linspace(0.0, 1.0, n_elements + 1)
    for c, ch in enumerate(chains):
        top = coarse.tower_top_positions_m[ch.tower]
        pts = np.vstack([top, *coarse.node_positions_m[c], coarse.attachment_points_m[c]])
        fine = np.column_stack([np.interp(s_fine, s_coarse, pts[:, k]) for k in range(3)])
        for k in range(1, n_elements):
            q[lay.node(c, k)] = fine[k]
    q[lay.cm] = coarse.cm_position_m
    q[lay.euler] = coarse.euler_rad
    return q


def _anchor_parameters(config: AreciboConfig) -> tuple[AreciboConfig, np.ndarray]:
    """The nominal configuration with ``config``'s structure: the start of a continuation."""
    from arecibo_casadi.config.presets import original

    counts = {}
    if config.network.layout == "as_built" or config.network.removed:  # the counts set the chains, so the graph
        counts = {"cables.n_per_tower": config.cables.n_per_tower, "cables.n_auxiliary": config.cables.n_auxiliary}
    # the path starts at eq. 3.6's lengths: overridden lengths are walked to, as any other parameter
    base = original().replace(
        n_elements=config.n_elements,
        tower_top_model=config.tower_top_model,
        network=dataclasses.replace(config.network, length_overrides=()),
        **{
            "aero.gregorian": config.aero.gregorian,
            "aero.cable_drag_law": config.aero.cable_drag_law,
            **counts,
        },
    )
    return base, model_parameters(base)


def check_inputs(config, wind=None) -> None:
    """ConfigError naming the argument when ``config`` is not an AreciboConfig or ``wind`` not a SteadyWind."""
    if not isinstance(config, AreciboConfig):
        raise ConfigError(
            "config", type(config).__name__, "an AreciboConfig (a preset such as arecibo_casadi.original())"
        )
    if wind is not None and not isinstance(wind, SteadyWind):
        raise ConfigError("wind", type(wind).__name__, "a SteadyWind (arecibo_casadi.SteadyWind(speed_m_s=10))")


def solve_equilibrium(
    config: AreciboConfig,
    wind: SteadyWind = CALM,
    *,
    guess: np.ndarray | None = None,
    tol: float = DEFAULT_TOL,
    max_iter: int = 60,
    reference: Equilibrium | None = None,
) -> Equilibrium:
    """Static equilibrium of ``config`` under a steady ``wind`` (velocities zero).

    ``guess`` (q) defaults to the geometric guess, or to the zero-wind equilibrium
    when there is wind. ``tol`` bounds the scaled residual (max norm); it is
    raised to the round-off floor of very stiff configurations
    (:func:`residual_floor`), and the tolerance used is in ``extras``.
    ``reference`` is the zero-wind equilibrium used for the focal-plane errors
    (computed when not given). Raises ConvergenceError with
    the residual and iteration count when no equilibrium is found.
    """
    check_inputs(config, wind)
    t0 = time.perf_counter()
    tol = effective_tolerance(config, tol)
    structure = structure_of(config)
    system = build_system(structure)
    p = model_parameters(config)
    wp = np.concatenate([wind.vector(), p])
    calm = wind.speed_m_s == 0.0

    if not calm and reference is None:
        reference = solve_equilibrium(config, CALM, tol=tol, max_iter=max_iter)
    if guess is None:
        # the zero-wind state where it is this structure's (a reference of another network, such as the intact one
        # of a failure run whose break removed a whole chain, has other nodes: the geometric guess then)
        same = reference is not None and structure_of(reference.config) == structure
        guess = reference.q if (same and not calm) else initial_guess(config)

    method, cont_steps = "newton", 0
    q, res, iters = _newton(structure, system, guess, wp, tol, max_iter)
    if not res <= tol and calm and config.n_elements > COARSE_ELEMENTS:
        # fine cables: start from the coarse solution, its nodes moved onto the fine chain (a Newton guess far
        # better than the straight chords when the platform is light and the towers soft)
        try:
            coarse = solve_equilibrium(config.replace(n_elements=COARSE_ELEMENTS), CALM, tol=tol, max_iter=max_iter)
        except ConvergenceError:
            coarse = None
        if coarse is not None:
            q2, res2, it2 = _newton(structure, system, prolong(coarse, config.n_elements), wp, tol, max_iter)
            iters += max(it2, 0)
            if res2 <= tol:
                q, res, method = q2, res2, "newton from the coarse solution"
    if not res <= tol and calm and config.tower_top_model == "closed_form":
        # the exact tower-top balance is better conditioned where the closed form's tower top moves far (soft
        # towers, light platforms); its equilibrium lies within centimetres of the closed form's
        try:
            exact = solve_equilibrium(config.replace(tower_top_model="exact"), CALM, tol=tol, max_iter=max_iter)
        except ConvergenceError:
            exact = None
        if exact is not None:
            q4, res4, it4 = _newton(structure, system, exact.q, wp, tol, max_iter)
            iters += max(it4, 0)
            if res4 <= tol:
                q, res, method = q4, res4, "newton from the exact tower-top solution"
    if not res <= tol:
        method = "continuation"
        if calm:
            base, p_base = _anchor_parameters(config)
            wp_start = np.concatenate([np.zeros(3), p_base])
            q_start, res0, it0 = _newton(structure, system, initial_guess(base), wp_start, tol, max_iter)
            if not res0 <= tol:
                raise ConvergenceError("nominal equilibrium failed", residual_norm=res0, iterations=it0)
        else:
            wp_start = np.concatenate([np.zeros(3), p])
            q_start = reference.q
        q, res, it_c, cont_steps = _continuation(structure, system, q_start, wp_start, wp, tol, max_iter)
        iters += it_c
        # polish at the target
        q2, res2, it2 = _newton(structure, system, q, wp, tol, max_iter)
        iters += max(it2, 0)
        if res2 <= res:
            q, res = q2, res2
    if not (np.all(np.isfinite(q)) and res <= tol * 10):
        raise ConvergenceError("equilibrium not found", residual_norm=res, iterations=iters, detail=method)
    jack = config.network.tiedown_tension_n if derive(config).tiedowns else None
    if jack is not None and config.network.tiedowns == "height":
        q, p, jack, it_h = _hold_height(config, structure, system, q, wp, tol, max_iter)
        wp = np.concatenate([wind.vector(), p])
        res = _residual_norm(system, q, wp)
        iters += it_h
        method += ", then the jack tension for the target height"
    elapsed = time.perf_counter() - t0
    result = _make_result(config, wind, system, q, p, res, iters, elapsed, reference, method, cont_steps)
    result = dataclasses.replace(result, parameters=p, jack_tension_n=jack)
    if jack is not None:
        result = dataclasses.replace(result, jack_load_n=jack_loads_n(result))
    result.extras["tolerance"] = tol
    return result


def jack_loads_n(eq: Equilibrium) -> np.ndarray:
    """The tension one tiedown carries at its jack, per corner group, N (issue 38 item 2).

    The tiedown's force on the platform (its top tension ``eq.tiedown_tension_n`` along the chord plus half its
    weight, docs/model.md N28) less the whole weight W of the cable: at the anchor the tension is
    ``|F_top - W e_z|``. With the chord's unit vector e (corner to anchor), c = -e_z and the top tension T, the
    tension along the chord is s = -W c / 2 + sqrt(T^2 - W^2 (1 - c^2) / 4), and the anchor's ``sqrt(T^2 - 2 s W c)``.
    Constant and height jacks carry their set (or solved) tension exactly; locked jacks whatever the network puts
    on them, which is what the record's load cells read.
    """
    config = eq.config
    tds = derive(config).tiedowns
    locked = config.network.tiedowns == "locked"
    lengths = locked_tiedown_lengths(config) if locked else None
    rot = np.array(rotation_matrix(*eq.euler_rad), dtype=float)
    r = config.platform.attach_radius_m * (1.0 + derive(config).platform_thermal_strain)  # the truss's plan, N43
    out = []
    for k, td in enumerate(tds):
        corner = eq.cm_position_m + rot @ attachment_body_m(r, body_offset_m(config), td.attach_unit)
        d = np.asarray(td.anchor_m) - corner
        chord = float(np.linalg.norm(d))
        c = -d[2] / chord
        weight = td.weight_per_length_n_per_m * (lengths[k] if locked else chord)
        top = float(eq.tiedown_tension_n[k])
        s = -0.5 * weight * c + math.sqrt(max(top**2 - 0.25 * weight**2 * (1.0 - c**2), 0.0))
        out.append(math.sqrt(max(top**2 - 2.0 * s * weight * c, 0.0)) / td.count)
    return np.array(out)


def equilibrium_parameters(equilibrium: Equilibrium) -> np.ndarray:
    """The parameter vector an equilibrium holds at (the 'height' mode's solved jack tension included)."""
    if equilibrium.parameters is not None:
        return equilibrium.parameters
    return model_parameters(equilibrium.config)


def height_target_m(config: AreciboConfig) -> float:
    """The centre-of-mass height the 'height' mode's jacks hold, m.

    ``network.height_target_z_m``, or by default the height at which the jacks at their set tension
    (``network.tiedown_tension_n``) hold the platform at the reference temperature: the jacks then keep the
    platform where it was set as the temperature changes.
    """
    net = config.network
    if net.height_target_z_m is not None:
        return net.height_target_z_m
    return _reference_height_m(config)


def _constant_jack_reference(config: AreciboConfig) -> AreciboConfig:
    """The reference state of the jacks, where they were set (issue 25 item 4): the intact telescope (no cable
    removed), its set mass (``network.jack_set_mass_kg``, by default the configuration's), the reference
    temperature, the tiedowns at their set tension, the dome and the carriage house at the zenith (N40: the
    instruments' reference pose). Locked jacks keep the lengths of that state, and 'height' jacks its height,
    whatever is lost, added or moved later."""
    net = config.network
    return config.replace(
        **{
            "network.tiedowns": "constant",
            "network.removed": (),
            "network.temperature_change_k": 0.0,
            "network.backstay_expansion": False,
            "network.tower_expansion": False,
            "instruments.azimuth_deg": 0.0,
            "instruments.dome_zenith_deg": 0.0,
            "instruments.carriage_zenith_deg": 0.0,
            "platform.mass_kg": config.platform.mass_kg if net.jack_set_mass_kg is None else net.jack_set_mass_kg,
        }
    )


@functools.lru_cache(maxsize=64)
def _reference_equilibrium(config: AreciboConfig) -> Equilibrium:
    return solve_equilibrium(_constant_jack_reference(config))


def _reference_height_m(config: AreciboConfig) -> float:
    return float(_reference_equilibrium(config).cm_position_m[2])


def model_parameters(
    config: AreciboConfig, *, extra_damping_per_s: float = 0.0, jack_tension_n: float | None = None
) -> np.ndarray:
    """The model parameter vector of ``config`` (:func:`~arecibo_casadi.model.parameters.parameter_vector`) with
    the unstretched lengths of locked tiedowns resolved from the reference equilibrium
    (:func:`locked_tiedown_lengths`). ``jack_tension_n`` replaces the set jack tension."""
    lengths = None
    if config.network.tiedowns == "locked" and derive(config).tiedowns:
        lengths = locked_tiedown_lengths(config)
    return parameter_vector(
        config, extra_damping_per_s=extra_damping_per_s, jack_tension_n=jack_tension_n, tiedown_lengths_m=lengths
    )


def temperature_direction(config: AreciboConfig) -> tuple[tuple[str, ...], np.ndarray]:
    """(names, d p / d T): the model parameters that a change of the network's temperature moves, and the change of
    the whole parameter vector per kelvin (every thermal effect is linear in dT: strains alpha dT, the tower tops'
    shifts and rises; a locked network keeps its reference lengths). A temperature ramp follows this direction, so
    that a run at dT(t) sees the parameters of the configuration at dT(t) (docs/model.md N43)."""
    p0 = model_parameters(config.replace(**{"network.temperature_change_k": 0.0}))
    p1 = model_parameters(config.replace(**{"network.temperature_change_k": 1.0}))
    direction = p1 - p0
    names = structure_of(config).parameter_layout.names
    return tuple(n for n, d in zip(names, direction, strict=True) if d != 0.0), direction


def locked_tiedown_lengths(config: AreciboConfig) -> tuple[float, ...]:
    """Unstretched lengths of locked tiedowns (all cables of a corner), m (docs/model.md N28).

    The jacks are locked in the reference state (:func:`_constant_jack_reference`): each tiedown's length then
    is its chord there, and its top tension (mean tension plus half its fixed weight w l) the constant jack's
    (the set tension plus the weight w L of the chord L), so that at the reference temperature the locked network
    is in the very equilibrium of the constant-tension one.
    """
    eq = _reference_equilibrium(config)
    # the intact reference is level and centred; the lengths per cable do not depend on a group's count
    rot = np.array(rotation_matrix(*eq.euler_rad), dtype=float)
    r = config.platform.attach_radius_m
    out = []
    for td in derive(config).tiedowns:
        corner = eq.cm_position_m + rot @ attachment_body_m(r, body_offset_m(eq.config), td.attach_unit)
        length = float(np.linalg.norm(np.asarray(td.anchor_m) - corner))
        ea = td.area_m2 * td.modulus_pa
        w, top = td.weight_per_length_n_per_m, td.count * config.network.tiedown_tension_n
        top = top + w * length
        l_u = length
        for _ in range(8):  # EA (L / l - 1) = top - w l / 2: a contraction by w l / (2 EA), 1e-4
            l_u = length / (1.0 + (top - 0.5 * w * l_u) / ea)
        out.append(l_u)
    return tuple(out)


def _hold_height(config, structure, system, q, wp, tol, max_iter):
    """Solve q and the jack tension together so that the centre of mass sits at the target height."""
    index = structure.parameter_layout.index
    jack0 = float(wp[3 + index["jack_tension_n"]])
    rf = rootfinder(structure, tol, max_iter, height=True)
    wpt = np.append(wp, height_target_m(config))
    z = np.asarray(rf(np.append(q, jack0 / JACK_SCALE_N), wpt)).ravel()
    iters = int(rf.stats().get("iter_count", -1))
    r = np.asarray(_height_residual(structure)(z, wpt)).ravel()
    res = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
    if not res <= tol * 10:
        raise ConvergenceError(
            "no jack tension holds the target height",
            residual_norm=res,
            iterations=iters,
            detail=f"target centre-of-mass height {height_target_m(config):g} m",
        )
    jack = float(z[-1] * JACK_SCALE_N)
    if jack < 0:
        raise ConvergenceError(
            "the jacks would have to push to hold the target height",
            residual_norm=res,
            iterations=iters,
            detail=f"jack tension {jack:.4g} N at target {height_target_m(config):g} m",
        )
    return z[:-1], model_parameters(config, jack_tension_n=jack), jack, iters


def _make_result(config, wind, system, q, p, res, iters, elapsed, reference, method, cont_steps) -> Equilibrium:
    lay = system.layout
    x = np.concatenate([q, np.zeros_like(q)])
    out = system.outputs(x=x, w=wind.vector(), p=p)
    n = config.n_elements
    nc = lay.n_chains
    nodes = np.array([[q[lay.node(c, k)] for k in range(1, n)] for c in range(nc)]).reshape(nc, n - 1, 3)
    cm = q[lay.cm].copy()
    ref_cm = reference.cm_position_m if reference is not None else cm
    return Equilibrium(
        config=config,
        wind=wind,
        q=q,
        cm_position_m=cm,
        euler_rad=q[lay.euler].copy(),
        tilt_rad=float(out["tilt"]),
        node_positions_m=nodes,
        attachment_points_m=np.asarray(out["attach_points"]).reshape(nc, 3),
        tower_top_positions_m=np.asarray(out["tower_tops"]).reshape(3, 3),
        tower_top_deflection_m=np.asarray(out["tower_deflection"]).ravel(),
        tensions_n=np.asarray(out["tensions"]).reshape(nc, n),
        k_eff_per_tower_n_per_m=p[[system.parameters.index[f"k_eff_t{i}_n_per_m"] for i in (1, 2, 3)]],
        residual_norm=res,
        iterations=iters,
        solve_time_s=elapsed,
        reference_cm_m=np.asarray(ref_cm).copy(),
        method=method,
        continuation_steps=cont_steps,
        tower_top_tension_n=np.asarray(out["tower_top_force"]).ravel(),
        tiedown_tension_n=np.asarray(out["tiedown_tension"]).ravel(),
        feed_position_m=np.asarray(out["feed_position"]).ravel(),
        focus_error_m=float(out["focus_error"]),
        pointing_error_rad=float(out["pointing_error"]),
        feed_offset_m=np.asarray(out["feed_offset"]).ravel(),
    )


@functools.lru_cache(maxsize=32)
def _sensitivity_functions(structure: Structure, height: bool) -> tuple[ca.Function, ca.Function]:
    """Jacobians of the (height-augmented) static residual with respect to the unknowns and to [w; p]."""
    system = build_system(structure)
    if height:
        fn = _height_residual(structure)
        z = ca.SX.sym("z", fn.size1_in(0))
        wpt = ca.SX.sym("wpt", fn.size1_in(1))
        r = fn(z, wpt)
        return ca.Function("r_z", [z, wpt], [ca.jacobian(r, z)]), ca.Function("r_p", [z, wpt], [ca.jacobian(r, wpt)])
    q = ca.SX.sym("q", system.nq)
    wp = ca.SX.sym("wp", system.static_residual.size1_in(1))
    r = system.static_residual(q, wp)
    return ca.Function("r_q", [q, wp], [ca.jacobian(r, q)]), ca.Function("r_p", [q, wp], [ca.jacobian(r, wp)])


def sensitivity(eq: Equilibrium, d_parameters: np.ndarray) -> tuple[np.ndarray, float | None]:
    """(dq, d jack tension) of an equilibrium for a change ``d_parameters`` of its parameter vector.

    The implicit function theorem on the graph's static residual R(q, p) = 0: dq = -R_q^-1 R_p dp. In the
    'height' mode the jack tension is an unknown too (and the centre-of-mass height is held), so the second value
    is its change (N per unit of the direction); otherwise it is None. ``d_parameters`` is, for example, the
    change of :func:`~arecibo_casadi.model.parameters.parameter_vector` per kelvin.
    """
    structure = structure_of(eq.config)
    height = eq.config.network.tiedowns == "height" and eq.jack_tension_n is not None
    r_x, r_p = _sensitivity_functions(structure, height)
    p = equilibrium_parameters(eq)
    wp = np.concatenate([eq.wind.vector(), p])
    dwp = np.concatenate([np.zeros(3), np.asarray(d_parameters, dtype=float)])
    if height:
        z = np.append(eq.q, eq.jack_tension_n / JACK_SCALE_N)
        wpt = np.append(wp, height_target_m(eq.config))
        dz = -np.linalg.solve(np.asarray(r_x(z, wpt)), np.asarray(r_p(z, wpt)) @ np.append(dwp, 0.0))
        return dz[:-1], float(dz[-1] * JACK_SCALE_N)
    dq = -np.linalg.solve(np.asarray(r_x(eq.q, wp)), np.asarray(r_p(eq.q, wp)) @ dwp)
    return dq, None


__all__ = ["Equilibrium", "solve_equilibrium", "sensitivity", "initial_guess", "DEFAULT_TOL", "RIGID_K_EFF_N_PER_M"]
