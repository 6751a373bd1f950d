"""The physical bound of jack control (issue 36 item 1): the best any controller of the jacks can do on a night.

A controller knows less than the future; the bound knows all of it. Over the night's schedule (the track and the
temperature), on a grid of ``step_s``, the still-air static outputs y = (focus error, roll, pitch, each corner's
tiedown tension) are linear in the strokes s at every instant,

    y_k = y_ff(t_k) + G_k s_k,

``y_ff`` the static outputs with the jacks held and ``G_k`` their sensitivity to the strokes at that instant (central
differences of the static state, relinearised at every grid time: the dome's weight moves the sensitivity), and
one quadratic programme over the whole night chooses every stroke at once:

    min  (1 / T) integral |W (y(t) - y_set)|^2 dt,   y(t) linear between the grid times
    s.t. |s_k| <= travel, |s_k - s_{k-1}| <= rate step_s (k >= 1; the set-up before the night is free),
         min tension <= tiedown_k <= max force (each corner; a hard floor)

(the exact time mean of the square of the outputs interpolated linearly between the grid times, as the jacks move
between them: a run is measured every second, and the grid's points alone would misstate a fast-changing error) with
``W`` the MPC's own weights (an error of 0.5 mm of focus or 10 arcsec of tilt costs 1: the bound of the
controller's own objective), or the focus alone or the tilt alone (each metric's own floor, whatever the other
does). The floor is hard: the bound is of the strokes that keep every corner at or above it at every grid time
(the MPC's own floor is soft, and raised by its margin: what that costs is the controller's). Where no strokes
within the limits hold the floor, the QP is infeasible and the bound says so (IntegrationError) rather than stating
a figure of another problem. What the jacks cannot remove at all, the wind's own response, is the runs' (a wind run's
focus variance less the calm run's, both without control): the platform's modes are far faster than any jack.
The bound is quasi-static and linear in the strokes at each instant (the strokes are millimetres to centimetres);
CasADi's ``conic`` (OSQP) solves it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from arecibo_casadi.control.jacks import Jacks, output_vector, quasi_static_outputs
from arecibo_casadi.errors import ConfigError, IntegrationError

#: the objectives a bound minimises: the weight of each output (focus m, roll rad, pitch rad) per unit: the MPC's
#: own (an error of 0.5 mm or 10 arcsec costs 1), the focus alone, the tilt alone
_FOCUS, _TILT = 1.0 / 0.5e-3, 1.0 / (10.0 * math.pi / (180 * 3600))
OBJECTIVES = {"mpc": (_FOCUS, _TILT, _TILT), "focus": (_FOCUS, 0.0, 0.0), "tilt": (0.0, _TILT, _TILT)}


@dataclass(frozen=True)
class Bound:
    """The bound of one objective on a schedule: per grid time the strokes (m, per corner) and the static outputs
    they give (focus m, roll and pitch rad, tiedown tension per cable N)."""

    objective: str
    times_s: np.ndarray
    strokes_m: np.ndarray  #: (times, corners)
    focus_m: np.ndarray  #: focus error less the set point's
    tilt_rad: np.ndarray  #: sqrt(roll^2 + pitch^2)
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    tiedown_per_corner_n: np.ndarray  #: (times, corners): each corner's tension, the sum of its cables

    @property
    def focus_rms_m(self) -> float:
        """The rms over the night of the focus error interpolated linearly between the grid times."""
        return float(np.sqrt(time_mean_square(self.focus_m)))

    @property
    def tilt_rms_rad(self) -> float:
        """The rms of the tilt, its roll and pitch interpolated linearly between the grid times."""
        return float(np.sqrt(time_mean_square(self.roll_rad) + time_mean_square(self.pitch_rad)))


def interval_weights(K: int) -> np.ndarray:
    """T (K, K): for values a_k at K equally spaced times, a^T T a is the time mean of the square of their linear
    interpolant (per interval (a^2 + a b + b^2) / 3; a single value: itself squared)."""
    if K == 1:
        return np.ones((1, 1))
    T = np.zeros((K, K))
    for k in range(K - 1):
        T[k : k + 2, k : k + 2] += np.array([[1 / 3, 1 / 6], [1 / 6, 1 / 3]])
    return T / (K - 1)


def time_mean_square(values: np.ndarray) -> float:
    """The time mean of the square of ``values`` (equally spaced in time) interpolated linearly between them."""
    v = np.asarray(values, dtype=float)
    return float(v @ interval_weights(v.size) @ v)


@dataclass(frozen=True)
class Schedule:
    """The night's static model along its schedule: y_ff (times, outputs), G (times, outputs, corners), the
    tiedowns' cable counts, the set point's outputs."""

    times_s: np.ndarray
    y_ff: np.ndarray
    G: np.ndarray
    counts: np.ndarray
    setpoint: np.ndarray


def schedule(inputs, config, q0: np.ndarray, setpoint_p: np.ndarray, duration_s: float, step_s: float) -> Schedule:
    """:class:`Schedule` of a run's operation ``inputs`` (:class:`~arecibo_casadi.control.inputs.OperationInputs`)
    over ``duration_s`` every ``step_s``, from the static state ``q0``; ``setpoint_p`` the set point's parameters."""
    if not (math.isfinite(step_s) and 0 < step_s <= duration_s):
        raise ConfigError("step_s", step_s, f"a time step in (0, duration_s = {duration_s:g}] s")
    system, n = inputs.system, inputs.n_corners
    times = np.arange(0.0, duration_s + 0.5 * step_s, step_s)
    h = 0.005  # m of stroke: the sensitivity's central difference
    q = q0
    y_ff, G = [], []
    for t in times:
        p = inputs.parameters_at(float(t))
        seen, q = quasi_static_outputs(config, system, p, q)
        y_ff.append(output_vector(seen))
        cols = []
        for k in range(n):
            dp = np.zeros_like(p)
            dp[inputs.stroke_index[k]] = h
            up, _ = quasi_static_outputs(config, system, p + dp, q)
            down, _ = quasi_static_outputs(config, system, p - dp, q)
            cols.append((output_vector(up) - output_vector(down)) / (2 * h))
        G.append(np.column_stack(cols))
    counts = np.array([inputs.p_base[inputs.index[f"tiedown{k}_count"]] for k in range(n)])
    setpoint, _ = quasi_static_outputs(config, system, setpoint_p, q0)
    return Schedule(times, np.array(y_ff), np.array(G), counts, output_vector(setpoint))


def night_schedule(config, track, temperature_ramp, duration_s: float, step_s: float = 60.0, jacks=None) -> Schedule:
    """:func:`schedule` of a night as :func:`~arecibo_casadi.simulate.simulate` would run it (the configuration at
    the track's start, its equilibrium, the same operation inputs without a controller); the set point the
    controllers hold: the still-air static state with the instruments at the zenith at the start's temperature."""
    from arecibo_casadi.control.inputs import TRACK_PARAMETERS, operation_inputs, ramped_parameters
    from arecibo_casadi.equilibrium import solve_equilibrium, temperature_direction
    from arecibo_casadi.model.assemble import structure_of
    from arecibo_casadi.simulate.run import run_parameters

    if config.network.tiedowns != "locked":
        raise ConfigError("network.tiedowns", config.network.tiedowns, "'locked' (the bound moves the jacks)")
    az, za, cza = track.at(0.0)
    start = config.replace(
        **{
            "instruments.azimuth_deg": float(((az + 360.0) % 720.0) - 360.0),
            "instruments.dome_zenith_deg": float(za),
            "instruments.carriage_zenith_deg": float(cza),
        }
    )
    reference = solve_equilibrium(start)
    p = run_parameters(reference)
    heated = temperature_direction(start)[0] if temperature_ramp is not None else ()
    ramped = ramped_parameters(structure_of(start).parameter_layout, True, heated, True)
    inputs = operation_inputs(start, reference, p, ramped, track, temperature_ramp, None, jacks)
    setpoint_p = p.copy()
    for name in TRACK_PARAMETERS:
        setpoint_p[inputs.index[name]] = 0.0
    return schedule(inputs, start, reference.q, setpoint_p, duration_s, step_s)


def jack_bound(sched: Schedule, jacks: Jacks, objective: str = "mpc", rho: float = 1e-9) -> Bound:
    """The bound of ``objective`` (:data:`OBJECTIVES`) on ``sched`` with the jacks' limits ``jacks`` (see the module
    docstring); ``rho`` a vanishing weight on the moves (per mm, against an output error of one scale), for a unique
    optimum. IntegrationError with the solver's status where the QP fails."""
    if objective not in OBJECTIVES:
        raise ConfigError("objective", objective, "one of " + ", ".join(OBJECTIVES))
    K, n_y, n = sched.G.shape
    w = np.array(OBJECTIVES[objective], dtype=float)  # per output scale: the QP's units are scales and mm
    mm, kip = 1e-3, 4448.2216
    m = K * n
    T = interval_weights(K)
    Gs = [w[:, None] * sched.G[k][:3] * mm for k in range(K)]  # scaled outputs per mm of stroke
    r0 = [w * (sched.y_ff[k][:3] - np.array([sched.setpoint[0], 0.0, 0.0])) for k in range(K)]
    H = np.zeros((m, m))
    g = np.zeros(m)
    for k in range(K):
        sl = slice(n * k, n * (k + 1))
        for j in range(max(k - 1, 0), min(k + 2, K)):  # T is tridiagonal
            H[sl, n * j : n * (j + 1)] += 2 * T[k, j] * Gs[k].T @ Gs[j]
            g[sl] += 2 * T[k, j] * Gs[k].T @ r0[j]
    D = np.zeros((m, m))
    for k in range(K):
        D[n * k : n * (k + 1), n * k : n * (k + 1)] = np.eye(n)
        if k:
            D[n * k : n * (k + 1), n * (k - 1) : n * k] = -np.eye(n)
    H += 2 * rho * D.T @ D
    tens = np.zeros((m, m))  # kips per mm
    ff = np.zeros(m)  # kips
    for k in range(K):
        tens[n * k : n * (k + 1), n * k : n * (k + 1)] = sched.G[k][3:] * mm / kip
        ff[n * k : n * (k + 1)] = sched.y_ff[k][3:] / kip
    A = np.vstack([D, tens])
    step = jacks.rate_m_s * float(sched.times_s[1] - sched.times_s[0]) / mm if K > 1 else jacks.travel_m / mm
    travel = jacks.travel_m / mm
    lba_moves, uba_moves = np.full(m, -step), np.full(m, step)
    lba_moves[:n], uba_moves[:n] = -travel, travel  # the set-up before the night: any stroke
    floor = np.full(m, jacks.min_tension_n / kip) - ff  # a corner's floor (the sum of its cables), hard
    ceiling = np.tile(jacks.max_force_n * sched.counts / kip, K) - ff
    lba = np.concatenate([lba_moves, floor])
    uba = np.concatenate([uba_moves, ceiling])
    lbx, ubx = np.full(m, -travel), np.full(m, travel)
    opts = {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 400000, "polish": True}}
    qp = ca.conic(
        "jack_bound", "osqp", {"h": ca.DM(H).sparsity(), "a": ca.DM(A).sparsity()}, {**opts, "error_on_fail": False}
    )
    sol = qp(h=H, g=g, a=A, lba=lba, uba=uba, lbx=lbx, ubx=ubx)
    stats = qp.stats()
    x = np.asarray(sol["x"]).ravel()
    if not stats.get("success", False) or not np.all(np.isfinite(x)):
        # an infeasible QP is the physics' answer (no strokes within the limits hold the floor), not a figure
        raise IntegrationError(
            "the jacks' bound failed: no strokes within the travel and rate hold every corner at its floor, or the "
            "QP solver did not converge",
            time_reached_s=0.0,
            detail=str(stats.get("return_status")),
        )
    s = x.reshape(K, n) * mm
    y = sched.y_ff + np.einsum("kyn,kn->ky", sched.G, s)
    return Bound(
        objective=objective,
        times_s=sched.times_s,
        strokes_m=s,
        focus_m=y[:, 0] - sched.setpoint[0],
        tilt_rad=np.hypot(y[:, 1], y[:, 2]),
        roll_rad=y[:, 1],
        pitch_rad=y[:, 2],
        tiedown_per_corner_n=y[:, 3:],
    )


__all__ = [
    "Bound",
    "OBJECTIVES",
    "Schedule",
    "interval_weights",
    "jack_bound",
    "night_schedule",
    "schedule",
    "time_mean_square",
]
