"""Against MoorPy's elastic catenary (issue 16); skipped cleanly without the validation extra.

Tolerances: the lumped-mass chain converges at second order to the catenary, so the observed order is 2 to a few
per mille; Richardson-extrapolated, the difference is MoorPy's solver tolerance (1e-9 m asked) and round-off; the
condensed 6x6 stiffness at 20 elements is within the discretisation error (about 2e-5 of the largest entry).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("moorpy")

from arecibo_casadi import modal_analysis, original, solve_equilibrium, upgraded_as_built  # noqa: E402
from arecibo_casadi.errors import ConfigError  # noqa: E402
from arecibo_casadi.peers.moorpy import (  # noqa: E402
    moorpy_equilibrium,
    our_end_tensions,
    platform_stiffness,
    rigid_body_frequencies_hz,
)

RIGID = {"towers.k_eff_n_per_m": math.inf}
CONFIGS = {
    "original": original().replace(**RIGID),
    "as_built": upgraded_as_built().replace(**RIGID, **{"network.tiedowns": "none"}),
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_chains_converge_at_second_order_to_the_catenary(name):
    cfg = CONFIGS[name]
    peer = moorpy_equilibrium(cfg, n_segments=40)
    assert peer["translation_check"] < 1e-15  # MoorPy's lines carry the project's own numbers
    dz, dt = [], []
    for n in (10, 20, 40):
        eq = solve_equilibrium(cfg.replace(n_elements=n))
        dz.append(eq.cm_position_m[2] - peer["cm_position_m"][2])
        dt.append(np.max(np.abs(our_end_tensions(eq)[1] - peer["tension_tower_top_n"])))
    for e in (dz, dt):
        orders = np.log2(np.abs(e[:-1]) / np.abs(e[1:]))
        assert np.all(np.abs(orders - 2.0) < 0.01), orders
    extrapolated = dz[-1] + (dz[-1] - dz[-2]) / 3.0
    assert abs(extrapolated) < 1e-7


def test_the_condensed_stiffness_and_massless_frequencies_equal_moorpys():
    cfg = CONFIGS["original"].replace(n_elements=20)
    eq = solve_equilibrium(cfg)
    ours = platform_stiffness(modal_analysis(cfg, equilibrium=eq, damped=False))
    theirs = moorpy_equilibrium(cfg, n_segments=20)["stiffness"]
    assert np.max(np.abs(ours - theirs)) < 5e-5 * np.max(np.abs(np.diag(theirs)))
    assert rigid_body_frequencies_hz(ours, cfg) == pytest.approx(rigid_body_frequencies_hz(theirs, cfg), rel=1e-4)


def test_what_moorpy_cannot_express_is_refused():
    with pytest.raises(ConfigError, match="rigid"):
        moorpy_equilibrium(original())
    with pytest.raises(ConfigError, match="tiedowns"):
        moorpy_equilibrium(upgraded_as_built().replace(**RIGID))
