"""The controllers of the jacks behind one small contract, by name (issue 34 item 2), as the integrators are.

A controller is an object with

* ``period_s`` (float): how often it decides, s;
* ``prepare(inputs, config, q0, setpoint_p) -> controller``: called once before the run with the run's
  :class:`~arecibo_casadi.control.inputs.OperationInputs`, its configuration, the start's static state ``q0`` and
  the set point's model parameters; returns the controller to run (itself, or a tuned copy);
* ``decide(t, seen, strokes, inputs) -> strokes or None``: at each period, from what it reads (``seen``:
  :func:`~arecibo_casadi.control.jacks.measure`) and the jacks' strokes now, the target strokes (m, one per
  corner) or None to leave the jacks where they are;
* optionally ``initial_strokes(inputs)``: the strokes set before the run starts.

:data:`CONTROLLERS` maps a name to a factory of a fresh controller; :func:`register_controller` adds one, so a new
controller is one file and one call. ``arecibo simulate --controller`` offers the registered names.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """The contract of a jack controller (see the module docstring)."""

    period_s: float

    def prepare(self, inputs, config, q0: np.ndarray, setpoint_p: np.ndarray): ...

    def decide(self, t: float, seen: dict, strokes: np.ndarray, inputs) -> np.ndarray | None: ...


def _tietrk():
    from arecibo_casadi.control.tietrk import Tietrk

    return Tietrk(target_height_m=0.0, gain=1.0)


def _mpc():
    from arecibo_casadi.control.mpc import NIGHT_KNOTS, Mpc

    # looking over the night: the jacks are too slow for a 10-minute horizon to set them up (docs/model.md N47)
    return Mpc(knots=NIGHT_KNOTS)


#: name -> factory of a fresh, unprepared controller
CONTROLLERS: dict[str, Callable[[], Controller]] = {"tietrk": _tietrk, "mpc": _mpc}


def register_controller(name: str, factory: Callable[[], Controller], *, replace: bool = False) -> None:
    """Offer ``factory`` (no arguments, returns a fresh controller) under ``name`` on every face."""
    if not (isinstance(name, str) and name.isidentifier()):
        raise ValueError(f"a controller's name is an identifier, not {name!r}")
    if name in CONTROLLERS and not replace:
        raise ValueError(f"a controller named {name!r} is registered already (replace=True to replace it)")
    CONTROLLERS[name] = factory


def controller_names() -> tuple[str, ...]:
    """The registered names, in the order they were registered."""
    return tuple(CONTROLLERS)


def is_controller(obj) -> bool:
    """True for an object that keeps the contract (``period_s``, ``prepare``, ``decide``)."""
    return isinstance(obj, Controller)


def prepared(controller, inputs, config, q0: np.ndarray, setpoint_p: np.ndarray) -> Controller:
    """The controller to run: a registered name built fresh, or an object; prepared for this run."""
    c = CONTROLLERS[controller]() if isinstance(controller, str) else controller
    return c.prepare(inputs, config, q0, setpoint_p)


__all__ = ["CONTROLLERS", "Controller", "controller_names", "is_controller", "prepared", "register_controller"]
