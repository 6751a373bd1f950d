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
  attachment points, tilt, node and platform masses, and the force of each chain on its tower top (the first
  element's pull plus the half element lumped there, N);
* ``energy(x, p)``: kinetic and potential (gravity, cable strain, tower springs);
* ``mass_matrix(p)``: the constant mass matrix of the velocity equations
  (node masses, platform mass, body inertia tensor), so that M vdot = F.

Systems are cached by structure: a sweep over any parameter reuses one graph.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca

from ..config import AreciboConfig
from ..geometry import TOWER_ANGLES_RAD as ANGLES
from . import aero, cables, kinematics, platform, towers
from .parameters import Params, symbol
from .state import StateLayout


@dataclass(frozen=True, slots=True)
class Structure:
    """The choices that shape the graph (everything else is a parameter)."""

    n_elements: int = 5
    gregorian: bool = False
    tower_top_model: str = "closed_form"
    cable_drag_law: str = "ablow_schechter"
    cable_damping_law: str = "thesis"


def structure_of(config: AreciboConfig) -> Structure:
    return Structure(
        n_elements=config.n_elements,
        gregorian=config.aero.gregorian,
        tower_top_model=config.tower_top_model,
        cable_drag_law=config.aero.cable_drag_law,
        cable_damping_law=config.cables.damping_law,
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


def _expressions(q, v, w, p, s: Structure):
    """Every physical quantity of the model as SX expressions of (q, v, w, p)."""
    lay = StateLayout(s.n_elements)
    P = Params(p)
    n = s.n_elements
    g = P.gravity_m_s2
    eps = P.speed_eps_m_s
    ea = P.cable_area_m2 * P.cable_modulus_pa
    l_u = P.tower_radius_m - P.attach_radius_m  # eq. 3.6
    l_e = l_u / n  # eq. 3.7
    m_e = P.cable_density_kg_m3 * P.cable_area_m2 * l_e  # eq. 3.12
    damping, damping_per_tension = cables.damping_terms(
        s.cable_damping_law,
        n,
        P.cable_damping_ratio,
        P.cable_area_m2,
        P.cable_modulus_pa,
        P.cable_density_kg_m3,
        g,
    )
    k_drag = 0.5 * P.air_density_kg_m3 * P.cable_cd * P.cable_drag_diameter_m * l_e  # eq. 3.15
    k_eff = (P.k_eff_t1_n_per_m, P.k_eff_t2_n_per_m, P.k_eff_t3_n_per_m)
    gvec = ca.vertcat(0, 0, -g)

    r_cm, euler = q[lay.cm], q[lay.euler]
    v_cm, omega = v[lay.cm], v[lay.euler]
    rot = kinematics.rotation_matrix(euler[0], euler[1], euler[2])
    attach_body = [ca.vertcat(P.attach_radius_m * ca.cos(a), P.attach_radius_m * ca.sin(a), 0) for a in ANGLES]

    deflection_fn = towers.build_deflection_function(s.tower_top_model)
    point = ca.SX.sym("pt", 3)
    dargs = [ca.SX.sym(nm) for nm in ("angle", "rad_t", "z_top", "k", "ea", "l_e")]
    d_expr = deflection_fn(point, *dargs)
    deflection_grad_fn = ca.Function("tower_deflection_grad", [point, *dargs], [ca.jacobian(d_expr, point)])

    node_force = [None] * lay.n_nodes
    platform_force = ca.SX.zeros(3)
    moment_body = ca.SX.zeros(3)
    tensions, deflections, tops, attach_inertial, top_forces = [], [], [], [], []
    strain_energy = 0
    gravity_energy = 0
    kinetic = 0

    for c, angle in enumerate(ANGLES):
        r_att = r_cm + ca.mtimes(rot, attach_body[c])
        v_att = v_cm + ca.mtimes(rot, ca.cross(omega, attach_body[c]))
        attach_inertial.append(r_att)
        pos = [None] + [q[lay.node(c, k)] for k in range(1, n)] + [r_att]
        vel = [None] + [v[lay.node(c, k)] for k in range(1, n)] + [v_att]
        # tower top from the first free point (section 4.3.4)
        targs = (angle, P.tower_radius_m, P.tower_top_z_m, k_eff[c], ea, l_e)
        delta = deflection_fn(pos[1], *targs)
        delta_rate = ca.mtimes(deflection_grad_fn(pos[1], *targs), vel[1])
        radial = ca.vertcat(ca.cos(angle), ca.sin(angle), 0)
        pos[0] = ca.vertcat(
            (P.tower_radius_m - delta) * ca.cos(angle), (P.tower_radius_m - delta) * ca.sin(angle), P.tower_top_z_m
        )
        vel[0] = -delta_rate * radial
        deflections.append(delta)
        tops.append(pos[0])
        strain_energy += 0.5 * k_eff[c] * delta**2

        # point loads accumulated per chain point 0..n (0 = tower top, absorbed by the tower)
        loads = [ca.SX.zeros(3) for _ in range(n + 1)]
        for i in range(1, n + 1):
            el = cables.element(
                pos[i - 1],
                pos[i],
                vel[i - 1],
                vel[i],
                w,
                ea=ea,
                l_e=l_e,
                damping=damping,
                damping_per_tension=damping_per_tension,
                k_drag=k_drag,
                drag_law=s.cable_drag_law,
                eps=eps,
            )
            tensions.append(el.tension)
            strain_energy += cables.element_strain_energy(el.length, ea, l_e)
            pull = el.axial_force * el.unit
            share = 0.5 * (el.drag + m_e * gvec)  # eq. 3.18: half to each end
            loads[i - 1] += pull + share
            loads[i] += -pull + share
        # the force the chain puts on its tower top: the first element's pull plus the half element lumped there
        top_forces.append(ca.norm_2(loads[0]))
        for k in range(1, n):
            node_force[c * (n - 1) + (k - 1)] = loads[k]
            gravity_energy += m_e * g * pos[k][2]
            kinetic += 0.5 * m_e * ca.dot(vel[k], vel[k])
        # the attachment point carries half of the last element (mass and loads)
        platform_force += loads[n]
        moment_body += ca.cross(attach_body[c], ca.mtimes(rot.T, loads[n]))
        gravity_energy += 0.5 * m_e * g * r_att[2]

    # platform: weight, truss and Gregorian drag through the centre of mass (no moment)
    m_total = P.platform_mass_kg + 1.5 * m_e
    u_p = w - v_cm
    z_body = rot[:, 2]
    platform_force += P.platform_mass_kg * gvec
    platform_force += aero.platform_drag(u_p, z_body, P.air_density_kg_m3, P.cda_side_m2, P.cda_top_m2, eps)
    if s.gregorian:
        platform_force += aero.gregorian_drag(
            u_p, P.air_density_kg_m3, P.kinematic_viscosity_m2_s, P.gregorian_diameter_m, eps
        )
    inertia = platform.body_inertia(P.ixx_kg_m2, P.iyy_kg_m2, P.izz_kg_m2, attach_body, 0.5 * m_e)
    gravity_energy += P.platform_mass_kg * g * r_cm[2]
    kinetic += 0.5 * m_total * ca.dot(v_cm, v_cm) + 0.5 * ca.dot(omega, ca.mtimes(inertia, omega))

    # settle-only damping, proportional to mass: zero at rest, so it cannot move an equilibrium
    alpha = P.extra_damping_per_s
    for c in range(3):
        for k in range(1, n):
            idx = c * (n - 1) + (k - 1)
            node_force[idx] = node_force[idx] - alpha * m_e * v[lay.node(c, k)]
    platform_force_damped = platform_force - alpha * m_total * v_cm
    moment_damped = moment_body - alpha * ca.mtimes(inertia, omega)

    node_f = ca.vertcat(*node_force) if node_force else ca.SX.zeros(0)
    acc_nodes = node_f / m_e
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
        deflections=ca.vertcat(*deflections),
        tops=ca.vertcat(*tops),
        attach=ca.vertcat(*attach_inertial),
        tilt=kinematics.tilt_angle(euler[0], euler[1]),
        kinetic=kinetic,
        potential=gravity_energy + strain_energy,
        weight=P.platform_mass_kg * g,
        attach_radius=P.attach_radius_m,
        node_mass=m_e,
        platform_mass=m_total,
        inertia=inertia,
    )


@functools.lru_cache(maxsize=32)
def build_system(structure: Structure) -> System:
    """Build (once per structure) the CasADi Functions of the Arecibo model."""
    lay = StateLayout(structure.n_elements)
    q = ca.SX.sym("q", lay.nq)
    v = ca.SX.sym("v", lay.nq)
    w = ca.SX.sym("w", 3)
    p = symbol()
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

    outputs = ca.Function(
        "outputs",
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
        ],
    )
    energy = ca.Function("energy", [x, p], [ex["kinetic"], ex["potential"]], ["x", "p"], ["kinetic", "potential"])
    # mass matrix of the velocity equations (the masses and the inertia do not depend on the state)
    mass = ca.diagcat(ex["node_mass"] * ca.SX.eye(3 * lay.n_nodes), ex["platform_mass"] * ca.SX.eye(3), ex["inertia"])
    mass_matrix = ca.Function("mass_matrix", [p], [mass], ["p"], ["M"])
    return System(structure, lay, forces, rhs, static_residual, outputs, energy, mass_matrix)


def system_for(config: AreciboConfig) -> System:
    """The (cached) built system for ``config``'s structure."""
    return build_system(structure_of(config))
