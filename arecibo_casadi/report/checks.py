"""Plausibility checks: a result that is valid numerically but absurd physically is flagged, not hidden.

Each function returns a list of one-line warnings (empty when all is well).
The CLI prints them under its table and ``--json`` carries them as
``warnings``. The thresholds are stated here, once:

* a real cable above its minimum breaking strength (utilisation > 1);
* a slack element (tension <= 0) at equilibrium: the lumped-mass law cuts it off, so the shape is not a catenary;
* the platform below the reflector surface: the dish is a sphere of radius of curvature 265 m and diameter 305 m
  with its lowest point at the origin (thesis section 1.3);
* a settle run that has not settled: its centre of mass still moves more than :data:`SETTLED_PEAK_TO_PEAK_M` over
  the last tenth of the run, or it ends more than :data:`SETTLED_DISTANCE_M` from the rootfinder's equilibrium
  (which catches a damping so large that the platform is frozen where it was released).
"""

from __future__ import annotations

import math

#: thesis section 1.3: "a 305 m diameter reflector dish; of spherical shape, with a radius of curvature of 265 m"
DISH_RADIUS_OF_CURVATURE_M = 265.0
DISH_DIAMETER_M = 305.0
#: a settle is called settled when the CM height moves less than this over its last 10 % (the thesis: "millimeters")
SETTLED_PEAK_TO_PEAK_M = 1.0e-3
#: ... and when it ends within this distance of the rootfinder's equilibrium
SETTLED_DISTANCE_M = 1.0e-3


def dish_surface_z_m(radius_m: float) -> float:
    """Height of the reflector surface at plan radius ``radius_m`` (the rim height beyond the rim), m."""
    r = min(abs(radius_m), DISH_DIAMETER_M / 2)
    R = DISH_RADIUS_OF_CURVATURE_M
    return R - math.sqrt(R * R - r * r)


#: the largest vertical force of one tiedown jack: "up to 60 tons of vertical force" (thesis section 1.4), short tons
JACK_CAPACITY_N = 60 * 2000 * 4.4482216152605


def cable_warnings(groups: list[dict], when: str = "") -> list[str]:
    """One warning per cable group (:mod:`~arecibo_casadi.model.loads`) with a real cable above its strength."""
    out = []
    for g in groups:
        t, strength = g["tension_per_real_cable_n"], g["breaking_strength_n"]
        u = t / strength
        if u > 1.0:
            out.append(
                f"cable {g['cable']}: {t:.4g} N per real cable{when} is {u:.3f} of its breaking strength "
                f"{strength:.4g} N"
            )
    return out


def equilibrium_warnings(eq) -> list[str]:
    """Warnings for an :class:`~arecibo_casadi.equilibrium.Equilibrium`."""
    out = cable_warnings(eq.cables)
    if eq.jack_tension_n is not None and eq.jack_tension_n > JACK_CAPACITY_N:
        out.append(
            f"jack tension {eq.jack_tension_n:.4g} N per tiedown exceeds the jacks' {JACK_CAPACITY_N:.4g} N "
            "(60 tons of vertical force)"
        )
    n_slack = eq.n_slack_elements
    if n_slack:
        out.append(f"{n_slack} slack element(s) at equilibrium (tension <= 0): the cable shape is not physical")
    cm = eq.cm_position_m
    bottom = cm[2] - eq.config.platform.depth_m / 2
    surface = dish_surface_z_m(math.hypot(cm[0], cm[1]))
    if bottom < surface:
        out.append(f"platform below the reflector: its underside at z = {bottom:.3f} m, the dish at {surface:.3f} m")
    return out


def settle_warnings(late_peak_to_peak_m: float, distance_from_equilibrium_m: float | None) -> list[str]:
    """Warnings for a settle run (see the module docstring for the thresholds)."""
    out = []
    if late_peak_to_peak_m > SETTLED_PEAK_TO_PEAK_M:
        out.append(
            f"not settled: the centre of mass still moves {late_peak_to_peak_m:.3g} m peak to peak over the last "
            f"10 % of the run (settled means below {SETTLED_PEAK_TO_PEAK_M:g} m); add --extra-damping or --duration"
        )
    if distance_from_equilibrium_m is None:
        out.append("no static equilibrium to compare with: the rootfinder did not converge")
    elif distance_from_equilibrium_m > SETTLED_DISTANCE_M:
        out.append(
            f"not at equilibrium: the final centre of mass is {distance_from_equilibrium_m:.3g} m from the "
            f"rootfinder's equilibrium (settled means within {SETTLED_DISTANCE_M:g} m)"
        )
    return out


__all__ = [
    "DISH_DIAMETER_M",
    "DISH_RADIUS_OF_CURVATURE_M",
    "cable_warnings",
    "dish_surface_z_m",
    "equilibrium_warnings",
    "settle_warnings",
]
