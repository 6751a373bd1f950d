"""The telescope as the observatory measured it (issue 35): tiedowns, temperature, the record study.

* the preset's tiedown modulus is the committed fit's (to the 2002 jack ratio), reproduced here;
* the jacks' static response against a hand computation of the corners: vertical tiedowns of stiffness
  n E A / l in parallel with the suspension (its stiffness from the constant-jack platform's response to its
  weight), each tiedown growing by alpha L with its temperature;
* the record study's quick mode writes its figures with computed verdicts.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from arecibo_casadi.config.presets import AS_OBSERVED_2020_TIEDOWN_MODULUS_PA, as_observed_2020
from arecibo_casadi.control.jacks import static_jack_response
from arecibo_casadi.equilibrium import locked_tiedown_lengths, solve_equilibrium
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.studies import run_study
from arecibo_casadi.studies.record import JACK_RATIO_2002, fit_tiedown_modulus, record_config


def test_the_presets_tiedown_modulus_is_the_committed_fit():
    fitted = fit_tiedown_modulus(record_config().replace(**{"network.tiedown_modulus_pa": None}))
    assert fitted == pytest.approx(AS_OBSERVED_2020_TIEDOWN_MODULUS_PA, rel=1e-9)
    assert static_jack_response(as_observed_2020()).jack_ratio == pytest.approx(JACK_RATIO_2002, rel=1e-9)


def _suspension_stiffness(cfg, h=2000.0) -> float:
    """The constant-jack platform's vertical stiffness, N/m: its weight's change over its drop (central)."""
    z = [
        solve_equilibrium(cfg.replace(**{"platform.mass_kg": cfg.platform.mass_kg + s * h})).cm_position_m[2]
        for s in (-1.0, 1.0)
    ]
    return 2.0 * h * cfg.gravity_m_s2 / (z[0] - z[1])


@pytest.mark.parametrize("modulus", [AS_OBSERVED_2020_TIEDOWN_MODULUS_PA, 156.912e9])
def test_the_jacks_response_equals_the_hand_computation_of_the_corners(modulus):
    cfg = as_observed_2020().replace(**{"network.tiedown_modulus_pa": modulus})
    constant = cfg.replace(**{"network.tiedowns": "constant"})
    k_suspension = _suspension_stiffness(constant)
    lengths = locked_tiedown_lengths(cfg.replace(**{"network.tiedowns": "locked"}))
    tds = derive(cfg).tiedowns
    k_tiedowns = sum(td.area_m2 * modulus / length for td, length in zip(tds, lengths, strict=True))
    alpha = cfg.network.thermal_expansion_per_k
    # with constant jacks the tiedowns hold their pull whatever their temperature: the suspension's own motion
    warm = [
        solve_equilibrium(constant.replace(**{"network.temperature_change_k": s})).cm_position_m[2] for s in (-1, 1)
    ]
    free = (warm[1] - warm[0]) / 2.0
    # a vertical tiedown from its anchor to its corner (at the centre of mass's height): its chord L, stretched
    # from l by its tension, so a metre of stroke (of l) frees L / l metres of chord, and a kelvin alpha L
    chord = solve_equilibrium(constant).cm_position_m[2] - np.array([td.anchor_m[2] for td in tds])
    stretch = float(np.mean(chord / np.array(lengths)))
    share = k_tiedowns / (k_suspension + k_tiedowns)
    response = static_jack_response(cfg)
    assert response.height_per_stroke == pytest.approx(share * stretch, rel=1e-4)
    expected = (1 - share) * free + share * alpha * float(np.mean(chord))
    assert response.height_per_kelvin_m == pytest.approx(expected, rel=1e-3)
    assert response.stroke_per_kelvin_m == pytest.approx(-response.height_per_kelvin_m * response.jack_ratio)


def test_a_tiedowns_expansion_lets_the_platform_rise():
    """Locked jacks: turning the tiedowns' expansion off lowers the platform's rate by the rise of a stroke of
    alpha l (within 1e-3: a stroke also puts w ds more cable in the air, an expansion does not add weight)."""
    cfg = as_observed_2020()
    on, off = (static_jack_response(cfg.replace(**{"network.tiedown_expansion": v})) for v in (True, False))
    lengths = locked_tiedown_lengths(cfg.replace(**{"network.tiedowns": "locked"}))
    expected = on.height_per_stroke * cfg.network.thermal_expansion_per_k * float(np.mean(lengths))
    assert on.height_per_kelvin_m - off.height_per_kelvin_m == pytest.approx(expected, rel=1e-3)


def test_the_jacks_response_needs_tiedowns():
    with pytest.raises(ConfigError, match="network.tiedowns"):
        static_jack_response(as_observed_2020().replace(**{"network.tiedowns": "none"}))


@pytest.mark.parametrize(
    "field, value",
    [
        ("network.tiedown_modulus_pa", 1e6),
        ("network.tiedown_modulus_pa", float("nan")),
        ("network.platform_expansion", 1),
    ],
)
def test_the_new_fields_refuse_bad_values(field, value):
    with pytest.raises(ConfigError, match=field):
        as_observed_2020().replace(**{field: value})


@pytest.mark.study
def test_record_study_quick(tmp_path):
    assert run_study("record", ["--quick", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "record.md").read_text()
    figures = pd.read_csv(tmp_path / "record_figures.csv")
    assert set(figures.status) == {"fitted", "predicted", "identity", "remeasured"}
    # the Dec 2007 jack ratio re-measures the fitted 2002 figure: never counted among the predictions
    assert (figures[figures.figure.str.contains("second measurement")].status == "remeasured").all()
    assert (figures[figures.status == "fitted"].verdict == "fitted (not agreement)").all()
    judged = figures[figures.status != "fitted"]
    assert set(judged.verdict) <= {"agrees", "disagrees"} and judged.criterion.notna().all()
    assert "## The height per F with the jacks still: candidate causes" in text and "nan" not in text


def test_the_load_causes_include_the_other_public_height():
    """The full study's candidate at 137 m: the calibration's offset hangs the platform there (a bracket's far end
    had no equilibrium: the full study failed there), and the deeper platform's main carries less."""
    from arecibo_casadi.studies.record import _offset_for_height, load_causes

    cfg = record_config()
    offset = _offset_for_height(cfg, 137.0)
    constant = cfg.replace(**{"network.tiedowns": "constant", "network.main_length_offset_m": offset})
    assert solve_equilibrium(constant).cm_position_m[2] == pytest.approx(137.0, abs=1e-3)
    causes = load_causes(cfg, quick=False).set_index("variant")
    assert causes.t4_main_kips.iloc[-1] < causes.t4_main_kips.iloc[0]
