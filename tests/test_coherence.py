"""Coherent gusts (issue 37 item 4, docs/model.md N51): the coherence model's limits, the gust points' series and
their cross-spectrum, the zoned model against the uniform one, and the frequency-domain path against its
full-coherence limit and against its own independent-point limit."""

from __future__ import annotations

import math
import subprocess
import sys

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from arecibo_casadi.config.presets import original
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.model.assemble import build_system, build_zoned, gust_zones, structure_of
from arecibo_casadi.model.geometry import gust_points_m
from arecibo_casadi.model.wind import SteadyWind, Turbulence, WindField, placed

WIND = SteadyWind(speed_m_s=10.0, direction_deg=30.0)


def _coherent(**kw) -> Turbulence:
    return Turbulence(intensity=0.1, coherence="davenport", synthesis="series", **kw)


def test_coherence_matrix_limits():
    """coh = L L^T is 1 on the diagonal and between coincident points at every frequency, symmetric, below 1
    between separated points, and decays with frequency and with the decay constant."""
    pts = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (100.0, 0.0, 0.0), (0.0, 200.0, 0.0))
    f = np.array([0.0, 0.01, 0.1, 1.0])
    L = _coherent(points_m=pts).coherence_factor(f, 10.0)
    coh = np.einsum("fpr,fqr->fpq", L, L)
    np.testing.assert_allclose(np.diagonal(coh, axis1=1, axis2=2), 1.0, atol=1e-9)
    np.testing.assert_allclose(coh[:, 0, 1], 1.0, atol=1e-9)  # zero separation
    np.testing.assert_allclose(coh, np.swapaxes(coh, 1, 2), atol=1e-12)
    np.testing.assert_allclose(coh[:, 0, 2], np.exp(-12.0 * f * 100.0 / 10.0), atol=1e-9)
    np.testing.assert_allclose(coh[:, 0, 3], np.exp(-12.0 * f * 200.0 / 10.0), atol=1e-9)
    stronger = _coherent(points_m=pts, coherence_decay=24.0).coherence_factor(f, 10.0)
    assert np.all(np.einsum("fr,fr->f", stronger[:, 0], stronger[:, 2])[1:] < coh[1:, 0, 2])


def test_gust_points_on_the_chords():
    """The platform's point first, then per chain points on its chord from the tower top to the attachment, in
    order from the top; each element reads the point that covers it."""
    cfg = original()
    pts = gust_points_m(cfg, 5)
    assert pts.shape == (1 + 3 * 5, 3)
    np.testing.assert_allclose(pts[0], [0.0, 0.0, cfg.network.reference_cm_z_m])
    chain0 = pts[1:6]
    radial = np.hypot(chain0[:, 0], chain0[:, 1])
    assert np.all(np.diff(radial) < 0)  # from the tower inward
    np.testing.assert_allclose(np.diff(radial), np.diff(radial)[0], rtol=1e-9)  # element midpoints: evenly spaced
    zones = gust_zones(structure_of(cfg), 2)
    assert zones[0] == [1, 1, 1, 2, 2] and zones[2] == [5, 5, 5, 6, 6]
    with pytest.raises(ConfigError, match="points_per_cable"):
        gust_points_m(cfg, 6)


def test_zoned_model_is_the_uniform_one_at_one_velocity():
    """The zoned right-hand side and outputs with every point at one air velocity are the model's; the Jacobian per
    point sums to the uniform one; a chain's point moves only that chain's nodes and the platform."""
    cfg = original()
    structure = structure_of(cfg)
    system = build_system(structure)
    zoned = build_zoned(structure, 2)
    from arecibo_casadi.equilibrium import equilibrium_parameters, solve_equilibrium

    eq = solve_equilibrium(cfg, WIND)
    p = np.array(equilibrium_parameters(eq))
    rng = np.random.default_rng(1)
    x = eq.state + 1e-3 * rng.standard_normal(eq.state.size)
    w = WIND.vector() + rng.standard_normal(3)
    W = np.tile(w, zoned.n_points)
    np.testing.assert_allclose(zoned.rhs(x, W, p), system.rhs(x, w, p), rtol=1e-12, atol=1e-12)
    for a, b in zip(zoned.outputs(x, W, p), system.outputs(x, w, p), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=1e-12)
    xs, Ws = ca.SX.sym("x", x.size), ca.SX.sym("W", W.size)
    ws = ca.SX.sym("w", 3)
    Bz = np.asarray(ca.Function("b", [xs, Ws], [ca.jacobian(zoned.rhs(xs, Ws, p), Ws)])(x, W))
    B = np.asarray(ca.Function("b", [xs, ws], [ca.jacobian(system.rhs(xs, ws, p), ws)])(x, w))
    np.testing.assert_allclose(Bz.reshape(x.size, -1, 3).sum(axis=1), B, rtol=1e-9, atol=1e-12)
    lay = system.layout
    nq = lay.nq
    chain1_nodes = np.concatenate([np.arange(nq, 2 * nq)[lay.node(1, k)] for k in range(1, cfg.n_elements)])
    chain0_nodes = np.concatenate([np.arange(nq, 2 * nq)[lay.node(0, k)] for k in range(1, cfg.n_elements)])
    point = 3  # chain 1's first point (zone 1 + 1 * 2)
    column = Bz[:, 3 * point : 3 * point + 3]
    assert np.abs(column[chain1_nodes]).max() > 0
    assert np.abs(column[chain0_nodes]).max() == 0
    platform = np.arange(nq, 2 * nq)[lay.cm]
    assert np.abs(Bz[platform, 0:3]).max() > 0  # the platform's point: its truss drag


def test_series_points_carry_the_coherence_and_the_spectrum():
    """Each point's series has the target variance; the lines' cross-spectrum over a band of neighbouring lines
    is the model's coherence (its sampling error ~ 1/sqrt(lines)); the decay 0 series is the full-coherence one."""
    cfg = original()
    turb = placed(_coherent(seed=3).resolved(600.0), cfg)
    f, W = turb.lines(WIND)
    assert W.shape == (3 * turb.n_points, f.size)
    _, edges, _ = turb.series_frequencies()
    target = np.sqrt(turb.bin_variances(WIND, edges).sum(axis=1))
    along = WIND.axes()[0]
    for p in range(turb.n_points):
        u = along @ W[3 * p : 3 * p + 3]  # the along-wind lines of point p
        np.testing.assert_allclose(math.sqrt(0.5 * np.sum(np.abs(u) ** 2)), target[0], rtol=0.05)
    band = (f > 0.02) & (f < 0.03)  # ~ 48 lines per 0.01 Hz at df = 1 / 4800 s: ~ 2000 lines over [0.02, 0.03] Hz
    u0, u2 = along @ W[0:3], along @ W[6:9]
    estimate = np.mean(u0[band] * np.conj(u2[band])).real / math.sqrt(
        np.mean(np.abs(u0[band]) ** 2) * np.mean(np.abs(u2[band]) ** 2)
    )
    d = np.linalg.norm(np.subtract(turb.points_m[0], turb.points_m[2]))
    expected = np.mean(np.exp(-12.0 * f[band] * d / WIND.speed_m_s))
    assert abs(estimate - expected) < 4.0 / math.sqrt(band.sum()), (estimate, expected)
    full = Turbulence(intensity=0.1, synthesis="series", seed=3).resolved(600.0)
    limit = placed(_coherent(seed=3, coherence_decay=0.0).resolved(600.0), cfg)
    _, _, s_full = full.series(WIND)
    _, _, s_limit = limit.series(WIND)
    for p in range(limit.n_points):
        np.testing.assert_allclose(s_limit[3 * p : 3 * p + 3], s_full, atol=1e-5 * s_full.std())


def test_spectral_full_coherence_limit_and_the_cross_spectral_matrix():
    """Decay 0: every output's rms and every linear metric's is full coherence's to 1e-9. At Davenport's decay the
    spectra through the Cholesky factor are the cross-spectral matrix's, sum_k S_k sum_pq H_pk coh_pq conj(H_qk),
    summed directly; coherence lowers the along-wind and vertical motion."""
    from arecibo_casadi.spectral import spectral_response, transfer

    cfg = original()
    full = spectral_response(cfg, WIND, Turbulence(intensity=0.1))
    limit = spectral_response(cfg, WIND, Turbulence(intensity=0.1, coherence="davenport", coherence_decay=0.0))
    np.testing.assert_allclose(limit.rms, full.rms, rtol=1e-9)
    m_full, m_limit = full.metrics(), limit.metrics()
    linear = m_full["treatment"] == "linear"
    np.testing.assert_allclose(m_limit["rms"][linear], m_full["rms"][linear], rtol=1e-9)
    res = spectral_response(cfg, WIND, Turbulence(intensity=0.1, coherence="davenport", points_per_cable=2))
    f = res.frequencies_hz
    H = transfer(*res.modal_form, f)  # per point's gusts, not mixed
    H = H.reshape(f.size, H.shape[1], -1, 3)
    pts = np.asarray(res.turbulence.points_m)
    d = np.linalg.norm(pts[:, None] - pts[None, :], axis=2)
    coh = np.exp(-12.0 * f[:, None, None] * d[None] / WIND.speed_m_s)
    spectra = np.einsum("fypk,fpq,fyqk,kf->yf", H, coh, np.conj(H), res.gust_spectra[:3]).real
    np.testing.assert_allclose(res.output_spectra, spectra, rtol=1e-6, atol=1e-12 * spectra.max())
    assert res.rms[0] < full.rms[0] and res.rms[2] < full.rms[2]


def test_spectral_line_expectation_is_the_spectrum():
    """The coherent series' lines, averaged over their phases (harmonic_rms without phases), give the spectral rms
    within the line grid's error."""
    from arecibo_casadi.spectral import spectral_response

    # 2400 s: df = 1 / 19200 Hz, three lines within yaw's half-power band (damping ratio 2e-4 at 0.42 Hz)
    turb = _coherent(points_per_cable=2).resolved(2400.0)
    res = spectral_response(original(), WIND, turb)
    lines = res.harmonic_rms(turb, phases=False)
    np.testing.assert_allclose(lines[:6], res.rms[:6], rtol=0.03)


def test_coherent_run_at_decay_zero_is_the_full_run():
    """A run with a gust per point, all of them one (decay 0), follows the full-coherence run: the graph's points
    read the same series (to the coherence factor's nugget, 1e-6 of the gusts)."""
    import arecibo_casadi as ac

    cfg = original()
    runs = []
    for turb in (
        Turbulence(intensity=0.1, synthesis="series"),
        Turbulence(intensity=0.1, synthesis="series", coherence="davenport", coherence_decay=0.0),
    ):
        field = WindField(mean=WIND, ramp=None, turbulence=turb)
        runs.append(ac.simulate(cfg, field, 20.0, start="mean_wind", output_step_s=0.5))
    a, b = runs
    motion = np.abs(a.states - a.states[:, :1]).max()
    assert motion > 0
    assert np.abs(a.states - b.states).max() < 1e-4 * motion


def test_coherence_refusals():
    """Harmonics cannot carry a gust per point; a failure run's gusts are one; a point count above the elements
    and the coherence flags without coherent gusts are refused in one line naming the flag."""
    with pytest.raises(ConfigError, match="turbulence.synthesis"):
        Turbulence(intensity=0.1, coherence="davenport", synthesis="harmonics")
    with pytest.raises(ConfigError, match="turbulence.coherence"):
        Turbulence(intensity=0.1, coherence="partial")
    assert Turbulence(intensity=0.1, coherence="davenport").resolved(60.0).synthesis == "series"
    from arecibo_casadi.simulate.failure import _failure_wind

    with pytest.raises(ConfigError, match="turbulence.coherence"):
        _failure_wind(WindField(mean=WIND, turbulence=Turbulence(intensity=0.1, coherence="davenport")), 60.0)
    for argv, flag in (
        (["spectral", "--wind-speed", "10", "--coherence-decay", "3"], "--coherence-decay"),
        (
            ["simulate", "--wind-speed", "10", "--turbulence-intensity", "0.1", "--gust-points-per-cable", "2"],
            "--gust-points-per-cable",
        ),
        (
            [
                "simulate",
                "--wind-speed",
                "10",
                "--turbulence-intensity",
                "0.1",
                "--coherence",
                "davenport",
                "--gust-points-per-cable",
                "9",
                "--duration",
                "1",
            ],
            "points_per_cable",
        ),
    ):
        run = subprocess.run([sys.executable, "-m", "arecibo_casadi", *argv], capture_output=True, text=True)
        assert run.returncode == 2, run.stderr
        assert flag in run.stderr and "Traceback" not in run.stderr
        assert len(run.stderr.strip().splitlines()) == 1


def test_case_table_coherence_columns():
    """A case table's coherence columns reach the run request; a decay given with full coherence is refused."""
    from arecibo_casadi.sweep import case_spec, run_request, validate_cases

    row = {
        "wind_speed_m_s": 10.0,
        "turbulence_intensity": 0.1,
        "coherence": "davenport",
        "gust_points_per_cable": 2,
        "duration_s": 5.0,
    }
    validate_cases(pd.DataFrame([row]))
    req = run_request(case_spec(row), WIND)
    assert (req.coherence, req.points_per_cable, req.coherence_decay) == ("davenport", 2, 12.0)
    turb = req.wind_field().turbulence
    assert turb.coherent and turb.points_per_cable == 2
    with pytest.raises(ConfigError, match="coherence_decay"):
        validate_cases(pd.DataFrame([{**row, "coherence": "full", "coherence_decay": 5.0}]))
    with pytest.raises(ConfigError, match="gust_points_per_cable"):
        validate_cases(pd.DataFrame([{**row, "gust_points_per_cable": 1.5}]))


def test_the_size_check_counts_the_points_series():
    """A coherent run's estimate carries its points' series: 46 points of an as-built hour are hundreds of MB more
    than one gust for the structure."""
    from arecibo_casadi.config.presets import get_preset
    from arecibo_casadi.simulate import budget

    cfg = get_preset("upgraded_as_built")
    one = Turbulence(intensity=0.1, synthesis="series").resolved(3600.0)
    many = placed(_coherent(points_per_cable=5).resolved(3600.0), cfg)
    assert many.n_points == 46
    a = budget.simulation(cfg, 3600.0, 0.1, "radau5-adaptive", True, 0, gusts=one)
    b = budget.simulation(cfg, 3600.0, 0.1, "radau5-adaptive", True, 0, gusts=many)
    assert a.memory_bytes == budget.simulation(cfg, 3600.0, 0.1, "radau5-adaptive", True, 0).memory_bytes
    assert b.memory_bytes - a.memory_bytes > 3e8
