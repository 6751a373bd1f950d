"""Modal analysis: checked against independent paths (finite differences, a hand estimate, the FFT of a
nonlinear free decay) and against the symmetry of the zero-wind state."""

import math

import numpy as np
import pytest

from arecibo_casadi import SteadyWind, original, solve_equilibrium
from arecibo_casadi.equilibrium import model_parameters
from arecibo_casadi.modal import linearisation_function, modal_analysis
from arecibo_casadi.model.assemble import build_system, structure_of
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.model.wind import CALM
from arecibo_casadi.simulate import simulate


@pytest.fixture(scope="module")
def modes_original():
    return modal_analysis(original())


@pytest.fixture(scope="module")
def modes_exact_undamped():
    return modal_analysis(original().replace(tower_top_model="exact"), damped=False)


@pytest.mark.parametrize("tower_top_model", ["exact", "closed_form"])
def test_undamped_eigenvalues_are_conjugate_pairs_on_imaginary_axis(tower_top_model):
    m = modal_analysis(original().replace(tower_top_model=tower_top_model), damped=False)
    lam = m.all_eigenvalues
    scale = np.abs(lam).max()
    assert np.abs(lam.real).max() < 1e-10 * scale
    upper = np.sort(lam[lam.imag > 0].imag)
    lower = np.sort(-lam[lam.imag < 0].imag)
    assert len(upper) == len(lower) == m.layout.nq
    np.testing.assert_allclose(upper, lower, rtol=1e-10)


def test_conservative_model_has_symmetric_stiffness(modes_exact_undamped, modes_original):
    assert modes_exact_undamped.stiffness_asymmetry < 1e-10
    # the thesis's closed-form tower top is not derived from a potential: a small, reported asymmetry
    assert 1e-8 < modes_original.stiffness_asymmetry < 1e-3


@pytest.mark.parametrize("wind_speed", [0.0, 10.0])
def test_damped_modes_decay(wind_speed):
    m = modal_analysis(original(), SteadyWind(speed_m_s=wind_speed))
    assert np.all(m.all_eigenvalues.real < 0)
    assert np.all(m.table.damping_ratio > 0)


def test_wind_adds_damping_to_platform_modes(modes_original):
    windy = modal_analysis(original(), SteadyWind(speed_m_s=10.0))
    for k in (0, 4):  # heave, first pendulum-free surge
        assert windy.table.damping_ratio[k] > modes_original.table.damping_ratio[k]


def test_casadi_jacobian_matches_central_differences(modes_original):
    """The exact Jacobian against central differences at two step sizes: same frequencies."""
    config = original()
    system = build_system(structure_of(config))
    p = model_parameters(config)
    x0 = modes_original.equilibrium.state
    a_exact = modes_original.jacobian
    lo = np.sort(np.abs(np.linalg.eigvals(a_exact)))
    for h in (1e-4, 1e-6):
        a_fd = np.zeros_like(a_exact)
        for j in range(len(x0)):
            dx = np.zeros_like(x0)
            dx[j] = h * max(1.0, abs(x0[j]) * 1e-2)
            f_plus = np.asarray(system.rhs(x0 + dx, np.zeros(3), p)).ravel()
            f_minus = np.asarray(system.rhs(x0 - dx, np.zeros(3), p)).ravel()
            a_fd[:, j] = (f_plus - f_minus) / (2 * dx[j])
        assert np.abs(a_fd - a_exact).max() < 1e-4 * np.abs(a_exact).max()
        np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(a_fd))), lo, rtol=1e-5)


def test_rotation_coordinates_reduce_to_identity_when_level(modes_original):
    np.testing.assert_allclose(modes_original.coordinate_map, np.eye(modes_original.layout.nq), atol=1e-12)


def test_paired_modes_of_threefold_symmetry(modes_original):
    f = modes_original.table.set_index("label").frequency_hz
    assert f["pitch+surge"] == pytest.approx(f["roll+sway"], rel=1e-8)
    assert f["surge"] == pytest.approx(f["sway"], rel=1e-8)
    heave, yaw = modes_original.platform_mode("heave"), modes_original.platform_mode("yaw")
    # heave and yaw are single (not paired) modes
    freqs = modes_original.frequencies_hz
    for k in (heave, yaw):
        others = np.delete(freqs, k)
        assert np.min(np.abs(others - freqs[k])) > 1e-4 * freqs[k]


def test_labels_cover_the_six_platform_dofs(modes_original):
    for name in ("surge", "sway", "heave", "roll", "pitch", "yaw"):
        labels = [lab for lab in modes_original.table.label if name in lab]
        assert labels, name
    shares = modes_original.table
    total = (
        shares.ke_platform_translation
        + shares.ke_platform_rotation
        + shares.ke_cable_t1
        + shares.ke_cable_t2
        + shares.ke_cable_t3
    )
    np.testing.assert_allclose(total, 1.0, atol=1e-9)
    # the three kinetic columns the CLI and the report print sum to one; so do the three strain columns
    printed = shares.ke_platform_translation + shares.ke_platform_rotation + shares.ke_cables
    np.testing.assert_allclose(printed, 1.0, atol=1e-9)
    assert (shares.ke_cables_lateral <= shares.ke_cables + 1e-12).all()
    strain = shares.pe_towers + shares.pe_cables_axial + shares.pe_geometric_and_gravity
    np.testing.assert_allclose(strain, 1.0, atol=1e-9)


def test_heave_frequency_matches_hand_estimate(modes_original):
    """Straight-chord estimate: each cable an axial spring EA/l_u with geometric stiffness T/L across it,
    its tower top a horizontal spring k_eff; platform mass plus a third of the cable mass."""
    eq = modes_original.equilibrium
    config = eq.config
    d = derive(config)
    ea = d.cable_area_m2 * config.cables.youngs_modulus_pa
    k_axial = ea / d.unstretched_length_m
    k_vertical = 0.0
    for c in range(3):
        chord = eq.attachment_points_m[c] - eq.tower_top_positions_m[c]
        length = np.linalg.norm(chord)
        horizontal, vertical = np.hypot(chord[0], chord[1]) / length, -chord[2] / length  # cos, sin of slope
        k_geo = eq.tensions_n[c].mean() / length
        k_tower = eq.k_eff_per_tower_n_per_m[c]
        # energy of a platform drop dz with the tower top moving in by dr, minimised over dr
        # extension e = dz sin - dr cos, transverse t = dz cos + dr sin
        a = np.array([[k_axial * vertical**2 + k_geo * horizontal**2, (k_geo - k_axial) * vertical * horizontal]])
        b = k_axial * horizontal**2 + k_geo * vertical**2 + k_tower
        k_vertical += a[0, 0] - a[0, 1] ** 2 / b
    cable_mass = 3 * config.cables.density_kg_m3 * d.cable_area_m2 * d.unstretched_length_m
    mass = config.platform.mass_kg + cable_mass / 3.0
    estimate_hz = math.sqrt(k_vertical / mass) / (2 * math.pi)
    heave_hz = modes_original.table.frequency_hz[modes_original.platform_mode("heave")]
    assert heave_hz == pytest.approx(estimate_hz, rel=0.03)


def _peak_frequency(signal: np.ndarray, dt: float) -> float:
    """FFT peak with a Hann window, 32x zero padding and a parabolic fit on the log spectrum."""
    sig = (signal - signal.mean()) * np.hanning(len(signal))
    nfft = 32 * len(sig)
    spec = np.abs(np.fft.rfft(sig, nfft))
    i = int(np.argmax(spec[1:])) + 1
    a, b, c = np.log(spec[i - 1 : i + 2])
    return (i + 0.5 * (a - c) / (a - 2 * b + c)) / (nfft * dt)


@pytest.mark.parametrize("mode_name, coordinate", [("heave", "cm_z"), ("pitch", "theta")])
def test_free_decay_oscillates_at_modal_frequency(modes_original, mode_name, coordinate):
    """The full nonlinear model released along a mode (1 cm): FFT peak within 1 % of the eigenvalue."""
    m = modes_original
    k = m.platform_mode(mode_name)
    x0 = m.perturbed_state(k, 0.01)
    duration, dt = 120.0, 0.05
    config = m.config
    # the run loop every time-domain run uses, from the perturbed state, in calm air
    run = simulate(config, CALM, duration, output_step_s=dt, x0=x0, rtol=1e-9, atol=1e-9)
    xs = run.states[:, 1:]
    lay = m.layout
    index = {"cm_z": lay.cm.start + 2, "theta": lay.euler.start + 1}[coordinate]
    measured = _peak_frequency(xs[index], dt)
    assert measured == pytest.approx(m.table.frequency_hz[k], rel=0.01)


def test_frequencies_converge_with_elements():
    """With the exact tower-top balance, heave, pitch and yaw change less at each refinement
    5 -> 10 -> 20 -> 40 (by a factor of about 4: second order); every platform mode has settled to
    1e-4 by 40. (Surge, with a third of its strain energy in the towers and cable modes 25 % above it,
    approaches non-monotonically: +1.8e-4 then -1e-5 and -3e-5 Hz; see docs/results/modal.md.)"""
    names = ("heave", "pitch", "yaw", "surge")
    freqs = []
    for n in (5, 10, 20, 40):
        m = modal_analysis(original().replace(n_elements=n, tower_top_model="exact"))
        freqs.append([m.table.frequency_hz[m.platform_mode(d)] for d in names])
    freqs = np.array(freqs)
    changes = np.abs(np.diff(freqs, axis=0))
    assert np.all(changes[1:, :3] < 0.5 * changes[:-1, :3])
    assert np.all(changes[-1] < 1e-4 * freqs[-1])


def test_given_equilibrium_is_reused():
    config = original()
    eq = solve_equilibrium(config)
    m = modal_analysis(config, equilibrium=eq)
    assert m.equilibrium is eq


def test_linearisation_function_is_cached():
    s = structure_of(original())
    assert linearisation_function(s) is linearisation_function(s)
