"""The tiedown jacks as actuators, and what the controllers measure (issue 26; docs/model.md N40).

A jack's stroke ``s`` (m, positive paying cable out) lengthens its corner's locked tiedowns: their unstretched
length is the reference one plus ``s`` (``network.tiedowns = "locked"``: between moves the jacks hold their
length, docs/model.md N28). The limits are :class:`Jacks`'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arecibo_casadi.errors import ConfigError

INCH_M = 0.0254
KIP_N = 4448.2216
#: a short ton-force, N
TON_N = 2000 * 4.4482216
#: the observatory's threshold under which a tiedown counts as slack for its pointing fits, N (5 kips), read per
#: corner as the observatory's tensions are (the sum of a corner's cables: cablecatenary_mar06; issue 35 item 4)
SLACK_N = 5.0 * KIP_N


@dataclass(frozen=True)
class Jacks:
    """Limits of the tiedown jacks (one per tiedown cable; a corner's jacks move together).

    ``max_force_n``: 60 tons per jack (issue 26's figure for the observatory's jacks). ``travel_m``: the stroke
    either way from the locked reference; no figure was found: 0.3 m (12 in) is an assumption, larger than the
    2 in of platform motion of the 10 F of an evening (1 in per 5 F, docs/model.md N40). ``rate_m_s``: the
    record gives a move of about 45 s for the loop's 0.05 in dead band; read as a stroke rate, 0.05 in per 45 s
    (an assumption: the record gives no jack speed). ``min_tension_n``: the floor of a **corner's** tension (the
    sum of its cables, as the record reads its 5 kips; it was per cable, twice the record's floor at two cables a
    corner); ``max_force_n`` is per jack, so a corner's ceiling is its cables' count times it.
    """

    travel_m: float = 12 * INCH_M
    max_force_n: float = 60 * TON_N
    rate_m_s: float = 0.05 * INCH_M / 45.0
    min_tension_n: float = SLACK_N

    def __post_init__(self):
        for name, hi in (("travel_m", 10.0), ("max_force_n", 1e8), ("rate_m_s", 1.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= hi):
                raise ConfigError(f"jacks.{name}", v, f"a finite number in (0, {hi:g}]")
        if not (math.isfinite(self.min_tension_n) and 0 <= self.min_tension_n < self.max_force_n):
            raise ConfigError("jacks.min_tension_n", self.min_tension_n, "in [0, max_force_n)")


def stroke_parameters(layout) -> tuple[str, ...]:
    """The model parameters a jack's stroke moves: each corner's locked tiedown length."""
    return tuple(f"tiedown{k}_unstretched_length_m" for k in range(layout.n_tiedowns))


def measure(system, x: np.ndarray, p: np.ndarray) -> dict:
    """What the controllers read from a state: the height of the attachment plane's centre (m), the feed's focus
    error (m), the platform's roll and pitch (rad), each corner's tiedown tension at the top (N, all its cables).
    """
    out = system.outputs(x=x, w=np.zeros(3), p=p)
    from arecibo_casadi.model.kinematics import rotation_matrix

    lay = system.layout
    index = system.parameters.index
    euler = x[lay.euler]
    rot = np.array(rotation_matrix(*euler), dtype=float)
    own = np.array([0.0, 0.0, p[index["cm_below_attachment_m"]]]) - np.asarray(out["composite_centre"]).ravel()
    return {
        "height_m": float(x[lay.cm][2] + (rot @ own)[2]),
        "focus_m": float(out["focus_error"]),
        "pointing_rad": float(out["pointing_error"]),
        "roll_rad": float(euler[0]),
        "pitch_rad": float(euler[1]),
        "tiedown_n": np.asarray(out["tiedown_tension"]).ravel(),
    }


def quasi_static_outputs(config, system, p: np.ndarray, guess: np.ndarray) -> tuple[dict, np.ndarray]:
    """(:func:`measure` of the still-air static state at ``p``, that state's q): the controllers' model."""
    from arecibo_casadi.equilibrium import static_state

    q = static_state(config, p, guess)
    return measure(system, np.concatenate([q, np.zeros_like(q)]), p), q


def output_vector(seen: dict) -> np.ndarray:
    """The controllers' outputs of a :func:`measure` dict as one vector: focus error (m), roll and pitch (rad),
    then each corner's tiedown tension (N). The MPC and the bound stack their sensitivities in this order."""
    return np.concatenate([[seen["focus_m"], seen["roll_rad"], seen["pitch_rad"]], seen["tiedown_n"]])


@dataclass(frozen=True)
class JackResponse:
    """The static response of a locked network's platform to its jacks and its temperature (issue 35; N43).

    ``height_per_kelvin_m``: the centre of mass's rise per kelvin with the jacks still, m/K;
    ``height_per_stroke``: its rise per metre of stroke of every corner's jacks together (paying out), m/m.
    Derived, by the identity of any linear model: the jack ratio (stroke per platform height) and the stroke per
    kelvin that holds the height. The 2002 fit of the observatory states the same three numbers (N43)."""

    height_per_kelvin_m: float
    height_per_stroke: float

    @property
    def jack_ratio(self) -> float:
        """Stroke of every corner's jacks per metre of platform rise, m/m."""
        return 1.0 / self.height_per_stroke

    @property
    def stroke_per_kelvin_m(self) -> float:
        """The stroke per kelvin (paying out) that holds the platform's height, m/K."""
        return -self.height_per_kelvin_m / self.height_per_stroke


def static_jack_response(config) -> JackResponse:
    """:class:`JackResponse` of ``config`` with its tiedowns locked (where the constant jacks would hold it), by the
    implicit-function derivative of the static residual (:func:`~arecibo_casadi.equilibrium.sensitivity`): along
    the configuration's per-kelvin parameter direction and along every locked length at once. ConfigError without
    tiedowns."""
    from arecibo_casadi.equilibrium import sensitivity, solve_equilibrium, temperature_direction
    from arecibo_casadi.model.assemble import structure_of

    if config.network.tiedowns == "none":
        raise ConfigError("network.tiedowns", "none", "constant, locked or height (a jack needs a tiedown)")
    cfg = config.replace(**{"network.tiedowns": "locked"})
    eq = solve_equilibrium(cfg)
    structure = structure_of(cfg)
    z = structure.state_layout.cm.start + 2
    per_kelvin = temperature_direction(cfg)[1]
    stroke = np.zeros_like(per_kelvin)
    index = structure.parameter_layout.index
    for name in stroke_parameters(structure.parameter_layout):
        stroke[index[name]] = 1.0
    dq_t, _ = sensitivity(eq, per_kelvin)
    dq_s, _ = sensitivity(eq, stroke)
    return JackResponse(float(dq_t[z]), float(dq_s[z]))
