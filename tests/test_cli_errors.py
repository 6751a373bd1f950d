"""The error boundary of the command line (issue 11): every exit code of `arecibo --help` has a test here, and
every user error is one line, never a traceback. docs/failure_modes.md lists each case and names its test."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from arecibo_casadi import cli
from arecibo_casadi.errors import AreciboError, ConvergenceError


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def _replace_command(monkeypatch, name: str, func) -> None:
    """Make subcommand ``name`` run ``func(args)`` (to drive an exit path on purpose)."""
    parser = cli.build_parser()
    parser._subparsers._group_actions[0].choices[name].set_defaults(func=func)
    monkeypatch.setattr(cli, "build_parser", lambda command=None: parser)


def test_exit_codes_are_documented_in_help(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for code in cli.EXIT_CODES:
        assert f"  {code:>3}  " in out
    assert "T1 on +X" in out and "blows toward" in out


def test_exit_0_and_version(capsys):
    assert cli.main(["equilibrium"]) == 0
    assert cli.main(["--version"]) == 0
    assert "arecibo_casadi" in capsys.readouterr().out


def test_exit_1_is_a_bug_with_its_traceback():
    """An unexpected exception is a bug: the traceback is printed and the process exits 1."""
    code = (
        "import sys; from arecibo_casadi import cli\n"
        "def boom(args): raise RuntimeError('a bug')\n"
        "cli.cmd_equilibrium = boom\n"
        "sys.exit(cli.main(['equilibrium']))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "RuntimeError: a bug" in r.stderr


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["equilibrium", "--attach-radius", "300"], "platform.attach_radius_m"),
        (["equilibrium", "--elements", "0"], "n_elements"),
        (["equilibrium", "--bogus"], "unrecognized arguments: --bogus"),
        (["simulate", "--duration", "-1"], "duration_s"),
        (["optimise", "attachment", "--directions", "0,,30"], "no empty entry"),
        (["optimise", "attachment", "--directions", "0,30,0"], "twice"),
        (["modal", "--modes", "0"], "--modes"),
        (["study", "nonsense"], "study"),
        (["study", "modal", "--workers", "2"], "unrecognized arguments: --workers"),
    ],
)
def test_exit_2_bad_input_is_one_line(capsys, tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)  # a study refused after its folder check leaves an empty arecibo-results/NAME
    assert cli.main(argv) == 2
    assert needle in _one_line(capsys.readouterr().err)


def test_exit_2_output_folder_problems_before_anything_runs(tmp_path, capsys, monkeypatch):
    """An existing file, a folder under /proc, a folder that cannot be written: one line, exit 2, and the
    computation is never started."""
    import importlib

    # the module (arecibo_casadi.simulate as an attribute is the function the package exports)
    simulate_module = importlib.import_module("arecibo_casadi.simulate")

    def never(*a, **k):
        raise AssertionError("the run started before its output folder was checked")

    monkeypatch.setattr(simulate_module, "simulate", never)
    a_file = tmp_path / "file"
    a_file.write_text("x")
    for target, needle in ((a_file, "existing file"), ("/proc/arecibo-out", "can be created")):
        assert cli.main(["simulate", "--duration", "2", "--out", str(target)]) == 2
        assert "--out" in _one_line(capsys.readouterr().err) and needle
    for argv in (["modal", "--out", str(a_file)], ["study", "wind_speed", "--quick", "--out", str(a_file)]):
        assert cli.main(argv) == 2
        assert "--out" in _one_line(capsys.readouterr().err)
    args = ["study", "wind_speed", "--quick", "--out", str(tmp_path / "o"), "--cache-dir", str(a_file)]
    assert cli.main(args) == 2
    assert "cache_dir" in _one_line(capsys.readouterr().err)


def test_exit_2_read_only_folder(tmp_path, capsys):
    """Root writes through permissions, so as root the read-only place is sysfs (Operation not permitted)."""
    if os.geteuid() == 0:
        target = "/sys/arecibo-out"
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        target = str(ro / "x")
    assert cli.main(["simulate", "--duration", "2", "--out", target]) == 2
    assert "--out" in _one_line(capsys.readouterr().err)


def test_jit_builds_in_the_cache_never_in_the_current_folder(tmp_path, monkeypatch):
    """rk4 --jit compiles its step (and the run's outputs) into ARECIBO_JIT_DIR/compiled once: a second process loads
    the libraries (the files are not rebuilt), the current folder stays empty, and a build folder left by a dead
    process is removed."""
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    jit_dir = tmp_path / "jit"
    stale = jit_dir / "compiled" / "build-999999999-xyz"
    stale.mkdir(parents=True)
    (stale / "f.c").write_text("left by a killed run")
    work = tmp_path / "cwd"
    work.mkdir()
    env = dict(os.environ, ARECIBO_JIT_DIR=str(jit_dir))
    cmd = [sys.executable, "-m", "arecibo_casadi", "simulate", "--integrator", "rk4", "--jit", "--duration", "1"]
    r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert list(work.iterdir()) == []
    assert not stale.exists()
    (lib,) = (jit_dir / "compiled").glob("fn-rk4_step-*.so")
    (outputs,) = (jit_dir / "compiled").glob("fn-outputs-*.so")  # the run's metrics, compiled with its integrator
    built = lib.stat().st_mtime_ns, outputs.stat().st_mtime_ns
    r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert sorted(q.name for q in (jit_dir / "compiled").iterdir()) == sorted([lib.name, outputs.name])
    assert (lib.stat().st_mtime_ns, outputs.stat().st_mtime_ns) == built  # loaded, not compiled again
    assert list(work.iterdir()) == []


def test_exit_2_unreachable_scheduler_within_the_timeout(tmp_path, capsys):
    pytest.importorskip("distributed")
    t0 = time.perf_counter()
    args = ["--quick", "--out", str(tmp_path / "o"), "--cache-dir", str(tmp_path / "c")]
    assert cli.main(["study", "wind_speed", *args, "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "2"]) == 2
    assert "none answered within 2 s" in _one_line(capsys.readouterr().err)
    assert time.perf_counter() - t0 < 20
    assert cli.main(["study", "wind_speed", *args, "--scheduler", "localhost"]) == 2
    assert "tcp://" in _one_line(capsys.readouterr().err)


def test_exit_2_runs_above_the_size_limits(capsys):
    for argv in (
        ["simulate", "--duration", "1e9"],
        ["simulate", "--output-step", "1e-6"],
        ["settle", "--duration", "1e12"],
        ["modal", "--elements", "200"],
    ):
        assert cli.main(argv) == 2, argv
        line = _one_line(capsys.readouterr().err)
        assert "over the limits" in line and "--force" in line


def test_exit_3_no_equilibrium(monkeypatch, capsys):
    import arecibo_casadi.equilibrium as equilibrium

    def fails(*a, **k):
        raise ConvergenceError("equilibrium not found", residual_norm=0.5, iterations=60)

    monkeypatch.setattr(equilibrium, "solve_equilibrium", fails)
    assert cli.main(["equilibrium"]) == 3
    assert "residual_norm=5.000e-01" in _one_line(capsys.readouterr().err)


def test_exit_3_ipopt_finds_no_optimum(monkeypatch, capsys):
    """Safety factor 2 is infeasible for the original (it runs at 1.49 at rest): with the infeasibility diagnosis
    (exit 2, issue 38 item 5) taken out, IPOPT's own failure is exit 3 with its status printed."""
    from arecibo_casadi import optimise

    monkeypatch.setattr(optimise, "_check_feasible_tension", lambda *a: None)
    assert cli.main(["optimise", "attachment", "--safety-factor", "2"]) == 3
    assert "IPOPT" in _one_line(capsys.readouterr().err)


def test_exit_4_other_package_errors(monkeypatch, capsys):
    def other(args):
        raise AreciboError("something the package could not do")

    _replace_command(monkeypatch, "equilibrium", other)
    assert cli.main(["equilibrium"]) == 4
    assert "could not do" in _one_line(capsys.readouterr().err)


def test_exit_5_integration_failure_with_time_reached(capsys):
    assert cli.main(["simulate", "--integrator", "rk4", "--step", "0.05", "--duration", "5", "--wind-speed", "5"]) == 5
    assert "time reached" in _one_line(capsys.readouterr().err)


def test_exit_6_a_finished_run_is_never_lost(tmp_path, capsys, monkeypatch):
    """The folder passes its check but fails when written: the results go to a fresh folder, which is named."""
    from arecibo_casadi.simulate import Simulation

    real_save = Simulation.save
    calls = []

    def save_fails_once(self, out_dir, fmt="csv"):
        calls.append(out_dir)
        if len(calls) == 1:
            raise OSError(28, "No space left on device")
        return real_save(self, out_dir, fmt)

    monkeypatch.setattr(Simulation, "save", save_fails_once)
    assert cli.main(["simulate", "--duration", "2", "--out", str(tmp_path / "run"), "--json"]) == 6
    captured = capsys.readouterr()
    json.loads(captured.out)  # the summary is still printed
    line = _one_line(captured.err)
    fallback = line.rsplit(" ", 1)[-1]
    assert "No space left" in line and os.path.exists(os.path.join(fallback, "summary.json"))


@pytest.mark.study  # runs a study end to end in quick mode
def test_exit_7_study_with_failed_cases_and_keep_going(tmp_path, monkeypatch, capsys):
    import arecibo_casadi.sweep as sweep

    real = sweep.run_case

    def fail_the_windiest(row):
        out = real(row)
        if row.get("wind_speed_m_s") == 30.0:
            out["error"] = "IntegrationError: made to fail by the test"
        return out

    monkeypatch.setattr(sweep, "run_case", fail_the_windiest)
    args = ["--quick", "--out", str(tmp_path / "o"), "--cache-dir", str(tmp_path / "c"), "--workers", "1"]
    assert cli.main(["study", "wind_speed", *args]) == 7
    assert "1 of 4 case(s) failed" in capsys.readouterr().err
    assert cli.main(["study", "wind_speed", *args, "--keep-going"]) == 0


def test_exit_130_interrupt_mapping(monkeypatch, capsys):
    from arecibo_casadi.infra.interrupt import Interrupted
    from arecibo_casadi.sweep import SweepInterrupted

    for exc, needle in (
        (KeyboardInterrupt(), "interrupted"),
        (Interrupted("rk4 run", 12.5), "interrupted at t = 12.5 s"),
        (SweepInterrupted(3, 10, "/tmp/cases"), "kept 3 of 10 cases in /tmp/cases; rerun to resume"),
    ):

        def raiser(args, exc=exc):
            raise exc

        _replace_command(monkeypatch, "equilibrium", raiser)
        assert cli.main(["equilibrium"]) == 130
        assert needle in _one_line(capsys.readouterr().err)


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv",
    [
        # CVODES (C++ inside); 1000 s (about 40 s here) so that the Ctrl-C at 5 s comes during the run
        ["simulate", "--elements", "20", "--wind-speed", "10", "--integrator", "cvodes-bdf", "--duration", "1000"],
        # the compiled adaptive Radau, the default (C inside, called through ctypes); 3000 s (about 20 s of integration
        # here) so that the Ctrl-C at 5 s comes during the run, not after it, on a machine whose loop is compiled
        ["simulate", "--elements", "40", "--wind-speed", "10", "--duration", "3000", "--output-step", "0.5", "--force"],
        ["simulate", "--elements", "20", "--wind-speed", "10", "--integrator", "scipy-radau", "--duration", "200"],
        ["settle", "--elements", "10", "--duration", "1000", "--force"],
    ],
)
def test_exit_130_ctrl_c_during_a_run(argv):
    proc = subprocess.Popen(
        [sys.executable, "-m", "arecibo_casadi", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "SystemError" not in err
    # on a machine whose cache has no compiled loop for this shape yet, the Ctrl-C comes while it is compiled: the
    # line then names that phase (the same clean exit); otherwise it names the time the run reached
    compiling = "--integrator" not in argv and argv[0] == "simulate" and "interrupted during building the graph" in err
    assert "interrupted at t = " in err or compiling, err


def test_exit_141_closed_pipe_is_quiet():
    r = subprocess.run(
        ["bash", "-c", f"{sys.executable} -m arecibo_casadi modal --modes 40 | head -1; echo ${{PIPESTATUS[0]}}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 2 and lines[-1] in ("0", "141"), r.stdout  # 0 if everything fitted the pipe's buffer
    assert r.stderr == ""


def test_exit_141_when_the_pipe_closes_early(monkeypatch):
    """A write into a closed pipe inside the command: exit 141 and nothing on stderr."""

    def closed(args):
        raise BrokenPipeError

    _replace_command(monkeypatch, "equilibrium", closed)
    monkeypatch.setattr(cli, "_quiet_stdout", lambda: None)
    assert cli.main(["equilibrium"]) == 141


# --------------------------------------------------------------------------- warnings


def test_warning_cable_above_breaking_strength(capsys):
    assert cli.main(["equilibrium", "--platform-mass", "1.2e6"]) == 0
    assert "of its breaking strength" in capsys.readouterr().out
    assert cli.main(["equilibrium", "--platform-mass", "1.2e6", "--json"]) == 0
    warnings = json.loads(capsys.readouterr().out)["warnings"]
    assert len(warnings) == 3 and all("1.103 of its breaking strength" in w for w in warnings)


def test_warnings_slack_element_and_platform_below_the_dish():
    from arecibo_casadi import original, solve_equilibrium
    from arecibo_casadi.report.checks import dish_surface_z_m, equilibrium_warnings

    eq = solve_equilibrium(original())
    assert equilibrium_warnings(eq) == []
    tensions = eq.tensions_n.copy()
    tensions[1, 2] = -1.0
    assert any("1 slack element" in w for w in equilibrium_warnings(dataclasses.replace(eq, tensions_n=tensions)))
    low = eq.cm_position_m.copy()
    low[2] = 3.0
    assert any("below the reflector" in w for w in equilibrium_warnings(dataclasses.replace(eq, cm_position_m=low)))
    # the dish: 305 m across, radius of curvature 265 m, lowest point at the origin
    assert dish_surface_z_m(0.0) == 0.0 and dish_surface_z_m(152.5) == pytest.approx(265 - np.sqrt(265**2 - 152.5**2))


def test_warnings_unsettled_settle_runs(capsys):
    """A short settle with the thesis's damping is still moving; a huge added damping freezes the platform at its
    release height, which looks settled but is far from the equilibrium: both say so."""
    assert cli.main(["settle", "--duration", "10", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert not s["settled"] and any("not settled" in w for w in s["warnings"])
    assert cli.main(["settle", "--duration", "20", "--extra-damping", "1e9", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["late_peak_to_peak_z_m"] < 1e-3 and s["distance_from_equilibrium_m"] > 10
    assert any("not at equilibrium" in w for w in s["warnings"])
    assert cli.main(["settle", "--duration", "300", "--extra-damping", "0.5", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["settled"] and s["warnings"] == [] and s["distance_from_equilibrium_m"] < 1e-6


def test_settle_honours_duration_and_wind(capsys):
    """settle(duration_s=70) integrates 70 s, not 100; --wind-speed reaches the run."""
    assert cli.main(["settle", "--duration", "70", "--extra-damping", "0.5", "--json"]) == 0
    calm = json.loads(capsys.readouterr().out)
    assert calm["duration_s"] == 70.0
    assert cli.main(["settle", "--duration", "70", "--extra-damping", "0.5", "--wind-speed", "30", "--json"]) == 0
    windy = json.loads(capsys.readouterr().out)
    assert windy["wind_speed_m_s"] == 30.0 and windy["final_cm_m"][0] > calm["final_cm_m"][0] + 1e-3


@pytest.mark.study  # runs a study end to end in quick mode
def test_study_writes_to_its_own_folder_and_removes_stale_files(tmp_path, monkeypatch, capsys):
    """`arecibo study NAME` defaults to arecibo-results/NAME (never docs/results); a rerun into a folder says what
    it replaces and removes the files its previous run wrote that this one did not."""
    monkeypatch.chdir(tmp_path)
    assert cli.main(["study", "wind_direction", "--quick", "--workers", "1", "--cache-dir", "c"]) == 0
    folder = tmp_path / "arecibo-results" / "wind_direction"
    assert (folder / "wind_direction.md").exists()
    out = capsys.readouterr().out
    assert "wind_direction: wrote" in out
    manifest = json.loads((folder / ".wind_direction.manifest.json").read_text())
    stale = folder / "old_figure.png"
    stale.write_text("from an older version")
    manifest["files"].append("old_figure.png")
    (folder / ".wind_direction.manifest.json").write_text(json.dumps(manifest))
    other = folder / "not_ours.txt"
    other.write_text("another study's file")
    assert cli.main(["study", "wind_direction", "--quick", "--workers", "1", "--cache-dir", "c"]) == 0
    out = capsys.readouterr().out
    assert "replacing" in out and "removed 1 stale: old_figure.png" in out
    assert not stale.exists() and other.exists()
    assert manifest["code_fingerprint"] and "arecibo study wind_direction" in manifest["command"]


def test_study_all_passes_sweep_options_to_the_sweep_studies_only(monkeypatch):
    import arecibo_casadi.studies as studies

    seen = {}
    monkeypatch.setattr(studies, "run_study", lambda name, argv: seen.setdefault(name, argv) and 0)
    assert cli.main(["study", "all", "--quick", "--workers", "2", "--cache-dir", "c", "--keep-going"]) == 0
    assert seen["settle"] == ["--quick"] and seen["cases"] == ["--quick"]
    assert seen["wind_speed"] == ["--quick", "--workers", "2", "--cache-dir", "c", "--keep-going"]


def test_jit_without_a_compiler_is_one_line(monkeypatch, capsys):
    monkeypatch.setenv("CC", "/nonexistent/arecibo-test-cc")
    assert cli.main(["simulate", "--integrator", "rk4", "--jit", "--duration", "1"]) == 2
    assert "no C compiler" in _one_line(capsys.readouterr().err)


@pytest.mark.study  # runs a study end to end in quick mode
def test_two_studies_cannot_write_into_one_folder_at_once(tmp_path):
    """What a study wrote is told by the files that changed while it ran, so a second writer is refused before it
    runs (exit 2), and a lock left by a dead process is taken over."""
    import os

    from arecibo_casadi.errors import ConfigError
    from arecibo_casadi.report.folders import ReportFolder

    lock = tmp_path / ReportFolder.LOCK
    lock.write_text("1 peers\n")  # process 1 is alive on every Linux machine
    with pytest.raises(ConfigError, match=r"peers \(process 1\) is"):
        with ReportFolder(tmp_path, "modal", "arecibo study modal"):
            pass
    lock.write_text("999999999 peers\n")  # no such process: a stale lock
    with ReportFolder(tmp_path, "modal", "arecibo study modal") as rf:
        assert lock.read_text().split()[0] == str(os.getpid())
        (tmp_path / "modal.md").write_text("# m\n")
        with ReportFolder(tmp_path, "inner", "arecibo study inner"):  # the same process: re-entrant
            pass
        assert lock.exists()
    assert not lock.exists() and rf.written == ["modal.md"]
    assert cli.main(["study", "modal", "--quick", "--out", str(tmp_path)]) == 0  # the folder is free again


def test_a_script_report_takes_the_folder_lock_and_shows_in_the_status(tmp_path, capsys):
    """The scripts under studies/ and benchmarks/ write through outputs.write_report: refused (one line, exit 2,
    nothing run) while another writer holds the folder; afterwards a manifest that `arecibo study status` lists
    as fresh, and a stamped report."""
    from arecibo_casadi.report.folders import ReportFolder, study_status, write_report

    ran = []

    def run():
        ran.append(1)
        (tmp_path / "bench.md").write_text("# bench\n\nnumbers\n")
        return 0

    (tmp_path / ReportFolder.LOCK).write_text("1 peers\n")  # process 1 is alive: another writer
    assert write_report(tmp_path, "bench", "benchmarks/bench.py", ["--quick"], run) == 2
    assert ran == [] and "peers (process 1)" in _one_line(capsys.readouterr().err)
    (tmp_path / ReportFolder.LOCK).unlink()
    assert write_report(tmp_path, "bench", "benchmarks/bench.py", ["--quick"], run) == 0
    (row,) = [r for r in study_status(tmp_path, ["modal"]) if r["study"] == "bench"]
    assert row["status"] == "fresh"
    assert "_Generated by `python benchmarks/bench.py --quick`" in (tmp_path / "bench.md").read_text()
    assert not (tmp_path / ReportFolder.LOCK).exists()


@pytest.mark.parametrize(
    "argv, named",
    [
        (["equilibrium", "--preset", "original", "--preset", "upgraded"], "--preset is given 2 times"),
        (["equilibrium", "--keff", "rigid", "--keff=1e7"], "--keff is given 2 times"),
        (["equilibrium", "--remove-cables", "T3:aux:1", "--remove-cables", "T3:aux:1"], "--remove-cables T3:aux:1"),
        (
            ["simulate", "--duration", "2", "--break-cable", "T3:aux:1@1", "--break-cable", "T3:aux:1@1"],
            "--break-cable",
        ),
        (["--version", "extra"], "--version takes nothing after it"),
    ],
)
def test_a_repeated_flag_or_value_is_refused_in_one_line(capsys, argv, named):
    """Issue 38 item 4: argparse keeps the last of two single-valued flags, and repeated removals or breaks took a
    second cable; each is refused, exit 2, one line naming the flag."""
    from arecibo_casadi.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert named in err and len(err.splitlines()) == 1, err


def test_a_repeated_removal_or_break_is_refused_on_every_face():
    """The same rule where text becomes a configuration (files, case tables, JSON: ``from_dotted``) and in
    simulate_failure's events."""
    from arecibo_casadi import ConfigError, original
    from arecibo_casadi.config.files import from_dotted
    from arecibo_casadi.simulate.failure import CableBreak, simulate_failure

    with pytest.raises(ConfigError, match="each removal once"):
        from_dotted(original(), {"network.removed": ["T3:main:1", "T3:main:1"]})
    with pytest.raises(ConfigError, match="each removal once"):
        from_dotted(original(), {"network.removed": "T3:main:1; T3:main:1"})  # a case table's cell
    assert from_dotted(original(), {"network.removed": ["T3:main:2"]}).network.removed == ("T3:main:2",)
    twice = [CableBreak.parse("T3:main:1@1"), CableBreak.parse("T3:main:1@1")]
    with pytest.raises(ConfigError, match="each break once"):
        simulate_failure(original(), breaks=twice, duration_s=2.0)


def test_modal_more_modes_than_exist_is_said(capsys):
    """Issue 38 item 9: ``--modes`` above what the model has shows them all and says so (it was quiet)."""
    from arecibo_casadi.cli import main

    assert main(["modal", "--elements", "2", "--modes", "1000"]) == 0
    captured = capsys.readouterr()
    assert "asks for more modes than the model has: all 15 shown" in captured.err


@pytest.mark.parametrize(
    "argv, says",
    [
        (
            ["calibrate", "studies"],
            "observations = 'studies' is invalid: must be an existing TOML file (this is a folder)",
        ),
        (["calibrate", "no-such.toml"], "(there is none)"),
        (
            ["equilibrium", "--config", "studies"],
            "--config = 'studies' is invalid: must be an existing TOML or JSON file (this is a folder)",
        ),
        (
            ["simulate", "--preset", "as_observed_2020", "--tiedowns", "locked", "--track", "studies"],
            "--track = 'studies'",
        ),
        (["sweep", "studies", "--out", "r.csv"], "CASES = 'studies' is invalid: must be an existing CSV file of cases"),
        (
            ["cache", "list", "--cache-dir", "README.md"],
            "--cache-dir = 'README.md' is invalid: must be an existing case store (a folder) (this is a file)",
        ),
        (
            ["study", "status", "--out", "no-such-folder"],
            "--out = 'no-such-folder' is invalid: must be an existing report folder (there is none)",
        ),
    ],
)
def test_every_path_argument_is_checked_in_one_line(monkeypatch, capsys, argv, says):
    """Issue 38 item 3: a folder where a file is meant (a traceback before), a file where a folder is meant (exit 0
    with '0 stored cases' before), a missing folder (exit 0 before): exit 2, one line naming the argument."""
    from pathlib import Path

    from arecibo_casadi.cli import main

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1, err


def test_a_refused_study_leaves_no_folder_behind(tmp_path, capsys):
    """Issue 38 item 3: `study --out X` refused (here --workers 0) left an empty X/."""
    from arecibo_casadi.cli import main

    assert main(["study", "wind_speed", "--out", str(tmp_path / "new"), "--workers", "0"]) == 2
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize(
    "table, says",
    [
        ("preset,wind_speed_m_s,duration_s\noriginal,5,-5\n", "duration_s = -5.0 is invalid"),
        ("preset,wind_speed_m_s\noriginal,5,7\n", "line 2 has 3 cells where the header has 2"),
        ("preset,wind_speed_m_s\n", "a header, no case"),
    ],
)
def test_a_case_table_is_refused_naming_what_is_wrong(tmp_path, capsys, table, says):
    """Issue 38 item 5: these were refused as `statistics_from_s = 0.0`, `preset = 5` and 'a non-empty pandas
    DataFrame'."""
    from arecibo_casadi.cli import main

    (tmp_path / "cases.csv").write_text(table)
    assert main(["sweep", str(tmp_path / "cases.csv"), "--out", str(tmp_path / "r.csv")]) == 2
    assert says in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "cases.csv"), "--out", ""]) == 2
    assert "(it is empty)" in capsys.readouterr().err


def test_repeated_rows_of_a_sweep_are_computed_once_and_said(tmp_path, capsys):
    """Issue 38 item 4: two identical rows were computed twice without a word."""
    import pandas as pd

    from arecibo_casadi.sweep import run_sweep

    cases = pd.DataFrame({"preset": ["original"] * 3, "platform.mass_kg": [6e5, 7e5, 6e5], "dynamic": [False] * 3})
    out = run_sweep(cases, workers=1, cache_dir=tmp_path / "store", progress=False, description="dup")
    assert "dup: 1 repeated case(s) computed once (row 2 = row 0)" in capsys.readouterr().err
    assert out.loc[2, "static_cm_z_m"] == out.loc[0, "static_cm_z_m"] != out.loc[1, "static_cm_z_m"]


def test_small_ones_of_the_third_pass(tmp_path, capsys):
    """Issue 38 item 9: a case table's turbulence_intensity 0 (the CLI refuses it) and spectral's are refused by the
    Turbulence itself; the settle's table prints 6 digits, not 16; `cache list` says what each entry is and flags
    one that is no case; the calibration says what it fits before it starts."""
    import json

    import pandas as pd

    from arecibo_casadi import ConfigError
    from arecibo_casadi.cli import main
    from arecibo_casadi.model.wind import Turbulence
    from arecibo_casadi.sweep import run_sweep

    with pytest.raises(
        ConfigError, match=r"turbulence.intensity = 0.0 is invalid: must be a finite number in \(0, 1\]"
    ):
        Turbulence(intensity=0.0)
    assert main(["spectral", "--wind-speed", "10", "--turbulence-intensity", "0"]) == 2
    capsys.readouterr()
    assert main(["settle", "--elements", "2", "--duration", "10"]) == 0
    settle = capsys.readouterr().out
    assert "late_peak_to_peak_z_m" in settle and not any(len(w) > 14 and "." in w for w in settle.split()), settle
    store = tmp_path / "store"
    cases = pd.DataFrame({"preset": ["original"], "platform.mass_kg": [6e5], "dynamic": [False]})
    run_sweep(cases, workers=1, cache_dir=store, progress=False)
    (store / ("0" * 24 + ".json")).write_text('{"spec": ')
    assert main(["cache", "list", "--store", "cases", "--cache-dir", str(store)]) == 0
    listing = capsys.readouterr().out
    assert "original, static, 0 m/s, changed: platform.mass_kg" in listing and "NOT A CASE" in listing
    obs = Path(__file__).parent / "data" / "calibrate_mass.toml"
    assert main(["calibrate", str(obs), "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith("arecibo: calibrating 1 field(s)") and json.loads(captured.out)


def test_each_error_class_carries_a_documented_exit_code():
    """Issue 34 item 6: the command's error boundary is one except; the codes it returns are the classes' own, and
    each is one that `arecibo --help` documents."""
    from arecibo_casadi import errors
    from arecibo_casadi.cli import EXIT_CODES

    classes = [errors.AreciboError, errors.ConfigError, errors.ConvergenceError, errors.IntegrationError]
    assert [c.exit_code for c in classes] == [4, 2, 3, 5]
    assert all(c.exit_code in EXIT_CODES for c in classes)
