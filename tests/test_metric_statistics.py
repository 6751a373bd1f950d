"""The extremes' split into the method and the model (studies/metric_statistics.py, issue 37 items 2 and 6) on cases
with a known answer: the twins' maxima as an excursion with its interval, and the nonlinear effect's verdict."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pandas as pd

_SPEC = importlib.util.spec_from_file_location(
    "metric_statistics", Path(__file__).resolve().parents[1] / "studies" / "metric_statistics.py"
)
metric_statistics = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(metric_statistics)


def test_twin_maxima_is_the_seeds_mean_excursion_with_both_errors_in_its_interval():
    rng = np.random.default_rng(3)
    maxima = 10.0 + rng.normal(0.0, 0.5, 400)
    grp = pd.DataFrame({"tilt_rad_max": maxima, "twin_tilt_rad_max": maxima})
    se = 0.02
    out = metric_statistics.twin_maxima(grp, "tilt_rad", 9.0, se)
    assert math.isclose(out["twin_max_excursion"], maxima.mean() - 9.0, rel_tol=1e-12)
    half_seeds = 1.96 * maxima.std(ddof=1) / math.sqrt(maxima.size)
    # the synthesis's own error widens the interval in quadrature: a mutation dropping it narrows the interval
    assert math.isclose(out["twin_max_hi"] - out["twin_max_excursion"], math.hypot(half_seeds, 1.96 * se), rel_tol=1e-2)
    assert out["twin_max_hi"] - out["twin_max_excursion"] > half_seeds * 1.05


def test_twin_maxima_is_nan_without_a_twin():
    grp = pd.DataFrame({"tilt_rad_max": [1.0, 2.0], "twin_tilt_rad_max": [1.0, np.nan]})
    assert math.isnan(metric_statistics.twin_maxima(grp, "tilt_rad", 0.0, 0.0)["twin_max_excursion"])
    assert math.isnan(metric_statistics.twin_maxima(grp, "psi_rad", 0.0, 0.0)["twin_max_excursion"])


def test_the_nonlinear_effect_is_beyond_the_goal_only_over_its_whole_interval():
    goal = metric_statistics.EXTREME_GOAL
    # paired 10 % above the spectral value, its interval 8-12 %: beyond a 5 % goal
    out = metric_statistics.nonlinear_max_effect(1.0, 1.10, 1.08, 1.12)
    assert math.isclose(out["nonlinear_max_effect"], 0.10, rel_tol=1e-12)
    assert out["nonlinear_beyond_goal"] is (goal < 0.08)
    # the same effect with an interval reaching back to 3 %: not beyond it
    assert not metric_statistics.nonlinear_max_effect(1.0, 1.10, 1.03, 1.17)["nonlinear_beyond_goal"]
    # below the spectral value: beyond where the whole interval is below -goal
    assert metric_statistics.nonlinear_max_effect(1.0, 0.85, 0.82, 0.88)["nonlinear_beyond_goal"]
    assert not metric_statistics.nonlinear_max_effect(1.0, 0.85, 0.82, 0.99)["nonlinear_beyond_goal"]
    # no estimate: no verdict, never a silent one
    missing = metric_statistics.nonlinear_max_effect(1.0, float("nan"), 0.9, 1.1)
    assert math.isnan(missing["nonlinear_max_effect"]) and not missing["nonlinear_beyond_goal"]


def test_a_departure_from_the_twin_that_grows_with_the_gusts_is_called_the_models_nonlinearity():
    def rows(ratios):
        return pd.DataFrame(
            {
                "preset": "p",
                "wind_speed_m_s": 10.0,
                "metric": "psi_rad",
                "turbulence_intensity": [0.1, 0.2],
                "mc_rms": ratios,
                "twin_rms": [1.0, 1.0],
                "rms_verdict_paired": ["agrees", "differs"],
            }
        )

    grows = rows([0.97, 0.92])
    text = metric_statistics._intensity_scaling(grows, grows[grows.rms_verdict_paired == "differs"])
    assert "0.970 at 0.1, 0.920 at 0.2" in text and "in 1 of 1: the model's amplitude-dependent terms" in text
    # a departure the same at both intensities is linear in the gusts: not the nonlinearity
    flat = rows([0.95, 0.95])
    text = metric_statistics._intensity_scaling(flat, flat[flat.rms_verdict_paired == "differs"])
    assert "in 0 of 1: not all of them" in text
    assert metric_statistics._intensity_scaling(flat, flat.iloc[:0]) == ""
