"""Wind histories: ramp, turbulence statistics against their own targets, graph = numpy formula, seeds."""

import math

import casadi as ca
import numpy as np
import pytest
import scipy.integrate

from arecibo_casadi.errors import ConfigError
from arecibo_casadi.model.wind import (
    SERIES_PAD,
    Ramp,
    SteadyWind,
    Turbulence,
    WindField,
    n_wind_parameters,
    wind_expression,
)

MEAN = SteadyWind(speed_m_s=12.0, direction_deg=30.0)


def test_ramp_goes_from_zero_to_full():
    field = WindField(mean=MEAN, ramp=Ramp(start_s=0.1, end_s=1.1))
    w = field.velocity([0.0, 0.1, 0.6, 1.1, 5.0])
    speeds = np.linalg.norm(w, axis=1)
    np.testing.assert_allclose(speeds, [0.0, 0.0, 6.0, 12.0, 12.0], atol=1e-12)


def test_graph_wind_equals_numpy_wind():
    field = WindField(mean=MEAN, turbulence=Turbulence(seed=4, n_harmonics=50))
    theta = field.parameters()
    t = ca.SX.sym("t")
    th = ca.SX.sym("th", len(theta))
    fn = ca.Function("w", [t, th], [wind_expression(t, th, field.n_harmonics)])
    times = np.linspace(0.0, 70.0, 351)
    graph = np.asarray(fn.map(len(times))(times, theta)).T
    np.testing.assert_allclose(graph, field.velocity(times), atol=1e-12)


@pytest.mark.parametrize("spectrum", ["von_karman", "kaimal"])
def test_spectra_integrate_to_the_variance(spectrum):
    turb = Turbulence(intensity=0.15, spectrum=spectrum)
    for k, ratio in enumerate(turb.sigma_ratios):
        var, _ = scipy.integrate.quad(lambda f, k=k: float(turb.spectrum_density(f, 10.0, k)), 0.0, np.inf, limit=500)
        # von Karman's 70.8 is the rounded 70.78 of the literature: 1.4e-4 of the variance
        assert var == pytest.approx((0.15 * 10.0 * ratio) ** 2, rel=5e-4)


@pytest.mark.parametrize("spectrum", ["von_karman", "kaimal"])
def test_turbulence_meets_its_targets(spectrum):
    """Ensemble over seeds: zero mean and the target standard deviation of each component, within
    sampling error; the gusts along the wind axes are uncorrelated."""
    turb0 = Turbulence(intensity=0.1, spectrum=spectrum, n_harmonics=150, max_frequency_hz=1.5)
    times = np.linspace(5.0, 400.0, 800)
    samples = []
    for seed in range(60):
        turb = Turbulence(intensity=0.1, spectrum=spectrum, n_harmonics=150, max_frequency_hz=1.5, seed=seed)
        w = WindField(mean=MEAN, ramp=None, turbulence=turb).velocity(times) - MEAN.vector()
        samples.append(w @ MEAN.axes().T)  # longitudinal, lateral, vertical
    g = np.concatenate(samples)
    target = turb0.target_sigma_m_s(MEAN)
    # the sample std of 60 independent histories of 400 s: a few per cent
    np.testing.assert_allclose(g.std(axis=0), target, rtol=0.06)
    assert np.all(np.abs(g.mean(axis=0)) < 0.1 * target)
    corr = np.corrcoef(g.T)
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) < 0.1)
    # each harmonic carries its bin's variance, so the target is the spectrum's integral up to 1.5 Hz
    for k in range(3):
        band, _ = scipy.integrate.quad(
            lambda f, k=k: float(turb0.spectrum_density(f, MEAN.speed_m_s, k)), 0.0, 1.5, limit=400, points=[0.01, 0.1]
        )
        assert target[k] == pytest.approx(np.sqrt(band), rel=1e-3)
    # and it does not depend on the seed (the jitter moves frequencies within their bins)
    other = Turbulence(intensity=0.1, spectrum=spectrum, n_harmonics=150, max_frequency_hz=1.5, seed=9)
    np.testing.assert_allclose(other.target_sigma_m_s(MEAN), target, rtol=1e-12)


def test_turbulence_spectrum_matches_target_in_bands():
    """The power of one realisation in frequency bands equals the integral of the target spectrum."""
    turb = Turbulence(intensity=0.1, n_harmonics=400, max_frequency_hz=2.0, seed=7)
    dt = 0.05
    times = np.arange(0.0, 20 * turb.period_s, dt)
    w = WindField(mean=MEAN, ramp=None, turbulence=turb).velocity(times) - MEAN.vector()
    u = w @ MEAN.axes()[0]
    spec = np.abs(np.fft.rfft(u)) ** 2 * 2 * dt / len(u)
    freqs = np.fft.rfftfreq(len(u), dt)
    df = freqs[1]
    for lo, hi in [(0.02, 0.05), (0.05, 0.1), (0.1, 0.3), (0.3, 1.0), (1.0, 1.9)]:
        band = (freqs >= lo) & (freqs < hi)
        measured = spec[band].sum() * df
        target, _ = scipy.integrate.quad(lambda f: float(turb.spectrum_density(f, MEAN.speed_m_s, 0)), lo, hi)
        assert measured == pytest.approx(target, rel=0.15), (lo, hi)


def test_seed_reproduces_and_differs():
    a = WindField(mean=MEAN, turbulence=Turbulence(seed=1)).parameters()
    b = WindField(mean=MEAN, turbulence=Turbulence(seed=1)).parameters()
    c = WindField(mean=MEAN, turbulence=Turbulence(seed=2)).parameters()
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_no_wind_no_gusts():
    field = WindField(mean=SteadyWind(speed_m_s=0.0), turbulence=Turbulence())
    assert np.all(field.velocity(np.linspace(0, 10, 11)) == 0.0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"intensity": -0.1}, "turbulence.intensity"),
        ({"length_scale_m": 0.0}, "turbulence.length_scale_m"),
        ({"spectrum": "dryden"}, "turbulence.spectrum"),
        ({"seed": -1}, "turbulence.seed"),
        ({"n_harmonics": 0}, "turbulence.n_harmonics"),
    ],
)
def test_bad_turbulence_names_the_field(kwargs, name):
    with pytest.raises(ConfigError, match=name):
        Turbulence(**kwargs)


def test_bad_ramp_names_the_field():
    with pytest.raises(ConfigError, match="ramp.end_s"):
        Ramp(start_s=2.0, end_s=1.0)
    assert math.isclose(Ramp().factor(0.6), 0.5)


# --------------------------------------------------------------------------- gusts that do not repeat (issue 27)

GUST_MEAN = SteadyWind(speed_m_s=10.0, direction_deg=30.0)


def _series_field(duration_s=600.0, **kw) -> WindField:
    turbulence = Turbulence(intensity=0.15, synthesis="series", **kw)
    return WindField(mean=GUST_MEAN, ramp=None, turbulence=turbulence).resolved(duration_s)


def test_auto_keeps_the_harmonics_within_their_period_and_makes_a_series_beyond():
    field = WindField(mean=GUST_MEAN, turbulence=Turbulence(intensity=0.1))  # 200 harmonics to 2 Hz: 100 s
    assert field.resolved(70.0).n_harmonics == 200 and not field.resolved(100.0).is_series
    long = field.resolved(600.0)
    assert long.is_series and long.n_harmonics == 0 and long.turbulence.record_s == 600.0
    with pytest.raises(ConfigError, match="turbulence.record_s"):
        Turbulence(intensity=0.1, synthesis="series", record_s=100.0).resolved(600.0)


@pytest.mark.parametrize("spectrum", ["von_karman", "kaimal"])
def test_a_gust_series_carries_the_target_spectrum_and_variance(spectrum):
    """The series' periodogram over its period is the spectrum's integral over each bin, its variance the
    spectrum's integral up to f_max (scipy's quad on the analytic spectrum), per component: df <= 1 / duration."""
    field = _series_field(spectrum=spectrum)
    turb = field.turbulence
    f, edges, n = turb.series_frequencies()
    assert f[1] - f[0] <= 1.0 / 600.0 and n * turb.sample_step_s > 600.0
    _, _, samples = field.turbulence.series(GUST_MEAN)
    local = GUST_MEAN.axes() @ samples  # back to along-wind, lateral, vertical
    power = 2.0 * np.abs(np.fft.rfft(local, axis=1)) ** 2 / n**2  # one-sided: A^2 / 2 per bin
    bins = turb.bin_variances(GUST_MEAN, edges)
    k = np.rint(f * n * turb.sample_step_s).astype(int)
    np.testing.assert_allclose(power[:, k], bins, rtol=1e-9, atol=1e-14)
    for c in range(3):
        target, _ = scipy.integrate.quad(
            lambda x, c=c: float(turb.spectrum_density(x, GUST_MEAN.speed_m_s, c)),
            0.0,
            turb.max_frequency_hz,
            limit=400,
        )
        assert np.var(local[c]) == pytest.approx(target, rel=2e-3)  # the first bin's trapezoid on a peaked S


def test_a_gust_series_does_not_repeat_within_its_run():
    """Harmonics 0.01 Hz apart nearly repeat after 100 s (with the sign turned: the correlation at that lag is
    strongly negative); the series of a 600 s run does not."""
    t = np.arange(0.0, 500.0, 0.05)
    harmonics = WindField(mean=GUST_MEAN, ramp=None, turbulence=Turbulence(intensity=0.15, synthesis="harmonics"))

    def lag_correlation(field):
        u = field.velocity(t)[:, 0]
        lag = int(round(100.0 / 0.05))
        return np.corrcoef(u[:-lag], u[lag:])[0, 1]

    # the harmonics at (j - 1/2 +- 1/4) df: after 1/df each has turned by half a cycle, give or take the jitter
    assert lag_correlation(harmonics) < -0.4
    assert abs(lag_correlation(_series_field())) < 0.2


def test_the_graph_reads_a_series_window_as_numpy_interpolates_it():
    field = _series_field()
    n_window = field.window_samples(10.0)
    theta = ca.SX.sym("theta", n_wind_parameters(0, n_window))
    t = ca.SX.sym("t")
    fn = ca.Function("w", [t, theta], [wind_expression(t, theta, 0, n_window)])
    for start in (0.0, 123.45, 590.0):
        params = field.parameters(start, n_window)
        times = np.linspace(start, start + 10.0, 41)
        graph = np.array([np.asarray(fn(x, params)).ravel() for x in times])
        np.testing.assert_allclose(graph, field.velocity(times), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="beyond"):
        field.parameters(8 * 600.0 + 1.0, n_window)  # the FFT's period is 8 records and the margins


def test_a_run_on_a_gust_series_does_not_see_its_chunks():
    """A run fed window by window gives the same history for chunks of 10 s and of 3 s (the windows' edges are
    invisible), and its wind column is the series."""
    from arecibo_casadi.config.presets import original
    from arecibo_casadi.simulate import simulate

    cfg = original().replace(n_elements=3)
    field = WindField(mean=GUST_MEAN, turbulence=Turbulence(intensity=0.15, synthesis="series"))
    runs = [simulate(cfg, field, 30.0, integrator="cvodes-bdf", rtol=1e-9, atol=1e-11, chunk_s=c) for c in (10.0, 3.0)]
    a, b = (np.asarray(r.data["error_out_fp_m"]) for r in runs)
    assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a))  # the integrator's restarts at rtol 1e-9
    assert runs[0].wind.is_series and runs[0].wind.turbulence.record_s == 30.0


def test_a_run_on_a_gust_series_steps_between_its_samples():
    """The series is interpolated linearly, so the gusts' slope jumps at every sample: the run tells radau5-adaptive
    where (WindField.kinks), it ends its steps there and keeps its tolerance without rejections (told nothing: 663
    of 1553 steps rejected and an error of 1.5e-5, measured)."""
    from arecibo_casadi.config.presets import original
    from arecibo_casadi.simulate import simulate

    cfg = original().replace(n_elements=3)
    field = WindField(mean=GUST_MEAN, turbulence=Turbulence(intensity=0.15, synthesis="series"))
    ref = simulate(cfg, field, 30.0, integrator="cvodes-bdf", rtol=1e-11, atol=1e-13)
    run = simulate(cfg, field, 30.0)  # radau5-adaptive at its default rtol 1e-6
    a, b = (np.asarray(r.data["error_out_fp_m"]) for r in (run, ref))
    assert np.max(np.abs(a - b)) < 1e-7 * np.max(np.abs(b))  # measured 4.9e-9
    assert run.stats["n_error_test_failures"] < 0.02 * run.stats["n_steps"]  # 8 of 1394
    assert field.resolved(30.0).kinks(10.0) == pytest.approx((-10.0 - SERIES_PAD * 0.05, 0.05))


def test_a_failure_run_refuses_a_gust_series():
    from arecibo_casadi.config.presets import original
    from arecibo_casadi.simulate.failure import CableBreak, simulate_failure

    field = WindField(mean=GUST_MEAN, turbulence=Turbulence(intensity=0.15))
    with pytest.raises(ConfigError, match="turbulence.synthesis"):
        simulate_failure(original(), field, 300.0, breaks=[CableBreak(2, "main", 1, 1.0)])
