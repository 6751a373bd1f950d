"""Peers study (issue 16): the lumped-mass model against MoorPy's elastic catenary and MoorDyn's lumped masses.

    arecibo study peers --out docs/results   # regenerate the committed report (needs the validation extra)
    arecibo study peers --quick --out /tmp/peers

With rigid tower tops and no wind MoorPy expresses the rest of the system (:mod:`arecibo_casadi.peers.moorpy`), and
MoorDyn the same discrete system element for element (:mod:`arecibo_casadi.peers.moordyn`). Computing
(:func:`compute`) is kept apart from presenting (:func:`present`); every comparison states its criterion.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from arecibo_casadi.config.presets import get_preset
from arecibo_casadi.equilibrium import solve_equilibrium
from arecibo_casadi.errors import ConfigError
from arecibo_casadi.modal import modal_analysis
from arecibo_casadi.model.geometry import derive
from arecibo_casadi.report.tables import markdown_table
from arecibo_casadi.studies import Steps, single_study_arguments, study_command

#: (label, preset, changes): every preset with rigid tower tops, and the as-built network without tiedowns
CASES = (
    ("original", "original", {}),
    ("upgraded", "upgraded", {}),
    ("plasma_rope", "plasma_rope", {}),
    ("as built (no tiedowns)", "upgraded_as_built", {"network.tiedowns": "none"}),
)
RIGID = {"towers.k_eff_n_per_m": math.inf}
ELEMENTS = (5, 10, 20, 40, 80, 160)
STIFFNESS_ELEMENTS = 40
#: criteria: the observed order within this of 2, the extrapolated difference below this share of the value
ORDER_TOLERANCE = 0.05
EXTRAPOLATED_REL = 1e-7
STIFFNESS_REL = 1e-3


#: MoorDyn: (label, preset, changes, element counts, quick element counts); air off, as MoorDyn's fluid is
MOORDYN_CASES = (
    ("original", "original", {}, (5, 10, 20, 40), (5,)),
    ("as built (no tiedowns)", "upgraded_as_built", {"network.tiedowns": "none"}, (5, 10), ()),
)
NO_AIR = {"aero.air_density_kg_m3": 0.0}
#: the six platform modes compared, each the lowest mode labelled by its degree of freedom
PLATFORM_DOFS = ("heave", "pitch", "roll", "yaw", "surge", "sway")
QUICK_DOFS = ("heave", "yaw", "surge")
#: free decay: amplitude (m, the largest translation), length in periods of the mode, samples per period
DECAY_AMPLITUDE_M = 1e-3
DECAY_PERIODS = 20
SAMPLES_PER_PERIOD = 50
#: the static check: how long MoorDyn is left at our equilibrium, s
STATIC_RUN_S = 10.0
#: the break: which chain is detached at what time, run length, output step, our rupture times
BREAK_CASE = ("as built (no tiedowns)", "upgraded_as_built", {"network.tiedowns": "none"})
BREAK = (2, "aux", 1.0)  # tower index, kind, time (s): T3's side-b auxiliary, the first T3 auxiliary a break takes
BREAK_RUN_S, BREAK_STEP_S = 10.0, 0.02
RUPTURE_TIMES_S = (1e-3, 2.5e-4)
#: criteria (justified in the report)
STATIC_TOL_M = 1e-8
FREQUENCY_REL = 1e-5
DAMPING_REL, DAMPING_ABS = 0.01, 1e-9
BREAK_REL = 0.01


@dataclass
class PeerResults:
    convergence: pd.DataFrame
    extrapolated: pd.DataFrame
    stiffness: pd.DataFrame
    frequencies: pd.DataFrame
    moordyn_static: pd.DataFrame | None = None
    moordyn_modes: pd.DataFrame | None = None
    moordyn_break: pd.DataFrame | None = None
    timings: dict = field(default_factory=dict)


def compute_moordyn(quick: bool = False) -> dict:
    """The MoorDyn comparisons: static (does MoorDyn stay at our equilibrium?), the six platform modes in free decay
    (frequency and damping ratio fitted to MoorDyn's run, started on our linear mode), and a sudden cable loss."""
    with Steps("peers: MoorDyn", unit="run") as steps:
        return _compute_moordyn(quick, steps)


def _moordyn_decay(label: str, cfg, n: int, modal, dof: str, steps) -> dict:
    """One platform mode's free decay in MoorDyn, started on our linear mode: its frequency and damping fitted."""
    from arecibo_casadi.peers.moordyn import fit_damped_mode, mode_state, run_moordyn

    k = _platform_mode(modal, dof)
    f_ours = float(modal.table.frequency_hz[k])
    zeta_ours = float(modal.table.damping_ratio[k])
    duration = DECAY_PERIODS / f_ours
    run = run_moordyn(cfg, mode_state(modal, k, DECAY_AMPLITUDE_M), duration, 1.0 / (f_ours * SAMPLES_PER_PERIOD))
    i = PLATFORM_DOFS_INDEX[dof]
    signal = (run["body_position_m"] if i < 3 else run["body_angles_rad"])[:, i % 3]
    f_md, zeta_md, residual = fit_damped_mode(run["times_s"], signal, f_ours)
    steps.done(f"{label}, {n} elements: {dof} decay")
    return {
        "case": label,
        "n_elements": n,
        "mode": dof,
        "label": modal.table.label[k],
        "ours_frequency_hz": f_ours,
        "moordyn_frequency_hz": f_md,
        "frequency_difference_rel": abs(f_md / f_ours - 1.0),
        "ours_damping_ratio": zeta_ours,
        "moordyn_damping_ratio": zeta_md,
        "damping_difference": abs(zeta_md - zeta_ours),
        "fit_residual_rel": residual,
        "moordyn_wall_s": run["wall_time_s"],
    }


def _moordyn_break(quick: bool) -> list[dict]:
    """A sudden cable loss in MoorDyn and in ours, at each rupture time."""
    from arecibo_casadi.peers.moordyn import run_moordyn
    from arecibo_casadi.simulate.failure import CableBreak, cable_slots, simulate_failure

    breaks = []
    label, preset, changes = BREAK_CASE
    cfg = _config(preset, {**changes, **NO_AIR})
    eq = solve_equilibrium(cfg)
    tower, kind, t_break = BREAK
    chain = next(s.chain for s in cable_slots(cfg) if s.tower == tower and s.kind == kind)
    peer = run_moordyn(cfg, eq.state, BREAK_RUN_S, BREAK_STEP_S, breaks=((t_break, chain),))
    peer_cm = peer["body_position_m"]
    for rupture in RUPTURE_TIMES_S[:1] if quick else RUPTURE_TIMES_S:
        ours = simulate_failure(
            cfg,
            duration_s=BREAK_RUN_S,
            breaks=[CableBreak(tower, kind, 1, t_break)],
            output_step_s=BREAK_STEP_S,
            rupture_s=rupture,
            rtol=1e-9,
            atol=1e-10,
        )
        cm = ours.frame[["cm_x_m", "cm_y_m", "cm_z_m"]].to_numpy()
        excursion = np.max(np.abs(cm - cm[0]), axis=0)
        diff = np.max(np.abs(cm - peer_cm), axis=0)
        breaks.append(
            {
                "case": label,
                "break": f"T{tower + 1}:{kind}:1@{t_break:g} (chain {derive(cfg).chains[chain].name})",
                "our_rupture_s": rupture,
                "drop_ours_m": float(cm[0, 2] - cm[:, 2].min()),
                "drop_moordyn_m": float(peer_cm[0, 2] - peer_cm[:, 2].min()),
                "largest_excursion_m": float(excursion.max()),
                "max_cm_difference_x_m": diff[0],
                "max_cm_difference_y_m": diff[1],
                "max_cm_difference_z_m": diff[2],
                "max_difference_rel": float(diff.max() / excursion.max()),
                "moordyn_wall_s": peer["wall_time_s"],
            }
        )
    return breaks


def _compute_moordyn(quick: bool, steps) -> dict:
    from arecibo_casadi.peers.moordyn import run_moordyn

    static, modes = [], []
    for label, preset, changes, elements, quick_elements in MOORDYN_CASES:
        for n in quick_elements if quick else elements:
            steps.done(f"{label}, {n} elements")
            cfg = _config(preset, {**changes, **NO_AIR}).replace(n_elements=n)
            eq = solve_equilibrium(cfg)
            run = run_moordyn(cfg, eq.state, STATIC_RUN_S, 0.1)
            static.append(
                {
                    "case": label,
                    "n_elements": n,
                    "run_s": STATIC_RUN_S,
                    "max_node_motion_m": run["max_node_motion_m"],
                    "max_cm_motion_m": float(np.max(np.abs(run["body_position_m"] - eq.cm_position_m))),
                    "max_rotation_rad": float(np.max(np.abs(run["body_angles_rad"]))),
                    "moordyn_wall_s": run["wall_time_s"],
                }
            )
            modal = modal_analysis(cfg, equilibrium=eq)
            for dof in QUICK_DOFS if quick else PLATFORM_DOFS:
                modes.append(_moordyn_decay(label, cfg, n, modal, dof, steps))
    breaks = _moordyn_break(quick)
    return {"static": pd.DataFrame(static), "modes": pd.DataFrame(modes), "break": pd.DataFrame(breaks)}


def _platform_mode(modal, dof: str) -> int:
    """The lowest mode labelled by ``dof``; where cable motion dominates every such mode (the as-built network's
    yaw couples with its auxiliaries' lateral modes), the mode of largest kinetic-energy share in ``dof``."""
    try:
        return modal.platform_mode(dof)
    except KeyError:
        return int(np.argmax(modal.table[f"ke_{dof}"].to_numpy()))


PLATFORM_DOFS_INDEX = {"surge": 0, "sway": 1, "heave": 2, "roll": 3, "pitch": 4, "yaw": 5}


def _config(preset, changes):
    return get_preset(preset).replace(**{**RIGID, **changes})


def compute(quick: bool = False) -> PeerResults:
    """The MoorPy comparisons: convergence to the catenary, the extrapolated difference, stiffness, frequencies."""
    t0 = time.perf_counter()
    elements = ELEMENTS[:3] if quick else ELEMENTS
    cases = CASES[:1] + CASES[3:] if quick else CASES
    with Steps("peers: MoorPy", total=len(cases) * (len(elements) + 1), unit="solve") as steps:
        return _compute(quick, t0, elements, cases, steps)


def _convergence_case(label: str, cfg, elements, steps) -> tuple[pd.DataFrame, dict]:
    """(rows per element count, the Richardson extrapolation) of one case against MoorPy."""
    from arecibo_casadi.peers.moorpy import moorpy_equilibrium, our_end_tensions

    rows = []
    reference = None
    for n in elements:
        eq = solve_equilibrium(cfg.replace(n_elements=n))
        peer = moorpy_equilibrium(cfg, n_segments=n, cm_guess_m=float(eq.cm_position_m[2]))
        steps.done(f"{label}, {n} elements")
        reference = reference or peer
        platform_end, top = our_end_tensions(eq)
        # MoorPy's nodes at the same unstretched positions: tower top first, like ours
        node_gap = 0.0
        for j in range(len(top)):
            ours = np.vstack([eq.node_positions_m[j], eq.attachment_points_m[j]])
            theirs = peer["nodes_m"][j][::-1][1:]
            node_gap = max(node_gap, float(np.max(np.linalg.norm(ours - theirs, axis=1))))
        rows.append(
            {
                "case": label,
                "n_elements": n,
                "cm_z_m": float(eq.cm_position_m[2]),
                "cm_z_minus_moorpy_m": float(eq.cm_position_m[2] - peer["cm_position_m"][2]),
                "tower_top_force_minus_moorpy_n": float(np.max(np.abs(top - peer["tension_tower_top_n"]))),
                "platform_end_force_minus_moorpy_n": float(
                    np.max(np.abs(platform_end - peer["tension_platform_end_n"]))
                ),
                "node_distance_to_moorpy_m": node_gap,
                "moorpy_translation_check": peer["translation_check"],
                "_top": top,
                "_moorpy_top": peer["tension_tower_top_n"],
                "_moorpy_cm": peer["cm_position_m"][2],
            }
        )
    frame = pd.DataFrame(rows)
    for col in ("cm_z_minus_moorpy_m", "tower_top_force_minus_moorpy_n", "node_distance_to_moorpy_m"):
        e = frame[col].abs().to_numpy()
        frame[col.replace("_minus_moorpy", "").replace("_to_moorpy", "") + "_order"] = np.concatenate(
            [[math.nan], np.log2(e[:-1] / e[1:])]
        )
    # Richardson: ours extrapolated to infinitely many elements from the two finest, at the observed order
    fine, finer = rows[-2], rows[-1]
    p = float(np.log2(abs(fine["cm_z_minus_moorpy_m"]) / abs(finer["cm_z_minus_moorpy_m"])))
    z_inf = finer["cm_z_m"] + (finer["cm_z_m"] - fine["cm_z_m"]) / (2**p - 1)
    t_inf = finer["_top"] + (finer["_top"] - fine["_top"]) / (2**p - 1)
    extrapolated = {
        "case": label,
        "from_elements": f"{fine['n_elements']}, {finer['n_elements']}",
        "observed_order": p,
        "cm_z_extrapolated_m": z_inf,
        "cm_z_moorpy_m": finer["_moorpy_cm"],
        "cm_z_difference_rel": abs(z_inf - finer["_moorpy_cm"]) / finer["_moorpy_cm"],
        "tower_top_force_difference_rel": float(np.max(np.abs(t_inf - finer["_moorpy_top"]) / finer["_moorpy_top"])),
    }
    return frame.drop(columns=["_top", "_moorpy_top", "_moorpy_cm"]), extrapolated


def _stiffness_case(label: str, cfg, quick: bool, steps) -> tuple[list, list, float]:
    """(stiffness rows, frequency rows, heave added mass as a share of the cable mass) of one case against MoorPy."""
    from arecibo_casadi.peers.moorpy import moorpy_equilibrium, platform_stiffness, rigid_body_frequencies_hz

    stiff, freq = [], []
    # stiffness and rigid-body frequencies at STIFFNESS_ELEMENTS
    n = STIFFNESS_ELEMENTS if not quick else 20
    cfg_n = cfg.replace(n_elements=n)
    eq = solve_equilibrium(cfg_n)
    modes = modal_analysis(cfg_n, equilibrium=eq, damped=False)
    ours_k = platform_stiffness(modes)
    steps.done(f"{label}: stiffness at {n} elements")
    peer = moorpy_equilibrium(cfg, n_segments=n, cm_guess_m=float(eq.cm_position_m[2]))
    theirs_k = peer["stiffness"]
    scale = np.max(np.abs(np.diag(theirs_k)))
    for i, dof in enumerate(("surge", "sway", "heave", "roll", "pitch", "yaw")):
        stiff.append(
            {
                "case": label,
                "dof": dof,
                "ours_diagonal": ours_k[i, i],
                "moorpy_diagonal": theirs_k[i, i],
                "difference_rel": abs(ours_k[i, i] / theirs_k[i, i] - 1.0),
            }
        )
    stiff.append(
        {
            "case": label,
            "dof": "whole matrix",
            "ours_diagonal": math.nan,
            "moorpy_diagonal": math.nan,
            "difference_rel": float(np.max(np.abs(ours_k - theirs_k)) / scale),
        }
    )
    massless_peer = rigid_body_frequencies_hz(theirs_k, cfg)
    massless_ours = rigid_body_frequencies_hz(ours_k, cfg)
    # the six platform modes, each the mode of largest energy share in its degree of freedom
    dofs = ("surge", "sway", "heave", "roll", "pitch", "yaw")
    picks = {int(modes.table[f"ke_{dof}"].idxmax()) for dof in dofs}
    with_cables = np.sort(modes.table.frequency_hz.to_numpy()[sorted(picks)])
    heave = int(modes.table["ke_heave"].idxmax())
    cable_mass = sum(cfg.cables.density_kg_m3 * ch.area_m2 * ch.unstretched_length_m for ch in derive(cfg).chains)
    k_heave = ours_k[2, 2]
    added = k_heave / (2 * math.pi * float(modes.table.frequency_hz[heave])) ** 2 - cfg.platform.mass_kg
    for k in range(6):
        freq.append(
            {
                "case": label,
                "mode": k + 1,
                "moorpy_massless_hz": massless_peer[k],
                "ours_massless_hz": massless_ours[k],
                "ours_with_cable_mass_hz": with_cables[k] if k < len(with_cables) else math.nan,
            }
        )
    return stiff, freq, added / cable_mass


def _compute(quick, t0, elements, cases, steps) -> PeerResults:
    conv, extra, stiff, freq = [], [], [], []
    for label, preset, changes in cases:
        cfg = _config(preset, changes)
        frame, extrapolated = _convergence_case(label, cfg, elements, steps)
        conv.append(frame)
        s_rows, f_rows, added_share = _stiffness_case(label, cfg, quick, steps)
        extrapolated["heave_added_mass_share_of_cable_mass"] = added_share
        extra.append(extrapolated)
        stiff += s_rows
        freq += f_rows
    t_moorpy = time.perf_counter() - t0
    md = compute_moordyn(quick=quick)
    return PeerResults(
        convergence=pd.concat(conv, ignore_index=True),
        extrapolated=pd.DataFrame(extra),
        stiffness=pd.DataFrame(stiff),
        frequencies=pd.DataFrame(freq),
        moordyn_static=md["static"],
        moordyn_modes=md["modes"],
        moordyn_break=md["break"],
        timings={"compute_s": time.perf_counter() - t0, "moorpy_s": t_moorpy},
    )


def present(res: PeerResults, out: Path, command: str) -> Path:
    for name in ("convergence", "extrapolated", "stiffness", "frequencies", "moordyn_static", "moordyn_modes"):
        getattr(res, name).to_csv(out / f"peers_{name}.csv", index=False)
    res.moordyn_break.to_csv(out / "peers_moordyn_break.csv", index=False)
    ex = res.extrapolated
    order_ok = bool((ex.observed_order.sub(2.0).abs() <= ORDER_TOLERANCE).all())
    extrap_ok = bool((ex.cm_z_difference_rel <= EXTRAPOLATED_REL).all())
    whole = res.stiffness[res.stiffness.dof == "whole matrix"]
    stiff_ok = bool((whole.difference_rel <= STIFFNESS_REL).all())
    lines = [
        "# Validation against MoorPy and MoorDyn",
        "",
        f"Generated by `{command}` in {res.timings['compute_s']:.0f} s. MoorPy {_version('moorpy')} solves each "
        "chain as an exact elastic catenary (`arecibo_casadi.peers.moorpy`): rigid tower tops, no wind, no fluid, the "
        "seabed far below. Its line numbers equal the project's derived values (the `moorpy_translation_check` "
        "column: the largest relative difference of length, EA, mass and weight per length, platform mass).",
        "",
        "## Equilibrium against the catenary, as the chains are refined",
        "",
        "Differences of ours minus MoorPy's; the forces at both ends include the half element lumped there; the "
        "nodes are compared with MoorPy's line at the same unstretched positions. `*_order` is log2 of the ratio "
        "of successive differences.",
        "",
        markdown_table(res.convergence, ".4g"),
        "",
        "## Richardson extrapolation",
        "",
        markdown_table(ex, ".10g"),
        "",
        f"* Observed order: {'2' if order_ok else 'not 2'} (criterion: within {ORDER_TOLERANCE:g} of 2 in every "
        f"case; measured {ex.observed_order.min():.4f} to {ex.observed_order.max():.4f}). The lumped-mass chain "
        "is a second-order discretisation of the elastic catenary.",
        f"* Extrapolated to infinitely many elements, ours {'agrees' if extrap_ok else 'disagrees'} with the "
        f"catenary (criterion: centre-of-mass height within {EXTRAPOLATED_REL:g} of MoorPy's; largest "
        f"{ex.cm_z_difference_rel.max():.2g}). What is left is MoorPy's own solver tolerance and round-off.",
        "",
        f"## The platform's 6x6 stiffness ({STIFFNESS_ELEMENTS} elements)",
        "",
        "Ours: the modal analysis's K with the cable coordinates condensed out (the cables in static equilibrium "
        "for every platform displacement, as MoorPy's quasi-static stiffness); MoorPy: `Body.getStiffnessA`.",
        "",
        markdown_table(res.stiffness, ".6g"),
        "",
        f"* {'Agrees' if stiff_ok else 'Disagrees'} (criterion: largest entry difference within {STIFFNESS_REL:g} "
        f"of the largest diagonal entry; measured {whole.difference_rel.max():.2g}).",
        "",
        "## Rigid-body frequencies",
        "",
        markdown_table(res.frequencies, ".5g"),
        "",
        "MoorPy's stiffness with the platform's mass and inertia alone (massless cables) and ours the same way "
        "agree as the stiffnesses do. With the cables' mass (ours: the six platform modes of the modal analysis, "
        "each the mode of largest energy share in its degree of freedom) every frequency falls: the cables are "
        f"{_cable_mass_share(res)} of the moving mass. In heave the cable mass the platform carries along is "
        + ", ".join(f"{r.heave_added_mass_share_of_cable_mass:.3f} ({r.case})" for r in res.extrapolated.itertuples())
        + " of the cables' mass, from k / omega^2 - M: about the third a uniform string fixed at its far end "
        "adds at its moving end.",
        "",
        *_moordyn_section(res),
        "## Not compared",
        "",
        "The tower-top springs, air drag and wind are in neither peer; MoorDyn's seabed, surface and fluid are kept "
        "out of the way (fluid density zero, the system shifted 500 m below its surface, its seabed 10 km down).",
        "",
    ]
    path = out / "peers.md"
    path.write_text("\n".join(lines))
    return path


def _moordyn_section(res: PeerResults) -> list[str]:
    """The MoorDyn tables and their computed verdicts."""
    st, mo, br = res.moordyn_static, res.moordyn_modes, res.moordyn_break
    static_ok = bool((st.max_node_motion_m <= STATIC_TOL_M).all() and (st.max_cm_motion_m <= STATIC_TOL_M).all())
    freq_ok = bool((mo.frequency_difference_rel <= FREQUENCY_REL).all())
    # what a fit can resolve: a misfit r (over the amplitude) spread over the run's 2 pi N radians of phase
    resolution = mo.fit_residual_rel / (2 * math.pi * DECAY_PERIODS)
    damp_bound = DAMPING_REL * mo.ours_damping_ratio.abs() + resolution + DAMPING_ABS
    damp_ok = bool((mo.damping_difference <= damp_bound).all())
    worst_damp = float(
        (mo.damping_difference / mo.ours_damping_ratio.abs().where(mo.ours_damping_ratio.abs() > 1e-8)).max()
    )
    break_ok = bool((br.max_difference_rel <= BREAK_REL).all())
    wall = st.moordyn_wall_s.sum() + mo.moordyn_wall_s.sum() + br.moordyn_wall_s.iloc[0]
    return [
        f"## MoorDyn {_version('moordyn')}: the same discrete system, integrated by the peer",
        "",
        "Each chain is a MoorDyn line of the same element count, from a fixed point at its tower top to a point of "
        "a free body (the platform's mass and principal inertia); the element dashpot is given as MoorDyn's own "
        "damping ratio, zeta = 2 xi (MoorDyn builds BA = zeta l_e sqrt(EA m) from it: the thesis's C = 2 xi "
        "sqrt(EA m), errata 3), so the damping is translated independently of our damping code. Air off in ours "
        "(`aero.air_density_kg_m3 = 0`), fluid density zero in MoorDyn. Each run starts from a state we write in "
        "MoorDyn's binary state format (`arecibo_casadi.peers.moordyn`): MoorDyn's own initial-condition solver is "
        "not used. MoorDyn integrates with its default RK2 at dtM = 1e-4 s; its integration time was "
        f"{wall:.0f} s in all.",
        "",
        "### Static: left at our equilibrium, does MoorDyn stay?",
        "",
        markdown_table(st, ".3g"),
        "",
        f"* {'Yes' if static_ok else 'No'} (criterion: no node and not the centre of mass moves more than "
        f"{STATIC_TOL_M:g} m in {STATIC_RUN_S:g} s; largest {max(st.max_node_motion_m.max(), st.max_cm_motion_m.max()):.2g} m). "
        "A force imbalance dF would start an oscillation of amplitude about dF / k (k the stiffness of the "
        "mode it excites, 1e5-1e7 N/m here), so 1e-8 m bounds the imbalance by about 1e-3 to 0.1 N against a "
        "weight of 6e6 N"
        + (": ours is MoorDyn's equilibrium to round-off, at every element count." if static_ok else "."),
        "",
        "### Free decay of the six platform modes",
        "",
        f"Each run starts on our linear mode (displaced by {DECAY_AMPLITUDE_M:g} m at the largest translation and "
        "moving with it, so a damped mode starts pure) and lasts "
        f"{DECAY_PERIODS} periods; a damped sinusoid is fitted to MoorDyn's platform coordinate of that degree of "
        "freedom (`fit_residual_rel`: the rms misfit over the amplitude, how pure the decay is). Ours: `arecibo "
        "modal` (the eigenvalues).",
        "",
        markdown_table(mo.drop(columns=["moordyn_wall_s"]), ".6g"),
        "",
        f"* Frequencies: {'agree' if freq_ok else 'disagree'} (criterion: within {FREQUENCY_REL:g}; largest "
        f"{mo.frequency_difference_rel.max():.2g}). Both sides are free decays of a finite amplitude, "
        "where the linear modes hold only approximately.",
        f"* Damping ratios: {'agree' if damp_ok else 'disagree'} (criterion: within {DAMPING_REL:g} of ours, plus "
        "what the fit can resolve, the misfit over the run's 2 pi N radians of phase, plus "
        f"{DAMPING_ABS:g}; the largest relative difference {worst_damp:.2g}, in the "
        f"{_worst_damping_row(mo)}). The damping of the heave and surge modes comes from the element dashpots, so "
        "this checks the dashpot and its translation. The original's yaw stretches no cable, and both codes give it "
        "almost none (largest "
        f"{mo[mo['label'] == 'yaw'][['ours_damping_ratio', 'moordyn_damping_ratio']].abs().max().max():.1g}).",
        "",
        "### A sudden cable loss",
        "",
        "The as-built network loses T3's first auxiliary at t = 1 s: in MoorDyn the line is detached from the "
        "platform (`BreakLine`) and swings on from its tower top; in ours the cable's force vanishes over the "
        "rupture time (`our_rupture_s`, a ramp) and the cable is taken out. Both runs start at rest at our "
        f"equilibrium; the centre of mass is compared every {BREAK_STEP_S:g} s over {BREAK_RUN_S:g} s.",
        "",
        markdown_table(br, ".4g"),
        "",
        f"* {'Agree' if break_ok else 'Disagree'} (criterion: the largest difference of the centre of mass within "
        f"{BREAK_REL:g} of the largest excursion; measured {br.max_difference_rel.min():.2g} to "
        f"{br.max_difference_rel.max():.2g}). What remains is the difference between the two breaks: MoorDyn's is "
        "instantaneous and leaves the freed line's end mass on the line; ours ramps the force and removes the "
        "cable, its mass included.",
        "",
    ]


def _worst_damping_row(mo: pd.DataFrame) -> str:
    rel = mo.damping_difference / mo.ours_damping_ratio.abs().where(mo.ours_damping_ratio.abs() > 1e-8)
    r = mo.loc[rel.idxmax()]
    return (
        f"{r['mode']} mode of {r['case']} at {int(r.n_elements)} elements, whose fit misfit is {r.fit_residual_rel:.2g} "
        "of the amplitude"
    )


def _version(package: str) -> str:
    from importlib.metadata import version

    return version(package)


def _cable_mass_share(res: PeerResults) -> str:
    cfg = _config("original", {})
    cables = sum(cfg.cables.density_kg_m3 * ch.area_m2 * ch.unstretched_length_m for ch in derive(cfg).chains)
    return f"{cables / (cables + cfg.platform.mass_kg):.0%} (original)"


def main(argv=None) -> int:
    args = single_study_arguments(__doc__, argv)
    from arecibo_casadi.peers.moordyn import available as moordyn_available
    from arecibo_casadi.peers.moorpy import available

    for name, ok in (("moorpy", available()), ("moordyn", moordyn_available())):
        if not ok:
            raise ConfigError("study peers", name, 'installed: pip install -e ".[validation]"')
    path = present(compute(quick=args.quick), args.out, study_command("peers", args))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
