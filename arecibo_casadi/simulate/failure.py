"""Cable failures in a run (issue 14): breaks at given times, the progressive cascade, collapse as a result.

A break of ``count`` real cables of a kind at a tower (``T3:aux:1@1.0``) takes the first intact cables of that
kind (on ``upgraded_as_built``: the side-b auxiliary before the side-a one, as :func:`geometry.cable_chains`
removes them). Each real cable is an event slot of the time-domain problem (:mod:`.simulate.problem`): its share
of its chain's area and drag diameter goes to zero over the rupture time, linearly. The integration is restarted
at the break and at the end of the rupture, so no step straddles either kink.

``cascade``: after every output step, an intact cable whose utilisation (force per real cable at its tower top
over its breaking strength) reaches its threshold breaks at that output time (so at most one output step late:
failure runs default to 0.01 s). After each break the static equilibrium of the remaining network is solved; the
run ends with ``status = "collapse"`` when there is none, or when the platform has dropped more than
``collapse_drop_m`` below where it started. A collapse is a result, not an error.

Every break is reported with the rootfinder's static equilibria before the first break and after the last one,
and each surviving cable group with its force per real cable (avg, rms, peak), its utilisation peak and when,
and its dynamic amplification (peak - before) / (static after - before).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from arecibo_casadi.config.fields import AreciboConfig, model_cable_name, parse_removal, removal_side
from arecibo_casadi.errors import ConfigError, ConvergenceError
from arecibo_casadi.infra.interrupt import set_phase, sigint_guard
from arecibo_casadi.model.assemble import structure_of
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.model.loads import group_index
from arecibo_casadi.model.wind import CALM, SteadyWind, WindField
from arecibo_casadi.simulate.integrators import FAILURE_INTEGRATOR, SolverOptions, get_backend
from arecibo_casadi.simulate.metrics import chain_label, outputs_over, time_series
from arecibo_casadi.simulate.problem import IDLE_EVENT, ProblemShape, build_problem, chain_scales
from arecibo_casadi.simulate.run import RunLoop, as_wind_field, output_steps, run_parameters

#: default rupture time of a break, s (well under 1 % of the lowest platform period, about 6 s)
RUPTURE_S = 0.01
#: default output step of failure runs, s (the cascade's detection resolution)
OUTPUT_STEP_S = 0.01
#: default drop of the platform below its start that counts as a collapse, m
COLLAPSE_DROP_M = 10.0
#: output steps per integrator call between events
CHUNK_OUTPUTS = 100


@dataclass(frozen=True)
class CableBreak:
    """``count`` real cables of ``kind`` at tower ``tower`` (0, 1, 2) break at ``time_s``."""

    tower: int
    kind: str
    count: int
    time_s: float
    side: str | None = None  #: an as-built auxiliary named by its side ('T3:aux:a@1'), else None
    record: str | None = None  #: the record's name it was given by ('M4N'), else None

    @classmethod
    def parse(cls, text: str) -> CableBreak:
        """``'T3:aux:1@1.0'`` -> CableBreak(2, 'aux', 1, 1.0); ``'T3:aux:a@1'`` names the as-built side;
        ConfigError naming the form otherwise."""
        head, sep, when = text.partition("@") if isinstance(text, str) else ("", "", "")
        if not sep:
            raise ConfigError("break-cable", text, "TOWER:KIND:COUNT@TIME, e.g. T3:aux:1@1.0 (time in s)")
        record = head if model_cable_name(head) != head else None
        head = model_cable_name(head)
        tower, kind, count = parse_removal(head, flag="break-cable")
        if kind == "tiedown":
            raise ConfigError("break-cable", text, "a main or aux cable (tiedown breaks are not modelled)")
        try:
            t = float(when)
        except ValueError:
            raise ConfigError("break-cable", text, "TOWER:KIND:COUNT@TIME with TIME in seconds") from None
        if not (math.isfinite(t) and t > 0):
            raise ConfigError("break-cable", text, "a break time > 0 s")
        return cls(tower, kind, count, t, removal_side(head), record)

    @property
    def label(self) -> str:
        return f"T{self.tower + 1}:{self.kind}:{self.side or self.count}@{self.time_s:g}"


@dataclass(frozen=True)
class SocketSlip:
    """One real cable of ``kind`` at tower ``tower`` pulls out of its socket by ``amount_m`` over ``duration_s``
    from ``time_s``: its unstretched length grows by that much, linearly (docs/model.md N30)."""

    tower: int
    kind: str
    time_s: float
    amount_m: float
    duration_s: float

    @classmethod
    def parse(cls, text: str) -> SocketSlip:
        """``'T3:aux:1@1.0:0.3:2.0'``: one cable, from 1 s, 0.3 m over 2 s."""
        form = "TOWER:KIND:1@TIME:AMOUNT_M:DURATION_S, e.g. T3:aux:1@1.0:0.3:2.0"
        head, sep, rest = text.partition("@") if isinstance(text, str) else ("", "", "")
        if not sep:
            raise ConfigError("socket-slip", text, form)
        head = model_cable_name(head)
        tower, kind, count = parse_removal(head, flag="socket-slip")
        if kind == "tiedown" or count != 1 or removal_side(head) is not None:
            raise ConfigError("socket-slip", text, "one main or aux cable: " + form)
        try:
            t, amount, duration = (float(v) for v in rest.split(":"))
        except ValueError:
            raise ConfigError("socket-slip", text, form) from None
        if not (math.isfinite(t) and t > 0 and math.isfinite(amount) and 0 < amount <= 50 and duration > 0):
            raise ConfigError("socket-slip", text, "a time > 0 s, an amount in (0, 50] m and a duration > 0 s")
        return cls(tower, kind, t, amount, duration)

    @property
    def label(self) -> str:
        return f"T{self.tower + 1}:{self.kind}:1@{self.time_s:g}:{self.amount_m:g}:{self.duration_s:g}"


@dataclass(frozen=True)
class Slot:
    """One real cable: its tower, kind, chain and share of the chain's area and drag diameter."""

    tower: int
    kind: str
    chain: int
    area_fraction: float
    drag_fraction: float
    side: str | None = None  #: an as-built auxiliary's side ('a', 'b'; its chain T3:aux:a), None otherwise


def cable_slots(config: AreciboConfig) -> list[Slot]:
    """Every real main and auxiliary cable of ``config``'s network, in the order breaks take them."""
    slots = []
    chains = derive(config).chains
    for j, ch in enumerate(chains):
        for kind, count, area in ch.kinds:
            for _ in range(count):
                f = area / ch.area_m2
                side = ch.name[-1] if ch.name.count(":") == 2 else None
                slots.append(Slot(ch.tower, kind, j, f, f, side))
    # a break takes the side-b auxiliary before the side-a one (the removal rule of geometry.cable_chains)
    order = {ch.name: (0 if ch.name.endswith(":b") else 1) for ch in chains}
    slots.sort(key=lambda s: (s.tower, s.kind, order[chains[s.chain].name]))
    return slots


def parse_threshold(text: str) -> float | dict:
    """``'0.6'`` (every cable), or ``'main=0.6,aux=0.9'`` / ``'T3:main=0.6'`` (by kind, or tower and kind)."""
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        pass
    out = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        key = key.strip()
        valid_key = key in ("main", "aux") or (
            len(key.split(":")) == 2
            and key.split(":")[0] in ("T1", "T2", "T3")
            and key.split(":")[1] in ("main", "aux")
        )
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not (sep and valid_key and math.isfinite(number) and number > 0):
            raise ConfigError(
                "failure-threshold", text, "a utilisation > 0, or KIND=U[,...] with KIND main, aux or T3:main"
            )
        out[key] = number
    return out


def _thresholds(config: AreciboConfig, threshold) -> dict:
    """Failure threshold (utilisation) per (tower, kind): a number for all, or a mapping by kind or 'T3:main'."""
    out = {}
    for t in range(3):
        for kind in ("main", "aux"):
            if isinstance(threshold, dict):
                value = threshold.get(f"T{t + 1}:{kind}", threshold.get(kind, 1.0))
            else:
                value = threshold
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError("failure-threshold", value, "a utilisation > 0 (1 = the breaking strength)")
            out[t, kind] = float(value)
    return out


@dataclass
class FailureRun:
    """A run with cable failures (SI units; see the module docstring)."""

    config: AreciboConfig
    wind: WindField
    times_s: np.ndarray
    states: np.ndarray
    frame: pd.DataFrame
    events: list[dict]
    status: str  #: "survived" or "collapse"
    message: str
    before: object  #: the static equilibrium before the first break (rootfinder)
    after: object | None  #: the static equilibrium after the last break (None: there is none)
    groups: pd.DataFrame  #: each surviving cable group: forces, utilisation peak, dynamic amplification
    stats: dict = field(default_factory=dict)

    def summary(self) -> dict:
        from arecibo_casadi.infra.provenance import provenance

        def _clean(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v

        rows = [{k: _clean(v) for k, v in r.items()} for r in self.groups.to_dict(orient="records")]
        drop = self.frame["cm_z_m"].iloc[0] - self.frame["cm_z_m"]
        return {
            "preset": self.config.name,
            "status": self.status,
            "message": self.message,
            "warnings": self.warnings,
            "events": self.events,
            "cables": rows,
            "platform_drop_peak_m": float(drop.max()),
            "tilt_peak_rad": float(self.frame["tilt_rad"].abs().max()),
            "before": {"cm_position_m": self.before.cm_position_m.tolist(), "cables": self.before.cables},
            "after": None
            if self.after is None
            else {"cm_position_m": self.after.cm_position_m.tolist(), "cables": self.after.cables},
            "solver": self.stats,
            "provenance": provenance(self.config, solver=self.stats.get("settings")),
        }

    @property
    def warnings(self) -> list[str]:
        """A surviving real cable above its breaking strength at its peak (a failure run without ``cascade``
        breaks no cable by its strength, so "survived" says only that the platform did not fall)."""
        out = []
        cascade = self.stats.get("settings", {}).get("cascade")
        for _, g in self.groups.iterrows():
            if g.utilisation_peak > 1.0:
                out.append(
                    f"cable {g.cable}: {g.tension_per_real_cable_peak_n:.4g} N per real cable at its peak "
                    f"(t = {g.utilisation_peak_time_s:.3f} s) is {g.utilisation_peak:.3f} of its breaking strength"
                    + ("" if cascade else " (without --cascade it does not break)")
                )
        return out


def _removal_config(config: AreciboConfig, broken: list[tuple], slips=()) -> AreciboConfig:
    """``config`` with the broken cables removed and the slips' lengths applied (the post-failure statics).

    ``broken``: (tower, kind, side) per broken cable; an as-built auxiliary is removed by its side, so the statics
    lose the very cable that broke."""
    counts: dict[tuple[int, str], int] = {}
    named = []
    for tower, kind, *rest in broken:
        side = rest[0] if rest else None
        if side is not None:
            named.append(f"T{tower + 1}:{kind}:{side}")
        else:
            counts[tower, kind] = counts.get((tower, kind), 0) + 1
    extra = tuple(f"T{t + 1}:{k}:{n}" for (t, k), n in sorted(counts.items())) + tuple(sorted(named))
    out = config.replace(**{"network.removed": config.network.removed + extra}) if extra else config
    if slips:
        chains = {ch.name: ch for ch in derive(out).chains}
        lengths = dict(out.network.length_overrides)
        seen: dict[tuple[int, str], int] = {}
        for sl in slips:
            slots = [s_ for s_ in cable_slots(out) if s_.tower == sl.tower and s_.kind == sl.kind]
            nth = seen.get((sl.tower, sl.kind), 0)  # each slip is its own cable, taken in the order breaks take
            seen[sl.tower, sl.kind] = nth + 1
            if nth >= len(slots):
                continue  # the slipped cable broke later: nothing of it is left
            ch = derive(out).chains[slots[nth].chain]
            base = lengths.get(ch.name, chains[ch.name].unstretched_length_m)
            lengths[ch.name] = base + slots[nth].area_fraction * sl.amount_m
        out = out.replace(**{"network.length_overrides": tuple(sorted(lengths.items()))})
    return out


#: the failure run's jacks: locked at their reference lengths, or the configuration's tiedown mode
JACK_MODES = ("locked", "configured")


def _failure_wind(wind, duration_s: float) -> WindField:
    """The wind of a failure run: from the static equilibrium under the mean wind, so no ramp (the failures are
    the transient; gusts act from 0); gusts as harmonics (ConfigError for a series)."""
    given = as_wind_field(wind)
    field_ = WindField(mean=given.mean, ramp=None, turbulence=given.turbulence)
    if field_.turbulence is not None and field_.turbulence.coherent:
        raise ConfigError(
            "turbulence.coherence",
            field_.turbulence.coherence,
            "'full' in a failure run (its gusts are harmonics in the graph: one gust for the whole structure)",
        )
    if field_.turbulence is not None:
        field_ = field_.resolved(duration_s)
        if field_.is_series:
            # the steps between events are no chunks of one length: the window of a series has none to cover
            period = field_.turbulence.period_s
            raise ConfigError(
                "turbulence.synthesis",
                given.turbulence.synthesis,
                f"'harmonics' in a failure run (their history repeats after {period:g} s: for {duration_s:g} s "
                f"give at least {math.ceil(duration_s * field_.turbulence.max_frequency_hz):d} harmonics)",
            )
    return field_


def _check_limits(rupture_s: float, collapse_drop_m: float, output_step_s: float) -> None:
    if not (math.isfinite(rupture_s) and 0 < rupture_s <= output_step_s * (1 + 1e-12)):
        raise ConfigError("rupture_s", rupture_s, f"a time in (0, output step = {output_step_s:g} s]")
    if not (math.isfinite(collapse_drop_m) and collapse_drop_m > 0):
        raise ConfigError("collapse_drop_m", collapse_drop_m, "a distance > 0 m")


def _checked_events(config, slots, breaks, slips, duration_s: float, output_step_s: float) -> list:
    """The breaks as the network names them (checked with the slips: ConfigError for one that cannot happen)."""
    if config.network.layout != "as_built":
        # the record's auxiliary (M4N) in the lumped network is one of its tower's: no side there
        breaks = [dataclasses.replace(b, side=None) if b.record else b for b in breaks]
    _check_events(slots, breaks, slips, duration_s, output_step_s)
    return breaks


def simulate_failure(
    config: AreciboConfig,
    wind: SteadyWind | WindField = CALM,
    duration_s: float = 40.0,
    *,
    breaks: list[CableBreak] | tuple = (),
    slips: list[SocketSlip] | tuple = (),
    cascade: bool = False,
    threshold: float | dict = 1.0,
    rupture_s: float = RUPTURE_S,
    collapse_drop_m: float = COLLAPSE_DROP_M,
    integrator: str = FAILURE_INTEGRATOR,
    output_step_s: float = OUTPUT_STEP_S,
    rtol: float | None = None,
    atol: float | None = None,
    step_s: float | None = None,
    max_order: int | None = None,
    jit: bool | None = None,
    extra_damping_per_s: float = 0.0,
    jacks: str = "locked",
) -> FailureRun:
    """Run ``config`` with the cable ``breaks`` (and, with ``cascade``, every break they lead to).

    The run starts at rest in the static equilibrium under the mean wind (so the failures are the only
    transient; gusts, if any, act from t = 0). ``slips`` pull cables out of their sockets (their unstretched
    length grows; in a lumped bundle the growth is shared by the bundle in proportion to the cable's area, since a
    bundle's cables are at one strain). ``threshold`` is the utilisation at which a cable fails in the
    cascade: one number, or a mapping by kind (``{"main": 0.6}``) or by tower and kind (``{"T3:main": 0.6}``),
    to represent capacity lost to socket damage.

    ``jacks``: 'locked' (default) runs a network with constant-tension or height-holding tiedowns with its jacks
    locked at the lengths of their reference state (the observatory's loop moved them every two minutes, never in
    the seconds after a break; issue 25 item 4), its static 'after' state too; 'configured' keeps the
    configuration's tiedown mode.
    """
    from arecibo_casadi.equilibrium import solve_equilibrium

    if jacks not in JACK_MODES:
        raise ConfigError("jacks", jacks, "one of " + ", ".join(JACK_MODES))
    configured_mode = config.network.tiedowns
    if jacks == "locked" and configured_mode in ("constant", "height"):
        config = config.replace(**{"network.tiedowns": "locked"})

    # every check before any graph is built
    field_ = _failure_wind(wind, duration_s)
    n_out = output_steps(duration_s, output_step_s)
    backend = get_backend(integrator)
    options = SolverOptions(rtol=rtol, atol=atol, step_s=step_s, max_order=max_order, jit=jit)
    backend.check_options(options, output_step_s)
    _check_limits(rupture_s, collapse_drop_m, output_step_s)
    thresholds = _thresholds(config, threshold)
    slots = cable_slots(config)
    breaks = _checked_events(config, slots, breaks, slips, duration_s, output_step_s)

    t_wall = time.perf_counter()
    set_phase("building the graph")
    reference = solve_equilibrium(config)
    before = solve_equilibrium(config, field_.mean, reference=reference) if field_.mean.speed_m_s else reference
    run = _Cascade(config, field_, slots, breaks, slips, rupture_s, reference, before)
    # the parameters the zero-wind equilibrium holds at, as in simulate: the 'height' mode's jacks keep the tension
    # it solved (they act every two minutes, not within a failure run's seconds)
    run.p = run_parameters(reference, extra_damping_per_s)
    # every failure run's step goes through the one run loop; a collapsing platform's state is physical until the
    # drop cuts the run, so only a non-finite state is a blow-up here
    loop = RunLoop(run.problem, backend, options, run.parameters(0.0), f"{integrator} failure run", math.inf)
    run.loop = loop
    set_phase("integration")
    with sigint_guard():
        status, message = run.integrate(n_out, output_step_s, cascade, thresholds, collapse_drop_m)
    wall = time.perf_counter() - t_wall

    set_phase("post-processing (the failure run was complete)")
    frame, after, group_table = run.results(status)
    if status == "survived" and not cascade and len(group_table) and (group_table.utilisation_peak > 1.0).any():
        message += " (the platform stood, with a cable above its breaking strength: without cascade none breaks)"
    settings = {
        "integrator": integrator,
        "rtol": rtol,
        "atol": atol,
        "step_s": step_s,
        "max_order": max_order,
        "jit": jit,
        "output_step_s": output_step_s,
        "duration_s": duration_s,
        "rupture_s": rupture_s,
        "collapse_drop_m": collapse_drop_m,
        "cascade": cascade,
        "thresholds": {f"T{t + 1}:{k}": v for (t, k), v in thresholds.items()},
        "breaks": [b.label for b in breaks],
        "slips": [sl.label for sl in slips],
        "extra_damping_per_s": extra_damping_per_s,
        "jacks": jacks,
        "configured_tiedowns": configured_mode,
        "wind": asdict(field_),
    }
    solver = {
        "integrator": integrator,
        "rupture_s": rupture_s,
        "output_step_s": output_step_s,
        "n_steps": loop.stats.n_steps,
        "n_rhs_evals": loop.stats.n_rhs_evals,
        "compiled": loop.solver_stats(wall, duration_s)["compiled"],
        "wall_time_s": wall,
        "settings": settings,
    }
    return FailureRun(
        config, field_, run.times_s, run.states, frame, run.record, status, message, before, after, group_table, solver
    )


def _check_events(slots, breaks, slips, duration_s: float, output_step_s: float) -> None:
    """ConfigError for a break or slip outside the run or off the output grid, or of more cables than there are."""
    remaining: dict = {}
    for s_ in slots:
        remaining[s_.tower, s_.kind] = remaining.get((s_.tower, s_.kind), 0) + 1
    labels = [b.label for b in breaks]
    twice = sorted({x for x in labels if labels.count(x) > 1})
    if twice:  # issue 38 item 4: a repeat broke a second cable and printed one event twice (a slip, which has no
        # count, is one cable a time: two equal slips are two cables, docs/failure_modes.md)
        raise ConfigError("break-cable", twice[0], "each break once (two cables at one time: a count, T3:main:2@1)")
    for b in breaks:
        if not 0 < b.time_s < duration_s:
            raise ConfigError("break-cable", b.label, f"a break time inside the run, (0, {duration_s:g}) s")
        steps = b.time_s / output_step_s
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise ConfigError(
                "break-cable", b.label, f"a break time on the output grid (a multiple of {output_step_s:g} s)"
            )
        if b.side is not None and not any(
            s_.tower == b.tower and s_.kind == "aux" and s_.side == b.side for s_ in slots
        ):
            raise ConfigError("break-cable", b.label, f"an auxiliary that T{b.tower + 1} has (as-built layout)")
        remaining[b.tower, b.kind] = remaining.get((b.tower, b.kind), 0) - b.count
        if remaining[b.tower, b.kind] < 0:
            raise ConfigError(
                "break-cable", b.label, f"at most the {b.kind} cables T{b.tower + 1} has ({b.count} asked)"
            )
    for sl in slips:
        for edge in (sl.time_s, sl.time_s + sl.duration_s):
            steps = edge / output_step_s
            if not 0 < edge < duration_s or abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
                raise ConfigError(
                    "socket-slip", sl.label, f"start and end inside the run, on the output grid ({output_step_s:g} s)"
                )
        have = sum(1 for s_ in slots if s_.tower == sl.tower and s_.kind == sl.kind)
        asked = sum(1 for o in slips if o.tower == sl.tower and o.kind == sl.kind)
        if asked > have:
            raise ConfigError(
                "socket-slip",
                sl.label,
                f"at most {have} slip(s) of {sl.kind} cables at T{sl.tower + 1} (one per cable; {asked} given)",
            )


class _Cascade:
    """The state of one failure run: which cables are intact, the event rows of the graph, the record of what
    broke, and the integrated history (displacements from the start state ``before``)."""

    def __init__(self, config, field_, slots, breaks, slips, rupture_s, reference, before):
        self.config, self.field, self.slots, self.slips, self.rupture_s = config, field_, slots, slips, rupture_s
        self.reference, self.before, self.after = reference, before, before
        self.structure = structure_of(config)
        self.intact = [True] * len(slots)
        self.pending = sorted(breaks, key=lambda b: b.time_s)
        self.record: list[dict] = []
        self.broken_keys: list[tuple[int, str, str | None]] = []
        slip_rows = self._slip_rows(slips)
        self.shape = ProblemShape(
            self.structure, field_.n_harmonics, tuple(s_.chain for s_ in slots) + tuple(c for c, _ in slip_rows)
        )
        self.problem = build_problem(self.shape)
        self.events = np.tile(IDLE_EVENT, (len(slots) + len(slip_rows), 1))
        for k, (_, row) in enumerate(slip_rows):
            self.events[len(slots) + k] = row
        self.x_ref = before.state
        self.p = None  # the model parameters (set by the caller, from the reference equilibrium)
        self.loop = None  # the run loop (set by the caller)
        groups = group_index(config)
        self.strengths = {(int(g["tower"][1]) - 1, g["kind"]): g["strength"] for g in groups if g["kind"] != "tiedown"}

    def _slip_rows(self, slips) -> list[tuple[int, list[float]]]:
        """(chain, event row) of each slip: the first cable of its tower and kind that breaks would take (as-built:
        side b first) and that has not slipped yet (each slip is its own cable)."""
        chains = derive(self.config).chains
        rows, slipped = [], []
        for sl in slips:
            k_slip = next(
                k for k, s_ in enumerate(self.slots) if s_.tower == sl.tower and s_.kind == sl.kind and k not in slipped
            )
            slipped.append(k_slip)
            s_ = self.slots[k_slip]
            l_u = chains[s_.chain].unstretched_length_m
            rows.append((s_.chain, [sl.time_s, sl.duration_s, 0.0, 0.0, s_.area_fraction * sl.amount_m / l_u]))
        return rows

    def parameters(self, t0: float) -> np.ndarray:
        """P of the graph with the events as they stand, from ``t0``."""
        return self.problem.parameters(self.x_ref, t0, self.field.parameters(), self.p, self.events)

    def advance(self, z, t0, dt, n):
        return self.loop.advance(z, t0, dt, n, P=self.parameters(t0))

    def break_slots(
        self, tower, kind, count, t, cause, utilisation=None, slot=None, side=None, given=None
    ) -> list[int]:
        """Break up to ``count`` intact cables of ``tower`` and ``kind`` at ``t`` (one ``slot``, or one ``side``);
        record what broke (``given``: the name the user gave it, the record's ``M4-4``), how many of its tower and
        kind are left, and what was already broken. Returns the slots broken."""
        taken = []
        for k, s_ in enumerate(self.slots):
            if len(taken) == count:
                break
            if side is not None and s_.side != side:
                continue
            if self.intact[k] and s_.tower == tower and s_.kind == kind and slot in (None, k):
                self.intact[k] = False
                self.events[k] = [t, self.rupture_s, s_.area_fraction, s_.drag_fraction, 0.0]
                taken.append(k)
        if taken:
            named = side if side is not None else self.slots[taken[0]].side if slot is not None else None
            same = [k for k, s_ in enumerate(self.slots) if s_.tower == tower and s_.kind == kind]
            self.record.append(
                {
                    "time_s": t,
                    "cable": f"T{tower + 1}:{kind}:{named or len(taken)}",
                    "cause": cause,
                    "utilisation": utilisation,
                    # issue 38 item 7: the user's name, and which of the tower's cables of this kind it was
                    "given": given,
                    "left": sum(1 for k in same if self.intact[k]),
                    "of": len(same),
                }
            )
        if len(taken) < count:
            # a scheduled break of cables the cascade already broke: nothing more breaks
            self.record.append(
                {
                    "time_s": t,
                    "cable": f"T{tower + 1}:{kind}:{count - len(taken)}",
                    "cause": f"{cause}, already broken by the cascade",
                    "utilisation": None,
                }
            )
        # the removal counts what did break, once (a scheduled and a threshold break at one step are one cable)
        self.broken_keys.extend((self.slots[k].tower, self.slots[k].kind, self.slots[k].side) for k in taken)
        return taken

    def utilisation_now(self, z_cols, times) -> np.ndarray:
        """(per slot utilisation, shape (slots, n)) of the intact cables at the given states."""
        x = z_cols + self.x_ref[:, None]
        n_chains = len(self.structure.chain_towers)
        scales = np.array([chain_scales(t, self.events.ravel(), self.shape.event_chains, n_chains)[0] for t in times]).T
        pm = _parameter_columns(self.problem, self.p, self.events, times, self.shape)
        w = np.tile(self.field.mean.vector(), (x.shape[1], 1)).T
        top = outputs_over(self.structure, x, w, pm)["tower_top_force"]
        top = top.reshape(-1, x.shape[1])
        u = np.zeros((len(self.slots), x.shape[1]))
        for k, s_ in enumerate(self.slots):
            if self.intact[k]:
                area_one = s_.area_fraction  # of the chain's original area
                u[k] = top[s_.chain] * area_one / scales[s_.chain] / self.strengths[s_.tower, s_.kind]
        return u

    def started_slips(self, t):
        return [sl for sl in self.slips if sl.time_s <= t + 1e-12]

    def integrate(self, n_out, h, cascade, thresholds, collapse_drop_m) -> tuple[str, str]:
        """Run to ``n_out`` output steps of ``h`` (or a collapse): (status, message); the history in
        ``times``/``cols``."""
        from arecibo_casadi.equilibrium import solve_equilibrium

        self.times, self.cols = [0.0], [np.zeros(self.problem.nx)]
        z = np.zeros(self.problem.nx)
        k_out = 0  # output index of the current time
        cm_z = self.structure.state_layout.cm.start + 2
        start_z = self.before.cm_position_m[2]
        rupture_pending = False
        while k_out < n_out:
            t = round(k_out * h, 12)
            for b in [b for b in self.pending if abs(b.time_s - t) <= 1e-9 * max(1.0, t)]:
                self.pending.remove(b)
                if self.break_slots(b.tower, b.kind, b.count, t, "scheduled", side=b.side, given=b.record):
                    rupture_pending = True
            if rupture_pending:
                rupture_pending = False
                # the static network after the break: does it still hold the platform?
                try:
                    self.after = solve_equilibrium(
                        _removal_config(self.config, self.broken_keys, self.started_slips(t)),
                        self.field.mean,
                        reference=self.reference,
                    )
                except ConvergenceError:
                    self.after = None
                    if cascade:
                        last = self.record[-1]
                        why = f" (utilisation {last['utilisation']:.3f})" if last["utilisation"] is not None else ""
                        return "collapse", (
                            f"collapse at t = {t:.3f} s after {last['cable']} broke{why}: "
                            "no static equilibrium for the remaining network"
                        )
                # the rupture, and the rest of the output step, each integrated on its own (no step straddles a kink)
                z = self.advance(z, t, self.rupture_s, 1)[:, -1]
                if h - self.rupture_s > 1e-12 * h:
                    z = self.advance(z, t + self.rupture_s, h - self.rupture_s, 1)[:, -1]
                k_out += 1
                self.times.append(round(k_out * h, 12))
                self.cols.append(z)
                continue
            edges = [int(round(b.time_s / h)) for b in self.pending]
            edges += [int(round(e / h)) for sl in self.slips for e in (sl.time_s, sl.time_s + sl.duration_s)]
            next_break = min((e for e in edges if e > k_out), default=n_out)
            n = max(1, min(CHUNK_OUTPUTS, next_break - k_out, n_out - k_out))
            Z = self.advance(z, t, h, n)
            ts = np.round(h * np.arange(k_out + 1, k_out + n + 1), 12)
            keep, stop = n, None
            drop = start_z - (Z[cm_z] + self.x_ref[cm_z])
            if np.any(drop > collapse_drop_m):
                i = int(np.argmax(drop > collapse_drop_m))
                keep = i + 1
                stop = ("collapse", f"collapse at t = {ts[i]:.3f} s: the platform fell more than {collapse_drop_m:g} m")
            if cascade:
                u = self.utilisation_now(Z[:, :keep], ts[:keep])
                over = np.zeros(u.shape, dtype=bool)
                for k, s_ in enumerate(self.slots):
                    if self.intact[k]:
                        over[k] = u[k] >= thresholds[s_.tower, s_.kind]
                hit = np.any(over, axis=0)
                if np.any(hit):
                    i = int(np.argmax(hit))
                    keep, stop = i + 1, None
                    # the most utilised cable goes first; the others are checked again after its rupture
                    k_first = max((k for k in range(len(self.slots)) if over[k, i]), key=lambda k: u[k, i])
                    s_ = self.slots[k_first]
                    self.break_slots(
                        s_.tower, s_.kind, 1, float(ts[i]), "threshold", float(u[k_first, i]), slot=k_first
                    )
                    rupture_pending = True
            self.times += list(ts[:keep])
            self.cols += list(Z[:, :keep].T)
            z = Z[:, keep - 1]
            k_out += keep
            if stop is not None:
                return stop
        return "survived", f"survived {n_out * h:g} s"

    def results(self, status: str):
        """(time-series frame, the statics after every break and slip, the cable-group table) of the run; sets
        ``times_s``, ``states`` and the sorted ``record``."""
        from arecibo_casadi.equilibrium import solve_equilibrium

        structure = self.structure
        self.times_s = np.array(self.times)
        self.states = np.column_stack(self.cols) + self.x_ref[:, None]
        pm = _parameter_columns(self.problem, self.p, self.events, self.times_s, self.shape)
        scales = np.array(
            [
                chain_scales(t, self.events.ravel(), self.shape.event_chains, len(structure.chain_towers))[0]
                for t in self.times_s
            ]
        ).T
        velocity = self.field.velocity(self.times_s)
        frame = time_series(structure, self.times_s, self.states, velocity, pm, self.reference, area_scale=scales)
        after = self.after
        if self.slips and status != "collapse":
            # the statics after every break and every slip
            try:
                after = solve_equilibrium(
                    _removal_config(self.config, self.broken_keys, self.slips),
                    self.field.mean,
                    reference=self.reference,
                )
            except ConvergenceError:
                after = None
        for sl in self.slips:
            self.record.append({"time_s": sl.time_s, "cable": sl.label, "cause": "socket slip", "utilisation": None})
        self.record.sort(key=lambda e: e["time_s"])
        t_first = min((e["time_s"] for e in self.record), default=None)
        group_table = _group_table(self.config, frame, self.slots, self.intact, self.before, after, t_first)
        return frame, after, group_table


def _parameter_columns(problem, p, events, times, shape) -> np.ndarray:
    """The model parameters at each time (one column per time), the events' scaling applied."""
    layout = shape.structure.parameter_layout
    cols = np.tile(np.asarray(p, dtype=float)[:, None], (1, len(times)))
    for i, t in enumerate(times):
        area, drag, length = chain_scales(t, events.ravel(), shape.event_chains, layout.n_chains, lengths=True)
        for j in range(layout.n_chains):
            cols[layout.index[f"chain{j}_area_m2"], i] *= area[j]
            cols[layout.index[f"chain{j}_drag_diameter_m"], i] *= drag[j]
            cols[layout.index[f"chain{j}_length_factor"], i] *= length[j]
    return cols


def _group_table(config, frame, slots, intact, before, after, t_first) -> pd.DataFrame:
    """Each cable group that keeps at least one cable: forces per real cable and dynamic amplification.

    The amplification compares the extreme after the first break in the direction of the static change (the
    largest force where the static force rises, the smallest where it falls) with that change.
    """
    rows = []
    before_g = {g["cable"]: g for g in before.cables}
    after_g = {g["cable"]: g for g in after.cables} if after is not None else {}
    alive: dict[tuple[int, str], int] = {}
    for k, s_ in enumerate(slots):
        alive[s_.chain, s_.kind] = alive.get((s_.chain, s_.kind), 0) + (1 if intact[k] else 0)
    t = frame["time_s"].to_numpy()
    later = t >= t_first if t_first is not None else np.zeros_like(t, dtype=bool)
    for g in group_index(config):
        if g["kind"] == "tiedown" or alive.get((g["source"][1], g["kind"]), 0) == 0:
            continue
        name = g["cable"]
        col = frame[f"tension_per_real_cable_{chain_label(name)}_n"].to_numpy()
        util = frame[f"utilisation_{chain_label(name)}"].to_numpy()
        i = int(np.argmax(col))
        t_before = before_g[name]["tension_per_real_cable_n"]
        t_after = after_g.get(name, {}).get("tension_per_real_cable_n", math.nan)
        change = t_after - t_before
        daf = math.nan
        if np.any(later) and math.isfinite(change) and abs(change) > 1e-6 * abs(t_before):
            extreme = col[later].max() if change > 0 else col[later].min()
            daf = (extreme - t_before) / change
        rows.append(
            {
                "cable": name,
                "count_left": alive[g["source"][1], g["kind"]],
                "tension_per_real_cable_avg_n": float(np.mean(col)),
                "tension_per_real_cable_rms_n": float(np.sqrt(np.mean((col - col.mean()) ** 2))),
                "tension_per_real_cable_peak_n": float(col[i]),
                "utilisation_peak": float(util[i]),
                "utilisation_peak_time_s": float(t[i]),
                "static_before_n": t_before,
                "static_after_n": t_after,
                "dynamic_amplification": daf,
            }
        )
    return pd.DataFrame(rows)


__all__ = ["CableBreak", "SocketSlip", "FailureRun", "cable_slots", "simulate_failure", "RUPTURE_S", "COLLAPSE_DROP_M"]
