"""``tietrk``: the observatory's focus loop as it ran it (issue 26; docs/model.md N40).

Every two minutes it reads the platform's height; if it is more than 0.05 in from the target it moves the three
corners' jacks together by the stroke that brings it back, a move of about 45 s (naic.edu/~phil/optics/
controllingThePlatformHeight.html; the loop's numbers as issue 26 quotes them). Tilt is not controlled (the
observatory designed a tilt loop and never used it). The stroke per inch of height comes from the model
(:meth:`Tietrk.calibrated`): the loop's one gain, as the observatory's program had its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arecibo_casadi.control.jacks import INCH_M


@dataclass
class Tietrk:
    """The loop: ``target_height_m`` held within ``dead_band_m``, sampled every ``period_s``; ``gain`` is the height
    change per metre of common stroke (dimensionless, from :meth:`calibrated`)."""

    target_height_m: float
    gain: float
    period_s: float = 120.0
    dead_band_m: float = 0.05 * INCH_M
    move_s: float = 45.0

    def decide(self, t: float, seen: dict, strokes: np.ndarray, inputs) -> np.ndarray | None:
        """The target strokes (all corners by the same amount), or None inside the dead band."""
        error = seen["height_m"] - self.target_height_m
        if abs(error) <= self.dead_band_m:
            return None
        return strokes + (-error / self.gain)

    def initial_strokes(self, inputs) -> np.ndarray:
        """The strokes the loop leaves before the run starts (the night's set-up): the start's height brought to
        the target in one move."""
        seen, _ = inputs_quasi_static(inputs, np.zeros(inputs.n_corners))
        target = self.decide(0.0, seen, np.zeros(inputs.n_corners), inputs)
        return np.zeros(inputs.n_corners) if target is None else target

    def prepare(self, inputs, config, q0: np.ndarray, setpoint_p: np.ndarray) -> Tietrk:
        """The controller contract (:mod:`~arecibo_casadi.control.registry`): a copy calibrated at the run's start
        (:meth:`calibrated`: its gain) holding the set point's height (the still-air static state at
        ``setpoint_p``), with this loop's period, dead band and move time."""
        from dataclasses import replace

        from arecibo_casadi.control.jacks import quasi_static_outputs

        inputs.controller = self  # the strokes are read while it is calibrated
        tuned = Tietrk.calibrated(inputs, q0, config)
        here, _ = quasi_static_outputs(config, inputs.system, setpoint_p, q0)
        return replace(self, target_height_m=here["height_m"], gain=tuned.gain)

    @classmethod
    def calibrated(cls, inputs, q0: np.ndarray, config, step_m: float = 0.01, **kwargs) -> Tietrk:
        """The loop holding the start's height, its gain the model's height change for a common stroke of
        ``step_m`` (a central difference of two still-air static states at the start's parameters)."""
        from arecibo_casadi.control.jacks import quasi_static_outputs

        s = np.full(inputs.n_corners, step_m)
        up, _ = quasi_static_outputs(config, inputs.system, inputs.parameters_at(0.0, s), q0)
        down, _ = quasi_static_outputs(config, inputs.system, inputs.parameters_at(0.0, -s), q0)
        here, _ = quasi_static_outputs(config, inputs.system, inputs.parameters_at(0.0, 0 * s), q0)
        gain = (up["height_m"] - down["height_m"]) / (2 * step_m)
        return cls(target_height_m=here["height_m"], gain=gain, **kwargs)


def inputs_quasi_static(inputs, strokes: np.ndarray):
    """The still-air static outputs at the run's start with the jacks at ``strokes`` (the model of the set-up)."""
    from arecibo_casadi.control.jacks import quasi_static_outputs

    return quasi_static_outputs(inputs.config, inputs.system, inputs.parameters_at(0.0, strokes), inputs.q0)
