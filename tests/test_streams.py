"""Standard output is the answer alone (issue 38 item 1): every ``--json`` command prints one strict JSON object and
nothing else on stdout, whatever its solvers print (OSQP's "Polishing not needed" under the MPC, IPOPT's banner and
CVODES's warnings through CasADi, which prints through Python's ``sys.stdout``).

capfd captures file descriptors 1 and 2, so what a C library writes to fd 1 is caught as a subprocess's would be.
"""

from __future__ import annotations

import json

import pytest

from arecibo_casadi.cli import main
from arecibo_casadi.simulate.integrators import INTEGRATORS

SHORT = ["--elements", "2", "--duration", "0.5", "--output-step", "0.1"]
OBSERVED = ["--preset", "as_observed_2020", "--tiedowns", "locked"]

COMMANDS = {
    "equilibrium": ["equilibrium", "--json"],
    "equilibrium-locked": ["equilibrium", *OBSERVED, "--json"],
    "modal": ["modal", "--elements", "2", "--json"],
    "spectral": ["spectral", "--elements", "2", "--wind-speed", "10", "--turbulence-intensity", "0.1", "--json"],
    "settle": ["settle", "--elements", "2", "--duration", "10", "--json"],
    "optimise": ["optimise", "attachment", "--elements", "2", "--json"],
    "failure": ["simulate", *SHORT, "--break-cable", "T3:main:1@0.2", "--json"],
    **{
        f"controller-{c}": ["simulate", *OBSERVED, "--duration", "20", "--controller", c, "--json"]
        for c in ("tietrk", "mpc")
    },
}


def _strict_json(capfd, argv: list[str]) -> dict:
    code = main(argv)
    out, err = capfd.readouterr()
    assert code == 0, err
    return json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} in --json output"))


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_json_command_prints_strict_json_alone(capfd, name):
    assert isinstance(_strict_json(capfd, COMMANDS[name]), dict)


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_every_integrator_prints_strict_json_alone(capfd, integrator):
    pytest.importorskip("assimulo") if integrator == "assimulo-radau5" else None
    argv = ["simulate", *SHORT, "--wind-speed", "5", "--integrator", integrator, "--json"]
    assert _strict_json(capfd, argv)["integrator"] == integrator


def test_a_solver_printing_to_fd_1_reaches_stderr_not_the_answer(capfd):
    """The mechanism itself: a C-level write to fd 1 and a print to sys.stdout inside the command go to stderr,
    the answer to stdout (fails with the redirection removed from answer_on_stdout)."""
    import os
    import sys

    from arecibo_casadi.infra.process import answer, answer_on_stdout

    with answer_on_stdout():
        os.write(1, b"chatter from C\n")
        print("chatter from Python")
        print('{"answer": 1}', file=answer())
    out, err = capfd.readouterr()
    assert json.loads(out) == {"answer": 1}
    assert "chatter from C" in err and "chatter from Python" in err
    assert sys.stdout is not None
