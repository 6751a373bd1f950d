"""The observatory's sensors and the Kalman filter a controller reads them through (issue 36 item 3,
arecibo_casadi.control.estimator)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arecibo_casadi.control.estimator import Estimator, Sensors, estimator_for, kalman_update
from arecibo_casadi.errors import ConfigError

RUN_S = 600.0


def _night_run(sensors, duration_s=RUN_S):
    """A calm stretch of the operations study's night under the MPC, reading through ``sensors``."""
    from arecibo_casadi.control.track import TemperatureRamp, source_track
    from arecibo_casadi.model.wind import SteadyWind
    from arecibo_casadi.simulate import simulate
    from arecibo_casadi.studies import operations as op

    cfg = op.scenario(0.0)
    return simulate(
        cfg,
        SteadyWind(speed_m_s=0.0),
        duration_s,
        output_step_s=1.0,
        track=source_track(op.DECLINATION_DEG, duration_s),
        temperature_ramp=TemperatureRamp(op.COOLING_K, 0.0, duration_s),
        controller="mpc",
        sensors=sensors,
    )


@pytest.fixture(scope="module")
def observed():
    """(the run, its estimator) on the default sensors."""
    est = Estimator()
    return _night_run(est), est


def test_kalman_update_is_the_textbook_scalar_one():
    """One reading of a scalar: the gain P / (P + R), the variance P R / (P + R)."""
    v, P = kalman_update(np.array([1.0]), np.array([[4.0]]), np.eye(1), np.array([[1.0]]), np.array([3.0]))
    assert v[0] == pytest.approx(1.0 + 0.8 * 2.0)
    assert P[0, 0] == pytest.approx(0.8)


def _linear_run(est, extra_distomat_m=0.0, extra_load_n=0.0, steps=6000):
    """The truth a random walk along the filter's own disturbance directions (the model's change known, zero here),
    read by the sensors with their errors, and with errors beyond the sensors' figures (``extra_distomat_m`` on each
    distomat reading, ``extra_load_n`` on each period's load-cell mean: a vibrating platform's, one sigma): the
    empirical mean square of the filter's error over its stated variance, in focus, roll, pitch and each corner's
    height."""
    rng = np.random.default_rng(1)
    n, dt = est._n, 60.0
    walk = np.array([est.temperature_walk_k] + [est.length_walk_m] * n) ** 2 / 3600.0
    truth = np.zeros(len(est.v))
    est.v = truth.copy()
    est.P = np.zeros_like(est.P)
    est._innovations = {"load": [], "distomat": []}
    est.extra_variance = {"load": 0.0, "distomat": 0.0}
    distomat_sigma = math.hypot(est.sensors.distomat_sigma_m, extra_distomat_m)
    errors, variances = [], []
    for k in range(steps):
        truth = truth + est.Gamma @ (np.sqrt(walk * dt) * rng.standard_normal(n + 1))
        loads = truth[3 : 3 + n] + est.sensors.load_cell_sigma_n * rng.standard_normal((60, n))
        loads = loads + extra_load_n * rng.standard_normal(n)
        distomat = None
        if k % 2 == 0:
            distomat = truth[5 + n : 5 + 2 * n] + distomat_sigma * rng.standard_normal(n)
        est.predict(np.zeros_like(truth), dt)
        est.update(list(loads), distomat)
        if k >= 200:
            errors.append(est.v - truth)
            variances.append(np.diag(est.P).copy())
    errors, variances = np.array(errors), np.array(variances)
    return {i: np.mean(errors[:, i] ** 2) / np.mean(variances[:, i]) for i in [0, 1, 2, *range(5 + n, 5 + 2 * n)]}


def test_the_filters_covariance_is_its_error_on_a_long_linear_run(observed):
    """Over a long linear run with the sensors' own errors the empirical variance of the filter's error is the
    variance the filter states (its P), within sampling error, with its covariance matching on (it adds nothing
    where the innovations are what the sensors' figures make them) and off."""
    _, est = observed
    for window in (est.adapt_window, 0):
        est.adapt_window = window
        for i, ratio in _linear_run(est).items():
            assert ratio == pytest.approx(1.0, abs=0.12), (window, i, ratio)
    est.adapt_window = Estimator().adapt_window


def test_covariance_matching_keeps_the_filter_honest_on_a_vibrating_platform(observed):
    """Readings with errors beyond the sensors' figures (3 mm on each distomat reading, 2 kN on each load-cell mean:
    the order of a platform vibrating in 10 m/s wind): matched to its innovations the filter's stated variance is
    its error's within 20 %; on the sensors' figures alone it states tens to hundreds of times too little."""
    _, est = observed
    for i, ratio in _linear_run(est, 3e-3, 2000.0).items():
        assert ratio == pytest.approx(1.0, abs=0.2), (i, ratio)
    est.adapt_window = 0
    assert min(_linear_run(est, 3e-3, 2000.0).values()) > 10.0
    est.adapt_window = Estimator().adapt_window


def test_the_estimate_follows_the_truth_within_its_sigma(observed):
    """In the run itself: the focus estimate against the true state at each decision is within a few of the
    filter's own sigma, and every decision after the first had its load cells' readings."""
    run, est = observed
    log = [e for e in run.extras["estimates"] if "focus_error_of_estimate_m" in e]
    assert len(log) >= RUN_S / 60 - 1 and all(e["readings_load"] == 60 for e in log)
    z = np.array([e["focus_error_of_estimate_m"] / e["focus_sigma_m"] for e in log])
    # a consistent filter's normalised error has an rms near 1 (0.96 here; 2.2 with the readings' ages ignored)
    assert np.max(np.abs(z)) < 4.0 and np.sqrt(np.mean(z**2)) < 1.5, z
    assert run.summary()["operation"]["sensors"]["sensors"]["distomat_period_s"] == 120.0


def test_near_perfect_sensors_give_the_truth():
    """With errors a thousandth of the observatory's the estimate is the truth (the readings' rows pick the
    corners' tensions and heights): within 0.2 mm of focus, the drift of the night over one reading's age."""
    s = Sensors(distomat_sigma_m=1e-6, load_cell_sigma_n=0.4)
    run = _night_run(Estimator(sensors=s, initial_temperature_k=5.0, initial_length_m=1e-2), duration_s=360.0)
    log = [e for e in run.extras["estimates"] if "focus_error_of_estimate_m" in e]
    assert max(abs(e["focus_error_of_estimate_m"]) for e in log) < 2e-4


def test_the_controller_keeps_every_limit_reading_the_sensors(observed):
    """Every sample of the run: each stroke within the travel, each move within the rate."""
    from arecibo_casadi.control.jacks import Jacks

    run, _ = observed
    jacks = Jacks()
    f = run.frame
    strokes = f[[c for c in f.columns if c.startswith("stroke")]].to_numpy()
    assert strokes.shape[1] == 3
    assert np.all(np.abs(strokes) <= jacks.travel_m * (1 + 1e-12))
    rate = np.abs(np.diff(strokes, axis=0)) / np.diff(f["time_s"].to_numpy())[:, None]
    assert np.all(rate <= jacks.rate_m_s * (1 + 1e-6))


@pytest.mark.parametrize(
    ("field", "value"),
    [("distomat_period_s", 0.0), ("distomat_sigma_m", math.nan), ("load_cell_sigma_n", -1.0), ("seed", -1)],
)
def test_sensors_refuse_a_bad_field(field, value):
    with pytest.raises(ConfigError, match=f"sensors.{field}"):
        Sensors(**{field: value})


@pytest.mark.parametrize("value", [-1, 1.5, True, 10001])
def test_the_estimator_refuses_a_bad_adapt_window(value):
    with pytest.raises(ConfigError, match="estimator.adapt_window"):
        Estimator(adapt_window=value)


def test_sensors_are_refused_by_name_and_without_a_controller():
    from arecibo_casadi.config.presets import get_preset
    from arecibo_casadi.model.wind import SteadyWind
    from arecibo_casadi.simulate import simulate

    with pytest.raises(ConfigError, match="sensors"):
        estimator_for("distomats")
    assert estimator_for("perfect") is None and isinstance(estimator_for("observatory"), Estimator)
    cfg = get_preset("as_observed_2020").replace(**{"network.tiedowns": "locked"})
    with pytest.raises(ConfigError, match="without a controller"):
        simulate(cfg, SteadyWind(), 10.0, sensors="observatory")
