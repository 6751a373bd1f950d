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
:mod:`arecibo_casadi.equilibrium`: same physics and parameters (those the rootfinder's equilibrium under the same
wind holds at), a different path. It runs on the one run loop (:mod:`.run`) with CVODES BDF held to order 2.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd  # imported where used: pandas costs 0.26 s of every command's start-up

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.errors import ConfigError, ConvergenceError
from arecibo_casadi.infra.interrupt import set_phase
from arecibo_casadi.infra.provenance import provenance
from arecibo_casadi.model.assemble import structure_of
from arecibo_casadi.model.geometry import attachment_body_m, derive, tower_rest_points
from arecibo_casadi.model.instruments import body_offset_m
from arecibo_casadi.model.wind import CALM, SteadyWind, WindField
from arecibo_casadi.simulate.integrators import DEFAULT_INTEGRATORS, SolverOptions, get_backend
from arecibo_casadi.simulate.metrics import outputs_over
from arecibo_casadi.simulate.problem import ProblemShape, build_problem
from arecibo_casadi.simulate.run import RunLoop, check_number, run_parameters


def unstretched_state(config: AreciboConfig) -> np.ndarray:
    """State of figure 3.2: straight, unstrained cables, platform at tower-top elevation, at rest."""
    lay = structure_of(config).state_layout
    n = config.n_elements
    q = np.zeros(lay.nq)
    z = config.tower_top_z_m
    tops = tower_rest_points(config)
    r, h = config.platform.attach_radius_m, body_offset_m(config)
    for c, ch in enumerate(derive(config).chains):
        attach = attachment_body_m(r, h, ch.attach_unit) + np.array([0.0, 0.0, z])
        for k in range(1, n):
            q[lay.node(c, k)] = tops[ch.tower] + (k / n) * (attach - tops[ch.tower])
    q[lay.cm] = [0.0, 0.0, z]
    return np.concatenate([q, np.zeros(lay.nq)])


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


#: the settle's integrator, and the BDF order it is held to. BDF above order 2 is not A-stable: the settle's long
#: release through metres of motion excites the lightly damped cable modes near the imaginary axis. (For the
#: millimetre wind responses at tight tolerances the integrator study finds orders above 2 faster and still stable,
#: docs/results/integrators.md: a different regime, not a contradiction.)
SETTLE_INTEGRATOR = DEFAULT_INTEGRATORS["settle"]
SETTLE_MAX_ORDER = 2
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


def _target(config: AreciboConfig, wind: SteadyWind, extra_damping_per_s: float):
    """(the rootfinder's equilibrium under ``wind`` or None where it finds none, the run's parameters)."""
    from arecibo_casadi.equilibrium import model_parameters, solve_equilibrium

    try:
        eq = solve_equilibrium(config, wind)
        return eq, run_parameters(eq, extra_damping_per_s)
    except ConvergenceError:
        return None, model_parameters(config, extra_damping_per_s=extra_damping_per_s)


def _history(structure, times: np.ndarray, states: np.ndarray, wind: SteadyWind, p):
    """The settle's history: centre of mass, tilt and T1's tower-top deflection at every output time."""
    import pandas as pd

    lay = structure.state_layout
    n = len(times)
    out = outputs_over(structure, states, np.tile(wind.vector(), (n, 1)).T, p)
    return pd.DataFrame(
        {
            "time_s": times,
            "cm_x_m": states[lay.cm.start],
            "cm_y_m": states[lay.cm.start + 1],
            "cm_z_m": states[lay.cm.start + 2],
            "tilt_rad": np.asarray(out["tilt"]).ravel(),
            "deflection_t1_m": np.asarray(out["tower_deflection"])[0, :],
        }
    )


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
    check_number("extra_damping_per_s", extra_damping_per_s)
    check_number("chunk_s", chunk_s, strict=True)
    if not isinstance(wind, SteadyWind):
        raise ConfigError("wind", type(wind).__name__, "a SteadyWind (settle has no ramp or gusts)")
    set_phase("building the graph")
    # the settle is checked against the rootfinder's equilibrium under the same wind, and runs with the parameters
    # that equilibrium holds at (the 'height' mode's solved jack tension, the locked tiedown lengths); where the
    # rootfinder finds none, with the configuration's own (the set jack tension)
    eq, p = _target(config, wind, extra_damping_per_s)
    structure = structure_of(config)
    problem = build_problem(ProblemShape(structure))
    x_start = unstretched_state(config)
    field_ = WindField(mean=wind, ramp=None)  # the wind acts from t = 0: settle has no ramp
    backend = get_backend(SETTLE_INTEGRATOR)
    options = SolverOptions(rtol=rtol, atol=atol, max_order=SETTLE_MAX_ORDER)
    loop = RunLoop(problem, backend, options, problem.parameters(x_start, 0.0, field_.parameters(), p), "settle")
    chunk_outputs = max(1, int(round(chunk_s / output_step_s)))
    loop.prepare(n_total, output_step_s, chunk_outputs)  # built before the clock starts
    set_phase("integration")
    t0 = time.perf_counter()
    progress_bar = f"settle {duration_s:g} s" if progress else None
    Z = loop.chunks(np.zeros(problem.nx), n_total, output_step_s, chunk_outputs, progress=progress_bar)
    wall = time.perf_counter() - t0
    set_phase(f"post-processing (the {duration_s:g} s settle was complete)")
    states = Z + x_start[:, None]
    times = output_step_s * np.arange(n_total + 1)
    lay = structure.state_layout
    history = _history(structure, times, states, wind, p)
    x = states[:, -1]
    distance = None if eq is None else float(np.linalg.norm(x[lay.cm] - eq.cm_position_m))
    return SettleResult(
        config=config,
        history=history,
        final_state=x,
        duration_s=float(duration_s),
        extra_damping_per_s=extra_damping_per_s,
        wall_time_s=wall,
        n_steps=loop.stats.n_steps,
        wind=wind,
        distance_from_equilibrium_m=distance,
        settings={
            "integrator": f"{SETTLE_INTEGRATOR} (max order {SETTLE_MAX_ORDER})",
            "rtol": rtol,
            "atol": atol,
            "chunk_s": chunk_outputs * output_step_s,
            "output_step_s": output_step_s,
        },
    )
