"""Sweep engine: local processes and Dask give the same results, finished cases are stored and reused,
an interrupted sweep resumes, a failing case is recorded without stopping the sweep."""

import json
import math

import pandas as pd
import pytest

from arecibo_casadi.errors import ConfigError
from arecibo_casadi.sweep import (
    SweepInterrupted,
    case_key,
    case_spec,
    preset_where_missing,
    run_case,
    run_sweep,
    validate_cases,
)


def _cases():
    return pd.DataFrame(
        {
            "label": ["calm", "breeze", "heavy"],
            "wind_speed_m_s": [0.0, 5.0, 10.0],
            "platform.mass_kg": pd.Series([None, None, 8.0e5], dtype=object),  # None: the preset's value
            "duration_s": 2.0,
        }
    )


def test_local_sweep_matches_single_cases_and_is_cached(tmp_path):
    res = run_sweep(_cases(), workers=2, cache_dir=tmp_path, progress=False)
    assert list(res.label) == ["calm", "breeze", "heavy"]
    assert (res.error == "").all() and not res.cached.any()
    direct = run_case(_cases().iloc[2].to_dict())
    assert res.error_in_fp_m_avg.iloc[2] == pytest.approx(direct["error_in_fp_m_avg"], rel=1e-12)
    assert res.static_error_in_fp_m.iloc[1] > 0 and res.static_error_in_fp_m.iloc[0] == 0.0
    assert len(list(tmp_path.glob("*.json"))) == 3
    again = run_sweep(_cases(), workers=2, cache_dir=tmp_path, progress=False)
    assert again.cached.all()
    pd.testing.assert_series_equal(again.error_in_fp_m_avg, res.error_in_fp_m_avg)


def test_interrupted_sweep_resumes(tmp_path):
    cases = _cases()
    run_sweep(cases.iloc[:1], workers=1, cache_dir=tmp_path, progress=False)  # "interrupted" after one case
    res = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert list(res.cached) == [True, False, False]


def test_failing_case_is_recorded_counted_and_not_stored(tmp_path, monkeypatch):
    """A case that fails while running (here: an integration failure made on purpose; an output step that does not
    divide its duration is refused before any case runs, issue 28) is recorded with its error, counted in
    attrs["n_failed"], not stored, and does not stop the sweep."""
    import importlib

    from arecibo_casadi.errors import IntegrationError

    module = importlib.import_module("arecibo_casadi.simulate")
    real = module.simulate

    def failing(config, wind, duration_s, **kwargs):
        if duration_s == 3.0:
            raise IntegrationError("made to fail", time_reached_s=1.0)
        return real(config, wind, duration_s, **kwargs)

    monkeypatch.setattr(module, "simulate", failing)
    cases = pd.DataFrame({"wind_speed_m_s": 5.0, "duration_s": [2.0, 3.0], "output_step_s": 0.1})
    res = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert res.error.iloc[0] == ""
    assert "made to fail" in res.error.iloc[1]
    assert res.attrs["n_failed"] == 1
    assert len(list(tmp_path.glob("*.json"))) == 1  # failures are retried, not stored


def test_an_invalid_configuration_is_refused_before_any_case_runs(tmp_path):
    cases = pd.DataFrame({"platform.attach_radius_m": [38.01, 500.0], "wind_speed_m_s": 5.0, "dynamic": False})
    with pytest.raises(ConfigError, match="row 1: platform.attach_radius_m"):
        run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert not list(tmp_path.glob("*.json"))


def test_run_columns_a_simulation_would_refuse_are_refused_before_any_case_runs(tmp_path):
    """An unknown integrator, a jit the integrator cannot take, a jit that is not a bool, a tolerance out of (0, 1)
    or given to a fixed-step integrator, a step below 0, above the output step or given to an adaptive integrator,
    an order that is not a whole number, above the integrator's or given to one without: refused up front, by
    row."""
    for extra, match in (
        ({"integrator": ["rk4", "rk5"]}, "row 1: integrator"),
        ({"integrator": "cvodes-bdf", "jit": [False, True]}, "row 1: jit"),
        ({"jit": [False, "yes"]}, "row 1: jit"),
        ({"integrator": "radau5-adaptive", "rtol": [1e-6, 2.0]}, "row 1: rtol"),
        ({"integrator": "radau5-adaptive", "atol": [1e-8, -1.0]}, "row 1: atol"),
        ({"rtol": [math.nan, 1e-6]}, "row 1: rtol"),  # the default rk4 is fixed-step: no tolerances
        ({"step_s": [0.01, -0.01]}, "row 1: step_s"),
        ({"step_s": [0.01, 0.5]}, "row 1: step_s"),  # above the output step
        ({"integrator": "radau5-adaptive", "step_s": [math.nan, 0.01]}, "row 1: step_s"),  # adaptive: tolerances
        ({"integrator": "cvodes-bdf", "max_order": [3, 2.5]}, "row 1 column 'max_order'"),
        ({"integrator": "cvodes-bdf", "max_order": [3, 6]}, "row 1: max_order"),  # BDF at most 5
        ({"integrator": ["cvodes-bdf", "radau5-adaptive"], "max_order": 3}, "row 1: max_order"),
    ):
        cases = pd.DataFrame({"wind_speed_m_s": [5.0, 5.0], "duration_s": 1.0, **extra})
        with pytest.raises(ConfigError, match=match):
            run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert not list(tmp_path.glob("*.json"))


def test_a_case_tables_step_and_order_are_the_runs(tmp_path):
    """``step_s`` (fixed-step) and ``max_order`` (CVODES) reach the run: the same numbers as simulate given them,
    and other numbers than the integrator's defaults."""
    from arecibo_casadi import SteadyWind, original, simulate, solve_equilibrium

    eq0 = solve_equilibrium(original())
    wind = SteadyWind(speed_m_s=10.0)
    for extra, kwargs in (
        ({"integrator": "rk4", "step_s": 0.01}, {"integrator": "rk4", "step_s": 0.01}),
        ({"integrator": "cvodes-bdf", "max_order": 2}, {"integrator": "cvodes-bdf", "max_order": 2}),
    ):
        cases = pd.DataFrame([{"wind_speed_m_s": 10.0, "duration_s": 3.0, **extra}])
        res = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
        assert res.error.iloc[0] == ""
        sim = simulate(original(), wind, 3.0, reference=eq0, **kwargs)
        assert res.solver_n_steps.iloc[0] == sim.stats["n_steps"]
        assert res.error_in_fp_m_rms.iloc[0] == pytest.approx(
            sim.indicators.loc["error_in_fp_m", "rms"], rel=1e-12, abs=0.0
        )
        default = simulate(original(), wind, 3.0, reference=eq0, integrator=kwargs["integrator"])
        assert sim.stats["n_steps"] != default.stats["n_steps"]


def test_case_identity():
    a = case_spec({"wind_speed_m_s": 10.0, "label": "x"})
    b = case_spec({"wind_speed_m_s": 10.0, "label": "y", "turbulence_intensity": math.nan})
    c = case_spec({"wind_speed_m_s": 10.0, "cables.n_per_tower": 6})
    assert case_key(a) == case_key(b)  # labels and NaN do not change a case
    assert case_key(a) != case_key(c)
    assert json.dumps(c)  # JSON-serialisable as stored


def test_rigid_towers_survive_the_store(tmp_path):
    cases = pd.DataFrame({"towers.k_eff_n_per_m": [math.inf], "wind_speed_m_s": 10.0, "dynamic": False})
    first = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    second = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert first.k_eff_n_per_m.iloc[0] == 1e20 and second.cached.iloc[0]


def test_bad_sweep_input():
    with pytest.raises(ConfigError, match="cases"):
        run_sweep(pd.DataFrame())
    with pytest.raises(ConfigError, match="workers"):
        run_sweep(_cases(), workers=0)


def test_dask_local_cluster_gives_the_same_results(tmp_path):
    """The cluster's dashboard on a free port (":0"): None takes LocalCluster's default 8787, and a dashboard already
    there made this test fail (issue 24)."""
    distributed = pytest.importorskip("distributed")
    local = run_sweep(_cases(), workers=1, cache_dir=tmp_path / "local", progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        res = run_sweep(_cases(), scheduler=cluster.scheduler_address, cache_dir=tmp_path / "dask", progress=False)
    assert (res.error == "").all()
    pd.testing.assert_series_equal(res.error_in_fp_m_avg, local.error_in_fp_m_avg, rtol=1e-12)


def test_unknown_column_is_an_error_with_the_closest_names(tmp_path):
    with pytest.raises(ConfigError, match="wind_sped_m_s.*did you mean wind_speed_m_s"):
        run_sweep(pd.DataFrame({"wind_sped_m_s": [10.0]}), workers=1, cache_dir=tmp_path, progress=False)
    with pytest.raises(ConfigError, match="platform.mas_kg.*did you mean platform.mass_kg"):
        validate_cases(pd.DataFrame({"platform.mas_kg": [1.0]}))
    validate_cases(pd.DataFrame({"label": ["a"], "meta.author": ["me"], "wind_speed_m_s": [1.0]}))


def test_nan_override_and_fractional_count_are_errors():
    with pytest.raises(ConfigError, match="row 1 column 'platform.mass_kg'.*NaN"):
        validate_cases(pd.DataFrame({"platform.mass_kg": [6e5, math.nan]}))
    with pytest.raises(ConfigError, match="n_elements.*whole number"):
        validate_cases(pd.DataFrame({"n_elements": [5.5]}))
    with pytest.raises(ConfigError, match="cables.n_per_tower.*whole number"):
        validate_cases(pd.DataFrame({"cables.n_per_tower": [4.2]}))
    # the explicit forms pass: whole floats, None for the preset, NaN in a run column (its default)
    validate_cases(pd.DataFrame({"n_elements": [6.0], "turbulence_intensity": [math.nan]}))
    validate_cases(preset_where_missing(pd.DataFrame([{"platform.mass_kg": 6e5}, {"wind_speed_m_s": 1.0}])))


def test_corrupt_store_file_is_reported_by_name_and_recomputed(tmp_path, capsys):
    cases = pd.DataFrame({"wind_speed_m_s": [5.0, 6.0], "dynamic": False})
    first = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    files = sorted(tmp_path.glob("*.json"))
    files[0].write_text("")  # empty
    files[1].write_text('{"spec": {}, "res')  # truncated
    capsys.readouterr()
    again = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    err = capsys.readouterr().err
    assert files[0].name in err and files[1].name in err and "recomputing" in err
    assert not again.cached.any() and (again.error == "").all()
    pd.testing.assert_series_equal(again.static_error_in_fp_m, first.static_error_in_fp_m)


def test_ctrl_c_in_process_keeps_finished_cases(tmp_path, monkeypatch):
    """Ctrl-C during the second case (workers=1): SweepInterrupted says how many cases were kept, and a rerun
    resumes from them."""
    import arecibo_casadi.sweep as sweep

    real = sweep.run_case
    calls = []

    def interrupted_on_second(row):
        calls.append(row)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(row)

    monkeypatch.setattr(sweep, "run_case", interrupted_on_second)
    cases = pd.DataFrame({"wind_speed_m_s": [5.0, 6.0, 7.0], "dynamic": False})
    with pytest.raises(SweepInterrupted, match=r"kept 1 of 3 cases in .*; rerun to resume") as info:
        run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert info.value.kept == 1 and info.value.total == 3
    monkeypatch.setattr(sweep, "run_case", real)
    res = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert list(res.cached) == [True, False, False]


def test_unreachable_or_malformed_scheduler_is_one_error_within_the_timeout(tmp_path):
    import time

    pytest.importorskip("distributed")
    cases = pd.DataFrame({"wind_speed_m_s": [5.0], "dynamic": False})
    with pytest.raises(ConfigError, match="scheduler.*such as tcp://"):
        run_sweep(cases, scheduler="localhost:8786", cache_dir=tmp_path, progress=False)
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="none answered within 2 s"):
        run_sweep(cases, scheduler="tcp://127.0.0.1:9", scheduler_timeout_s=2, cache_dir=tmp_path, progress=False)
    assert time.perf_counter() - t0 < 15


SWEEP_SCRIPT = """
import sys, pandas as pd
from arecibo_casadi.sweep import run_sweep, SweepInterrupted
cases = pd.DataFrame({"wind_speed_m_s": [10.0] * 8, "seed": list(range(8)), "turbulence_intensity": 0.15,
                      "n_elements": 10, "duration_s": 70.0})
try:
    run_sweep(cases, workers=2, cache_dir=sys.argv[1], progress=False)
except SweepInterrupted as exc:
    print(exc, file=sys.stderr)
    sys.exit(130)
"""


def _start_sweep(tmp_path):
    import subprocess
    import sys

    return subprocess.Popen(
        [sys.executable, "-c", SWEEP_SCRIPT, str(tmp_path)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # a process group of its own, as a terminal's foreground job
    )


def _children(pid: int) -> list[int]:
    import subprocess

    r = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(x) for x in r.stdout.split()]


def _wait_for(predicate, timeout_s: float) -> bool:
    import time

    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.slow
def test_ctrl_c_on_a_process_sweep_cancels_at_once_and_kills_its_workers(tmp_path):
    """Ctrl-C to the sweep's process group (what a terminal sends) once the first case is stored: exit 130 within a
    few seconds, the kept cases named, no worker left."""
    import os
    import signal
    import time

    proc = _start_sweep(tmp_path)
    try:
        assert _wait_for(lambda: list(tmp_path.glob("*.json")), 120), "no case finished"
        workers = _children(proc.pid)
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=20)
        assert time.monotonic() - t0 < 10
        assert proc.returncode == 130, err
        assert "rerun to resume" in err and "of 8 cases" in err and "Traceback" not in err
        assert _wait_for(lambda: not any(os.path.exists(f"/proc/{w}") for w in workers), 10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()


@pytest.mark.slow
def test_sigkill_of_the_parent_leaves_no_worker(tmp_path):
    import os
    import signal

    proc = _start_sweep(tmp_path)
    try:
        assert _wait_for(lambda: len(_children(proc.pid)) >= 2, 60), "workers did not start"
        workers = _children(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=10)
        assert _wait_for(lambda: not any(os.path.exists(f"/proc/{w}") for w in workers), 10), workers
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()


def test_store_key_changes_with_the_code(tmp_path, monkeypatch):
    """A stored case is keyed by the package's source: a change to a model file gives a new fingerprint, and a new
    fingerprint a new key (so `arecibo study` never rebuilds a report from results of older code)."""
    import shutil

    import arecibo_casadi.infra.provenance as provenance
    from arecibo_casadi.infra.provenance import PACKAGE_DIR, code_fingerprint

    copy = tmp_path / "pkg"
    shutil.copytree(PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert code_fingerprint(copy) == code_fingerprint()
    cables = copy / "model" / "cables.py"
    cables.write_text(cables.read_text().replace("0.5", "0.25", 1))
    code_fingerprint.cache_clear()
    assert code_fingerprint(copy) != code_fingerprint()
    kernel = copy / "simulate" / "radau5_kernel.c"  # the C of the compiled solver loop counts as code too
    edited = code_fingerprint(copy)
    kernel.write_text(kernel.read_text().replace("0.9 *", "0.8 *", 1))
    code_fingerprint.cache_clear()
    assert code_fingerprint(copy) != edited

    spec = case_spec({"wind_speed_m_s": 10.0})
    before = case_key(spec)
    monkeypatch.setattr(provenance, "code_fingerprint", lambda *a: "0000000000000000")
    assert case_key(spec) != before


def test_a_run_from_the_steady_wind_equilibrium_and_statistics_after_a_spin_up(tmp_path):
    """start = mean_wind: a steady wind from its own equilibrium moves nothing (the ramp's transient gone);
    statistics_from_s: the indicators of the samples after it; outputs = all adds every metric and its minimum;
    exceedance_limit_m: the fraction of time beyond it."""
    base = dict(preset="original", wind_speed_m_s=10.0, duration_s=20.0, integrator="radau5-adaptive", jit=False)
    cases = pd.DataFrame(
        [
            {**base, "start": "mean_wind", "outputs": "all", "exceedance_limit_m": 0.003},
            {**base, "start": "rest", "statistics_from_s": 10.0, "outputs": "all"},
            {**base, "start": "rest"},
        ]
    )
    res = run_sweep(cases, workers=1, cache_dir=tmp_path, progress=False)
    assert (res.error == "").all()
    still, later, full = (res.iloc[i] for i in range(3))
    assert still.cm_z_m_rms < 1e-9 and still.cm_z_m_max - still.cm_z_m_min < 1e-8
    # the steady error in the focal plane (3.4 mm at 10 m/s) is beyond 3 mm all the time, out of it never
    assert still.error_in_fp_m_exceedance == 1.0 and still.error_out_fp_m_exceedance == 0.0
    assert later.error_in_fp_m_rms < full.error_in_fp_m_rms  # the ramp's transient decays
    assert math.isnan(full.get("cm_z_m_min", math.nan))  # the thesis's outputs only


def test_a_stationary_run_is_the_same_through_the_cli_a_case_table_and_the_api(tmp_path, capsys):
    """Issue 34 item 3: `arecibo simulate --start mean_wind --statistics-from S` (the sweep had `start` and
    `statistics_from_s`, the CLI had neither): one row, one run, bit-identical numbers through the three faces."""
    import json

    import pandas as pd

    from arecibo_casadi import SteadyWind, original
    from arecibo_casadi.cli import main
    from arecibo_casadi.model.wind import Turbulence, WindField
    from arecibo_casadi.simulate import simulate
    from arecibo_casadi.sweep import run_sweep

    row = {
        "preset": "original",
        "n_elements": 3,
        "wind_speed_m_s": 10.0,
        "turbulence_intensity": 0.1,
        "seed": 4,
        "start": "mean_wind",
        "statistics_from_s": 4.0,
        "duration_s": 10.0,
        "integrator": "cvodes-bdf",
        "extra_damping_per_s": 0.05,
    }
    swept = run_sweep(pd.DataFrame([row]), workers=1, cache_dir=tmp_path / "store", progress=False).iloc[0]
    assert swept.error == ""
    argv = ["simulate", "--elements", "3", "--wind-speed", "10", "--turbulence-intensity", "0.1", "--seed", "4"]
    argv += ["--start", "mean_wind", "--statistics-from", "4", "--duration", "10", "--integrator", "cvodes-bdf"]
    argv += ["--extra-damping", "0.05"]
    assert main([*argv, "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert cli["start"] == "mean_wind" and cli["statistics_from_s"] == 4.0 and cli["ramp"] is None
    assert cli["extra_damping_per_s"] == 0.05
    wind = WindField(mean=SteadyWind(speed_m_s=10.0), ramp=None, turbulence=Turbulence(intensity=0.1, seed=4))
    cfg3 = original().replace(n_elements=3)
    keywords = {"integrator": "cvodes-bdf", "start": "mean_wind", "statistics_from_s": 4.0}
    api = simulate(cfg3, wind, 10.0, extra_damping_per_s=0.05, **keywords)
    for metric in ("error_in_fp_m", "tilt_rad", "pointing_accuracy_m"):
        for ind in ("avg", "rms", "peak"):
            assert cli["indicators"][metric][ind] == api.indicator_values[metric][ind] == swept[f"{metric}_{ind}"]
    # the window and the damping are honoured: the indicators over every sample differ, and those undamped
    everything = simulate(cfg3, wind, 10.0, integrator="cvodes-bdf", start="mean_wind", extra_damping_per_s=0.05)
    assert everything.indicator_values["error_in_fp_m"]["rms"] != api.indicator_values["error_in_fp_m"]["rms"]
    undamped = simulate(cfg3, wind, 10.0, **keywords)
    assert undamped.indicator_values["error_in_fp_m"]["rms"] != api.indicator_values["error_in_fp_m"]["rms"]
    # negative damping is refused on every face, naming the field
    with pytest.raises(ConfigError, match="extra_damping_per_s"):
        simulate(cfg3, wind, 10.0, extra_damping_per_s=-0.1, **keywords)
    from arecibo_casadi.sweep import validate_cases

    with pytest.raises(ConfigError, match="extra_damping_per_s"):
        validate_cases(pd.DataFrame([{**row, "extra_damping_per_s": -0.1}]))
    assert main([*argv[:-1], "-0.1"]) == 2
    assert "extra_damping_per_s" in capsys.readouterr().err


def test_a_long_sweep_says_how_long_before_it_starts(capsys):
    """Issue 38 item 8: a sweep estimated above a minute says so, with its cases and the estimate per worker; the
    estimates are validate_cases's own (the size estimate of each row)."""
    import pandas as pd

    from arecibo_casadi.sweep import _say_how_long, validate_cases

    rows = pd.DataFrame({"preset": ["original"] * 2, "wind_speed_m_s": [10.0, 10.0], "duration_s": [3000.0, 70.0]})
    estimates = validate_cases(rows)
    assert len(estimates) == 2 and estimates[0] > 10 * estimates[1] > 0
    _say_how_long("mc", [40.0, 50.0], 2)
    assert "mc: 2 case(s) to compute, about 90 s of runs by the size estimate (rough): about 45 s on 2" in (
        capsys.readouterr().err
    )
    _say_how_long("mc", [20.0, 30.0], 2)
    assert capsys.readouterr().err == ""


def test_tasks_carrying_many_cases_give_the_same_results(tmp_path):
    """Issue 37 item 5: a sweep's tasks carry several cases each (``batch``; by default about 16 tasks per worker),
    on local workers as on one; the results are the cases' own whatever the batch; a bad batch is refused."""
    from arecibo_casadi.sweep import batch_size, run_sweep

    rows = pd.DataFrame(
        {"preset": ["original"] * 5, "wind_speed_m_s": [0.0, 5.0, 10.0, 15.0, 20.0], "dynamic": [False] * 5}
    )
    one = run_sweep(rows, workers=1, cache_dir=tmp_path / "a", progress=False)
    batched = run_sweep(rows, workers=2, batch=2, cache_dir=tmp_path / "b", progress=False)
    cols = [c for c in one.columns if c.startswith("static_")]
    assert cols and (batched.error == "").all()
    pd.testing.assert_frame_equal(one[cols], batched[cols])
    assert batch_size(10_000, 2) == 312 and batch_size(5, 2) == 1
    with pytest.raises(ConfigError, match="batch"):
        run_sweep(rows, workers=2, batch=0, cache_dir=tmp_path / "c", progress=False)


def test_a_run_continues_a_saved_run_from_its_last_state(tmp_path, capsys):
    """Issue 34 item 1: ``start.from_run`` / ``--start-from DIR``: a run starts from a saved run's last state (no
    ramp: it is in its wind already). 6 s then 4 s from its end is the 10 s run within the integrator's tolerance;
    the continued run's first state is the saved one's last to the bit; a saved run of another configuration is
    refused, naming the field, as is a ramp flag beside it."""
    import json

    import numpy as np

    from arecibo_casadi import original
    from arecibo_casadi.cli import main
    from arecibo_casadi.simulate.request import RunRequest
    from arecibo_casadi.simulate.result import load_simulation

    base = ["simulate", "--elements", "3", "--wind-speed", "10", "--integrator", "cvodes-bdf"]
    assert main([*base, "--duration", "6", "--out", str(tmp_path / "first"), "--json"]) == 0
    capsys.readouterr()
    then_argv = ["--duration", "4", "--start-from", str(tmp_path / "first"), "--out", str(tmp_path / "then")]
    assert main([*base, *then_argv]) == 0
    capsys.readouterr()
    first, then = load_simulation(tmp_path / "first"), load_simulation(tmp_path / "then")
    np.testing.assert_array_equal(then.states[:, 0], first.final_state)
    whole = RunRequest(duration_s=10.0, wind_speed_m_s=10.0, integrator="cvodes-bdf")
    whole = whole.run(original().replace(n_elements=3))
    n = whole.states.shape[0] // 2  # the positions
    assert np.max(np.abs(then.final_state[:n] - whole.final_state[:n])) < 1e-5
    assert then.wind.ramp is None
    assert main(["simulate", "--elements", "4", "--duration", "2", "--start-from", str(tmp_path / "first")]) == 2
    assert "start.from_run" in capsys.readouterr().err
    assert main([*base, "--duration", "2", "--ramp-end", "1.5", "--start-from", str(tmp_path / "first")]) == 2
    assert "--ramp-end" in capsys.readouterr().err
    path = RunRequest(duration_s=2.0, start_from=str(tmp_path / "first")).write(tmp_path / "run.toml")
    again = RunRequest.read(path)
    assert again.start_from == str(tmp_path / "first") and json.dumps(again.to_mapping())
