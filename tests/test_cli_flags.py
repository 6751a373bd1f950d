"""Every flag of every subcommand reaches the computation, changes the output, or is refused (issue 11).

The walk is over the parsers themselves: a flag added without an entry in FLAGS fails
``test_every_flag_has_an_entry``. For a flag of kind "call", the computation's entry point is replaced by a
recorder, and the test proves that giving the flag changes what the entry point receives. Flags of kind "output"
change what is printed or written; each names the test here that shows it. REFUSED lists the contexts in which a
flag would do nothing, each of which must exit 2 with one line naming the flag.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import pytest

from arecibo_casadi import cli

ENTRY_POINTS = {
    "equilibrium": ("arecibo_casadi.equilibrium", "solve_equilibrium"),
    "settle": ("arecibo_casadi.simulate.settle", "settle"),
    "modal": ("arecibo_casadi.modal", "modal_analysis"),
    "simulate": ("arecibo_casadi.simulate", "simulate", "arecibo_casadi.simulate.failure", "simulate_failure"),
    "optimise": ("arecibo_casadi.optimise", "optimise_attachment"),
    "spectral": ("arecibo_casadi.spectral", "spectral_response"),
    "calibrate": ("arecibo_casadi.calibrate", "calibrate"),
}
BASE = {
    "equilibrium": ["equilibrium"],
    "settle": ["settle", "--duration", "10"],
    "modal": ["modal"],
    "simulate": ["simulate", "--duration", "2"],
    "optimise": ["optimise", "attachment"],
    "spectral": ["spectral", "--wind-speed", "10"],
    "calibrate": ["calibrate", str(Path(__file__).parent / "data" / "calibrate_mass.toml")],
    "config": ["config", "show"],
    "sweep": ["sweep", "no-such-cases.csv", "--out", "results.csv"],
    "cache": ["cache", "list"],
}
CUSTOM_TOML = str(Path(__file__).parent / "data" / "custom_platform.toml")
NO_TIEDOWN_EXPANSION_TOML = str(Path(__file__).parent / "data" / "no_tiedown_expansion.toml")
CONFIG_FLAGS = {
    "--preset": ([], "upgraded"),
    "--config": ([], CUSTOM_TOML),
    "--elements": ([], "6"),
    "--platform-mass": ([], "600000"),
    "--attach-radius": ([], "40"),
    "--tower-radius": ([], "220"),
    "--mainstay-cables": ([], "5"),
    "--backstay-cables": ([], "3"),
    "--cable-material": ([], "plasma_rope"),
    "--keff": ([], "rigid"),
    "--tower-top-model": ([], "exact"),
    "--cable-drag-law": (["--wind-speed", "5"], "cross_flow"),
    "--cable-damping-law": ([], "material"),
    "--wind-speed": ([], "5"),
    "--wind-direction": (["--wind-speed", "5"], "30"),
    "--tiedowns": ([], "constant"),
    "--tiedown-tension": (["--tiedowns", "constant"], "100000"),
    "--jack-set-mass": (["--preset", "upgraded_as_built", "--tiedowns", "locked"], "700000"),
    "--height-target": (["--preset", "upgraded_as_built", "--tiedowns", "height"], "149"),
    "--temperature-change": ([], "10"),
    "--backstay-expansion": (["--temperature-change", "10"], None),
    "--tower-expansion": (["--temperature-change", "10"], None),
    "--platform-expansion": (["--temperature-change", "10"], None),
    "--tiedown-expansion": (["--config", NO_TIEDOWN_EXPANSION_TOML, "--temperature-change", "10"], None),
    "--tiedown-modulus": (["--preset", "upgraded_as_built", "--tiedowns", "locked"], "5e10"),
    "--remove-cables": ([], "T3:main:1"),
    "--azimuth-deg": ([], "30"),
    "--zenith-deg": ([], "10"),
    "--carriage-zenith-deg": ([], "5"),
}
TRACK_CSV = str(Path(__file__).parent / "data" / "track.csv")
#: the value of --start-from in the table: a saved run of the base configuration, made by the saved_run fixture
SAVED_RUN = "<a saved run>"
#: subcommand -> flag -> (arguments it needs besides the base, its value or None for a switch, kind)
FLAGS = {
    "equilibrium": {
        **{f: (*v, "call") for f, v in CONFIG_FLAGS.items() if f != "--cable-damping-law"},
        "--cable-damping-law": ([], "material", "refused"),
        "--json": ([], None, "output"),
    },
    "settle": {
        **{f: (*v, "call") for f, v in CONFIG_FLAGS.items()},
        "--duration": ([], "20", "call"),
        "--output-step": ([], "0.5", "call"),
        "--extra-damping": ([], "0.5", "call"),
        "--force": (["--duration", "1e7"], None, "force"),
        "--json": ([], None, "output"),
    },
    "modal": {
        **{f: (*v, "call") for f, v in CONFIG_FLAGS.items()},
        "--modes": ([], "3", "output"),
        "--undamped": ([], None, "call"),
        "--json": ([], None, "output"),
        "--out": ([], "DIR", "output"),
        "--force": (["--elements", "200"], None, "force"),
    },
    "simulate": {
        **{f: (*v, "call") for f, v in CONFIG_FLAGS.items()},
        "--duration": ([], "3", "call"),
        "--output-step": ([], "0.5", "call"),
        "--ramp-start": (["--wind-speed", "5"], "0.5", "call"),
        "--ramp-end": (["--wind-speed", "5"], "1.5", "call"),
        "--no-ramp": (["--wind-speed", "5"], None, "call"),
        "--start": (["--wind-speed", "5"], "mean_wind", "call"),
        "--statistics-from": ([], "1", "call"),
        "--turbulence-intensity": (["--wind-speed", "5"], "0.1", "call"),
        "--length-scale": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "100", "call"),
        "--spectrum": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "kaimal", "call"),
        "--seed": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "3", "call"),
        "--harmonics": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "50", "call"),
        "--max-frequency": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "1", "call"),
        "--gust-synthesis": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "series", "call"),
        "--coherence": (["--wind-speed", "5", "--turbulence-intensity", "0.1"], "davenport", "call"),
        "--coherence-decay": (
            ["--wind-speed", "5", "--turbulence-intensity", "0.1", "--coherence", "davenport"],
            "6",
            "call",
        ),
        "--gust-points-per-cable": (
            ["--wind-speed", "5", "--turbulence-intensity", "0.1", "--coherence", "davenport"],
            "2",
            "call",
        ),
        "--integrator": ([], "rk4", "call"),
        "--rtol": ([], "1e-7", "call"),
        "--atol": ([], "1e-8", "call"),
        "--step": (["--integrator", "rk4"], "0.005", "call"),
        "--max-order": (["--integrator", "cvodes-bdf"], "3", "call"),
        "--jit": (["--integrator", "rk4"], None, "call"),
        "--extra-damping": ([], "0.05", "call"),
        "--start-from": ([], SAVED_RUN, "call"),
        "--break-cable": ([], "T3:main:1@1", "call"),
        "--cascade": ([], None, "call"),
        "--socket-slip": ([], "T3:main:1@0.5:0.2:1.0", "call"),
        "--failure-threshold": (["--cascade"], "0.9", "call"),
        "--failure-jacks": (["--preset", "upgraded_as_built", "--break-cable", "T3:main:1@1"], "configured", "call"),
        "--rupture-time": (["--break-cable", "T3:main:1@1"], "0.005", "call"),
        "--collapse-drop": (["--break-cable", "T3:main:1@1"], "5", "call"),
        "--track": ([], TRACK_CSV, "call"),
        "--temperature-ramp": ([], "5", "call"),
        "--controller": (["--tiedowns", "locked"], "tietrk", "call"),
        "--sensors": (["--tiedowns", "locked", "--controller", "tietrk"], "observatory", "call"),
        "--out": ([], "DIR", "output"),
        "--format": (["--out", "DIR"], "parquet", "output"),
        # the run as a file: tests/test_request.py (the same run from the flags, the file and the API)
        "--run": ([], "FILE", "output"),
        "--save-run": ([], "FILE", "output"),
        "--force": (["--duration", "1e7"], None, "force"),
        "--json": ([], None, "output"),
    },
    "spectral": {
        **{f: (*v, "call") for f, v in CONFIG_FLAGS.items()},
        "--turbulence-intensity": ([], "0.2", "call"),
        "--length-scale": ([], "100", "call"),
        "--spectrum": ([], "kaimal", "call"),
        "--max-frequency": ([], "1", "call"),
        "--coherence": ([], "davenport", "call"),
        "--coherence-decay": (["--coherence", "davenport"], "6", "call"),
        "--gust-points-per-cable": (["--coherence", "davenport"], "2", "call"),
        "--duration": ([], "300", "call"),
        "--extra-damping": ([], "0.5", "call"),
        # the synthesised extremes' sampling: tests/test_spectral.py::test_the_command_prints_json_writes_its_folder...
        "--output-step": ([], "0.5", "output"),
        "--json": ([], None, "output"),
        "--out": ([], "DIR", "output"),
    },
    "calibrate": {
        **{
            f: (*v, "call")
            for f, v in CONFIG_FLAGS.items()
            if f
            not in ("--wind-speed", "--wind-direction", "--cable-drag-law", "--cable-damping-law")
            + ("--jack-set-mass", "--height-target", "--tiedown-expansion", "--tiedown-modulus")
        },
        "--jack-set-mass": ([], "7e5", "refused"),
        "--tiedown-expansion": ([], None, "refused"),
        "--tiedown-modulus": ([], "5e10", "refused"),
        "--height-target": ([], "149", "refused"),
        "--cable-drag-law": ([], "cross_flow", "refused"),
        "--cable-damping-law": ([], "material", "refused"),
        "--json": ([], None, "output"),
        "--out": ([], "DIR", "output"),
    },
    # what `config show` prints is the resolved configuration: tests/test_usability.py holds it to the flags
    "config": {
        **{f: (*v, "output") for f, v in CONFIG_FLAGS.items() if f not in ("--wind-speed", "--wind-direction")},
        "--format": ([], "json", "output"),
        "--derived": ([], None, "output"),
    },
    # the sweep and cache commands: tests/test_usability.py runs them
    "sweep": {
        "--out": ([], "r.csv", "output"),
        "--workers": ([], "1", "output"),
        "--scheduler": ([], "tcp://127.0.0.1:1", "output"),
        "--scheduler-timeout": ([], "1", "output"),
        "--cache-dir": ([], "DIR", "output"),
        "--keep-going": ([], None, "output"),
        "--batch": ([], "2", "output"),
    },
    "cache": {
        "--cache-dir": ([], "DIR", "output"),
        "--limit": ([], "3", "output"),
        "--store": ([], "functions", "output"),
        "--yes": ([], None, "output"),
    },
    "optimise": {
        **{
            f: (*v, "call")
            for f, v in CONFIG_FLAGS.items()
            if f not in ("--attach-radius", "--wind-direction", "--cable-damping-law")
        },
        "--cable-damping-law": ([], "material", "refused"),
        "--attach-radius": ([], "40", "refused"),
        "--wind-direction": ([], "30", "refused"),
        "--directions": ([], "0,60", "call"),
        "--weight-tilt": ([], "0.5", "call"),
        "--safety-factor": ([], "1.5", "call"),
        "--aggregate": ([], "mean", "call"),
        "--min-radius": ([], "20", "call"),
        "--max-radius": ([], "50", "call"),
        "--json": ([], None, "output"),
    },
}
#: (subcommand, arguments) that give a flag where it would do nothing: each must be refused naming the flag
REFUSED = [
    *(
        (c, argv, flag)
        for c in ("equilibrium", "settle", "modal", "simulate", "optimise")
        for argv, flag in (
            (["--tiedown-tension", "1e5"], "--tiedown-tension"),
            (["--tiedown-tension", "1e5", "--tiedowns", "height"], "--tiedown-tension"),
            (["--backstay-expansion"], "--backstay-expansion"),
            (["--backstay-expansion", "--temperature-change", "0"], "--backstay-expansion"),
            (["--jack-set-mass", "7e5"], "--jack-set-mass"),
            (["--jack-set-mass", "7e5", "--preset", "upgraded_as_built", "--tiedowns", "constant"], "--jack-set-mass"),
            (["--height-target", "149", "--preset", "upgraded_as_built", "--tiedowns", "locked"], "--height-target"),
            (["--tower-expansion"], "--tower-expansion"),
            (["--platform-expansion"], "--platform-expansion"),
            (["--no-tiedown-expansion", "--temperature-change", "0"], "--no-tiedown-expansion"),
            (
                ["--no-tiedown-expansion", "--temperature-change", "5", "--tiedowns", "constant"],
                "--no-tiedown-expansion",
            ),
            (["--tiedown-modulus", "5e10"], "--tiedown-modulus"),
            (["--tiedown-modulus", "5e10", "--preset", "upgraded_as_built"], "--tiedown-modulus"),
        )
    ),
    ("equilibrium", ["--wind-direction", "30"], "--wind-direction"),
    ("settle", ["--wind-direction", "30"], "--wind-direction"),
    ("modal", ["--wind-direction", "30"], "--wind-direction"),
    ("simulate", ["--start", "mean_wind"], "--start"),
    ("simulate", ["--start", "mean_wind", "--wind-speed", "5", "--no-ramp"], "--no-ramp"),
    ("simulate", ["--start", "mean_wind", "--wind-speed", "5", "--ramp-end", "3"], "--ramp-end"),
    ("simulate", ["--statistics-from", "1", "--break-cable", "T3:main:1@1"], "--statistics-from"),
    ("simulate", ["--start", "rest", "--break-cable", "T3:main:1@1"], "--start"),
    ("simulate", ["--wind-direction", "30"], "--wind-direction"),
    ("simulate", ["--seed", "3", "--wind-speed", "10"], "--seed"),
    ("simulate", ["--length-scale", "100", "--wind-speed", "10"], "--length-scale"),
    ("simulate", ["--spectrum", "kaimal", "--wind-speed", "10"], "--spectrum"),
    ("simulate", ["--harmonics", "50", "--wind-speed", "10"], "--harmonics"),
    ("simulate", ["--max-frequency", "1", "--wind-speed", "10"], "--max-frequency"),
    ("simulate", ["--gust-synthesis", "series", "--wind-speed", "10"], "--gust-synthesis"),
    (
        "simulate",
        ["--harmonics", "50", "--wind-speed", "10", "--turbulence-intensity", "0.1", "--gust-synthesis", "series"],
        "--harmonics",
    ),
    ("simulate", ["--coherence", "davenport", "--wind-speed", "10"], "--coherence"),
    (
        "simulate",
        ["--coherence-decay", "6", "--wind-speed", "10", "--turbulence-intensity", "0.1"],
        "--coherence-decay",
    ),
    (
        "simulate",
        ["--gust-points-per-cable", "2", "--wind-speed", "10", "--turbulence-intensity", "0.1"],
        "--gust-points-per-cable",
    ),
    ("spectral", ["--coherence-decay", "6"], "--coherence-decay"),
    ("spectral", ["--gust-points-per-cable", "2"], "--gust-points-per-cable"),
    ("simulate", ["--turbulence-intensity", "0.1"], "--turbulence-intensity"),
    ("simulate", ["--turbulence-intensity", "0", "--wind-speed", "10"], "--turbulence-intensity"),
    ("simulate", ["--ramp-start", "100", "--wind-speed", "10"], "--ramp-start"),
    ("simulate", ["--ramp-start", "0.5"], "--ramp-start"),
    ("simulate", ["--ramp-end", "2", "--wind-speed", "10", "--no-ramp"], "--ramp-end"),
    ("simulate", ["--no-ramp"], "--no-ramp"),
    ("simulate", ["--max-order", "3", "--integrator", "rk4"], "--max-order"),
    ("simulate", ["--max-order", "3", "--integrator", "radau5"], "--max-order"),
    ("simulate", ["--rtol", "1e-6", "--integrator", "rk4"], "--rtol"),
    ("simulate", ["--atol", "1e-6", "--integrator", "radau5"], "--atol"),
    ("simulate", ["--step", "0.01"], "--step"),
    ("simulate", ["--jit", "--integrator", "cvodes-bdf"], "--jit"),
    # issue 24: the negative of a --x/--no-x pair is a given flag too (it was taken for "left out")
    ("simulate", ["--no-jit", "--integrator", "cvodes-bdf"], "--no-jit"),
    ("simulate", ["--format", "csv"], "--format"),
    ("simulate", ["--format", "csv", "--out", "x", "--cascade"], "--format"),
    ("simulate", ["--failure-threshold", "0.9"], "--failure-threshold"),
    ("simulate", ["--failure-threshold", "0.9", "--break-cable", "T3:main:1@1"], "--failure-threshold"),
    ("simulate", ["--rupture-time", "0.005"], "--rupture-time"),
    ("simulate", ["--rupture-time", "0.005", "--socket-slip", "T3:main:1@0.5:0.2:1.0"], "--rupture-time"),
    ("simulate", ["--collapse-drop", "5"], "--collapse-drop"),
    ("simulate", ["--controller", "tietrk"], "--controller"),
    ("simulate", ["--controller", "mpc", "--tiedowns", "locked", "--cascade"], "--controller"),
    ("simulate", ["--sensors", "observatory"], "--sensors"),
    ("simulate", ["--sensors", "observatory", "--break-cable", "T3:main:1@1"], "--sensors"),
    ("simulate", ["--track", TRACK_CSV, "--zenith-deg", "5"], "--zenith-deg"),
    ("simulate", ["--track", TRACK_CSV, "--azimuth-deg", "5"], "--azimuth-deg"),
    ("simulate", ["--track", TRACK_CSV, "--carriage-zenith-deg", "5"], "--carriage-zenith-deg"),
    ("simulate", ["--track", TRACK_CSV, "--break-cable", "T3:main:1@1"], "--track"),
    ("simulate", ["--temperature-ramp", "5", "--break-cable", "T3:main:1@1"], "--temperature-ramp"),
    ("simulate", ["--failure-jacks", "configured", "--preset", "upgraded_as_built"], "--failure-jacks"),
    ("simulate", ["--failure-jacks", "configured", "--break-cable", "T3:main:1@1"], "--failure-jacks"),
    (
        "simulate",
        [
            "--failure-jacks",
            "locked",
            "--break-cable",
            "T3:main:1@1",
            "--preset",
            "upgraded_as_built",
            "--tiedowns",
            "locked",
        ],
        "--failure-jacks",
    ),
    ("simulate", ["--no-ramp", "--wind-speed", "5", "--cascade"], "--no-ramp"),
    ("simulate", ["--ramp-end", "2", "--wind-speed", "5", "--break-cable", "T3:main:1@1"], "--ramp-end"),
    ("optimise", ["--wind-direction", "45"], "--wind-direction"),
    # issue 28 item 9: flags that did nothing, exit 0, with another config hash
    *(
        (c, argv, flag)
        for c in ("equilibrium", "settle", "modal", "simulate", "optimise")
        for argv, flag in (
            (["--backstay-cables", "3", "--keff", "1e7"], "--backstay-cables"),
            (["--tower-top-model", "exact", "--keff", "rigid"], "--tower-top-model"),
            (
                ["--tiedown-tension", "1e5", "--preset", "upgraded_as_built"]
                + [a for t in ("T1", "T2", "T3") for a in ("--remove-cables", f"{t}:tiedown:2")],
                "--tiedown-tension",
            ),
        )
    ),
    *(
        (c, ["--cable-drag-law", "cross_flow"], "--cable-drag-law")
        for c in ("equilibrium", "settle", "modal", "simulate")
    ),
    ("optimise", ["--cable-drag-law", "cross_flow", "--wind-speed", "0"], "--cable-drag-law"),
    ("equilibrium", ["--cable-damping-law", "material"], "--cable-damping-law"),
    ("optimise", ["--cable-damping-law", "material"], "--cable-damping-law"),
    ("optimise", ["--attach-radius", "50"], "--attach-radius"),
    ("calibrate", ["--cable-drag-law", "cross_flow"], "--cable-drag-law"),
    ("calibrate", ["--cable-damping-law", "material"], "--cable-damping-law"),
    ("calibrate", ["--jack-set-mass", "7e5"], "--jack-set-mass"),
    ("calibrate", ["--tiedown-expansion", "--temperature-change", "5"], "--tiedown-expansion"),
    ("calibrate", ["--tiedown-modulus", "5e10"], "--tiedown-modulus"),
    ("calibrate", ["--height-target", "149"], "--height-target"),
]


class Reached(Exception):
    """Raised by the recorder in place of the computation."""


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    out = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if name == "optimise":
                    out[name] = _subparsers(sub)["attachment"]
                elif name != "study":
                    out[name] = sub
    return out


def _options(sub: argparse.ArgumentParser) -> set[str]:
    return {cli.long_flag(a) for a in sub._actions if a.option_strings and a.dest != "help"}


def _canonical(obj):
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if hasattr(obj, "to_dict"):
            return _canonical(obj.to_dict())
        return _canonical(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {k: _canonical(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return repr(obj)
    return obj


def _argv(*parts: list[str]) -> list[str]:
    """The parts' arguments in order, a flag given again in a later part replacing the earlier (the CLI refuses a
    flag given twice, issue 38 item 4: a test's --duration replaces its base's)."""
    out: list[str] = []
    for part in parts:
        later = {w for w in part if w.startswith("--")}
        kept: list[str] = []
        skip = False
        for i, w in enumerate(out):
            if skip:
                skip = False
                continue
            if w in later:
                skip = i + 1 < len(out) and not out[i + 1].startswith("--")
                continue
            kept.append(w)
        out = kept + list(part)
    return out


def _record(monkeypatch, command: str, argv: list[str]):
    import importlib

    points = ENTRY_POINTS[command]
    seen = {}

    pairs = list(zip(points[::2], points[1::2], strict=True))
    for module, _ in pairs:  # every module imported before any is patched (a later import would bind a recorder)
        importlib.import_module(module)
    for module, name in pairs:

        def recorder(*args, _name=name, **kwargs):
            call = {"entry": _name, "args": list(args), "kwargs": kwargs}
            seen["call"] = json.dumps(_canonical(call), sort_keys=True, default=repr)
            raise Reached

        monkeypatch.setattr(importlib.import_module(module), name, recorder)
    with pytest.raises(Reached):
        cli.main(argv)
    return seen["call"]


def test_every_flag_has_an_entry():
    parser = cli.build_parser()
    subs = _subparsers(parser)
    assert set(subs) == set(FLAGS)
    for name, sub in subs.items():
        assert _options(sub) == set(FLAGS[name]), f"{name}: flags without an entry (or stale entries)"


@pytest.mark.parametrize(
    "command, flag",
    [(c, f) for c, flags in FLAGS.items() for f, (_, _, kind) in flags.items() if kind == "call"],
)
def test_flag_reaches_the_computation(monkeypatch, command, flag, tmp_path):
    needs, value, _ = FLAGS[command][flag]
    if value == SAVED_RUN:  # a run of the base configuration, saved, for the run to start from
        assert cli.main(["simulate", "--duration", "1", "--out", str(tmp_path / "saved")]) == 0
        value = str(tmp_path / "saved")
    base = _argv(BASE[command], needs)
    given = _argv(base, [flag] + ([] if value is None else [value]))
    assert _record(monkeypatch, command, given) != _record(monkeypatch, command, base), f"{command} {flag}"


@pytest.mark.parametrize("command, argv, flag", REFUSED)
def test_flag_is_refused_where_it_does_nothing(capsys, command, argv, flag):
    assert cli.main(BASE[command] + argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err and "refused" in err, err


@pytest.mark.parametrize(
    "command, flag",
    [(c, f) for c, flags in FLAGS.items() for f, (_, _, kind) in flags.items() if kind == "refused"],
)
def test_refused_flags_are_listed(command, flag):
    assert any(c == command and f == flag for c, _, f in REFUSED)


@pytest.mark.parametrize(
    "command, flag",
    [(c, f) for c, flags in FLAGS.items() for f, (_, _, kind) in flags.items() if kind == "force"],
)
def test_force_lets_a_run_over_the_limits_through(monkeypatch, capsys, command, flag):
    needs, _, _ = FLAGS[command][flag]
    assert cli.main(_argv(BASE[command], needs)) == 2
    assert "over the limits" in capsys.readouterr().err
    _record(monkeypatch, command, _argv(BASE[command], needs, [flag]))  # reaches the computation


def test_json_is_strict_and_carries_provenance_and_warnings(capsys):
    """--json (an output flag of every subcommand): strict JSON (a rigid tower is null plus rigid: true), the
    resolved configuration, its hash and overrides, and a warnings list."""
    assert cli.main(["equilibrium", "--keff", "rigid", "--platform-mass", "6e5", "--json"]) == 0
    text = capsys.readouterr().out
    out = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    prov = out["provenance"]
    assert prov["config"]["towers"]["k_eff_n_per_m"] is None and prov["config"]["towers"]["rigid"] is True
    assert prov["overrides"] == {"platform.mass_kg": 6e5, "towers.rigid": True}
    assert out["preset"] == "original (modified)" and prov["config_hash"] and prov["code_fingerprint"]
    assert out["warnings"] == []
    assert cli.main(["equilibrium", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["preset"] == "original" and plain["provenance"]["overrides"] == {}
    assert plain["provenance"]["config_hash"] != prov["config_hash"]


def test_modes_limits_the_printed_table(capsys):
    assert cli.main(["modal", "--modes", "3"]) == 0
    three = capsys.readouterr().out.strip().splitlines()
    assert cli.main(["modal", "--modes", "5", "--json"]) == 0
    five = json.loads(capsys.readouterr().out)
    assert len(three) == 2 + 3 + 1 and len(five["modes"]) == 5  # title, header, 3 modes, the shares note
    assert three[-1].startswith("energy shares")
    assert len(five["modes"]) == 5 and five["provenance"]["settings"]["damped"] is True


def test_out_and_format_write_the_files(tmp_path, capsys):
    assert cli.main(["simulate", "--duration", "2", "--out", str(tmp_path / "a"), "--format", "parquet"]) == 0
    assert (tmp_path / "a" / "timeseries.parquet").stat().st_size > 0
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["provenance"]["settings"]["duration_s"] == 2.0
    assert cli.main(["modal", "--out", str(tmp_path / "m"), "--modes", "2"]) == 0
    assert (tmp_path / "m" / "modes.csv").stat().st_size > 0 and (tmp_path / "m" / "mode_shapes.png").exists()


@pytest.mark.parametrize("bad", ["nan", "abc", ""])
@pytest.mark.parametrize("command", sorted(FLAGS))
def test_every_valued_flag_refuses_a_bad_value_in_one_line(capsys, command, bad):
    """As a new user would try: every flag that takes a value, given nan, text or nothing, exits 2 with one line
    and no traceback, before anything is computed (folders and files to write excepted: 'nan' is a valid name)."""
    sub = _subparsers(cli.build_parser())[command]
    for action in sub._actions:
        if not action.option_strings or action.dest in ("help", "out", "cache_dir", "save_run") or action.nargs == 0:
            continue
        flag = cli.long_flag(action)
        needs, _, _ = FLAGS[command][flag]
        code = cli.main(BASE[command] + needs + [flag, bad])
        err = capsys.readouterr().err.strip()
        assert code == 2, (command, flag, bad, err)
        assert len(err.splitlines()) == 1 and "Traceback" not in err, (command, flag, bad, err)


def test_help_shows_the_real_defaults_and_no_none(capsys):
    """Every --help shows the default the parser really uses (optimise's 10 m/s and 55 m, settle's 1500 s), never
    a "(default: None)" for a flag that takes the preset's value, and keeps the exit codes one per line."""
    helps = {}
    for argv in (["optimise", "attachment"], ["settle"], ["simulate"], ["equilibrium"], ["modal"], ["cache"]):
        assert cli.main([*argv, "--help"]) == 0
        helps[argv[0]] = capsys.readouterr().out
    for text in helps.values():
        assert "default: None" not in text and "\n    2  bad input" in text
    flat = {k: " ".join(v.split()) for k, v in helps.items()}
    assert "steady wind speed, m/s (default: 10.0)" in flat["optimise"]
    assert "upper bound of the radius (default: 55.0)" in flat["optimise"]
    assert "simulated time (default: 1500.0)" in flat["settle"]
    assert "steady wind speed, m/s (default: 0.0)" in flat["simulate"]
    assert "T1 on +X (0 deg), T2 at 120 deg, T3 at 240 deg" in flat["equilibrium"]


def test_a_parser_built_for_one_command_reads_as_the_whole_one(monkeypatch):
    """main builds only the named subcommand's flags: its --help, and the top level's, are those of the full
    parser (the terminal width fixed so that both wrap alike)."""
    monkeypatch.setenv("COLUMNS", "100")
    whole = cli.build_parser()
    assert cli.build_parser("equilibrium").format_help() == whole.format_help()
    choices = next(a for a in whole._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name, sub in choices.items():
        built = cli.build_parser(name)
        assert built.format_help() == whole.format_help()
        alone = next(a for a in built._actions if isinstance(a, argparse._SubParsersAction)).choices[name]
        assert alone.format_help() == sub.format_help(), name
        if name == "optimise":
            assert _subparsers(built)["optimise"].format_help() == _subparsers(whole)["optimise"].format_help()
    assert cli._command_in(["--version"]) is None and cli._command_in(["simulate", "--json"]) == "simulate"
