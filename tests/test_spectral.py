"""The frequency-domain response (issue 27): a textbook case, the static limit, Parseval against long runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import arecibo_casadi as ac
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.model.wind import Turbulence, WindField
from arecibo_casadi.spectral import frequency_grid, peak_factor, spectral_response, transfer

WIND = ac.SteadyWind(speed_m_s=10.0, direction_deg=20.0)


@pytest.mark.parametrize("zeta", [1e-4, 0.01, 0.2])
def test_single_dof_under_white_noise_has_the_analytic_rms(zeta):
    """m x'' + c x' + k x = F, one-sided force spectrum S0: variance S0 / (4 k c), at any damping (the grid follows
    the resonance however narrow)."""
    m, k, s0 = 2.0, 50.0, 3.0
    c = 2.0 * zeta * math.sqrt(k * m)
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    B, C, D = np.array([[0.0], [1.0 / m]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    lam, V = np.linalg.eig(A)
    f_n = math.sqrt(k / m) / (2 * math.pi)
    f = frequency_grid(lam, 400.0 * f_n)
    H = transfer(lam, C @ V, np.linalg.solve(V, B), D, f)
    variance = np.trapezoid(np.abs(H[:, 0, 0]) ** 2 * s0, f)
    assert variance == pytest.approx(s0 / (4 * k * c), rel=3e-3)


def test_the_zero_frequency_response_is_the_rootfinders_static_sensitivity():
    """H(0) for the along-wind gust equals d(equilibrium)/dU by central differences of the rootfinder."""
    cfg = ac.original()
    res = spectral_response(cfg, WIND)
    lo = ac.solve_equilibrium(cfg, ac.SteadyWind(speed_m_s=9.99, direction_deg=20.0))
    hi = ac.solve_equilibrium(cfg, ac.SteadyWind(speed_m_s=10.01, direction_deg=20.0))
    axes = WIND.axes()
    h0 = transfer(*res.modal_form, np.array([1e-9]))[0, :, 0].real
    d_cm = (hi.cm_position_m - lo.cm_position_m) / 0.02
    i = res.outputs.index
    assert h0[i("cm_along_m")] == pytest.approx(axes[0] @ d_cm, rel=1e-4)
    assert h0[i("cm_z_m")] == pytest.approx(d_cm[2], rel=1e-4)
    d_force = (hi.tower_top_tension_n - lo.tower_top_tension_n) / 0.02
    assert h0[i("tower_top_force_t1_n")] == pytest.approx(d_force[0], rel=1e-4)


@pytest.fixture(scope="module")
def damped_case():
    """A small gust on a damped platform (so that a run reaches its steady state in seconds), and a 650 s run."""
    cfg = ac.original()
    eq = ac.solve_equilibrium(cfg, WIND)
    turb = Turbulence(intensity=0.02, n_harmonics=100, max_frequency_hz=1.0, seed=1, synthesis="harmonics")
    res = spectral_response(cfg, WIND, turb, equilibrium=eq, extra_damping_per_s=0.3)
    run = ac.simulate(
        cfg,
        WindField(mean=WIND, ramp=None, turbulence=turb),
        650.0,
        x0=eq.state,
        output_step_s=0.1,
        extra_damping_per_s=0.3,
    )
    return res, run


def _run_series(res, run):
    fr = run.frame[run.frame.time_s > 50.0]
    axes = WIND.axes()
    return {
        "cm_along_m": axes[0, 0] * fr.cm_x_m + axes[0, 1] * fr.cm_y_m,
        "cm_across_m": axes[1, 0] * fr.cm_x_m + axes[1, 1] * fr.cm_y_m,
        "cm_z_m": fr.cm_z_m,
        "theta_rad": fr.theta_rad,
        "tower_top_force_t1_n": fr.tower_top_tension_t1_n,
    }


def test_parseval_the_gust_historys_variance_is_that_of_a_long_nonlinear_run(damped_case):
    """The linear model's variance under the run's very harmonics equals the std of 600 s of the full nonlinear
    model (within 2 %: the window's finite length)."""
    res, run = damped_case
    exact = dict(zip(res.outputs, res.harmonic_rms(), strict=True))
    for name, series in _run_series(res, run).items():
        assert series.std(ddof=0) == pytest.approx(exact[name], rel=0.02), name


def test_over_the_phases_the_harmonics_give_the_spectrums_integral(damped_case):
    """With the resonances wider than the harmonics' step, the expected variance of the discrete gusts is the
    continuous spectrum's integral (the frequency grid and the runs' harmonics, two discretisations of one
    integral, within 1 %)."""
    res, _ = damped_case
    assert np.allclose(res.harmonic_rms(phases=False), res.rms, rtol=0.01)


def test_davenports_peak_factor():
    a = math.sqrt(2 * math.log(1000.0))
    assert peak_factor(1.0, 1000.0) == pytest.approx(a + 0.5772156649015329 / a)
    assert peak_factor(0.001, 10.0) == 1.0  # fewer than e up-crossings: no asymptotic peak factor


def test_expected_extremes_bracket_the_mean_by_the_peak_factor():
    res = spectral_response(ac.original(), WIND, Turbulence(intensity=0.1))
    st = res.statistics
    assert np.allclose(st.expected_max - st["mean"], st.peak_factor * st.rms)
    assert (st.peak_factor > 2.5).all() and (st.peak_factor < 5).all()


def test_strong_gusts_and_slack_cables_are_flagged():
    assert spectral_response(ac.original(), WIND, Turbulence(intensity=0.1)).warnings == []
    strong = spectral_response(ac.original(), WIND, Turbulence(intensity=0.4))
    assert any("drag" in w for w in strong.warnings)


def test_bad_input_names_the_field():
    with pytest.raises(ac.ConfigError, match="speed"):
        spectral_response(ac.original(), ac.CALM)
    with pytest.raises(ac.ConfigError, match="duration"):
        spectral_response(ac.original(), WIND, duration_s=-1.0)
    with pytest.raises(ac.ConfigError, match="equilibrium"):
        spectral_response(ac.original(), WIND, equilibrium=ac.solve_equilibrium(ac.original()))


def test_the_command_prints_json_writes_its_folder_and_refuses_calm_air(tmp_path, capsys):
    import json

    from arecibo_casadi import cli

    assert cli.main(["spectral", "--wind-speed", "10", "--json", "--out", str(tmp_path / "sp")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["statistics"]["cm_along_m"]["rms"] > 0 and summary["provenance"]["config"]["name"] == "original"
    # both maxima, the one to use, and the step they were sampled at (issue 37 item 2 in every face)
    heave = summary["statistics"]["cm_z_m"]
    assert heave["extreme_method"] in ("davenport", "synthesis") and isinstance(heave["davenport_holds"], bool)
    assert summary["extremes_sampled_every_s"] == 0.1 and heave["synthesised_max"] > heave["mean"]
    assert "synthesised_max" in (tmp_path / "sp" / "statistics.csv").read_text().splitlines()[0]
    assert cli.main(["spectral", "--wind-speed", "10", "--output-step", "0.5", "--json"]) == 0
    coarse = json.loads(capsys.readouterr().out)
    assert coarse["extremes_sampled_every_s"] == 0.5
    assert coarse["statistics"]["cm_z_m"]["synthesised_max"] != heave["synthesised_max"]
    assert cli.main(["spectral", "--wind-speed", "10", "--output-step", "-1"]) == 2
    assert "--output-step" in capsys.readouterr().err
    assert {p.name for p in (tmp_path / "sp").iterdir()} >= {"statistics.csv", "spectra.csv", "spectra.png"}
    assert cli.main(["spectral"]) == 2
    assert "wind.speed_m_s" in capsys.readouterr().err
    assert ac.spectral_response is spectral_response


def test_a_gust_series_resolves_the_resonances_that_its_record_cannot():
    """A gust series (issue 27 item 2, N39) is one period of an FFT 8 records long: its expected response variance
    over the phases, sum_jk |H_yk(f_j)|^2 var_kj on its own frequencies, is the spectral integral within 3 % for
    every output, although the heave mode's half-power band (about 0.0006 Hz) is narrower than 1 / record."""
    from arecibo_casadi.spectral import transfer

    res = spectral_response(ac.original(), WIND, Turbulence(intensity=0.15))
    turb = Turbulence(intensity=0.15, synthesis="series").resolved(610.0)
    f, edges, _ = turb.series_frequencies()
    H = transfer(*res.modal_form, f)
    expected = np.sqrt(np.einsum("fyk,kf->y", np.abs(H) ** 2, turb.bin_variances(WIND, edges)))
    np.testing.assert_allclose(expected, res.rms, rtol=0.03)  # 0.1 % in heave, 2 % in yaw


def _stationary_case():
    from arecibo_casadi import original, solve_equilibrium
    from arecibo_casadi.model.wind import SteadyWind, Turbulence, WindField

    cfg = original().replace(n_elements=3)
    mean = SteadyWind(speed_m_s=10.0)
    field = WindField(mean=mean, ramp=None, turbulence=Turbulence(intensity=0.02, seed=3)).resolved(100.0)
    return cfg, field, solve_equilibrium(cfg, mean)


def test_the_periodic_response_solves_the_linearised_model():
    """A code check of periodic_response: its states satisfy dx/dt = A (x - x_eq) + B gust(t) (central differences,
    1e-4 s), for the harmonics and for a series (whose lines are shifted to t = 0)."""
    from arecibo_casadi.equilibrium import equilibrium_parameters
    from arecibo_casadi.model.assemble import structure_of
    from arecibo_casadi.model.wind import Turbulence, WindField
    from arecibo_casadi.spectral import linearisation, periodic_response

    cfg, field, eq = _stationary_case()
    p = np.array(equilibrium_parameters(eq))
    A, B, _, _ = (np.asarray(m) for m in linearisation(structure_of(cfg))(eq.state, field.mean.vector(), p))
    series = WindField(mean=field.mean, ramp=None, turbulence=Turbulence(intensity=0.02, synthesis="series"))
    for f in (field, series.resolved(100.0)):
        t, h = np.array([0.0, 13.7, 61.2]), 1e-4
        x = periodic_response(cfg, f, eq, t)
        rate = (periodic_response(cfg, f, eq, t + h) - periodic_response(cfg, f, eq, t - h)) / (2 * h)
        gust = (f.velocity(t) - f.mean.vector()).T
        expected = A @ (x - eq.state[:, None]) + B @ gust
        assert np.abs(rate - expected).max() <= 1e-5 * np.abs(expected).max()


def test_a_stationary_start_has_no_spin_up():
    """Issue 37 item 1: from the stationary start the nonlinear run follows its linear twin (the periodic response
    to the same gusts) within 2 % of the twin's rms from t = 0, in heave, yaw (the slowest mode, damping ratio ~2e-4)
    and surge; from the steady-wind state it does not (its transient is as large as the response itself)."""
    from arecibo_casadi.simulate import simulate
    from arecibo_casadi.spectral import periodic_response

    cfg, field, eq = _stationary_case()
    gaps = {}
    for start in ("stationary", "mean_wind"):
        sim = simulate(cfg, field, 100.0, start=start, output_step_s=0.5)
        twin = periodic_response(cfg, field, eq, sim.times_s)
        gaps[start] = [np.abs(sim.states[i] - twin[i]).max() / (twin[i] - eq.state[i]).std() for i in (0, 2, 5)]
        assert sim.summary()["start"] == start
    assert max(gaps["stationary"]) < 0.02, gaps
    assert min(gaps["mean_wind"]) > 0.5, gaps


def test_the_extremes_set_both_maxima_side_by_side_and_use_the_synthesis():
    """Issue 37 item 2 in every face: `arecibo spectral` and the API give Davenport's and the synthesis's maxima and
    use the synthesis's: where Vanmarcke's clump fraction calls the up-crossings independent (the upwind tower's
    force at 10 m/s), Davenport's maximum still stands more than 10 % above the synthesis's (docs/model.md N44)."""
    res = spectral_response(ac.original(), WIND, Turbulence(intensity=0.1))
    st = res.extremes(0.1)
    for col in ("expected_max", "synthesised_max", "synthesis_standard_error", "extreme_max", "extreme_method"):
        assert col in st
    assert (st.extreme_max == st.synthesised_max).all() and set(st.extreme_method) == {"synthesis"}
    holds = st.davenport_holds.astype(bool)
    assert holds.any()
    excess = (st.expected_max - st["mean"]) / (st.synthesised_max - st["mean"])
    assert (excess[holds] > 1.1).all(), excess[holds]
    # the synthesis's maximum lies above the mean and, for a narrow band, below Davenport's
    moving = st.rms > 0
    assert (st.synthesised_max[moving] > st["mean"][moving]).all()
    with pytest.raises(ConfigError, match="output_step_s"):
        res.extremes(0.0)


@pytest.fixture(scope="module")
def locked_case():
    """The record's telescope with its tiedowns locked (chains, tiedowns and their cable groups) in 10 m/s."""
    cfg = ac.get_preset("as_observed_2020").replace(**{"network.tiedowns": "locked"})
    res = spectral_response(cfg, WIND, Turbulence(intensity=0.1))
    return cfg, res, res.metrics(0.1)


def test_the_spectral_response_reports_every_metric_a_run_reports_by_its_name(locked_case):
    """Issue 34 item 4: `arecibo spectral` and `arecibo simulate` answer one question under one set of names: the
    spectral table's metrics are the run's indicator metrics, in the run's order (the thesis's focal-plane errors,
    tilt and pointing accuracy, the feed's, forces per chain, per real cable, utilisations, the tiedowns)."""
    cfg, _, table = locked_case
    run = ac.simulate(cfg, WindField(mean=WIND, turbulence=Turbulence(intensity=0.1)), 2.0, output_step_s=1.0)
    assert list(table.index) == list(run.indicators.index)
    assert {"error_in_fp_m", "tilt_rad", "pointing_error_arcsec", "utilisation_t1_tiedown"} <= set(table.index)
    assert np.all(np.isfinite(table[["mean", "rms", "expected_max"]].to_numpy(dtype=float)))


def test_the_linear_metrics_are_their_rows_and_the_magnitudes_keep_their_second_moment(locked_case):
    """A linear metric is its raw output's linear map exactly (the chain's force, the centre's height less the
    zero-wind reference, a utilisation the real cable's tension over its strength); a magnitude, synthesised, keeps
    the exact second moment of its Gaussian components: E|v|^2 = |mean v|^2 + the components' variances (the
    in-plane error from the centre's x and y about the zero-wind reference; 3 %: the synthesis's sampling)."""
    from arecibo_casadi.model.loads import group_index

    cfg, res, table = locked_case
    st = res.statistics
    assert table.loc["tower_top_tension_t1_main_n", "rms"] == pytest.approx(
        st.loc["tower_top_force_t1_main_n", "rms"], rel=1e-12
    )
    ref = ac.solve_equilibrium(cfg)
    assert table.loc["error_out_fp_m", "mean"] == pytest.approx(
        st.loc["cm_z_m", "mean"] - ref.cm_position_m[2], abs=1e-12
    )
    assert table.loc["error_out_fp_m", "rms"] == pytest.approx(st.loc["cm_z_m", "rms"], rel=1e-12)
    strength = {g["cable"].lower().replace(":", "_"): g["strength"] for g in group_index(cfg)}
    for label in ("t1_main", "t1_tiedown"):
        ratio = table.loc[f"utilisation_{label}", "rms"] / table.loc[f"tension_per_real_cable_{label}_n", "rms"]
        assert ratio == pytest.approx(1 / strength[label], rel=1e-9)
    x, y = table.loc["cm_x_m"], table.loc["cm_y_m"]
    second = (x["mean"] - ref.cm_position_m[0]) ** 2 + (y["mean"] - ref.cm_position_m[1]) ** 2 + x.rms**2 + y.rms**2
    e = table.loc["error_in_fp_m"]
    assert e["mean"] ** 2 + e.rms**2 == pytest.approx(second, rel=0.03)
    assert table.loc["error_in_fp_m", "treatment"].startswith("magnitude")
    assert table.loc["max_utilisation", "mean"] >= table.filter(like="utilisation_", axis=0)["mean"].max() - 1e-9


def test_what_every_seed_shares_is_computed_once_and_keyed_by_all_it_depends_on():
    """The gust bins' variances and the linearisation's modes are kept per process for the seeds of a case: the
    kept bins are the computation's to the bit and read-only, another seed shares them, another intensity does not;
    the kept modes are one object for the same equilibrium and mean wind, and others for another extra damping."""
    from arecibo_casadi.spectral import _modes_about

    turb = Turbulence(intensity=0.1, seed=3, synthesis="series", record_s=60.0)
    _, edges, _ = turb.series_frequencies()
    kept = turb.bin_variances(WIND, edges)
    np.testing.assert_array_equal(kept, turb._bin_variances_now(WIND.speed_m_s, edges))
    assert not kept.flags.writeable
    from dataclasses import replace

    assert replace(turb, seed=9).bin_variances(WIND, edges) is kept
    stronger = replace(turb, intensity=0.2).bin_variances(WIND, edges)
    np.testing.assert_allclose(stronger, 4.0 * kept, rtol=1e-12)
    cfg = ac.original()
    eq = ac.solve_equilibrium(cfg, WIND, reference=ac.solve_equilibrium(cfg))
    a = _modes_about(cfg, eq, WIND.vector(), 0.0)
    assert _modes_about(cfg, eq, WIND.vector(), 0.0) is a
    b = _modes_about(cfg, eq, WIND.vector(), 0.05)
    assert b is not a and np.max(np.abs(b[0].real - a[0].real)) > 0.01


def test_the_windowed_rms_is_what_a_window_of_the_run_reports():
    """The metric table's ``rms_windowed`` (the expectation of a run's rms about its own mean, eq. 6.9: the
    variance less the window mean's, through the Fejer kernel) against an independent path: Gaussian records of the
    platform's height synthesised from its own spectrum, each cut into windows of the run's length sampled at its
    step, their variances about their own means averaged. A short run (5 s) where the window takes 6 % of the
    variance: the deficit below the stationary variance is the synthesis's within a fifth of itself."""
    res = spectral_response(ac.original(), ac.SteadyWind(speed_m_s=10.0), Turbulence(intensity=0.1), duration_s=5.0)
    table = res.metrics(0.1)
    stationary, windowed = table.loc["cm_z_m", "rms"], table.loc["cm_z_m", "rms_windowed"]
    S = res.output_spectra[res.outputs.index("cm_z_m")]
    f = res.frequencies_hz
    dt, per, long = 0.1, 50, 2**15
    k = np.arange(long // 2 + 1)
    fk = k / (long * dt)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (S[1:] + S[:-1]) * np.diff(f))])
    edges = np.clip(np.column_stack([fk - 0.5 / (long * dt), fk + 0.5 / (long * dt)]), 0.0, None)
    var = np.diff(np.interp(edges, f, cumulative, left=0.0, right=cumulative[-1]), axis=1)[:, 0]
    rng = np.random.default_rng(5)
    window_vars = []
    for _ in range(48):
        lines = np.sqrt(2.0 * var) * (long / 2.0) * np.exp(2j * math.pi * rng.random(k.size))
        x = np.fft.irfft(lines, n=long)
        window_vars.extend(x[: (long // per) * per].reshape(-1, per).var(axis=1))
    deficit = 1.0 - windowed**2 / stationary**2
    assert deficit > 0.03
    assert 1.0 - np.mean(window_vars) / stationary**2 == pytest.approx(deficit, rel=0.2)


def test_a_series_lines_rms_is_its_seeds_mean_and_a_window_takes_its_share():
    """The lines of a gust series (a grid every seed shares): the phases-averaged line sum is the mean over seeds of
    each seed's own, within sampling; a window of the run's length reports less (the Fejer kernel at each line)."""
    from dataclasses import replace

    res = spectral_response(ac.original(), ac.SteadyWind(speed_m_s=10.0), Turbulence(intensity=0.1), duration_s=100.0)
    turb = Turbulence(intensity=0.1, synthesis="series").resolved(100.0)
    expected = res.harmonic_rms(turb, phases=False) ** 2
    seeds = np.mean([res.harmonic_rms(replace(turb, seed=k)) ** 2 for k in range(60)], axis=0)
    np.testing.assert_allclose(seeds, expected, rtol=0.12)
    windowed = res.harmonic_rms(turb, phases=False, window_s=100.0, step_s=0.1)
    assert np.all(windowed < np.sqrt(expected)) and np.all(windowed > 0.5 * np.sqrt(expected))
    with pytest.raises(ConfigError, match="window_s"):
        res.harmonic_rms(Turbulence(intensity=0.1), window_s=100.0)
