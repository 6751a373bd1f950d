"""Wind statistics that decide (issue 37 items 2 and 3): extremes that hold for a narrow-band response, the linear
twin, paired seeds.

* the synthesised maxima against an independent time-domain process with the same spectrum: an AR(2) process
  (its spectrum known in closed form, its samples made by recursion, not by an FFT), narrow-band, where Davenport's
  peak factor is far off;
* Vanmarcke's clump fraction at its limits;
* the linear twin against the spectral path: over the series' whole period its mean square is the sum of its
  lines' (Parseval), each line through the spectral path's transfer function, to round-off;
* paired seeds: where the nonlinear terms hardly act (intensity 0.02), the nonlinear-minus-twin difference of the
  seeds' variances is zero within a percent of the spectral variance.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.signal import lfilter

from arecibo_casadi.config.presets import original
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.model.wind import SteadyWind, Turbulence, WindField
from arecibo_casadi.spectral import (
    MAGNITUDE_METRICS,
    SpectralResponse,
    clump_fraction,
    linear_twin,
    peak_factor,
    spectral_response,
    transfer,
)


def _ar2(r: float, theta: float, dt: float):
    """An AR(2) process x_n = a1 x_n-1 + a2 x_n-2 + e_n (unit innovations): (a1, a2, its one-sided spectrum)."""
    a1, a2 = 2.0 * r * math.cos(theta), -(r**2)

    def spectrum(f):
        z = np.exp(-2j * math.pi * np.asarray(f) * dt)
        return 2.0 * dt / np.abs(1.0 - a1 * z - a2 * z**2) ** 2

    return a1, a2, spectrum


def test_the_synthesised_maxima_match_an_independent_narrow_band_process():
    dt, T = 0.1, 200.0
    a1, a2, spectrum = _ar2(0.9985, 2 * math.pi * 0.5 * dt, dt)  # 0.5 Hz, damping ratio about 1.5e-3
    f = np.concatenate([np.linspace(0.0, 0.45, 4000), np.linspace(0.45, 0.55, 20000), np.linspace(0.55, 5.0, 4000)])
    f = np.unique(f)
    fake = SimpleNamespace(
        duration_s=T, frequencies_hz=f, outputs=("x",), output_spectra=spectrum(f)[None, :]
    )  # the attributes synthesised_maxima reads
    synth = SpectralResponse.synthesised_maxima(fake, dt, records=96).loc["x"]
    # the independent path: one long recursion, split into windows of T after a burn-in of many decay times
    rng = np.random.default_rng(7)
    per = int(T / dt)
    x = lfilter([1.0], [1.0, -a1, -a2], rng.standard_normal(per * 1200 + 20000))[20000:]
    maxima = x.reshape(-1, per).max(axis=1)
    sigma = math.sqrt(np.trapezoid(spectrum(f), f))
    assert np.std(x) == pytest.approx(sigma, rel=0.03)  # the spectrum is the process's
    assert synth.expected_max_excursion == pytest.approx(np.mean(maxima), rel=0.03)
    nu = math.sqrt(np.trapezoid(f**2 * spectrum(f), f)) / sigma
    assert peak_factor(nu, T) * sigma > 1.15 * np.mean(maxima)  # Davenport overstates a narrow-band maximum


def test_the_clump_fraction_at_its_limits():
    assert clump_fraction(0.0, 3.0) == 0.0  # a pure tone: every crossing in one clump
    assert clump_fraction(1.0, 4.0) > 0.99  # white: independent crossings
    assert clump_fraction(0.3, 3.5) < clump_fraction(0.6, 3.5)


@pytest.fixture(scope="module")
def short_case():
    cfg = original()
    wind = SteadyWind(speed_m_s=10.0)
    field = WindField(mean=wind, turbulence=Turbulence(intensity=0.1, seed=3, synthesis="series")).resolved(100.0)
    steady = solve_equilibrium(cfg, wind)
    spec = spectral_response(cfg, wind, Turbulence(intensity=0.1), duration_s=100.0, equilibrium=steady)
    return cfg, field, steady, spec


def test_the_linear_twin_is_the_spectral_path_line_by_line(short_case):
    """The twin of every metric of the metric table (its names): the linear ones' mean square is the spectral
    path's line by line (Parseval), the state rows' and the tower-top forces' through the linearisation's own
    transfer (the states, and straight from the gusts); the magnitudes are the metric evaluated on the twin's rows
    (the tilt the angle of the body axis, here against the Euler angles' first-order tilt)."""
    from arecibo_casadi.spectral import _linear_metrics

    cfg, field, steady, spec = short_case
    f, W = field.turbulence.lines(field.mean)
    period = 1.0 / (f[1] - f[0])
    n = 2 * len(f) + 64
    times = np.arange(n) * period / n
    run = SimpleNamespace(config=cfg, wind=field, times_s=times)
    twin = linear_twin(run, steady)
    names = _linear_metrics(cfg, solve_equilibrium(cfg), 200)[0]
    assert set(twin) == set(names) | set(MAGNITUDE_METRICS)
    # the spectral path: each line through H(f) (per m/s along, across and up the wind), Parseval for the mean square
    H = transfer(*spec.modal_form, f)
    y = np.einsum("fyk,kf->fy", H, field.mean.axes() @ W)
    forces = [m for m in names if m.startswith("tower_top_tension_")]
    pairs = [("cm_x_m", "cm_along_m"), ("cm_z_m", "cm_z_m"), ("psi_rad", "psi_rad")]
    pairs += [(metric, "tower_top_force_" + metric[len("tower_top_tension_") :]) for metric in forces]
    assert len(forces) == 3  # the thesis's network: one chain per tower
    lines_rms = spec.harmonic_rms(field.turbulence)  # the series' own lines, its seed's phases
    for metric, output in pairs:
        j = spec.outputs.index(output)
        expected = math.sqrt(0.5 * np.sum(np.abs(y[:, j]) ** 2))
        x = twin[metric]
        assert np.sqrt(np.mean((x - np.mean(x)) ** 2)) == pytest.approx(expected, rel=1e-6), metric
        assert lines_rms[j] == pytest.approx(expected, rel=1e-9), metric
    # the forces' twin sits about the steady-wind tension
    for k, metric in enumerate(forces):
        assert np.mean(twin[metric]) == pytest.approx(steady.tower_top_tension_n[k], rel=1e-2), metric
    # a magnitude: the tilt from the twin's body axis is, to first order, the Euler angles' hypotenuse
    tilt = np.hypot(twin["phi_rad"], twin["theta_rad"])
    np.testing.assert_allclose(twin["tilt_rad"], tilt, rtol=1e-3, atol=1e-9)


def test_paired_seeds_are_unbiased_where_the_model_is_nearly_linear():
    from arecibo_casadi.sweep import run_case

    rows = [
        dict(
            preset="original",
            wind_speed_m_s=10.0,
            turbulence_intensity=0.02,
            seed=seed,
            gust_synthesis="series",
            duration_s=60.0,
            output_step_s=0.1,
            integrator="radau5-adaptive",
            jit=True,
            start="stationary",
            linear_twin=True,
            outputs="all",
        )
        for seed in range(3)
    ]
    results = [run_case(r) for r in rows]
    assert all(r["error"] == "" for r in results)
    for metric in ("cm_z_m", "cm_x_m", "psi_rad"):
        var = np.array([r[f"{metric}_rms"] ** 2 for r in results])
        twin = np.array([r[f"twin_{metric}_rms"] ** 2 for r in results])
        assert abs(np.mean(var - twin)) < 0.01 * np.mean(twin), metric
        assert np.std(var - twin) < 0.1 * np.std(var) + 1e-30  # the twin carries the seeds' scatter


def test_the_lines_summed_by_fft_are_the_direct_sum():
    """The twin's and the stationary start's sum over a gust series' lines by one inverse FFT (the lines at k df,
    the times at t0 + m dt, 1 / (df dt) an integer) is the direct sum of complex exponentials; off those grids the
    direct sum is used."""
    from arecibo_casadi.spectral import _sum_lines, _sum_lines_fft

    rng = np.random.default_rng(0)
    # an even and an odd number of bins (the real inverse FFT's half-spectrum ends differently), lines beyond it
    for period_s in (480.1, 480.0):
        df = 1.0 / period_s
        omega = 2.0 * math.pi * np.arange(1, 6000) * df
        c = rng.normal(size=(3, omega.size)) + 1j * rng.normal(size=(3, omega.size))
        for t0 in (0.0, 37.3):
            times = t0 + 0.1 * np.arange(2000)
            direct = (c @ np.exp(1j * np.outer(omega, times))).real
            fast = _sum_lines_fft(c, omega, times)
            assert fast is not None
            assert np.max(np.abs(fast - direct)) <= 1e-10 * np.max(np.abs(direct))
    # incommensurate: random frequencies, or a step that does not divide the period
    assert _sum_lines_fft(c, omega * (1 + rng.uniform(0, 0.01, omega.size)), times) is None
    assert _sum_lines_fft(c, omega, t0 + 0.0937 * np.arange(2000)) is None
    odd = omega * (1 + rng.uniform(0, 0.01, omega.size))
    assert np.allclose(_sum_lines(c, odd, times[:100]), (c @ np.exp(1j * np.outer(odd, times[:100]))).real)


def test_the_monte_carlos_tolerance_leaves_its_statistics_as_a_tight_run_gives_them():
    """The Monte Carlo runs at rtol 1e-4, atol 1e-6 (studies.monte_carlo.RTOL, ATOL), not the library's 1e-6: its
    rms and extremes of a case (the study's row, 60 s) agree with a run at 1e-9 to 1e-4 of themselves, far inside
    a 20-seed interval (about 2 %); the case table's rtol and atol reach the integrator (the counters move)."""
    from arecibo_casadi.studies.monte_carlo import cases_monte_carlo
    from arecibo_casadi.sweep import run_case

    row = cases_monte_carlo(False, seeds=1, duration_s=60.0).iloc[0].to_dict()
    row.update(preset="original", wind_speed_m_s=10.0, turbulence_intensity=0.1, linear_twin=False)
    loose, tight = run_case(row), run_case({**row, "rtol": 1e-9, "atol": 1e-11})
    assert loose["error"] == "" and tight["error"] == ""
    assert loose["solver_n_steps"] < 0.5 * tight["solver_n_steps"]
    for metric in ("cm_z_m", "cm_x_m", "psi_rad", "error_out_fp_m", "tower_top_tension_t1_n"):
        for stat in ("rms", "max"):
            a, b = loose[f"{metric}_{stat}"], tight[f"{metric}_{stat}"]
            assert abs(a - b) <= 1e-4 * abs(b), (metric, stat, a, b)
