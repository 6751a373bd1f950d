"""Time-domain wind runs (chapter 6): ``simulate(config, wind, duration_s, integrator=...)``.

A run starts from the zero-wind equilibrium of the configuration (the
thesis's settled state) or a given state, applies the wind (a
:class:`~arecibo_casadi.model.wind.SteadyWind` is ramped from 0.1 s to 1.1 s
as in the thesis; pass a :class:`~arecibo_casadi.model.wind.WindField` for
other ramps or turbulence) and integrates in chunks of ``chunk_s`` with one
reused integrator. It returns a :class:`Simulation`: the time series of the
metrics (:mod:`arecibo_casadi.simulate.metrics`), their indicators, the solver
statistics and the wall time. A failed run raises
:class:`~arecibo_casadi.errors.IntegrationError` with the time reached.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd  # imported where used: pandas costs 0.26 s of every command's start-up

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import Equilibrium, solve_equilibrium
from arecibo_casadi.errors import ConfigError, IntegrationError
from arecibo_casadi.infra.interrupt import Interrupted, set_phase, sigint_guard, was_interrupt
from arecibo_casadi.infra.interrupt import pending as interrupt_pending
from arecibo_casadi.infra.provenance import dumps, provenance
from arecibo_casadi.model.assemble import structure_of
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.model.parameters import parameter_vector
from arecibo_casadi.model.wind import CALM, Ramp, SteadyWind, WindField
from arecibo_casadi.simulate.integrators import INTEGRATORS, ChunkStats, SolverOptions, get_backend, make_runner
from arecibo_casadi.simulate.metrics import INDICATOR_METRICS, indicators, time_series
from arecibo_casadi.simulate.problem import ProblemShape, build_problem

#: a state component beyond this (m, rad, m/s) is a blow-up, not a wind response
BLOW_UP_LIMIT = 1.0e3


@dataclass(frozen=True)
class Simulation:
    """A wind run: time series, indicators and solver statistics (SI units, see :mod:`.metrics`)."""

    config: AreciboConfig
    wind: WindField
    integrator: str
    options: SolverOptions
    duration_s: float
    output_step_s: float
    times_s: np.ndarray  #: (n + 1,) from 0
    states: np.ndarray  #: (nx, n + 1) absolute states x = [q; v]
    frame: pd.DataFrame  #: one row per output time
    indicators: pd.DataFrame  #: index metric; columns avg, rms, peak
    stats: dict  #: solver counters, wall and build time
    reference: Equilibrium | None  #: the zero-wind equilibrium (None for a run restored by :meth:`load`)
    extras: dict = field(default_factory=dict)

    @property
    def wall_time_s(self) -> float:
        return self.stats["wall_time_s"]

    @property
    def final_state(self) -> np.ndarray:
        return self.states[:, -1]

    def to_frame(self) -> pd.DataFrame:
        return self.frame

    def indicator_dict(self) -> dict:
        return {m: {k: float(v) for k, v in row.items()} for m, row in self.indicators.iterrows()}

    def summary(self) -> dict:
        """JSON-ready: configuration, wind, ``indicators`` keyed by metric, ``solver`` statistics."""
        w = self.wind
        return {
            "preset": self.config.name,
            "n_elements": self.config.n_elements,
            "wind_speed_m_s": w.mean.speed_m_s,
            "wind_direction_deg": w.mean.direction_deg,
            "ramp": None if w.ramp is None else asdict(w.ramp),
            "turbulence": None if w.turbulence is None else asdict(w.turbulence),
            "duration_s": self.duration_s,
            "output_step_s": self.output_step_s,
            "integrator": self.integrator,
            "indicators": self.indicator_dict(),
            "solver": dict(self.stats),
            "warnings": self.warnings,
            "provenance": provenance(
                self.config,
                integrator=self.integrator,
                options=asdict(self.options),
                duration_s=self.duration_s,
                output_step_s=self.output_step_s,
            ),
        }

    @property
    def warnings(self) -> list[str]:
        """A real cable above its breaking strength at any output time (the peak force at its tower top)."""
        from arecibo_casadi.report.checks import cable_warnings

        return cable_warnings(self.cable_peaks(), when=" at its peak")

    def cable_peaks(self) -> list[dict]:
        """Every cable group at its largest force over the run (force per real cable, N; utilisation; time, s)."""
        from arecibo_casadi.model.loads import cable_groups
        from arecibo_casadi.simulate.metrics import chain_label

        d = derive(self.config)
        groups = cable_groups(self.config, np.zeros(len(d.chains)), np.zeros(len(d.tiedowns)))
        out = []
        for g in groups:
            column = self.frame[f"tension_per_real_cable_{chain_label(g['cable'])}_n"]
            i = int(column.to_numpy().argmax())
            peak = float(column.iloc[i])
            out.append(
                {
                    **g,
                    "tension_per_real_cable_n": peak,
                    "utilisation": peak / g["breaking_strength_n"],
                    "time_s": float(self.frame["time_s"].iloc[i]),
                }
            )
        return out

    def save(self, out_dir: str | Path, fmt: str = "csv") -> list[Path]:
        """Write the time series (``timeseries.csv`` or ``.parquet``), ``indicators.csv`` and ``summary.json``
        (with the configuration) into ``out_dir``."""
        if fmt not in ("csv", "parquet"):
            raise ConfigError("format", fmt, "csv or parquet")
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        from arecibo_casadi.report.folders import file_done

        paths = []
        if fmt == "parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError as exc:
                raise ConfigError("format", fmt, "csv, or parquet after `pip install pyarrow`") from exc
            paths.append(out / "timeseries.parquet")
            self.frame.to_parquet(paths[-1], index=False)
        else:
            paths.append(out / "timeseries.csv")
            self.frame.to_csv(paths[-1], index=False)
        file_done(paths[-1])
        paths.append(out / "indicators.csv")
        self.indicators.to_csv(paths[-1], index_label="metric")
        file_done(paths[-1])
        paths.append(out / "states.npz")
        np.savez_compressed(paths[-1], times_s=self.times_s, states=self.states)
        file_done(paths[-1])
        paths.append(out / "summary.json")
        paths[-1].write_text(dumps(self.summary(), indent=2))
        file_done(paths[-1])
        return paths

    @classmethod
    def load(cls, folder: str | Path) -> Simulation:
        """The run :meth:`save` wrote into ``folder``: frame, indicators, states, configuration, wind, solver
        settings and statistics, exactly. The reference equilibrium is not stored (``reference`` is None;
        ``solve_equilibrium(sim.config)`` gives it)."""
        import json

        import pandas as pd

        from arecibo_casadi.model.wind import Ramp, Turbulence

        folder = Path(folder)
        summary_path = folder / "summary.json"
        if not summary_path.is_file():
            raise ConfigError("folder", str(folder), "a folder written by Simulation.save (with summary.json)")
        summary = json.loads(summary_path.read_text())
        if "events" in summary or not (folder / "indicators.csv").is_file():
            what = (
                "a failure run's folder (its timeseries.csv and cables.csv read with pandas)"
                if "events" in summary
                else "incomplete (no indicators.csv)"
            )
            raise ConfigError(
                "folder", str(folder), f"a folder written by Simulation.save (with indicators.csv); this one is {what}"
            )
        prov = summary["provenance"]
        config = AreciboConfig.from_dict(prov["config"])
        if (folder / "timeseries.parquet").is_file():
            frame = pd.read_parquet(folder / "timeseries.parquet")
        else:
            frame = pd.read_csv(folder / "timeseries.csv")
        indicators_ = pd.read_csv(folder / "indicators.csv", index_col="metric")
        indicators_.index.name = None
        arrays = np.load(folder / "states.npz")
        turb = summary.get("turbulence")
        wind = WindField(
            mean=SteadyWind(speed_m_s=summary["wind_speed_m_s"], direction_deg=summary["wind_direction_deg"]),
            ramp=None if summary.get("ramp") is None else Ramp(**summary["ramp"]),
            turbulence=None if turb is None else Turbulence(**turb),
        )
        options = SolverOptions(**prov["settings"]["options"])
        return cls(
            config=config,
            wind=wind,
            integrator=summary["integrator"],
            options=options,
            duration_s=float(summary["duration_s"]),
            output_step_s=float(summary["output_step_s"]),
            times_s=arrays["times_s"],
            states=arrays["states"],
            frame=frame,
            indicators=indicators_,
            stats=dict(summary["solver"]),
            reference=None,
            extras={"loaded_from": str(folder)},
        )

    def plot(self, out_dir: str | Path | None = None):
        """Figures like figures 6.11 to 6.17: with no ``out_dir`` a dict name -> matplotlib Figure (nothing is
        written); with ``out_dir`` the PNG files written there (a list of paths; the figures are closed)."""
        from arecibo_casadi.report.plotting import plot_simulation, simulation_figures

        return simulation_figures(self) if out_dir is None else plot_simulation(self, out_dir)


def _solver_message(exc: Exception) -> str:
    """The informative line of a CasADi error (the plugin's message), without the argument dump."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    for ln in lines:
        if any(key in ln for key in ("returned", "failed", "Error", "error")) and "Input" not in ln:
            last = ln
    text = locals().get("last", lines[-1] if lines else repr(exc))
    return text[:400]


def _as_field(wind) -> WindField:
    if isinstance(wind, WindField):
        return wind
    if isinstance(wind, SteadyWind):
        return WindField(mean=wind, ramp=Ramp() if wind.speed_m_s > 0 else None)
    raise ConfigError("wind", type(wind).__name__, "a SteadyWind or a WindField")


def _n_outputs(duration_s: float, output_step_s: float) -> int:
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError("duration_s", duration_s, "a finite number > 0")
    if not (math.isfinite(output_step_s) and 0 < output_step_s <= duration_s):
        raise ConfigError("output_step_s", output_step_s, f"a number in (0, duration_s = {duration_s}]")
    n = int(round(duration_s / output_step_s))
    if abs(n * output_step_s - duration_s) > 1e-9 * duration_s:
        raise ConfigError("output_step_s", output_step_s, f"a divisor of duration_s = {duration_s}")
    return n


def simulate(
    config: AreciboConfig,
    wind: SteadyWind | WindField = CALM,
    duration_s: float = 70.0,
    *,
    integrator: str = "cvodes-bdf",
    output_step_s: float = 0.1,
    rtol: float | None = None,
    atol: float | None = None,
    step_s: float | None = None,
    max_order: int | None = None,
    jit: bool = False,
    max_steps: int = 50_000_000,
    x0: np.ndarray | None = None,
    reference: Equilibrium | None = None,
    chunk_s: float = 10.0,
    progress: bool = False,
    extra_damping_per_s: float = 0.0,
) -> Simulation:
    """Integrate ``config`` under ``wind`` for ``duration_s`` and return a :class:`Simulation`.

    ``integrator`` is a name of :data:`~arecibo_casadi.simulate.integrators.INTEGRATORS`;
    ``rtol``/``atol`` (adaptive) or ``step_s`` (fixed-step) override its defaults;
    ``max_steps`` bounds the steps per output step (SUNDIALS) or per chunk (scipy).
    ``x0`` (absolute state, default the zero-wind equilibrium) starts the run;
    ``reference`` is the zero-wind equilibrium that defines the focal plane
    (solved when not given). ``progress`` prints a bar on stderr for runs
    longer than two seconds. ``extra_damping_per_s`` adds the settle's
    mass-proportional damping (zero at rest, so it moves no equilibrium; see
    :mod:`arecibo_casadi.simulate.settle`); the thesis's runs have none.
    """
    # every check before any graph is built
    from arecibo_casadi.equilibrium import check_inputs

    check_inputs(config)
    wind_field = _as_field(wind)
    n_out = _n_outputs(duration_s, output_step_s)
    backend = get_backend(integrator)
    options = SolverOptions(rtol=rtol, atol=atol, step_s=step_s, max_order=max_order, jit=jit, max_steps=max_steps)
    backend.check_options(options, output_step_s)
    if not (math.isfinite(chunk_s) and chunk_s > 0):
        raise ConfigError("chunk_s", chunk_s, "a finite number > 0")
    if not (math.isfinite(extra_damping_per_s) and extra_damping_per_s >= 0):
        raise ConfigError("extra_damping_per_s", extra_damping_per_s, "a finite number >= 0")
    lay = structure_of(config).state_layout
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (lay.nx,) or not np.all(np.isfinite(x0)):
            raise ConfigError("x0", f"shape {x0.shape}", f"a finite state of length {lay.nx}")

    set_phase("building the graph")
    if reference is None:
        reference = solve_equilibrium(config)
    x_start = reference.state if x0 is None else x0
    structure = structure_of(config)
    problem = build_problem(ProblemShape(structure, wind_field.n_harmonics))
    # the 'height' mode's jacks hold the tension the zero-wind equilibrium solved for (they act slowly)
    jack = reference.jack_tension_n if config.network.tiedowns == "height" else None
    p = parameter_vector(config, extra_damping_per_s=extra_damping_per_s, jack_tension_n=jack)
    P = problem.parameters(x_start, 0.0, wind_field.parameters(), p)

    n_chunk = max(1, min(n_out, int(round(chunk_s / output_step_s))))
    sizes = [n_chunk] * (n_out // n_chunk) + ([n_out % n_chunk] if n_out % n_chunk else [])
    runners, build_s = {}, 0.0
    for size in sorted(set(sizes)):
        runners[size], b = make_runner(backend, problem, output_step_s, size, options, P)
        build_s += b

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_out, desc=f"{integrator} {duration_s:g} s", unit="out", delay=2.0, file=sys.stderr)
    z = np.zeros(problem.nx)
    blocks = [z[:, None]]
    stats = ChunkStats()
    done = 0
    t_wall = time.perf_counter()
    set_phase("integration")
    try:
        with sigint_guard():
            for size in sizes:
                t_offset = done * output_step_s
                try:
                    Z, st = runners[size].run(z, problem.with_offset(P, t_offset))
                except BaseException as exc:
                    # Ctrl-C may reach us as KeyboardInterrupt, or as the solver failure CasADi made of it
                    if was_interrupt(exc):
                        raise Interrupted(f"{integrator} run", time_reached_s=t_offset) from None
                    if isinstance(exc, IntegrationError):
                        raise
                    if isinstance(exc, RuntimeError):
                        raise IntegrationError(
                            f"{integrator} failed", time_reached_s=t_offset, detail=_solver_message(exc)
                        ) from exc
                    raise
                bad = ~np.all(np.isfinite(Z) & (np.abs(Z) < BLOW_UP_LIMIT), axis=0)
                if np.any(bad):
                    first = int(np.argmax(bad))
                    raise IntegrationError(
                        f"{integrator} diverged (non-finite or |state| > {BLOW_UP_LIMIT:g})",
                        time_reached_s=t_offset + first * output_step_s,
                        detail="a fixed step above the stability limit?" if not backend.adaptive else "",
                    )
                if interrupt_pending():  # a Ctrl-C that CasADi swallowed inside an evaluation
                    raise Interrupted(f"{integrator} run", time_reached_s=t_offset)
                stats.add(st)
                blocks.append(Z)
                z = Z[:, -1]
                done += size
                if bar is not None:
                    bar.update(size)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t_wall

    set_phase(f"post-processing (the {duration_s:g} s run was complete)")
    times = output_step_s * np.arange(n_out + 1)
    states = np.hstack(blocks) + x_start[:, None]
    velocity = wind_field.velocity(times)
    frame = time_series(structure, times, states, velocity, p, reference)
    solver = {
        "integrator": integrator,
        "description": backend.description,
        "rtol": options.rtol if options.rtol is not None else backend.default_rtol,
        "atol": options.atol if options.atol is not None else backend.default_atol,
        "step_s": next(iter(runners.values())).step_s,
        "n_steps": stats.n_steps,
        "n_rhs_evals": stats.n_rhs_evals,
        "n_jac_evals": stats.n_jac_evals,
        "n_lin_setups": stats.n_lin_setups,
        "n_error_test_failures": stats.n_error_test_failures,
        "n_nonlinear_failures": stats.n_nonlinear_failures,
        "last_order": stats.last_order,
        "n_chunks": len(sizes),
        **stats.extra,
        "wall_time_s": wall,
        "build_time_s": build_s,
        "realtime_ratio": wall / duration_s,
    }
    return Simulation(
        config=config,
        wind=wind_field,
        integrator=integrator,
        options=options,
        duration_s=float(duration_s),
        output_step_s=float(output_step_s),
        times_s=times,
        states=states,
        frame=frame,
        indicators=indicators(frame),
        stats=solver,
        reference=reference,
    )


def load_simulation(folder: str | Path) -> Simulation:
    """The run that :meth:`Simulation.save` wrote into ``folder`` (see :meth:`Simulation.load`)."""
    return Simulation.load(folder)


__all__ = ["INDICATOR_METRICS", "INTEGRATORS", "Simulation", "SolverOptions", "load_simulation", "simulate"]
