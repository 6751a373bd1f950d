"""Every ``arecibo`` line of the README is accepted by the command line as written (issue 38 item 8: a line had gone
stale, refused since the refusal it meets was added).

Each line is run through ``cli.main`` up to its computation: the entry points (``solve_equilibrium``, ``simulate``,
``run_study``, ...) are replaced by a recorder, so every flag is parsed, checked against the refusal table and its
configuration built, in milliseconds, without the minutes some lines run. Lines that print a listing (``study
list``, ``study status``, ``cache list``, ``--help``) run for real. A line that needs what another line or a server
makes is listed in NEEDS with the reason, and is parsed alone.
"""

from __future__ import annotations

import importlib
import re
import shlex
from pathlib import Path

import pytest

from arecibo_casadi import cli

ROOT = Path(__file__).resolve().parents[1]

ENTRY_POINTS = [
    ("arecibo_casadi.equilibrium", "solve_equilibrium"),
    ("arecibo_casadi.simulate.settle", "settle"),
    ("arecibo_casadi.modal", "modal_analysis"),
    ("arecibo_casadi.simulate", "simulate"),
    ("arecibo_casadi.simulate.failure", "simulate_failure"),
    ("arecibo_casadi.optimise", "optimise_attachment"),
    ("arecibo_casadi.spectral", "spectral_response"),
    ("arecibo_casadi.calibrate", "calibrate"),
    ("arecibo_casadi.studies", "run_study"),
    ("arecibo_casadi.sweep", "run_sweep"),
]

#: lines that need what another line or a server makes: (the line's start, why it is only parsed)
NEEDS = {
    "arecibo config show --config run/summary.json": "reads the summary.json that the turbulent run line writes",
    "arecibo sweep cases.csv": "reads the user's own case table",
    "arecibo simulate --wind-speed 10 --duration 600 --start-from first/": "reads the run the line above it saves",
    "arecibo study sensitivity --scheduler": "needs the Dask scheduler that the lines above it start",
    "arecibo simulate --run run.toml": "reads the run request that the --save-run line above it writes",
}


def readme_lines() -> list[str]:
    """The ``arecibo`` commands of the README's bash blocks, comments dropped (the install line's after ``&&``)."""
    text = (ROOT / "README.md").read_text()
    out = []
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        for line in block.splitlines():
            line = line.split(" #", 1)[0].strip()
            line = line.split("&&")[-1].strip()
            if line.startswith("arecibo "):
                out.append(line)
    return out


class Reached(Exception):
    pass


def test_the_readme_has_its_lines():
    lines = readme_lines()
    assert len(lines) > 40 and "arecibo equilibrium" in lines


@pytest.mark.parametrize("line", readme_lines())
def test_every_readme_line_is_accepted_as_written(monkeypatch, tmp_path, capsys, line):
    def reached(*args, **kwargs):
        raise Reached

    # every module imported before any is patched: a module first imported under the patch would keep the recorder
    # (modal.py binds solve_equilibrium at its import) for the rest of the session
    modules = [importlib.import_module(module) for module, _ in ENTRY_POINTS]
    for mod, (_, name) in zip(modules, ENTRY_POINTS, strict=True):
        monkeypatch.setattr(mod, name, reached)
    argv = shlex.split(line)[1:]
    # a folder the line writes (--out run/) goes to a scratch folder, so that the tree stays clean
    argv = [str(tmp_path / a) if i and argv[i - 1] in ("--out", "--save-run") else a for i, a in enumerate(argv)]
    monkeypatch.chdir(ROOT)
    if any(line.startswith(start) for start in NEEDS):
        parser = cli.build_parser(argv[0])
        parser.parse_args(argv)
        return
    try:
        code = cli.main(argv)
    except Reached:
        return
    err = capsys.readouterr().err
    assert code == 0, f"{line}: exit {code}: {err}"
