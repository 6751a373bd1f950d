"""The model parameters of an operating run, chunk by chunk (issue 26; docs/model.md N40).

:class:`OperationInputs` is what a :class:`~arecibo_casadi.simulate.run.RunLoop` asks at the start of every chunk
(its ``inputs``): the model parameters there and the rates of the ramped ones over the chunk. It composes

* a :class:`~.track.Track`: the instruments' angles (``azimuth_rad``, ``dome_zenith_rad``, ``carriage_zenith_rad``);
* a :class:`~.track.TemperatureRamp`: every parameter that the temperature moves (the cables' and tiedowns' thermal
  strains, the platform truss's, the tower tops' rest points where the backstays or towers expand) follows dT(t)
  along the configuration's own per-kelvin direction (:func:`~arecibo_casadi.equilibrium.temperature_direction`);
* a controller (:mod:`.tietrk`, :mod:`.mpc`): at its sampling times it reads the state (:func:`.jacks.measure`)
  and sets a target stroke per corner; the jacks move there linearly, no faster than their rate
  (``tiedown{k}_unstretched_length_m`` = reference + stroke).

Every value is followed piecewise linearly between chunk boundaries: a waypoint or a move's end that falls inside a
chunk is reached at the chunk's end (chunks are a few seconds; moves and waypoints minutes apart).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from arecibo_casadi.control.jacks import Jacks, measure, stroke_parameters
from arecibo_casadi.control.track import TemperatureRamp, Track

TRACK_PARAMETERS = ("azimuth_rad", "dome_zenith_rad", "carriage_zenith_rad")


def ramped_parameters(layout, track: bool, temperature: tuple[str, ...], jacks: bool) -> tuple[str, ...]:
    """The ramped model parameters of a run with these inputs (``temperature``: the names that a temperature ramp
    moves, :func:`~arecibo_casadi.equilibrium.temperature_direction`; empty without one), in the order of their
    rates in P."""
    names: tuple[str, ...] = ()
    if track:
        names += TRACK_PARAMETERS
    names += tuple(temperature)
    if jacks:
        names += stroke_parameters(layout)
    return names


@dataclass
class Move:
    """A jack move: from ``start`` (m, per corner) at ``t_s`` to ``target`` over ``duration_s``."""

    t_s: float
    start: np.ndarray
    target: np.ndarray
    duration_s: float

    def at(self, t: float) -> np.ndarray:
        f = min(max((t - self.t_s) / self.duration_s, 0.0), 1.0) if self.duration_s > 0 else 1.0
        return self.start + f * (self.target - self.start)


@dataclass
class OperationInputs:
    """See the module docstring. ``p_base``: the run's model parameters at its start (the reference's, strokes 0);
    ``per_kelvin``: the change of the model parameters per kelvin
    (:func:`~arecibo_casadi.equilibrium.temperature_direction`)."""

    system: object
    ramped: tuple[str, ...]
    p_base: np.ndarray
    track: Track | None = None
    temperature: TemperatureRamp | None = None
    per_kelvin: np.ndarray | None = None
    controller: object | None = None
    jacks: Jacks = field(default_factory=Jacks)
    #: the run's configuration and its start's static state (the controllers' models start from them)
    config: object | None = None
    q0: np.ndarray | None = None
    #: the sensors and filter the controller reads through (:mod:`.estimator`); None: the perfect-state reference
    estimator: object | None = None
    #: every decision of the controller: time, measurement, target, solve time
    log: list = field(default_factory=list)
    _move: Move | None = None
    _next_sample_s: float = 0.0
    #: the measurements since the last decision, one per output time (each at its own parameters: the state point,
    #: the composite centre, moves with the instruments): the controllers read their mean, as a sensor averaged
    #: over the sampling period (the platform's modes would otherwise alias into the decisions)
    _seen: list = field(default_factory=list)

    def __post_init__(self):
        self.index = self.system.parameters.index
        self.n_corners = self.system.parameters.n_tiedowns
        self.stroke_index = [self.index[n] for n in stroke_parameters(self.system.parameters)]
        self.ramped_index = [self.index[n] for n in self.ramped]
        self.p_base = np.asarray(self.p_base, dtype=float).copy()

    def strokes_at(self, t: float) -> np.ndarray:
        """The jacks' strokes at ``t``, m per corner."""
        return np.zeros(self.n_corners) if self._move is None else self._move.at(t)

    def parameters_at(self, t: float, strokes: np.ndarray | None = None) -> np.ndarray:
        """The model parameters at ``t`` with the jacks at ``strokes`` (default: where they are)."""
        p = self.p_base.copy()
        if self.track is not None:
            az, za, cza = np.radians(self.track.at(t))
            for name, v in zip(TRACK_PARAMETERS, (az, za, cza), strict=True):
                p[self.index[name]] = v
        if self.temperature is not None and self.per_kelvin is not None:
            p += self.per_kelvin * self.temperature.at(t)
        if self.controller is not None:
            s = self.strokes_at(t) if strokes is None else strokes
            p[self.stroke_index] += s
        return p

    def for_chunk(self, t0: float, length_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The model parameters at ``t0`` and the ramped ones' rates over the chunk (the RunLoop's question)."""
        if self.controller is not None and t0 >= self._next_sample_s - 1e-9:
            self._decide(t0, x)
        p0 = self.parameters_at(t0)
        p1 = self.parameters_at(t0 + length_s)
        return p0, (p1[self.ramped_index] - p0[self.ramped_index]) / length_s

    def observe(self, times: np.ndarray, states: np.ndarray) -> None:
        """The RunLoop's report of a chunk: the absolute states (nx, n) at ``times``, measured each at the
        parameters of its time."""
        if self.controller is None:
            return
        for i, t in enumerate(times):
            p = self.parameters_at(float(t))
            if self.estimator is not None:
                self.estimator.observe(float(t), states[:, i], p)
            else:
                self._seen.append(measure(self.system, states[:, i], p))

    def _decide(self, t0: float, x: np.ndarray) -> None:
        import time

        s_now = self.strokes_at(t0)
        p_now = self.parameters_at(t0, s_now)
        if self.estimator is not None:  # what the sensors read, through the filter
            seen = self.estimator.estimate(t0, p_now)
        elif self._seen:  # the mean measurement since the last decision; the start's state before any
            seen = {k: np.mean([m[k] for m in self._seen], axis=0) for k in self._seen[0]}
            seen = {k: (v if k == "tiedown_n" else float(v)) for k, v in seen.items()}
            self._seen = []
        else:
            seen = measure(self.system, x, p_now)
        clock = time.perf_counter()
        target = self.controller.decide(t0, seen, s_now, self)
        solve_s = time.perf_counter() - clock
        self._next_sample_s = t0 + self.controller.period_s
        # decide_s: the whole decision (with the MPC's model predictions); qp_solve_s: its optimisation alone
        entry = {"time_s": t0, **{k: v for k, v in seen.items() if k != "tiedown_n"}, "decide_s": solve_s}
        entry["qp_solve_s"] = float(getattr(self.controller, "last_solve_s", math.nan))
        entry["qp_solve_cpu_s"] = float(getattr(self.controller, "last_solve_cpu_s", math.nan))
        entry.update({f"tiedown{k}_n": float(v) for k, v in enumerate(seen["tiedown_n"])})
        entry.update({f"stroke{k}_m": float(v) for k, v in enumerate(s_now)})
        if target is None:
            entry["moved"] = False
            self.log.append(entry)
            return
        target = np.clip(np.asarray(target, dtype=float), -self.jacks.travel_m, self.jacks.travel_m)
        span = float(np.max(np.abs(target - s_now)))
        duration = max(getattr(self.controller, "move_s", 0.0), span / self.jacks.rate_m_s)
        self._move = Move(t0, s_now, target, duration)
        entry.update({f"target{k}_m": float(v) for k, v in enumerate(target)})
        entry["moved"] = span > 0
        entry["move_s"] = duration
        self.log.append(entry)

    def describe(self) -> dict:
        """What drove the run, JSON-ready: the track, the temperature ramp, the controller and the jacks."""
        from dataclasses import asdict, fields, is_dataclass

        def plain(obj):
            if obj is None:
                return None
            if is_dataclass(obj):
                return {f.name: _jsonable(getattr(obj, f.name)) for f in fields(obj) if not f.name.startswith("_")}
            return repr(obj)

        controller = None
        if self.controller is not None:
            controller = {"kind": type(self.controller).__name__}
            for name in (
                "period_s",
                "horizon",
                "dead_band_m",
                "move_s",
                "target_height_m",
                "gain",
                "rho",
                "focus_scale_m",
                "tilt_scale_rad",
                "stroke_scale_m",
                "tension_margin_n",
                "solver",
                "qp_options",
                "relinearise_every",
            ):
                if hasattr(self.controller, name):
                    controller[name] = _jsonable(getattr(self.controller, name))
        return {
            "track": plain(self.track),
            "temperature_ramp": plain(self.temperature),
            "controller": controller,
            "jacks": asdict(self.jacks) if self.controller is not None else None,
            "sensors": "perfect" if self.estimator is None else self.estimator.describe(),
        }

    def columns(self, times: np.ndarray, p_run: np.ndarray) -> dict[str, np.ndarray]:
        """Time series of the inputs (the parameters the integrator saw, ``p_run`` (n_p, n)): the instruments'
        angles (deg), the temperature change (K) and each corner's stroke (m)."""
        out: dict[str, np.ndarray] = {}
        if self.track is not None:
            out["azimuth_deg"] = np.degrees(p_run[self.index["azimuth_rad"]])
            out["zenith_deg"] = np.degrees(p_run[self.index["dome_zenith_rad"]])
        if self.temperature is not None and self.per_kelvin is not None and np.any(self.per_kelvin):
            i = int(np.argmax(np.abs(self.per_kelvin)))  # any moved parameter tells dT; the largest, for round-off
            out["temperature_ramp_k"] = (p_run[i] - self.p_base[i]) / self.per_kelvin[i]
        if self.controller is not None:
            for k, i in enumerate(self.stroke_index):
                out[f"stroke{k}_m"] = p_run[i] - self.p_base[i]
        return out

    @property
    def decisions(self):
        """The controller's log as a DataFrame (one row per sampling time)."""
        import pandas as pd

        return pd.DataFrame(self.log)


def jack_moves(log: list[dict], travel_m: float) -> dict:
    """What the jacks did over a controlled run, from its decisions (issue 38 item 6: a controller that did nothing
    must say so): the decisions, the moves among them, the strokes commanded (summed over the corners' jacks, m),
    the largest stroke reached either way (m), the largest stroke the controller set up before the run (m: the
    strokes at the first decision; the largest stroke may exceed the run's commanded moves by as much) and the
    decisions whose target was held at the travel limit."""
    moves = [e for e in log if e.get("moved")]
    strokes = [abs(v) for e in log for k, v in e.items() if k.startswith(("stroke", "target")) and k.endswith("_m")]
    commanded = 0.0
    at_limit = 0
    for e in moves:
        targets = sorted(k for k in e if k.startswith("target") and k.endswith("_m"))
        commanded += sum(abs(e[k] - e[k.replace("target", "stroke")]) for k in targets)
        at_limit += any(abs(e[k]) >= travel_m * (1 - 1e-12) for k in targets)
    return {
        "n_decisions": len(log),
        "n_moves": len(moves),
        "stroke_commanded_m": commanded,
        "largest_stroke_m": max(strokes, default=0.0),
        "set_up_stroke_m": max(
            (abs(v) for k, v in (log[0].items() if log else ()) if k.startswith("stroke") and k.endswith("_m")),
            default=0.0,
        ),
        "travel_m": travel_m,
        "decisions_at_travel_limit": at_limit,
    }


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, tuple):
        return list(v)
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items() if not isinstance(x, np.ndarray) or x.size < 50}
    return v


def operation_inputs(
    config, reference, p, ramped, track, temperature_ramp, controller, jacks, sensors=None
) -> OperationInputs:
    """The :class:`OperationInputs` of a run of ``config`` from ``reference`` (its equilibrium at the track's
    start) with model parameters ``p``; ``controller``, a registered name (:mod:`~arecibo_casadi.control.registry`)
    or an object keeping the contract, is built and prepared here (its set point: the still-air static state with
    the dome at the zenith at the run's start temperature); ``sensors`` (:func:`.estimator.estimator_for`), what it
    reads through."""
    from arecibo_casadi.control.estimator import estimator_for
    from arecibo_casadi.model.assemble import system_for

    system = system_for(config)
    inputs = OperationInputs(
        system=system,
        ramped=ramped,
        p_base=p,
        track=track,
        temperature=temperature_ramp,
        per_kelvin=_per_kelvin(config) if temperature_ramp is not None else None,
        controller=None,
        jacks=Jacks() if jacks is None else jacks,
    )
    inputs.config, inputs.q0 = config, reference.q
    if controller is None:
        return inputs
    q0 = reference.q
    setpoint_p = p.copy()
    for name in TRACK_PARAMETERS:
        setpoint_p[inputs.index[name]] = 0.0
    from arecibo_casadi.control.registry import prepared

    inputs.controller = prepared(controller, inputs, config, q0, setpoint_p)
    inputs.config, inputs.q0 = config, q0
    if hasattr(inputs.controller, "initial_strokes"):
        # the jacks are set for the start before the run, as the observatory set up before a source rose
        s0 = np.clip(inputs.controller.initial_strokes(inputs), -inputs.jacks.travel_m, inputs.jacks.travel_m)
        inputs._move = Move(0.0, s0, s0, 0.0)
    estimator = estimator_for(sensors)
    if estimator is not None:  # its model starts where the jacks were set
        inputs.estimator = estimator.prepare(inputs, config)
    return inputs


def _per_kelvin(config) -> np.ndarray:
    from arecibo_casadi.equilibrium import temperature_direction

    return temperature_direction(config)[1]
