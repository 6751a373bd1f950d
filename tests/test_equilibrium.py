"""Static equilibrium: balances by independent numpy sums, symmetry, convergence, the settle cross-check."""

import math

import numpy as np
import pytest

from arecibo_casadi import ConvergenceError, SteadyWind, original, solve_equilibrium, upgraded
from arecibo_casadi.model.geometry import derive


def _numpy_balances(eq):
    """Force and moment sums on the platform and the whole system, from positions and tensions only."""
    cfg = eq.config
    d = derive(cfg)
    g = cfg.gravity_m_s2
    m_e = d.element_mass_kg
    n = cfg.n_elements
    plat_force = np.zeros(3)
    moment = np.zeros(3)
    top_force = np.zeros(3)
    for c in range(3):
        chain = [eq.tower_top_positions_m[c], *eq.node_positions_m[c], eq.attachment_points_m[c]]
        last = chain[-1] - chain[-2]
        f_att = -eq.tensions_n[c, -1] * last / np.linalg.norm(last) - 0.5 * m_e * g * np.array([0, 0, 1])
        plat_force += f_att
        moment += np.cross(eq.attachment_points_m[c] - eq.cm_position_m, f_att)
        first = chain[1] - chain[0]
        top_force += eq.tensions_n[c, 0] * first / np.linalg.norm(first)
    plat_force += -cfg.platform.mass_kg * g * np.array([0, 0, 1])
    # whole system: tower reactions carry the platform and all cable weight but the half elements at the tops
    weight = cfg.platform.mass_kg * g + 3 * (n * m_e - 0.5 * m_e) * g
    return plat_force, moment, top_force, weight


@pytest.mark.parametrize("make", [original, upgraded])
def test_force_and_moment_balance_by_independent_sums(make):
    eq = solve_equilibrium(make())
    plat_force, moment, top_force, weight = _numpy_balances(eq)
    w = eq.config.platform.mass_kg * eq.config.gravity_m_s2
    assert np.max(np.abs(plat_force)) < 1e-8 * w
    assert np.max(np.abs(moment)) < 1e-8 * w * eq.config.platform.attach_radius_m
    assert -top_force[2] == pytest.approx(weight, rel=1e-10)  # the cables pull the tower tops down
    assert np.max(np.abs(top_force[:2])) < 1e-8 * w
    assert eq.residual_norm < 1e-10


def test_every_node_is_in_balance(eq_original):
    cfg = eq_original.config
    d = derive(cfg)
    g = np.array([0, 0, -cfg.gravity_m_s2])
    for c in range(3):
        chain = [
            eq_original.tower_top_positions_m[c],
            *eq_original.node_positions_m[c],
            eq_original.attachment_points_m[c],
        ]
        for k in range(1, cfg.n_elements):
            up, down = chain[k - 1] - chain[k], chain[k + 1] - chain[k]
            f = eq_original.tensions_n[c, k - 1] * up / np.linalg.norm(up)
            f += eq_original.tensions_n[c, k] * down / np.linalg.norm(down)
            f += d.element_mass_kg * g
            assert np.max(np.abs(f)) < 1e-6 * eq_original.tensions_n.max()


def test_zero_wind_state_is_level_centred_and_three_fold(eq_original):
    eq = eq_original
    assert np.max(np.abs(eq.cm_position_m[:2])) < 1e-9
    assert np.max(np.abs(eq.euler_rad)) < 1e-12
    assert np.ptp(eq.tower_top_deflection_m) < 1e-10
    assert np.ptp(eq.tensions_n[:, 0]) < 1e-6 * eq.tensions_n[0, 0]
    assert eq.n_slack_elements == 0 and np.all(np.diff(eq.tensions_n, axis=1) < 0)


@pytest.mark.parametrize("direction", [0.0, 35.0])
def test_wind_rotated_by_120_deg_gives_the_rotated_equilibrium(direction, eq_original):
    a = solve_equilibrium(original(), SteadyWind(speed_m_s=15.0, direction_deg=direction), reference=eq_original)
    b = solve_equilibrium(
        original(), SteadyWind(speed_m_s=15.0, direction_deg=direction + 120.0), reference=eq_original
    )
    rot = np.array(
        [
            [math.cos(2 * math.pi / 3), -math.sin(2 * math.pi / 3), 0],
            [math.sin(2 * math.pi / 3), math.cos(2 * math.pi / 3), 0],
            [0, 0, 1],
        ]
    )
    assert np.allclose(rot @ a.cm_position_m, b.cm_position_m, atol=1e-9)
    # towers shift by one place: T1 under wind d plays T2 under wind d + 120
    assert np.allclose(np.roll(a.tower_top_deflection_m, 1), b.tower_top_deflection_m, atol=1e-10)
    assert np.allclose(np.roll(a.first_element_tension_n, 1), b.first_element_tension_n, rtol=1e-9)
    assert a.tilt_rad == pytest.approx(b.tilt_rad, rel=1e-7)


def test_wind_at_60_deg_gives_equal_t1_t2_tensions_and_t3_extreme(eq_original):
    eq = solve_equilibrium(original(), SteadyWind(speed_m_s=10.0, direction_deg=60.0), reference=eq_original)
    t = eq.first_element_tension_n
    assert t[0] == pytest.approx(t[1], rel=1e-10)
    assert abs(t[2] - t[0]) > 1e-6 * t[0]


def test_steady_wind_horizontal_balance_against_hand_drag(eq_original):
    """No cable drag: the cables' horizontal pull equals 1/2 rho CdA(alpha) U^2 of eq. 5.22-5.23."""
    cfg = original().replace(**{"cables.drag_coefficient": 0.0})
    u = 20.0
    eq = solve_equilibrium(cfg, SteadyWind(speed_m_s=u))
    plat_force, _, _, _ = _numpy_balances(eq)
    a = cfg.aero
    zb = np.array([math.sin(eq.euler_rad[1]), 0, math.cos(eq.euler_rad[1])])  # phi, psi are zero here
    cos2 = zb[0] ** 2
    cda = a.cd_side * a.area_side_m2 * (1 - cos2) + a.cd_top * a.area_top_m2 * cos2
    drag = 0.5 * a.air_density_kg_m3 * cda * u * math.sqrt(u**2 + a.speed_regularisation_m_s**2)
    assert -plat_force[0] == pytest.approx(drag, rel=1e-8)
    assert eq.error_in_fp_m > 0 and eq.tilt_rad > 0


@pytest.mark.parametrize("model, ratio", [("exact", 4.0), ("closed_form", 2.0)])
def test_refining_the_cables_converges(model, ratio):
    """Height converges at second order with the exact tower-top balance and at first order with the
    closed form, whose tower load T1 = H / cos(beta) uses the first element's chord angle, O(h) from the top."""
    z = [
        solve_equilibrium(original().replace(n_elements=n, tower_top_model=model)).cm_position_m[2]
        for n in (5, 10, 20, 40)
    ]
    diffs = np.abs(np.diff(z))
    assert diffs[2] < diffs[1] < diffs[0] < 1e-3
    assert diffs[1] / diffs[2] == pytest.approx(ratio, rel=0.25)


def test_rootfinder_agrees_with_the_settle_run(eq_original):
    """Independent path: release from figure 3.2 and integrate with added damping that vanishes at rest."""
    from arecibo_casadi.simulate.settle import settle

    res = settle(original(), duration_s=300.0, extra_damping_per_s=0.5)
    assert np.linalg.norm(res.final_cm_m - eq_original.cm_position_m) < 1e-3
    assert res.late_amplitude_m() < 1e-6


def test_steady_wind_error_grows_quadratically(eq_original):
    e = [
        solve_equilibrium(original(), SteadyWind(speed_m_s=u), reference=eq_original).error_in_fp_m
        for u in (5.0, 10.0, 20.0)
    ]
    assert e[1] / e[0] == pytest.approx(4.0, rel=0.05) and e[2] / e[1] == pytest.approx(4.0, rel=0.05)


def test_non_convergence_raises_with_diagnostics():
    with pytest.raises(ConvergenceError) as info:
        solve_equilibrium(original().replace(**{"towers.n_backstay": 0}), max_iter=1)
    assert math.isfinite(info.value.residual_norm) and info.value.iterations >= 1
    assert "residual_norm" in str(info.value)


def test_exact_tower_top_moves_the_deflection_by_about_one_centimetre(eq_original):
    ex = solve_equilibrium(original().replace(tower_top_model="exact"))
    diff = eq_original.tower_top_deflection_m[0] - ex.tower_top_deflection_m[0]
    assert 0.0 < diff < 0.02 * eq_original.tower_top_deflection_m[0]
