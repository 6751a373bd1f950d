"""Cable failures in a run (issue 14): energy, no-op, post-failure equilibrium, amplification, cascade, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from arecibo_casadi import cli, original, solve_equilibrium, upgraded
from arecibo_casadi.equilibrium import model_parameters
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.model.assemble import system_for
from arecibo_casadi.model.wind import SteadyWind, WindField
from arecibo_casadi.simulate import simulate
from arecibo_casadi.simulate.failure import (
    CableBreak,
    SocketSlip,
    _parameter_columns,
    cable_slots,
    parse_threshold,
    simulate_failure,
)
from arecibo_casadi.simulate.problem import NEVER_S, ProblemShape


def _energy(run):
    cfg = run.config
    system = system_for(cfg)
    slots = cable_slots(cfg)
    events = np.tile([NEVER_S, 1.0, 0.0, 0.0, 0.0], (len(slots), 1))
    taken = {}
    for e in run.events:
        tower, kind = int(e["cable"][1]) - 1, e["cable"].split(":")[1]
        for k, s in enumerate(slots):
            if (
                s.tower == tower
                and s.kind == kind
                and k not in taken
                and len([1 for j in taken if slots[j].tower == tower and slots[j].kind == kind])
                < int(e["cable"].split(":")[2])
            ):
                taken[k] = e["time_s"]
    for k, t in taken.items():
        events[k] = [t, run.stats["rupture_s"], slots[k].area_fraction, slots[k].drag_fraction, 0.0]
    shape = ProblemShape(system.structure, 0, tuple(s.chain for s in slots))
    pm = _parameter_columns(None, model_parameters(cfg), events, run.times_s, shape)
    return np.array([sum(float(v) for v in system.energy(run.states[:, i], pm[:, i])) for i in range(len(run.times_s))])


def test_energy_does_not_grow_after_a_break_without_wind():
    """Exact tower tops (a potential exists): after the rupture the energy only falls (damping, air drag)."""
    run = simulate_failure(
        original().replace(tower_top_model="exact"), duration_s=6.0, breaks=[CableBreak.parse("T3:main:1@0.5")]
    )
    energy = _energy(run)
    after = run.times_s > 0.5 + run.stats["rupture_s"] + 1e-9
    rise = np.diff(energy[after])
    assert rise.max() <= 1e-6 * (energy[after].max() - energy[after].min())
    assert energy[after][0] < energy[0]  # the broken cable's strain energy left with it


def test_breaking_no_cable_changes_nothing():
    """Without breaks the failure driver (its graph with every event slot idle) is the plain run."""
    cfg = upgraded()
    wind = SteadyWind(speed_m_s=10.0, direction_deg=30.0)
    run = simulate_failure(cfg, wind, 3.0, output_step_s=0.1)
    plain = simulate(
        cfg, WindField(mean=wind, ramp=None), 3.0, output_step_s=0.1, x0=run.before.state, reference=run.before
    )
    assert run.status == "survived" and not run.events
    assert np.max(np.abs(run.states - plain.states)) < 1e-9
    assert np.max(np.abs(run.states - run.before.state[:, None])) < 1e-8  # at rest in its steady-wind equilibrium


def test_a_damped_post_failure_run_ends_at_the_post_failure_equilibrium():
    run = simulate_failure(
        upgraded(),
        duration_s=40.0,
        breaks=[CableBreak.parse("T3:aux:1@0.5")],
        extra_damping_per_s=0.5,
        output_step_s=0.05,
    )
    assert run.after is not None
    assert (
        np.max(
            np.abs(
                run.states[-6 - run.states.shape[0] // 2 : -3 - run.states.shape[0] // 2, -1] - run.after.cm_position_m
            )
        )
        < 1e-4
    )


def test_a_damped_socket_slip_ends_at_the_longer_cables_equilibrium():
    """An as-built auxiliary pulls 0.3 m out of its socket over 2 s: with damping that vanishes at rest the run
    ends where the rootfinder puts the network with that cable 0.3 m longer."""
    from arecibo_casadi.config.presets import upgraded_as_built

    cfg = upgraded_as_built().replace(**{"network.tiedowns": "none"})
    run = simulate_failure(
        cfg,
        duration_s=40.0,
        slips=[SocketSlip.parse("T3:aux:1@1.0:0.3:2.0")],
        extra_damping_per_s=0.5,
        output_step_s=0.05,
    )
    nq = run.states.shape[0] // 2
    assert np.max(np.abs(run.states[nq - 6 : nq - 3, -1] - run.after.cm_position_m)) < 1e-5
    slipped = {g["cable"]: g["tension_per_real_cable_n"] for g in run.after.cables}["T3:aux:b"]
    assert slipped < 0.9 * {g["cable"]: g["tension_per_real_cable_n"] for g in run.before.cables}["T3:aux:b"]
    longer = (("T3:aux:b", _length(cfg, "T3:aux:b") + 0.3),)
    direct = solve_equilibrium(cfg.replace(**{"network.length_overrides": longer}))
    assert direct.cm_position_m == pytest.approx(run.after.cm_position_m, abs=1e-9)


def _length(cfg, name):
    from arecibo_casadi.model.geometry import cable_chains

    return {c.name: c.unstretched_length_m for c in cable_chains(cfg)}[name]


def test_sudden_symmetric_loss_doubles_the_static_change_of_an_undamped_model():
    """Rigid towers, no damping, no air: one main lost at each tower at once excites heave alone, and the dynamic
    amplification of the tension change is close to the undamped single-degree-of-freedom value 2 (for a rupture
    of 1 ms against a 6 s period, 1 + sinc(omega tau / 2) = 2 - 2e-7)."""
    cfg = original().replace(
        **{"towers.k_eff_n_per_m": float("inf"), "cables.damping_ratio": 0.0, "aero.air_density_kg_m3": 0.0}
    )
    run = simulate_failure(
        cfg,
        duration_s=8.0,
        breaks=[CableBreak.parse(f"T{t}:main:1@0.5") for t in (1, 2, 3)],
        rupture_s=0.001,
        output_step_s=0.001,
    )
    daf = run.groups.dynamic_amplification.to_numpy()
    assert np.ptp(daf) < 1e-6 and daf[0] == pytest.approx(2.0, abs=0.1)


def test_the_cascade_stops_as_soon_as_equilibrium_is_lost():
    cfg = upgraded().replace(**{"network.removed": ("T3:aux:1",)})
    run = simulate_failure(
        cfg,
        duration_s=20.0,
        breaks=[CableBreak.parse("T3:main:1@1.0")],
        cascade=True,
        threshold={"T3:main": 0.9, "T3:aux": 0.9},
    )
    assert run.status == "collapse" and "no static equilibrium" in run.message
    assert [e["cause"] for e in run.events][0] == "scheduled"
    assert all(e["utilisation"] >= 0.9 for e in run.events[1:])
    assert run.times_s[-1] == pytest.approx(run.events[-1]["time_s"])  # nothing integrated after the loss
    assert run.after is None


def test_threshold_forms():
    assert parse_threshold("0.6") == 0.6
    assert parse_threshold("main=0.6,T3:aux=0.8") == {"main": 0.6, "T3:aux": 0.8}
    for bad in ("x", "main=", "T4:main=0.5", "aux=-1"):
        with pytest.raises(ConfigError):
            parse_threshold(bad)


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--break-cable", "T3:aux:1@30"], "break-cable"),  # after the run's end
        (["--break-cable", "T3:aux:1@0"], "break-cable"),
        (["--break-cable", "T3:aux:1@1.05"], "break-cable"),  # off the output grid
        (["--break-cable", "T4:aux:1@1"], "break-cable"),
        (["--break-cable", "T3:aux:3@1"], "break-cable"),  # more than exist
        (["--break-cable", "T3:aux:1"], "break-cable"),
        (["--break-cable", "T3:tiedown:1@1", "--tiedowns", "constant"], "break-cable"),
        (["--failure-threshold", "0.5"], "--failure-threshold"),
        (["--rupture-time", "0.01"], "--rupture-time"),
        (["--socket-slip", "T3:aux:1@1.0:0.3"], "socket-slip"),
        (["--socket-slip", "T3:aux:2@1.0:0.3:1.0"], "socket-slip"),
        (["--socket-slip", "T3:aux:1@19.5:0.3:1.0"], "socket-slip"),  # ends after the run
        (["--socket-slip", "T3:aux:1@1.0:0:1.0"], "socket-slip"),
        (["--break-cable", "T3:aux:1@1", "--rupture-time", "0.5"], "rupture_s"),
        (["--break-cable", "T3:aux:1@1", "--no-ramp", "--wind-speed", "5"], "--no-ramp"),
    ],
)
def test_bad_failure_input_is_one_line(capsys, argv, field):
    assert cli.main(["simulate", "--preset", "upgraded", "--duration", "20", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err, err


def test_failure_run_json(capsys):
    import json

    assert (
        cli.main(["simulate", "--preset", "upgraded", "--break-cable", "T3:aux:1@1.0", "--duration", "5", "--json"])
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    t3 = {g["cable"]: g for g in out["cables"]}
    assert t3["T3:aux"]["count_left"] == 1 and out["status"] == "survived"
    for key in (
        "tension_per_real_cable_avg_n",
        "tension_per_real_cable_rms_n",
        "tension_per_real_cable_peak_n",
        "utilisation_peak",
        "utilisation_peak_time_s",
        "dynamic_amplification",
    ):
        assert key in t3["T3:main"]
    assert out["after"]["cm_position_m"][2] < out["before"]["cm_position_m"][2]


def test_events_are_named_as_given_once_each_and_a_collapse_says_so(capsys):
    """Issue 38 item 7: `--break-cable M4-4@1` reported `T3:main:1 breaks`; a cascade listed `T3:main:1 breaks` four
    times for four cables; a collapse printed `nan` under `after` and `amplif.`."""
    from arecibo_casadi.cli import main

    argv = ["simulate", "--preset", "as_observed_2020", "--remove-cables", "M4N", "--break-cable", "M4-4@1"]
    assert main([*argv, "--duration", "2"]) == 0
    assert "M4-4 (T3:main:1) breaks (scheduled; 3 of 4 left)" in capsys.readouterr().out
    argv = ["simulate", "--preset", "upgraded", "--remove-cables", "T3:aux:1", "--break-cable", "T3:main:1@1"]
    assert main([*argv, "--cascade", "--output-step", "0.01", "--duration", "3"]) == 0
    out = capsys.readouterr().out
    events = [line for line in out.splitlines() if line.startswith("  t = ")]
    assert len(events) == len(set(line.split(" s  ", 1)[1] for line in events)) >= 4, events
    assert "0 of 4 left" in out and "collapsed" in out and "nan" not in out


def test_a_break_that_removes_a_whole_chain_in_wind_solves_its_after_state():
    """As built, T3's aux cable on its own chain breaks at 5 m/s: the network after the break has a chain fewer
    (other nodes than the intact reference's), so its steady-wind equilibrium starts from the geometric guess, not
    the intact zero-wind state (that was a shape error from CasADi, a traceback for a valid run); the run's
    'after' is the removal network's own equilibrium."""
    from arecibo_casadi.config import presets

    config = presets.upgraded_as_built()
    wind = SteadyWind(speed_m_s=5.0)
    run = simulate_failure(config, wind, 1.0, breaks=[CableBreak.parse("T3:aux:1@0.5")])
    assert run.status == "survived"
    assert run.after.q.size < run.before.q.size
    # the same root from the removal network's own zero-wind state (another Newton path)
    own = solve_equilibrium(run.after.config, wind, reference=solve_equilibrium(run.after.config))
    np.testing.assert_allclose(run.after.q, own.q, rtol=0, atol=1e-7)
