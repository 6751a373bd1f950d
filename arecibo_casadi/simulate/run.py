"""THE time-integration loop: every time-domain run (``simulate``, failure runs, the settle) goes through it.

A :class:`RunLoop` holds one integrator (a :class:`~.integrators.Backend` with its
:class:`~.integrators.SolverOptions`) on one :class:`~.problem.Problem`, and integrates the displacement
``z = x - x_ref`` from a start state. What it does for every caller, in one place:

* the parameter vector ``P`` of the run, from the model parameters of the equilibrium the run starts from
  (:func:`run_parameters`: the 'height' mode's solved jack tension and the locked tiedown lengths come with it);
* one runner per (output step, chunk length), built once and reused (build time counted apart);
* Ctrl-C: a KeyboardInterrupt, or the solver failure CasADi made of one, or one CasADi swallowed inside an
  evaluation, becomes :class:`~arecibo_casadi.infra.interrupt.Interrupted` with the time reached;
* a solver failure becomes :class:`~arecibo_casadi.errors.IntegrationError` with its informative line;
* the blow-up check (a non-finite state, or one beyond ``blow_up_limit``);
* the solver counters, summed over the chunks.

The callers are policies on it: :func:`~arecibo_casadi.simulate.simulate` runs equal chunks
(:meth:`RunLoop.chunks`), :func:`~.failure.simulate_failure` advances step by step between events
(:meth:`RunLoop.advance`), :func:`~.settle.settle` releases the unstretched network.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from arecibo_casadi.errors import ConfigError, IntegrationError
from arecibo_casadi.infra.interrupt import Interrupted, sigint_guard, was_interrupt
from arecibo_casadi.infra.interrupt import pending as interrupt_pending
from arecibo_casadi.infra.progress import LazyBar
from arecibo_casadi.model.wind import Ramp, SteadyWind, WindField
from arecibo_casadi.simulate.integrators import Backend, ChunkStats, Runner, SolverOptions, make_runner
from arecibo_casadi.simulate.problem import Problem

#: a state component beyond this (m, rad, m/s) is a blow-up, not a wind response
BLOW_UP_LIMIT = 1.0e3


def run_parameters(equilibrium, extra_damping_per_s: float = 0.0) -> np.ndarray:
    """The model parameter vector of a run that starts from ``equilibrium``: the one the equilibrium holds at
    (:attr:`~arecibo_casadi.equilibrium.Equilibrium.parameters`, with the 'height' mode's solved jack tension and
    the locked tiedown lengths), with the added mass-proportional damping ``extra_damping_per_s`` (1/s; zero at
    rest, so it moves no equilibrium)."""
    from arecibo_casadi.equilibrium import equilibrium_parameters
    from arecibo_casadi.model.assemble import structure_of

    p = np.array(equilibrium_parameters(equilibrium), dtype=float)
    p[structure_of(equilibrium.config).parameter_layout.index["extra_damping_per_s"]] = extra_damping_per_s
    return p


def as_wind_field(wind) -> WindField:
    """``wind`` as a :class:`~arecibo_casadi.model.wind.WindField` (a SteadyWind ramped from 0.1 s to 1.1 s, as in
    the thesis); ConfigError for anything else."""
    if isinstance(wind, WindField):
        return wind
    if isinstance(wind, SteadyWind):
        return WindField(mean=wind, ramp=Ramp() if wind.speed_m_s > 0 else None)
    raise ConfigError("wind", type(wind).__name__, "a SteadyWind or a WindField")


def output_steps(duration_s: float, output_step_s: float) -> int:
    """The number of output steps of a run, or ConfigError: a finite duration and an output step dividing it."""
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError("duration_s", duration_s, "a finite number > 0")
    ok = isinstance(output_step_s, (int, float)) and math.isfinite(output_step_s)
    if not (ok and 0 < output_step_s <= duration_s):
        raise ConfigError("output_step_s", output_step_s, f"a number in (0, duration_s = {duration_s}]")
    n = int(round(duration_s / output_step_s))
    if abs(n * output_step_s - duration_s) > 1e-9 * duration_s:
        raise ConfigError("output_step_s", output_step_s, f"a divisor of duration_s = {duration_s}")
    return n


#: where a run starts: 'rest' (the zero-wind equilibrium; a wind run ramps up, as the thesis's), 'mean_wind' (the
#: steady-wind equilibrium at full wind: no ramp, no transient, only the gusts' response to build up),
#: 'stationary' (the linearised model's periodic response to the run's own gusts at t = 0: nothing to build up in
#: the linear part; :func:`arecibo_casadi.spectral.periodic_response`)
STARTS = ("rest", "mean_wind", "stationary")


def check_start(start, statistics_from_s, duration_s: float, mean_speed_m_s: float, gusts: bool = True) -> None:
    """ConfigError for a start that is not one of :data:`STARTS` (``mean_wind`` needs a mean wind, ``stationary``
    gusts too) or a statistics window that does not begin inside the run: the one statement of these rules (the
    CLI, case tables and the API all call it)."""
    if start not in STARTS:
        raise ConfigError("start", start, "one of " + ", ".join(STARTS))
    if start != "rest" and not mean_speed_m_s > 0:
        raise ConfigError("start", start, "'rest' at 0 m/s (there is no mean wind to start in)")
    if start == "stationary" and not gusts:
        raise ConfigError("start", start, "'mean_wind' without gusts (a stationary start is in the gusts' response)")
    ok = isinstance(statistics_from_s, (int, float)) and not isinstance(statistics_from_s, bool)
    if not (ok and math.isfinite(statistics_from_s) and 0.0 <= statistics_from_s < duration_s):
        raise ConfigError("statistics_from_s", statistics_from_s, f"a time in [0, duration_s = {duration_s}) s")


def check_number(name: str, value, *, lo: float = 0.0, strict: bool = False) -> float:
    """``value`` as a float, or ConfigError naming ``name``: a finite number >= ``lo`` (> with ``strict``)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not (ok and (value > lo if strict else value >= lo)):
        raise ConfigError(name, value, f"a finite number {'>' if strict else '>='} {lo:g}")
    return float(value)


def check_start_state(config, x0) -> np.ndarray | None:
    """``x0`` as a finite state vector of ``config``'s structure (None stays None), or ConfigError."""
    if x0 is None:
        return None
    from arecibo_casadi.model.assemble import structure_of

    nx = structure_of(config).state_layout.nx
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (nx,) or not np.all(np.isfinite(x0)):
        raise ConfigError("x0", f"shape {x0.shape}", f"a finite state of length {nx}")
    return x0


def chunk_sizes(n_out: int, chunk_outputs: int) -> list[int]:
    """``n_out`` output steps cut into chunks of ``chunk_outputs`` (at least 1), the last one shorter."""
    n_chunk = max(1, min(n_out, chunk_outputs))
    return [n_chunk] * (n_out // n_chunk) + ([n_out % n_chunk] if n_out % n_chunk else [])


def solver_message(exc: BaseException) -> str:
    """The informative line of a CasADi error (the plugin's message), without the argument dump."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    found = [ln for ln in lines if any(k in ln for k in ("returned", "failed", "Error", "error")) and "Input" not in ln]
    text = found[-1] if found else (lines[-1] if lines else repr(exc))
    return text[:400]


@dataclass
class RunLoop:
    """One integrator on one problem for one run (see the module docstring).

    ``P`` is the run's parameter vector (:meth:`Problem.parameters`); ``label`` names the run in errors
    ("cvodes-bdf run"); ``blow_up_limit`` bounds |z| (m, rad, m/s, rad/s; ``math.inf`` checks finiteness only).
    ``wind`` is the run's field where its gusts are a series: each chunk then gets the window that covers it.
    """

    problem: Problem
    backend: Backend
    options: SolverOptions
    P: np.ndarray
    label: str
    blow_up_limit: float = BLOW_UP_LIMIT
    wind: WindField | None = None
    #: where model parameters follow a schedule or a controller within the run (issue 26): an object with
    #: ``for_chunk(t0, length_s, x) -> (p at t0, rates of the problem's ramped parameters)``, asked at the start of
    #: every chunk with the state there (:mod:`arecibo_casadi.control`)
    inputs: object | None = None
    stats: ChunkStats = field(default_factory=ChunkStats)
    build_time_s: float = 0.0
    n_chunks: int = 0
    _runners: dict = field(default_factory=dict, repr=False)
    #: (t0, length, p at t0, rates) of every chunk run with ``inputs``
    _ramps: list = field(default_factory=list, repr=False)

    def runner(self, dt: float, n: int) -> Runner:
        """The runner for chunks of ``n`` steps of ``dt`` seconds (built on first use, then reused)."""
        key = (round(dt, 12), n)
        if key not in self._runners:
            self._runners[key], b = make_runner(self.backend, self.problem, dt, n, self.options, self.P)
            self.build_time_s += b
        return self._runners[key]

    @property
    def compiled(self) -> bool:
        """Whether the run's integrator ran compiled code of ours (its metrics are then evaluated compiled too)."""
        return any(r.compiled for r in self._runners.values())

    @property
    def step_s(self) -> float | None:
        """The fixed step of the first runner built (None for adaptive integrators or before any)."""
        return next(iter(self._runners.values())).step_s if self._runners else None

    def advance(self, z: np.ndarray, t0: float, dt: float, n: int, P: np.ndarray | None = None) -> np.ndarray:
        """The displacements (nx, n) at ``t0 + dt, ..., t0 + n dt`` from ``z`` at ``t0`` (``P``: the run's own
        parameters by default, with the chunk's start time set)."""
        runner = self.runner(dt, n)
        P_now = self.problem.with_offset(self.P if P is None else P, t0)
        if self.wind is not None and self.wind.is_series:
            if not self.wind.window_covers(self.problem.shape.n_window, n * dt):
                raise ValueError(f"a chunk of {n * dt:g} s is longer than the gust window of the problem")
            P_now = self.problem.with_wind(P_now, self.wind.parameters(t0, self.problem.shape.n_window))
        runner.kinks = self.wind.kinks(t0) if self.wind is not None else None
        if self.inputs is not None:
            p_start, rates = self.inputs.for_chunk(t0, n * dt, np.asarray(P_now[: self.problem.nx]) + z)
            P_now = self.problem.with_ramps(P_now, p_start, rates)
            self._ramps.append((t0, n * dt, np.asarray(p_start, float), np.asarray(rates, float)))
        try:
            Z, st = runner.run(z, P_now)
        except BaseException as exc:
            # Ctrl-C may reach us as KeyboardInterrupt, or as the solver failure CasADi made of it
            if was_interrupt(exc):
                raise Interrupted(self.label, time_reached_s=t0) from None
            if isinstance(exc, IntegrationError):
                raise
            if isinstance(exc, RuntimeError):
                raise IntegrationError(
                    f"{self.backend.name} failed in the {self.label}", time_reached_s=t0, detail=solver_message(exc)
                ) from exc
            raise
        bad = ~np.all(np.isfinite(Z) & (np.abs(Z) < self.blow_up_limit), axis=0)
        if np.any(bad):
            first = int(np.argmax(bad))
            limit = f" or |state| > {self.blow_up_limit:g}" if math.isfinite(self.blow_up_limit) else ""
            raise IntegrationError(
                f"{self.backend.name} diverged in the {self.label} (non-finite{limit})",
                time_reached_s=t0 + first * dt,
                detail="a fixed step above the stability limit?" if not self.backend.adaptive else "",
            )
        if interrupt_pending():  # a Ctrl-C that CasADi swallowed inside an evaluation
            raise Interrupted(self.label, time_reached_s=t0)
        if self.inputs is not None and hasattr(self.inputs, "observe"):
            # what a controller's sensors saw over the chunk (absolute states at t0 + dt .. t0 + n dt)
            self.inputs.observe(t0 + dt * np.arange(1, n + 1), np.asarray(P_now[: self.problem.nx])[:, None] + Z)
        self.stats.add(st)
        self.n_chunks += 1
        return Z

    def parameters_at(self, times: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The model parameters at ``times`` (n_p, n): ``p`` where no chunk ran with ``inputs``, else each chunk's
        start values plus its rates times the time into it (the ramps the integrator saw)."""
        times = np.asarray(times, dtype=float)
        out = np.tile(np.asarray(p, float)[:, None], (1, len(times)))
        if not self._ramps:
            return out
        index = self.problem.shape.structure.parameter_layout.index
        ramped = [index[name] for name in self.problem.shape.ramped]
        starts = np.array([r[0] for r in self._ramps])
        for i, t in enumerate(times):
            k = max(int(np.searchsorted(starts, t, side="right")) - 1, 0)
            t0, _, p0, rates = self._ramps[k]
            out[:, i] = p0
            out[ramped, i] += rates * (t - t0)
        return out

    def prepare(self, n_out: int, dt: float, chunk_outputs: int) -> list[int]:
        """Build every runner that :meth:`chunks` will use (so that a caller's clock of the integration starts
        after the builds; their time is in ``build_time_s``); the chunk sizes."""
        sizes = chunk_sizes(n_out, chunk_outputs)
        for size in sorted(set(sizes)):
            self.runner(dt, size)
        return sizes

    def chunks(self, z: np.ndarray, n_out: int, dt: float, chunk_outputs: int, progress: str | None = None):
        """Integrate ``n_out`` output steps of ``dt`` from ``z`` at t = 0 in equal chunks of ``chunk_outputs``
        steps (the last one shorter); the displacements (nx, n_out + 1), the start included. ``progress`` is the
        description of a bar on stderr (shown for runs longer than two seconds)."""
        sizes = self.prepare(n_out, dt, chunk_outputs)  # built already where the caller prepared
        bar = None
        if progress:
            bar = LazyBar(n_out, progress, "out")
        blocks = [np.asarray(z, float)[:, None]]
        done = 0
        try:
            with sigint_guard():
                for size in sizes:
                    blocks.append(self.advance(blocks[-1][:, -1], done * dt, dt, size))
                    done += size
                    if bar is not None:
                        bar.update(size)
        finally:
            if bar is not None:
                bar.close()
        return np.hstack(blocks)

    def solver_stats(self, wall_s: float, duration_s: float) -> dict:
        """The counters, tolerances and times of the run as a JSON-ready dict."""
        st, b = self.stats, self.backend
        return {
            "integrator": b.name,
            "description": b.description,
            "rtol": self.options.rtol if self.options.rtol is not None else b.default_rtol,
            "atol": self.options.atol if self.options.atol is not None else b.default_atol,
            "step_s": self.step_s,
            "n_steps": st.n_steps,
            "n_rhs_evals": st.n_rhs_evals,
            "n_jac_evals": st.n_jac_evals,
            "n_lin_setups": st.n_lin_setups,
            "n_error_test_failures": st.n_error_test_failures,
            "n_nonlinear_failures": st.n_nonlinear_failures,
            "last_order": st.last_order,
            "n_chunks": self.n_chunks,
            "compiled": self.compiled,
            **st.extra,
            "wall_time_s": wall_s,
            "build_time_s": self.build_time_s,
            "realtime_ratio": wall_s / duration_s,
        }
