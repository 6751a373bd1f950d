"""Derived quantities, computed in one place from a configuration (SI units).

Tower angles, unstretched lengths, effective tower stiffness (section 4.3),
platform inertia (eq. 5.3, tables 6.4/7.4), lumped masses. Everything that the
model needs and that is not itself a configuration field comes from here.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from arecibo_casadi.config.fields import (
    AUX_SIDES,
    AreciboConfig,
    TowerConfig,
    TowerGeometry,
    parse_removal,
    removal_side,
)
from arecibo_casadi.errors import ConfigError

#: the stiffness used for a rigid tower, as in the thesis (section 7.4)
RIGID_K_EFF_N_PER_M = 1.0e20

#: plan angles of T1, T2, T3 (rad): T1 on +X, counter-clockwise (errata 15)
TOWER_ANGLES_RAD = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)


def section_second_moment_m4(h_m: float, b_m: float) -> float:
    """Area moment of the cross-shaped tower section, eq. 4.1: (B H^3 + (H - B) B^3) / 12."""
    return (b_m * h_m**3 + (h_m - b_m) * b_m**3) / 12.0


def tower_bending_stiffness(modulus_pa: float, second_moment_m4: float, height_m: float) -> float:
    """Cantilever tip stiffness 3 E I / L^3, N/m (eq. 4.4)."""
    return 3.0 * modulus_pa * second_moment_m4 / height_m**3


def backstay_stiffness(
    area_m2: float,
    modulus_pa: float,
    tower: TowerGeometry,
    perturbation_m: float | None = None,
) -> float:
    """Horizontal stiffness of the lumped backstay at the tower top, N/m (section 4.3.2).

    With ``perturbation_m=None`` the small-perturbation limit A E cos^2(theta) / L1
    is returned. With a perturbation, the thesis's procedure is followed with the
    cosine law corrected (errata 1b): L2^2 = L1^2 + dx^2 - 2 L1 dx cos(180 deg - theta).
    """
    theta = math.radians(tower.backstay_angle_deg)
    length = tower.backstay_length_m
    if perturbation_m is None:
        return area_m2 * modulus_pa * math.cos(theta) ** 2 / length
    dx = perturbation_m
    alpha = math.pi - theta
    l2 = math.sqrt(length**2 + dx**2 - 2.0 * length * dx * math.cos(alpha))
    d_tension = area_m2 * modulus_pa * (l2 - length) / length
    return d_tension * math.cos(theta) / dx


def backstay_area_m2(towers: TowerConfig) -> float:
    """Lumped area of the backstays of one tower, m^2 (eq. 4.6, plus auxiliaries)."""
    return (
        towers.n_backstay * math.pi * towers.backstay_diameter_m**2 / 4
        + towers.n_auxiliary_backstay * math.pi * towers.auxiliary_backstay_diameter_m**2 / 4
    )


@dataclass(frozen=True, slots=True)
class TowerStiffness:
    """Effective stiffness per tower (N/m), and its parts (eq. 4.10)."""

    k_tower_n_per_m: tuple[float, float, float]
    k_backstay_n_per_m: tuple[float, float, float]
    k_eff_n_per_m: tuple[float, float, float]
    #: the stiffness the model uses for T1, T2, T3 (average, per tower, or override)
    k_used_n_per_m: tuple[float, float, float]


def tower_stiffness(towers: TowerConfig) -> TowerStiffness:
    """k_eff of each tower (tower bending plus backstays) and the values used by the model."""
    area = backstay_area_m2(towers)
    k_t = tuple(
        tower_bending_stiffness(towers.concrete_modulus_pa, towers.second_moment_m4, g.height_m)
        for g in towers.geometry
    )
    k_b = tuple(backstay_stiffness(area, towers.backstay_modulus_pa, g) for g in towers.geometry)
    k_e = tuple(a + b for a, b in zip(k_t, k_b, strict=True))
    if towers.k_eff_n_per_m is not None:
        k = RIGID_K_EFF_N_PER_M if math.isinf(towers.k_eff_n_per_m) else float(towers.k_eff_n_per_m)
        used = (k, k, k)
    elif towers.k_eff_mode == "average":
        avg = sum(k_e) / 3.0
        used = (avg, avg, avg)
    else:
        used = k_e
    return TowerStiffness(k_t, k_b, k_e, used)


def platform_inertia_kg_m2(mass_kg: float, side_m: float, depth_m: float) -> tuple[float, float, float]:
    """Principal inertia of a uniform equilateral slab about its centroid, kg m^2.

    Ixx = Iyy = m (a^2/24 + w^2/12), Izz = m a^2/12. For the thesis's 550 t
    platform this gives 1.0317e8 and 1.9868e8 against the CAD values 1.032e8
    and 1.987e8 of eq. 5.3, and it scales with mass as tables 6.4 and 7.4 do.
    """
    ixx = mass_kg * (side_m**2 / 24.0 + depth_m**2 / 12.0)
    izz = mass_kg * side_m**2 / 12.0
    return (ixx, ixx, izz)


@dataclass(frozen=True, slots=True)
class CableChain:
    """One chain of lumped-mass elements from a tower top to a platform attachment point (docs/model.md N26).

    A chain stands for ``n_main`` real main cables and ``n_aux`` real auxiliary mains side by side (equal strain:
    each real cable carries its area share of the chain's tension). ``attach_unit`` is the attachment point in
    the body frame divided by the attachment radius (so the attachment scales with ``platform.attach_radius_m``);
    the unstretched length is ``length_factor`` times the plan distance from the tower's rest point to the
    attachment point in the reference state (eq. 3.6 is the factor 1), times the thermal strain 1 + alpha dT.
    """

    name: str  #: "T1" (a lumped bundle), "T1:main", "T1:aux:a", "T1:aux:b"
    tower: int  #: 0, 1, 2 for T1, T2, T3
    n_main: int
    n_aux: int
    area_m2: float
    main_area_m2: float  #: area of one real main cable
    aux_area_m2: float  #: area of one real auxiliary main
    attach_unit: tuple[float, float, float]
    length_factor: float
    unstretched_length_m: float  #: at the reference temperature, m
    drag_diameter_m: float

    @property
    def kinds(self) -> list[tuple[str, int, float]]:
        """(kind, count, area of one real cable) of the real cables in the chain."""
        out = []
        if self.n_main:
            out.append(("main", self.n_main, self.main_area_m2))
        if self.n_aux:
            out.append(("aux", self.n_aux, self.aux_area_m2))
        return out


@dataclass(frozen=True, slots=True)
class Tiedown:
    """The tiedowns of one platform corner: vertical, from the corner down to a jack anchored below the dish."""

    name: str  #: "T1:tiedown"
    corner: int  #: the corner of tower T1..T3 (0, 1, 2)
    count: int
    area_m2: float  #: all ``count`` cables
    attach_unit: tuple[float, float, float]
    anchor_m: tuple[float, float, float]
    weight_per_length_n_per_m: float  #: all ``count`` cables
    #: the effective modulus of one tiedown over its chord, Pa (network.tiedown_modulus_pa, else the cables')
    modulus_pa: float = 0.0


def _removed(config: AreciboConfig) -> dict[tuple[int, str], int]:
    out: dict[tuple[int, str], int] = {}
    for text in config.network.removed:
        tower, kind, count = parse_removal(text)
        out[tower, kind] = out.get((tower, kind), 0) + count
    return out


def _removed_sides(config: AreciboConfig) -> dict[int, set[str]]:
    """The as-built auxiliaries removed by their side (``T3:aux:a``), per tower."""
    out: dict[int, set[str]] = {}
    for text in config.network.removed:
        side = removal_side(text)
        if side is not None:
            out.setdefault(parse_removal(text)[0], set()).add(side)
    return out


def _drag_diameter(config: AreciboConfig, n_main: int, n_aux: int, area: float) -> float:
    c = config.cables
    mode = config.aero.cable_drag_diameter
    if mode == "single":
        return c.diameter_m if n_main else c.auxiliary_diameter_m
    if mode == "all":
        return n_main * c.diameter_m + n_aux * c.auxiliary_diameter_m
    return math.sqrt(4.0 * area / math.pi)


def corner_units() -> list[tuple[float, float, float]]:
    """Platform corners (the main attachment points) in the body frame over the attachment radius."""
    return [(math.cos(a), math.sin(a), 0.0) for a in TOWER_ANGLES_RAD]


def _reference_chord(config: AreciboConfig, tower: int, unit) -> tuple[float, float]:
    """(plan distance, chord length) from the tower's rest point to an attachment in the reference state, m."""
    a = TOWER_ANGLES_RAD[tower]
    r = config.platform.attach_radius_m
    dx = config.tower_radius_m * math.cos(a) - r * unit[0]
    dy = config.tower_radius_m * math.sin(a) - r * unit[1]
    plan = math.hypot(dx, dy)
    # the attachments lie cm_below_attachment_m above the reference cm (N37)
    attach_z = config.network.reference_cm_z_m + config.platform.cm_below_attachment_m + r * unit[2]
    dz = config.tower_top_z_m - attach_z
    return plan, math.hypot(plan, dz)


def cable_chains(config: AreciboConfig) -> tuple[CableChain, ...]:
    """The chains of ``config``'s network, removals applied (chains left with no cable are dropped)."""
    c, net = config.cables, config.network
    a_main = math.pi * c.diameter_m**2 / 4
    a_aux = math.pi * c.auxiliary_diameter_m**2 / 4
    removed = _removed(config)
    named = _removed_sides(config)
    corners = corner_units()
    specs: list[tuple[str, int, int, int, tuple[float, float, float]]] = []
    for t in range(3):
        n_main = c.n_per_tower - removed.get((t, "main"), 0)
        n_aux = c.n_auxiliary - removed.get((t, "aux"), 0)
        if net.layout == "lumped":
            specs.append((f"T{t + 1}", t, n_main, n_aux, corners[t]))
            continue
        specs.append((f"T{t + 1}:main", t, n_main, 0, corners[t]))
        f = net.aux_attach_fraction
        # the two sides meeting at corner t run to the next corners; a removal by count takes side b's auxiliary
        # first, a removal by name (T3:aux:a) that side
        sides = [(t + 1) % 3, (t + 2) % 3][: c.n_auxiliary]
        kept = [(lb, o) for lb, o in zip(AUX_SIDES, sides, strict=False) if lb not in named.get(t, set())]
        for label, other in kept[: max(n_aux, 0)]:
            point = tuple(corners[t][k] + f * (corners[other][k] - corners[t][k]) for k in range(3))
            specs.append((f"T{t + 1}:aux:{label}", t, 0, 1, point))
    overrides = dict(net.length_overrides)
    known = {s[0] for s in specs}
    for name in overrides:
        if name not in known:
            raise ConfigError("network.length_overrides", name, "a chain name: " + ", ".join(sorted(known)))
    chains = []
    for name, t, n_main, n_aux, unit in specs:
        if n_main + n_aux == 0:
            continue
        area = n_main * a_main + n_aux * a_aux
        plan, chord = _reference_chord(config, t, unit)
        if n_main or net.layout == "lumped":
            factor = (plan + net.main_length_offset_m) / plan  # eq. 3.6, plus the mains' offset
        elif net.length_rule == "plan_distance":
            factor = (plan + net.aux_length_offset_m) / plan
        else:
            # the mains' chord strain in the reference state (their l_u by eq. 3.6 and the mains' offset)
            m_plan, m_chord = _reference_chord(config, t, corners[t])
            strain = m_chord / (m_plan + net.main_length_offset_m) - 1.0
            factor = (chord / (1.0 + strain) + net.aux_length_offset_m) / plan
        if name in overrides:
            factor = overrides[name] / plan
        chains.append(
            CableChain(
                name=name,
                tower=t,
                n_main=n_main,
                n_aux=n_aux,
                area_m2=area,
                main_area_m2=a_main,
                aux_area_m2=a_aux,
                attach_unit=unit,
                length_factor=factor,
                unstretched_length_m=factor * plan,
                drag_diameter_m=_drag_diameter(config, n_main, n_aux, area),
            )
        )
    return tuple(chains)


def tiedowns(config: AreciboConfig) -> tuple[Tiedown, ...]:
    """The tiedowns of ``config`` (none unless ``network.tiedowns`` is set), removals applied."""
    net = config.network
    if net.tiedowns == "none":
        return ()
    removed = _removed(config)
    a_one = math.pi * net.tiedown_diameter_m**2 / 4
    out = []
    for t, unit in enumerate(corner_units()):
        count = net.tiedowns_per_corner - removed.get((t, "tiedown"), 0)
        if count == 0:
            continue
        area = count * a_one
        r = config.platform.attach_radius_m
        anchor = (r * unit[0], r * unit[1], net.tiedown_anchor_z_m)
        w = config.cables.density_kg_m3 * area * config.gravity_m_s2
        modulus = config.cables.youngs_modulus_pa if net.tiedown_modulus_pa is None else net.tiedown_modulus_pa
        out.append(Tiedown(f"T{t + 1}:tiedown", t, count, area, unit, anchor, w, modulus))
    return tuple(out)


def thermal_tower_shifts(config: AreciboConfig) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(inward shift of each tower top's rest point, rise of each tower top), m, from the temperature change.

    The backstays' expansion e = alpha dT L_b lets the top lean inward by k_b / (k_t + k_b) e / cos(theta)
    (the backstay's pull falls by k_b e / cos(theta) and the tower and backstay springs share the change);
    the towers' expansion raises each top by alpha_c dT H. Both are zero unless their option is on.
    """
    net = config.network
    dt = net.temperature_change_k
    stiff = tower_stiffness(config.towers)
    shifts, rises = [], []
    for i, g in enumerate(config.towers.geometry):
        shift = 0.0
        if net.backstay_expansion:
            e = net.thermal_expansion_per_k * dt * g.backstay_length_m
            k_t, k_b = stiff.k_tower_n_per_m[i], stiff.k_backstay_n_per_m[i]
            shift = k_b / (k_t + k_b) * e / math.cos(math.radians(g.backstay_angle_deg))
        shifts.append(shift)
        rises.append(net.concrete_expansion_per_k * dt * g.height_m if net.tower_expansion else 0.0)
    return tuple(shifts), tuple(rises)


@dataclass(frozen=True, slots=True)
class Derived:
    """Numbers derived from a configuration that the model and reports use."""

    cable_area_m2: float
    unstretched_length_m: float
    element_length_m: float
    element_mass_kg: float
    cable_drag_diameter_m: float
    platform_inertia_kg_m2: tuple[float, float, float]
    towers: TowerStiffness
    tower_angles_rad: tuple[float, float, float]
    gregorian_area_m2: float
    chains: tuple[CableChain, ...] = ()
    tiedowns: tuple[Tiedown, ...] = ()
    #: the cables' thermal strain alpha dT (the network's temperature change from the reference state)
    thermal_strain: float = 0.0
    #: the tiedowns' (alpha dT, or 0 where their expansion is off) and the platform truss's (0 unless it expands)
    tiedown_thermal_strain: float = 0.0
    platform_thermal_strain: float = 0.0

    @property
    def thermal_factor(self) -> float:
        """1 + alpha dT: the factor on every unstretched cable length (docs/model.md N27)."""
        return 1.0 + self.thermal_strain


@functools.lru_cache(maxsize=256)
def derive(config: AreciboConfig) -> Derived:
    """All derived quantities of ``config`` (computed once per configuration: the result is frozen and cached, so
    every caller asks for it by the configuration instead of passing numbers around)."""
    c = config.cables
    area = c.area_m2
    l_u = config.tower_radius_m - config.platform.attach_radius_m  # eq. 3.6
    l_e = l_u / config.n_elements  # eq. 3.7
    m_e = c.density_kg_m3 * area * l_e  # eq. 3.12
    mode = config.aero.cable_drag_diameter
    if mode == "single":
        d = c.diameter_m
    elif mode == "all":
        d = c.n_per_tower * c.diameter_m + c.n_auxiliary * c.auxiliary_diameter_m
    else:
        d = math.sqrt(4.0 * area / math.pi)
    p = config.platform
    strain = config.network.thermal_expansion_per_k * config.network.temperature_change_k
    inertia = p.inertia_kg_m2 or platform_inertia_kg_m2(p.mass_kg, p.side_m, p.depth_m)
    return Derived(
        cable_area_m2=area,
        unstretched_length_m=l_u,
        element_length_m=l_e,
        element_mass_kg=m_e,
        cable_drag_diameter_m=d,
        platform_inertia_kg_m2=tuple(float(v) for v in inertia),
        towers=tower_stiffness(config.towers),
        tower_angles_rad=TOWER_ANGLES_RAD,
        gregorian_area_m2=math.pi * config.aero.gregorian_diameter_m**2 / 4.0,
        chains=cable_chains(config),
        tiedowns=tiedowns(config),
        thermal_strain=strain,
        tiedown_thermal_strain=strain if config.network.tiedown_expansion else 0.0,
        platform_thermal_strain=strain if config.network.platform_expansion else 0.0,
    )


def tower_rest_points(config: AreciboConfig) -> np.ndarray:
    """Tower-top positions at zero tension, shape (3, 3), rows T1..T3, m."""
    return np.array(
        [
            [config.tower_radius_m * math.cos(a), config.tower_radius_m * math.sin(a), config.tower_top_z_m]
            for a in TOWER_ANGLES_RAD
        ]
    )


def gust_points_m(config: AreciboConfig, per_cable: int) -> np.ndarray:
    """Where coherent gusts are sampled (issue 37 item 4), shape (1 + chains per_cable, 3), inertial m: the
    platform's reference centre of mass first, then for each chain ``per_cable`` points on the straight chord from
    its tower's rest point to its attachment in the reference state, each the mean of the element midpoints it
    covers (:func:`~arecibo_casadi.model.assemble.gust_zones`: element e reads point floor(e per_cable / n)).
    The cables' sag (tens of metres) is left out: against the separations of hundreds of metres that decide the
    coherence it moves a point by a few percent of its distance to the next."""
    n = config.n_elements
    if not (isinstance(per_cable, int) and not isinstance(per_cable, bool) and 1 <= per_cable <= n):
        raise ConfigError("turbulence.points_per_cable", per_cable, f"an integer in [1, n_elements = {n}]")
    r = config.platform.attach_radius_m
    z_attach = config.network.reference_cm_z_m + config.platform.cm_below_attachment_m
    tops = tower_rest_points(config)
    points = [np.array([0.0, 0.0, config.network.reference_cm_z_m])]
    for ch in derive(config).chains:
        top = tops[ch.tower]
        attach = np.array([r * ch.attach_unit[0], r * ch.attach_unit[1], z_attach + r * ch.attach_unit[2]])
        for k in range(per_cable):
            elements = [e for e in range(n) if (e * per_cable) // n == k]
            fraction = (np.mean(elements) + 0.5) / n  # from the tower top
            points.append(top + fraction * (attach - top))
    return np.array(points)


def attachment_points_body(attach_radius_m: float, offset_m) -> np.ndarray:
    """Platform corners (the main attachment points) in the body frame, shape (3, 3), m (section 5.4; ``offset_m``
    as :func:`attachment_body_m` takes it)."""
    return np.array([attachment_body_m(attach_radius_m, offset_m, u) for u in corner_units()])


def attachment_body_m(attach_radius_m: float, offset_m, unit) -> np.ndarray:
    """An attachment point in the body frame (origin at the model's centre of mass), m: ``unit`` over the
    attachment radius, shifted by ``offset_m`` (3: :func:`arecibo_casadi.model.instruments.body_offset_m`, the
    attachment plane above the platform's cm (N37) less the composite centre of platform and instruments (N40)).
    The one numeric twin of the model's symbolic attachment points."""
    return attach_radius_m * np.asarray(unit, dtype=float) + np.asarray(offset_m, dtype=float)


def derived_numbers(config: AreciboConfig, tiedown_lengths_m: tuple[float, ...] | None = None) -> dict:
    """Every derived number of ``config`` by name, in SI units (``arecibo config show --derived``): per chain its
    unstretched length (reference and at the temperature), element length and mass, attachment point and tower
    rest point; per tower k_eff and its parts, top elevation and thermal shift; per tiedown group its area,
    weight, anchor and, for locked jacks, ``tiedown_lengths_m``; the platform's inertia; the thermal strain."""
    d = derive(config)
    n = config.n_elements
    from arecibo_casadi.model.instruments import body_offset_m

    r, h = config.platform.attach_radius_m, body_offset_m(config)
    shifts, rises = thermal_tower_shifts(config)
    chains = []
    for ch in d.chains:
        a = TOWER_ANGLES_RAD[ch.tower]
        l_ref = ch.unstretched_length_m
        chains.append(
            {
                "name": ch.name,
                "tower": f"T{ch.tower + 1}",
                "mains": ch.n_main,
                "auxiliaries": ch.n_aux,
                "area_m2": ch.area_m2,
                "unstretched_length_m": l_ref,
                "unstretched_length_at_temperature_m": l_ref * d.thermal_factor,
                "element_length_m": l_ref * d.thermal_factor / n,
                "element_mass_kg": config.cables.density_kg_m3 * ch.area_m2 * l_ref / n,
                "length_factor": ch.length_factor,
                "attachment_body_m": attachment_body_m(r, h, ch.attach_unit).tolist(),
                "tower_rest_point_m": [
                    config.tower_radius_m * math.cos(a),
                    config.tower_radius_m * math.sin(a),
                    config.tower_top_z_m,
                ],
                "drag_diameter_m": ch.drag_diameter_m,
            }
        )
    t = d.towers
    towers = [
        {
            "tower": f"T{i + 1}",
            "k_tower_n_per_m": t.k_tower_n_per_m[i],
            "k_backstay_n_per_m": t.k_backstay_n_per_m[i],
            "k_eff_n_per_m": t.k_eff_n_per_m[i],
            "k_used_n_per_m": t.k_used_n_per_m[i],
            # across the radial line: the tower's bending where the tops yield sideways (N38), else rigid
            "k_tangential_n_per_m": t.k_tower_n_per_m[i] if config.towers.tangential == "bending" else math.inf,
            "top_z_m": config.tower_top_z_m + rises[i],
            "thermal_rest_shift_m": shifts[i],
        }
        for i in range(3)
    ]
    tiedowns = []
    for k, td in enumerate(d.tiedowns):
        row = {
            "name": td.name,
            "count": td.count,
            "area_m2": td.area_m2,
            "weight_per_length_n_per_m": td.weight_per_length_n_per_m,
            "modulus_pa": td.modulus_pa,
            "anchor_m": list(td.anchor_m),
            "attachment_body_m": attachment_body_m(r, h, td.attach_unit).tolist(),
        }
        if tiedown_lengths_m is not None:
            row["locked_unstretched_length_m"] = tiedown_lengths_m[k]
        tiedowns.append(row)
    return {
        "configuration": config.name,
        "n_elements": n,
        "thermal_strain": d.thermal_strain,
        "tiedown_thermal_strain": d.tiedown_thermal_strain,
        "platform_thermal_strain": d.platform_thermal_strain,
        "platform_inertia_kg_m2": list(d.platform_inertia_kg_m2),
        "chains": chains,
        "towers": towers,
        "tiedowns": tiedowns,
    }
