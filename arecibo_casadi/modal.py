"""Linearised modal analysis at an equilibrium (the thesis never looked at the modes).

The Jacobian ``A = d xdot / d x`` of the CasADi right-hand side at a static
equilibrium is exact. At rest (v = 0) it has the block form

    A = [[0,    G ],      G = d qdot / d v = blockdiag(I, T_w(phi, theta))
         [A_vq, A_vv]]

because ``qdot = [v_translation; T_w omega]`` and every velocity-dependent
force vanishes at rest to first order except damping. We change the rotation
coordinates to small body-axis rotations ``y`` with ``dq = G dy`` (so
``dy/dt = dv``): then, with the mass matrix M of the velocity equations
(:attr:`~arecibo_casadi.model.assemble.System.mass_matrix`),

    M y'' + C y' + K y = 0,   K = -M A_vq G,   C = -M A_vv,

the usual second-order form. At the zero-wind state G = I. K is symmetric when
the forces derive from a potential (the exact tower-top balance and no wind);
the thesis's closed-form tower top and the wind make it non-symmetric, so the
eigen-problem is solved with a general solver and the asymmetry is reported.

Modes are the eigenvalues of the first-order matrix (equal to those of A). The
mode shape is the position part of the eigenvector, normalised to unit modal
mass. Each mode is labelled by where its kinetic energy sits (platform
translation x/y/z, rotation about body x/y/z, each cable in its vertical plane
or across it) and where its strain energy sits (tower-top springs, cable
stretching, the rest being the geometric stiffness of tension and gravity).
"""

from __future__ import annotations

import functools
import math
import sys
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd
import scipy.linalg

from arecibo_casadi.config.fields import AreciboConfig
from arecibo_casadi.equilibrium import Equilibrium, equilibrium_parameters, solve_equilibrium
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.infra.provenance import provenance
from arecibo_casadi.model import kinematics
from arecibo_casadi.model.assemble import Structure, build_system, structure_of
from arecibo_casadi.model.geometry import TOWER_ANGLES_RAD, derive
from arecibo_casadi.model.parameters import symbol
from arecibo_casadi.model.state import StateLayout
from arecibo_casadi.model.wind import CALM, SteadyWind

#: relative frequency gap below which two modes count as one degenerate (symmetric) pair
DEGENERACY_RTOL = 1e-6

PLATFORM_DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def element_axial_stiffness(config: AreciboConfig) -> np.ndarray:
    """EA / l_e of one element of each chain, N/m (thermal strain included)."""
    thermal = derive(config).thermal_factor
    return np.array(
        [
            ch.area_m2 * config.cables.youngs_modulus_pa * config.n_elements / (ch.unstretched_length_m * thermal)
            for ch in derive(config).chains
        ]
    )


@functools.lru_cache(maxsize=32)
def linearisation_function(structure: Structure) -> ca.Function:
    """CasADi Function (x, w, p) -> (A, dDelta/dq, dT/dq, T_w), built once per structure.

    ``A`` is the state Jacobian of the right-hand side; the other two outputs are
    the Jacobians of the tower-top deflections and of the element tensions with
    respect to q, used to split each mode's strain energy by part.
    """
    system = build_system(structure)
    lay = system.layout
    x = ca.SX.sym("x", lay.nx)
    w = ca.SX.sym("w", 3)
    p = symbol(structure.parameter_layout)
    xdot = system.rhs(x, w, p)
    out = system.outputs(x, w, p)
    q = x[: lay.nq]
    euler = x[lay.euler]
    return ca.Function(
        "linearisation",
        [x, w, p],
        [
            ca.jacobian(xdot, x),
            ca.jacobian(out[0], q),
            ca.jacobian(out[2], q),
            kinematics.euler_rate_matrix(euler[0], euler[1]),
        ],
        ["x", "w", "p"],
        ["A", "d_deflection_dq", "d_tension_dq", "euler_rate_matrix"],
    )


@functools.lru_cache(maxsize=16)
def feed_jacobian_function(structure: Structure) -> ca.Function:
    """CasADi Function (x, w, p) -> (d feed / dq (3, nq), d focus error / dq (1, nq), d attachment points / dq
    (3 chains, nq)), built once per structure: how each mode moves the feed (docs/model.md N40)."""
    system = build_system(structure)
    lay = system.layout
    x = ca.SX.sym("x", lay.nx)
    w = ca.SX.sym("w", 3)
    p = symbol(structure.parameter_layout)
    out = system.outputs(x=x, w=w, p=p)
    q = x[: lay.nq]
    return ca.Function(
        "feed_jacobian",
        [x, w, p],
        [ca.jacobian(out[name], q) for name in ("feed_position", "focus_error", "attach_points")],
        ["x", "w", "p"],
        ["d_feed_dq", "d_focus_dq", "d_attach_dq"],
    )


def feed_columns(structure: Structure, state, wind_vector, p, shapes: np.ndarray, g: np.ndarray) -> dict:
    """Per mode: the feed's motion per unit of the platform's largest attachment-point motion
    (``feed_per_platform``: a rigid translation gives 1, a yaw about the feed 0) and the share of the feed's
    motion along the beam (``feed_focus_share``, |d focus| / |d feed|, NaN where the feed does not move): which
    modes defocus, which mis-point."""
    d_feed, d_focus, d_attach = (np.asarray(m) for m in feed_jacobian_function(structure)(state, wind_vector, p))
    per_platform, focus_share = [], []
    for k in range(shapes.shape[1]):
        dq = g @ shapes[:, k]
        feed = float(np.linalg.norm(d_feed @ dq))
        corner = float(np.max(np.linalg.norm((d_attach @ dq).reshape(-1, 3), axis=1)))
        per_platform.append(feed / corner if corner > 0 else math.inf)
        moving = feed > 1e-9 * max(corner, 1e-300)
        focus_share.append(abs((d_focus @ dq).item()) / feed if moving else math.nan)
    return {"feed_per_platform": per_platform, "feed_focus_share": focus_share}


@dataclass(frozen=True)
class ModalAnalysis:
    """Modes of the linearisation at one equilibrium (SI units, modes sorted by natural frequency).

    ``shapes[:, k]`` is mode k in the coordinates y (node and centre-of-mass
    displacements in m, small body-axis rotations in rad), with unit modal
    mass (kg m^2 for the rotations); ``table`` has one row per mode.
    """

    config: AreciboConfig
    wind: SteadyWind
    equilibrium: Equilibrium
    damped: bool
    eigenvalues: np.ndarray  #: (n_modes,) complex, 1/s, one per conjugate pair (Im >= 0)
    all_eigenvalues: np.ndarray  #: (2 nq,) every eigenvalue of the first-order matrix
    shapes: np.ndarray  #: (nq, n_modes) complex
    mass: np.ndarray  #: M (nq, nq)
    damping: np.ndarray  #: C (nq, nq)
    stiffness: np.ndarray  #: K (nq, nq)
    jacobian: np.ndarray  #: A = d xdot / d x from CasADi (nx, nx)
    coordinate_map: np.ndarray  #: G: dq = G dy (nq, nq)
    table: pd.DataFrame
    solve_time_s: float
    extras: dict = field(default_factory=dict)

    @property
    def layout(self) -> StateLayout:
        return structure_of(self.config).state_layout

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.table["frequency_hz"].to_numpy()

    @property
    def stiffness_asymmetry(self) -> float:
        """||K - K^T||_F / ||K||_F: zero for conservative forces."""
        k = self.stiffness
        return float(np.linalg.norm(k - k.T) / np.linalg.norm(k))

    @property
    def max_eigenvalue_magnitude(self) -> float:
        """Largest |lambda| of the Jacobian, 1/s (sets explicit integrators' step limits)."""
        return float(np.max(np.abs(self.all_eigenvalues)))

    @property
    def stiffness_ratio(self) -> float:
        """Largest over smallest |lambda| of the Jacobian."""
        mags = np.abs(self.all_eigenvalues)
        return float(mags.max() / mags[mags > 0].min())

    def platform_mode(self, name: str) -> int:
        """Index of the lowest mode whose label starts with platform DOF ``name`` (surge, sway, ...)."""
        if name not in PLATFORM_DOFS:
            raise ConfigError("mode name", name, "one of " + ", ".join(PLATFORM_DOFS))
        for k, label in enumerate(self.table["label"]):
            if label.split("+")[0] == name:
                return k
        raise KeyError(f"no mode labelled {name!r}")

    def perturbed_state(self, mode: int, amplitude_m: float) -> np.ndarray:
        """Equilibrium state displaced along the real part of ``mode``, at rest.

        Scaled so that the largest node or centre-of-mass displacement is ``amplitude_m``.
        """
        lay = self.layout
        phi = np.real(self.shapes[:, mode])
        dq = self.coordinate_map @ phi
        translations = dq[: lay.euler.start]
        dq = dq * (amplitude_m / np.max(np.abs(translations)))
        x = self.equilibrium.state.copy()
        x[: lay.nq] += dq
        return x

    def plot(self, modes=0, amplitude_m: float = 8.0):
        """Plan and elevation of mode(s) ``modes`` (0-based, an int or a list) as a matplotlib Figure, with a legend;
        the largest motion is scaled to ``amplitude_m`` (m), as each title states."""
        from arecibo_casadi.report.plotting import mode_shape_figure

        return mode_shape_figure(self, self._mode_indices(modes), amplitude_m)

    def _mode_indices(self, modes) -> list[int]:
        """``modes`` as a list of valid 0-based indices, or ConfigError naming the argument and the valid range."""
        n = len(self.table)
        chosen = [modes] if isinstance(modes, (int, np.integer)) and not isinstance(modes, bool) else modes
        try:
            chosen = [chosen] if isinstance(chosen, str) else list(chosen)
        except TypeError:
            chosen = [chosen]
        if not chosen:
            raise ConfigError("modes", modes, f"at least one mode index in [0, {n - 1}]")
        for k in chosen:
            if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n:
                raise ConfigError(
                    "modes", k, f"a 0-based mode index in [0, {n - 1}] (an int or a list; labels are in .table)"
                )
        return [int(k) for k in chosen]

    def summary(self, n_modes: int | None = None) -> dict:
        """JSON-ready: configuration, matrix facts and the lowest ``n_modes`` modes."""
        rows = self.table if n_modes is None else self.table.head(n_modes)
        return {
            "preset": self.config.name,
            "n_elements": self.config.n_elements,
            "wind_speed_m_s": self.wind.speed_m_s,
            "wind_direction_deg": self.wind.direction_deg,
            "damped": self.damped,
            "n_modes_total": int(len(self.table)),
            "max_eigenvalue_magnitude_per_s": self.max_eigenvalue_magnitude,
            "stiffness_ratio": self.stiffness_ratio,
            "stiffness_asymmetry": self.stiffness_asymmetry,
            "solve_time_s": self.solve_time_s,
            "modes": rows.to_dict(orient="records"),
            "warnings": self.equilibrium.warnings,
            "provenance": provenance(self.config, damped=self.damped),
        }


def _second_order_matrices(a: np.ndarray, mass: np.ndarray, nq: int):
    g = a[:nq, nq:]
    a_vq, a_vv = a[nq:, :nq], a[nq:, nq:]
    return g, -mass @ a_vq @ g, -mass @ a_vv


def _mass_normalise(phi: np.ndarray, mass: np.ndarray) -> np.ndarray:
    norm = np.sqrt(np.real(np.conj(phi) @ mass @ phi))
    phi = phi / norm
    k = int(np.argmax(np.abs(phi) * np.sqrt(np.diag(mass))))
    return phi * (np.abs(phi[k]) / phi[k])  # largest (mass-weighted) entry real and positive


def _x_share(phi, mass, cm, eu) -> float:
    """Kinetic energy in centre-of-mass x motion and rotation about body y (the x-type platform DOFs)."""
    return float(mass[cm, cm] * abs(phi[cm]) ** 2 + mass[eu + 1, eu + 1] * abs(phi[eu + 1]) ** 2)


def _align_degenerate(shapes: np.ndarray, freqs: np.ndarray, mass: np.ndarray, layout: StateLayout) -> np.ndarray:
    """Within each degenerate pair, rotate the basis so that one member has no motion in the pair's
    dominant coordinate: surge/sway and roll/pitch come out as x- and y-motions, not a random mix."""
    shapes = shapes.copy()
    cm, eu = layout.cm.start, layout.euler.start
    w = np.sqrt(np.diag(mass))
    k = 0
    while k < len(freqs) - 1:
        if abs(freqs[k + 1] - freqs[k]) > DEGENERACY_RTOL * max(freqs[k], 1e-300):
            k += 1
            continue
        p1, p2 = shapes[:, k], shapes[:, k + 1]
        p2 = p2 - (np.conj(p1) @ mass @ p2) * p1  # M-orthogonal basis of the pair
        p2 = p2 / np.sqrt(np.real(np.conj(p2) @ mass @ p2))
        j = int(np.argmax((np.abs(p1) ** 2 + np.abs(p2) ** 2) * w**2))
        a1, a2 = p1[j], p2[j]
        big = np.conj(a1) * p1 + np.conj(a2) * p2  # carries the dominant coordinate
        small = a2 * p1 - a1 * p2  # zero there
        big, small = _mass_normalise(big, mass), _mass_normalise(small, mass)
        # x-type member first (surge before sway, pitch before roll)
        if _x_share(small, mass, cm, eu) > _x_share(big, mass, cm, eu):
            big, small = small, big
        shapes[:, k], shapes[:, k + 1] = big, small
        k += 2
    return shapes


def _energy_table(
    shapes, eigvals, mass, stiffness, g, d_defl, d_tens, k_eff, ea_over_le, layout, chain_towers
) -> pd.DataFrame:
    """Per-mode kinetic shares by part and strain shares by kind, plus labels.

    ``ea_over_le`` holds EA / l_e of every element (chain by chain); ``chain_towers`` the tower of each chain.
    """
    lay = layout
    nn = lay.n_nodes
    cm, eu = lay.cm.start, lay.euler.start
    rows = []
    for k in range(shapes.shape[1]):
        phi = shapes[:, k]
        lam = eigvals[k]
        ke_total = np.real(np.conj(phi) @ mass @ phi)
        dof = {}
        for i, name in enumerate(("surge", "sway", "heave")):
            dof[name] = mass[cm + i, cm + i] * abs(phi[cm + i]) ** 2 / ke_total
        for i, name in enumerate(("roll", "pitch", "yaw")):
            dof[name] = mass[eu + i, eu + i] * abs(phi[eu + i]) ** 2 / ke_total
        cable_ke, lateral_ke = [0.0, 0.0, 0.0], 0.0
        for c, tower in enumerate(chain_towers):
            angle = TOWER_ANGLES_RAD[tower]
            lo, hi = 3 * c * lay.nodes_per_cable, 3 * (c + 1) * lay.nodes_per_cable
            block = phi[lo:hi].reshape(-1, 3)
            m_node = mass[lo, lo] if nn else 0.0
            cable_ke[tower] += m_node * float(np.sum(np.abs(block) ** 2)) / ke_total
            across = np.array([-math.sin(angle), math.cos(angle), 0.0])
            lateral_ke += m_node * float(np.sum(np.abs(block @ across) ** 2)) / ke_total
        dq = g @ phi
        pe_total = np.real(np.conj(phi) @ stiffness @ phi)
        pe_towers = float(np.sum(k_eff * np.abs(d_defl @ dq) ** 2)) / pe_total
        pe_axial = float(np.sum(np.abs(d_tens @ dq) ** 2 / ea_over_le)) / pe_total
        omega_n = abs(lam)
        rows.append(
            dict(
                frequency_hz=omega_n / (2 * math.pi),
                damped_frequency_hz=abs(lam.imag) / (2 * math.pi),
                period_s=(2 * math.pi / abs(lam.imag)) if lam.imag != 0 else math.inf,
                damping_ratio=-lam.real / omega_n if omega_n > 0 else 0.0,
                eigenvalue_real_per_s=lam.real,
                eigenvalue_imag_per_s=lam.imag,
                ke_platform_translation=dof["surge"] + dof["sway"] + dof["heave"],
                ke_platform_rotation=dof["roll"] + dof["pitch"] + dof["yaw"],
                **{f"ke_{n}": v for n, v in dof.items()},
                ke_cable_t1=cable_ke[0],
                ke_cable_t2=cable_ke[1],
                ke_cable_t3=cable_ke[2],
                ke_cables=sum(cable_ke),
                ke_cables_lateral=lateral_ke,
                pe_towers=pe_towers,
                pe_cables_axial=pe_axial,
                pe_geometric_and_gravity=1.0 - pe_towers - pe_axial,
            )
        )
    table = pd.DataFrame(rows)
    table.insert(0, "label", [_label(r) for r in rows])
    table.insert(0, "mode", np.arange(1, len(rows) + 1))
    return table


def _label(r: dict) -> str:
    """Short name from the energy shares: the platform DOF(s), or which cables move and how."""
    platform = r["ke_platform_translation"] + r["ke_platform_rotation"]
    if platform >= 0.5:
        ranked = sorted(PLATFORM_DOFS, key=lambda n: -r[f"ke_{n}"])
        label = ranked[0]
        if r[f"ke_{ranked[1]}"] > 0.25 * platform:
            label += "+" + ranked[1]
    else:
        cables = [r[f"ke_cable_t{c}"] for c in (1, 2, 3)]
        total = sum(cables)
        moving = [f"T{c + 1}" for c in range(3) if cables[c] > 0.2 * total]
        which = "all" if len(moving) == 3 else "+".join(moving)
        kind = "lateral" if r["ke_cables_lateral"] > 0.5 * total else "in-plane"
        label = f"cable {kind} ({which})"
    if r["pe_towers"] >= 0.5:
        label = "tower-top " + label
    return label


def _modes(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray, lay):
    """(every eigenvalue of the first-order system, one per mode by |lambda|, the mass-normalised shapes, how many
    roots are real): one eigenvalue per conjugate pair; real (overdamped) roots are kept and counted."""
    nq = mass.shape[0]
    m_inv_k = np.linalg.solve(mass, stiffness)
    m_inv_c = np.linalg.solve(mass, damping)
    first_order = np.block([[np.zeros((nq, nq)), np.eye(nq)], [-m_inv_k, -m_inv_c]])
    lam, vec = scipy.linalg.eig(first_order)
    tol = 1e-9 * np.max(np.abs(lam))
    keep = lam.imag > tol
    real_roots = np.abs(lam.imag) <= tol
    eig = np.concatenate([lam[keep], lam[real_roots]])
    phis = np.concatenate([vec[:nq, keep], vec[:nq, real_roots]], axis=1)
    order = np.argsort(np.abs(eig), kind="stable")
    eig, phis = eig[order], phis[:, order]
    shapes = np.column_stack([_mass_normalise(phis[:, k], mass) for k in range(phis.shape[1])])
    return lam, eig, _align_degenerate(shapes, np.abs(eig), mass, lay), int(np.sum(real_roots))


def modal_analysis(
    config: AreciboConfig,
    wind: SteadyWind = CALM,
    *,
    equilibrium: Equilibrium | None = None,
    damped: bool = True,
    progress: bool = False,
) -> ModalAnalysis:
    """Modes of ``config`` linearised at its equilibrium under the steady ``wind``.

    ``equilibrium`` skips the solve when given (it must belong to ``config`` and
    ``wind``). With ``damped=False`` the damping matrix is dropped (cable
    damping and aerodynamic damping), leaving the undamped modes of M and K.
    ``progress`` prints each stage and its elapsed time on stderr (for long runs).
    """
    from arecibo_casadi.equilibrium import check_inputs

    check_inputs(config, wind)
    t0 = time.perf_counter()

    def stage(name: str) -> None:
        if progress:
            print(f"modal: {name} (at {time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)

    stage("equilibrium and graph")
    if equilibrium is None:
        equilibrium = solve_equilibrium(config, wind)
    structure = structure_of(config)
    system = build_system(structure)
    lay = system.layout
    nq = lay.nq
    p = equilibrium_parameters(equilibrium)
    stage("linearisation")
    lin = linearisation_function(structure)
    a, d_defl, d_tens, _ = (np.asarray(m) for m in lin(equilibrium.state, wind.vector(), p))
    mass = np.asarray(system.mass_matrix(p))
    g, stiffness, damping = _second_order_matrices(a, mass, nq)
    if not damped:
        damping = np.zeros_like(damping)
    if not (np.all(np.isfinite(stiffness)) and np.all(np.isfinite(damping))):
        raise ConfigError("equilibrium", "non-finite Jacobian", "an equilibrium with finite forces and derivatives")

    stage(f"eigen-solve of {2 * nq} states")
    lam, eig, shapes, n_real = _modes(mass, stiffness, damping, lay)

    stage("energy shares and labels")
    ea_over_le = np.repeat(element_axial_stiffness(config), config.n_elements)
    k_eff = equilibrium.k_eff_per_tower_n_per_m
    table = _energy_table(
        shapes, eig, mass, stiffness, g, d_defl, d_tens, k_eff, ea_over_le, lay, structure.chain_towers
    )
    for name, values in feed_columns(structure, equilibrium.state, wind.vector(), p, shapes, g).items():
        table[name] = values
    return ModalAnalysis(
        config=config,
        wind=wind,
        equilibrium=equilibrium,
        damped=damped,
        eigenvalues=eig,
        all_eigenvalues=lam,
        shapes=shapes,
        mass=mass,
        damping=damping,
        stiffness=stiffness,
        jacobian=a,
        coordinate_map=g,
        table=table,
        solve_time_s=time.perf_counter() - t0,
        extras={"n_real_eigenvalues": n_real},
    )


__all__ = ["ModalAnalysis", "modal_analysis", "linearisation_function", "PLATFORM_DOFS"]
