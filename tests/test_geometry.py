"""Derived quantities: tower stiffness (section 4.3), inertia (eq. 5.3), section moment (eq. 4.1)."""

import math

import pytest

from arecibo_casadi import original
from arecibo_casadi.config.fields import TABLE_4_1
from arecibo_casadi.model.geometry import (
    backstay_area_m2,
    backstay_stiffness,
    derive,
    platform_inertia_kg_m2,
    section_second_moment_m4,
    tower_stiffness,
)

T4 = next(t for t in TABLE_4_1 if t.name == "T4")


def test_t4_worked_example_of_section_4_3_3():
    """k_bc = 1.03e7, k_tower = 4.57e5, k_eff = 1.08e7 N/m for T4 (section 4.3.3)."""
    towers = original().towers
    st = tower_stiffness(towers)
    i = [t.name for t in towers.geometry].index("T4")
    assert st.k_backstay_n_per_m[i] == pytest.approx(1.03e7, rel=0.01)
    assert st.k_eff_n_per_m[i] == pytest.approx(1.08e7, rel=0.01)
    # with table 4.2's I = 2.64 m^4 the tower part is 4.47e5; the example's 4.57e5 implies I = 2.70 (errata 17)
    assert st.k_tower_n_per_m[i] == pytest.approx(4.57e5, rel=0.03)


def test_table_4_1_columns_are_drop_and_length():
    """Errata 7: b = a tan(theta) is the drop, c = sqrt(a^2 + b^2) the backstay length."""
    for t in TABLE_4_1:
        assert t.backstay_drop_m == pytest.approx(
            t.anchorage_radius_m * math.tan(math.radians(t.backstay_angle_deg)), rel=1e-4
        )
        assert t.backstay_length_m == pytest.approx(math.hypot(t.anchorage_radius_m, t.backstay_drop_m), rel=1e-5)


@pytest.mark.parametrize("dx", [1e-1, 1e-2, 1e-3])
def test_perturbation_approach_tends_to_the_linear_stiffness(dx):
    """Eq. 4.5-4.9 with the cosine law corrected (errata 1b) converge to A E cos^2 / L as dx -> 0."""
    area = backstay_area_m2(original().towers)
    exact = backstay_stiffness(area, 1e11, T4)
    approx = backstay_stiffness(area, 1e11, T4, perturbation_m=dx)
    assert abs(approx / exact - 1) < 2 * dx / T4.backstay_length_m


def test_average_stiffness_grows_linearly_with_backstays():
    """Table 7.3's structure: k_avg(n) = k_tower_avg + n k_per_backstay (independent of the numbers)."""
    ks = [
        sum(tower_stiffness(original().replace(**{"towers.n_backstay": n}).towers).k_used_n_per_m) / 3 for n in range(6)
    ]
    steps = [b - a for a, b in zip(ks, ks[1:], strict=False)]
    assert max(steps) == pytest.approx(min(steps), rel=1e-12)


def test_section_moment_formula_gives_3_60_not_2_64():
    """Errata 17: eq. 4.1 with H = 2.74, B = 1.83 gives 3.60 m^4; the table's 2.64 is kept (docs/model.md)."""
    assert section_second_moment_m4(2.74, 1.83) == pytest.approx(3.60, abs=0.01)
    assert original().towers.second_moment_m4 == 2.64


def test_inertia_of_uniform_slab_matches_parallel_axis_sum():
    """Independent path: integrate the equilateral slab numerically and compare with the closed form."""
    import numpy as np

    m, a, w = 550_000.0, 65.84, 9.14
    # sample the triangle uniformly (barycentric grid) and the thickness
    n = 400
    u, v = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    keep = u + v < 1
    verts = np.array([[a / math.sqrt(3), 0], [-a / (2 * math.sqrt(3)), a / 2], [-a / (2 * math.sqrt(3)), -a / 2]])
    pts = verts[0] + u[keep, None] * (verts[1] - verts[0]) + v[keep, None] * (verts[2] - verts[0])
    izz = m * np.mean(pts[:, 0] ** 2 + pts[:, 1] ** 2)
    ixx = m * (np.mean(pts[:, 1] ** 2) + w**2 / 12)
    ix, iy, iz = platform_inertia_kg_m2(m, a, w)
    assert iz == pytest.approx(izz, rel=5e-3) and ix == pytest.approx(ixx, rel=5e-3) and ix == iy


def test_unstretched_length_eq_3_6():
    d = derive(original())
    assert d.unstretched_length_m == pytest.approx(213.36 - 38.01)
    assert d.element_length_m == pytest.approx(35.07, abs=1e-3)
