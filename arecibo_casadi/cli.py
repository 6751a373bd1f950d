"""Command line: a thin layer over the package (``arecibo`` or ``python -m arecibo_casadi``).

Three mechanisms keep it honest, one per kind of problem:

* every flag reaches the computation or is refused: flags that only mean something in some contexts default to
  ``None`` (not given), and :data:`REFUSALS` lists, per subcommand, the contexts in which a given flag would do
  nothing; a refused flag is one line naming it and why, exit 2;
* one error boundary (:func:`main`): input, output-folder and scheduler problems are found before any graph is
  built (exit 2); solver failures, interrupts and a closed pipe each have their exit code (:data:`EXIT_CODES`),
  never a traceback;
* results say what produced them: every JSON output is strict JSON with a ``provenance`` block and ``warnings``.
"""

from __future__ import annotations

import argparse
import io
import math
import os
import signal
import sys
import threading
from pathlib import Path

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.config.files import from_dotted
from arecibo_casadi.config.presets import PRESETS, get_preset
from arecibo_casadi.errors import AreciboError, ConfigError
from arecibo_casadi.infra.process import answer as _out

#: the exit codes of every subcommand (README and `arecibo --help` print this table)
EXIT_CODES = {
    0: "success",
    1: "internal error: a bug (the traceback is printed; please report it)",
    2: "bad input, refused before anything ran: a flag, a configuration value, a case table, an output folder, "
    "a scheduler, a run above the size limits without --force",
    3: "no convergence: no static equilibrium found, or IPOPT found no optimum (the diagnostics are printed)",
    4: "another package error",
    5: "a time integration failed (the time reached and the solver's message are printed)",
    6: "results computed but their folder could not be written: they were saved elsewhere (the folder is printed)",
    7: "a study finished but some of its cases failed (they are in its report; --keep-going exits 0)",
    130: "interrupted (Ctrl-C); a sweep keeps its finished cases",
    141: "the output pipe was closed (e.g. `| head`); nothing more is printed",
}
EXIT_OUTPUT_FALLBACK = 6
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141


def _epilog() -> str:
    lines = ["exit codes:"] + [f"  {code:>3}  {text}" for code, text in EXIT_CODES.items()]
    lines += [
        "",
        "towers: T1 on +X (0 deg), T2 at 120 deg, T3 at 240 deg (the real T12, T8, T4);",
        "wind direction: the direction the wind blows toward, degrees from +X.",
    ]
    return "\n".join(lines)


def _keff(text: str) -> float:
    if text.strip().lower() in ("rigid", "inf", "infinity"):
        return math.inf
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--keff takes N/m or 'rigid', not {text!r}") from None


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """``--help`` with each option's real default, and the epilog's layout (exit codes one per line) kept.

    A default is shown from the parser itself (so ``set_defaults`` of a subcommand, such as optimise's 10 m/s, is
    what is printed); an option whose default is None takes its value from the preset or the configuration file,
    which its group's description says, and a switch (store_true) has nothing to show.
    """

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (
            "%(default)" in text
            or default is None
            or default is argparse.SUPPRESS
            or isinstance(default, bool)
            or not action.option_strings
        ):
            return text
        return text + " (default: %(default)s)"


def add_config_arguments(parser: argparse.ArgumentParser, *, wind: bool = True) -> None:
    """The configuration knobs shared by every subcommand (chapter 7's six parameters among them)."""
    g = parser.add_argument_group(
        "configuration",
        "A flag left out keeps the value of the preset (or of the --config file); "
        "`arecibo config show --preset NAME` prints every value with its unit.",
    )
    g.add_argument("--preset", choices=sorted(PRESETS), help="base configuration (original unless --config names one)")
    g.add_argument(
        "--config",
        metavar="FILE",
        help="TOML or JSON: a preset and fields by dotted name, a full configuration or a run's summary.json "
        "(flags override it; see `arecibo config show`)",
    )
    g.add_argument("--elements", type=int, help="elements per cable (preset: 5)")
    g.add_argument("--platform-mass", type=float, metavar="KG", help="platform mass; inertia scales with it")
    g.add_argument("--attach-radius", type=float, metavar="M", help="cable-platform attachment radius (38.01)")
    g.add_argument("--tower-radius", type=float, metavar="M", help="tower radius from the dish centre (213.36)")
    g.add_argument("--mainstay-cables", type=int, metavar="N", help="real mainstay cables per tower (4)")
    g.add_argument("--backstay-cables", type=int, metavar="N", help="backstay cables per tower (sets k_eff; 5)")
    g.add_argument(
        "--cable-material",
        choices=["steel", "plasma_rope"],
        help="mainstay material: steel (table 3.1) or plasma rope as the thesis ran it (table 7.6)",
    )
    g.add_argument("--keff", type=_keff, metavar="N_PER_M|rigid", help="override the tower stiffness")
    g.add_argument("--tower-top-model", choices=["closed_form", "exact"], help="tower-top balance (closed_form)")
    g.add_argument("--cable-drag-law", choices=["ablow_schechter", "cross_flow"], help="cable drag law")
    g.add_argument(
        "--cable-damping-law",
        choices=["thesis", "material", "literal"],
        help="element dashpot: thesis (errata 3), material (converges with --elements), literal (eq. 3.11 as printed)",
    )
    _network_arguments(parser)
    _pointing_arguments(parser)
    if wind:
        g.add_argument("--wind-speed", type=float, default=0.0, metavar="M_S", help="steady wind speed, m/s")
        g.add_argument(
            "--wind-direction",
            type=float,
            metavar="DEG",
            help="direction the wind blows toward, degrees from +X (T1); 0 when left out",
        )


def _network_arguments(parser: argparse.ArgumentParser) -> None:
    n = parser.add_argument_group(
        "cable network (docs/model.md N26-N29)", "A flag left out keeps the preset's (or the --config file's) value."
    )
    n.add_argument(
        "--tiedowns",
        choices=["none", "constant", "locked", "height"],
        help="tiedown jacks: none (thesis presets), constant tension, locked length (set in the intact telescope at "
        "its set mass and the reference temperature), or height: the jacks hold the centre-of-mass height of that "
        "same reference state at the set tension, whatever is lost, added or warmed later "
        "(network.height_target_z_m names another; network.jack_set_mass_kg the set mass)",
    )
    n.add_argument("--tiedown-tension", type=float, metavar="N", help="jack tension per tiedown (115650)")
    n.add_argument(
        "--jack-set-mass",
        type=float,
        metavar="KG",
        help="the platform mass at which locked or height-holding jacks were set (default: the platform's mass, so "
        "that a changed --platform-mass sets them again; give the old mass to keep them as they were)",
    )
    n.add_argument(
        "--height-target",
        type=float,
        metavar="M",
        help="the centre-of-mass height that --tiedowns height holds (default: where its jacks were set)",
    )
    n.add_argument(
        "--temperature-change", type=float, metavar="K", help="uniform temperature change of the cables (0; -60..60)"
    )
    for flag, what in (
        ("tiedown", "the tiedowns expand with the mainstays (on by default)"),
        ("backstay", "the backstays expand too: the tower tops lean in (on in as_observed_2020)"),
        ("platform", "the platform's truss expands too: its attachment radius grows (on in as_observed_2020)"),
        ("tower", "the concrete towers expand too: their tops rise"),
    ):
        n.add_argument(f"--{flag}-expansion", action=argparse.BooleanOptionalAction, default=None, help=what)
    n.add_argument(
        "--tiedown-modulus",
        type=float,
        metavar="PA",
        help="the tiedowns' effective modulus (locked jacks feel it; default the cables', as_observed_2020 fits it)",
    )
    n.add_argument(
        "--remove-cables",
        action="append",
        metavar="TOWER:KIND:COUNT",
        help="take out cables, e.g. T3:aux:1 (repeatable; KIND main, aux or tiedown)",
    )


def _pointing_arguments(parser: argparse.ArgumentParser) -> None:
    o = parser.add_argument_group(
        "pointing (docs/model.md N40)", "Where the dome points; its mass and the arm's are instruments.* fields."
    )
    o.add_argument(
        "--azimuth-deg",
        type=float,
        metavar="DEG",
        help="the azimuth arm's direction (the dome's half), degrees counter-clockwise from +X (T1): "
        "the model's frame, not north (0; -360..360)",
    )
    o.add_argument("--zenith-deg", type=float, metavar="DEG", help="the dome's zenith angle on the rail (0; 0..20)")
    o.add_argument(
        "--carriage-zenith-deg",
        type=float,
        metavar="DEG",
        help="the carriage house's zenith angle on its half (0; 0..20)",
    )


def _base_config(args) -> AreciboConfig:
    """The configuration the flags change: the --config file's (its preset replaced by --preset if given)."""
    preset = getattr(args, "preset", None)
    path = getattr(args, "config", None)
    if path is None:
        return get_preset(preset or "original")
    from arecibo_casadi.config.files import load_config_file

    full, file_preset, overrides = load_config_file(path)
    if full is not None:
        if preset is not None:
            raise ConfigError("--preset", preset, f"left out: {path} holds a full configuration")
        return full
    return from_dotted(get_preset(preset or file_preset or "original"), overrides)


#: the members whose thermal expansion is a flag (--backstay-expansion / --no-backstay-expansion, ...)
EXPANSION_FLAGS = ("tiedown_expansion", "backstay_expansion", "platform_expansion", "tower_expansion")


def config_from_args(args: argparse.Namespace) -> AreciboConfig:
    """Build (and validate) the configuration that the arguments describe."""
    changes: dict = {}
    mapping = {
        "elements": "n_elements",
        "platform_mass": "platform.mass_kg",
        "attach_radius": "platform.attach_radius_m",
        "tower_radius": "tower_radius_m",
        "mainstay_cables": "cables.n_per_tower",
        "backstay_cables": "towers.n_backstay",
        "keff": "towers.k_eff_n_per_m",
        "tower_top_model": "tower_top_model",
        "cable_drag_law": "aero.cable_drag_law",
        "cable_damping_law": "cables.damping_law",
        "tiedowns": "network.tiedowns",
        "tiedown_tension": "network.tiedown_tension_n",
        "tiedown_modulus": "network.tiedown_modulus_pa",
        "temperature_change": "network.temperature_change_k",
        "jack_set_mass": "network.jack_set_mass_kg",
        "height_target": "network.height_target_z_m",
        "azimuth_deg": "instruments.azimuth_deg",
        "zenith_deg": "instruments.dome_zenith_deg",
        "carriage_zenith_deg": "instruments.carriage_zenith_deg",
    }
    material = getattr(args, "cable_material", None)
    if material is not None:
        # the material's numbers come from the presets, so there is one source for them
        source = get_preset("plasma_rope" if material == "plasma_rope" else "original").cables
        for name in ("n_per_tower", "diameter_m", "density_kg_m3", "youngs_modulus_pa", "breaking_strength_n"):
            changes[f"cables.{name}"] = getattr(source, name)
    for arg, key in mapping.items():
        value = getattr(args, arg, None)
        if value is not None:
            changes[key] = value
    for arg in EXPANSION_FLAGS:
        if getattr(args, arg, None) is not None:
            changes[f"network.{arg}"] = getattr(args, arg)
    base = _base_config(args)
    if getattr(args, "remove_cables", None):
        changes["network.removed"] = base.network.removed + tuple(args.remove_cables)
    return from_dotted(base, changes)


def _wind(args):
    from arecibo_casadi.model.wind import SteadyWind

    direction = args.wind_direction if args.wind_direction is not None else 0.0
    return SteadyWind(speed_m_s=args.wind_speed, direction_deg=direction)


# --------------------------------------------------------------------------- refusals


def _given(args, dest, parser: argparse.ArgumentParser | None = None) -> bool:
    """Whether the user gave the flag ``dest``: a value other than the flag's default (``None`` for value flags and
    ``--x/--no-x`` pairs, so ``--no-jit`` counts as given; ``False`` for plain switches)."""
    value = getattr(args, dest, None)
    action = _action(parser, dest) if parser is not None else None
    # without the flag's action, a False is a switch left off
    default = action.default if action is not None else False
    return value is not None and value is not default


def _action(parser: argparse.ArgumentParser, dest: str) -> argparse.Action | None:
    """The action of flag ``dest`` in ``parser`` or in its nested subcommands (``optimise attachment``)."""
    for action in parser._actions:
        if action.dest == dest and action.option_strings:
            return action
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found = _action(sub, dest)
                if found is not None:
                    return found
    return None


def _no_wind(args) -> str | None:
    return "there is no wind (give --wind-speed > 0)" if not args.wind_speed else None


def _fixed_step(args) -> bool:
    from arecibo_casadi.simulate.integrators import get_backend

    return not get_backend(args.integrator).adaptive


def _refuse_turbulence_only(args):
    return None if _given(args, "turbulence_intensity") else "it shapes the gusts: give --turbulence-intensity"


def _refuse_coherence_only(args):
    """A flag of coherent gusts without them: the gusts are one for the whole structure."""
    return _refuse_turbulence_only(args) or (
        None
        if getattr(args, "coherence", None) == "davenport"
        else "the gusts are fully coherent: give --coherence davenport"
    )


def _refuse_turbulence(args):
    if not args.wind_speed:
        return "the intensity is sigma_u / mean speed: give --wind-speed > 0"
    if args.turbulence_intensity <= 0:
        return "it must be > 0 (leave it out for steady wind)"
    return None


def _refuse_ramp(args):
    if args.no_ramp:
        return "--no-ramp removes the ramp"
    return _no_wind(args)


def _refuse_failure_ramp(args):
    if _failure_run(args):
        return "a failure run starts at rest in the steady-wind equilibrium, without a ramp"
    return None


def _refuse_ramp_start(args):
    why = _refuse_ramp(args)
    if why:
        return why
    if args.ramp_start is not None and args.ramp_start >= args.duration:
        return f"the wind would start after the run ends (--duration {args.duration:g} s)"
    return None


def _refuse_max_order(args):
    from arecibo_casadi.simulate.integrators import INTEGRATORS, get_backend

    highest = get_backend(args.integrator).max_order
    if highest is None:
        with_order = ", ".join(b.name for b in INTEGRATORS.values() if b.max_order)
        return f"only {with_order} have a maximum order, not {args.integrator}"
    if not 1 <= args.max_order <= highest:
        return f"{args.integrator} takes orders 1 to {highest}"
    return None


def _refuse_tolerance(args):
    return f"{args.integrator} has fixed steps: give --step" if _fixed_step(args) else None


def _refuse_step(args):
    return None if _fixed_step(args) else f"{args.integrator} is adaptive: give --rtol/--atol"


def _refuse_jit(args):
    from arecibo_casadi.simulate.integrators import INTEGRATORS

    # the registry says which backends compile (Backend.jit), so a new compiled integrator needs no edit here
    compiled = [name for name, b in INTEGRATORS.items() if b.jit]
    if args.integrator not in compiled:
        return f"only {', '.join(compiled)} are compiled, not {args.integrator}"
    from arecibo_casadi.infra.jit import compiler

    if compiler() is None:
        return "no C compiler (gcc on the PATH, or $CC) on this machine"
    return None


def _tiedown_mode(args) -> str:
    return args.tiedowns if args.tiedowns is not None else _base_config(args).network.tiedowns


def _refuse_tiedown_tension(args):
    mode = _tiedown_mode(args)
    if mode == "none":
        return "there are no tiedowns: give --tiedowns constant, locked or height"
    if mode == "height":
        return "the 'height' jacks find their own tension"
    return None


def _refuse_expansion(args):
    if args.temperature_change is None:
        return "there is no temperature change: give --temperature-change"
    return None if args.temperature_change else "the temperature change is 0: nothing expands"


def _start_rule(args) -> str | None:
    """The run's start rules (:func:`~arecibo_casadi.simulate.run.check_start`, their one statement) as a reason
    to refuse ``--start``, or None."""
    from arecibo_casadi.simulate.run import check_start

    duration = args.duration if args.duration is not None else math.inf
    try:
        check_start(args.start, 0.0, duration, args.wind_speed or 0.0, args.turbulence_intensity is not None)
    except ConfigError as exc:
        return f"it must be {exc.valid}"
    return None


def _refuse_tiedown_expansion(args):
    why = _refuse_expansion(args)
    if why:
        return why
    mode = _tiedown_mode(args)
    if mode == "locked":
        return None
    return f"only locked tiedowns feel their own length (the tiedowns are '{mode}'): give --tiedowns locked"


def _refuse_tiedown_modulus(args):
    mode = _tiedown_mode(args)
    if mode == "locked":
        return None
    return f"only locked jacks feel the tiedowns' stretch (the tiedowns are '{mode}'): give --tiedowns locked"


def _refuse_jack_set_mass(args):
    mode = _tiedown_mode(args)
    if mode in ("locked", "height"):
        return None
    return (
        f"only locked or height-holding jacks are set at a mass (the tiedowns are '{mode}'): "
        "give --tiedowns locked or height"
    )


def _refuse_height_target(args):
    mode = _tiedown_mode(args)
    return None if mode == "height" else f"only --tiedowns height holds a height (the tiedowns are '{mode}')"


def _refuse_backstays(args):
    if args.keff is not None:
        return "--keff gives the tower stiffness itself (the backstays only set k_eff)"
    if _base_config(args).towers.k_eff_n_per_m is not None:
        return "the configuration gives towers.k_eff_n_per_m itself (the backstays only set k_eff)"
    return None


def _refuse_tower_top_model(args):
    keff = args.keff if args.keff is not None else _base_config(args).towers.k_eff_n_per_m
    if keff is not None and math.isinf(keff):
        return "the towers are rigid (--keff rigid): their tops do not move, under either balance"
    return None


def _refuse_removed_tiedowns(args):
    why = _refuse_tiedown_tension(args)
    if why:
        return why
    from arecibo_casadi.model.geometry import derive

    return None if derive(config_from_args(args)).tiedowns else "every tiedown is removed"


def _refuse_damping_at_rest(args):
    return "an equilibrium is at rest: the element dashpots do nothing there (modal, settle and simulate use it)"


#: flags of the configuration group, refused where they would do nothing (every subcommand that takes them)
CONFIG_REFUSALS = {
    "backstay_cables": _refuse_backstays,
    "tower_top_model": _refuse_tower_top_model,
    "tiedown_tension": _refuse_removed_tiedowns,
    **{name: _refuse_expansion for name in EXPANSION_FLAGS},
    "tiedown_expansion": _refuse_tiedown_expansion,
    "tiedown_modulus": _refuse_tiedown_modulus,
    "jack_set_mass": _refuse_jack_set_mass,
    "height_target": _refuse_height_target,
}

#: subcommand -> {flag dest: function(args) -> reason the flag would do nothing here, or None}
REFUSALS = {
    "equilibrium": {
        "wind_direction": _no_wind,
        "cable_drag_law": _no_wind,
        "cable_damping_law": _refuse_damping_at_rest,
    },
    "settle": {"wind_direction": _no_wind, "cable_drag_law": _no_wind},
    "spectral": {
        "coherence_decay": lambda a: (
            None if a.coherence == "davenport" else "the gusts are fully coherent: give --coherence davenport"
        ),
        "gust_points_per_cable": lambda a: (
            None if a.coherence == "davenport" else "the gusts are fully coherent: give --coherence davenport"
        ),
    },
    "modal": {"wind_direction": _no_wind, "cable_drag_law": _no_wind},
    "simulate": {
        "wind_direction": _no_wind,
        "cable_drag_law": _no_wind,
        "turbulence_intensity": _refuse_turbulence,
        "length_scale": _refuse_turbulence_only,
        "spectrum": _refuse_turbulence_only,
        "seed": _refuse_turbulence_only,
        "harmonics": lambda a: (
            _refuse_turbulence_only(a) or ("a gust series has no harmonics" if a.gust_synthesis == "series" else None)
        ),
        "gust_synthesis": _refuse_turbulence_only,
        "max_frequency": _refuse_turbulence_only,
        "coherence": lambda a: (
            _refuse_turbulence_only(a)
            or ("a failure run's gusts are harmonics: one gust for the structure" if _failure_run(a) else None)
        ),
        "coherence_decay": _refuse_coherence_only,
        "gust_points_per_cable": _refuse_coherence_only,
        "ramp_start": lambda a: _refuse_failure_ramp(a) or _refuse_ramp_start(a) or _refuse_ramp_in_mean_wind(a),
        "ramp_end": lambda a: _refuse_failure_ramp(a) or _refuse_ramp(a) or _refuse_ramp_in_mean_wind(a),
        "no_ramp": lambda a: _refuse_failure_ramp(a) or _no_wind(a) or _refuse_ramp_in_mean_wind(a),
        "start": lambda a: (
            _failure_refuses("start_from")
            if _failure_run(a)
            else _start_rule(a)
            or (
                "a run with --track or --controller starts at its own equilibrium"
                if a.start != "rest" and (a.track or a.controller)
                else None
            )
        ),
        "statistics_from": lambda a: _failure_refuses("statistics_from_s") if _failure_run(a) else None,
        "start_from": lambda a: _failure_refuses("start_from") if _failure_run(a) else None,
        "max_order": _refuse_max_order,
        "rtol": _refuse_tolerance,
        "atol": _refuse_tolerance,
        "step": _refuse_step,
        "jit": _refuse_jit,
        "format": lambda a: (
            "a failure run writes csv only (timeseries.csv, cables.csv)"
            if _failure_run(a)
            else None
            if a.out is not None
            else "it is the format of the files that --out writes: give --out"
        ),
        "track": lambda a: _failure_refuses("track") if _failure_run(a) else None,
        "azimuth_deg": lambda a: "the --track's first waypoint sets it" if a.track else None,
        "zenith_deg": lambda a: "the --track's first waypoint sets it" if a.track else None,
        "carriage_zenith_deg": lambda a: "the --track's first waypoint sets it" if a.track else None,
        "temperature_ramp": lambda a: _failure_refuses("temperature_ramp_k") if _failure_run(a) else None,
        "sensors": lambda a: (
            _failure_refuses("controller")
            if _failure_run(a)
            else None
            if a.controller
            else "the sensors are what a controller reads: give --controller"
        ),
        "controller": lambda a: (
            _failure_refuses("controller")
            if _failure_run(a)
            else None
            if _tiedown_mode(a) == "locked"
            else "the controllers move the jacks of locked tiedowns: give --tiedowns locked"
        ),
        "failure_threshold": lambda a: None if a.cascade else "it is the cascade's: give --cascade",
        "rupture_time": lambda a: (
            None if a.break_cable or a.cascade else "there is no break: give --break-cable or --cascade"
        ),
        "collapse_drop": lambda a: None if _failure_run(a) else "there is no break: give --break-cable or --cascade",
        "failure_jacks": lambda a: (
            "there is no break: give --break-cable or --cascade"
            if not _failure_run(a)
            else "there are no tiedowns: give --tiedowns constant or height"
            if _tiedown_mode(a) == "none"
            else "the tiedowns are locked already"
            if _tiedown_mode(a) == "locked"
            else None
        ),
    },
    "calibrate": {
        "cable_drag_law": lambda a: "a calibration fits the static equilibrium without wind: cable drag does nothing",
        "jack_set_mass": lambda a: "a calibration takes constant tiedowns or none: no jack is locked or holds a height",
        "height_target": lambda a: "a calibration takes constant tiedowns or none: no jack is locked or holds a height",
        "cable_damping_law": _refuse_damping_at_rest,
    },
    "optimise": {
        "cable_drag_law": _no_wind,
        "cable_damping_law": _refuse_damping_at_rest,
        "wind_direction": lambda a: "the optimisation runs over --directions",
        "attach_radius": lambda a: (
            "the attachment radius is what is optimised: bound it with --min-radius/--max-radius"
        ),
    },
}


def _flag(parser: argparse.ArgumentParser, dest: str) -> str:
    for action in parser._actions:
        if action.dest == dest and action.option_strings:
            return long_flag(action)
    return "--" + dest.replace("_", "-")


def long_flag(action: argparse.Action) -> str:
    """The long name of a flag (``--jit`` of ``--jit/--no-jit``)."""
    positive = [o for o in action.option_strings if not o.startswith("--no-")]
    return max(positive or action.option_strings, key=len)


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    """The parser of subcommand ``command`` (its actions hold the flags' defaults), or ``parser`` itself."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and command in action.choices:
            return action.choices[command]
    return parser


def check_flags(args, parser: argparse.ArgumentParser) -> None:
    """Refuse (ConfigError, exit 2) every given flag that would do nothing in this context (:data:`REFUSALS`)."""
    sub = _subparser(parser, args.command)
    for dest, rule in {**CONFIG_REFUSALS, **REFUSALS.get(args.command, {})}.items():
        if _given(args, dest, sub):
            why = rule(args)
            if why:
                flag, value = _flag(sub, dest), getattr(args, dest)
                shown = flag if value is True else "--no-" + flag[2:] if value is False else f"{flag} {value}"
                raise ConfigError(flag, value, why, message=f"{shown} is refused: {why}")


# --------------------------------------------------------------------------- output


def _shown(value) -> str:
    """A value of a plain table: floats to 6 significant digits (issue 38 item 9: the settle printed 16), lists of
    them alike; --json keeps every digit."""
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)) and all(isinstance(v, float) for v in value):
        return "[" + ", ".join(f"{v:.6g}" for v in value) + "]"
    return str(value)


def emit_json(obj) -> None:
    from arecibo_casadi.infra.provenance import dumps

    print(dumps(obj), file=_out())


def print_warnings(warnings: list[str]) -> None:
    for w in warnings:
        print(f"warning: {w}", file=_out())


def _print_equilibrium_table(s: dict) -> None:
    def vec(v, fmt):
        return "[" + ", ".join(format(x, fmt) for x in v) + "]"

    p = s["provenance"]
    rows = [
        ("configuration", f"{s['preset']}, {s['n_elements']} elements per cable (config {p['config_hash']})"),
        ("wind", f"{s['wind_speed_m_s']:g} m/s toward {s['wind_direction_deg']:g} deg"),
        ("centre of mass [m]", vec(s["cm_position_m"], ".6f")),
        ("depth below tower tops [m]", f"{s['depth_below_tower_tops_m']:.4f}"),
        ("Euler angles phi, theta, psi [rad]", vec(s["euler_rad"], ".3e")),
        ("tilt [rad]", f"{s['tilt_rad']:.4e}"),
        ("error in focal plane [m]", f"{s['error_in_fp_m']:.4e}"),
        ("error out of focal plane [m]", f"{s['error_out_fp_m']:.4e}"),
        ("tower-top deflection T1..T3 [m]", vec(s["tower_top_deflection_m"], ".5f")),
        ("dome azimuth, zenith [deg]", f"{s['azimuth_deg']:g}, {s['zenith_deg']:g}"),
        ("feed position [m]", vec(s["feed_position_m"], ".4f")),
        ("focus error [mm] (+ too high)", f"{1e3 * s['focus_error_m']:.2f}"),
        ("pointing error [arcsec]", f"{s['pointing_error_arcsec']:.2f}"),
    ]
    if len(s["tower_top_tension_n"]) == 3:  # one chain per tower: the thesis's rows
        rows += [
            ("first-element tension T1..T3 [N]", vec(s["first_element_tension_n"], ".4e")),
            ("tower-top force T1..T3 [N]", vec(s["tower_top_tension_n"], ".4e")),
            ("per real cable at the top T1..T3 [N]", vec(s["tension_per_cable_n"], ".4e")),
            ("utilisation T1..T3 (of breaking)", vec(s["utilisation"], ".4f")),
        ]
    worst = s["max_utilisation"]
    rows += [("max utilisation", f"{worst['utilisation']:.4f} ({worst['cable']})")]
    if s.get("jack_tension_n") is not None:
        locked = s.get("provenance", {}).get("config", {}).get("network", {}).get("tiedowns") == "locked"
        rows += [("jack tension per tiedown, as set [N]", f"{s['jack_tension_n']:.5e}")]
        if s.get("jack_set_mass_kg") is not None:
            rows += [("jacks set at platform mass [kg]", f"{s['jack_set_mass_kg']:.6g}")]
        if s.get("jack_load_n") is not None and locked:
            loads = ", ".join(f"{x:.5e}" for x in s["jack_load_n"])
            rows += [("tension at the jacks, per tiedown T1..T3 [N]", f"[{loads}]")]
    if s.get("height_target_z_m") is not None:
        rows += [("height the jacks hold (CM z) [m]", f"{s['height_target_z_m']:.4f}")]
    rows += [
        ("k_eff [N/m]", "rigid" if s["k_eff_n_per_m"] >= 1e19 else f"{s['k_eff_n_per_m']:.4e}"),
        ("residual (max, scaled)", f"{s['residual_norm']:.2e}"),
        ("iterations", f"{s['iterations']} ({s['method']})"),
        ("solve time [s]", f"{s['solve_time_s']:.4f}"),
    ]
    if p["overrides"]:
        rows.insert(1, ("changed from the preset", ", ".join(f"{k}={v}" for k, v in p["overrides"].items())))
    width = max(len(r[0]) for r in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}", file=_out())
    _print_cable_table(s["cables"])
    print_warnings(s["warnings"])


def _print_cable_table(groups: list[dict]) -> None:
    """Every cable group: force per real cable at its tower top (tiedowns at the platform) and utilisation."""
    print(file=_out())
    print("cables (T1 = T12 on +X, T2 = T8 at 120 deg, T3 = T4 at 240 deg; docs/model.md N9)", file=_out())
    head = f"  {'cable':<12} {'count':>5}  {'per real cable [N]':>18}  {'breaking [N]':>12}  {'utilisation':>11}"
    print(head + "  record", file=_out())
    for g in groups:
        print(
            f"  {g['cable']:<12} {g['count']:>5}  {g['tension_per_real_cable_n']:>18.5e}  "
            f"{g['breaking_strength_n']:>12.5e}  {g['utilisation']:>11.4f}  {g.get('record_name', '')}",
            file=_out(),
        )


def cmd_equilibrium(args) -> int:
    from arecibo_casadi.equilibrium import solve_equilibrium

    config = config_from_args(args)
    eq = solve_equilibrium(config, _wind(args))
    s = eq.summary()
    if args.json:
        emit_json(s)
    else:
        _print_equilibrium_table(s)
    return 0


def _estimate_run(args, config, wind) -> None:
    """The size check of a time run (plain or failure) before anything is built."""
    from arecibo_casadi.simulate import budget

    # the gusts as the run will make them: "auto" decided for its duration (a series has no harmonics)
    harmonics = wind.resolved(args.duration).n_harmonics
    compiled = bool(getattr(args, "jit", None))
    if getattr(args, "jit", None) is None and args.integrator == "radau5-adaptive":
        from arecibo_casadi.infra.jit import compiler

        compiled = compiler() is not None  # the default: compiled where a C compiler is
    estimate = budget.simulation(
        config,
        args.duration,
        args.output_step,
        args.integrator,
        wind.turbulence is not None,
        harmonics,
        compiled,
        gusts=wind.resolved(args.duration).placed(config).turbulence,
    )
    _estimate(estimate, args.force, "shorten --duration or raise --output-step")


def _estimate(estimate, force: bool, hint: str) -> None:
    from arecibo_casadi.simulate import budget

    budget.check(estimate, force, hint)
    if estimate.time_s > 10:
        print(f"arecibo: {estimate.describe()} (estimated)", file=sys.stderr)


def cmd_settle(args) -> int:
    from arecibo_casadi.simulate import budget
    from arecibo_casadi.simulate.settle import check_times, settle

    config = config_from_args(args)
    check_times(args.duration, args.output_step)  # before the estimate, which would print first
    _estimate(
        budget.settle(config, args.duration, args.output_step),
        args.force,
        "shorten --duration or raise --output-step",
    )
    res = settle(
        config,
        duration_s=args.duration,
        extra_damping_per_s=args.extra_damping,
        wind=_wind(args),
        output_step_s=args.output_step,
        progress=True,
    )
    s = res.summary()
    if args.json:
        emit_json(s)
    else:
        for k, v in s.items():
            if k not in ("provenance", "warnings"):
                print(f"{k:<32} {_shown(v)}", file=_out())
        print(f"{'config':<32} {config.name} ({s['provenance']['config_hash']})", file=_out())
        print_warnings(s["warnings"])
    return 0


MODE_COLUMNS = [
    ("mode", "{:d}", "mode"),
    ("label", "{}", "label"),
    ("frequency_hz", "{:.5f}", "f [Hz]"),
    ("period_s", "{:.4f}", "period [s]"),
    ("damping_ratio", "{:.2e}", "zeta"),
    ("ke_platform_translation", "{:.3f}", "KE transl"),
    ("ke_platform_rotation", "{:.3f}", "KE rot"),
    ("ke_cables", "{:.3f}", "KE cables"),
    ("ke_cables_lateral", "{:.3f}", "(lateral)"),
    ("pe_towers", "{:.3f}", "PE towers"),
    ("pe_cables_axial", "{:.3f}", "PE axial"),
    ("pe_geometric_and_gravity", "{:.3f}", "PE rest"),
    ("feed_per_platform", "{:.3f}", "feed/plat"),
    ("feed_focus_share", "{:.3f}", "feed focus"),
]

#: printed under the mode table: what the energy shares add up to
MODE_SHARES_NOTE = (
    "energy shares of each mode: KE transl + KE rot + KE cables = 1 ((lateral): the part of KE cables across each "
    "cable's vertical plane); PE towers + PE axial + PE rest = 1 (rest: geometric stiffness and gravity, may be < 0); "
    "feed/plat: the feed's motion per unit of the largest attachment-point motion, feed focus: its share along the "
    "beam (nan: the feed does not move)"
)


def _print_mode_table(table) -> None:
    cells = [[h for _, _, h in MODE_COLUMNS]]
    for _, r in table.iterrows():
        cells.append([fmt.format(r[c]) for c, fmt, _ in MODE_COLUMNS])
    widths = [max(len(row[i]) for row in cells) for i in range(len(MODE_COLUMNS))]
    for row in cells:
        print(
            "  ".join(c.ljust(w) if i == 1 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True))),
            file=_out(),
        )
    print(MODE_SHARES_NOTE, file=_out())


def cmd_modal(args) -> int:
    from arecibo_casadi.modal import modal_analysis
    from arecibo_casadi.report.folders import ensure_writable_dir
    from arecibo_casadi.simulate import budget

    if args.modes < 1:
        raise ConfigError("--modes", args.modes, "an integer >= 1")
    config = config_from_args(args)
    out = ensure_writable_dir("--out", args.out) if args.out is not None else None
    estimate = budget.modal(config)
    _estimate(estimate, args.force, "lower --elements")
    fallback = False
    modal = modal_analysis(config, _wind(args), damped=not args.undamped, progress=estimate.time_s > 10)
    table = modal.table.head(args.modes)
    if args.modes > len(modal.table):  # issue 38 item 9: said, not quietly cut
        print(
            f"arecibo: note: --modes {args.modes} asks for more modes than the model has: all {len(modal.table)} shown",
            file=sys.stderr,
        )
    if out is not None:
        from arecibo_casadi.report.folders import file_done
        from arecibo_casadi.report.plotting import plot_mode_shapes

        out, fallback = _save_or_fallback(
            out,
            "modal",
            lambda d: (
                modal.table.to_csv(d / "modes.csv", index=False),
                file_done(d / "modes.csv"),
                plot_mode_shapes(modal, list(range(min(args.modes, 6))), d / "mode_shapes.png"),
            ),
        )
    if args.json:
        emit_json(modal.summary(args.modes))
    else:
        print(
            f"{config.name}, {config.n_elements} elements per cable, wind {args.wind_speed:g} m/s; "
            f"{len(modal.table)} modes, stiffness ratio {modal.stiffness_ratio:.3g}, "
            f"largest |lambda| {modal.max_eigenvalue_magnitude:.4g} 1/s, K asymmetry {modal.stiffness_asymmetry:.2e}",
            file=_out(),
        )
        _print_mode_table(table)
    return EXIT_OUTPUT_FALLBACK if fallback else 0


def cmd_spectral(args) -> int:
    from arecibo_casadi.model.wind import coherence_text
    from arecibo_casadi.report.folders import ensure_writable_dir
    from arecibo_casadi.simulate.request import RunRequest
    from arecibo_casadi.spectral import spectral_response

    config = config_from_args(args)
    # the gusts as a run's request builds them from the same flags (names, defaults and refusals of simulate's)
    turbulence = RunRequest.from_args(args).wind_field().turbulence
    step = args.output_step
    if not (math.isfinite(step) and 0 < step <= args.duration):
        raise ConfigError("--output-step", step, f"a sampling step in (0, --duration = {args.duration:g}] s")
    out = ensure_writable_dir("--out", args.out) if args.out is not None else None
    wind = _wind(args)
    res = spectral_response(config, wind, turbulence, duration_s=args.duration, extra_damping_per_s=args.extra_damping)
    st = res.extremes(step)
    metrics = res.metrics(step)
    fallback = False
    if out is not None:
        out, fallback = _save_or_fallback(out, "spectral", lambda d: res.save(d, step, metrics=metrics))
    if args.json:
        emit_json(res.summary(step, stats=st, metrics=metrics))
    else:
        print(
            f"{config.name}, {config.n_elements} elements per cable, {wind.speed_m_s:g} m/s toward "
            f"{wind.direction_deg:g} deg, {turbulence.spectrum} gusts of intensity {turbulence.intensity:g} up to "
            f"{turbulence.max_frequency_hz:g} Hz, {coherence_text(res.turbulence)}; {len(res.frequencies_hz)} "
            f"frequencies, {res.solve_time_s:.3f} s",
            file=_out(),
        )
        width = max(len(n) for n in st.index)
        print(
            f"{'output':<{width}}  {'mean':>13}  {'rms':>11}  {'nu, Hz':>8}  {'g':>5}  {'Davenport max':>13}  "
            f"{'synthesis max':>13}  {'use':>9}",
            file=_out(),
        )
        for name, row in st.iterrows():
            print(
                f"{name:<{width}}  {row['mean']:>13.6g}  {row['rms']:>11.4e}  {row.upcrossing_rate_hz:>8.4f}  "
                f"{row.peak_factor:>5.2f}  {row.expected_max:>13.6g}  {row.synthesised_max:>13.6g}  "
                f"{row.extreme_method:>9}",
                file=_out(),
            )
        print(
            f"expected maxima over {args.duration:g} s of a linear, Gaussian response: Davenport's mean + g rms (g "
            "from the spectral moments, independent up-crossings) and a Gaussian synthesis of each output's own "
            f"spectrum sampled every {step:g} s (keeps a narrow band's clumped peaks); 'use' names the one used: the "
            "synthesis's, Davenport's being 16-24 % high even where Vanmarcke's clump fraction calls its up-crossings "
            "independent (docs/model.md N44)",
            file=_out(),
        )
        width = max(len(n) for n in metrics.index)
        print("\nthe run's metrics (as `arecibo simulate` names them; docs/model.md N48):", file=_out())
        print(
            f"{'metric':<{width}}  {'mean':>13}  {'rms':>11}  {'expected max':>13}  {'max from':>9}  treatment",
            file=_out(),
        )
        for name, row in metrics.iterrows():
            print(
                f"{name:<{width}}  {row['mean']:>13.6g}  {row['rms']:>11.4e}  {row.expected_max:>13.6g}  "
                f"{row.max_method:>9}  {row.treatment}",
                file=_out(),
            )
        print_warnings(res.warnings)
    return EXIT_OUTPUT_FALLBACK if fallback else 0


def _save_or_fallback(folder, what: str, save) -> tuple[Path, bool]:
    """Run ``save(folder)`` inside a :class:`~arecibo_casadi.report.folders.RunFolder` (stale files of an earlier run
    removed, what was written printed on stderr, a Ctrl-C naming the complete files); if the folder fails after
    all, save into a fresh temporary folder and say so.

    Returns (the folder the results are in, whether it is the fallback): a finished run is never lost.
    """
    from arecibo_casadi.infra.interrupt import set_phase
    from arecibo_casadi.report.folders import RunFolder, fallback_dir

    set_phase(f"writing {folder}")
    try:
        with RunFolder(folder, what):
            save(Path(folder))
        return Path(folder), False
    except OSError as exc:
        other = fallback_dir(what)
        with RunFolder(other, what, quiet=True) as written:
            save(other)
        print(
            f"arecibo: could not write {folder} ({exc}); the results ({len(written.written)} files) are in {other}",
            file=sys.stderr,
        )
        return other, True


def wind_field_from_args(args):
    """The wind of a time-domain run: mean, ramp (thesis: 0.1 s to 1.1 s) and optional turbulence, as the run
    request of the flags says it (one rule for the flags, a run file and the API: simulate.request)."""
    from arecibo_casadi.simulate.request import RunRequest

    return RunRequest.from_args(args).wind_field()


def _print_indicators(summary: dict) -> None:
    ind = summary["indicators"]
    width = max(len(k) for k in ind)
    print(f"{'metric':<{width}}  {'avg':>12}  {'rms (std)':>12}  {'peak':>12}", file=_out())
    for name, v in ind.items():
        print(f"{name:<{width}}  {v['avg']:>12.5e}  {v['rms']:>12.5e}  {v['peak']:>12.5e}", file=_out())
    print(
        "rms (std): the standard deviation about avg (eq. 6.9), as the thesis defines it; peak: signed (eq. 6.10)",
        file=_out(),
    )
    moves = summary.get("jack_moves")
    if moves is not None:
        kind = summary["operation"]["controller"]["kind"]
        said = (
            f"jacks ({kind}): set up to {moves['set_up_stroke_m'] * 1e3:.3g} mm before the run, "
            f"{moves['n_moves']} move(s) in {moves['n_decisions']} decisions, strokes commanded "
            f"{moves['stroke_commanded_m'] * 1e3:.3g} mm in all, largest stroke {moves['largest_stroke_m'] * 1e3:.3g} "
            f"mm of the {moves['travel_m'] * 1e3:.4g} mm travel, {moves['decisions_at_travel_limit']} decision(s) at "
            "the travel limit"
        )
        if moves["n_moves"] == 0:
            said += ": the jacks never moved (the run equals one with them locked)"
        print(said, file=_out())
    s = summary["solver"]
    print(file=_out())
    print(
        f"{s['integrator']}: {s['n_steps']} steps, {s['n_rhs_evals']} RHS and {s['n_jac_evals']} Jacobian evaluations, "
        f"{s['n_error_test_failures']} error-test and {s['n_nonlinear_failures']} nonlinear failures; "
        f"wall {s['wall_time_s']:.3f} s ({s['realtime_ratio']:.3g} x real time), build {s['build_time_s']:.2f} s",
        file=_out(),
    )
    print_warnings(summary["warnings"])


def _refuse_ramp_in_mean_wind(args):
    if getattr(args, "start", None) in ("mean_wind", "stationary"):
        return f"a run from the mean wind (--start {args.start}) is at full wind from t = 0: there is no ramp"
    if getattr(args, "start_from", None):
        return "a run continued from a saved run (--start-from) is in its wind already: there is no ramp"
    return None


def _failure_refuses(attr: str) -> str:
    """Why a failure run refuses a run option (the request's own statement, read where a flag is refused)."""
    from arecibo_casadi.simulate.request import FAILURE_REFUSES

    return FAILURE_REFUSES[attr]


def _failure_run(args) -> bool:
    return bool(args.break_cable) or bool(args.socket_slip) or args.cascade


def cmd_failure(args) -> int:
    """``arecibo simulate`` with --break-cable or --cascade: a failure run (:mod:`arecibo_casadi.simulate.failure`)."""
    from arecibo_casadi.report.folders import ensure_writable_dir
    from arecibo_casadi.simulate.request import RunRequest

    config = config_from_args(args)
    # the flags as one request (events included): its keywords are simulate_failure's, stated once
    request = RunRequest.from_args(args)
    request.check_events()
    request.failure_keywords()  # the breaks, slips and threshold parsed (refused) before a folder is made
    out = ensure_writable_dir("--out", args.out) if args.out is not None else None
    _estimate_run(args, config, request.failure_wind_field())
    run = request.run(config)
    summary = run.summary()
    fallback = False
    if out is not None:

        def write(d):
            from arecibo_casadi.infra.provenance import dumps
            from arecibo_casadi.report.folders import file_done

            run.frame.to_csv(d / "timeseries.csv", index=False)
            file_done(d / "timeseries.csv")
            run.groups.to_csv(d / "cables.csv", index=False)
            file_done(d / "cables.csv")
            (d / "summary.json").write_text(dumps(summary))
            file_done(d / "summary.json")

        out, fallback = _save_or_fallback(out, "simulate", write)
    if args.json:
        emit_json(summary)
    else:
        _print_failure_run(config, run, summary)
        print_warnings(summary["warnings"])
    return EXIT_OUTPUT_FALLBACK if fallback else 0


def _print_failure_run(config, run, summary: dict) -> None:
    """The failure run's text report: its events, the platform's drop and tilt, the cable groups' forces."""
    print(f"{config.name}: {run.message} (config {summary['provenance']['config_hash']})", file=_out())
    for e in run.events:
        why = "" if e["utilisation"] is None else f" at utilisation {e['utilisation']:.3f}"
        if e.get("left") is not None:
            why += f"; {e['left']} of {e['of']} left"
        verb = "slips out of its socket" if e["cause"] == "socket slip" else f"breaks ({e['cause']}{why})"
        # the name the user gave first, the model's beside it (issue 38 item 7)
        name = f"{e['given']} ({e['cable']})" if e.get("given") else e["cable"]
        print(f"  t = {e['time_s']:8.3f} s  {name} {verb}", file=_out())
    print(
        f"platform drop peak {summary['platform_drop_peak_m']:.4g} m, tilt peak {summary['tilt_peak_rad']:.4g} rad",
        file=_out(),
    )
    print(file=_out())
    print(
        f"  {'cable':<10} {'left':>4} {'before [N]':>12} {'peak [N]':>12} {'after [N]':>12} {'util peak':>9} "
        f"{'at [s]':>8} {'amplif.':>8}",
        file=_out(),
    )
    collapsed = run.status == "collapse"
    for _, g in run.groups.iterrows():
        # a word where a number is not there (issue 38 item 7): no static state after a collapse; no
        # amplification where the static force does not change
        gone = "collapsed" if collapsed else "none"
        after = f"{g.static_after_n:>12.5e}" if math.isfinite(g.static_after_n) else f"{gone:>12}"
        amp = g.dynamic_amplification
        amp = f"{amp:>8.3f}" if math.isfinite(amp) else f"{gone if collapsed else 'no chg.':>8}"
        print(
            f"  {g.cable:<10} {g.count_left:>4} {g.static_before_n:>12.5e} "
            f"{g.tension_per_real_cable_peak_n:>12.5e} {after} {g.utilisation_peak:>9.4f} "
            f"{g.utilisation_peak_time_s:>8.2f} {amp}",
            file=_out(),
        )
    shown = set(run.groups.cable) if len(run.groups) else set()
    from arecibo_casadi.model.loads import group_index

    for g in group_index(config):
        if g["kind"] != "tiedown" and g["cable"] not in shown:
            print(f"  {g['cable']:<10} {0:>4}  (no cable left: every one of its {g['count']} broke)", file=_out())
    print(
        "forces per real cable at the tower top; before/after: the static equilibria before the first break and "
        "after the last; amplif.: (extreme after the first break - before) / (after - before), the dynamic "
        "amplification of the static change ('no chg.' where the static force does not change; 'collapsed' where "
        "no static state is left)",
        file=_out(),
    )


def _save_run(args) -> None:
    """``--save-run FILE``: the run request of the flags given (a failure run's events included), written before the
    run."""
    from arecibo_casadi.simulate.request import RunRequest

    path = Path(args.save_run)
    if path.is_dir() or not path.parent.is_dir():
        raise ConfigError("--save-run", args.save_run, "a file in an existing folder")
    RunRequest.from_args(args).write(path)
    print(f"run request written to {path}", file=sys.stderr)


def cmd_simulate(args) -> int:
    from arecibo_casadi.model.wind import coherence_text
    from arecibo_casadi.report.folders import ensure_writable_dir
    from arecibo_casadi.simulate import simulate

    if args.save_run is not None:
        _save_run(args)
    if _failure_run(args):
        return cmd_failure(args)
    config = config_from_args(args)
    wind = wind_field_from_args(args)
    out = ensure_writable_dir("--out", args.out) if args.out is not None else None
    _estimate_run(args, config, wind)
    from arecibo_casadi.simulate.request import RunRequest

    # the flags as one request: its keywords are simulate's (RunRequest.simulate_keywords, stated once)
    request = RunRequest.from_args(args)
    sim = simulate(config, wind, args.duration, progress=True, **request.simulate_keywords(config))
    summary = sim.summary()
    fallback = False
    if out is not None:
        out, fallback = _save_or_fallback(out, "simulate", lambda d: (sim.save(d, args.format or "csv"), sim.plot(d)))
    if args.json:
        emit_json(summary)
    else:
        w = sim.wind.mean
        print(
            f"{config.name}, {config.n_elements} elements per cable, {w.speed_m_s:g} m/s toward {w.direction_deg:g} deg"
            + (
                ""
                if sim.wind.turbulence is None
                else ", turbulent"
                + (f" ({coherence_text(sim.wind.turbulence)})" if sim.wind.turbulence.coherent else "")
            )
            + f", {args.duration:g} s (config {summary['provenance']['config_hash']})",
            file=_out(),
        )
        _print_indicators(summary)
    return EXIT_OUTPUT_FALLBACK if fallback else 0


def _directions(text: str) -> tuple[float, ...]:
    parts = [d.strip() for d in text.split(",")]
    if any(not d for d in parts):
        raise argparse.ArgumentTypeError(
            f"--directions takes degrees separated by commas, with no empty entry: {text!r}"
        )
    try:
        values = tuple(float(d) for d in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--directions takes degrees separated by commas, not {text!r}") from None
    if len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"--directions lists a direction twice: {text!r}")
    return values


def cmd_optimise(args) -> int:
    from arecibo_casadi.optimise import AttachmentProblem, optimise_attachment

    config = config_from_args(args)
    problem = AttachmentProblem(
        wind_speed_m_s=args.wind_speed,
        directions_deg=args.directions,
        weight_tilt=args.weight_tilt,
        safety_factor=args.safety_factor,
        aggregate=args.aggregate,
        radius_bounds_m=(args.min_radius, args.max_radius),
    )
    opt = optimise_attachment(config, problem)
    s = opt.summary()
    allowed = config.cables.breaking_strength_n / problem.safety_factor
    if args.json:
        emit_json(s)
    else:
        rows = [
            ("configuration", f"{config.name} (config {s['provenance']['config_hash']})"),
            ("attachment radius [m]", f"{s['attach_radius_m']:.4f}"),
            (
                "objective (each term 1 at 38.01 m)",
                f"{s['objective']:.6f} ({problem.aggregate} over {list(problem.directions_deg)} deg)",
            ),
            ("error in focal plane [m]", f"{s['error_in_fp_m']:.5e}"),
            ("tilt [rad]", f"{s['tilt_rad']:.5e}"),
            (
                "max tension per cable [N]",
                f"{s['max_tension_per_cable_n']:.5e} (allowed {allowed:.5e})",
            ),
            ("max tower-top motion [m]", f"{s['max_tower_deflection_m']:.3e} (limit 0.0508)"),
            ("IPOPT", f"{s['status']}, {s['iterations']} iterations, {s['solve_time_s']:.3f} s"),
        ]
        width = max(len(k) for k, _ in rows)
        for k, v in rows:
            print(f"{k:<{width}}  {v}", file=_out())
        print_warnings(s["warnings"])
    return 0


def cmd_calibrate(args) -> int:
    from arecibo_casadi.calibrate import calibrate, calibration_method, check_calibration, read_observations
    from arecibo_casadi.report.folders import ensure_writable_dir

    fields, observations, rest = read_observations(args.observations)
    if args.preset is None and args.config is None:
        if "config" in rest:
            args.config = str((Path(args.observations).parent / str(rest["config"])).resolve())
        elif "preset" in rest:
            if rest["preset"] not in PRESETS:
                raise ConfigError("preset", rest["preset"], "one of " + ", ".join(sorted(PRESETS)))
            args.preset = rest["preset"]
    config = config_from_args(args)
    check_calibration(config, fields, observations)
    out = ensure_writable_dir("--out", args.out) if args.out is not None else None
    # said before the fit, which takes tens of seconds (issue 38 item 9: the calibration printed nothing for 30 s)
    print(
        f"arecibo: calibrating {len(fields)} field(s) ({', '.join(f.name for f in fields)}) to "
        f"{len(observations)} observation(s) on {config.name} ("
        + (
            "IPOPT, the equilibrium equations as constraints"
            if (method := calibration_method(config, fields, observations)) == "ipopt"
            else method
        )
        + ")",
        file=sys.stderr,
    )
    cal = calibrate(config, fields, observations)
    written = cal.save(out) if out is not None else []
    if args.json:
        emit_json(cal.summary())
        return 0
    print(
        f"{config.name}: {len(fields)} fields fitted to {len(observations)} observations by "
        f"{'IPOPT' if cal.extras['method'] == 'ipopt' else cal.extras['method']} "
        f"({cal.status}, {cal.iterations} {'iterations' if cal.extras['method'] == 'ipopt' else 'evaluations'}, "
        f"{cal.solve_time_s:.2f} s); chi^2 {cal.chi_square:.4g} "
        f"with {cal.degrees_of_freedom} degrees of freedom",
        file=_out(),
    )
    ff = cal.fields_frame()
    width = max(len(n) for n in ff["field"])
    print(f"{'field':<{width}}  {'start':>13}  {'fitted':>13}  {'std error':>11}", file=_out())
    for row in ff.itertuples():
        print(
            f"{row.field:<{width}}  {row.start:>13.6g}  {row.fitted:>13.8g}  {row.standard_error:>11.3e}", file=_out()
        )
    of = cal.observations_frame()
    width = max(len(n) for n in of["observation"])
    print(f"{'observation':<{width}}  {'value':>12}  {'+-':>9}  {'fitted':>12}  {'sigmas':>7}  source", file=_out())
    for row in of.itertuples():
        print(
            f"{row.observation:<{width}}  {row.value:>12.6g}  {row.uncertainty:>9.3g}  {row.fitted:>12.6g}  "
            f"{row.residual_sigma:>7.3f}  {row.source}",
            file=_out(),
        )
    print(
        "fitted = the programme's; every observation recomputed from the fitted configuration by the rootfinder "
        f"agrees to {cal.extras['max_gap_to_rootfinder_sigma']:.1e} of its uncertainty",
        file=_out(),
    )
    print_warnings(cal.warnings)
    for path in written:
        print(f"wrote {path}", file=_out())
    return 0


#: the options only the sweep studies take, and whether each takes a value
SWEEP_OPTIONS = {
    "--workers": True,
    "--scheduler": True,
    "--scheduler-timeout": True,
    "--cache-dir": True,
    "--keep-going": False,
}


def _without_sweep_options(argv: list[str]) -> list[str]:
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        name = a.split("=", 1)[0]
        if name in SWEEP_OPTIONS:
            skip = SWEEP_OPTIONS[name] and "=" not in a
            continue
        out.append(a)
    return out


def cmd_study(args) -> int:
    from arecibo_casadi.studies import ALL, STUDIES, SWEEP_STUDIES, run_study

    if args.name == "status":
        return _study_status(args.rest)
    if args.name == "list":
        if args.rest:
            raise ConfigError(
                " ".join(args.rest),
                " ".join(args.rest),
                "left out: `study list` takes no options",
                message=f"{' '.join(args.rest)} is refused: `arecibo study list` takes no options",
            )
        width = max(len(n) for n in STUDIES)
        for name, (_, description) in STUDIES.items():
            print(f"{name:<{width}}  {description}", file=_out())
        print(f"{'all':<{width}}  " + ", ".join(ALL), file=_out())
        return 0
    names = list(ALL) if args.name == "all" else [args.name]
    for name in names:
        if name not in STUDIES:
            raise ConfigError("study", name, "one of list, all, " + ", ".join(STUDIES))
    rest = list(args.rest)
    if args.name == "all" and any(a in ("-h", "--help") for a in rest):
        print(
            "arecibo study all [--quick] [--out DIR] [--workers N] [--scheduler ADDRESS] [--cache-dir DIR] "
            "[--keep-going]: the sweep options reach the sweep studies only",
            file=_out(),
        )
        return 0
    worst = 0
    for name in names:
        # `study all`: the sweep engine's options go to the studies that sweep, the common ones to every study
        args_for = rest if args.name != "all" or name in SWEEP_STUDIES else _without_sweep_options(rest)
        code = run_study(name, args_for)
        if code and code != 7:
            return code
        worst = max(worst, code)
    return worst


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (usage is in --help), exit 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _study_status(rest: list[str]) -> int:
    """`arecibo study status [--out DIR]`: which reports in DIR (default docs/results) the current code made."""
    from arecibo_casadi.infra.provenance import code_fingerprint
    from arecibo_casadi.report.folders import study_status
    from arecibo_casadi.studies import COMMITTED_OUT, STUDIES

    ap = _Parser(prog="arecibo study status", description=_study_status.__doc__)
    ap.add_argument("--out", type=Path, default=COMMITTED_OUT, metavar="DIR", help="report folder")
    given = ap.parse_args(rest).out
    folder = given
    if "--out" in rest or any(w.startswith("--out=") for w in rest):  # a folder the user names must be there
        from arecibo_casadi.infra.paths import existing_folder

        existing_folder("--out", given, "report folder")
    if not folder.is_dir() or not any(folder.glob(".*.manifest.json")) and not any(folder.glob("*.md")):
        where = "does not exist" if not folder.is_dir() else "holds no reports (no manifest, no .md file)"
        print(
            f"no reports in {folder}: it {where}; run from the repository root, or give --out DIR "
            "(a folder a study wrote into)",
            file=_out(),
        )
        return 0
    rows = study_status(folder, STUDIES)
    print(f"reports in {folder}, current code {code_fingerprint()}:", file=_out())
    width = max(len(r["study"]) for r in rows)
    for r in rows:
        detail = f"code {r['code']}, {r['finished']}" if r["code"] else ""
        if r["missing"]:
            detail += f"; missing {r['missing']}"
        print(f"  {r['study']:<{width}}  {r['status']:<20} {detail}", file=_out())
    return 0


def cmd_config(args) -> int:
    """``arecibo config show``: the fully resolved configuration, every field (units in the names)."""
    from arecibo_casadi.config.files import to_toml

    config = config_from_args(args)
    if args.derived:
        return _show_derived(config, args.format)
    if args.format == "json":
        emit_json(config.to_dict())
    else:
        print(to_toml(config), end="", file=_out())
    return 0


def _show_derived(config: AreciboConfig, fmt: str) -> int:
    """``arecibo config show --derived``: every derived number (chains, towers, tiedowns), SI units in the names."""
    from arecibo_casadi.equilibrium import locked_tiedown_lengths
    from arecibo_casadi.model.geometry import derive, derived_numbers

    lengths = None
    if config.network.tiedowns == "locked" and derive(config).tiedowns:
        lengths = locked_tiedown_lengths(config)
    numbers = derived_numbers(config, lengths)
    if fmt == "json":
        emit_json(numbers)
        return 0
    print(
        f"# derived numbers of {numbers['configuration']} ({numbers['n_elements']} elements per cable), SI units",
        file=_out(),
    )
    print(f"thermal_strain = {numbers['thermal_strain']:.6g}", file=_out())
    print(f"platform_inertia_kg_m2 = {numbers['platform_inertia_kg_m2']}", file=_out())
    for section in ("chains", "towers", "tiedowns"):
        for row in numbers[section]:
            print(f"\n[[{section}]]", file=_out())
            for key, value in row.items():
                shown = (
                    f'"{value}"'
                    if isinstance(value, str)
                    else (
                        "[" + ", ".join(f"{v:.8g}" for v in value) + "]" if isinstance(value, list) else f"{value:.10g}"
                    )
                )
                print(f"{key} = {shown}", file=_out())
    return 0


def cmd_sweep(args) -> int:
    """``arecibo sweep CASES.csv --out results.parquet``: a case table run by the sweep engine."""
    import pandas as pd

    from arecibo_casadi.infra.paths import readable_file
    from arecibo_casadi.report.folders import ensure_writable_dir
    from arecibo_casadi.sweep import preset_where_missing, run_sweep

    cases_path = readable_file("CASES", args.cases, "CSV file of cases (one row per case)")
    if not str(args.out).strip():
        raise ConfigError("--out", args.out, "a .csv or .parquet file (it is empty)")
    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise ConfigError("--out", str(out), "a .csv or .parquet file")
    ensure_writable_dir("--out", out.parent if str(out.parent) else ".")
    try:
        text = cases_path.read_text()  # read once: the shape check and pandas see the same bytes
        # only an empty cell is missing (the preset's value): a literal 'nan' or 'NA' is refused, not taken as one
        cases = pd.read_csv(io.StringIO(text), keep_default_na=False, na_values=[""])
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError("CASES", str(cases_path), f"a readable CSV file ({exc})") from None
    _check_case_table_shape(cases_path, text, cases)
    result = run_sweep(
        preset_where_missing(cases),
        workers=args.workers,
        scheduler=args.scheduler,
        scheduler_timeout_s=args.scheduler_timeout,
        cache_dir=args.cache_dir,
        description=f"sweep {cases_path.name}",
        batch=args.batch,
    )
    if out.suffix.lower() == ".parquet":
        result.to_parquet(out)
    else:
        result.to_csv(out, index=False)
    n_failed = int(result.attrs.get("n_failed", 0))
    print(
        f"arecibo: {len(result)} case(s), {int(result.cached.sum())} from the store, {n_failed} failed: {out}",
        file=sys.stderr,
    )
    return 7 if n_failed and not args.keep_going else 0


def _check_case_table_shape(path: Path, text: str, cases) -> None:
    """A row with more or fewer cells than the header (pandas took a ragged row's first cell as its index, so the
    message named the wrong column), and a header with no rows, are refused naming the line (issue 38 item 5)."""
    import csv

    lines = list(csv.reader(io.StringIO(text, newline="")))
    width = len(lines[0]) if lines else 0
    for number, cells in enumerate(lines[1:], start=2):
        if cells and len(cells) != width:
            raise ConfigError(
                "CASES",
                str(path),
                f"rows of the header's {width} cells",
                message=f"CASES {path}: line {number} has {len(cells)} cells where the header has {width}",
            )
    if len(cases) == 0:
        raise ConfigError("CASES", str(path), "a table with a row per case", message=f"CASES {path}: a header, no case")


def cmd_cache(args) -> int:
    """``arecibo cache list|clear [--store cases|functions|compiled|all]``: the sweeps' cases, the built Functions
    and the compiled libraries (radau5-adaptive kernels, RK4 steps, Radau stage functions)."""
    from arecibo_casadi.infra import fncache
    from arecibo_casadi.sweep import default_cache_dir, is_store, stored_cases

    if args.limit < 0:
        raise ConfigError("--limit", args.limit, "an integer >= 0 (0: every entry)")
    if args.yes and args.action != "clear":
        raise ConfigError("--yes", True, "it confirms `cache clear`", message="--yes is refused: it confirms `clear`")
    stores = []
    if args.store in ("cases", "all"):
        from arecibo_casadi.infra.paths import existing_folder, folder_or_nothing

        cases = Path(args.cache_dir) if args.cache_dir is not None else default_cache_dir()
        if args.cache_dir is not None:  # one the user names must be there; the default is made on first use
            existing_folder("--cache-dir", cases, "case store (a folder)")
        else:
            folder_or_nothing("ARECIBO_CACHE_DIR", cases, "case store folder")
        files = stored_cases(cases)
        if args.cache_dir is not None and cases.exists() and not is_store(cases) and args.action == "clear":
            raise ConfigError(
                "--cache-dir", str(cases), "a case store written by a sweep (it has no .arecibo-case-store marker)"
            )
        stores.append(("case(s)", cases, files, ""))
    if args.store in ("functions", "all"):
        bound = f" (bounded to {fncache.max_bytes() / 1024**2:g} MiB: the least recently used go first)"
        stores.append(("built Function set(s)", fncache.cache_dir(), fncache.entries(), bound))
    if args.store in ("compiled", "all"):
        from arecibo_casadi.infra.jit import compiled_root

        root = compiled_root()
        libs = sorted([*root.glob("radau5-*.so"), *root.glob("fn-*.so")]) if root.is_dir() else []
        stores.append(("compiled kernel(s) and Function(s)", root, libs, ""))
    if args.action == "clear" and not args.yes:
        total = sum(len(files) for _, _, files, _ in stores)
        where = ", ".join(str(w) for _, w, _, _ in stores)
        if not sys.stdin.isatty():
            why = f"cache clear would remove {total} stored file(s) in {where}: give --yes"
            raise ConfigError("--yes", False, "given", message=why)
        answer = input(f"remove {total} stored file(s) in {where}? [y/N] ")
        if answer.strip().lower() not in ("y", "yes"):
            print("arecibo: nothing removed", file=sys.stderr)
            return 0
    for what, where, files, bound in stores:
        if args.action == "list":
            size = sum(f.stat().st_size for f in files)
            print(f"{where}: {len(files)} stored {what}, {size / 1024:.1f} KiB{bound}", file=_out())
            for f in files[: args.limit] if args.limit else files:
                what_it_is = f"  {_case_entry(f)}" if what == "case(s)" else ""
                print(f"  {f.name}  {f.stat().st_size} B  {_age(f)}{what_it_is}", file=_out())
        else:
            for f in files:
                f.unlink(missing_ok=True)
            print(f"{where}: removed {len(files)} stored {what}", file=_out())
    return 0


def _age(path: Path) -> str:
    import time

    hours = (time.time() - path.stat().st_mtime) / 3600.0
    return (
        f"{hours * 60:.0f} min old"
        if hours < 1
        else f"{hours:.1f} h old"
        if hours < 48
        else f"{hours / 24:.0f} days old"
    )


def _case_entry(path: Path) -> str:
    """What a stored case is (issue 38 item 9: `cache list` showed bare hashes, and a truncated entry as a case):
    its preset, changed fields, kind and duration; or why it is no case (a later sweep computes it again)."""
    import json

    try:
        data = json.loads(path.read_text())
        spec, _ = data["spec"], data["result"]
        preset = spec["preset"]
    except (OSError, ValueError, KeyError, TypeError):
        return "NOT A CASE: unreadable, truncated or of another format (a sweep computes it again)"
    kind = f"wind run {spec.get('duration_s', '?'):g} s" if spec.get("dynamic") else "static"
    wind = spec.get("wind_speed_m_s")
    changed = sorted(spec.get("overrides") or {})
    text = f"{preset}, {kind}" + (f", {wind:g} m/s" if isinstance(wind, (int, float)) else "")
    return text + (f", changed: {', '.join(changed)}" if changed else "")


class _NotThisCommand(Exception):
    """Raised by ``add`` in :func:`build_parser` for a subcommand whose flags are not built."""


#: the subcommands' builders, in the order ``arecibo --help`` lists them
def _builders():
    return (
        _parser_equilibrium,
        _parser_settle,
        _parser_modal,
        _parser_spectral,
        _parser_calibrate,
        _parser_simulate,
        _parser_optimise,
        _parser_study,
        _parser_config,
        _parser_sweep,
        _parser_cache,
    )


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The CLI's parser; with ``command``, only that subcommand's flags are built.

    The other subcommands are still listed with their help (``arecibo --help`` and argparse's own errors read the
    same), but their flags are not made: building simulate's imports the integrator registry, which
    ``arecibo equilibrium`` would otherwise pay for (issue 24's whole-process time).
    """
    fmt = HelpFormatter
    parser = _Parser(
        prog="arecibo",
        description="The Arecibo cable-suspended platform, built once as a CasADi graph.",
        epilog=_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from arecibo_casadi import __version__

    parser.add_argument("--version", action="version", version=f"arecibo_casadi {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def add(name, **kw):
        made = sub.add_parser(name, formatter_class=fmt, epilog=_epilog(), **kw)
        if command is not None and name != command:
            raise _NotThisCommand
        return made

    for builder in _builders():
        try:
            builder(add, sub)
        except _NotThisCommand:
            pass
    return parser


def _command_in(argv: list[str]) -> str | None:
    """The subcommand ``argv`` names (its first word that is not a flag), or None."""
    for word in argv:
        if not word.startswith("-"):
            return word
    return None


def _parser_equilibrium(add, sub) -> None:
    p_eq = add("equilibrium", help="static equilibrium (and steady-wind mean response)")
    add_config_arguments(p_eq)
    p_eq.add_argument("--json", action="store_true", help="print one JSON object")
    p_eq.set_defaults(func=cmd_equilibrium)


def _parser_settle(add, sub) -> None:
    p_st = add("settle", help="release from the unstretched configuration and integrate (section 6.6)")
    add_config_arguments(p_st)
    p_st.add_argument("--duration", type=float, default=1500.0, metavar="S", help="simulated time")
    p_st.add_argument("--output-step", type=float, default=1.0, metavar="S", help="sampling step of the history")
    p_st.add_argument(
        "--extra-damping", type=float, default=0.0, metavar="PER_S", help="mass-proportional damping (zero at rest)"
    )
    p_st.add_argument("--force", action="store_true", help="run even above the size limits")
    p_st.add_argument("--json", action="store_true", help="print one JSON object")
    p_st.set_defaults(func=cmd_settle)


def _parser_modal(add, sub) -> None:
    p_mo = add("modal", help="linearised modes at the (steady-wind) equilibrium")
    add_config_arguments(p_mo)
    p_mo.add_argument("--modes", type=int, default=12, metavar="K", help="number of lowest modes to print")
    p_mo.add_argument("--undamped", action="store_true", help="drop the damping matrix")
    p_mo.add_argument("--json", action="store_true", help="print one JSON object")
    p_mo.add_argument("--out", metavar="DIR", help="write modes.csv and mode_shapes.png here")
    p_mo.add_argument("--force", action="store_true", help="run even above the size limits")
    p_mo.set_defaults(func=cmd_modal)


def _parser_spectral(add, sub) -> None:
    p_sp = add(
        "spectral",
        help="frequency-domain response to turbulence at the steady-wind equilibrium: spectra, rms, extremes",
    )
    add_config_arguments(p_sp)
    g = p_sp.add_argument_group("gusts (the spectra of the time-domain runs)")
    g.add_argument(
        "--turbulence-intensity", type=float, default=0.1, metavar="I", help="sigma_u / mean speed (default 0.1)"
    )
    g.add_argument("--length-scale", type=float, metavar="M", help="longitudinal length scale (default 150)")
    g.add_argument("--spectrum", choices=["von_karman", "kaimal"], help="gust spectrum (default von_karman)")
    g.add_argument("--max-frequency", type=float, metavar="HZ", help="highest gust frequency (default 2)")
    _coherence_arguments(g)
    p_sp.add_argument(
        "--duration", type=float, default=600.0, metavar="S", help="duration of the expected extremes (default 600)"
    )
    p_sp.add_argument(
        "--extra-damping", type=float, default=0.0, metavar="PER_S", help="added mass-proportional damping, 1/s"
    )
    p_sp.add_argument(
        "--output-step",
        type=float,
        default=0.1,
        metavar="S",
        help="sampling of the synthesised extremes, as a run's output step (default 0.1, the runs' default)",
    )
    p_sp.add_argument("--json", action="store_true", help="print one JSON object")
    p_sp.add_argument("--out", metavar="DIR", help="write statistics, spectra, transfer functions and a figure here")
    p_sp.set_defaults(func=cmd_spectral)


def _parser_calibrate(add, sub) -> None:
    p_ca = add(
        "calibrate",
        help="fit configuration fields to observations of the static equilibrium (IPOPT, the balance as constraints)",
    )
    p_ca.add_argument(
        "observations",
        metavar="FILE",
        help="TOML: [[fit]] field (dotted), lower, upper, start; [[observation]] quantity, value, uncertainty, "
        "source, per (a rate); optional preset or config (see arecibo_casadi.calibrate)",
    )
    add_config_arguments(p_ca, wind=False)
    p_ca.add_argument("--json", action="store_true", help="print one JSON object")
    p_ca.add_argument(
        "--out", metavar="DIR", help="write config.toml (the fitted configuration, for --config) and the tables here"
    )
    p_ca.set_defaults(func=cmd_calibrate)


def _simulate_wind_arguments(p: argparse.ArgumentParser) -> None:
    from arecibo_casadi.simulate.run import STARTS

    g = p.add_argument_group("wind history")
    g.add_argument("--ramp-start", type=float, metavar="S", help="ramp from zero starts (default 0.1)")
    g.add_argument("--ramp-end", type=float, metavar="S", help="full wind from (default 1.1)")
    g.add_argument("--no-ramp", action="store_true", help="full wind from t = 0")
    g.add_argument(
        "--start",
        choices=list(STARTS),
        help="where the run starts: rest (the zero-wind equilibrium, the wind ramped up; default), mean_wind (the "
        "steady-wind equilibrium at full wind, no ramp: only the gusts' response builds up) or stationary (that "
        "equilibrium plus the linearised model's periodic response to the run's own gusts: no spin-up in the linear "
        "part); a case table's 'start'",
    )
    g.add_argument(
        "--start-from",
        metavar="DIR",
        help="start from the last state of a saved run of the same configuration (a folder of simulate --out): a "
        "run continued",
    )
    g.add_argument(
        "--statistics-from",
        type=float,
        metavar="S",
        help="the indicators over the samples after S seconds only (a spin-up left out; default 0); a case "
        "table's 'statistics_from_s'",
    )
    g.add_argument("--turbulence-intensity", type=float, metavar="I", help="sigma_u / mean speed: turns gusts on")
    g.add_argument("--length-scale", type=float, metavar="M", help="longitudinal length scale (default 150)")
    g.add_argument("--spectrum", choices=["von_karman", "kaimal"], help="gust spectrum (default von_karman)")
    g.add_argument("--seed", type=int, metavar="K", help="gust seed (default 0)")
    g.add_argument("--harmonics", type=int, metavar="N", help="gust harmonics per component (default 200)")
    g.add_argument("--max-frequency", type=float, metavar="HZ", help="highest gust frequency (default 2)")
    g.add_argument(
        "--gust-synthesis",
        choices=["auto", "harmonics", "series"],
        help="gusts as harmonics in the graph (repeat after harmonics / max frequency s) or as a series fed "
        "window by window (never repeats within the run; plain runs only); left out: auto, harmonics where they "
        "do not repeat within --duration (docs/model.md N39)",
    )
    _coherence_arguments(g)


def _coherence_arguments(g) -> None:
    """The gusts' spatial coherence: the same flags for a run and the spectral response (docs/model.md N51)."""
    from arecibo_casadi.model.wind import COHERENCES, DAVENPORT_DECAY

    g.add_argument(
        "--coherence",
        choices=list(COHERENCES),
        help="full: one gust velocity for the whole structure (the thesis's; default); davenport: a gust per point "
        "(the platform's, and along each cable), coherence exp(-C f d / U) between points d apart (a gust series)",
    )
    g.add_argument(
        "--coherence-decay",
        type=float,
        metavar="C",
        help=f"Davenport's decay constant C (default {DAVENPORT_DECAY:g}, IEC 61400-1's for the along-wind gusts)",
    )
    g.add_argument(
        "--gust-points-per-cable",
        type=int,
        metavar="N",
        help="gust points along each cable, 1 to the elements per cable (default 1)",
    )


def _simulate_integrator_arguments(p: argparse.ArgumentParser) -> None:
    from arecibo_casadi.simulate.integrators import DEFAULT_INTEGRATOR, FAILURE_INTEGRATOR, INTEGRATORS

    g = p.add_argument_group("integrator")
    g.add_argument(
        "--integrator",
        choices=list(INTEGRATORS),
        help=f"integrator (left out: {DEFAULT_INTEGRATOR}, compiled where a C compiler exists; with cable failures "
        f"{FAILURE_INTEGRATOR})",
    )
    adaptive = [b for b in INTEGRATORS.values() if b.adaptive]

    def _defaults(attr: str) -> str:
        values = {}
        for b in adaptive:
            values.setdefault(f"{getattr(b, attr):g}", []).append(b.name)
        common = max(values, key=lambda v: len(values[v]))
        others = "; ".join(f"{', '.join(names)}: {v}" for v, names in values.items() if v != common)
        return f"left out: {common}" + (f" ({others})" if others else "")

    g.add_argument("--rtol", type=float, help=f"relative tolerance (adaptive integrators; {_defaults('default_rtol')})")
    g.add_argument(
        "--atol",
        type=float,
        help=f"absolute tolerance on the motion, m and rad (adaptive integrators; {_defaults('default_atol')})",
    )
    g.add_argument(
        "--step",
        type=float,
        metavar="S",
        help="step of the fixed-step integrators; left out: rk4 0.9 of its stability limit, radau5 0.1 s, "
        "collocation output step / 5 (each at most the output step, dividing it)",
    )
    g.add_argument(
        "--max-order", type=int, help="maximum order (CVODES, IDAS; left out: the solver's, 5 for BDF, 12 for Adams)"
    )
    g.add_argument(
        "--extra-damping",
        type=float,
        metavar="PER_S",
        help="added mass-proportional damping, 1/s (force -alpha m v on every mass; left out: 0)",
    )
    g.add_argument(
        "--jit",
        action=argparse.BooleanOptionalAction,
        help="compile to C (seconds, once per model shape, kept in the on-disk cache): the rk4 step, the radau5 "
        "stages, or the whole radau5-adaptive loop (10-30x faster); left out: radau5-adaptive compiles where a C "
        "compiler exists, the others do not; --no-jit: never",
    )


def _simulate_operation_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("operation (issue 26; docs/model.md N40)")
    g.add_argument(
        "--track",
        metavar="CSV",
        help="move the dome and the arm: waypoints time_s, azimuth_deg, zenith_deg[, carriage_zenith_deg], "
        "linear between them, within the observatory's slew rates (0.4 deg/s azimuth, 0.04 deg/s zenith); the run "
        "starts at the first",
    )
    g.add_argument(
        "--temperature-ramp",
        type=float,
        metavar="K",
        help="the cables warm (or cool) by K over the run, linearly (on top of --temperature-change)",
    )
    g.add_argument(
        "--controller",
        choices=_controller_names(),
        help="move the jacks of locked tiedowns (give --tiedowns locked): tietrk, the observatory's focus loop, or "
        "mpc, a model-predictive controller of focus and tilt with every corner above 5 kips (and any controller "
        "registered by control.registry.register_controller)",
    )
    g.add_argument(
        "--sensors",
        choices=_sensor_names(),
        help="what the controller reads: perfect (the true outputs, the default) or observatory (the distomats' "
        "corner heights every 2 min at 1 mm and the load cells every output step, through a Kalman filter)",
    )


def _simulate_failure_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("cable failures (issue 14; docs/model.md N30)")
    g.add_argument(
        "--break-cable",
        action="append",
        metavar="TOWER:KIND:COUNT@T",
        help="cables that break at time T (s, on the output grid), e.g. T3:aux:1@1.0 (repeatable)",
    )
    g.add_argument(
        "--socket-slip",
        action="append",
        metavar="TOWER:KIND:1@T:M:S",
        help="a cable pulls out of its socket by M metres over S seconds from T, e.g. T3:aux:1@1.0:0.3:2.0",
    )
    g.add_argument("--cascade", action="store_true", help="a cable at its failure threshold breaks too")
    g.add_argument(
        "--failure-threshold",
        metavar="U|KIND=U,...",
        help="utilisation at which a cable fails in the cascade (1 = breaking strength; e.g. main=0.6,aux=0.9)",
    )
    g.add_argument(
        "--failure-jacks",
        choices=["locked", "configured"],
        help="tiedown jacks during a failure run: locked at their reference lengths (default: the jacks move every "
        "two minutes, not within seconds) or as --tiedowns configures them",
    )
    g.add_argument("--rupture-time", type=float, metavar="S", help="time a broken cable's force takes to vanish (0.01)")
    g.add_argument("--collapse-drop", type=float, metavar="M", help="platform drop that counts as collapse (10)")


def _controller_names() -> tuple[str, ...]:
    from arecibo_casadi.control.registry import controller_names

    return controller_names()


def _sensor_names() -> tuple[str, ...]:
    from arecibo_casadi.control.estimator import SENSORS

    return SENSORS


def _parser_simulate(add, sub) -> None:
    p_si = add("simulate", help="time-domain wind run (chapter 6): indicators, time series, figures")
    add_config_arguments(p_si)
    p_si.add_argument("--duration", type=float, default=70.0, metavar="S", help="simulated time")
    p_si.add_argument("--output-step", type=float, default=0.1, metavar="S", help="sampling step")
    _simulate_wind_arguments(p_si)
    _simulate_integrator_arguments(p_si)
    _simulate_operation_arguments(p_si)
    _simulate_failure_arguments(p_si)
    g = p_si.add_argument_group("the run as a file (arecibo_casadi.simulate.request)")
    g.add_argument(
        "--run",
        metavar="FILE",
        help="a run request (TOML or JSON, dotted names: duration_s, wind.speed_m_s, solver.integrator, ...): "
        "read as the flags it names (a flag given here as well is refused as given twice)",
    )
    g.add_argument("--save-run", metavar="FILE", help="write this run's request (its flags) to FILE, then run")
    p_si.add_argument("--out", metavar="DIR", help="write time series, indicators, summary.json and PNG figures")
    p_si.add_argument("--format", choices=["csv", "parquet"], help="time-series file format (default csv)")
    p_si.add_argument("--force", action="store_true", help="run even above the size limits")
    p_si.add_argument("--json", action="store_true", help="print one JSON object")
    p_si.set_defaults(func=cmd_simulate)


def _parser_optimise(add, sub) -> None:
    p_op = add("optimise", help="design optimisation with IPOPT (exact derivatives)")
    op_sub = p_op.add_subparsers(dest="target", required=True)
    p_at = op_sub.add_parser(
        "attachment",
        help="cable-platform attachment radius against tilt and error (s. 7.6)",
        formatter_class=HelpFormatter,
        epilog=_epilog(),
    )
    add_config_arguments(p_at)
    p_at.set_defaults(wind_speed=10.0)
    p_at.add_argument("--directions", type=_directions, default=(0.0, 30.0, 60.0), metavar="D1,D2,...")
    p_at.add_argument("--weight-tilt", type=float, default=1.0, metavar="W", help="weight of tilt/tilt_ref")
    p_at.add_argument("--safety-factor", type=float, default=1.4, metavar="S", help="on the breaking strength")
    p_at.add_argument("--aggregate", choices=["worst", "mean"], default="worst", help="over the directions")
    p_at.add_argument("--min-radius", type=float, default=15.0, metavar="M", help="lower bound of the radius")
    p_at.add_argument("--max-radius", type=float, default=55.0, metavar="M", help="upper bound of the radius")
    p_at.add_argument("--json", action="store_true", help="print one JSON object")
    p_at.set_defaults(func=cmd_optimise)


def _parser_study(add, sub) -> None:
    p_sd = sub.add_parser(
        "study",
        help="scripted studies (arecibo study list; arecibo study NAME --help)",
        description="arecibo study NAME [--quick] [--out DIR] (default arecibo-results/NAME); the sweep studies "
        "also take --workers N, --scheduler ADDRESS, --cache-dir DIR, --keep-going. "
        "`arecibo study NAME --help` shows a study's own options.",
        epilog=_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p_sd.add_argument("name", help="a study name, 'list', 'all' or 'status' (which committed reports are stale)")
    p_sd.add_argument("rest", nargs=argparse.REMAINDER, help="the study's own options")
    p_sd.set_defaults(func=cmd_study)


def _parser_config(add, sub) -> None:
    p_cf = add("config", help="the fully resolved configuration (arecibo config show)")
    p_cf.add_argument("action", choices=["show"], help="show: print every field (units in the names)")
    add_config_arguments(p_cf, wind=False)
    p_cf.add_argument("--format", choices=["toml", "json"], default="toml", help="output format")
    p_cf.add_argument(
        "--derived",
        action="store_true",
        help="print the derived numbers instead: each chain's unstretched and element length, mass and attachment, "
        "k_eff per tower, tiedown lengths",
    )
    p_cf.set_defaults(func=cmd_config)


def _parser_sweep(add, sub) -> None:
    p_sw = add("sweep", help="run a case table (CSV, dotted configuration names as columns) on the sweep engine")
    p_sw.add_argument("cases", metavar="CASES.csv", help="one row per case; see docs/failure_modes.md for the columns")
    p_sw.add_argument("--out", required=True, metavar="FILE", help="results table, .csv or .parquet")
    p_sw.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p_sw.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://127.0.0.1:8786")
    p_sw.add_argument(
        "--scheduler-timeout", type=float, metavar="S", help="wait for the scheduler (default 10; with --scheduler)"
    )
    p_sw.add_argument("--cache-dir", metavar="DIR", help="finished-case store (default ~/.cache/arecibo_casadi/cases)")
    p_sw.add_argument(
        "--batch",
        type=int,
        metavar="N",
        help="cases per task (default: about 16 tasks per worker; a task's cases are stored as it returns)",
    )
    p_sw.add_argument("--keep-going", action="store_true", help="exit 0 even when some cases failed")
    p_sw.set_defaults(func=cmd_sweep)


def _parser_cache(add, sub) -> None:
    p_ca = add(
        "cache", help="the stores: the sweeps' finished cases, the built Functions, the compiled kernels; list or clear"
    )
    p_ca.add_argument("action", choices=["list", "clear"])
    p_ca.add_argument(
        "--store",
        choices=["cases", "functions", "compiled", "all"],
        default="all",
        help="which store: the sweeps' cases (--cache-dir), the built Functions ($ARECIBO_FUNCTION_CACHE_DIR), "
        "the compiled radau5-adaptive kernels ($ARECIBO_JIT_DIR/compiled)",
    )
    p_ca.add_argument(
        "--cache-dir",
        metavar="DIR",
        help="the case store (default $ARECIBO_CACHE_DIR or ~/.cache/arecibo_casadi/cases)",
    )
    p_ca.add_argument("--limit", type=int, default=20, metavar="N", help="list at most N entries (0: all)")
    p_ca.add_argument("--yes", action="store_true", help="clear without asking (needed when not at a terminal)")
    p_ca.set_defaults(func=cmd_cache)


def _quiet_stdout() -> None:
    """After a closed pipe: send what Python still flushes at exit to /dev/null instead of an error."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    """Run the ``arecibo`` command; returns its exit code (:data:`EXIT_CODES`)."""
    # not from .sweep: it imports pandas (0.3 s)
    from arecibo_casadi.infra.interrupt import (
        Interrupted,
        SweepInterrupted,
        WriteInterrupted,
        pending,
        recording_handler,
        reset,
    )

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command_in(argv))
    reset()
    if threading.current_thread() is threading.main_thread():
        # a Ctrl-C anywhere in the command is recorded, so that an exception CasADi made of it is known as one
        signal.signal(signal.SIGINT, recording_handler)
    try:
        if argv[:1] == ["--version"] and len(argv) > 1:
            parser.error(f"--version takes nothing after it (got {' '.join(argv[1:])!r})")
        argv = _expand_run_file(argv)
        args = parser.parse_args(argv)
        _refuse_repeated_flags(parser, argv, args)
        if getattr(args, "command", None) == "simulate" and args.integrator is None:
            from arecibo_casadi.simulate.integrators import DEFAULT_INTEGRATOR, FAILURE_INTEGRATOR

            # the default by what runs (a flag left out is the function's default, named here so the checks see it)
            args.integrator = FAILURE_INTEGRATOR if _failure_run(args) else DEFAULT_INTEGRATOR
        check_flags(args, parser)
        from arecibo_casadi.infra.process import answer_on_stdout

        with answer_on_stdout():  # a solver's own printing goes to stderr: stdout is the answer alone
            code = args.func(args)
            _out().flush()  # inside the boundary: a closed pipe shows here, not at interpreter exit
        return code
    except (Interrupted, SweepInterrupted, WriteInterrupted) as exc:
        print(f"arecibo: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        return _interrupted()
    except AreciboError as exc:  # each class carries its exit code and its label (errors.py)
        if pending():
            return _interrupted()
        print(f"arecibo: {exc.label}{exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except SystemExit as exc:  # argparse: --help, --version (0) and usage errors (2), already printed
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except Exception:
        # CasADi's wrappers turn a KeyboardInterrupt inside an evaluation into another exception
        # (NotImplementedError 'Wrong number or type of arguments', SystemError): a recorded Ctrl-C is one
        if pending():
            return _interrupted()
        raise


def _expand_run_file(argv: list[str]) -> list[str]:
    """``arecibo simulate --run FILE``: the file's run request (:class:`~arecibo_casadi.simulate.request.RunRequest`)
    as the very flags it names, in place of ``--run FILE`` (so every refusal of a flag holds for the file, and a
    flag given beside the file's own is refused as given twice)."""
    if _command_in(argv) != "simulate":
        return argv
    at = [i for i, w in enumerate(argv) if w == "--run" or w.startswith("--run=")]
    if not at:
        return argv
    if len(at) > 1:
        raise ConfigError("--run", "given twice", "one run file")
    i = at[0]
    if argv[i].startswith("--run="):
        path, rest = argv[i][len("--run=") :], argv[i + 1 :]
    elif i + 1 < len(argv) and not argv[i + 1].startswith("--"):
        path, rest = argv[i + 1], argv[i + 2 :]
    else:
        raise ConfigError("--run", "without a file", "a TOML or JSON run request")
    from arecibo_casadi.simulate.request import RunRequest

    given = RunRequest.read(Path(path)).to_argv()
    others = {w.split("=")[0] for w in argv[:i] + rest if w.startswith("--")}
    for flag in (w for w in given if w.startswith("--")):
        if flag in others:
            raise ConfigError(flag, f"given in {path} and on the command line", "one of the two")
    return argv[:i] + given + rest


def _refuse_repeated_flags(parser: argparse.ArgumentParser, argv: list[str], args) -> None:
    """A single-valued flag given twice (argparse keeps the last: ``--preset original --preset upgraded``), or a
    repeatable one with one value twice, is refused naming the flag (issue 38 item 4)."""
    command = getattr(args, "command", None)
    subparsers = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if command is None or not subparsers:
        return
    sub = subparsers[0].choices[command]
    nested = getattr(args, "target", None)  # `optimise attachment`, `config show`: their own parser
    for a in sub._actions:
        if isinstance(a, argparse._SubParsersAction) and nested in a.choices:
            sub = a.choices[nested]
    for action in sub._actions:
        longs = [o for o in action.option_strings if o.startswith("-")]
        if not longs or isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        if isinstance(action, argparse._AppendAction):
            if action.dest == "socket_slip":  # a slip has no count: two equal slips are two cables slipping
                continue
            values = [str(v) for v in (getattr(args, action.dest, None) or [])]
            twice = sorted({v for v in values if values.count(v) > 1})
            if twice:
                raise ConfigError(
                    longs[-1],
                    twice[0],
                    "each value once",
                    message=f"{longs[-1]} {twice[0]} is given twice: give it once",
                )
            continue
        uses = [w for w in argv if w in longs or any(w.startswith(o + "=") for o in longs if o.startswith("--"))]
        if len(uses) > 1:
            raise ConfigError(longs[-1], uses, "once", message=f"{longs[-1]} is given {len(uses)} times: give it once")


def _interrupted() -> int:
    from arecibo_casadi.infra.interrupt import phase

    where = phase()
    print("arecibo: interrupted" + (f" during {where}" if where else ""), file=sys.stderr)
    return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
