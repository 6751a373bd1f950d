"""The time-domain problem every integrator solves, as CasADi Functions built once per shape.

The integrated state is the displacement from a reference state,
``z = x - x_ref`` (``x_ref`` the equilibrium the run starts from). Positions
of 150 m would otherwise swamp a relative tolerance: ``rtol`` times 150 m is
0.15 mm at ``rtol = 1e-6``, more than the millimetre motions being computed.
With ``z`` the tolerances act on the motion itself.

The right-hand side takes one parameter vector

    P = [x_ref (nx); t_offset (1); wind parameters (5 + 7 n_harmonics, or 7 + 3 n_window for a gust series);
         model parameters; cable events (5 per slot, EVENT_FIELDS); ramp rates (one per ramped parameter)]

so that runs in chunks (progress reports) reuse one integrator: chunk k runs
in local time from 0 and sees the wind at ``t_offset + t``. The shape of the
graph is fixed by the model :class:`~arecibo_casadi.model.assemble.Structure`,
the number of gust harmonics (or of a gust series' window samples: each chunk gets the window that covers it,
:meth:`Problem.with_wind`) and the chains of the event slots; every number is in ``P``.

Cable events (issue 14, :mod:`arecibo_casadi.simulate.failure`): slot k belongs to chain ``event_chains[k]`` and holds
(start time t_k, ramp time tau_k, area fraction a_k, drag-diameter fraction d_k, length fraction l_k). A socket
slip grows the chain's unstretched length by the factor 1 + sum_k l_k r_k(t). The chain's area and drag
diameter are scaled by s_j(t) = max(1 - sum_k a_k r_k(t), S_MIN), r_k the linear ramp from 0 at t_k to 1 at
t_k + tau_k: the broken cables' force goes to zero over the rupture time. Area scales the chain's stiffness,
damping, weight and mass together, so a chain that loses every cable keeps its own dynamics (a ghost of S_MIN of
its size) while its force on the tower top and the platform vanishes. A slot with t_k = NEVER_S never acts.

Ramped parameters (issue 26: the instruments' angles of a tracking run, the tiedowns' lengths under the jacks, the
temperature of a night): model parameters named in ``ProblemShape.ramped`` change linearly within a chunk, p_i +
r_i t in the chunk's local time, r_i the rate in P; the caller sets each chunk's start values and rates
(:meth:`Problem.with_ramps`), so that a schedule is followed piecewise linearly, continuous across chunks.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from arecibo_casadi.model.assemble import Structure, build_system, build_zoned
from arecibo_casadi.model.geometry import TOWER_ANGLES_RAD
from arecibo_casadi.model.wind import n_wind_parameters, wind_expression

#: a break time that never comes, s
NEVER_S = 1.0e30
#: the fraction of a chain left when all its cables have broken (its force on the structure is this fraction)
S_MIN = 1.0e-6
#: parameters per event slot: start time, ramp time, area fraction lost, drag-diameter fraction lost, and the
#: relative growth of the chain's unstretched length (a socket slip)
EVENT_FIELDS = ("time_s", "rupture_s", "area_fraction", "drag_fraction", "length_fraction")
#: an event slot that never acts
IDLE_EVENT = (NEVER_S, 1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class ProblemShape:
    """What shapes the graph of a time-domain run (``event_chains``: the chain of each cable-event slot)."""

    structure: Structure
    n_harmonics: int = 0
    event_chains: tuple[int, ...] = ()
    n_window: int = 0  #: samples of a gust series' window per chunk (0: no series)
    ramped: tuple[str, ...] = ()  #: model parameters that ramp linearly within a chunk (their rates are in P)
    #: gust points along each chain where the gusts are coherent (0: one gust for the whole structure)
    points_per_cable: int = 0

    @property
    def n_points(self) -> int:
        """Gust points the graph reads: the platform's and ``points_per_cable`` along each chain (1 without)."""
        return 1 + len(self.structure.chain_towers) * self.points_per_cable if self.points_per_cable else 1


@dataclass(frozen=True)
class Problem:
    """Symbols and Functions of the time-domain problem (see the module docstring)."""

    shape: ProblemShape
    nx: int
    n_wind: int
    z: ca.SX
    t: ca.SX
    P: ca.SX
    ode_expr: ca.SX
    ode: ca.Function  #: (z, t, P) -> zdot
    jac: ca.Function  #: (z, t, P) -> d zdot / d z (sparse)

    def parameters(
        self, x_ref: np.ndarray, t_offset: float, wind_params: np.ndarray, p: np.ndarray, events=None, rates=None
    ) -> np.ndarray:
        """P of a run; ``events`` (n_slots, 5) rows of :data:`EVENT_FIELDS`, default: none ever acts; ``rates`` of
        the ramped parameters (per second), default 0."""
        n_slots = len(self.shape.event_chains)
        if events is None:
            events = np.tile(IDLE_EVENT, (n_slots, 1))
        events = np.asarray(events, dtype=float).reshape(n_slots, len(EVENT_FIELDS))
        rates = np.zeros(len(self.shape.ramped)) if rates is None else np.asarray(rates, dtype=float)
        return np.concatenate([x_ref, [t_offset], wind_params, p, events.ravel(), rates])

    def with_ramps(self, P: np.ndarray, p: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """A copy of P with the model parameters ``p`` (at the chunk's start) and the ramped parameters' rates."""
        n_p = self.shape.structure.parameter_layout.size
        rates = np.asarray(rates, dtype=float)
        if rates.shape != (len(self.shape.ramped),) or np.shape(p) != (n_p,):
            raise ValueError(f"{n_p} parameters and {len(self.shape.ramped)} rates expected")
        P = P.copy()
        start = self.nx + 1 + self.n_wind
        P[start : start + n_p] = p
        if len(rates):
            P[-len(rates) :] = rates
        return P

    def model_parameters(self, P: np.ndarray) -> np.ndarray:
        """The model parameter vector inside P (before any event scaling)."""
        start = self.nx + 1 + self.n_wind
        return np.asarray(P)[start : start + self.shape.structure.parameter_layout.size]

    def max_eigenvalue(self, P: np.ndarray) -> float:
        """|lambda|max of the cable chains, max over chains of 2 sqrt(EA / (l_e m_e)) = (2 / l_e) sqrt(E / rho), 1/s:
        the bound of an explicit integrator's step (RK4: h |lambda| <= 2.83).

        The top mode of a chain of equal masses and springs; within 6 % (above) of
        the Jacobian's largest eigenvalue at 5 to 40 elements (docs/results/modal.md).
        The shortest chain's element sets it (l_e is its plan distance times its length factor over N).
        """
        structure = self.shape.structure
        index = structure.parameter_layout.index
        p = self.model_parameters(P)
        n = structure.n_elements
        radius, tower_radius = p[index["attach_radius_m"]], p[index["tower_radius_m"]]
        rates = []
        for j, t in enumerate(structure.chain_towers):
            angle = TOWER_ANGLES_RAD[t]
            bx, by = radius * p[index[f"chain{j}_attach_x"]], radius * p[index[f"chain{j}_attach_y"]]
            plan = math.hypot(tower_radius * math.cos(angle) - bx, tower_radius * math.sin(angle) - by)
            l_e = p[index[f"chain{j}_length_factor"]] * plan * (1.0 + p[index["thermal_strain"]]) / n
            rates.append(2.0 / l_e * math.sqrt(p[index[f"chain{j}_modulus_pa"]] / p[index[f"chain{j}_density_kg_m3"]]))
        return max(rates)

    def with_offset(self, P: np.ndarray, t_offset: float) -> np.ndarray:
        """A copy of P with another chunk start time."""
        P = P.copy()
        P[self.nx] = t_offset
        return P

    def with_wind(self, P: np.ndarray, wind_params: np.ndarray) -> np.ndarray:
        """A copy of P with other wind parameters (a gust series' window for the next chunk)."""
        wind_params = np.asarray(wind_params, dtype=float)
        if wind_params.shape != (self.n_wind,):
            raise ValueError(f"wind parameters of length {self.n_wind} expected, not {wind_params.shape}")
        P = P.copy()
        P[self.nx + 1 : self.nx + 1 + self.n_wind] = wind_params
        return P


def chain_scales(t, events, event_chains: tuple[int, ...], n_chains: int, lengths: bool = False):
    """(area scale, drag-diameter scale[, unstretched-length scale]) of each chain at time t (CasADi or numpy;
    see the module docstring)."""
    lib = ca if isinstance(t, (ca.SX, ca.MX)) else np
    nf = len(EVENT_FIELDS)
    area = [1.0] * n_chains
    drag = [1.0] * n_chains
    length = [1.0] * n_chains
    for k, j in enumerate(event_chains):
        t_k, tau, a_k, d_k, l_k = (events[nf * k + i] for i in range(nf))
        ramp = lib.fmin(lib.fmax((t - t_k) / tau, 0.0), 1.0)
        area[j] = area[j] - a_k * ramp
        drag[j] = drag[j] - d_k * ramp
        length[j] = length[j] + l_k * ramp
    scales = [lib.fmax(a, S_MIN) for a in area], [lib.fmax(d, S_MIN) for d in drag]
    return (*scales, length) if lengths else scales


def event_parameters(p, t, events, shape: ProblemShape):
    """The model parameters at time t with each chain's area and drag diameter scaled by its events."""
    layout = shape.structure.parameter_layout
    area, drag, length = chain_scales(t, events, shape.event_chains, layout.n_chains, lengths=True)
    scale = [1.0] * layout.size
    for j in range(layout.n_chains):
        scale[layout.index[f"chain{j}_area_m2"]] = area[j]
        scale[layout.index[f"chain{j}_drag_diameter_m"]] = drag[j]
        scale[layout.index[f"chain{j}_length_factor"]] = length[j]
    return p * ca.vertcat(*scale)


@functools.lru_cache(maxsize=32)
def build_problem(shape: ProblemShape) -> Problem:
    system = build_system(shape.structure)
    nx = system.nx
    n_wind = n_wind_parameters(shape.n_harmonics, shape.n_window, shape.n_points)
    n_p = shape.structure.parameter_layout.size
    n_ev = len(EVENT_FIELDS) * len(shape.event_chains)
    n_ramp = len(shape.ramped)
    z = ca.SX.sym("z", nx)
    t = ca.SX.sym("t")
    P = ca.SX.sym("P", nx + 1 + n_wind + n_p + n_ev + n_ramp)
    x_ref = P[:nx]
    t_offset = P[nx]
    theta = P[nx + 1 : nx + 1 + n_wind]
    p = P[nx + 1 + n_wind : nx + 1 + n_wind + n_p]
    if shape.event_chains:
        p = event_parameters(p, t_offset + t, P[nx + 1 + n_wind + n_p : nx + 1 + n_wind + n_p + n_ev], shape)
    if n_ramp:
        index = shape.structure.parameter_layout.index
        rates = P[nx + 1 + n_wind + n_p + n_ev :]
        shift = [ca.SX(0.0)] * n_p
        for i, name in enumerate(shape.ramped):
            shift[index[name]] = rates[i] * t  # in the chunk's local time: p holds the value at its start
        p = p + ca.vertcat(*shift)
    w = wind_expression(t_offset + t, theta, shape.n_harmonics, shape.n_window, shape.n_points)
    if shape.points_per_cable:  # coherent gusts: an air velocity per gust point
        ode_expr = build_zoned(shape.structure, shape.points_per_cable).rhs(x_ref + z, w, p)
    else:
        ode_expr = system.rhs(x_ref + z, w, p)
    ode = ca.Function("ode", [z, t, P], [ode_expr], ["z", "t", "P"], ["zdot"])
    jac = ca.Function("ode_jac", [z, t, P], [ca.jacobian(ode_expr, z)], ["z", "t", "P"], ["jac"])
    return Problem(shape, nx, n_wind, z, t, P, ode_expr, ode, jac)
