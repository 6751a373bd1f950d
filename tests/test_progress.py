"""The lazy progress bar: nothing (not even tqdm's import) before its delay, tqdm's bar after it."""

from __future__ import annotations

import subprocess
import sys

from arecibo_casadi.infra.progress import LazyBar


def test_a_bar_within_its_delay_never_imports_tqdm():
    code = (
        "import sys\n"
        "from arecibo_casadi.infra.progress import LazyBar\n"
        "bar = LazyBar(10, 'x', 'step', delay_s=60)\n"
        "bar.update(5); bar.set_postfix_str('half'); bar.close()\n"
        "print('tqdm' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False" and out.stderr == ""


def test_a_bar_past_its_delay_shows_every_unit_done(capsys):
    bar = LazyBar(10, "work", "step", delay_s=0.0)
    bar.update(3)
    bar.set_postfix_str("three")
    bar.update(7)
    bar.close()
    err = capsys.readouterr().err
    assert "work" in err and "10/10" in err and bar.n == 10
