"""Assembly: the only place where cables, towers, platform and aerodynamics are wired together.

:func:`build_system` builds, once per structure, CasADi SX Functions of the
state ``x = [q; v]`` (see :mod:`.state`), the air velocity ``w`` (3, m/s) and the
parameter vector ``p`` (see :mod:`.parameters`):

* ``forces(q, v, w, p)``: net force on every free node, on the platform, and the
  moment on the platform in body axes;
* ``rhs(x, w, p)``: the state derivative;
* ``static_residual(q, wp)``: the forces at rest scaled by the platform weight
  (moments also by the attachment radius), ``wp = [w; p]``, for rootfinders;
* ``outputs(x, w, p)``: tower-top deflections and positions, element tensions,
  attachment points, tilt, node masses (one per chain) and the platform mass, the force of each chain on its
  tower top (the first element's pull plus the half element lumped there, N), each tiedown group's tension
  at the platform (N), and the force vector of each chain on its tower top and of each tiedown group on the
  platform (N, 3 per chain or group); the feed (the dome's point on the rail) and its focus error (m), pointing
  error (rad) and offset from its commanded point (m, 3), and the composite centre of mass in the platform's
  own frame (m; :mod:`.instruments`, docs/model.md N40); each tiedown's top (the platform's corner, m, 3 per
  group: where the distomats read the corners' heights, issue 36 item 3);
* ``energy(x, p)``: kinetic and potential (gravity, cable strain, tower springs);
* ``mass_matrix(p)``: the constant mass matrix of the velocity equations
  (node masses, platform mass, body inertia tensor), so that M vdot = F.

Systems are cached by structure: a sweep over any parameter reuses one graph.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi as ca

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.model import aero, cables, instruments, kinematics, platform, towers
from arecibo_casadi.model.geometry import TOWER_ANGLES_RAD as ANGLES
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.model.parameters import ParameterLayout, Params, symbol
from arecibo_casadi.model.state import StateLayout


@dataclass(frozen=True, slots=True)
class Structure:
    """The choices that shape the graph (everything else is a parameter).

    ``chain_towers`` holds the anchor tower (0, 1, 2) of each chain; the thesis's network is one chain per tower.
    ``tiedown_mode`` and ``n_tiedowns`` (corner groups) add the tiedowns (docs/model.md N28).
    """

    n_elements: int = 5
    gregorian: bool = False
    tower_top_model: str = "closed_form"
    cable_drag_law: str = "ablow_schechter"
    cable_damping_law: str = "thesis"
    chain_towers: tuple[int, ...] = (0, 1, 2)
    tiedown_mode: str = "none"
    n_tiedowns: int = 0
    tower_tangential: bool = False  #: the tower tops yield across their radial line too (N38)
    gregorian_drag_at: str = "cm"  #: where the Gregorian's drag acts: 'cm' (section 5.5.5) or 'dome' (N40)

    @property
    def state_layout(self) -> StateLayout:
        return StateLayout(self.n_elements, len(self.chain_towers))

    @property
    def parameter_layout(self) -> ParameterLayout:
        return ParameterLayout(len(self.chain_towers), self.n_tiedowns)


def structure_of(config: AreciboConfig) -> Structure:
    d = derive(config)
    return Structure(
        n_elements=config.n_elements,
        gregorian=config.aero.gregorian,
        tower_top_model=config.tower_top_model,
        cable_drag_law=config.aero.cable_drag_law,
        cable_damping_law=config.cables.damping_law,
        chain_towers=tuple(ch.tower for ch in d.chains),
        tiedown_mode=config.network.tiedowns if d.tiedowns else "none",
        n_tiedowns=len(d.tiedowns),
        tower_tangential=config.towers.tangential == "bending",
        gregorian_drag_at=config.instruments.gregorian_drag_at if config.aero.gregorian else "cm",
    )


@dataclass(frozen=True)
class System:
    """CasADi Functions of one model structure (see the module docstring)."""

    structure: Structure
    layout: StateLayout
    forces: ca.Function
    rhs: ca.Function
    static_residual: ca.Function
    outputs: ca.Function
    energy: ca.Function
    mass_matrix: ca.Function

    @property
    def nx(self) -> int:
        return self.layout.nx

    @property
    def nq(self) -> int:
        return self.layout.nq

    @property
    def parameters(self) -> ParameterLayout:
        return self.structure.parameter_layout


def _group_functions(model: str, m: int, tangential: bool = False) -> tuple[ca.Function, ca.Function]:
    """The tower-top deflection of a tower holding ``m`` chains (radial, or [radial, across] where the top yields
    across its radial line) and its Jacobian with respect to their first points."""
    if tangential:
        fn = towers.build_group_yielding_function(model, m)
    else:
        fn = towers.build_group_deflection_function(model, m)
    args = [ca.SX.sym(f"a{i}", fn.size1_in(i)) for i in range(fn.n_in())]
    grad = ca.Function("tower_deflection_grad", args, [ca.jacobian(fn(*args), args[0])])
    return fn, grad


@dataclass
class _Sums:
    """What every part adds to: the platform's force and body moment, the strain, gravity and kinetic energies."""

    force: ca.SX = field(default_factory=lambda: ca.SX.zeros(3))
    moment: ca.SX = field(default_factory=lambda: ca.SX.zeros(3))
    strain: object = 0
    gravity: object = 0
    kinetic: object = 0


def _chain_constants(P, s: Structure, lift, centre, thermal) -> list[dict]:
    """Per chain: its tower, EA, element length and mass, dashpot, drag constant and attachment in the body frame
    (section 3.1-3.3 per chain; docs/model.md N26)."""
    n, g, radius = s.n_elements, P.gravity_m_s2, P.attach_radius_m
    chain = []
    for j, t in enumerate(s.chain_towers):
        angle = ANGLES[t]
        area = P.chain(j, "area_m2")
        modulus = P.chain(j, "modulus_pa")
        density = P.chain(j, "density_kg_m3")
        unit = ca.vertcat(P.chain(j, "attach_x"), P.chain(j, "attach_y"), P.chain(j, "attach_z"))
        own = radius * unit + lift
        # the truss's plan grows with its temperature (N43); the cables were cut to its reference size
        body = radius * (1.0 + P.platform_thermal_strain) * unit + lift - centre
        # eq. 3.6 generalised: the plan distance from the tower's rest point to the attachment (reference state:
        # the cables were cut to the platform's own frame, wherever the instruments now point)
        plan = ca.sqrt(
            (P.tower_radius_m * ca.cos(angle) - own[0]) ** 2 + (P.tower_radius_m * ca.sin(angle) - own[1]) ** 2
        )
        l_u = P.chain(j, "length_factor") * plan * thermal
        l_e = l_u / n  # eq. 3.7
        damping, damping_per_tension = cables.damping_terms(
            s.cable_damping_law, n, P.chain(j, "damping_ratio"), area, modulus, density, g
        )
        chain.append(
            dict(
                tower=t,
                angle=angle,
                ea=area * modulus,
                l_e=l_e,
                # eq. 3.12 with the reference length: a warmer cable is longer, not heavier (issue 25 item 6)
                m_e=density * area * l_e / thermal,
                damping=damping,
                damping_per_tension=damping_per_tension,
                k_drag=0.5 * P.air_density_kg_m3 * P.chain(j, "cd") * P.chain(j, "drag_diameter_m") * l_e,  # eq. 3.15
                body=body,
            )
        )
    return chain


def _tower_tops(P, s: Structure, chain, pos_of, vel_of, sums: _Sums) -> tuple[list, list]:
    """Each tower top from the first free point of each of its chains (section 4.3.4; several chains: N27; the
    sideways yield: N38): (deflections, positions); the tops are written into ``pos_of``/``vel_of`` as point 0."""
    deflections, tops = [], []
    for t, angle in enumerate(ANGLES):
        members = [j for j, ch in enumerate(chain) if ch["tower"] == t]
        k_eff = P.tower(t, "k_eff_n_per_m")
        rad_t = P.tower_radius_m - P.tower(t, "rest_shift_m")
        z_top = P.tower(t, "top_z_m")
        radial = ca.vertcat(ca.cos(angle), ca.sin(angle), 0)
        across = ca.vertcat(-ca.sin(angle), ca.cos(angle), 0)
        delta, delta_rate, gamma, gamma_rate = ca.SX(0.0), ca.SX(0.0), ca.SX(0.0), ca.SX(0.0)
        k_tan = P.tower(t, "k_tangential_n_per_m")
        if members:
            fn, grad = _group_functions(s.tower_top_model, len(members), s.tower_tangential)
            points = ca.vertcat(*[pos_of[j][1] for j in members])
            rates = ca.vertcat(*[vel_of[j][1] for j in members])
            ea_m = ca.vertcat(*[chain[j]["ea"] for j in members])
            le_m = ca.vertcat(*[chain[j]["l_e"] for j in members])
            if s.tower_tangential:  # [radial, across] (N38)
                targs = (angle, rad_t, z_top, k_eff, k_tan, ea_m, le_m)
                offsets, offset_rates = fn(points, *targs), ca.mtimes(grad(points, *targs), rates)
                delta, gamma, delta_rate, gamma_rate = offsets[0], offsets[1], offset_rates[0], offset_rates[1]
            else:
                targs = (angle, rad_t, z_top, k_eff, ea_m, le_m)
                delta = fn(points, *targs)
                delta_rate = ca.mtimes(grad(points, *targs), rates)
        top = ca.vertcat((rad_t - delta) * ca.cos(angle), (rad_t - delta) * ca.sin(angle), z_top) + gamma * across
        for j in members:
            pos_of[j][0] = top
            vel_of[j][0] = -delta_rate * radial + gamma_rate * across
        deflections.append(delta)
        tops.append(top)
        sums.strain += 0.5 * k_eff * delta**2
        if s.tower_tangential:
            sums.strain += 0.5 * k_tan * gamma**2
    return deflections, tops


def _cable_loads(s: Structure, chain, pos_of, vel_of, w, eps, g, rot, sums: _Sums):
    """The lumped-mass cables (eq. 3.18): each free node's force, each chain's element tensions, its force on the
    tower top (norm and vector) and the half element lumped at its attachment; the platform's share into ``sums``.
    ``w`` is the air velocity (3), or a function (chain, element 0..n-1) -> its element's air velocity (coherent
    gusts: :func:`build_zoned`)."""
    n, lay = s.n_elements, s.state_layout
    gvec = ca.vertcat(0, 0, -g)
    n_chains = len(chain)
    node_force = [None] * lay.n_nodes
    tensions, top_forces, top_vectors = [None] * n_chains, [None] * n_chains, [None] * n_chains
    point_masses = []
    for j, ch in enumerate(chain):
        pos, vel, m_e = pos_of[j], vel_of[j], ch["m_e"]
        # point loads accumulated per chain point 0..n (0 = tower top, absorbed by the tower)
        loads = [ca.SX.zeros(3) for _ in range(n + 1)]
        el_tensions = []
        for i in range(1, n + 1):
            el = cables.element(
                pos[i - 1],
                pos[i],
                vel[i - 1],
                vel[i],
                w(j, i - 1) if callable(w) else w,
                ea=ch["ea"],
                l_e=ch["l_e"],
                damping=ch["damping"],
                damping_per_tension=ch["damping_per_tension"],
                k_drag=ch["k_drag"],
                drag_law=s.cable_drag_law,
                eps=eps,
            )
            el_tensions.append(el.tension)
            sums.strain += cables.element_strain_energy(el.length, ch["ea"], ch["l_e"])
            pull = el.axial_force * el.unit
            share = 0.5 * (el.drag + m_e * gvec)  # eq. 3.18: half to each end
            loads[i - 1] += pull + share
            loads[i] += -pull + share
        tensions[j] = ca.vertcat(*el_tensions)
        # the force the chain puts on its tower top: the first element's pull plus the half element lumped there
        top_forces[j] = ca.norm_2(loads[0])
        top_vectors[j] = loads[0]
        for k in range(1, n):
            node_force[j * (n - 1) + (k - 1)] = loads[k]
            sums.gravity += m_e * g * pos[k][2]
            sums.kinetic += 0.5 * m_e * ca.dot(vel[k], vel[k])
        # the attachment point carries half of the last element (mass and loads)
        sums.force += loads[n]
        sums.moment += ca.cross(ch["body"], ca.mtimes(rot.T, loads[n]))
        sums.gravity += 0.5 * m_e * g * pos[n][2]
        point_masses.append(0.5 * m_e)
    return node_force, tensions, top_forces, top_vectors, point_masses


def _tiedown_loads(P, s: Structure, lift, centre, r_cm, rot, sums: _Sums) -> tuple[list, list, list, list]:
    """The tiedowns: straight tension members from the corners to jacks below the dish (docs/model.md N28, N33):
    each group's tension at its top, length, force on the platform (into ``sums`` with its moment) and its top's
    position (the platform's corner, where the observatory's distomats read the height)."""
    radius = P.attach_radius_m
    tiedown_top, tiedown_length, tiedown_force, corners = [], [], [], []
    for k in range(s.n_tiedowns):
        unit = ca.vertcat(P.tiedown(k, "attach_x"), P.tiedown(k, "attach_y"), P.tiedown(k, "attach_z"))
        body = radius * (1.0 + P.platform_thermal_strain) * unit + lift - centre
        r_att = r_cm + ca.mtimes(rot, body)
        anchor = ca.vertcat(P.tiedown(k, "anchor_x_m"), P.tiedown(k, "anchor_y_m"), P.tiedown(k, "anchor_z_m"))
        d = anchor - r_att
        length = ca.sqrt(ca.dot(d, d))
        weight = P.tiedown(k, "weight_n_per_m")
        down = ca.vertcat(0, 0, -1.0)
        # the cable's weight acts vertically, half at each end (as eq. 3.18 lumps an element's), whatever its slope
        if s.tiedown_mode == "locked":
            ea = P.tiedown(k, "area_m2") * P.tiedown(k, "modulus_pa")
            l_ref = P.tiedown(k, "unstretched_length_m")
            l_u = l_ref * (1.0 + P.tiedown_thermal_strain)  # off where network.tiedown_expansion is (N43)
            elastic = ca.fmax(ea * (length / l_u - 1.0), 0.0)  # the mean tension along the cable
            w_cable = weight * l_ref  # its mass is fixed: a warmer cable is longer, not heavier
            force = elastic * d / length + 0.5 * w_cable * down
            sums.strain += cables.element_strain_energy(length, ea, l_u) + 0.5 * w_cable * r_att[2]
        else:  # constant, height: the jacks hold the tension at the anchor and pay the cable out or take it in
            # V = jack L + w L (z_top - z_anchor) / 2 (the cable in the air, its centre half-way up; the cable in
            # the jack's store at the anchor's height): -grad V = (jack + W cos(theta) / 2) e - W / 2 e_z, W = w L,
            # theta the tiedown's angle from the vertical (a vertical tiedown: jack + W, as before)
            jack = P.tiedown(k, "count") * P.jack_tension_n
            w_cable = weight * length
            force = (jack + 0.5 * w_cable * (-d[2] / length)) * d / length + 0.5 * w_cable * down
            sums.strain += jack * length - 0.5 * weight * length * d[2]
        top = ca.sqrt(ca.dot(force, force))  # the tension at the tiedown's top end
        sums.force += force
        sums.moment += ca.cross(body, ca.mtimes(rot.T, force))
        tiedown_top.append(top)
        tiedown_length.append(length)
        tiedown_force.append(force)
        corners.append(r_att)
    return tiedown_top, tiedown_length, tiedown_force, corners


def _chain_points(q, v, lay, chain, n: int, r_cm, v_cm, rot, omega):
    """(positions, velocities of each chain's points, tower top first (None: the tower's own), and each chain's
    platform attachment in the inertial frame)."""
    pos_of, vel_of, attach_inertial = {}, {}, [None] * len(chain)
    for j, ch in enumerate(chain):
        r_att = r_cm + ca.mtimes(rot, ch["body"])
        v_att = v_cm + ca.mtimes(rot, ca.cross(omega, ch["body"]))
        attach_inertial[j] = r_att
        pos_of[j] = [None] + [q[lay.node(j, k)] for k in range(1, n)] + [r_att]
        vel_of[j] = [None] + [v[lay.node(j, k)] for k in range(1, n)] + [v_att]
    return pos_of, vel_of, attach_inertial


def _gregorian_load(P, s: Structure, w, u_p, v_cm, omega, rot, dome_body, eps):
    """(force, body moment) of the Gregorian's drag: through the centre of mass (section 5.5.5), or at the dome
    with the moment of its lever (the thesis's future work, section 8; N40); None for none (nothing is added to
    the graph)."""
    if s.gregorian and s.gregorian_drag_at == "dome":
        u_d = w - (v_cm + ca.mtimes(rot, ca.cross(omega, dome_body)))
        f_g = aero.gregorian_drag(u_d, P.air_density_kg_m3, P.kinematic_viscosity_m2_s, P.gregorian_diameter_m, eps)
        return f_g, ca.cross(dome_body, ca.mtimes(rot.T, f_g))
    if s.gregorian:
        f_g = aero.gregorian_drag(u_p, P.air_density_kg_m3, P.kinematic_viscosity_m2_s, P.gregorian_diameter_m, eps)
        return f_g, None
    return None, None


def _damp_nodes(node_force: list, alpha, chain, n: int, v, lay) -> None:
    """The settle's mass-proportional damping on every free node (in place; zero at rest)."""
    for j, ch in enumerate(chain):
        for k in range(1, n):
            idx = j * (n - 1) + (k - 1)
            node_force[idx] = node_force[idx] - alpha * ch["m_e"] * v[lay.node(j, k)]


def _expressions(q, v, w, p, s: Structure, element_wind=None):
    """Every physical quantity of the model as SX expressions of (q, v, w, p): ``w`` the air velocity (3) at the
    platform and, unless ``element_wind`` (chain, element) -> its air velocity is given, everywhere."""
    lay = s.state_layout
    P = Params(p, s.parameter_layout)
    n = s.n_elements
    g = P.gravity_m_s2
    eps = P.speed_eps_m_s
    gvec = ca.vertcat(0, 0, -g)
    # the attachment plane lies this far above the cm (N37): every attachment point of the body frame is raised
    lift = ca.vertcat(0, 0, P.cm_below_attachment_m)
    # the arm, the dome and the carriage house (N40): the state point is the centre of mass of platform plus
    # instruments, ``centre`` in the frame of the platform's own; every body vector is measured from it
    ins = instruments.layout(P)
    centre = instruments.composite_centre(ins, P.platform_mass_kg)
    thermal = 1.0 + P.thermal_strain

    r_cm, euler = q[lay.cm], q[lay.euler]
    v_cm, omega = v[lay.cm], v[lay.euler]
    rot = kinematics.rotation_matrix(euler[0], euler[1], euler[2])

    chain = _chain_constants(P, s, lift, centre, thermal)
    sums = _Sums()
    pos_of, vel_of, attach_inertial = _chain_points(q, v, lay, chain, n, r_cm, v_cm, rot, omega)
    deflections, tops = _tower_tops(P, s, chain, pos_of, vel_of, sums)
    node_force, tensions, top_forces, top_vectors, point_masses = _cable_loads(
        s, chain, pos_of, vel_of, w if element_wind is None else element_wind, eps, g, rot, sums
    )
    tiedown_top, tiedown_length, tiedown_force, corners = _tiedown_loads(P, s, lift, centre, r_cm, rot, sums)
    platform_force, moment_body = sums.force, sums.moment
    strain_energy, gravity_energy, kinetic = sums.strain, sums.gravity, sums.kinetic

    # platform: weight and truss drag through the centre of mass (no moment)
    m_total = P.platform_mass_kg + sum(point_masses)
    u_p = w - v_cm
    z_body = rot[:, 2]
    platform_force += P.platform_mass_kg * gvec
    platform_force += aero.platform_drag(u_p, z_body, P.air_density_kg_m3, P.cda_side_m2, P.cda_top_m2, eps)
    dome_body = ins["dome"] - centre
    f_g, m_g = _gregorian_load(P, s, w, u_p, v_cm, omega, rot, dome_body, eps)
    if f_g is not None:
        platform_force += f_g
    if m_g is not None:
        moment_body += m_g
    # the slab (eq. 5.3) holds the mass the instruments do not; its inertia scales with its mass
    slab = ca.diag(ca.vertcat(P.ixx_kg_m2, P.iyy_kg_m2, P.izz_kg_m2)) * (
        (P.platform_mass_kg - ins["mass"]) / P.platform_mass_kg
    )
    base = instruments.inertia_about(ins, slab, P.platform_mass_kg, centre)
    inertia = platform.body_inertia(base, [ch["body"] for ch in chain], point_masses)
    feed = r_cm + ca.mtimes(rot, dome_body)
    focus, pointing, feed_offset = instruments.feed_errors(
        feed, ca.vertcat(0, 0, P.dish_centre_z_m), P.rail_radius_m, P.azimuth_rad, P.dome_zenith_rad
    )
    gravity_energy += P.platform_mass_kg * g * r_cm[2]
    kinetic += 0.5 * m_total * ca.dot(v_cm, v_cm) + 0.5 * ca.dot(omega, ca.mtimes(inertia, omega))

    # settle-only damping, proportional to mass: zero at rest, so it cannot move an equilibrium
    alpha = P.extra_damping_per_s
    _damp_nodes(node_force, alpha, chain, n, v, lay)
    platform_force_damped = platform_force - alpha * m_total * v_cm
    moment_damped = moment_body - alpha * ca.mtimes(inertia, omega)

    node_masses = [ch["m_e"] for ch in chain for _ in range(1, n) for _ in range(3)]
    node_f = ca.vertcat(*node_force) if node_force else ca.SX.zeros(0)
    acc_nodes = node_f / ca.vertcat(*node_masses) if node_masses else ca.SX.zeros(0)
    acc_cm = platform_force_damped / m_total
    omega_dot = platform.euler_equations(inertia, omega, moment_damped)
    euler_rate = ca.mtimes(kinematics.euler_rate_matrix(euler[0], euler[1]), omega)
    qdot = ca.vertcat(v[: 3 * lay.n_nodes], v_cm, euler_rate)
    vdot = ca.vertcat(acc_nodes, acc_cm, omega_dot)

    return dict(
        node_force=node_f,
        platform_force=platform_force_damped,
        moment_body=moment_damped,
        qdot=qdot,
        vdot=vdot,
        tensions=ca.vertcat(*tensions),
        top_forces=ca.vertcat(*top_forces),
        top_vectors=ca.vertcat(*top_vectors),
        deflections=ca.vertcat(*deflections),
        tops=ca.vertcat(*tops),
        attach=ca.vertcat(*attach_inertial),
        tilt=kinematics.tilt_angle(euler[0], euler[1]),
        kinetic=kinetic,
        potential=gravity_energy + strain_energy,
        weight=P.platform_mass_kg * g,
        attach_radius=P.attach_radius_m,
        node_mass=ca.vertcat(*[ch["m_e"] for ch in chain]),
        node_masses=ca.vertcat(*node_masses) if node_masses else ca.SX.zeros(0),
        platform_mass=m_total,
        inertia=inertia,
        tiedown_tension=ca.vertcat(*tiedown_top) if tiedown_top else ca.SX.zeros(0),
        tiedown_length=ca.vertcat(*tiedown_length) if tiedown_length else ca.SX.zeros(0),
        tiedown_force=ca.vertcat(*tiedown_force) if tiedown_force else ca.SX.zeros(0),
        corners=ca.vertcat(*corners) if corners else ca.SX.zeros(0),
        feed=feed,
        focus=focus,
        pointing=pointing,
        feed_offset=feed_offset,
        centre=centre,
    )


@functools.lru_cache(maxsize=32)
def build_system(structure: Structure) -> System:
    """The CasADi Functions of the Arecibo model for ``structure``: built once per process, read from the on-disk
    cache of this code's built Functions when another process built them (:mod:`arecibo_casadi.infra.fncache`)."""
    from arecibo_casadi.infra import fncache

    description = repr(structure)
    stored = fncache.load("system", description)
    if stored is not None and len(stored) == len(SYSTEM_FUNCTIONS):
        return System(structure, structure.state_layout, *stored)
    system = _build_system(structure)
    fncache.store("system", description, [getattr(system, name) for name in SYSTEM_FUNCTIONS])
    return system


#: the System fields that are Functions, in the order of its constructor
SYSTEM_FUNCTIONS = ("forces", "rhs", "static_residual", "outputs", "energy", "mass_matrix")


def _build_system(structure: Structure) -> System:
    """Build the CasADi Functions of the Arecibo model (no cache)."""
    lay = structure.state_layout
    q = ca.SX.sym("q", lay.nq)
    v = ca.SX.sym("v", lay.nq)
    w = ca.SX.sym("w", 3)
    p = symbol(structure.parameter_layout)
    ex = _expressions(q, v, w, p, structure)

    forces = ca.Function(
        "forces",
        [q, v, w, p],
        [ex["node_force"], ex["platform_force"], ex["moment_body"]],
        ["q", "v", "w", "p"],
        ["node_force", "platform_force", "moment_body"],
    )
    x = ca.vertcat(q, v)
    rhs = ca.Function("rhs", [x, w, p], [ca.vertcat(ex["qdot"], ex["vdot"])], ["x", "w", "p"], ["xdot"])

    # static residual: v = 0; forces scaled by the weight, moments by weight x attachment radius
    zero_v = ca.SX.zeros(lay.nq)
    ex0 = _expressions(q, zero_v, w, p, structure)
    scale = ex0["weight"]
    residual = ca.vertcat(
        ex0["node_force"] / scale,
        ex0["platform_force"] / scale,
        ex0["moment_body"] / (scale * ex0["attach_radius"]),
    )
    wp = ca.SX.sym("wp", 3 + p.numel())
    residual_wp = ca.substitute(residual, ca.vertcat(w, p), wp)
    static_residual = ca.Function("static_residual", [q, wp], [residual_wp], ["q", "wp"], ["residual"])

    outputs = _outputs_function(x, w, p, ex)
    energy = ca.Function("energy", [x, p], [ex["kinetic"], ex["potential"]], ["x", "p"], ["kinetic", "potential"])
    # mass matrix of the velocity equations (the masses and the inertia do not depend on the state)
    mass = ca.diagcat(ca.diag(ex["node_masses"]), ex["platform_mass"] * ca.SX.eye(3), ex["inertia"])
    mass_matrix = ca.Function("mass_matrix", [p], [mass], ["p"], ["M"])
    return System(structure, lay, forces, rhs, static_residual, outputs, energy, mass_matrix)


def _outputs_function(x, w, p, ex, name: str = "outputs") -> ca.Function:
    """The ``outputs`` Function of (x, w, p) from the expressions ``ex`` (the module docstring lists them)."""
    return ca.Function(
        name,
        [x, w, p],
        [
            ex["deflections"],
            ex["tops"],
            ex["tensions"],
            ex["attach"],
            ex["tilt"],
            ex["node_mass"],
            ex["platform_mass"],
            ex["top_forces"],
            ex["tiedown_tension"],
            ex["top_vectors"],
            ex["tiedown_force"],
            ex["feed"],
            ex["focus"],
            ex["pointing"],
            ex["feed_offset"],
            ex["centre"],
            ex["corners"],
        ],
        ["x", "w", "p"],
        [
            "tower_deflection",
            "tower_tops",
            "tensions",
            "attach_points",
            "tilt",
            "node_mass",
            "platform_mass",
            "tower_top_force",
            "tiedown_tension",
            "tower_top_force_vector",
            "tiedown_force_vector",
            "feed_position",
            "focus_error",
            "pointing_error",
            "feed_offset",
            "composite_centre",
            "tiedown_top_position",
        ],
    )


def gust_zones(structure: Structure, per_cable: int) -> list[list[int]]:
    """The gust point of every element, [chain][element 0..n-1] -> point index, of ``per_cable`` points along each
    chain (point 0 is the platform's): element e of chain j reads point 1 + j per_cable + floor(e per_cable / n),
    so each point covers a run of consecutive elements (the points' positions: :func:`~.geometry.gust_points_m`)."""
    n = structure.n_elements
    return [[1 + j * per_cable + (e * per_cable) // n for e in range(n)] for j in range(len(structure.chain_towers))]


@dataclass(frozen=True)
class ZonedSystem:
    """The model's right-hand side and outputs with an air velocity per gust point (coherent gusts, issue 37 item
    4): ``W`` (3 per point, point-major, inertial m/s) replaces ``w``; at ``W`` = ``w`` at every point they equal
    :class:`System`'s."""

    structure: Structure
    per_cable: int
    n_points: int
    rhs: ca.Function  #: (x, W, p) -> xdot
    outputs: ca.Function  #: (x, W, p) -> the outputs of System.outputs


@functools.lru_cache(maxsize=8)
def build_zoned(structure: Structure, per_cable: int) -> ZonedSystem:
    """The :class:`ZonedSystem` of ``structure`` with ``per_cable`` gust points along each chain (built once per
    process: an option's graph, not stored in the on-disk cache)."""
    lay = structure.state_layout
    zones = gust_zones(structure, per_cable)
    n_points = 1 + len(zones) * per_cable
    q = ca.SX.sym("q", lay.nq)
    v = ca.SX.sym("v", lay.nq)
    W = ca.SX.sym("W", 3 * n_points)
    p = symbol(structure.parameter_layout)

    def at(k):
        return W[3 * k : 3 * k + 3]

    ex = _expressions(q, v, at(0), p, structure, element_wind=lambda j, e: at(zones[j][e]))
    x = ca.vertcat(q, v)
    rhs = ca.Function("rhs_zoned", [x, W, p], [ca.vertcat(ex["qdot"], ex["vdot"])], ["x", "W", "p"], ["xdot"])
    outputs = _outputs_function(x, W, p, ex, "outputs_zoned")
    return ZonedSystem(structure, per_cable, n_points, rhs, outputs)


def system_for(config: AreciboConfig) -> System:
    """The (cached) built system for ``config``'s structure."""
    return build_system(structure_of(config))
