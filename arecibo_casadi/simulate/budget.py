"""Rough cost of a run, estimated before it starts, and the limits above which the CLI asks for ``--force``.

The estimates are orders of magnitude, calibrated on this project's 2-core
reference machine (docs/results/benchmark_simulate.md, issue 15's table, and
``arecibo modal`` timed at 40 and 80 elements); they are meant to catch a
``--duration 1e9`` or an ``--output-step 1e-6``, not to predict a run to the
second. Limits (documented in the README and ``arecibo --help``):

* :data:`MAX_SAMPLES` output samples of a time run,
* :data:`MAX_MEMORY_BYTES` of arrays held at once,
* :data:`MAX_TIME_S` of estimated wall time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from arecibo_casadi.errors import ConfigError

MAX_SAMPLES = 2_000_000
MAX_MEMORY_BYTES = 4 * 1024**3
MAX_TIME_S = 180.0

#: wall seconds per simulated second of the base case (original, 5 elements per cable: 84 states), and the exponent
#: of (elements / 5), per integrator (fits to the 5- and 40-element base case, 10 m/s, one process)
_SIM_COST = {
    "rk4": (3.3e-3, 1.8),
    "radau5": (5.7e-3, 0.6),
    "radau5-adaptive": (3.1e-2, 0.65),
    "cvodes-bdf": (7.0e-3, 1.7),
    "cvodes-adams": (7.0e-3, 1.7),
    "idas": (1.5e-2, 1.7),
    "collocation": (0.46, 1.0),
    "assimulo-radau5": (3.4e-2, 0.8),
    "scipy-radau": (3.4e-2, 0.8),
    "scipy-bdf": (3.4e-2, 0.8),
    "scipy-lsoda": (3.4e-2, 1.7),
    "scipy-rk45": (0.1, 2.0),
    "scipy-dop853": (0.1, 2.0),
}
#: the same with the loop compiled (``jit``): radau5-adaptive's C loop took 2.6e-3 s per simulated second on a
#: 1200 s run in series gusts and 1.3e-3 s on the 70 s base case (issue 38 item 8: the Python loop's figure made
#: the Monte Carlo's estimate 5-10 times its run)
_SIM_COST_COMPILED = {"radau5-adaptive": (2.6e-3, 0.65)}
#: the states of the base case (original at 5 elements), the reference of the fits
_BASE_STATES = 84
#: the exponent of (states at 5 elements / 84): a network of more chains and tiedowns per element count.
#: simulate: cvodes-bdf on the base case took 1.19 s on the original and 4.3 s as built (228 states; issue 24);
#: settle: 100 s of the as-built release took 167 s against 0.1 s per simulated second for the original (issue 28)
_NETWORK_EXPONENT = {"simulate": 1.3, "settle": 2.6}
#: the gusts' share of the right-hand side: 200 harmonics make a turbulent run 2.5 times the steady one, and the
#: cost of the sum grows with the harmonics
_GUST_COST_PER_HARMONIC = 1.5 / 200
#: wall seconds per output sample outside the integrator (the mapped outputs, the frame; 1e6 samples took 62 s)
_SAMPLE_COST_S = 6.2e-5
#: settle (CVODES BDF, order 2) with the thesis's light damping: about 2 minutes for 1500 s at 5 elements
_SETTLE_COST = (0.1, 1.7)
#: `arecibo modal` as a whole (graph, Jacobian, dense eigen-solve, energy table): seconds per n^3 of the states,
#: fitted to 2.9 s at 40, 8.1 s at 80 and 213 s at 200 elements per cable (1.1 GB), plus a second of start-up
_MODAL_S_PER_N3 = 5.0e-9


def n_states(config) -> int:
    """Length of x = [q; v] of ``config``'s real structure (chains, tiedowns, elements), from its state layout."""
    from arecibo_casadi.model.assemble import structure_of

    return structure_of(config).state_layout.nx


def _network_factor(config, what: str) -> float:
    """How much more a network costs than the base case at the same elements per cable."""
    at_five = config.replace(n_elements=5) if config.n_elements != 5 else config
    return (n_states(at_five) / _BASE_STATES) ** _NETWORK_EXPONENT[what]


@dataclass(frozen=True)
class Estimate:
    """What a run will hold and roughly take."""

    what: str
    samples: int
    memory_bytes: float
    time_s: float

    def describe(self) -> str:
        unit = "states" if self.what == "modal" else "samples"
        return (
            f"{self.what}: about {self.samples:.3g} {unit}, {self.memory_bytes / 1024**2:.3g} MiB, "
            f"{duration_text(self.time_s)}"
        )

    def over(self) -> list[str]:
        out = []
        if self.samples > MAX_SAMPLES:
            out.append(f"{self.samples:.3g} samples > {MAX_SAMPLES:.3g}")
        if self.memory_bytes > MAX_MEMORY_BYTES:
            out.append(f"{self.memory_bytes / 1024**3:.3g} GiB > {MAX_MEMORY_BYTES / 1024**3:g} GiB")
        if self.time_s > MAX_TIME_S:
            out.append(f"about {duration_text(self.time_s)} > {duration_text(MAX_TIME_S)}")
        return out


def duration_text(seconds: float) -> str:
    """A duration as a person reads it: seconds, minutes, hours or years."""
    if not math.isfinite(seconds):
        return "forever"
    if seconds < 120:
        return f"{seconds:.2g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    if seconds < 86400 * 365:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / (86400 * 365):.3g} years"


def _check_times(duration_s: float, output_step_s: float) -> None:
    # the estimate comes before the run's own checks, so it checks what it divides by
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError("duration_s", duration_s, "a finite number > 0")
    if not (isinstance(output_step_s, (int, float)) and math.isfinite(output_step_s) and output_step_s > 0):
        raise ConfigError("output_step_s", output_step_s, "a finite number > 0")


def simulation(
    config,
    duration_s: float,
    output_step_s: float,
    integrator: str,
    turbulent: bool,
    n_harmonics: int = 200,
    compiled: bool = False,
    gusts=None,
) -> Estimate:
    """A time run of ``config``'s real structure with ``integrator`` (and ``n_harmonics`` gust harmonics);
    ``compiled``: its loop compiled (``jit``), where a figure for that is known. ``gusts``: the run's resolved
    :class:`~arecibo_casadi.model.wind.Turbulence`, whose coherent series (one per gust point) are counted in the
    memory."""
    _check_times(duration_s, output_step_s)
    samples = int(min(duration_s / output_step_s, 1e18)) + 1
    nx = n_states(config)
    # states (nx per sample), their mapped outputs and the frame (about 60 columns), a few copies at once
    memory = samples * (nx + 60) * 8.0 * 3
    if gusts is not None and gusts.coherent and gusts.synthesis == "series":
        # the points' series (3 rows each, 8 bytes) and their complex spectra (16 bytes a line) while it is made
        n_series = gusts.series_frequencies()[2]
        memory += 3 * max(gusts.n_points, 1) * n_series * (8.0 + 16.0)
    a, p = _SIM_COST.get(integrator, _SIM_COST["cvodes-bdf"])
    if compiled:
        a, p = _SIM_COST_COMPILED.get(integrator, (a, p))
    gusts = 1.0 + _GUST_COST_PER_HARMONIC * n_harmonics if turbulent else 1.0
    per_s = a * (config.n_elements / 5.0) ** p * _network_factor(config, "simulate") * gusts
    time_s = duration_s * per_s + samples * _SAMPLE_COST_S * nx / _BASE_STATES
    return Estimate("simulate", samples, memory, time_s)


def settle(config, duration_s: float, output_step_s: float) -> Estimate:
    """The release-and-settle of ``config``'s real structure."""
    _check_times(duration_s, output_step_s)
    samples = int(min(duration_s / output_step_s, 1e18)) + 1
    a, p = _SETTLE_COST
    per_s = a * (config.n_elements / 5.0) ** p * _network_factor(config, "settle")
    return Estimate("settle", samples, samples * 6 * 8.0 * 3, duration_s * per_s + samples * _SAMPLE_COST_S)


def modal(config) -> Estimate:
    """``arecibo modal`` of ``config``'s real structure (a dense eigen-solve of its states)."""
    nx = n_states(config)
    # A, its eigenvectors (complex) and the shapes: about six dense nx-by-nx arrays
    return Estimate("modal", nx, 6 * 16.0 * nx * nx, _MODAL_S_PER_N3 * nx**3 + 1.0)


def check(estimate: Estimate, force: bool, hint: str) -> None:
    """ConfigError (exit 2) when ``estimate`` is over a limit and ``force`` is not given."""
    over = estimate.over()
    if over and not force:
        raise ConfigError(
            "run size",
            estimate.describe(),
            "within the limits",
            message=f"{estimate.describe()}, over the limits ({'; '.join(over)}): {hint}, or give --force",
        )


__all__ = ["Estimate", "MAX_MEMORY_BYTES", "MAX_SAMPLES", "MAX_TIME_S", "check", "modal", "settle", "simulation"]
