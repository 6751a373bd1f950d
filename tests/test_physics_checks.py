"""Independent checks of single physical terms (issue 12): each compares the model with a value computed here
from the thesis's numbers or a textbook formula, not from the model's own helpers, so a wrong term fails.

`python tests/mutations.py` applies, one at a time, the changes these tests are meant to catch and records which
test caught each (docs/mutations.md).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from arecibo_casadi import original, solve_equilibrium
from arecibo_casadi.model import aero, cables

# thesis table 3.1 and section 3.4: one 3 in steel cable, E = 1e11 Pa, rho = 7850 kg/m^3, xi = 0.015, 4 per tower
INCH = 0.0254
AREA_4_CABLES = 4 * math.pi * (3 * INCH) ** 2 / 4
E_STEEL = 1.0e11
RHO_STEEL = 7850.0
XI = 0.015


def _dm(x):
    return ca.DM(np.asarray(x, dtype=float))


def _axial_force(law: str, n_elements: int, rate: float, strain: float = 1e-3):
    """Axial force of one element stretched by ``strain`` whose far end moves along it at ``rate`` m/s."""
    c0, c1 = cables.damping_terms(law, n_elements, XI, AREA_4_CABLES, E_STEEL, RHO_STEEL, 9.81)
    l_e = 35.0
    ra, rb = _dm([0, 0, 0]), _dm([l_e * (1 + strain), 0, 0])
    el = cables.element(
        ra,
        rb,
        _dm([0, 0, 0]),
        _dm([rate, 0, 0]),
        _dm([0, 0, 0]),
        ea=AREA_4_CABLES * E_STEEL,
        l_e=l_e,
        damping=c0,
        damping_per_tension=c1,
        k_drag=0.0,
        drag_law="cross_flow",
        eps=1e-3,
    )
    return float(el.axial_force), float(el.tension)


@pytest.mark.parametrize("law", ["thesis", "material", "literal"])
@pytest.mark.parametrize("n", [5, 20])
def test_single_element_dashpot_against_its_analytic_coefficient(law, n):
    """Errata 3: C = 2 xi sqrt(m_e E A / l_e) = 2 xi A sqrt(rho E) (N s/m), computed here from table 3.1; the
    material law scales it by N / 5; eq. 3.11 read literally is 2 xi T / sqrt(g)."""
    rate = 0.01
    with_rate, tension = _axial_force(law, n, rate)
    without, _ = _axial_force(law, n, 0.0)
    c_thesis = 2 * XI * AREA_4_CABLES * math.sqrt(RHO_STEEL * E_STEEL)
    expected = {"thesis": c_thesis, "material": c_thesis * n / 5, "literal": 2 * XI * tension / math.sqrt(9.81)}[law]
    assert (with_rate - without) / rate == pytest.approx(expected, rel=1e-12)
    assert without == pytest.approx(AREA_4_CABLES * E_STEEL * 1e-3, rel=1e-12)  # E A strain


def _heave_damping_estimate(eq) -> float:
    """Heave damping ratio of N dashpots in series per cable, rigid towers: c = 3 (C / N) sin^2(beta), over
    2 M omega (M: platform and a third of the cables)."""
    cfg = eq.config
    c = cfg.cables
    n = cfg.n_elements
    c_thesis = 2 * c.damping_ratio * c.area_m2 * math.sqrt(c.density_kg_m3 * c.youngs_modulus_pa)
    ce = {
        "thesis": c_thesis,
        "material": c_thesis * n / 5,
        "literal": 2 * c.damping_ratio * eq.tower_top_tension_n[0] / math.sqrt(cfg.gravity_m_s2),
    }[c.damping_law]
    d = eq.attachment_points_m[0] - eq.tower_top_positions_m[0]
    length = float(np.linalg.norm(d))
    sin_b = abs(d[2]) / length
    return 3 * ce / n * sin_b**2, c.density_kg_m3 * c.area_m2 * length


@pytest.mark.parametrize("law", ["thesis", "material", "literal"])
def test_chain_damping_of_heave_against_the_series_dashpots(law):
    """Rigid towers: the heave damping ratio equals the series-dashpot estimate (to 1 %) at 5 and 20 elements;
    with the thesis's law it falls as 1/N, with the material law it converges (issue 12)."""
    from arecibo_casadi.modal import modal_analysis

    zetas = {}
    for n in (5, 20):
        cfg = original().replace(**{"n_elements": n, "cables.damping_law": law, "towers.k_eff_n_per_m": math.inf})
        modes = modal_analysis(cfg)
        heave = modes.table[modes.table.label == "heave"].iloc[0]
        c_vertical, cable_mass = _heave_damping_estimate(modes.equilibrium)
        mass = cfg.platform.mass_kg + cable_mass
        estimate = c_vertical / (2 * mass * 2 * math.pi * heave.frequency_hz)
        # the estimate ignores the sag and the cables' own inertia in the mode: 1 % (halving the damping is 50 %)
        assert heave.damping_ratio == pytest.approx(estimate, rel=1e-2), (law, n)
        zetas[n] = heave.damping_ratio
    ratio = zetas[20] / zetas[5]
    if law == "material":
        assert ratio == pytest.approx(1.0, rel=2e-3)
    else:
        assert ratio == pytest.approx(0.25, rel=2e-2)


def test_material_law_equals_the_thesis_at_five_elements():
    from arecibo_casadi.modal import modal_analysis

    a = modal_analysis(original()).table.damping_ratio.to_numpy()
    b = modal_analysis(original().replace(**{"cables.damping_law": "material"})).table.damping_ratio.to_numpy()
    np.testing.assert_allclose(a, b, rtol=1e-9)


# --------------------------------------------------------------------------- cable drag


def _f_n(phi):
    # errata 4 (Driscoll & Nahon 1996 after Ablow & Schechter 1983), typed here independently of model/aero.py
    return 0.5 - 0.1 * np.cos(phi) + 0.1 * np.sin(phi) - 0.4 * np.cos(2 * phi) - 0.011 * np.sin(2 * phi)


def _f_t(phi):
    return 0.01 * (2.008 - 0.3858 * phi + 1.9159 * phi**2 - 4.1615 * phi**3 + 3.5064 * phi**4 - 1.1873 * phi**5)


def test_normal_loading_follows_the_cross_flow_principle():
    """Hoerner's cross-flow principle for a yawed cylinder (normal force ~ sin^2 of the yaw angle): the
    Ablow-Schechter normal loading stays within 0.025 of sin^2(phi) (measured 0.0244; the errata's "within 0.01"
    is too tight, docs/model.md E4), 0 along the cable and 1 across it."""
    phi = np.linspace(1e-3, math.pi / 2, 200)
    f_n = np.array([float(aero.loading_normal(p)) for p in phi])
    assert np.max(np.abs(f_n - np.sin(phi) ** 2)) <= 0.025
    assert float(aero.loading_normal(math.pi / 2)) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(f_n, _f_n(phi), rtol=1e-12)
    f_t = np.array([float(aero.loading_tangential(p)) for p in phi])
    np.testing.assert_allclose(f_t, _f_t(phi), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("law", ["ablow_schechter", "cross_flow"])
def test_drag_on_an_inclined_element_against_a_hand_computation(law):
    """A 10 m/s horizontal wind on an element inclined 30 deg above it: the force computed by hand from the
    normal and tangential parts of the relative velocity (the tangential one pulls along the flow)."""
    k, speed, incline = 2.5, 10.0, math.radians(30.0)
    e = np.array([math.cos(incline), 0.0, math.sin(incline)])
    u = np.array([speed, 0.0, 0.0])
    force = np.asarray(aero.cable_element_drag(_dm(u), _dm(e), k, law, 1e-9)).ravel()
    ut = u @ e
    un = u - ut * e
    if law == "cross_flow":
        expected = k * np.linalg.norm(un) * un
    else:
        phi = math.atan2(np.linalg.norm(un), abs(ut))  # the angle between flow and element: 30 deg
        assert phi == pytest.approx(incline)
        expected = k * speed**2 * (_f_n(phi) * un / np.linalg.norm(un) + _f_t(phi) * np.sign(ut) * e)
        assert force @ e > 0  # the tangential drag pulls along the flow's component on the element
    np.testing.assert_allclose(force, expected, rtol=1e-9)


# --------------------------------------------------------------------------- turbulence


def _von_karman(f, sigma, length, speed, component):
    """Von Karman one-sided spectra (ESDU 74031; IEC 61400-1 annex B), typed here; L the component's scale."""
    n = f * length / speed
    if component == 0:
        return 4 * sigma**2 * (length / speed) / (1 + 70.8 * n**2) ** (5 / 6)
    return 4 * sigma**2 * (length / speed) * (1 + 755.2 * n**2) / (1 + 283.2 * n**2) ** (11 / 6)


def test_each_gust_component_has_its_analytic_spectrum():
    """Isotropic von Karman turbulence: equal sigmas, lateral and vertical integral scales half the longitudinal
    one. Each harmonic's variance equals the band integral of the analytic spectrum of its component."""
    from arecibo_casadi.model.wind import SteadyWind, Turbulence

    mean = SteadyWind(speed_m_s=10.0)
    turb = Turbulence(intensity=0.15, length_scale_m=150.0, n_harmonics=100, max_frequency_hz=1.0)
    var = turb.band_variances(mean)
    df = turb.frequency_step_hz
    sigma = 0.15 * 10.0
    for comp, length in enumerate((150.0, 75.0, 75.0)):
        edges = np.arange(turb.n_harmonics + 1) * df
        expected = [
            np.trapezoid(_von_karman(np.linspace(a, b, 2001), sigma, length, 10.0, comp), np.linspace(a, b, 2001))
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
        np.testing.assert_allclose(var[comp], expected, rtol=2e-3, err_msg=f"component {comp}")


# --------------------------------------------------------------------------- the thesis's own numbers


def test_element_tensions_are_EA_times_strain_with_the_thesis_cable():
    """Table 3.1 (4 cables of 3 in, E = 1e11 Pa) and eq. 3.6-3.7 (l_e = (R_t - R_a) / N): at the equilibrium the
    tension of every element is E A (l - l_e) / l_e, computed here from the node positions."""
    eq = solve_equilibrium(original())
    cfg = eq.config
    n = cfg.n_elements
    l_e = (213.36 - 38.01) / n  # thesis: tower radius 213.36 m, attachment radius 38.01 m
    for c in range(3):
        pts = [eq.tower_top_positions_m[c], *eq.node_positions_m[c], eq.attachment_points_m[c]]
        for i in range(n):
            strain = (np.linalg.norm(pts[i + 1] - pts[i]) - l_e) / l_e
            assert eq.tensions_n[c, i] == pytest.approx(E_STEEL * AREA_4_CABLES * strain, rel=1e-9)


def test_thesis_numbers():
    """Section 4.3.4: "approximately 1.8 cm of a total 94 cm deflection"; section 7.4: about 4.5 MN per cable at
    1000 t (breaking strength 4.644 MN); table 7.3: k_eff for 0-9 backstays (errata 9 for the 5-backstay row)."""
    from arecibo_casadi.model.geometry import tower_stiffness

    eq = solve_equilibrium(original())
    assert eq.tower_top_deflection_m[0] == pytest.approx(0.94, rel=0.02)
    heavy = solve_equilibrium(original().replace(**{"platform.mass_kg": 1.0e6}))
    assert heavy.tension_per_cable_n[0] == pytest.approx(4.5e6, rel=0.02)
    table_7_3 = {0: 3.458e5, 1: 2.946e6, 3: 8.146e6, 5: 1.335e7, 7: 1.855e7, 9: 2.375e7}
    for n_backstay, k in table_7_3.items():
        cfg = original().replace(**{"towers.n_backstay": n_backstay})
        assert tower_stiffness(cfg.towers).k_used_n_per_m[0] == pytest.approx(k, rel=0.005), n_backstay


def test_tower_top_force_converges_at_second_order():
    """The force on the tower top (first element plus the half element lumped there) converges at second order
    in the element length; the first element's tension, half an element below, at first order (issue 12)."""
    top, first = [], []
    for n in (5, 10, 20, 40):
        eq = solve_equilibrium(original().replace(n_elements=n, tower_top_model="exact"))
        top.append(eq.tower_top_tension_n[0])
        first.append(eq.first_element_tension_n[0])
    order = lambda v: math.log2(abs(v[1] - v[0]) / abs(v[2] - v[1]))  # noqa: E731
    assert order(top[1:]) == pytest.approx(2.0, abs=0.15)
    assert order(first[1:]) == pytest.approx(1.0, abs=0.15)
    assert abs(top[-1] - top[-2]) < abs(first[-1] - first[-2]) / 10


def test_elastic_towers_add_the_tower_top_dashpot_term():
    """docs/model.md N22, held here: with elastic towers the heave damping is 1.76 times the series-dashpot
    estimate with the tower spring in series (elongation per metre of heave sin(beta) k_t' / (k_t' + k_c)), because
    the first element's dashpot reacts on the massless tower top, which neither tower-top balance holds; with rigid
    towers the two agree (test_chain_damping_of_heave_against_the_series_dashpots)."""
    from arecibo_casadi.modal import modal_analysis

    for model in ("closed_form", "exact"):
        cfg = original().replace(tower_top_model=model)
        modes = modal_analysis(cfg)
        heave = modes.table[modes.table.label == "heave"].iloc[0]
        eq = modes.equilibrium
        c_vertical, cable_mass = _heave_damping_estimate(eq)
        d = eq.attachment_points_m[0] - eq.tower_top_positions_m[0]
        length = float(np.linalg.norm(d))
        cos_b = math.hypot(d[0], d[1]) / length
        k_c = cfg.cables.area_m2 * cfg.cables.youngs_modulus_pa / length
        k_t = eq.k_eff_per_tower_n_per_m[0] / cos_b**2
        estimate = c_vertical * (k_t / (k_t + k_c)) ** 2 / (2 * (cfg.platform.mass_kg + cable_mass))
        estimate /= 2 * math.pi * heave.frequency_hz
        assert heave.damping_ratio / estimate == pytest.approx(1.76, abs=0.03), model
