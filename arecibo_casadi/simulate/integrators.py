"""Integrators behind one interface: CasADi's (CVODES, IDAS, collocation), our fixed-step RK4, and scipy's.

The contract, in the spirit of ``scipy.integrate.OdeSolver``: a registered
:class:`Backend` names a :class:`Runner` subclass; ``make_runner`` builds one
for (problem, output step, outputs per chunk, :class:`SolverOptions`), and its
``run(z0, P)`` integrates one chunk of ``n`` output steps from local time 0 and
returns a :class:`ChunkResult` (the states at the ``n`` output times, columns,
and a :class:`ChunkStats`). A runner keeps its solver state on the instance.
CasADi Functions behind the runners are cached by shape, so every chunk and
every run with the same shape reuses one (the rule: build CasADi Functions
once); with ``jit`` the compiled RK4 step and Radau stage function come from
the shared on-disk cache (:func:`arecibo_casadi.infra.jit.compiled_function`).
:func:`register` adds an integrator.

``INTEGRATORS`` maps the public names to backends:

=================  =========================================================
cvodes-bdf         CVODES BDF, Newton with the exact sparse Jacobian (failure runs' and the settle's default)
cvodes-adams       CVODES Adams-Moulton, Newton with the exact Jacobian
idas               IDAS (BDF) on the ODE written as a DAE
collocation        CasADi Radau collocation (order 5), fixed steps, implicit
rk4                classic RK4 as the thesis ran it, fixed steps (``mapaccum``)
radau5             Radau IIA (order 5, L-stable), fixed steps, frozen exact Jacobian
                   (:mod:`.radau`): steps not bound by the cable modes
radau5-adaptive    the same scheme with error control (RADAU5 of Hairer and Wanner: embedded estimate,
                   step rejection, Jacobian and LU reuse, dense output): any CasADi ODE (a plain run's default)
assimulo-radau5    Hairer's RADAU5 itself (assimulo, an optional extra), the reference implementation
scipy-radau ...    ``scipy.integrate`` Radau, BDF, LSODA (CasADi Jacobian),
                   RK45, DOP853: the baseline a user would otherwise pick
=================  =========================================================
"""

from __future__ import annotations

import abc
import functools
import json
import math
import sys
import time
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import casadi as ca
import numpy as np

from arecibo_casadi.errors import ConfigError, IntegrationError
from arecibo_casadi.infra.jit import compiled_function
from arecibo_casadi.simulate.problem import Problem, ProblemShape, build_problem

#: RK4's stability boundary on the imaginary axis, |h lambda| <= 2 sqrt(2)
RK4_IMAG_LIMIT = 2.0 * math.sqrt(2.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class SolverOptions:
    """Integrator settings; ``None`` takes the integrator's default.

    ``rtol``/``atol`` (on the displacement from the start state, m, rad, m/s,
    rad/s) are for adaptive integrators; ``step_s`` for fixed-step ones.
    ``max_order`` caps the order of CVODES/IDAS. ``jit`` compiles the RK4
    step, the Radau stage function or the adaptive Radau loop to C (a one-off cost of seconds, kept in the cache).
    """

    rtol: float | None = None
    atol: float | None = None
    step_s: float | None = None
    max_order: int | None = None
    #: True: compile (refused where there is no compiler); False: never; None: the integrator's default (the
    #: radau5-adaptive loop compiles where a C compiler exists, with one line on stderr where none does)
    jit: bool | None = None
    max_steps: int = 50_000_000

    def __post_init__(self):
        if self.rtol is not None and not (0.0 < self.rtol < 1.0):
            raise ConfigError("rtol", self.rtol, "a number in (0, 1)")
        if self.atol is not None and not (0.0 < self.atol < 1.0):
            raise ConfigError("atol", self.atol, "a number in (0, 1)")
        if self.step_s is not None and not (0.0 < self.step_s and math.isfinite(self.step_s)):
            raise ConfigError("step_s", self.step_s, "a finite number > 0")
        if self.max_order is not None and not (isinstance(self.max_order, int) and 1 <= self.max_order <= 12):
            raise ConfigError("max_order", self.max_order, "an integer in [1, 12] (BDF at most 5)")
        if not (isinstance(self.max_steps, int) and self.max_steps > 0):
            raise ConfigError("max_steps", self.max_steps, "an integer > 0")


@dataclass
class ChunkStats:
    """Solver counters (summed over chunks by :meth:`add`)."""

    n_steps: int = 0
    n_rhs_evals: int = 0
    n_jac_evals: int = 0
    n_lin_setups: int = 0
    n_error_test_failures: int = 0
    n_nonlinear_failures: int = 0
    last_order: int | None = None
    last_step_s: float | None = None
    extra: dict = field(default_factory=dict)

    def add(self, other: ChunkStats) -> None:
        for name in (
            "n_steps",
            "n_rhs_evals",
            "n_jac_evals",
            "n_lin_setups",
            "n_error_test_failures",
            "n_nonlinear_failures",
        ):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        for key, value in other.extra.items():
            self.extra[key] = self.extra.get(key, 0) + value
        self.last_order = other.last_order if other.last_order is not None else self.last_order
        self.last_step_s = other.last_step_s if other.last_step_s is not None else self.last_step_s


class ChunkResult(NamedTuple):
    """What a runner returns for one chunk: the states at the output times and the solver's counters.

    ``states`` has shape (nx, n): column i is the displacement from the start state (m, rad, m/s, rad/s) at
    local time (i + 1) dt_out.
    """

    states: np.ndarray
    stats: ChunkStats


class Runner(abc.ABC):
    """The integrator contract: one integrator prepared for one problem, output step and chunk length.

    ``Runner(problem, dt_out, n, options, backend, P)`` builds what the integrator needs (CasADi Functions,
    compiled kernels, step sizes); :func:`make_runner` times that as build time. :meth:`run` then integrates
    one chunk of ``n`` output steps from local time 0, as often as the caller likes: the chunks of one run
    differ only in ``P`` (the time offset, failure events). A runner keeps its solver state on the instance
    (a Jacobian and step size carried from one chunk to the next), so a runner serves one run.

    Subclasses implement :meth:`_integrate`; :meth:`run` checks the shape of what it returns. ``P`` in the
    constructor is the first chunk's parameter vector (for a step bound from the cable modes); it may be None.
    """

    #: the fixed step h (s) that divides the output step; None for adaptive integrators
    step_s: float | None = None
    #: whether this runner runs compiled code of ours (``jit``)
    compiled: bool = False
    #: (first, spacing) s, in the chunk's local time, of the right-hand side's kinks in the next chunk (a gust
    #: series' samples), or None; set by the run loop before each chunk. radau5-adaptive ends its steps on them
    #: (:func:`.radau.to_kink`); the other integrators step over them under their own error control
    kinks: tuple[float, float] | None = None

    def __init__(
        self, problem: Problem, dt_out: float, n: int, options: SolverOptions, backend: Backend, P=None
    ) -> None:
        self.problem, self.dt_out, self.n, self.options, self.backend = problem, dt_out, n, options, backend
        #: the tolerances in force (the options', else the backend's defaults); None for fixed-step integrators
        self.rtol = options.rtol if options.rtol is not None else backend.default_rtol
        self.atol = options.atol if options.atol is not None else backend.default_atol

    def run(self, z0: np.ndarray, P: np.ndarray) -> ChunkResult:
        """Integrate one chunk from the displacement ``z0`` at local time 0 with parameters ``P``."""
        Z, stats = self._integrate(np.asarray(z0, float), P)
        Z = np.asarray(Z, float)
        if Z.shape != (self.problem.nx, self.n):
            raise IntegrationError(
                f"{self.backend.name} returned states of shape {Z.shape}",
                time_reached_s=float(P[self.problem.nx]),
                detail=f"expected ({self.problem.nx}, {self.n})",
            )
        return ChunkResult(Z, stats)

    @abc.abstractmethod
    def _integrate(self, z0: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, ChunkStats]:
        """The states at the n output times (columns) and the counters of this chunk."""


@dataclass(frozen=True)
class Backend:
    """A registered integrator: its name, its kind, its defaults and its :class:`Runner` class."""

    name: str
    adaptive: bool
    description: str
    runner: type[Runner]
    default_rtol: float | None = None
    default_atol: float | None = None
    #: whether ``jit`` compiles something of this integrator (else the option is refused)
    jit: bool = False
    #: the highest order ``max_order`` may ask for (None: the integrator has no such option)
    max_order: int | None = None
    #: whether ``jit=None`` (the default) compiles: where it pays at once (the whole adaptive loop in C)
    compiles_by_default: bool = False

    def check_options(self, options: SolverOptions, output_step_s: float) -> None:
        """Refuse the options this integrator does not use (ConfigError naming the field)."""
        if self.adaptive and options.step_s is not None:
            raise ConfigError(
                "step_s", options.step_s, f"not used by the adaptive integrator {self.name}; give rtol/atol"
            )
        if not self.adaptive and (options.rtol is not None or options.atol is not None):
            raise ConfigError(
                "rtol/atol", (options.rtol, options.atol), f"not used by fixed-step {self.name}; give step_s"
            )
        if not self.adaptive and options.step_s is not None and options.step_s > output_step_s * (1 + 1e-12):
            raise ConfigError("step_s", options.step_s, f"at most the output step {output_step_s} s")
        if options.max_order is not None:
            if self.max_order is None:
                with_order = ", ".join(b.name for b in INTEGRATORS.values() if b.max_order)
                raise ConfigError("max_order", options.max_order, f"only for {with_order}, not {self.name}")
            if options.max_order > self.max_order:
                raise ConfigError(
                    "max_order", options.max_order, f"an integer in [1, {self.max_order}] for {self.name}"
                )
        if options.jit and not self.jit:
            with_jit = ", ".join(b.name for b in INTEGRATORS.values() if b.jit)
            raise ConfigError("jit", True, f"only for {with_jit} (casadi-notes: no gain inside CVODES)")


_warned_no_compiler = False


def wants_compiled(options: SolverOptions, backend: Backend) -> bool:
    """Whether a runner compiles: ``jit=True`` always (a missing compiler is then an error), ``jit=None`` where the
    integrator compiles by default and a C compiler exists (else one line on stderr, once, and the Python loop)."""
    global _warned_no_compiler
    if options.jit is not None:
        return bool(options.jit)
    if not backend.compiles_by_default:
        return False
    from arecibo_casadi.infra.jit import compiler

    if compiler() is None:
        if not _warned_no_compiler:
            print(
                f"arecibo: no C compiler (gcc or $CC): {backend.name} runs its Python loop (10-30x slower)",
                file=sys.stderr,
            )
            _warned_no_compiler = True
        return False
    return True


# --------------------------------------------------------------------------- CasADi plugins


def _sundials_stats(stats: dict) -> ChunkStats:
    return ChunkStats(
        n_steps=int(stats.get("nsteps", 0)),
        n_rhs_evals=int(stats.get("nfevals", 0)),
        n_jac_evals=int(stats.get("n_call_jacF", 0)),
        n_lin_setups=int(stats.get("nlinsetups", 0)),
        n_error_test_failures=int(stats.get("netfails", 0)),
        n_nonlinear_failures=int(stats.get("nncfails", 0)),
        last_order=int(stats.get("qlast", -1)),
        last_step_s=float(stats.get("hlast", math.nan)),
    )


def _casadi_integrator(shape: ProblemShape, plugin: str, dt_out: float, n: int, opts: dict) -> ca.Function:
    """The CasADi integrator of one shape, grid and option set, built once (cached on the options' JSON)."""
    return _casadi_integrator_cached(shape, plugin, dt_out, n, json.dumps(opts, sort_keys=True))


@functools.lru_cache(maxsize=64)
def _casadi_integrator_cached(shape: ProblemShape, plugin: str, dt_out: float, n: int, opts_json: str) -> ca.Function:
    prob = build_problem(shape)
    grid = dt_out * np.arange(1, n + 1)
    dae = {"x": prob.z, "t": prob.t, "p": prob.P, "ode": prob.ode_expr}
    return ca.integrator(f"{plugin}_{n}", plugin, dae, 0.0, grid, json.loads(opts_json))


class SundialsRunner(Runner):
    """CVODES or IDAS through ``casadi.integrator`` with the exact sparse Jacobian (csparse)."""

    plugin: ClassVar[str] = "cvodes"
    method: ClassVar[str | None] = None

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        opts = {
            "reltol": self.rtol,
            "abstol": self.atol,
            "max_num_steps": options.max_steps,
            "linear_solver": "csparse",  # the Jacobian is sparse (cable chains)
            "show_eval_warnings": False,
        }
        if self.method is not None:
            opts["linear_multistep_method"] = self.method
        if options.max_order is not None:
            opts["max_order"] = options.max_order
        elif self.method == "bdf" or self.plugin == "idas":
            # casadi-notes: BDF orders above 2 are not A-stable and the lightly damped cable modes sit near
            # the imaginary axis; 5 is CVODES's own default and is kept (it wins at tight tolerances, see
            # docs/results/benchmark_simulate.md); users cap it with max_order
            opts["max_order"] = 5
        self._integrator = _casadi_integrator(problem.shape, self.plugin, dt_out, n, opts)

    def _integrate(self, z0, P):
        res = self._integrator(x0=z0, p=P)
        return np.asarray(res["xf"]), _sundials_stats(self._integrator.stats())


class CvodesBdfRunner(SundialsRunner):
    plugin, method = "cvodes", "bdf"


class CvodesAdamsRunner(SundialsRunner):
    plugin, method = "cvodes", "adams"


class IdasRunner(SundialsRunner):
    plugin, method = "idas", None


class CollocationRunner(Runner):
    """CasADi's Radau collocation integrator, fixed steps (default dt_out / 5), Newton per step."""

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        h = _fixed_step(problem, dt_out, options, safety=None, default=dt_out / 5)
        self.k = int(round(dt_out / h))
        self.step_s = h
        opts = {
            "number_of_finite_elements": n * self.k,  # counts over the whole horizon (casadi-notes)
            "collocation_scheme": "radau",
            "interpolation_order": 3,
            "rootfinder": "newton",
            # Newton's default abstol 1e-12 on the stage equations (accelerations) is below round-off here
            "rootfinder_options": {"abstol": 1e-8},
            "show_eval_warnings": False,
        }
        self._integrator = _casadi_integrator(problem.shape, "collocation", dt_out, n, opts)

    def _integrate(self, z0, P):
        res = self._integrator(x0=z0, p=P)
        n_rhs = int(self._integrator.stats().get("n_call_dae", 0))
        return np.asarray(res["xf"]), ChunkStats(n_steps=self.n * self.k, n_rhs_evals=n_rhs)


# --------------------------------------------------------------------------- fixed-step RK4


def _fixed_step(problem, dt_out, options: SolverOptions, *, safety: float | None, default: float, P=None) -> float:
    """The step: the requested one, else ``default`` (and within ``safety`` of RK4's limit), dividing dt_out."""
    if options.step_s is not None:
        h = options.step_s
    elif safety is not None and P is not None:
        h = min(default, safety * RK4_IMAG_LIMIT / problem.max_eigenvalue(P))
    else:
        h = default
    k = max(1, int(math.ceil(dt_out / h - 1e-9)))
    return dt_out / k


#: the RK4 step's compiler flags with ``jit`` (the step is compiled once per shape and step into the shared cache)
RK4_FLAGS = ("-O2",)


@functools.lru_cache(maxsize=32)
def _rk4_chunk(shape: ProblemShape, h: float, k: int, n: int, jit: bool) -> ca.Function:
    """n output steps of k RK4 steps of size h; state [z; t] (t local). Built from Functions, not expanded."""
    prob = build_problem(shape)
    z, t, P = prob.z, prob.t, prob.P
    f = prob.ode
    k1 = f(z, t, P)
    k2 = f(z + 0.5 * h * k1, t + 0.5 * h, P)
    k3 = f(z + 0.5 * h * k2, t + 0.5 * h, P)
    k4 = f(z + h * k3, t + h, P)
    step = ca.Function(
        "rk4_step", [ca.vertcat(z, t), P], [ca.vertcat(z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4), t + h)]
    )
    if jit:
        step = compiled_function(step, *RK4_FLAGS)
    return step.fold(k).mapaccum("rk4_chunk", n)


class Rk4Runner(Runner):
    """Classic RK4 at a fixed step (default: 0.9 of its stability limit on the cable modes, dividing dt_out)."""

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        self.step_s = _fixed_step(problem, dt_out, options, safety=0.9, default=dt_out, P=P)
        self.k = int(round(dt_out / self.step_s))
        self.compiled = wants_compiled(options, backend)
        self._chunk = _rk4_chunk(problem.shape, self.step_s, self.k, n, self.compiled)

    def _integrate(self, z0, P):
        out = np.asarray(self._chunk(np.append(z0, 0.0), P))
        steps = self.n * self.k
        return out[:-1, :], ChunkStats(n_steps=steps, n_rhs_evals=4 * steps, last_order=4, last_step_s=self.step_s)


# --------------------------------------------------------------------------- Radau IIA, frozen Jacobian


class FixedRadauRunner(Runner):
    """Radau IIA at a fixed step with a frozen exact Jacobian (:class:`.radau.FrozenRadau`)."""

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        from arecibo_casadi.simulate.radau import stage_map

        # default step 0.1 s (at most the output step): 4e-7 m from the reference at 5 to 40 elements
        # (docs/results/benchmark_simulate.md); halving it gains a factor of 30 in error for twice the time
        self.step_s = _fixed_step(problem, dt_out, options, safety=None, default=min(dt_out, 0.1))
        self.k = int(round(dt_out / self.step_s))
        stage_map(problem.shape, options.jit)  # build (and with jit compile) now: build time, not run time
        self._solver = None

    def _integrate(self, z0, P):
        from arecibo_casadi.simulate.radau import FrozenRadau

        # one solver per run: chunks differ only in their time offset
        h, k, n, problem = self.step_s, self.k, self.n, self.problem
        before = (0, 0, 0, 0, 0)
        if self._solver is None:
            self.compiled = wants_compiled(self.options, self.backend)
            self._solver = FrozenRadau(problem, P, h, jit=self.compiled)
            self._solver.factorise(z0, 0.0)
        else:
            before = self._solver.counters()
        solver = self._solver
        solver.set_parameters(P)
        out = np.empty((len(z0), n))
        z = z0
        for i in range(n):
            for j in range(k):
                z_new = solver.step(z, (i * k + j) * h)
                if z_new is None:
                    raise IntegrationError(
                        "radau5: simplified Newton failed after a Jacobian refresh",
                        time_reached_s=float(P[problem.nx]) + (i * k + j) * h,
                    )
                z = z_new
            out[:, i] = z
        d = [a - b for a, b in zip(solver.counters(), before, strict=True)]
        stats = ChunkStats(
            n_steps=n * k, n_rhs_evals=d[0], n_jac_evals=d[1], n_lin_setups=d[2], last_order=5, last_step_s=h
        )
        stats.extra = {"newton_iterations": d[3], "jacobian_refreshes": d[4]}
        return out, stats


#: radau5-adaptive keeps h, and so its LU factors, while the controller's h_new / h is in [0.8, 1.5] (radau5.f's
#: QUOT1, QUOT2). Hairer's (1.0, 1.2) refactorised at nearly every step here: 1066 LU for 1141 steps on the 40-element
#: base case at rtol 1e-4, against 94 for 1186 steps at (0.8, 1.5), at the same 4e-7 m error, and 0.41 s against
#: 0.23 s compiled; at 5 elements 674 against 104 LU (measured on this 2-core machine, docs/architecture.md)
KEEP_STEP = (0.8, 1.5)

#: radau5-adaptive refreshes the Jacobian when simplified Newton's contraction rate exceeds 0.1 (radau5.f's THET,
#: WORK(3): "increase WORK(3), to 0.1 say, when Jacobian evaluations are costly"; its default is 0.001). Here the
#: Jacobian is evaluated in CasADi's virtual machine while the compiled loop does the rest, so it is the costly part:
#: on the release at 20 elements, rtol 1e-4, 0.001 took 7.2 s with 10417 Jacobians for 14563 steps, 0.1 1.65 s with
#: 69 for 16375 steps (6.1e-7 m against 1.2e-6 m from the reference); on the base case at 40 elements 0.27 s against
#: 0.22 s, at 5 elements 0.04 s against 0.02 s, each at the same error (measured on this 2-core machine)
JAC_RATE = 0.1


class AdaptiveRadauRunner(Runner):
    """Radau IIA with error control: :class:`.radau.AdaptiveRadau`, or with ``jit`` its compiled loop."""

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        from arecibo_casadi.simulate.radau import AdaptiveRadau

        self._solver_class = AdaptiveRadau
        if wants_compiled(options, backend):
            # the same solver with its loop in C (radau_compiled): compiled (or loaded from the cache) now, so the
            # compilation is build time, not run time
            from arecibo_casadi.simulate.radau_compiled import CompiledRadau, kernel_for

            kernel_for(problem.ode)
            self._solver_class = CompiledRadau
            self.compiled = True
        self._solver = None

    def _integrate(self, z0, P):
        solver = self._solver
        if solver is None:
            solver = self._solver = self._solver_class(
                self.problem.ode,
                self.problem.jac,
                P,
                rtol=self.rtol,
                atol=self.atol,
                max_steps=self.options.max_steps,
                keep_step=KEEP_STEP,
                jac_rate=JAC_RATE,
            )
        else:
            solver.set_parameters(P)
        solver.kinks = self.kinks
        before = dict(solver.stats)
        try:
            out = solver.integrate(z0, 0.0, self.dt_out * np.arange(1, self.n + 1))
        except RuntimeError as exc:
            raise IntegrationError(
                "radau5-adaptive failed", time_reached_s=float(P[self.problem.nx]), detail=str(exc)
            ) from exc
        d = {k: solver.stats[k] - before[k] for k in solver.stats}
        stats = ChunkStats(
            n_steps=d["n_accepted"],
            n_rhs_evals=d["n_rhs"],
            n_jac_evals=d["n_jac"],
            n_lin_setups=d["n_lu"],
            n_error_test_failures=d["n_rejected"],
            n_nonlinear_failures=d["n_newton_failures"],
            last_order=5,
            last_step_s=solver.h,
        )
        stats.extra = {"newton_iterations": d["n_newton"]}
        return out, stats


# --------------------------------------------------------------------------- scipy


class ScipyRunner(Runner):
    """A ``scipy.integrate.OdeSolver`` stepped to the output times (dense output), the CasADi Jacobian given."""

    method: ClassVar[str] = "Radau"

    def _integrate(self, z0, P):
        import scipy.integrate  # imported here: it costs 0.3 s of every command's start-up
        import scipy.sparse

        method, n, dt_out = self.method, self.n, self.dt_out
        ode, jac = self.problem.ode, self.problem.jac
        counts = {"rhs": 0, "jac": 0}

        def fun(t, z):
            counts["rhs"] += 1
            return np.asarray(ode(z, t, P)).ravel()

        def jacobian(t, z):
            counts["jac"] += 1
            j = jac(z, t, P)
            if method == "LSODA":
                return np.asarray(ca.densify(j))
            return scipy.sparse.csc_matrix(j.sparse())

        kw = {"rtol": self.rtol, "atol": self.atol}
        if method in ("Radau", "BDF", "LSODA"):
            kw["jac"] = jacobian
        solver = getattr(scipy.integrate, method)(fun, 0.0, z0, n * dt_out, **kw)
        grid = dt_out * np.arange(1, n + 1)
        out = np.empty((len(z0), n))
        i, steps = 0, 0
        while i < n:
            message = solver.step()
            steps += 1
            if solver.status == "failed":
                raise IntegrationError(f"scipy {method} failed", time_reached_s=solver.t, detail=str(message))
            if steps > self.options.max_steps:
                raise IntegrationError(f"scipy {method} took more than max_steps", time_reached_s=solver.t)
            if grid[i] <= solver.t:
                dense = solver.dense_output()
                j = i
                while j < n and grid[j] <= solver.t:
                    j += 1
                out[:, i:j] = dense(grid[i:j]) if j - i > 1 else dense(grid[i])[:, None]
                i = j
        stats = ChunkStats(
            n_steps=steps,
            n_rhs_evals=counts["rhs"],
            n_jac_evals=counts["jac"],
            n_lin_setups=int(getattr(solver, "nlu", 0)),
            last_step_s=float(solver.step_size) if solver.step_size is not None else None,
        )
        return out, stats


class ScipyRadauRunner(ScipyRunner):
    method = "Radau"


class ScipyBdfRunner(ScipyRunner):
    method = "BDF"


class ScipyLsodaRunner(ScipyRunner):
    method = "LSODA"


class ScipyRk45Runner(ScipyRunner):
    method = "RK45"


class ScipyDop853Runner(ScipyRunner):
    method = "DOP853"


# --------------------------------------------------------------------------- Hairer's RADAU5 (assimulo)


class AssimuloRadau5Runner(Runner):
    """Hairer and Wanner's RADAU5 (assimulo's Radau5ODE, the C translation of radau5.f) with the CasADi right-hand
    side and Jacobian, driven from Python: the reference implementation our radau5-adaptive is held against.

    Its linear algebra is dense up to 200 states and SuperLU above (dense took 0.76 s against 2.1 s sparse at 84
    states, and at 714 states sparse 7.3 s where the issue measured 100 s dense; 70 s base case, rtol 1e-4).
    radau5.f maps the tolerances it is given to 0.1 rtol^(2/3) (and atol in proportion) before use.
    """

    def __init__(self, problem, dt_out, n, options, backend, P=None):
        super().__init__(problem, dt_out, n, options, backend, P)
        try:
            from assimulo.problem import Explicit_Problem
            from assimulo.solvers import Radau5ODE
        except ImportError:
            raise ConfigError(
                "integrator", backend.name, "installed with the assimulo extra (pip install 'arecibo_casadi[assimulo]')"
            ) from None
        self._problem_class, self._solver_class = Explicit_Problem, Radau5ODE
        self.sparse = problem.nx > 200
        self.nnz = int(problem.jac.sparsity_out(0).nnz())

    def _integrate(self, z0, P):
        import scipy.sparse

        ode, jac, sparse = self.problem.ode, self.problem.jac, self.sparse
        counts = {"rhs": 0, "jac": 0}
        p_dm = ca.DM(P)

        def fun(t, z):
            counts["rhs"] += 1
            return np.asarray(ode(z, t, p_dm)).ravel()

        def jacobian(t, z):
            counts["jac"] += 1
            j = jac(z, t, p_dm)
            return scipy.sparse.csc_matrix(j.sparse()) if sparse else np.asarray(ca.densify(j))

        prob = self._problem_class(fun, z0, 0.0)
        prob.jac = jacobian
        if sparse:
            prob.jac_nnz = self.nnz
        solver = self._solver_class(prob)
        solver.usejac = True
        solver.linear_solver = "SPARSE" if sparse else "DENSE"
        solver.rtol, solver.atol = self.rtol, self.atol
        solver.maxsteps = self.options.max_steps
        solver.verbosity = 50  # quiet
        solver.report_continuously = False
        grid = self.dt_out * np.arange(1, self.n + 1)
        try:
            t, y = solver.simulate(self.n * self.dt_out, ncp_list=list(grid))
        except Exception as exc:  # assimulo raises its own exception classes
            raise IntegrationError(
                "assimulo-radau5 failed", time_reached_s=float(P[self.problem.nx]) + float(solver.t), detail=str(exc)
            ) from exc
        t, y = np.asarray(t), np.asarray(y)
        # the solution at the grid times (assimulo also returns t0 and may repeat the end point)
        idx = [int(np.argmin(np.abs(t - g))) for g in grid]
        st = solver.statistics
        stats = ChunkStats(
            n_steps=int(st["nsteps"]),
            n_rhs_evals=counts["rhs"],
            n_jac_evals=counts["jac"],
            n_lin_setups=int(st["nlus"]),
            n_error_test_failures=int(st["nerrfails"]),
            n_nonlinear_failures=int(st["nnfails"]),
            last_order=5,
        )
        return y[idx].T, stats


# --------------------------------------------------------------------------- registry

#: the integrator each kind of run takes when none is named, stated once (issue 34 item 3), with its reason:
#: * a plain run (``simulate``, ``arecibo simulate``, a run file): the fastest validated one (docs/results/
#:   integrators.md: the compiled adaptive Radau IIA, 10-30x faster than CVODES BDF on the base case at the same
#:   error);
#: * a failure run: its many short runs between events favour CVODES BDF (no compile per event);
#: * the settle: CVODES BDF held to order 2 (:mod:`.settle`: above order 2 BDF is not A-stable);
#: * a case table's row: RK4 at the thesis's step, the method of the thesis's runs that the studies' case tables
#:   reproduce (a row names another in its ``integrator`` column).
DEFAULT_INTEGRATORS = {
    "plain": "radau5-adaptive",
    "failure": "cvodes-bdf",
    "settle": "cvodes-bdf",
    "case table": "rk4",
}
DEFAULT_INTEGRATOR = DEFAULT_INTEGRATORS["plain"]
FAILURE_INTEGRATOR = DEFAULT_INTEGRATORS["failure"]

#: the registry: public name -> Backend (the CLI's --integrator choices, the sweep's integrator column)
INTEGRATORS: dict[str, Backend] = {}


def register(backend: Backend) -> Backend:
    """Add ``backend`` to :data:`INTEGRATORS` (a ValueError if the name is taken); returns it."""
    if not (isinstance(backend.runner, type) and issubclass(backend.runner, Runner)):
        raise TypeError(f"{backend.name}: runner must be a Runner subclass, not {backend.runner!r}")
    if backend.name in INTEGRATORS:
        raise ValueError(f"an integrator named {backend.name!r} is registered already")
    INTEGRATORS[backend.name] = backend
    return backend


for _b in (
    Backend(
        "cvodes-bdf",
        True,
        "CVODES BDF (orders 1-5), Newton, exact sparse Jacobian",
        CvodesBdfRunner,
        1e-6,
        1e-9,
        max_order=5,
    ),
    Backend(
        "cvodes-adams",
        True,
        "CVODES Adams-Moulton (orders 1-12), Newton, exact Jacobian",
        CvodesAdamsRunner,
        1e-6,
        1e-9,
        max_order=12,
    ),
    Backend("idas", True, "IDAS BDF on the ODE as a DAE, exact Jacobian", IdasRunner, 1e-6, 1e-9, max_order=5),
    Backend(
        "collocation", False, "CasADi Radau IIA collocation (order 5), fixed step, Newton per step", CollocationRunner
    ),
    Backend("rk4", False, "classic RK4, fixed step (the thesis's method), mapaccum", Rk4Runner, jit=True),
    Backend(
        "radau5",
        False,
        "Radau IIA (order 5, L-stable), fixed step, simplified Newton with a frozen exact Jacobian",
        FixedRadauRunner,
        jit=True,
    ),
    Backend(
        "radau5-adaptive",
        True,
        "Radau IIA (order 5, L-stable) with error control, the RADAU5 scheme (radau.AdaptiveRadau)",
        AdaptiveRadauRunner,
        1e-6,
        1e-8,
        jit=True,
        compiles_by_default=True,
    ),
    Backend(
        "assimulo-radau5",
        True,
        "Hairer's RADAU5 (assimulo's C translation of radau5.f; the assimulo extra), CasADi Jacobian",
        AssimuloRadau5Runner,
        1e-6,
        1e-9,
    ),
    Backend(
        "scipy-radau", True, "scipy Radau IIA (order 5) with the CasADi sparse Jacobian", ScipyRadauRunner, 1e-6, 1e-9
    ),
    Backend(
        "scipy-bdf", True, "scipy BDF (NDF orders 1-5) with the CasADi sparse Jacobian", ScipyBdfRunner, 1e-6, 1e-9
    ),
    Backend(
        "scipy-lsoda",
        True,
        "scipy LSODA (Adams/BDF switching) with the CasADi dense Jacobian",
        ScipyLsodaRunner,
        1e-6,
        1e-9,
    ),
    Backend("scipy-rk45", True, "scipy RK45 (Dormand-Prince 5(4)), explicit", ScipyRk45Runner, 1e-6, 1e-9),
    Backend("scipy-dop853", True, "scipy DOP853 (order 8), explicit", ScipyDop853Runner, 1e-6, 1e-9),
):
    register(_b)


def get_backend(name: str) -> Backend:
    """The registered integrator ``name`` (a ConfigError listing the names otherwise)."""
    if name not in INTEGRATORS:
        raise ConfigError("integrator", name, "one of " + ", ".join(INTEGRATORS))
    return INTEGRATORS[name]


def make_runner(
    backend: Backend, problem: Problem, dt_out: float, n: int, options: SolverOptions, P: np.ndarray
) -> tuple[Runner, float]:
    """A runner for chunks of ``n`` output steps, and the seconds it took to build (see :class:`Runner`)."""
    t0 = time.perf_counter()
    runner = backend.runner(problem, dt_out, n, options, backend, P)
    return runner, time.perf_counter() - t0
