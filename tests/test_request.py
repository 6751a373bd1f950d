"""A plain run as data (issue 34 item 1, in part): a run request read and written, and the same run from the flags,
from a file and from the Python API."""

import json

import numpy as np
import pytest

from arecibo_casadi import cli, original
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.simulate.request import RUN_FIELDS, RunRequest

FLAGS = ["--duration", "3", "--wind-speed", "8", "--turbulence-intensity", "0.1", "--seed", "2", "--integrator", "rk4"]


def test_a_request_round_trips_through_both_formats(tmp_path):
    req = RunRequest(duration_s=3.0, wind_speed_m_s=8.0, turbulence_intensity=0.1, seed=2, integrator="rk4", jit=False)
    for name in ("run.toml", "run.json"):
        assert RunRequest.read(req.write(tmp_path / name)) == req
    assert req.to_mapping() == {
        "duration_s": 3.0,
        "wind.speed_m_s": 8.0,
        "turbulence.intensity": 0.1,
        "turbulence.seed": 2,
        "solver.integrator": "rk4",
        "solver.jit": False,
    }
    assert set(req.to_mapping()) <= set(RUN_FIELDS)


@pytest.mark.parametrize(
    ("mapping", "field"),
    [({"duration_s": "x"}, "duration_s"), ({"wind": {"sped_m_s": 3}}, "wind.sped_m_s"), ({"solver.jit": 1}, "jit")],
)
def test_a_bad_name_or_value_is_refused_naming_it(mapping, field):
    with pytest.raises(ConfigError, match=field):
        RunRequest.from_mapping(mapping)


def test_the_same_run_from_flags_from_a_file_and_from_the_api(tmp_path, capsys):
    path = tmp_path / "run.toml"
    assert cli.main(["simulate", *FLAGS, "--save-run", str(path), "--json"]) == 0
    by_flags = json.loads(capsys.readouterr().out)
    assert cli.main(["simulate", "--run", str(path), "--json"]) == 0
    by_file = json.loads(capsys.readouterr().out)
    assert by_file["indicators"] == by_flags["indicators"]
    sim = RunRequest.read(path).run(original())
    api = sim.summary()["indicators"]
    for metric, row in by_flags["indicators"].items():
        np.testing.assert_allclose([api[metric][k] for k in row], list(row.values()), rtol=1e-12, atol=0)


def test_a_flag_beside_the_files_own_and_a_bad_file_are_one_line_each(tmp_path, capsys):
    path = RunRequest(duration_s=3.0).write(tmp_path / "run.toml")
    for argv, named in (
        (["--run", str(path), "--duration", "4"], "--duration"),
        (["--run", str(tmp_path)], "--run"),
        (["--run"], "--run"),
        (["--run", str(path), "--run", str(path)], "--run"),
    ):
        assert cli.main(["simulate", *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and named in err, err


def test_a_failure_runs_events_are_in_its_request_through_every_face(tmp_path, capsys):
    """Issue 34 item 1: the breaks, the cascade and their settings are the request's ``events.*``: the flags, the
    file they save (``--save-run``, read back by ``--run``) and ``RunRequest.run`` give one request and the same
    numbers (to the bit); a setting of the events without events, or a plain run's option beside them, is refused
    naming it."""
    from arecibo_casadi import original

    flags = ["--duration", "2", "--break-cable", "T3:main:1@0.5", "--cascade", "--failure-threshold", "main=0.9"]
    path = tmp_path / "failure.toml"
    assert cli.main(["simulate", *flags, "--save-run", str(path), "--json"]) == 0
    by_flags = json.loads(capsys.readouterr().out)
    request = RunRequest.read(path)
    assert request.breaks == ("T3:main:1@0.5",) and request.cascade and request.threshold == "main=0.9"
    assert RunRequest.from_mapping(request.to_mapping()) == request
    assert cli.main(["simulate", "--run", str(path), "--json"]) == 0
    by_file = json.loads(capsys.readouterr().out)
    by_api = request.run(original()).summary()
    by_api = json.loads(json.dumps(by_api, default=float))
    for summary in (by_file, by_api):
        for key in ("status", "events", "cables", "platform_drop_peak_m", "tilt_peak_rad", "before", "after"):
            assert summary[key] == by_flags[key], key
    for given, named in (
        ({"threshold": "0.9"}, "events.threshold"),
        ({"rupture_s": 0.02}, "events.rupture_s"),
        ({"breaks": ("T3:main:1@0.5",), "controller": "tietrk"}, "operation.controller"),
        ({"cascade": True, "statistics_from_s": 1.0}, "statistics_from_s"),
        ({"cascade": True, "start": "mean_wind"}, "start"),
    ):
        with pytest.raises(ConfigError, match=named):
            RunRequest(duration_s=2.0, **given).run(original())
    with pytest.raises(ConfigError, match="events.breaks"):
        RunRequest(breaks="T3:main:1@0.5")


def test_a_case_table_row_is_the_same_request_and_the_same_numbers(tmp_path, capsys):
    """Issue 34: a case-table row runs through the request its columns name (sweep.run_request), so the row and the
    flags that say the same run give one request and the same indicators."""
    from arecibo_casadi.model.wind import SteadyWind
    from arecibo_casadi.sweep import RUN_COLUMNS, run_case, run_request

    row = {"wind_speed_m_s": 8.0, "turbulence_intensity": 0.1, "seed": 2, "duration_s": 3.0, "integrator": "rk4"}
    spec = {**RUN_COLUMNS, **row}
    by_row = run_request(spec, SteadyWind(speed_m_s=8.0))
    parser = cli.build_parser()
    by_flags = RunRequest.from_args(parser.parse_args(["simulate", *FLAGS, "--no-jit"]))
    assert by_row.wind_field() == by_flags.wind_field()
    assert by_row.simulate_keywords() == by_flags.simulate_keywords()
    assert cli.main(["simulate", *FLAGS, "--json"]) == 0
    flags = json.loads(capsys.readouterr().out)["indicators"]
    case = run_case({"preset": "original", **row})
    for metric in ("error_in_fp_m", "tilt_rad", "tower_deflection_t1_m"):
        for ind in ("avg", "rms", "peak"):
            assert case[f"{metric}_{ind}"] == pytest.approx(flags[metric][ind], rel=1e-12, abs=0), (metric, ind)
