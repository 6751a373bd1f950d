"""A model-predictive controller of the three jacks, built with CasADi (issue 26; docs/model.md N40).

Each corner's jacks move on their own to hold the feed's focus and the platform level while every tiedown stays
above the observatory's 5 kips and every jack within its travel, rate and force.

The prediction model is quasi-static and linear in the strokes: the platform's modes (0.1-0.5 Hz) are far faster
than the jacks (a move of minutes), so over the horizon the outputs y = (focus error, roll, pitch, each corner's
tiedown tension) follow the still-air static state:

    y_k = y_measured + [y_ff(t_k) - y_ff(t_0)] + G (s_k - s_0),   k = 1..N,   t_k = t_0 + T_s j_k,

with ``y_ff`` the static outputs along the run's known schedule (the track and the temperature, strokes held: the
preview) and ``G`` the static outputs' sensitivity to the strokes (central differences at the start; with
``relinearise_every`` recomputed at the decision's pose, issue 36 item 2). The
measured y closes the loop on everything the model does not know (wind, its own linearisation). Each sample
solves the quadratic programme

    min sum_k dj_k |W (y_k - y_set)|^2 + mu j_N |sigma / kip|^2 + rho sum_k |(s_k - s_{k-1}) / ds|^2
    s.t. |s_k| <= travel, |s_k - s_{k-1}| <= rate Ts dj_k, tiedown_k <= max force,
         tiedown_k + sigma >= min tension, sigma >= 0

over the horizon's knots j_k decisions ahead (``knots``; by default every decision, j_k = k, k = 1..``horizon``),
dj_k = j_k - j_{k-1} the decisions a knot stands for (a rectangle rule of the night's objective). Sparse knots far
ahead let one small QP look over the whole night: the jacks are so slow (a full stroke takes hours) that where
they must be an hour on decides where they go now (docs/model.md N47).

with CasADi's ``conic`` interface (OSQP; qpOASES by ``solver``), built once: only its linear term and bounds change
between samples, each solve warm-started from the last one's solution (shifted by a sample) and multipliers.
The tiedowns' floor is soft (the slacks sigma, one per corner: its largest shortfall over the horizon, costed as if
it lasted the horizon's j_N decisions): where no stroke within the limits keeps a tiedown above it (the dome's
weight in front of it can take more than the jacks give), the controller keeps it as high as it can instead of
giving up; the slack it needed is logged. One slack per corner rather than one per knot and corner keeps the QP at
3 (N + 1) variables (48 on the night's knots, not 90); benchmarks/bench_mpc.py measures the decision time of this
QP together with the CasADi matrices kept between solves, the two changes at once (docs/model.md N49). The first
move is applied; the next sample solves again (receding horizon).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from arecibo_casadi.control.jacks import output_vector

ARCSEC = math.pi / (180 * 3600)
#: knots that look over a night (160 decisions of 60 s = 2.67 h, the record's tracking time) on 15 knots: every
#: decision for the first 5, sparser beyond (docs/model.md N47); the registry's "mpc" and the operations study use them
NIGHT_KNOTS = (1, 2, 3, 4, 5, 10, 15, 20, 30, 40, 60, 80, 100, 120, 160)
#: the QP solvers' options: OSQP (the default) is silent; qpOASES (as fast) prints its licence banner on first use,
#: which would land in a command's output (and break --json)
QP_OPTIONS = {
    "osqp": {
        "osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 20000, "polish": True},
        "error_on_fail": False,
    },
    "qpoases": {"printLevel": "none", "error_on_fail": False},
}


@dataclass
class Mpc:
    """The controller (see the module docstring). ``focus_scale_m`` and ``tilt_scale_rad`` weight the outputs (an
    error of one scale costs 1), ``stroke_scale_m`` and ``rho`` the moves."""

    period_s: float = 60.0
    horizon: int = 10
    #: the horizon's knots in decisions ahead, strictly increasing positive integers (``None``: 1, 2, ..,
    #: ``horizon``); given, they set ``horizon`` to their number
    knots: tuple | None = None
    focus_scale_m: float = 0.5e-3
    tilt_scale_rad: float = 10 * ARCSEC
    stroke_scale_m: float = 1e-3
    rho: float = 1e-3
    #: kept above a corner's 5 kips (N): the prediction is linear, the margin covers its error
    tension_margin_n: float = 2.0 * 4448.2216
    #: the weight of a kip of a corner's largest shortfall below the floor over the horizon, per decision of the
    #: horizon (against an output error of one scale for one decision)
    slack_weight: float = 1.0e4
    solver: str = "osqp"
    #: the sensitivity G recomputed at the decision's own pose every this many decisions (0: once, at the start);
    #: the dome's weight moves it along a track (issue 36 item 2)
    relinearise_every: int = 0
    #: options merged over :data:`QP_OPTIONS` of the solver (a nested dict merges one level down: ``{"osqp":
    #: {"eps_abs": 1e-5}}`` changes that tolerance and keeps the others)
    qp_options: dict | None = None
    move_s: float = 0.0
    # set by :meth:`prepare`
    setpoint: dict = field(default_factory=dict)
    G: np.ndarray | None = None
    _preview: dict = field(default_factory=dict, repr=False)
    _preview_stack: dict = field(default_factory=dict, repr=False)
    _fixed: dict | None = field(default=None, repr=False)
    _qp: object | None = field(default=None, repr=False)
    #: the last decision's solution and multipliers, the next one's warm start
    _last: tuple | None = field(default=None, repr=False)
    solve_times_s: list = field(default_factory=list)
    _decisions: int = field(default=0, repr=False)

    def __post_init__(self):
        # refused where the controller is made, before any run builds a graph
        r = self.relinearise_every
        if not (isinstance(r, int) and not isinstance(r, bool) and r >= 0):
            from arecibo_casadi.errors import ConfigError

            raise ConfigError("mpc.relinearise_every", r, "an integer >= 0 (0: once)")
        if self.knots is not None:
            k = tuple(self.knots)
            ints = all(isinstance(j, int | np.integer) and not isinstance(j, bool) for j in k)
            if not (k and ints and k[0] >= 1 and all(b > a for a, b in zip(k, k[1:], strict=False))):
                from arecibo_casadi.errors import ConfigError

                raise ConfigError("mpc.knots", self.knots, "strictly increasing integers >= 1 (decisions ahead)")
            self.knots = tuple(int(j) for j in k)
            self.horizon = len(self.knots)
        elif not (isinstance(self.horizon, int) and not isinstance(self.horizon, bool) and self.horizon >= 1):
            from arecibo_casadi.errors import ConfigError

            raise ConfigError("mpc.horizon", self.horizon, "an integer >= 1 (decisions)")

    @property
    def offsets(self) -> np.ndarray:
        """The knots in decisions ahead (j_k)."""
        return np.asarray(self.knots if self.knots is not None else range(1, self.horizon + 1), dtype=float)

    @property
    def spans(self) -> np.ndarray:
        """dj_k: the decisions each knot stands for."""
        return np.diff(self.offsets, prepend=0.0)

    def prepare(self, inputs, config, q0: np.ndarray, setpoint_p: np.ndarray, step_m: float = 0.005) -> Mpc:
        # the controller contract (control.registry): prepared in place, returned
        """The set point (the static outputs at ``setpoint_p``), the sensitivity G at the start, the QP."""
        from arecibo_casadi.control.jacks import quasi_static_outputs

        self._config, self._inputs, self._q = config, inputs, q0
        self._step_m = step_m
        seen, _ = quasi_static_outputs(config, inputs.system, setpoint_p, q0)
        self.setpoint = seen
        self._ys3 = output_vector(seen)[:3]
        # a controller prepared again is for another run: nothing of the last one's schedule is kept
        self._preview, self._preview_stack, self._fixed, self._last = {}, {}, None, None
        n = inputs.n_corners
        self.G = self._sensitivity(inputs.parameters_at(0.0, np.zeros(n)))
        self.n_relinearised = 0
        index = inputs.index
        self.counts = np.array([inputs.p_base[index[f"tiedown{k}_count"]] for k in range(n)])
        self._build_qp(n)
        return self

    def _sensitivity(self, p: np.ndarray) -> np.ndarray:
        """G: the static outputs' derivative in each corner's stroke at parameters ``p`` (central differences)."""
        from arecibo_casadi.control.jacks import quasi_static_outputs

        inputs, n, h = self._inputs, self._inputs.n_corners, self._step_m
        cols = []
        for k in range(n):
            e = np.zeros(n)
            e[k] = h
            up, _ = quasi_static_outputs(self._config, inputs.system, p + self._stroke_vector(inputs, e), self._q)
            down, _ = quasi_static_outputs(self._config, inputs.system, p - self._stroke_vector(inputs, e), self._q)
            cols.append((output_vector(up) - output_vector(down)) / (2 * h))
        return np.column_stack(cols)

    def relinearise(self, t: float, strokes: np.ndarray) -> None:
        """G at the pose of ``t`` with the jacks at ``strokes``, and the QP's matrices from it (its sparsity, dense,
        is unchanged: the solver built once takes the new values)."""
        self.G = self._sensitivity(self._inputs.parameters_at(t, strokes))
        self._build_matrices(self._inputs.n_corners)
        self.n_relinearised += 1

    @staticmethod
    def _stroke_vector(inputs, strokes: np.ndarray) -> np.ndarray:
        out = np.zeros_like(inputs.p_base)
        out[inputs.stroke_index] = strokes
        return out

    def _weights(self, n: int) -> np.ndarray:
        return np.concatenate([[1 / self.focus_scale_m, 1 / self.tilt_scale_rad, 1 / self.tilt_scale_rad], np.zeros(n)])

    def _build_qp(self, n: int) -> None:
        """H and A of the QP in the stacked strokes s_1..s_N (3 N); CasADi's conic solver on them, built once."""
        self._build_matrices(n)
        opts = dict(QP_OPTIONS.get(self.solver, {"error_on_fail": False}))
        for key, value in (self.qp_options or {}).items():
            opts[key] = {**opts[key], **value} if isinstance(value, dict) and isinstance(opts.get(key), dict) else value
        H, A = self._H, self._A
        self._qp = ca.conic("jacks_mpc", self.solver, {"h": ca.DM(H).sparsity(), "a": ca.DM(A).sparsity()}, opts)

    def _build_matrices(self, n: int) -> None:
        """H and A of the QP from the sensitivity G."""
        N = self.horizon
        w = self._weights(n)[:3]
        Gt = self.G[:3]  # the tracked outputs
        Gd = self.G[3:]  # the tiedown tensions
        WG = w[:, None] * Gt
        span = self.spans
        H = np.zeros((n * N, n * N))
        D = np.zeros((n * N, n * N))  # differences s_k - s_{k-1} (s_0 fixed, a bound term)
        for k in range(N):
            sl = slice(n * k, n * (k + 1))
            H[sl, sl] += span[k] * WG.T @ WG
            D[sl, sl] = np.eye(n)
            if k:
                D[sl, slice(n * (k - 1), n * k)] = -np.eye(n)
        H += self.rho / self.stroke_scale_m**2 * D.T @ D
        m = n * N
        # the slacks of the tiedowns' floor, one per corner in kips, each costed over the horizon's decisions
        slack = self.slack_weight * self.offsets[-1] * np.eye(n)
        H = 2 * np.block([[H, np.zeros((m, n))], [np.zeros((n, m)), slack]])
        # rows: the moves (n N), the tiedown tensions' ceiling (n N), their floor with its corner's slack (n N)
        kip = 4448.2216
        tensions = np.kron(np.eye(N), Gd)
        A = np.vstack(
            [
                np.hstack([D, np.zeros((m, n))]),
                np.hstack([tensions, np.zeros((m, n))]),
                np.hstack([tensions, kip * np.kron(np.ones((N, 1)), np.eye(n))]),
            ]
        )
        self._H, self._A, self._D, self._WG, self._w = H, A, D, WG, w
        # kept as CasADi matrices: a dense numpy matrix handed to the solver is converted on every call, which cost
        # more than the solve itself (benchmarks/bench_mpc.py; docs/model.md N49)
        self._H_dm, self._A_dm = ca.DM(H), ca.DM(A)

    def preview(self, t: float) -> np.ndarray:
        """The static outputs along the schedule at ``t`` with the strokes at zero (cached per time)."""
        key = round(t, 6)
        if key not in self._preview:
            from arecibo_casadi.control.jacks import quasi_static_outputs

            n = self._inputs.n_corners
            seen, self._q = quasi_static_outputs(
                self._config, self._inputs.system, self._inputs.parameters_at(t, np.zeros(n)), self._q
            )
            self._preview[key] = output_vector(seen)
        return self._preview[key]

    def _preview_knots(self, t: float) -> np.ndarray:
        """ff_k - ff_0 at the horizon's knots from ``t`` (N, outputs), cached per decision time."""
        key = round(t, 6)
        stack = self._preview_stack.get(key)
        if stack is None:
            base = self.preview(t)
            stack = np.array([self.preview(t + self.period_s * j) - base for j in self.offsets])
            self._preview_stack[key] = stack
        return stack

    def _constants(self, inputs) -> dict:
        """What every decision's bounds share (the jacks' limits over the knots), computed once per inputs."""
        if self._fixed is None or self._fixed["inputs"] is not inputs:
            n, N, jacks = inputs.n_corners, self.horizon, inputs.jacks
            m = n * N
            self._fixed = {
                "inputs": inputs,
                "step": np.repeat(self.spans, n) * jacks.rate_m_s * self.period_s,
                # the floor is a corner's (the sum of its cables, as the record reads its 5 kips), the ceiling per jack
                "lo": np.tile(np.full(n, jacks.min_tension_n + self.tension_margin_n), N),
                "hi": np.tile(jacks.max_force_n * self.counts, N),
                "inf": np.full(m, np.inf),
                "lbx": ca.DM(np.concatenate([np.full(m, -jacks.travel_m), np.zeros(n)])),
                "ubx": ca.DM(np.concatenate([np.full(m, jacks.travel_m), np.full(n, np.inf)])),
                "span2": 2 * self.spans[:, None],
                "rho2": 2 * self.rho / self.stroke_scale_m**2,
            }
        return self._fixed

    def initial_strokes(self, inputs) -> np.ndarray:
        """The strokes the jacks are set to before the run (the night's set-up): the QP at the start's static
        state with the moves bounded by the travel only."""
        n = inputs.n_corners
        seen = dict(zip(("focus_m", "roll_rad", "pitch_rad"), self.preview(0.0)[:3], strict=True))
        seen["tiedown_n"] = self.preview(0.0)[3:]
        return self.decide(0.0, seen, np.zeros(n), inputs, set_up=True)

    def decide(self, t: float, seen: dict, strokes: np.ndarray, inputs, set_up: bool = False) -> np.ndarray:
        """The next target strokes (m per corner); ``set_up``: the moves bounded by the travel only."""
        import time

        n, N = inputs.n_corners, self.horizon
        if self.relinearise_every and not set_up:
            self._decisions += 1
            if self._decisions % self.relinearise_every == 0:
                self.relinearise(t, strokes)
        fixed = self._constants(inputs)
        m = n * N
        # y_k = c_k + G (s_k - s_0),  c_k = y0 + ff_k - ff_0
        c = output_vector(seen) + self._preview_knots(t)
        y_at_zero = c - self.G @ strokes  # each knot's outputs with every stroke at zero
        r = self._w * (y_at_zero[:, :3] - self._ys3)  # weighted residuals at s_k = 0
        g = np.zeros(m + n)
        g[:m] = (fixed["span2"] * (r @ self._WG)).ravel()
        # the first move's difference term couples to s_0: rho |s_1 - s_0|^2 adds -2 rho s_0 to g_1
        g[:n] -= fixed["rho2"] * strokes
        step = fixed["step"]
        if set_up:
            # the set-up before the run is free (the first move); every later move has the jacks' rate: a set-up
            # that believed every move free would choose for the first knot alone
            step = step.copy()
            step[:n] = 2 * inputs.jacks.travel_m
        lba_moves = -step
        uba_moves = step.copy()
        lba_moves[:n] += strokes
        uba_moves[:n] += strokes
        td = y_at_zero[:, 3:].ravel()
        lba = np.concatenate([lba_moves, -fixed["inf"], fixed["lo"] - td])
        uba = np.concatenate([uba_moves, fixed["hi"] - td, fixed["inf"]])
        lbx, ubx = fixed["lbx"], fixed["ubx"]
        # warm start: the last solution shifted by one sample (its tail repeated), and its multipliers
        warm = {}
        if self._last is not None and not set_up:
            x_prev, lam_a, lam_x = self._last
            s_prev, slack_prev = x_prev[:m], x_prev[m:]
            # (with uneven knots the shift is a knot, not a decision: a warm start, not a prediction)
            shift = np.concatenate([s_prev[n:], s_prev[-n:]])
            warm = {"x0": np.concatenate([shift, slack_prev]), "lam_a0": lam_a, "lam_x0": lam_x}
        clock, cpu = time.perf_counter(), time.process_time()
        sol = self._qp(h=self._H_dm, g=g, a=self._A_dm, lba=lba, uba=uba, lbx=lbx, ubx=ubx, **warm)
        self.last_solve_s = time.perf_counter() - clock
        # the process's CPU time: what the solve costs, less of what the other processes on the machine cost it
        self.last_solve_cpu_s = time.process_time() - cpu
        if not set_up:
            self.solve_times_s.append(self.last_solve_s)
        stats = self._qp.stats()
        x = np.asarray(sol["x"]).ravel()
        if not stats.get("success", False) or not np.all(np.isfinite(x)):
            from arecibo_casadi.errors import IntegrationError

            # with soft floors the QP is always feasible: a failure is the solver's, and is not hidden
            raise IntegrationError(
                "the jacks' MPC failed", time_reached_s=t, detail=str(stats.get("return_status", stats))
            )
        #: each corner's slack, kips: its largest shortfall below the floor over the plan
        self.last_slacks_kips = x[n * N :].copy()
        self.last_slack_kips = float(np.max(self.last_slacks_kips))
        #: the strokes the decision plans at each knot (knots, corners), m: its first row is the decision
        self.last_plan = x[: n * N].reshape(N, n)
        if not set_up:
            self._last = (x, np.asarray(sol["lam_a"]).ravel(), np.asarray(sol["lam_x"]).ravel())
        return x[:n]
