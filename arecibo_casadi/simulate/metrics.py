"""Performance metrics (sections 6.2-6.4) from a time history of states.

Metrics, per output time (units in the names):

* ``error_in_fp_m`` (eq. 6.2) and ``error_out_fp_m`` (eq. 6.1): the centre of
  mass relative to the zero-wind equilibrium, in and out of the (horizontal)
  focal plane;
* ``tilt_rad`` (eq. 6.6, evaluated without acos round-off, N7) and
  ``pointing_accuracy_m`` = Z_cm tan(beta) (eq. 6.7);
* ``cm_x_m`` ... ``psi_rad``: platform position and Z-Y-X Euler angles;
* ``focus_error_m``, ``pointing_error_arcsec``, ``feed_position_error_m``: the feed (the dome's point on the
  rail) against its commanded point on the focal sphere (docs/model.md N40); ``platform_height_m``: the height of
  the attachment plane's centre (the composite centre of mass moves with the instruments; this point does not);
* ``first_element_tension_t1_n`` ...: tension of the first element of each
  lumped cable (section 6.3: the whole effective area), half an element below the
  tower top; ``tower_top_tension_t1_n`` ...: the force of the lumped cable on its
  tower top (first element plus the half element lumped there), which converges
  at second order in the element length; a network of other chains names them by chain
  (``tower_top_tension_t1_aux_a_n``);
* ``tension_per_real_cable_<group>_N`` and ``utilisation_<group>`` of every cable group
  (:mod:`arecibo_casadi.model.loads`: ``t3_main``, ``t3_aux``, ``t1_tiedown``), and
  ``max_utilisation`` over all of them; ``tiedown_tension_<corner>_N`` for each tiedown group;
* ``tower_deflection_t1_m`` ...: tower-top motion relative to the zero-wind
  equilibrium, positive toward the centre (section 6.3);
  ``tower_top_deflection_t1_m`` ...: from the zero-tension position (as in
  ``arecibo equilibrium``); ``tower_top_radius_t1_m`` ...: distance of the
  tower top from the Z axis (figure 6.17).

Indicators (section 6.4) over the n samples after t = 0: the average (eq. 6.8),
the RMS about the average (eq. 6.9) and the peak, the sample of largest
magnitude with its sign (eq. 6.10 and the text after it).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

if TYPE_CHECKING:
    import pandas as pd  # imported where used: pandas costs 0.26 s of every command's start-up

from arecibo_casadi.model.assemble import Structure, build_system

TOWERS = ("t1", "t2", "t3")

#: metrics that get indicators, in report order
INDICATOR_METRICS = (
    "error_in_fp_m",
    "error_out_fp_m",
    "tilt_rad",
    "pointing_accuracy_m",
    "cm_x_m",
    "cm_y_m",
    "cm_z_m",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "focus_error_m",
    "pointing_error_arcsec",
    "feed_position_error_m",
    *(f"first_element_tension_{t}_n" for t in TOWERS),
    *(f"tower_top_tension_{t}_n" for t in TOWERS),
    *(f"tower_deflection_{t}_m" for t in TOWERS),
)


#: the compiler flags of the compiled outputs Function (a run with its integrator compiled evaluates them in C)
OUTPUT_FLAGS = ("-O1",)


@functools.lru_cache(maxsize=64)
def mapped_outputs(structure: Structure, n: int, shared_p: bool = False, compiled: bool = False) -> ca.Function:
    """The outputs Function mapped over n samples, built once per (structure, n, shared_p, compiled): with
    ``shared_p`` one parameter column for every sample (not repeated n times); ``compiled``, the one-sample Function
    compiled into the shared cache (:func:`arecibo_casadi.infra.jit.compiled_function`) and mapped."""
    f = build_system(structure).outputs
    if compiled:
        from arecibo_casadi.infra.jit import compiled_function

        f = compiled_function(f, *OUTPUT_FLAGS)
    return f.map(f"outputs_{n}", "serial", n, [f.index_in("p")] if shared_p else [], [])


def outputs_over(structure: Structure, states, wind_velocity, p, compiled: bool = False) -> dict[str, np.ndarray]:
    """The outputs of the system Function (name -> (rows, n) array) at n samples: absolute ``states`` (nx, n), the
    air velocity ``wind_velocity`` (3, n) and the parameters ``p`` (one vector for every sample, or one column per
    sample). ``compiled``: evaluated by the compiled Function (the same arithmetic; the run's integrator compiled).

    Evaluated through CasADi's buffer interface on the arrays' own memory: converting a 600 s run's states to a DM
    and its outputs back cost twice the evaluation itself (0.09 of 0.15 s at 5 elements, measured)."""
    states = np.asarray(states, dtype=float)
    n = states.shape[1]
    p = np.asarray(p, dtype=float)
    shared = p.ndim == 1 or p.shape[1] == 1
    fn = mapped_outputs(structure, n, shared, bool(compiled))
    given = {"x": states, "w": np.asarray(wind_velocity, dtype=float), "p": p.ravel() if shared else p}
    buf, trigger = fn.buffer()
    # CasADi's matrices are column-major: a (rows, n) input is the C-ordered (n, rows) array, an output likewise
    args = [np.ascontiguousarray(given[name].T if given[name].ndim == 2 else given[name]) for name in fn.name_in()]
    for i, a in enumerate(args):
        if a.size != fn.nnz_in(i):
            raise ValueError(f"outputs_over: {fn.name_in(i)} has {a.size} values, the outputs need {fn.nnz_in(i)}")
        buf.set_arg(i, memoryview(a))
    res = [np.empty((fn.size2_out(i), fn.size1_out(i))) for i in range(fn.n_out())]
    for i, r in enumerate(res):
        buf.set_res(i, memoryview(r))
    trigger()
    return {name: r.T for name, r in zip(fn.name_out(), res, strict=True)}


def time_series_columns(
    structure: Structure, times, states, wind_velocity, p, reference, area_scale=None, config=None, compiled=False
) -> dict[str, np.ndarray]:
    """Metrics at every time (name -> array over the times) from absolute states (nx, n) and the air velocity
    (n, 3). Plain arrays: pandas (0.5 s to import) is needed only where a DataFrame is asked for.

    ``reference`` is the zero-wind :class:`~arecibo_casadi.equilibrium.Equilibrium` that
    defines the focal plane and the tower-top rest positions. ``p`` is the parameter vector, or one column per
    time (a failure run, :mod:`arecibo_casadi.simulate.failure`); ``area_scale`` (chains, n) is then each chain's
    remaining area fraction, by which a surviving real cable's share of its chain's force grows. ``config`` names
    the network's cable groups (default the reference's configuration). ``compiled``: the outputs evaluated by
    their compiled Function (:func:`outputs_over`), as a run whose integrator is compiled does.
    """
    from arecibo_casadi.model.geometry import derive
    from arecibo_casadi.model.loads import group_index

    config = reference.config if config is None else config
    lay = structure.state_layout
    states = np.asarray(states)
    n = states.shape[1]
    out = outputs_over(structure, states, np.asarray(wind_velocity).T, p, compiled)
    deflection = np.asarray(out["tower_deflection"])  # (3, n)
    nc = lay.n_chains
    tensions = np.asarray(out["tensions"]).reshape(nc, structure.n_elements, n)
    tilt = np.asarray(out["tilt"]).ravel()
    cm = states[lay.cm, :]
    ref = reference.cm_position_m
    tower_radius = reference.config.tower_radius_m
    data = {
        "time_s": np.asarray(times),
        "error_in_fp_m": np.hypot(cm[0] - ref[0], cm[1] - ref[1]),
        "error_out_fp_m": cm[2] - ref[2],
        "tilt_rad": tilt,
        "pointing_accuracy_m": cm[2] * np.tan(tilt),
        "cm_x_m": cm[0],
        "cm_y_m": cm[1],
        "cm_z_m": cm[2],
        "phi_rad": states[lay.euler.start],
        "theta_rad": states[lay.euler.start + 1],
        "psi_rad": states[lay.euler.start + 2],
        "platform_height_m": _platform_height(structure, states, p, np.asarray(out["composite_centre"]).reshape(3, n)),
        "focus_error_m": np.asarray(out["focus_error"]).ravel(),
        "pointing_error_arcsec": np.degrees(np.asarray(out["pointing_error"]).ravel()) * 3600.0,
        "feed_position_error_m": np.linalg.norm(np.asarray(out["feed_offset"]).reshape(3, n), axis=0),
    }
    top_force = np.asarray(out["tower_top_force"]).reshape(nc, n)
    tiedown_force = np.asarray(out["tiedown_tension"]).reshape(-1, n)
    for c, ch in enumerate(derive(config).chains):
        label = chain_label(ch.name)
        data[f"first_element_tension_{label}_n"] = tensions[c, 0, :]
        data[f"tower_top_tension_{label}_n"] = top_force[c]
    for k, td in enumerate(derive(config).tiedowns):
        data[f"tiedown_tension_{chain_label(td.name)}_n"] = tiedown_force[k]
    worst = np.zeros(n)
    for g in group_index(config):
        kind_of, idx = g["source"]
        force = top_force[idx] if kind_of == "chain" else tiedown_force[idx]
        if area_scale is not None and kind_of == "chain":
            force = force / np.asarray(area_scale)[idx]
        label = chain_label(g["cable"])
        data[f"tension_per_real_cable_{label}_n"] = force * g["share"]
        data[f"utilisation_{label}"] = force * g["share"] / g["strength"]
        worst = np.maximum(worst, data[f"utilisation_{label}"])
    data["max_utilisation"] = worst
    for c, t in enumerate(TOWERS):
        data[f"tower_deflection_{t}_m"] = deflection[c] - reference.tower_top_deflection_m[c]
        data[f"tower_top_deflection_{t}_m"] = deflection[c]
        data[f"tower_top_radius_{t}_m"] = tower_radius - deflection[c]
    wind = np.asarray(wind_velocity)
    for i, axis in enumerate("xyz"):
        data[f"wind_{axis}_m_s"] = wind[:, i]
    return data


def _platform_height(structure: Structure, states: np.ndarray, p, centre: np.ndarray) -> np.ndarray:
    """The height of the attachment plane's centre (the platform's own reference point, what the observatory's
    focus loop holds), m: the state's centre of mass plus the rotated offset from it (docs/model.md N37, N40)."""
    lay = structure.state_layout
    p = np.asarray(p, dtype=float)
    lift = p[structure.parameter_layout.index["cm_below_attachment_m"]]
    own = np.vstack([-centre[0], -centre[1], lift - centre[2]])  # (3, n)
    phi, theta = states[lay.euler.start], states[lay.euler.start + 1]
    # the third row of R = Rz Ry Rx: (-sin theta, cos theta sin phi, cos theta cos phi)
    row = np.vstack([-np.sin(theta), np.cos(theta) * np.sin(phi), np.cos(theta) * np.cos(phi)])
    return states[lay.cm.start + 2] + np.sum(row * own, axis=0)


def time_series(*args, **kwargs) -> pd.DataFrame:
    """:func:`time_series_columns` as a DataFrame (one row per time)."""
    import pandas as pd

    return pd.DataFrame(time_series_columns(*args, **kwargs))


def chain_label(name: str) -> str:
    """Column label of a chain or cable group: ``'T1'`` -> ``'t1'``, ``'T3:aux:a'`` -> ``'t3_aux_a'``."""
    return name.lower().replace(":", "_")


#: metrics of a run that get indicators besides the fixed ones (per chain, per cable group)
_PER_CABLE_PREFIXES = (
    "first_element_tension_",
    "tower_top_tension_",
    "tension_per_real_cable_",
    "utilisation_",
    "tiedown_tension_",
)


def indicator_metrics(frame) -> tuple[str, ...]:
    """The metrics of ``frame`` (a DataFrame, or columns by name) that get indicators: the fixed ones, then every
    per-chain and per-cable column."""
    columns = list(frame.keys())
    fixed = [m for m in INDICATOR_METRICS if m in columns]
    extra = [c for c in columns if c.startswith(_PER_CABLE_PREFIXES) and c not in fixed]
    return tuple(fixed + extra + (["max_utilisation"] if "max_utilisation" in columns else []))


def peak(values: np.ndarray) -> float:
    """The sample of largest magnitude, with its sign (eq. 6.10)."""
    values = np.asarray(values, dtype=float)
    return float(values[np.argmax(np.abs(values))])


def indicators(frame: pd.DataFrame, metrics=None) -> pd.DataFrame:
    """avg (eq. 6.8), rms about the average (eq. 6.9) and signed peak (eq. 6.10) of each metric.

    Uses the samples after t = 0 (the thesis's n: a 10 s run stored every 0.1 s has n = 100).
    ``metrics`` defaults to :func:`indicator_metrics` of the frame.
    """
    import pandas as pd

    return pd.DataFrame.from_dict(indicator_values(frame, metrics), orient="index")


def indicator_values(frame, metrics=None, from_s: float = 0.0) -> dict[str, dict[str, float]]:
    """:func:`indicators` as plain numbers: metric -> {"avg", "rms", "peak"} (``frame``: a DataFrame, or columns by
    name), over the samples after ``from_s`` (s; 0: every sample after the start)."""
    metrics = indicator_metrics(frame) if metrics is None else metrics
    later = np.asarray(frame["time_s"]) > from_s
    rows = {}
    for m in metrics:
        x = np.asarray(frame[m], dtype=float)[later]
        avg = float(np.mean(x))
        rows[m] = {"avg": avg, "rms": float(np.sqrt(np.mean((x - avg) ** 2))), "peak": peak(x)}
    return rows
