"""The thesis's way to equilibrium (section 6.6): release from the unstretched configuration and integrate.

At t = 0 the platform is level and centred at the tower-top elevation, every
cable straight from its tower top to its attachment point with zero strain
(figure 3.2), every velocity zero. CVODES (BDF, exact Jacobian from CasADi)
integrates until ``duration_s``. The cable's own damping (xi = 0.015 per
element, errata 3) is very light for the platform modes; an added
mass-proportional damping ``extra_damping_per_s`` (force -alpha m v, moment
-alpha I omega) vanishes at rest and so cannot move the equilibrium, but makes
the settle finish in minutes of simulated time.

This is kept as the independent cross-check of the rootfinder of
:mod:`arecibo_casadi.equilibrium`: same physics, a different path.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

if TYPE_CHECKING:
    import pandas as pd  # imported where used: pandas costs 0.26 s of every command's start-up

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.errors import ConfigError, ConvergenceError, IntegrationError
from arecibo_casadi.infra.interrupt import Interrupted, sigint_guard, was_interrupt
from arecibo_casadi.infra.interrupt import pending as interrupt_pending
from arecibo_casadi.infra.provenance import provenance
from arecibo_casadi.model.assemble import Structure, build_system, structure_of
from arecibo_casadi.model.geometry import derive, tower_rest_points
from arecibo_casadi.model.parameters import parameter_vector
from arecibo_casadi.model.wind import CALM, SteadyWind


def unstretched_state(config: AreciboConfig) -> np.ndarray:
    """State of figure 3.2: straight, unstrained cables, platform at tower-top elevation, at rest."""
    lay = structure_of(config).state_layout
    n = config.n_elements
    q = np.zeros(lay.nq)
    z = config.tower_top_z_m
    tops = tower_rest_points(config)
    r = config.platform.attach_radius_m
    for c, ch in enumerate(derive(config).chains):
        attach = r * np.asarray(ch.attach_unit) + np.array([0.0, 0.0, z])
        for k in range(1, n):
            q[lay.node(c, k)] = tops[ch.tower] + (k / n) * (attach - tops[ch.tower])
    q[lay.cm] = [0.0, 0.0, z]
    return np.concatenate([q, np.zeros(lay.nq)])


@functools.lru_cache(maxsize=16)
def _chunk_integrator(structure: Structure, chunk_s: float, n_out: int, rtol: float, atol: float) -> ca.Function:
    """CVODES over [0, chunk_s] with n_out output points; reused for every chunk (autonomous system)."""
    system = build_system(structure)
    x = ca.SX.sym("x", system.nx)
    wp = ca.SX.sym("wp", 3 + system.rhs.size1_in(2))
    ode = system.rhs(x, wp[:3], wp[3:])
    grid = np.linspace(0.0, chunk_s, n_out + 1)[1:]
    opts = {
        "abstol": atol,
        "reltol": rtol,
        "max_num_steps": 1_000_000,
        # high BDF orders are not A-stable: the lightly damped cable modes sit near the imaginary axis
        "max_order": 2,
        "show_eval_warnings": False,
    }
    return ca.integrator("settle", "cvodes", {"x": x, "p": wp, "ode": ode}, 0.0, grid, opts)


@dataclass(frozen=True)
class SettleResult:
    """Outcome of a settle run: the time series and the final state."""

    config: AreciboConfig
    history: pd.DataFrame  #: time_s, cm_x_m, cm_y_m, cm_z_m, tilt_rad, deflection_t1_m
    final_state: np.ndarray
    duration_s: float
    extra_damping_per_s: float
    wall_time_s: float
    n_steps: int
    wind: SteadyWind = CALM
    #: distance of the final centre of mass from the rootfinder's equilibrium, m (None: no equilibrium found)
    distance_from_equilibrium_m: float | None = None
    settings: dict = field(default_factory=dict)

    @property
    def final_cm_m(self) -> np.ndarray:
        return self.final_state[structure_of(self.config).state_layout.cm]

    def late_amplitude_m(self, window_s: float | None = None) -> float:
        """Peak-to-peak motion of the centre-of-mass height over the last ``window_s`` (default 10 %)."""
        window = window_s if window_s is not None else 0.1 * self.duration_s
        late = self.history[self.history.time_s >= self.duration_s - window]
        return float(late.cm_z_m.max() - late.cm_z_m.min())

    @property
    def warnings(self) -> list[str]:
        """An unsettled run says so (see :mod:`arecibo_casadi.report.checks`)."""
        from arecibo_casadi.report.checks import settle_warnings

        return settle_warnings(self.late_amplitude_m(), self.distance_from_equilibrium_m)

    @property
    def settled(self) -> bool:
        return not self.warnings

    def summary(self) -> dict:
        return {
            "preset": self.config.name,
            "wind_speed_m_s": self.wind.speed_m_s,
            "wind_direction_deg": self.wind.direction_deg,
            "duration_s": self.duration_s,
            "extra_damping_per_s": self.extra_damping_per_s,
            "final_cm_m": self.final_cm_m.tolist(),
            "late_peak_to_peak_z_m": self.late_amplitude_m(),
            "distance_from_equilibrium_m": self.distance_from_equilibrium_m,
            "settled": self.settled,
            "n_steps": self.n_steps,
            "wall_time_s": self.wall_time_s,
            "warnings": self.warnings,
            "provenance": provenance(self.config, **self.settings),
        }


#: the fewest output steps of a settle run (its last tenth must hold at least two samples)
MIN_SAMPLES = 10


def check_times(duration_s: float, output_step_s: float) -> int:
    """The number of output steps of a settle run, or ConfigError: a finite duration, and an output step that
    divides it into at least :data:`MIN_SAMPLES` samples (the settled check reads the last tenth of the run)."""
    if not (isinstance(duration_s, (int, float)) and duration_s > 0 and math.isfinite(duration_s)):
        raise ConfigError("duration_s", duration_s, "a finite number > 0")
    ok = isinstance(output_step_s, (int, float)) and math.isfinite(output_step_s)
    if not (ok and 0 < output_step_s <= duration_s / MIN_SAMPLES):
        raise ConfigError(
            "output_step_s",
            output_step_s,
            f"a number in (0, duration_s / {MIN_SAMPLES} = {duration_s / MIN_SAMPLES:g}] (the settled check reads "
            "the last tenth of the run, which needs samples)",
        )
    n_total = int(round(duration_s / output_step_s))
    if abs(n_total * output_step_s - duration_s) > 1e-9 * duration_s:
        raise ConfigError("output_step_s", output_step_s, f"a divisor of duration_s = {duration_s:g}")
    return n_total


def settle(
    config: AreciboConfig,
    *,
    duration_s: float = 1500.0,
    extra_damping_per_s: float = 0.0,
    wind: SteadyWind = CALM,
    output_step_s: float = 1.0,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    chunk_s: float = 50.0,
    progress: bool = False,
) -> SettleResult:
    """Release ``config`` from the unstretched configuration and integrate for exactly ``duration_s`` under ``wind``.

    The run is cut into equal chunks of at most ``chunk_s`` (one reused CVODES integrator); the history is sampled
    every ``output_step_s`` (rounded so that each chunk holds a whole number of samples). ``progress`` shows a bar on
    stderr for runs longer than two seconds. At the end the final state is compared with the rootfinder's
    equilibrium under the same wind (``distance_from_equilibrium_m``; :attr:`SettleResult.warnings`). Ctrl-C raises
    :class:`~arecibo_casadi.infra.interrupt.Interrupted` with the time reached.
    """
    n_total = check_times(duration_s, output_step_s)
    if not (extra_damping_per_s >= 0 and math.isfinite(extra_damping_per_s)):
        raise ConfigError("extra_damping_per_s", extra_damping_per_s, "a finite number >= 0")
    if not (chunk_s > 0 and math.isfinite(chunk_s)):
        raise ConfigError("chunk_s", chunk_s, "a finite number > 0")
    if not isinstance(wind, SteadyWind):
        raise ConfigError("wind", type(wind).__name__, "a SteadyWind (settle has no ramp or gusts)")
    structure = structure_of(config)
    system = build_system(structure)
    n_chunks = int(math.ceil(duration_s / chunk_s - 1e-9))
    while n_total % n_chunks:  # equal chunks of whole output steps: the samples are output_step_s apart exactly
        n_chunks += 1
    chunk = duration_s / n_chunks  # the run ends at duration_s exactly
    n_out = n_total // n_chunks
    integ = _chunk_integrator(structure, chunk, n_out, rtol, atol)
    p = parameter_vector(config, extra_damping_per_s=extra_damping_per_s)
    wp = np.concatenate([wind.vector(), p])
    x = unstretched_state(config)
    lay = system.layout
    times, cms, tilts, defl = [0.0], [x[lay.cm]], [0.0], [0.0]
    out_fn = system.outputs.map(n_out)  # built once: every chunk has n_out output points
    steps = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_chunks, desc=f"settle {duration_s:g} s", unit="chunk", delay=2.0, file=sys.stderr)
    t0 = time.perf_counter()
    try:
        with sigint_guard():
            for i in range(n_chunks):
                try:
                    res = integ(x0=x, p=wp)
                except BaseException as exc:
                    if was_interrupt(exc):
                        raise Interrupted(
                            f"settle (after {time.perf_counter() - t0:.0f} s of wall time, in the chunk "
                            f"{i * chunk:g}-{(i + 1) * chunk:g} s, which is lost)",
                            time_reached_s=i * chunk,
                        ) from None
                    if isinstance(exc, RuntimeError):
                        raise IntegrationError(
                            "CVODES failed during settle", time_reached_s=i * chunk, detail=str(exc)[:400]
                        ) from exc
                    raise
                if interrupt_pending():  # a Ctrl-C that CasADi swallowed inside an evaluation
                    raise Interrupted("settle", time_reached_s=i * chunk)
                xs = np.asarray(res["xf"])
                if not np.all(np.isfinite(xs)):
                    raise IntegrationError("non-finite state during settle", time_reached_s=i * chunk)
                steps += int(integ.stats().get("nsteps", 0))
                tgrid = i * chunk + np.linspace(0.0, chunk, n_out + 1)[1:]
                outs = out_fn(xs, wp[:3], wp[3:])
                times.extend(tgrid.tolist())
                cms.extend(xs[lay.cm, :].T.tolist())
                tilts.extend(np.asarray(outs[4]).ravel().tolist())
                defl.extend(np.asarray(outs[0])[0, :].ravel().tolist())
                x = xs[:, -1]
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    cms = np.asarray(cms)
    import pandas as pd

    history = pd.DataFrame(
        {
            "time_s": times,
            "cm_x_m": cms[:, 0],
            "cm_y_m": cms[:, 1],
            "cm_z_m": cms[:, 2],
            "tilt_rad": tilts,
            "deflection_t1_m": defl,
        }
    )
    from arecibo_casadi.equilibrium import solve_equilibrium

    try:
        eq = solve_equilibrium(config, wind)
        distance = float(np.linalg.norm(x[lay.cm] - eq.cm_position_m))
    except ConvergenceError:
        distance = None
    return SettleResult(
        config=config,
        history=history,
        final_state=x,
        duration_s=float(duration_s),
        extra_damping_per_s=extra_damping_per_s,
        wall_time_s=wall,
        n_steps=steps,
        wind=wind,
        distance_from_equilibrium_m=distance,
        settings={
            "integrator": "cvodes-bdf (max order 2)",
            "rtol": rtol,
            "atol": atol,
            "chunk_s": chunk,
            "output_step_s": chunk / n_out,
        },
    )
