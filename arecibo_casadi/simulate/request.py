"""A plain run as data (issue 34 item 1, in part): :class:`RunRequest`, one frozen description of a wind run, its
solver and its operation, read from and written to a file (TOML or JSON, dotted names), so that a run is
reproducible from two files, a configuration and a request.

The names, their flags and their defaults are :data:`RUN_FIELDS`, stated once: ``arecibo simulate --run FILE``
turns a file into the very flags it names (so every refusal of a flag is the file's too, and a flag given on the
command line beside the file's is refused as given twice), ``--save-run FILE`` writes the flags given as a file,
and :meth:`RunRequest.run` calls :func:`~arecibo_casadi.simulate.simulate` with the same values.

A given start is a saved run's last state (``start.from_run``: a folder of ``arecibo simulate --out``, of the
same configuration), so a run continues another. A failure run's events are the ``events.*`` names (breaks and
slips as the flags spell them, the cascade and its settings): :meth:`RunRequest.run` then calls
:func:`~arecibo_casadi.simulate.failure.simulate_failure`. Not yet in a request: a state given as numbers
(``simulate(x0=...)``); a file naming one is refused with the names it may hold.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import tomllib

from arecibo_casadi.errors import ConfigError

#: dotted name -> (attribute, the ``arecibo simulate`` flag, the type of its value); a bool flag is a switch
RUN_FIELDS: dict[str, tuple[str, str, type]] = {
    "duration_s": ("duration_s", "--duration", float),
    "output_step_s": ("output_step_s", "--output-step", float),
    "start": ("start", "--start", str),
    "start.from_run": ("start_from", "--start-from", str),
    "statistics_from_s": ("statistics_from_s", "--statistics-from", float),
    "wind.speed_m_s": ("wind_speed_m_s", "--wind-speed", float),
    "wind.direction_deg": ("wind_direction_deg", "--wind-direction", float),
    "wind.ramp": ("ramp", "--no-ramp", bool),
    "wind.ramp_start_s": ("ramp_start_s", "--ramp-start", float),
    "wind.ramp_end_s": ("ramp_end_s", "--ramp-end", float),
    "turbulence.intensity": ("turbulence_intensity", "--turbulence-intensity", float),
    "turbulence.length_scale_m": ("length_scale_m", "--length-scale", float),
    "turbulence.spectrum": ("spectrum", "--spectrum", str),
    "turbulence.seed": ("seed", "--seed", int),
    "turbulence.n_harmonics": ("n_harmonics", "--harmonics", int),
    "turbulence.max_frequency_hz": ("max_frequency_hz", "--max-frequency", float),
    "turbulence.synthesis": ("synthesis", "--gust-synthesis", str),
    "turbulence.coherence": ("coherence", "--coherence", str),
    "turbulence.coherence_decay": ("coherence_decay", "--coherence-decay", float),
    "turbulence.points_per_cable": ("points_per_cable", "--gust-points-per-cable", int),
    "solver.integrator": ("integrator", "--integrator", str),
    "solver.rtol": ("rtol", "--rtol", float),
    "solver.atol": ("atol", "--atol", float),
    "solver.step_s": ("step_s", "--step", float),
    "solver.max_order": ("max_order", "--max-order", int),
    "solver.jit": ("jit", "--jit", bool),
    "damping.extra_per_s": ("extra_damping_per_s", "--extra-damping", float),
    "operation.track": ("track", "--track", str),
    "operation.temperature_ramp_k": ("temperature_ramp_k", "--temperature-ramp", float),
    "operation.controller": ("controller", "--controller", str),
    "operation.sensors": ("sensors", "--sensors", str),
    "events.breaks": ("breaks", "--break-cable", tuple),
    "events.slips": ("slips", "--socket-slip", tuple),
    "events.cascade": ("cascade", "--cascade", bool),
    "events.threshold": ("threshold", "--failure-threshold", str),
    "events.rupture_s": ("rupture_s", "--rupture-time", float),
    "events.collapse_drop_m": ("collapse_drop_m", "--collapse-drop", float),
    "events.jacks": ("failure_jacks", "--failure-jacks", str),
}
#: what a failure run (breaks, slips or the cascade) refuses, and why: the plain run's start, window and operation
FAILURE_REFUSES = {
    "statistics_from_s": "a failure run reports its events, not indicators",
    "start_from": "a failure run starts from its own equilibrium",
    "track": "a failure run does not move the dome",
    "temperature_ramp_k": "a failure run holds the temperature",
    "controller": "a failure run does not move the jacks",
    "sensors": "a failure run does not move the jacks",
}
#: the request's attributes that are :class:`~arecibo_casadi.model.wind.Turbulence`'s fields of the same name
TURBULENCE_NAMES = tuple(
    a for k, (a, _, _) in RUN_FIELDS.items() if k.startswith("turbulence.") and a != "turbulence_intensity"
)
#: the argparse destination of each attribute (the flag's name with dashes as underscores, except these)
_DESTS = {
    "ramp": "no_ramp",
    "n_harmonics": "harmonics",
    "synthesis": "gust_synthesis",
    "step_s": "step",
    "points_per_cable": "gust_points_per_cable",
    "breaks": "break_cable",
    "slips": "socket_slip",
    "threshold": "failure_threshold",
    "rupture_s": "rupture_time",
    "collapse_drop_m": "collapse_drop",
}


@dataclass(frozen=True)
class RunRequest:
    """One wind run: its length and sampling (s), start and statistics window, the wind (m/s, deg; the ramp's
    start and end, s), the gusts (as :class:`~arecibo_casadi.model.wind.Turbulence` names them), the solver
    (integrator and options) and the operation (a track file, a temperature ramp in K over the run, a controller and
    what it reads: ``sensors``, :data:`~arecibo_casadi.control.estimator.SENSORS`).
    None: the face's default (the function's, as ``simulate`` states it)."""

    duration_s: float = 70.0
    output_step_s: float = 0.1
    start: str | None = None
    #: a saved run's folder (``arecibo simulate --out``) whose last state this run starts from
    start_from: str | None = None
    statistics_from_s: float | None = None
    wind_speed_m_s: float = 0.0
    wind_direction_deg: float = 0.0
    ramp: bool = True
    ramp_start_s: float | None = None
    ramp_end_s: float | None = None
    turbulence_intensity: float | None = None
    length_scale_m: float | None = None
    spectrum: str | None = None
    seed: int | None = None
    n_harmonics: int | None = None
    max_frequency_hz: float | None = None
    synthesis: str | None = None
    #: the gusts' spatial coherence (:data:`~arecibo_casadi.model.wind.COHERENCES`), Davenport's decay constant
    #: and the gust points along each cable
    coherence: str | None = None
    coherence_decay: float | None = None
    points_per_cable: int | None = None
    integrator: str | None = None
    rtol: float | None = None
    atol: float | None = None
    step_s: float | None = None
    max_order: int | None = None
    jit: bool | None = None
    #: mass-proportional damping added to the model, 1/s (none: 0)
    extra_damping_per_s: float | None = None
    track: str | None = None
    temperature_ramp_k: float | None = None
    controller: str | None = None
    sensors: str | None = None
    #: a failure run's events (:mod:`~arecibo_casadi.simulate.failure`): cable breaks and socket slips as
    #: ``arecibo simulate --break-cable`` / ``--socket-slip`` spell them, the cascade, its failure threshold (a
    #: utilisation or ``KIND=U,...``), the rupture time (s), the drop that counts as collapse (m) and the jacks
    breaks: tuple[str, ...] | None = None
    slips: tuple[str, ...] | None = None
    cascade: bool = False
    threshold: str | None = None
    rupture_s: float | None = None
    collapse_drop_m: float | None = None
    failure_jacks: str | None = None

    def __post_init__(self):
        for name, (attr, _flag, kind) in RUN_FIELDS.items():
            v = getattr(self, attr)
            if v is None:
                continue
            if kind is tuple:
                if isinstance(v, str) or not isinstance(v, (list, tuple)) or not all(isinstance(e, str) for e in v):
                    raise ConfigError(name, v, "a list of strings")
                object.__setattr__(self, attr, tuple(v) or None)
                continue
            ok = isinstance(v, bool) if kind is bool else isinstance(v, kind) and not isinstance(v, bool)
            if kind is float and isinstance(v, int) and not isinstance(v, bool):
                object.__setattr__(self, attr, float(v))
                v, ok = float(v), True
            if not ok:
                raise ConfigError(name, v, f"a {kind.__name__}")
            if kind is float and not math.isfinite(v):
                raise ConfigError(name, v, "a finite number")

    # ------------------------------------------------------------------ mappings and files
    @classmethod
    def from_mapping(cls, mapping: dict, where: str = "run request") -> RunRequest:
        """From dotted names (:data:`RUN_FIELDS`; nested tables of a TOML file flattened); an unknown name is
        refused naming it and the valid ones."""
        flat = _flatten(mapping)
        unknown = sorted(set(flat) - set(RUN_FIELDS))
        if unknown:
            raise ConfigError(f"{where}: {unknown[0]}", "given", f"one of the run's names: {', '.join(RUN_FIELDS)}")
        return cls(**{RUN_FIELDS[k][0]: v for k, v in flat.items()})

    def to_mapping(self) -> dict:
        """The dotted names whose values differ from the defaults (what the request says)."""
        default = RunRequest()
        return {k: getattr(self, a) for k, (a, _, _) in RUN_FIELDS.items() if getattr(self, a) != getattr(default, a)}

    @classmethod
    def read(cls, path) -> RunRequest:
        """A request from a TOML or JSON file (``--run FILE``)."""
        from arecibo_casadi.infra.paths import readable_file

        path = Path(path)
        readable_file("--run", path, "TOML or JSON file")
        text = path.read_bytes()
        try:
            data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text.decode())
        except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            kind = "JSON" if path.suffix.lower() == ".json" else "TOML"
            raise ConfigError("--run", str(path), f"a valid {kind} file ({exc})") from None
        if not isinstance(data, dict):
            raise ConfigError("--run", str(path), "a table of the run's names")
        return cls.from_mapping(data, where=f"--run {path}")

    def write(self, path) -> Path:
        """Write the request as TOML (or JSON for a ``.json`` path); :meth:`read` reads it back."""
        path = Path(path)
        m = self.to_mapping()
        if path.suffix.lower() == ".json":
            path.write_text(json.dumps(m, indent=1) + "\n")
            return path
        lines = ["# arecibo_casadi run request: arecibo simulate --run FILE (SI units, in the names)"]
        lines += [f"{k} = {json.dumps(v)}" for k, v in m.items()]
        path.write_text("\n".join(lines) + "\n")
        return path

    # ------------------------------------------------------------------ the CLI's face
    def to_argv(self) -> list[str]:
        """The ``arecibo simulate`` flags that say this request."""
        out = []
        for _name, (attr, flag, kind) in RUN_FIELDS.items():
            v, d = getattr(self, attr), getattr(RunRequest(), attr)
            if v == d:
                continue
            if attr == "ramp":
                out.append("--no-ramp")
            elif kind is tuple:
                for item in v:
                    out += [flag, item]
            elif kind is bool:
                out.append(flag if v else "--no-" + flag[2:])
            else:
                out += [flag, str(v) if not isinstance(v, float) else repr(v)]
        return out

    @classmethod
    def from_args(cls, args) -> RunRequest:
        """The request the parsed ``arecibo simulate`` flags say (None where a flag was left out)."""
        values = {}
        for attr, _flag, _kind in RUN_FIELDS.values():
            dest = _DESTS.get(attr, _flag[2:].replace("-", "_"))
            v = getattr(args, dest, None)
            if attr == "ramp":
                v = not v
            if v is not None:
                values[attr] = v
        return cls(**values)

    # ------------------------------------------------------------------ the run
    def wind_field(self):
        """The :class:`~arecibo_casadi.model.wind.WindField`: the ramp (thesis: 0.1 s to 1.1 s) on a run from rest
        in wind (not on one continued from a saved run), the gusts where an intensity is given."""
        from arecibo_casadi.model.wind import Ramp, SteadyWind, Turbulence, WindField

        mean = SteadyWind(speed_m_s=self.wind_speed_m_s, direction_deg=self.wind_direction_deg)
        ramp = None
        # a run continued from a saved state is in its wind already: no ramp
        if self.ramp and mean.speed_m_s > 0 and self.start in (None, "rest") and self.start_from is None:
            ramp = Ramp(
                start_s=0.1 if self.ramp_start_s is None else self.ramp_start_s,
                end_s=1.1 if self.ramp_end_s is None else self.ramp_end_s,
            )
        turbulence = None
        if self.turbulence_intensity is not None:
            given = {
                f.name: getattr(self, f.name) for f in dataclasses.fields(Turbulence) if f.name in TURBULENCE_NAMES
            }
            turbulence = Turbulence(
                intensity=self.turbulence_intensity, **{k: v for k, v in given.items() if v is not None}
            )
        return WindField(mean=mean, ramp=ramp, turbulence=turbulence)

    @property
    def is_failure(self) -> bool:
        """Whether this is a failure run: a break, a slip or the cascade."""
        return bool(self.breaks) or bool(self.slips) or self.cascade

    def check_events(self) -> None:
        """Refuse what a failure run cannot take (:data:`FAILURE_REFUSES`) and the events' settings without the
        events they set (ConfigError naming the field); the rules the command line's flags follow."""
        if self.is_failure:
            for attr, why in FAILURE_REFUSES.items():
                if getattr(self, attr) is not None:
                    raise ConfigError(_dotted(attr), getattr(self, attr), f"left out: {why}")
            if self.start not in (None, "rest"):
                raise ConfigError("start", self.start, "left out: a failure run starts from its own equilibrium")
            return
        if self.threshold is not None:
            raise ConfigError("events.threshold", self.threshold, "left out: it is the cascade's (events.cascade)")
        for attr in ("rupture_s", "collapse_drop_m", "failure_jacks"):
            if getattr(self, attr) is not None:
                raise ConfigError(_dotted(attr), getattr(self, attr), "left out: there is no break (events.breaks)")

    def run(self, config, **keywords):
        """Run it: :func:`~arecibo_casadi.simulate.simulate` of ``config`` with this request's values, or with
        events :func:`~arecibo_casadi.simulate.failure.simulate_failure` (``keywords``: the function's own, such as
        ``progress`` or ``reference`` for a plain run)."""
        self.check_events()
        if self.is_failure:
            from arecibo_casadi.simulate.failure import simulate_failure

            return simulate_failure(config, self.failure_wind_field(), self.duration_s, **self.failure_keywords())
        from arecibo_casadi.simulate import simulate

        return simulate(config, self.wind_field(), self.duration_s, **self.simulate_keywords(config), **keywords)

    def failure_wind_field(self):
        """A failure run's wind: the mean wind (no ramp: the run starts in its steady-wind equilibrium) and gusts."""
        from arecibo_casadi.model.wind import WindField

        base = self.wind_field()
        return WindField(mean=base.mean, ramp=None, turbulence=base.turbulence)

    def failure_keywords(self) -> dict:
        """The keywords of :func:`~arecibo_casadi.simulate.failure.simulate_failure` this request sets."""
        from arecibo_casadi.simulate.failure import COLLAPSE_DROP_M, RUPTURE_S, CableBreak, SocketSlip, parse_threshold
        from arecibo_casadi.simulate.integrators import FAILURE_INTEGRATOR

        return {
            "breaks": [CableBreak.parse(text) for text in self.breaks or ()],
            "slips": [SocketSlip.parse(text) for text in self.slips or ()],
            "cascade": self.cascade,
            "threshold": parse_threshold(self.threshold) if self.threshold is not None else 1.0,
            "rupture_s": RUPTURE_S if self.rupture_s is None else self.rupture_s,
            "collapse_drop_m": COLLAPSE_DROP_M if self.collapse_drop_m is None else self.collapse_drop_m,
            "jacks": self.failure_jacks or "locked",
            **self.solver_keywords(FAILURE_INTEGRATOR),
        }

    def solver_keywords(self, default_integrator: str) -> dict:
        """The solver's keywords, shared by a plain run and a failure run (each policy's own default integrator):
        the integrator and its options, the output step and the added damping (per s)."""
        return {
            "integrator": self.integrator or default_integrator,
            "output_step_s": self.output_step_s,
            "rtol": self.rtol,
            "atol": self.atol,
            "step_s": self.step_s,
            "max_order": self.max_order,
            "jit": self.jit,
            "extra_damping_per_s": 0.0 if self.extra_damping_per_s is None else self.extra_damping_per_s,
        }

    def start_state(self, config):
        """The saved run's last state (``start_from``), refused unless that run is of ``config``; None without."""
        if self.start_from is None:
            return None
        from arecibo_casadi.simulate.result import load_simulation

        saved = load_simulation(self.start_from)
        if saved.config != config:
            raise ConfigError(
                "start.from_run",
                self.start_from,
                f"a saved run of this configuration (that run's config {saved.config.fingerprint()}, this one's "
                f"{config.fingerprint()})",
            )
        return saved.final_state

    def simulate_keywords(self, config=None) -> dict:
        """The keywords of :func:`~arecibo_casadi.simulate.simulate` this request sets (the wind and the duration
        apart): the solver's, the start's, the statistics window's and the operation's; a saved run's last state
        (``start_from``) read and checked against ``config``."""
        from arecibo_casadi.simulate.integrators import DEFAULT_INTEGRATOR

        out = {
            **self.solver_keywords(DEFAULT_INTEGRATOR),
            "controller": self.controller,
            "sensors": self.sensors,
            "start": self.start or "rest",
            "statistics_from_s": 0.0 if self.statistics_from_s is None else self.statistics_from_s,
        }
        if self.start_from is not None:
            if config is None:
                raise ValueError("a request that starts from a saved run needs the configuration it runs")
            out["x0"] = self.start_state(config)
        if self.track is not None:
            from arecibo_casadi.control.track import Track

            out["track"] = Track.from_csv(self.track)
        if self.temperature_ramp_k is not None:
            from arecibo_casadi.control.track import TemperatureRamp

            out["temperature_ramp"] = TemperatureRamp(self.temperature_ramp_k, 0.0, self.duration_s)
        return out


def _dotted(attr: str) -> str:
    """The dotted name of a request attribute."""
    return next(k for k, (a, _, _) in RUN_FIELDS.items() if a == attr)


def _flatten(mapping: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in mapping.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


__all__ = ["RUN_FIELDS", "RunRequest"]
