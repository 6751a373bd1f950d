"""Against MoorDyn v2, the same discrete lumped-mass system (issue 16); skipped cleanly without the validation extra.

Tolerances (docs/results/peers.md explains each): at our equilibrium MoorDyn's nodes move by about 2e-12 m in 10 s
(round-off), so 1e-8 m; started on one of our modes at 1 mm, MoorDyn's fitted frequency is within 1e-7 and its
damping ratio within 1e-4 of ours (the nonlinearity of the finite amplitude), so 1e-5 and 1 %; after a sudden cable
loss the centre of mass differs by 0.3 % of its excursion (the two ways of breaking), so 1 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("moordyn")

from arecibo_casadi import modal_analysis, original, solve_equilibrium, upgraded_as_built  # noqa: E402
from arecibo_casadi.errors import ConfigError  # noqa: E402
from arecibo_casadi.model.geometry import derive  # noqa: E402
from arecibo_casadi.peers.moordyn import (  # noqa: E402
    fit_damped_mode,
    mode_state,
    moordyn_input,
    run_moordyn,
)
from arecibo_casadi.simulate.failure import CableBreak, cable_slots, simulate_failure  # noqa: E402

PEER = {"towers.k_eff_n_per_m": math.inf, "aero.air_density_kg_m3": 0.0}
ORIGINAL = original().replace(**PEER)
AS_BUILT = upgraded_as_built().replace(**PEER, **{"network.tiedowns": "none"})


def test_the_input_carries_the_project_numbers():
    """Every number of the MoorDyn input against the derived values; the damping as MoorDyn's zeta = 2 xi."""
    cfg = AS_BUILT
    text = moordyn_input(cfg, 150.0, 1e-4).splitlines()
    types = [line.split() for line in text if line.startswith("chain")]
    lines = [line.split() for line in text if line[:1].isdigit() and " chain" in line]
    d = derive(cfg)
    assert len(types) == len(lines) == len(d.chains) == 9
    for ch, t, ln in zip(d.chains, types, lines, strict=True):
        assert float(t[2]) == pytest.approx(cfg.cables.density_kg_m3 * ch.area_m2, rel=1e-15)
        assert float(t[3]) == pytest.approx(cfg.cables.youngs_modulus_pa * ch.area_m2, rel=1e-15)
        assert float(t[4]) == pytest.approx(-2.0 * cfg.cables.damping_ratio, rel=1e-15)
        assert float(ln[4]) == pytest.approx(ch.unstretched_length_m, rel=1e-15) and int(ln[5]) == cfg.n_elements
    body = next(line for line in text if line.startswith("1 free"))
    assert float(body.split()[8]) == cfg.platform.mass_kg
    with pytest.raises(ConfigError, match="air_density"):
        moordyn_input(
            upgraded_as_built().replace(**{"towers.k_eff_n_per_m": math.inf, "network.tiedowns": "none"}), 150, 1e-4
        )


def test_moordyn_stays_at_our_equilibrium():
    """Our equilibrium is MoorDyn's: left there, no node moves more than 1e-8 m in 5 s (measured 2e-12)."""
    eq = solve_equilibrium(ORIGINAL)
    run = run_moordyn(ORIGINAL, eq.state, 5.0, 0.1)
    assert run["max_node_motion_m"] < 1e-8
    assert np.max(np.abs(run["body_position_m"] - eq.cm_position_m)) < 1e-8


@pytest.mark.parametrize("dof", ["heave", "surge"])
def test_free_decay_frequency_and_damping_match_our_modes(dof):
    """Started on our damped mode at 1 mm: MoorDyn's decay has our frequency (1e-5) and damping ratio (1 %)."""
    eq = solve_equilibrium(ORIGINAL)
    modal = modal_analysis(ORIGINAL, equilibrium=eq)
    k = modal.platform_mode(dof)
    f, zeta = float(modal.table.frequency_hz[k]), float(modal.table.damping_ratio[k])
    run = run_moordyn(ORIGINAL, mode_state(modal, k, 1e-3), 10.0 / f, 1.0 / (50 * f))
    signal = run["body_position_m"][:, {"heave": 2, "surge": 0}[dof]]
    f_md, zeta_md, residual = fit_damped_mode(run["times_s"], signal, f)
    assert residual < 1e-3
    assert f_md == pytest.approx(f, rel=1e-5)
    assert zeta_md == pytest.approx(zeta, rel=0.01)


def test_a_sudden_cable_loss_moves_the_platform_as_in_moordyn():
    """The as-built network loses T3's first auxiliary at 1 s; the centre of mass over 6 s agrees within 1 % of its
    largest excursion (measured 0.3 %: MoorDyn's break is instantaneous, ours a 1 ms ramp)."""
    cfg = AS_BUILT
    eq = solve_equilibrium(cfg)
    chain = next(s.chain for s in cable_slots(cfg) if s.tower == 2 and s.kind == "aux")
    peer = run_moordyn(cfg, eq.state, 6.0, 0.02, breaks=((1.0, chain),))
    ours = simulate_failure(
        cfg,
        duration_s=6.0,
        breaks=[CableBreak(2, "aux", 1, 1.0)],
        output_step_s=0.02,
        rupture_s=1e-3,
        rtol=1e-9,
        atol=1e-10,
    )
    cm = ours.frame[["cm_x_m", "cm_y_m", "cm_z_m"]].to_numpy()
    excursion = np.max(np.abs(cm - cm[0]))
    assert excursion > 0.5  # the platform drops about a metre: a real transient is compared
    assert np.max(np.abs(cm - peer["body_position_m"])) < 0.01 * excursion


def test_bad_input_is_refused_before_moordyn_runs():
    eq = solve_equilibrium(ORIGINAL)
    with pytest.raises(ConfigError, match="duration_s"):
        run_moordyn(ORIGINAL, eq.state, -1.0, 0.1)
    with pytest.raises(ConfigError, match="k_eff"):
        run_moordyn(original().replace(**{"aero.air_density_kg_m3": 0.0}), eq.state, 1.0, 0.1)
