"""Wind fatigue (issue 27 item 6): the S-N curves as published, rainflow damage of known histories, and the
spectral estimates (narrow-band, Dirlik) against rainflow counts of long Gaussian histories."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arecibo_casadi.fatigue import SN_CURVES, rainflow_damage, spectral_damage_rate


def test_the_curves_as_asce_19_quotes_them():
    # Paton et al.: N = (479.4 / R)^3.74, R in percent of the breaking strength; API RP 2FP1: N = 731 / P^4.09
    assert SN_CURVES["paton_2001"].cycles(0.2) == pytest.approx((479.4 / 20.0) ** 3.74, rel=1e-12)
    assert SN_CURVES["api_rp2fp1"].cycles(0.2) == pytest.approx(731.0 / 0.2**4.09, rel=1e-12)


def test_rainflow_damage_of_a_sine_is_its_cycles_over_n():
    curve, strength, amplitude = SN_CURVES["paton_2001"], 1.0e6, 5.0e4
    t = np.linspace(0.0, 100.0, 100_001)  # 100 cycles of 1 Hz
    force = 2.0e6 + amplitude * np.sin(2 * math.pi * t)
    expected = 100.0 / curve.cycles(2 * amplitude / strength)
    assert rainflow_damage(force, strength, curve) == pytest.approx(expected, rel=0.01)


def _gaussian(spectrum, df, n, seed):
    """A Gaussian history of the one-sided spectrum on the grid k df (random phases, n samples of 1/(n df))."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, n // 2)
    amp = np.sqrt(2.0 * spectrum(k * df) * df)
    X = np.zeros(n // 2 + 1, dtype=complex)
    X[k] = 0.5 * n * amp * np.exp(1j * rng.uniform(0, 2 * math.pi, len(k)))
    return np.fft.irfft(X, n), k * df, spectrum(k * df)


@pytest.mark.parametrize(
    "method, spectrum, tolerance",
    [
        # a narrow band about 0.5 Hz: the narrow-band formula is exact in the limit
        ("narrow_band", lambda f: np.exp(-(((f - 0.5) / 0.01) ** 2)), 0.1),
        # a broad band (irregularity factor 0.32, like a gust-driven force): Dirlik's closed form, fitted to rainflow
        # counts of such histories (the narrow-band formula overestimates it by 1.8)
        ("dirlik", lambda f: (f < 5.0) / (1.0 + (f / 0.3) ** 2), 0.1),
    ],
)
def test_the_spectral_damage_matches_rainflow_counts_of_a_long_history(method, spectrum, tolerance):
    curve, strength = SN_CURVES["paton_2001"], 50.0
    n, dt = 2**20, 0.05
    x, f, s = _gaussian(spectrum, 1.0 / (n * dt), n, 1)
    moments = tuple(float(np.trapezoid(f**j * s, f)) for j in (0, 1, 2, 4))
    counted = rainflow_damage(x, strength, curve) / (n * dt)
    assert spectral_damage_rate(moments, strength, curve, method) == pytest.approx(counted, rel=tolerance)


def test_the_spectral_range_moments_against_their_densities_integrated():
    """Issue 38's blind spot: a change to the narrow-band (Rayleigh) formula passed every test (the rainflow check
    holds to 10 %). Each closed form against its density integrated numerically: the narrow band's E[S^m] with S
    twice a Rayleigh amplitude of variance m0, at the up-crossing rate; Dirlik's E[S^m] from his density of
    Z = S / (2 sqrt(m0)) (an exponential and two Rayleigh terms), which must also integrate to one."""
    from scipy.integrate import quad

    from arecibo_casadi.fatigue import range_moment

    m0, m1, m2, m4 = 4.0, 1.1, 0.5, 0.2  # a broad band: the irregularity factor 0.56
    sigma = math.sqrt(m0)
    # Dirlik (1985): xm, gamma, D1..D3, R, Q as published
    xm = m1 / m0 * math.sqrt(m2 / m4)
    g = m2 / math.sqrt(m0 * m4)
    d1 = 2 * (xm - g**2) / (1 + g**2)
    r = (g - xm - d1**2) / (1 - g - d1 + d1**2)
    d2 = (1 - g - d1 + d1**2) / (1 - r)
    d3 = 1 - d1 - d2
    q = 1.25 * (g - d3 - d2 * r) / d1

    def density(z):
        exponential = d1 / q * math.exp(-z / q)
        return exponential + d2 * z / r**2 * math.exp(-(z**2) / (2 * r**2)) + d3 * z * math.exp(-(z**2) / 2)

    def rayleigh(a):
        return a / sigma**2 * math.exp(-(a**2) / (2 * sigma**2))

    assert quad(density, 0, np.inf)[0] == pytest.approx(1.0, abs=1e-9)
    for m in (3.0, 3.74, 4.09):
        narrow = quad(lambda a, m=m: (2 * a) ** m * rayleigh(a), 0, np.inf)[0]
        es, rate = range_moment(m, m0, m1, m2, m4, "narrow_band")
        assert es == pytest.approx(narrow, rel=1e-9) and rate == pytest.approx(math.sqrt(m2 / m0), rel=1e-12)
        ez = quad(lambda z, m=m: z**m * density(z), 0, np.inf)[0]
        es, rate = range_moment(m, m0, m1, m2, m4, "dirlik")
        assert es == pytest.approx((2 * sigma) ** m * ez, rel=1e-8) and rate == pytest.approx(math.sqrt(m4 / m2))
