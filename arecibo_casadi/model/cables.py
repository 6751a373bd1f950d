"""Lumped-mass mainstay cables (chapter 3).

Each of the three equivalent cables runs tower top -> node 1 -> ... -> node N-1
-> attachment point. An element is an axial spring-damper that carries no
compression (eq. 3.9-3.11, slack rule of section 3.4.1), with drag from the air
velocity relative to its midpoint and its weight, each split half to either end
(eq. 3.18). The element direction is e = (r_b - r_a) / l (errata 5: no Euler
angles, no atan2 branches).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from arecibo_casadi.model.aero import cable_element_drag

#: the element count at which the material law is calibrated to equal the thesis's (the thesis ran 5)
MATERIAL_CALIBRATION_ELEMENTS = 5


def element_damping_coefficient(damping_ratio, area, modulus, density):
    """C = 2 xi sqrt(m_e E A / l_u) = 2 xi A sqrt(rho E), N s/m (errata 3).

    The critical damping of one element (mass m_e = rho A l_u, stiffness E A / l_u);
    l_u cancels, so C does not depend on the discretisation.
    """
    return 2.0 * damping_ratio * area * ca.sqrt(density * modulus)


def damping_terms(law: str, n_elements: int, damping_ratio, area, modulus, density, gravity):
    """(C0, C1) of an element's dashpot C = C0 + C1 T, with T its elastic tension (N s/m and s/m).

    * ``thesis``: C = 2 xi A sqrt(rho E) per element (errata 3). Dashpots in series: the cable's damping, and the
      platform modes', falls as 1/N when the cable is refined.
    * ``material``: a Kelvin-Voigt (strain-rate) material, stress = E (eps + tau d eps/dt): the element's C = E A
      tau / l_e grows with N, so the cable's damping converges. tau is set so that C equals the thesis's at
      N = 5 (the thesis's own discretisation): C = 2 xi A sqrt(rho E) N / 5.
    * ``literal``: eq. 3.11 as printed, C = 2 xi sqrt(T A E eps / g) = 2 xi T / sqrt(g) numerically (T = E A eps):
      a tension-proportional damping whose units are not N s/m (errata 3).
    """
    c_thesis = element_damping_coefficient(damping_ratio, area, modulus, density)
    if law == "thesis":
        return c_thesis, 0.0
    if law == "material":
        return c_thesis * (n_elements / MATERIAL_CALIBRATION_ELEMENTS), 0.0
    if law == "literal":
        return 0.0, 2.0 * damping_ratio / ca.sqrt(gravity)
    raise ValueError(f"unknown damping law {law!r}")


@dataclass(frozen=True)
class ElementResult:
    """Symbolic quantities of one element a -> b."""

    tension: ca.SX  #: elastic tension E A strain, 0 when slack (N)
    axial_force: ca.SX  #: tension plus damping, 0 when slack (N); pulls a toward b
    unit: ca.SX  #: unit vector from a to b
    drag: ca.SX  #: drag force on the element (N, inertial)
    length: ca.SX  #: stretched length (m)


def element(ra, rb, va, vb, air, *, ea, l_e, damping, k_drag, drag_law, eps, damping_per_tension=0.0) -> ElementResult:
    """Forces of one element between points a and b (positions, velocities in m, m/s).

    The dashpot's coefficient is ``damping + damping_per_tension * T`` (see :func:`damping_terms`).
    """
    d = rb - ra
    length = ca.sqrt(ca.dot(d, d))
    e = d / length
    strain = (length - l_e) / l_e
    taut = strain > 0
    tension = ca.if_else(taut, ea * strain, 0.0)
    rate = ca.dot(vb - va, e)
    axial = ca.if_else(taut, ea * strain + (damping + damping_per_tension * tension) * rate, 0.0)
    u = air - 0.5 * (va + vb)
    drag = cable_element_drag(u, e, k_drag, drag_law, eps)
    return ElementResult(tension, axial, e, drag, length)


def element_strain_energy(length, ea, l_e):
    """Elastic energy 1/2 (EA / l_u) (l - l_u)^2 of a taut element, 0 when slack (J)."""
    stretch = ca.fmax(length - l_e, 0.0)
    return 0.5 * ea / l_e * stretch**2
