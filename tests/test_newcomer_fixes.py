"""Issue 28: what a new user still broke, one test per item (each named for it, each failing before its fix)."""

from __future__ import annotations

import json
import re
import signal
import threading

import numpy as np
import pandas as pd
import pytest

from arecibo_casadi import cli, modal_analysis, original, solve_equilibrium, upgraded_as_built
from arecibo_casadi.errors import ConfigError


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_item1_ctrl_c_during_post_processing_is_exit_130_not_a_traceback(monkeypatch, capsys):
    """CasADi turns a KeyboardInterrupt inside an evaluation into NotImplementedError; after a recorded Ctrl-C the
    command still ends in exit 130 and one line naming the phase."""
    import importlib

    from arecibo_casadi.simulate import metrics

    sim_module = importlib.import_module("arecibo_casadi.simulate")

    def interrupted_time_series(*args, **kwargs):
        signal.raise_signal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None
        raise NotImplementedError("Wrong number or type of arguments for function 'Function_call'")

    monkeypatch.setattr(sim_module, "time_series_columns", interrupted_time_series)
    monkeypatch.setattr(metrics, "time_series_columns", interrupted_time_series)
    code = cli.main(["simulate", "--duration", "1"])
    line = _one_line(capsys.readouterr().err)
    assert code == 130 and "interrupted" in line and "post-processing" in line, line


def test_item1_ctrl_c_while_writing_names_the_complete_files(monkeypatch, tmp_path, capsys):
    """A Ctrl-C while --out is written is held until the file being written is complete, then exit 130 with the
    complete files named."""
    from arecibo_casadi.report import plotting

    real = plotting.simulation_figures

    def figures_then_ctrl_c(sim):
        signal.raise_signal(signal.SIGINT)  # held by the writer: nothing is raised here
        return real(sim)

    monkeypatch.setattr(plotting, "simulation_figures", figures_then_ctrl_c)
    code = cli.main(["simulate", "--duration", "1", "--out", str(tmp_path / "run")])
    line = _one_line(capsys.readouterr().err)
    assert code == 130 and "complete files" in line
    assert "summary.json" in line and "metrics.png" in line  # the first figure finished, then the Ctrl-C
    assert not (tmp_path / "run" / "towers.png").exists()


def test_item2_ctrl_c_on_a_failure_run_exits_130_with_the_time_reached(monkeypatch, capsys):
    from arecibo_casadi.simulate import integrators

    calls = {"n": 0}
    real = integrators.Runner.run

    def run(self, z0, P):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self, z0, P)

    monkeypatch.setattr(integrators.Runner, "run", run)
    argv = ["simulate", "--preset", "upgraded", "--break-cable", "T3:aux:1@0.5", "--duration", "2"]
    code = cli.main(argv + ["--output-step", "0.01"])
    line = _one_line(capsys.readouterr().err)
    assert code == 130 and "failure run interrupted at t =" in line, line


def test_item3_cache_clear_deletes_only_the_stores_own_entries(tmp_path, capsys, monkeypatch):
    mine = tmp_path / "notes.json"
    mine.write_text("{}")
    assert cli.main(["cache", "clear", "--cache-dir", str(tmp_path), "--store", "cases", "--yes"]) == 2
    assert "case store" in _one_line(capsys.readouterr().err) and mine.exists()
    store = tmp_path / "store"
    store.mkdir()
    (store / ".arecibo-case-store").touch()
    entry = store / ("0123456789abcdef01234567.json")
    entry.write_text("{}")
    (store / "mine.json").write_text("{}")
    monkeypatch.setattr("sys.stdin.isatty", lambda: False)
    assert cli.main(["cache", "clear", "--cache-dir", str(store), "--store", "cases"]) == 2  # not asked: --yes
    assert "--yes" in _one_line(capsys.readouterr().err) and entry.exists()
    assert cli.main(["cache", "clear", "--cache-dir", str(store), "--store", "cases", "--yes"]) == 0
    assert not entry.exists() and (store / "mine.json").exists()


def test_item4_a_failure_run_warns_above_breaking_strength_and_records_its_run(capsys):
    argv = ["simulate", "--preset", "upgraded", "--break-cable", "T3:aux:2@0.5", "--duration", "3", "--json"]
    assert cli.main(argv) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["status"] == "survived" and "above its breaking strength" in s["message"]
    assert any("T3:main" in w and "breaking strength" in w for w in s["warnings"])
    settings = s["provenance"]["settings"]["solver"]
    assert settings["breaks"] == ["T3:aux:2@0.5"] and settings["duration_s"] == 3.0
    assert settings["cascade"] is False and settings["thresholds"]["T3:main"] == 1.0
    assert cli.main([*argv[:-1], "--wind-speed", "5", "--json"]) == 0
    windy = json.loads(capsys.readouterr().out)["provenance"]["settings"]["solver"]["wind"]
    assert windy["mean"]["speed_m_s"] == 5.0 and settings["wind"]["mean"]["speed_m_s"] == 0.0


def test_item5_a_scheduled_and_a_threshold_break_at_one_step_count_once(capsys):
    """The report's case: the cascade breaks T3's auxiliaries before the scheduled break of one of them at 1 s;
    counted twice, the removal asked for 3 of the 2 there are (exit 2, naming a flag nobody gave)."""
    argv = ["simulate", "--preset", "upgraded", "--break-cable", "T3:aux:1@1", "--cascade"]
    assert cli.main(argv + ["--failure-threshold", "0.5", "--duration", "5", "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    broken: dict = {}
    for e in run["events"]:
        if "already broken" not in e["cause"]:
            tower, kind, n = e["cable"].split(":")
            broken[tower, kind] = broken.get((tower, kind), 0) + int(n)
    assert all(n <= (4 if kind == "main" else 2) for (_, kind), n in broken.items()), run["events"]


def test_item6_removing_every_cable_is_refused(capsys):
    argv = ["equilibrium"] + [a for t in ("T1", "T2", "T3") for a in ("--remove-cables", f"{t}:main:4")]
    assert cli.main(argv) == 2
    assert "no cable left" in _one_line(capsys.readouterr().err)


def test_item7_bdf_above_order_5_is_refused_up_front(capsys):
    assert cli.main(["simulate", "--integrator", "cvodes-bdf", "--max-order", "7"]) == 2
    assert "orders 1 to 5" in _one_line(capsys.readouterr().err)
    assert cli.main(["simulate", "--integrator", "cvodes-adams", "--max-order", "13"]) == 2
    assert "orders 1 to 12" in _one_line(capsys.readouterr().err)


def test_item8_estimates_come_from_the_real_structure_and_integrator():
    from arecibo_casadi.simulate import budget

    lumped, built = (
        budget.simulation(original(), 70, 0.1, "cvodes-bdf", False),
        budget.simulation(upgraded_as_built(), 70, 0.1, "cvodes-bdf", False),
    )
    assert budget.n_states(upgraded_as_built()) == 228 and built.time_s > 2.5 * lumped.time_s
    many = budget.simulation(original(), 600, 0.1, "cvodes-bdf", True, n_harmonics=5000)
    few = budget.simulation(original(), 600, 0.1, "cvodes-bdf", True, n_harmonics=200)
    assert many.time_s > 10 * few.time_s and many.time_s > 30
    assert budget.simulation(original(), 1, 1e-6, "cvodes-bdf", False).time_s > 30  # the 62 s of post-processing
    assert budget.settle(upgraded_as_built(), 100, 1).time_s > 100  # measured: 167 s


def test_item8_a_case_row_above_the_limits_is_refused_before_any_case_runs(tmp_path):
    from arecibo_casadi.sweep import run_sweep

    cases = pd.DataFrame({"wind_speed_m_s": [5.0], "duration_s": [1e9]})
    with pytest.raises(ConfigError, match="size limits"):
        run_sweep(cases, cache_dir=tmp_path, progress=False)


@pytest.mark.parametrize(
    "argv",
    [
        ["equilibrium", "--backstay-cables", "3", "--keff", "1e7"],
        ["equilibrium", "--tower-top-model", "exact", "--keff", "rigid"],
        ["equilibrium", "--cable-drag-law", "cross_flow"],
        ["equilibrium", "--cable-damping-law", "material"],
        ["optimise", "attachment", "--cable-damping-law", "material"],
        ["study", "list", "--quick"],
        ["cache", "list", "--limit", "-1"],
        ["sweep", "cases.csv", "--out", "r.csv", "--scheduler-timeout", "3"],
        ["sweep", "cases.csv", "--out", "r.csv", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
    ],
)
def test_item9_inert_flags_are_refused(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    pd.DataFrame({"wind_speed_m_s": [0.0], "dynamic": [False]}).to_csv(tmp_path / "cases.csv", index=False)
    assert cli.main(argv) == 2
    _one_line(capsys.readouterr().err)


def test_item10_one_slip_per_cable_and_a_slip_is_not_called_a_break(capsys):
    base = ["simulate", "--preset", "upgraded", "--duration", "3"]
    slips = [a for _ in range(3) for a in ("--socket-slip", "T3:aux:1@1.0:0.1:0.5")]
    assert cli.main(base + slips) == 2
    assert "at most 2 slip(s)" in _one_line(capsys.readouterr().err)
    assert cli.main(base + slips[:4]) == 0
    out = capsys.readouterr().out
    assert out.count("slips out of its socket") == 2 and "breaks" not in out


@pytest.mark.parametrize(
    "row, field",
    [
        ({"wind_speed_m_s": [0.0], "turbulence_intensity": [0.1]}, "turbulence_intensity"),
        ({"wind_speed_m_s": [5.0], "seed": [3]}, "seed"),
        ({"wind_speed_m_s": [0.0], "wind_direction_deg": [30.0]}, "wind_direction_deg"),
        ({"dynamic": ["maybe"]}, "dynamic"),
        ({"wind_speed_m_s": ["ten"]}, "wind_speed_m_s"),
        ({"duration_s": [-5.0]}, "duration_s"),
    ],
)
def test_item11_case_tables_get_the_command_lines_checks(row, field, tmp_path):
    from arecibo_casadi.sweep import run_sweep

    with pytest.raises(ConfigError, match=field):
        run_sweep(pd.DataFrame(row), cache_dir=tmp_path, progress=False)
    assert not list(tmp_path.glob("*.json"))


def test_item11_a_literal_nan_in_a_case_file_is_refused(tmp_path, capsys):
    (tmp_path / "c.csv").write_text("platform.mass_kg\nnan\n")
    assert cli.main(["sweep", str(tmp_path / "c.csv"), "--out", str(tmp_path / "r.csv")]) == 2
    assert "platform.mass_kg" in _one_line(capsys.readouterr().err)


def test_item12_the_height_mode_prints_what_it_holds():
    cfg = upgraded_as_built().replace(**{"network.tiedowns": "height", "network.temperature_change_k": 10.0})
    s = solve_equilibrium(cfg).summary()
    assert s["height_target_z_m"] == pytest.approx(s["cm_position_m"][2], abs=1e-6)


def test_item13_settle_output_step_must_divide_and_sample_the_run(capsys):
    assert cli.main(["settle", "--output-step", "7", "--duration", "50"]) == 2
    _one_line(capsys.readouterr().err)
    assert cli.main(["settle", "--output-step", "3", "--duration", "100"]) == 2
    assert "divisor" in _one_line(capsys.readouterr().err)


def test_item14_study_status_outside_the_repository_says_there_are_no_reports(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["study", "status"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("no reports in") and "stale" not in out


def test_item15_a_scheduler_not_used_is_said(tmp_path, capsys):
    from arecibo_casadi.sweep import run_sweep

    cases = pd.DataFrame({"wind_speed_m_s": [3.0], "dynamic": [False]})
    run_sweep(cases, cache_dir=tmp_path, progress=False, workers=1)
    capsys.readouterr()
    again = run_sweep(cases, cache_dir=tmp_path, progress=False, scheduler="tcp://127.0.0.1:9")
    assert again.cached.all() and "was not used" in capsys.readouterr().err


def test_item16_out_drops_stale_files_and_says_what_it_wrote(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["simulate", "--duration", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    assert cli.main(["simulate", "--duration", "1", "--out", str(out), "--format", "parquet"]) == 0
    err = capsys.readouterr().err
    assert "wrote" in err and "timeseries.parquet" in err and "removed stale: timeseries.csv" in err
    assert not (out / "timeseries.csv").exists() and (out / "timeseries.parquet").exists()


def test_item17_the_exit_code_tables_agree():
    assert "IPOPT" in cli.EXIT_CODES[3] and "IPOPT" not in cli.EXIT_CODES[4]


def test_item19_the_right_flag_is_named(capsys, tmp_path):
    for flag in ("--break-cable", "--socket-slip"):
        assert cli.main(["simulate", "--preset", "upgraded", flag, "T9:aux:1@1"]) == 2
        assert flag.lstrip("-") in _one_line(capsys.readouterr().err)
    argv = ["simulate", "--preset", "upgraded", "--cascade", "--out", str(tmp_path), "--format", "parquet"]
    assert cli.main(argv) == 2
    assert "give --out" not in _one_line(capsys.readouterr().err)


def test_item20_as_built_auxiliaries_by_their_printed_names(capsys):
    side_a = solve_equilibrium(upgraded_as_built().replace(**{"network.removed": ("T3:aux:a",)}))
    names = {g["cable"] for g in side_a.cables}
    assert "T3:aux:b" in names and "T3:aux:a" not in names
    by_count = solve_equilibrium(upgraded_as_built().replace(**{"network.removed": ("T3:aux:1",)}))
    assert "T3:aux:a" in {g["cable"] for g in by_count.cables}
    argv = ["simulate", "--preset", "upgraded_as_built", "--break-cable", "T3:aux:a@0.5", "--duration", "1"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "T3:aux:a breaks" in out and "amplif.:" in out
    assert re.search(r"T3:aux:a +0  \(no cable left", out), out


def test_item22_python_errors_name_their_argument(tmp_path, capsys):
    from arecibo_casadi import load_simulation

    with pytest.raises(ConfigError, match="config"):
        solve_equilibrium(None)
    modes = modal_analysis(original())
    for bad in (999, "heave", -1):
        with pytest.raises(ConfigError, match="mode index"):
            modes.plot(bad)
    argv = ["simulate", "--preset", "upgraded", "--break-cable", "T3:aux:1@0.5", "--duration", "1"]
    assert cli.main(argv + ["--out", str(tmp_path)]) == 0
    with pytest.raises(ConfigError, match="failure run"):
        load_simulation(tmp_path)


def test_item24_the_function_store_is_bounded(tmp_path, monkeypatch):
    import casadi as ca

    from arecibo_casadi.infra import fncache

    monkeypatch.setenv("ARECIBO_FUNCTION_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("ARECIBO_FUNCTION_CACHE_MAX_MB", "0.05")  # about 52 kB
    x = ca.SX.sym("x", 40)
    f = ca.Function("f", [x], [ca.sin(x) * ca.cos(x) + ca.exp(x)])
    for k in range(12):
        fncache.store("test", f"entry {k}", [f])
    sizes = [p.stat().st_size for p in fncache.entries()]
    assert sum(sizes) <= fncache.max_bytes() + max(sizes) and len(sizes) < 12
    assert fncache.load("test", "entry 11") is not None  # the newest is kept


def test_item24_no_temp_folders_left_in_the_system_temp(tmp_path):
    import tempfile

    assert str(tmp_path.parents[1]) in tempfile.gettempdir() or "system-tmp" in tempfile.gettempdir()


def test_issue24_height_mode_failure_run_holds_still_without_a_break():
    """Issue 24's bug: a failure run in the height mode used the set jack tension, not the equilibrium's, so the
    platform moved 0.41 m in 2 s with no break at all (simulate: 2.6e-13 m)."""
    from arecibo_casadi.simulate.failure import simulate_failure

    cfg = upgraded_as_built().replace(
        **{
            "network.tiedowns": "height",
            "network.temperature_change_k": 15.0,
            "network.backstay_expansion": True,
        }
    )
    run = simulate_failure(cfg, duration_s=2.0, output_step_s=0.1)
    motion = np.abs(run.states - run.states[:, :1]).max()
    assert motion < 1e-6, motion


def test_item18_optimise_says_what_is_infeasible_and_warns_at_a_bound(capsys):
    assert cli.main(["optimise", "attachment", "--safety-factor", "100"]) == 2  # issue 38 item 5: bad input
    assert "infeasible: safety factor 100 allows" in capsys.readouterr().err
    assert cli.main(["optimise", "attachment", "--max-radius", "39", "--json"]) == 0
    assert "upper bound" in json.loads(capsys.readouterr().out)["warnings"][0]
