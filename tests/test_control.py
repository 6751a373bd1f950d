"""The telescope in operation: tracks, the temperature ramp, the jacks and their controllers (issue 26, N40)."""

from __future__ import annotations

import numpy as np
import pytest

from arecibo_casadi import simulate, solve_equilibrium, upgraded_as_built
from arecibo_casadi.control import Jacks, TemperatureRamp, Track
from arecibo_casadi.control.jacks import INCH_M, KIP_N
from arecibo_casadi.control.tietrk import Tietrk
from arecibo_casadi.control.track import source_track
from arecibo_casadi.errors import ConfigError

LOCKED = upgraded_as_built().replace(**{"network.tiedowns": "locked"})
DOME = {"instruments.dome_mass_kg": 20e3}
RUN = dict(output_step_s=1.0, chunk_s=10.0)


class Never:
    """A controller that never moves the jacks."""

    period_s = 60.0

    def prepare(self, inputs, config, q0, setpoint_p):
        return self

    def decide(self, t, seen, strokes, inputs):
        return None


def test_tietrk_never_moves_inside_its_dead_band_and_moves_all_jacks_together():
    loop = Tietrk(target_height_m=150.0, gain=0.8)
    band = 0.05 * INCH_M
    strokes = np.array([0.001, -0.002, 0.0])
    for error in (0.0, 0.9 * band, -0.9 * band, 0.999 * band):
        assert loop.decide(0.0, {"height_m": 150.0 + error}, strokes, None) is None
    for error in (1.1 * band, -3 * band, 0.02):
        target = loop.decide(0.0, {"height_m": 150.0 + error}, strokes, None)
        moved = target - strokes
        assert np.ptp(moved) == pytest.approx(0.0, abs=1e-15)
        assert moved[0] == pytest.approx(-error / 0.8)


def test_a_controller_that_never_moves_reproduces_the_locked_tiedown_run():
    """Zero jack motion: the run with a controller (its strokes ramped parameters of the graph, at rate 0) is the
    plain locked-tiedown run to 1e-9."""
    cfg = LOCKED.replace(**DOME, **{"instruments.dome_zenith_deg": 10.0})
    from arecibo_casadi.model.wind import SteadyWind

    wind = SteadyWind(speed_m_s=10.0)
    plain = simulate(cfg, wind, 120.0, **RUN)
    held = simulate(cfg, wind, 120.0, controller=Never(), **RUN)
    np.testing.assert_allclose(held.states, plain.states, rtol=0, atol=1e-9)
    assert all(not d["moved"] for d in held.extras["decisions"])


def test_a_held_track_is_the_run_at_its_pose_and_a_slow_slew_ends_at_the_equilibrium_of_its_end():
    cfg = LOCKED.replace(**DOME)
    pose = {"instruments.azimuth_deg": 30.0, "instruments.dome_zenith_deg": 8.0}
    held = simulate(cfg, duration_s=60.0, track=Track((0.0, 60.0), (30.0, 30.0), (8.0, 8.0)), **RUN)
    plain = simulate(cfg.replace(**pose), duration_s=60.0, **RUN)
    np.testing.assert_allclose(held.states, plain.states, rtol=0, atol=1e-9)
    # 8 -> 10 deg at 0.02 deg/s, then held: the platform follows quasi-statically
    slew = simulate(
        cfg, duration_s=400.0, track=Track((0.0, 100.0, 400.0), (30.0, 30.0, 30.0), (8.0, 10.0, 10.0)), **RUN
    )
    end = solve_equilibrium(cfg.replace(**{**pose, "instruments.dome_zenith_deg": 10.0}))
    last = slew.frame.iloc[-1]
    # the platform's height: the attachment plane's centre, the end equilibrium's corners' mean height (level to
    # first order; the tilt's second-order term is below 1e-6 m)
    corners = end.attachment_points_m[[j for j, ch in enumerate(_chains(cfg)) if ch.n_aux == 0]]
    assert last["platform_height_m"] == pytest.approx(float(np.mean(corners[:, 2])), abs=2e-3)
    np.testing.assert_allclose([last["cm_x_m"], last["cm_y_m"], last["cm_z_m"]], end.cm_position_m, atol=2e-3)
    assert np.max(np.abs(slew.frame["zenith_deg"].iloc[-1] - 10.0)) < 1e-9
    start = solve_equilibrium(cfg.replace(**pose))
    assert np.max(np.abs(end.cm_position_m - start.cm_position_m)) > 5e-3  # the slew does move it


def _chains(cfg):
    from arecibo_casadi.model.geometry import derive

    return derive(cfg).chains


EVERY_MEMBER = {"network.backstay_expansion": True, "network.tower_expansion": True, "network.platform_expansion": True}


@pytest.mark.parametrize("expanding", [{}, EVERY_MEMBER], ids=["cables", "every member"])
def test_a_temperature_ramp_ends_at_the_equilibrium_of_its_temperature(expanding):
    """Issue 35: the ramp follows every parameter the temperature moves (the tower tops' rest points and rises, the
    truss's plan, the tiedowns), so its end is the equilibrium at the ramp's temperature with every member's
    expansion; before, a ramp refused the backstays and towers (they did not follow it)."""
    cfg = LOCKED.replace(**expanding)
    run = simulate(cfg, duration_s=300.0, temperature_ramp=TemperatureRamp(10.0, 0.0, 200.0), **RUN)
    warm = solve_equilibrium(cfg.replace(**{"network.temperature_change_k": 10.0}))
    n = warm.q.size
    np.testing.assert_allclose(run.states[:n, -1], warm.q, atol=2e-3)
    assert run.frame["temperature_ramp_k"].iloc[-1] == pytest.approx(10.0)


def test_the_mpc_respects_every_limit_at_every_step():
    """A dome sweeping 2 -> 14 degrees under the MPC: every stroke within the travel, every stroke's rate within the
    jacks', every tiedown within its jacks' force and (where it can be, this light dome) each corner above 5 kips
    (the sum of its cables, as the record reads its floor)."""
    jacks = Jacks()
    cfg = LOCKED.replace(**DOME)
    track = Track((0.0, 300.0, 900.0), (0.0, 0.0, 20.0), (2.0, 14.0, 14.0))
    run = simulate(
        cfg, duration_s=900.0, track=track, controller="mpc", temperature_ramp=TemperatureRamp(3.0, 0, 900), **RUN
    )
    f = run.frame
    strokes = f[[c for c in f.columns if c.startswith("stroke")]].to_numpy()
    assert np.max(np.abs(strokes)) <= jacks.travel_m + 1e-12
    rates = np.abs(np.diff(strokes, axis=0)) / np.diff(f["time_s"].to_numpy())[:, None]
    assert np.max(rates) <= jacks.rate_m_s * (1 + 1e-6)
    assert np.max(np.abs(strokes)) > 1e-3  # it does move them
    tiedowns = f[[c for c in f.columns if c.startswith("tension_per_real_cable_") and "tiedown" in c]].to_numpy()
    assert np.max(tiedowns) <= jacks.max_force_n
    per_corner = cfg.network.tiedowns_per_corner
    assert np.min(tiedowns) * per_corner >= jacks.min_tension_n == 5 * KIP_N
    decisions = run.extras["decisions"]
    assert len(decisions) == 15 and all(0 < d["qp_solve_s"] <= d["decide_s"] for d in decisions)


def test_track_refusals():
    with pytest.raises(ConfigError, match="track.zenith_deg"):
        Track((0.0, 1000.0), (0.0, 0.0), (2.0, 25.0))
    with pytest.raises(ConfigError, match="0.04 deg/s"):
        Track((0.0, 10.0), (0.0, 0.0), (2.0, 3.0))
    with pytest.raises(ConfigError, match="0.4 deg/s"):
        Track((0.0, 10.0), (0.0, 10.0), (2.0, 2.0))
    with pytest.raises(ConfigError, match="track.times_s"):
        Track((0.0, 0.0), (0.0, 0.0), (2.0, 2.0))
    with pytest.raises(ConfigError, match="network.tiedowns"):
        simulate(upgraded_as_built(), duration_s=10.0, controller="tietrk")
    with pytest.raises(ConfigError, match="controller"):
        simulate(LOCKED, duration_s=10.0, controller="pid")
    with pytest.raises(ConfigError, match="temperature_ramp.change_k"):
        TemperatureRamp(100.0)
    with pytest.raises(ConfigError, match="x0"):
        simulate(LOCKED, duration_s=10.0, controller="tietrk", x0=solve_equilibrium(LOCKED).state)
    with pytest.raises(ConfigError, match="jacks"):
        simulate(LOCKED, duration_s=10.0, jacks=Jacks())
    with pytest.raises(ConfigError, match="jacks.rate_m_s"):
        Jacks(rate_m_s=0.0)


def test_a_source_track_follows_the_sky_within_the_slew_rates():
    """A source 2 degrees from the zenith at transit: its zenith angle is 2 degrees at the run's middle, the dome
    opposite the source, every segment within the observatory's rates (Track refuses otherwise)."""
    from arecibo_casadi.control.track import LATITUDE_DEG

    # 2.67 h: the record's "2.6 hour time that the telescope can track" a source (docs/model.md N40)
    track = source_track(LATITUDE_DEG + 2.0, 9600.0, step_s=60.0)
    mid = track.at(4800.0)
    assert mid[1] == pytest.approx(2.0, abs=1e-6)
    assert mid[0] == pytest.approx(270.0)  # north of the zenith at transit: the dome to the south (north at +y)
    assert 18.5 < track.at(0.0)[1] < 19.69 and 18.5 < track.at(9600.0)[1] < 19.69


def test_a_controlled_run_counts_its_moves_and_says_when_the_jacks_never_moved(capsys):
    """Issue 38 item 6: a tietrk night whose drift stays inside the dead band gave indicators equal to no controller
    and never said that the jacks did not move. The count is read from the decisions (fails if `moved` is not
    counted) and printed."""
    import json

    from arecibo_casadi.cli import main
    from arecibo_casadi.control.inputs import jack_moves

    argv = ["simulate", "--preset", "as_observed_2020", "--tiedowns", "locked", "--duration", "600"]
    assert main([*argv, "--controller", "tietrk"]) == 0
    assert "0 move(s) in 5 decisions" in capsys.readouterr().out
    assert main([*argv, "--controller", "mpc", "--temperature-ramp", "-5", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    moves = summary["jack_moves"]
    assert moves["n_moves"] == sum(d["moved"] for d in summary["decisions"]) > 0
    assert moves == jack_moves(summary["decisions"], summary["operation"]["jacks"]["travel_m"])
    # the strokes start at the set-up's (the controller's first move, before the run)
    set_up = max(abs(v) for k, v in summary["decisions"][0].items() if k.startswith("stroke") and k.endswith("_m"))
    assert moves["set_up_stroke_m"] == set_up
    assert 0 < moves["largest_stroke_m"] <= moves["stroke_commanded_m"] + set_up + 1e-12
    log = [{"moved": True, "stroke0_m": 0.0, "target0_m": 0.3048}, {"moved": False, "stroke0_m": 0.3048}]
    assert jack_moves(log, 0.3048)["decisions_at_travel_limit"] == 1


@pytest.fixture(scope="module")
def short_night():
    """The operations study's night for 300 s (its scenario with a 40 t dome): the bound's schedule."""
    from arecibo_casadi.control.bound import night_schedule
    from arecibo_casadi.studies.operations import COOLING_K, DECLINATION_DEG, scenario

    cfg = scenario(40e3)
    return night_schedule(cfg, source_track(DECLINATION_DEG, 300.0), TemperatureRamp(COOLING_K, 0, 300.0), 300.0, 60.0)


def test_the_bound_with_unlimited_jacks_reaches_the_static_optimum_at_every_instant(short_night):
    """Issue 36: with no limit on the jacks' rate and travel the bound holds the focus exactly at every grid time
    (three corners, one focus: a static optimum of zero), and no controller beats the bound of its own objective
    (the limited bound above the unlimited one, the focus alone below the MPC's objective's focus)."""
    from arecibo_casadi.control.bound import jack_bound

    sched = short_night
    free = jack_bound(sched, Jacks(rate_m_s=1.0, travel_m=10.0), "focus")
    assert np.max(np.abs(free.focus_m)) < 1e-9
    limited = jack_bound(sched, Jacks(), "focus")
    assert limited.focus_rms_m > free.focus_rms_m
    assert jack_bound(sched, Jacks(), "mpc").focus_rms_m >= limited.focus_rms_m * (1 - 1e-6)
    assert np.max(np.abs(limited.strokes_m)) <= Jacks().travel_m * (1 + 1e-6)
    moves = np.abs(np.diff(limited.strokes_m, axis=0))
    assert np.max(moves) <= Jacks().rate_m_s * 60.0 * (1 + 1e-4) + 1e-9


def test_a_new_controller_is_one_registration_on_every_face(monkeypatch):
    """Issue 34 item 2: the controllers behind one contract and a registry; a registered name runs by name (and is
    a choice of `arecibo simulate --controller`), an object without the contract is refused naming the field."""
    from arecibo_casadi import cli
    from arecibo_casadi.control import registry
    from arecibo_casadi.errors import ConfigError

    monkeypatch.setitem(registry.CONTROLLERS, "never", Never)
    assert "never" in registry.controller_names() and registry.is_controller(Never())
    cfg = LOCKED.replace(**DOME)
    run = simulate(cfg, duration_s=120.0, controller="never", **RUN)
    assert all(not d["moved"] for d in run.extras["decisions"]) and len(run.extras["decisions"]) == 2
    parser = cli.build_parser()
    assert parser.parse_args(["simulate", "--tiedowns", "locked", "--controller", "never"]).controller == "never"

    class NoPrepare:
        period_s = 60.0

        def decide(self, t, seen, strokes, inputs):
            return None

    with pytest.raises(ConfigError, match="controller"):
        simulate(cfg, duration_s=60.0, controller=NoPrepare(), **RUN)
    with pytest.raises(ValueError, match="registered already"):
        registry.register_controller("mpc", Never)
    with pytest.raises(ValueError, match="identifier"):
        registry.register_controller("not a name", Never)


def test_the_mpc_floor_is_a_corners_tension():
    """The tiedowns' 5 kips (plus the MPC's margin) bounds a corner's tension, the sum of its cables, as the record
    reads it: a corner at 10 kips needs no slack from the QP; with the floor per cable (10 kips a corner plus the
    margin at two cables) it would."""
    from arecibo_casadi.control.mpc import Mpc

    class Probe(Mpc):
        def prepare(self, inputs, config, q0, setpoint_p, step_m=0.005):
            self.kept = inputs
            return super().prepare(inputs, config, q0, setpoint_p, step_m)

    probe = Probe()
    cfg = LOCKED.replace(**DOME)
    simulate(cfg, duration_s=60.0, controller=probe, **RUN)
    inputs, n = probe.kept, probe.kept.n_corners
    here = dict(zip(("focus_m", "roll_rad", "pitch_rad"), probe.preview(0.0)[:3], strict=True))
    floor = Jacks().min_tension_n + probe.tension_margin_n
    assert cfg.network.tiedowns_per_corner == 2 and floor < 10 * KIP_N < 2 * floor
    here["tiedown_n"] = np.full(n, 10 * KIP_N)
    probe._last = None
    probe.decide(60.0, here, np.zeros(n), inputs)
    assert probe.last_slack_kips < 0.5, probe.last_slack_kips


def test_the_mpc_slack_is_each_corners_largest_shortfall_over_its_plan():
    """The soft floor's one slack per corner (docs/model.md N49) is the corner's largest predicted shortfall below
    the floor over the knots of its plan: with every corner read at 2 kips (the floor 5 plus the margin cannot be
    reached within the jacks' rate) each corner's slack equals max_k (floor - tiedown_k) of the plan's own
    prediction, y_k = y + ff_k - ff_0 + G (s_k - s_0)."""
    from arecibo_casadi.control.jacks import output_vector
    from arecibo_casadi.control.mpc import Mpc

    class Probe(Mpc):
        def prepare(self, inputs, config, q0, setpoint_p, step_m=0.005):
            self.kept = inputs
            return super().prepare(inputs, config, q0, setpoint_p, step_m)

    probe = Probe(horizon=4)
    cfg = LOCKED.replace(**DOME)
    simulate(cfg, duration_s=60.0, controller=probe, **RUN)
    inputs, n = probe.kept, probe.kept.n_corners
    here = dict(zip(("focus_m", "roll_rad", "pitch_rad"), probe.preview(0.0)[:3], strict=True))
    here["tiedown_n"] = np.full(n, 2 * KIP_N)
    s0 = np.zeros(n)
    probe._last = None
    probe.decide(60.0, here, s0, inputs)
    predicted = output_vector(here) + probe._preview_knots(60.0) + (probe.G @ (probe.last_plan - s0).T).T
    floor = Jacks().min_tension_n + probe.tension_margin_n
    shortfall = np.max(floor - predicted[:, 3:], axis=0) / KIP_N
    assert np.all(shortfall > 1.0), shortfall
    np.testing.assert_allclose(probe.last_slacks_kips, shortfall, rtol=1e-6)


def test_the_relinearised_mpc_recomputes_its_sensitivity_at_the_pose_it_decides_at():
    """Issue 36 item 2: relinearised at the start's pose G is the one of prepare; along a track that moves the
    dome the relinearised G is the central difference at the new pose (checked by a second step size), and it
    differs from the start's (the dome's weight moves the sensitivity)."""
    from arecibo_casadi.control.mpc import Mpc
    from arecibo_casadi.model.wind import SteadyWind

    cfg = LOCKED.replace(**{"instruments.dome_mass_kg": 60e3})
    track = Track(times_s=(0.0, 1200.0), azimuth_deg=(0.0, 0.0), zenith_deg=(2.0, 18.0))
    ctl = Mpc(relinearise_every=1)
    run = simulate(cfg, SteadyWind(), 240.0, track=track, controller=ctl, **RUN)
    assert ctl.n_relinearised == len(run.extras["decisions"])  # at every decision
    G_run = ctl.G.copy()
    t_last = run.extras["decisions"][-1]["time_s"]
    strokes = np.array([run.extras["decisions"][-1][f"stroke{k}_m"] for k in range(3)])
    ctl.relinearise(t_last, strokes)
    # the same pose again (the rootfinder starts from another guess: its tolerance)
    np.testing.assert_allclose(ctl.G, G_run, rtol=1e-8, atol=1e-10 * np.abs(G_run).max())
    ctl._step_m = 0.0025
    ctl.relinearise(t_last, strokes)
    np.testing.assert_allclose(ctl.G, G_run, rtol=2e-3, atol=1e-9 * np.abs(G_run).max())
    start = Mpc().prepare(ctl._inputs, cfg, ctl._inputs.q0, ctl._inputs.p_base).G
    assert np.max(np.abs(G_run[:3] - start[:3])) > 0.01 * np.max(np.abs(start[:3]))
    with pytest.raises(ConfigError, match="relinearise_every"):
        Mpc(relinearise_every=-1)


def test_the_bounds_tiedown_floor_is_hard(short_night):
    """Issue 36: the bound is of strokes that keep every corner at or above the floor at every grid time (a soft
    floor let it trade the tiedowns for focus, so it was a bound of another problem): a floor above where the
    focus-optimal strokes leave the lowest corner binds exactly, and its focus is no better; a floor no strokes
    can hold is said to be infeasible, not given a figure."""
    from arecibo_casadi.control.bound import jack_bound
    from arecibo_casadi.errors import IntegrationError

    free = jack_bound(short_night, Jacks(min_tension_n=0.0), "focus")
    lowest = free.tiedown_per_corner_n.min()
    floor = lowest + 2 * KIP_N
    held = jack_bound(short_night, Jacks(min_tension_n=floor), "focus")
    assert held.tiedown_per_corner_n.min() >= floor - 1e-3 * KIP_N
    assert held.tiedown_per_corner_n.min() <= floor + 1e-2 * KIP_N  # the floor binds
    assert held.focus_rms_m >= free.focus_rms_m * (1 - 1e-9)
    with pytest.raises(IntegrationError, match="floor"):
        jack_bound(short_night, Jacks(min_tension_n=0.99 * Jacks().max_force_n), "focus")


def test_the_mpc_set_up_keeps_the_jacks_rate_after_its_first_move():
    """The set-up before the run is free, the moves after it are not: a set-up that planned every later move free
    (the former one) chose its strokes for the first knot alone, which the slow jacks then could not leave. The
    set-up's plan moves by at most the jacks' rate per decision after its first knot."""
    from arecibo_casadi.control.mpc import Mpc

    cfg = LOCKED.replace(**{"instruments.dome_mass_kg": 60e3})
    track = Track(times_s=(0.0, 1200.0), azimuth_deg=(0.0, 0.0), zenith_deg=(2.0, 18.0))
    ctl = Mpc(knots=(1, 2, 3, 5, 10))
    ramp = TemperatureRamp(-5.0, 0.0, 1200.0)
    simulate(cfg, duration_s=60.0, track=track, temperature_ramp=ramp, controller=ctl, **RUN)
    set_up = ctl.initial_strokes(ctl._inputs)
    plan = ctl.last_plan
    np.testing.assert_array_equal(plan[0], set_up)
    steps = np.abs(np.diff(plan, axis=0)) / np.diff(ctl.offsets)[:, None]
    assert np.max(steps) <= Jacks().rate_m_s * ctl.period_s * (1 + 1e-6) + 1e-9
    assert np.max(np.abs(set_up)) > 10 * Jacks().rate_m_s * ctl.period_s  # the first move itself is free


def test_knots_at_every_decision_are_the_uniform_horizon_and_bad_knots_are_refused():
    """Mpc(knots=(1..N)) is Mpc(horizon=N) to the bit (the spans are 1: the same QP); knots that are not strictly
    increasing integers >= 1, and a horizon below 1, are refused where the controller is made."""
    from arecibo_casadi.control.mpc import Mpc

    cfg = LOCKED.replace(**DOME)
    ramp = TemperatureRamp(-5.0, 0.0, 600.0)
    runs = [
        simulate(cfg, duration_s=240.0, temperature_ramp=ramp, controller=c, **RUN)
        for c in (Mpc(horizon=4), Mpc(knots=(1, 2, 3, 4)))
    ]
    np.testing.assert_array_equal(runs[0].states, runs[1].states)
    assert Mpc(knots=(1, 5, 20)).horizon == 3
    for bad in [(), (0, 1), (2, 2), (3, 1), (1.5, 2), (True, 2)]:
        with pytest.raises(ConfigError, match="mpc.knots"):
            Mpc(knots=bad)
    with pytest.raises(ConfigError, match="mpc.horizon"):
        Mpc(horizon=0)


def test_the_bound_measures_its_outputs_between_the_grid_times_as_a_run_does():
    """The bound's objective is the time mean of the square of its outputs interpolated linearly between the grid
    times (the jacks move between them; a run is measured every second): a ramp from 0 to 1 has a mean square of
    1/3, which its grid points alone (0, 1: 1/2) misstate; a constant its square; the weights positive definite."""
    from arecibo_casadi.control.bound import interval_weights, time_mean_square

    ramp = np.linspace(0.0, 1.0, 2)
    assert time_mean_square(ramp) == pytest.approx(1 / 3)
    assert time_mean_square(np.linspace(0.0, 1.0, 11)) == pytest.approx(1 / 3)
    assert time_mean_square(np.full(7, 2.0)) == pytest.approx(4.0)
    assert np.all(np.linalg.eigvalsh(interval_weights(9)) > 0)
